#include <cstdio>
#include <iostream>

#include "command.h"
#include "env_options.h"
#include "json_output.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::apps {
namespace {

Registration solve_command(
    {"solve", "Solve the MaxEnt average-reward problem at one lambda", [](CLI::App& app) -> std::function<void()> {
       auto env = std::make_shared<EnvOptions>();
       auto lambda = std::make_shared<std::string>("0.3,0.3");
       auto json = std::make_shared<bool>(false);
       env->Add(app);
       app.add_option("--lambda", *lambda, "reward parameters, comma separated")->capture_default_str();
       app.add_flag("--json", *json, "machine-readable output");
       return [=]() {
         const mdp::Mdp m = env->Build();
         const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, ParseLambda(*lambda, m), env->MaxEnt());
         // Policy summary: the entropy rate and the most visited state.
         Eigen::Index top = 0;
         sol.stationary.maxCoeff(&top);
         double entropy = 0;
         for (int x = 0; x < m.num_pairs(); ++x) {
           const double p = sol.policy(x / m.num_actions(), x % m.num_actions());
           if (p > 0) entropy -= sol.pair_distribution[x] * std::log(p);
         }
         if (*json) {
           nlohmann::json j = {{"gain", sol.gain},
                               {"residual", sol.residual},
                               {"iterations", sol.iterations},
                               {"method", mdp::ToString(sol.method)},
                               {"chain_solver", mdp::ToString(sol.chain->solver())},
                               {"alpha", sol.alpha},
                               {"feature_mean", ToJson(sol.feature_mean)},
                               {"entropy_rate", entropy},
                               {"most_visited_state", top},
                               {"stationary", ToJson(sol.stationary)},
                               {"policy", ToJson(sol.policy)},
                               {"bias", ToJson(sol.bias)}};
           std::cout << j.dump(2) << "\n";
         } else {
           std::printf("%s\n", sol.BriefReport().c_str());
           std::printf("E[phi] = [%s], entropy rate %.12g, most visited state %ld (mu = %.6g)\n",
                       FormatVector(sol.feature_mean, 12).c_str(), entropy, long(top), sol.stationary[top]);
         }
       };
     }});

}  // namespace
}  // namespace taskgeo::apps
