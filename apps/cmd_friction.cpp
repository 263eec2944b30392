#include <cstdio>
#include <iostream>

#include "command.h"
#include "env_options.h"
#include "friction_options.h"
#include "json_output.h"

namespace taskgeo::apps {
namespace {

Registration friction_command(
    {"friction", "The friction tensor zeta (Green-Kubo) at one lambda", [](CLI::App& app) -> std::function<void()> {
       auto env = std::make_shared<EnvOptions>();
       auto fr = std::make_shared<FrictionCliOptions>();
       auto lambda = std::make_shared<std::string>("0.3,0.3");
       auto json = std::make_shared<bool>(false);
       env->Add(app);
       fr->Add(app);
       app.add_option("--lambda", *lambda, "reward parameters, comma separated")->capture_default_str();
       app.add_flag("--json", *json, "machine-readable output");
       return [=]() {
         const mdp::Mdp m = env->Build();
         const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, ParseLambda(*lambda, m), env->MaxEnt());
         const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol, fr->Build());
         if (*json) {
           nlohmann::json j = {{"gain", sol.gain},
                               {"zeta", ToJson(z.zeta)},
                               {"metric", ToJson(z.metric)},
                               {"covariance", ToJson(z.covariance)},
                               {"method", geometry::ToString(z.method)},
                               {"chain_solver", mdp::ToString(sol.chain->solver())},
                               {"accuracy", z.accuracy},
                               {"condition", z.condition},
                               {"beta", z.beta},
                               {"residual", sol.residual},
                               {"feature_mean", ToJson(sol.feature_mean)}};
           if (z.standard_error.size()) {
             j["standard_error"] = ToJson(z.standard_error);
             j["lag_window"] = z.lag_window;
           }
           if (z.method == geometry::FrictionMethod::kTruncated) j["T"] = fr->horizon;
           std::cout << j.dump(2) << "\n";
         } else {
           std::printf("%s\n%s\n", sol.BriefReport().c_str(), z.BriefReport().c_str());
         }
       };
     }});

}  // namespace
}  // namespace taskgeo::apps
