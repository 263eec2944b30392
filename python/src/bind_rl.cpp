// Temperature annealing on an exact tabular MDP, and the temperature
// schedulers (MEW and the baselines) stepped from Python, so that a SAC loop
// written in PyTorch can use them.
#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/rl/anneal.h"
#include "taskgeo/rl/temperature.h"

namespace taskgeo::python {

void BindRl(py::module_& m) {
  py::class_<rl::OptimalLagScheduleResult>(m, "AnnealOptimalSchedule",
                                           "How the lag-regret-optimal beta schedule was found")
      .def_readonly("betas", &rl::OptimalLagScheduleResult::betas)
      .def_readonly("grid_regret", &rl::OptimalLagScheduleResult::grid_regret)
      .def_readonly("regret", &rl::OptimalLagScheduleResult::regret)
      .def_readonly("grid_points", &rl::OptimalLagScheduleResult::grid_points)
      .def_readonly("newton_iterations", &rl::OptimalLagScheduleResult::newton_iterations)
      .def_readonly("newton_decrement", &rl::OptimalLagScheduleResult::newton_decrement)
      .def_readonly("solves", &rl::OptimalLagScheduleResult::solves)
      .def("__str__", &rl::OptimalLagScheduleResult::BriefReport);

  py::class_<rl::AnnealResult>(m, "AnnealResult")
      .def_property_readonly(
          "alphas",
          [](const rl::AnnealResult& r) {
    return py::array_t<double>(static_cast<py::ssize_t>(r.alphas.size()), r.alphas.data());
          },
          "(S + 1,) stage temperatures")
      .def_property_readonly(
          "regret",
          [](const rl::AnnealResult& r) {
    std::vector<double> v;
    for (const auto& s : r.run.stages) v.push_back(s.regret);
    return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
          },
          "(S + 1,) per-stage regret")
      .def_property_readonly(
          "entropy_rate",
          [](const rl::AnnealResult& r) {
    std::vector<double> v;
    for (const auto& s : r.run.stages) v.push_back(s.entropy_rate);
    return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
          },
          "(S + 1,) the agent's entropy rate per stage")
      .def_readonly("cumulative_regret", &rl::AnnealResult::cumulative_regret)
      .def_readonly("final_alpha", &rl::AnnealResult::final_alpha)
      .def_readonly("speed", &rl::AnnealResult::speed)
      .def_readonly("target_entropy", &rl::AnnealResult::target_entropy)
      .def_readonly("calibration_trials", &rl::AnnealResult::calibration_trials)
      .def_readonly("calibration_mismatch", &rl::AnnealResult::calibration_mismatch)
      .def_property_readonly(
          "friction",
          [](const rl::AnnealResult& r) {
    return py::array_t<double>(static_cast<py::ssize_t>(r.friction.size()), r.friction.data());
          })
      .def_property_readonly(
          "friction_stderr",
          [](const rl::AnnealResult& r) {
    return py::array_t<double>(static_cast<py::ssize_t>(r.friction_stderr.size()), r.friction_stderr.data());
          })
      .def_readonly("optimal", &rl::AnnealResult::optimal)
      .def_property_readonly("max_residual", [](const rl::AnnealResult& r) { return r.run.max_residual; })
      .def_readonly("wall_seconds", &rl::AnnealResult::wall_seconds)
      .def("__str__", &rl::AnnealResult::BriefReport);

  // pybind11 keeps the docstring's pointer: the text lives as long as the module.
  static const std::string anneal_doc =
      "Temperature annealing of the reward r0 + phi . lam from alpha0 to alpha_final in `steps` stages: "
      "schedule " +
      rl::Names<rl::TemperatureSchedule>(rl::AnnealRuns) +
      "; the agent's exact regret (rl/anneal.h). Keywords: MaxEntOptions fields (tolerance, maxent_method).";
  m.def(
      "anneal",
      [](const mdp::Mdp& x, const py::object& lam, double alpha0, double alpha_final, int steps,
         const std::string& schedule, const std::string& agent, const std::string& convention,
         const std::string& friction, const std::string& window, int64_t samples, uint64_t seed, double eps,
         double sokal_c, int grid_points, const py::kwargs& kwargs) {
    py::dict kw(kwargs);
    rl::AnnealOptions a;
    a.alpha0 = alpha0;
    a.alpha_final = alpha_final;
    a.steps = steps;
    a.schedule = FromString<rl::TemperatureSchedule>(schedule);
    a.agent = curricula::AgentModelFromString(agent);
    a.convention = FromString<rl::MewConvention>(convention);
    a.friction = FromString<rl::FrictionSource>(friction);
    a.window = FromString<rl::FrictionWindow>(window);
    a.samples = samples;
    a.seed = seed;
    a.eps = eps;
    a.sokal_c = sokal_c;
    a.optimal.grid_points = grid_points;
    ApplyMaxEntKeywords(&a.solver, kw);
    RejectLeftover(kw, "anneal");
    const Eigen::VectorXd reward = x.Reward(ToVector(lam, "lambda", x.num_features()));
    return Interruptible([&] { return rl::RunAnnealing(x, reward, a); });
      },
      py::arg("mdp"), py::arg("lam"), py::arg("alpha0") = 0.2, py::arg("alpha_final") = 0.02, py::arg("steps") = 100,
      py::arg("schedule") = "mew", py::arg("agent") = "lag", py::arg("convention") = "text",
      py::arg("friction") = "exact", py::arg("window") = "sokal", py::arg("samples") = 5000, py::arg("seed") = 1,
      py::arg("eps") = 1e-8, py::arg("sokal_c") = 5.0, py::arg("grid_points") = 800, anneal_doc.c_str());

  py::class_<rl::TemperatureOptions> to(m, "TemperatureOptions", "rl/temperature.h");
  DefKeywordInit(to);
  DefSchemaProperties(to);

  py::class_<rl::SchedulerReport>(m, "SchedulerReport")
      .def_readonly("alpha", &rl::SchedulerReport::alpha)
      .def_readonly("beta", &rl::SchedulerReport::beta)
      .def_readonly("friction", &rl::SchedulerReport::friction)
      .def_readonly("friction_stderr", &rl::SchedulerReport::friction_stderr)
      .def_readonly("updated", &rl::SchedulerReport::updated)
      .def_readonly("delta_beta", &rl::SchedulerReport::delta_beta)
      .def_readonly("friction_two_sided", &rl::SchedulerReport::friction_two_sided)
      .def_readonly("lag_window", &rl::SchedulerReport::lag_window)
      .def_readonly("num_rewards", &rl::SchedulerReport::num_rewards)
      .def_readonly("floored", &rl::SchedulerReport::floored)
      .def_readonly("held", &rl::SchedulerReport::held)
      .def_readonly("capped", &rl::SchedulerReport::capped)
      .def_readonly("held_updates", &rl::SchedulerReport::held_updates)
      .def_readonly("capped_updates", &rl::SchedulerReport::capped_updates);

  py::class_<rl::TemperatureScheduler>(m, "TemperatureScheduler",
                                       "MEW (constant thermodynamic speed) or a baseline, one update per gradient step")
      .def(py::init([](const py::kwargs& kwargs) {
             rl::TemperatureOptions o;
             py::dict kw(kwargs);
             ApplyKeywords(py::cast(&o, py::return_value_policy::reference), kw);
             RejectLeftover(kw, "TemperatureScheduler");
             return rl::MakeTemperatureScheduler(o);
           }),
           "Keywords: TemperatureOptions fields (mode = mew | const | auto | linear-beta | exp, eta, recency, ...)")
      .def(py::init([](const rl::TemperatureOptions& o) { return rl::MakeTemperatureScheduler(o); }),
           py::arg("options"))
      .def_property_readonly("name", &rl::TemperatureScheduler::name)
      .def_property_readonly("alpha", &rl::TemperatureScheduler::alpha)
      .def(
          "update",
          [](rl::TemperatureScheduler& s, const py::object& rewards, double mean_log_pi, int64_t step,
             int64_t num_new_rewards) {
    const auto r = CheckedArray(rewards, "rewards", {-1});
    rl::SchedulerInput in;
    in.rewards = r.data();
    in.num_rewards = r.shape(0);
    in.mean_log_pi = mean_log_pi;
    in.step = step;
    in.num_new_rewards = num_new_rewards;
    py::gil_scoped_release release;
    return s.Update(in);
          },
          py::arg("rewards"), py::arg("mean_log_pi") = 0.0, py::arg("step") = 0, py::arg("num_new_rewards") = -1,
          "One update: the most recent rewards (oldest first; MEW uses its recency window of them), the batch mean "
          "of log pi (the entropy-target controller), the update count. Returns a SchedulerReport.")
      .def("save_state", &rl::TemperatureScheduler::SaveState)
      .def("load_state", &rl::TemperatureScheduler::LoadState, py::arg("state"));
}

}  // namespace taskgeo::python
