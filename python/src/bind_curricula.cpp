// Schedules, the exact evaluation of a curriculum under an agent model, and
// the regret-optimal schedule of the lag agent.
#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/curricula/optimal_schedule.h"
#include "taskgeo/curricula/regret.h"
#include "taskgeo/curricula/schedule.h"

namespace taskgeo::python {
void BindCurricula(py::module_& m) {
  py::class_<curricula::Schedule>(m, "Schedule", "lambda_0 .. lambda_K: points (K + 1, L)")
      .def(py::init([](const py::object& points, const std::string& kind) {
             curricula::Schedule s;
             s.points = ToMatrix(points, "schedule points (K + 1, L)");
             s.kind = FromString<curricula::ScheduleKind>(kind);
             RequireValid(s, "schedule");
             return s;
           }),
           py::arg("points"), py::arg("kind") = "file")
      .def_property_readonly("kind", [](const curricula::Schedule& s) { return curricula::ToString(s.kind); })
      .def_property_readonly("points", [](const curricula::Schedule& s) { return FromMatrix(s.points); })
      .def_property_readonly("stages", &curricula::Schedule::stages)
      .def_property_readonly("dimension", &curricula::Schedule::dimension);

  m.def(
      "linear_schedule",
      [](const py::object& a, const py::object& b, int stages) {
    const Eigen::VectorXd from = ToVector(a, "start");
    return curricula::LinearSchedule(from, ToVector(b, "end", from.size()), stages);
      },
      py::arg("start"), py::arg("end"), py::arg("stages") = 100);
  m.def(
      "linear_metric_speed_schedule",
      [](const geometry::Metric& metric, const py::object& a, const py::object& b, int stages, double eps,
         int dense_points) {
    const Eigen::VectorXd from = ToVector(a, "start", metric.dimension());
    const Eigen::VectorXd to = ToVector(b, "end", metric.dimension());
    return Interruptible(
        [&] { return curricula::LinearMetricSpeedSchedule(metric, from, to, stages, eps, dense_points); });
      },
      py::arg("metric"), py::arg("start"), py::arg("end"), py::arg("stages") = 100, py::arg("regularization") = 1e-14,
      py::arg("dense_points") = 4001);
  m.def(
      "constant_speed_schedule",
      [](const geometry::Metric& metric, const geometry::Path& path, int stages, const std::string& kind, double eps) {
    const curricula::ScheduleKind k = FromString<curricula::ScheduleKind>(kind);
    return Interruptible([&] { return curricula::ConstantSpeedSchedule(metric, path, stages, k, eps); });
      },
      py::arg("metric"), py::arg("path"), py::arg("stages") = 100, py::arg("kind") = "geodesic",
      py::arg("regularization") = 0.0);
  m.def(
      "geodesic_schedule",
      [](const geometry::Metric& metric, const py::object& a, const py::object& b, int stages,
         const std::string& solver, const solvers::GeodesicOptions& options) {
    const Eigen::VectorXd from = ToVector(a, "start", metric.dimension());
    const Eigen::VectorXd to = ToVector(b, "end", metric.dimension());
    solvers::SolverSummary summary;
    geometry::Path path;
    const curricula::Schedule s = Interruptible(
        [&] { return curricula::GeodesicSchedule(metric, from, to, stages, solver, options, &summary, &path); });
    return py::make_tuple(s, summary, path);
      },
      py::arg("metric"), py::arg("start"), py::arg("end"), py::arg("stages") = 100, py::arg("solver") = "auto",
      py::arg("options") = solvers::GeodesicOptions(), "(schedule, solver summary, geodesic path)");
  m.def("schedule_from_csv", &curricula::ScheduleFromCsv, py::arg("text"), py::arg("dimension"),
        py::arg("source") = "schedule CSV");

  py::class_<curricula::CurriculumEvaluation>(m, "CurriculumEvaluation")
      .def_property_readonly("schedule",
                             [](const curricula::CurriculumEvaluation& e) { return curricula::ToString(e.schedule); })
      .def_property_readonly("agent",
                             [](const curricula::CurriculumEvaluation& e) { return curricula::ToString(e.model); })
      .def_property_readonly("friction",
                             [](const curricula::CurriculumEvaluation& e) { return geometry::ToString(e.friction); })
      .def_readonly("horizon", &curricula::CurriculumEvaluation::horizon)
      .def_readonly("cumulative_regret", &curricula::CurriculumEvaluation::cumulative_regret)
      .def_readonly("predicted_excess_work", &curricula::CurriculumEvaluation::predicted_excess_work)
      .def_readonly("ratio", &curricula::CurriculumEvaluation::ratio)
      .def_readonly("max_residual", &curricula::CurriculumEvaluation::max_residual)
      .def_readonly("wall_seconds", &curricula::CurriculumEvaluation::wall_seconds)
      .def_property_readonly(
          "lambdas",
          [](const curricula::CurriculumEvaluation& e) {
    Eigen::MatrixXd points(static_cast<Eigen::Index>(e.stages.size()),
                           e.stages.empty() ? 0 : e.stages[0].lambda.size());
    for (size_t k = 0; k < e.stages.size(); ++k) points.row(static_cast<Eigen::Index>(k)) = e.stages[k].lambda;
    return FromMatrix(points);
          },
          "(K + 1, L)")
      .def_property_readonly(
          "regret",
          [](const curricula::CurriculumEvaluation& e) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(e.stages.size()));
    for (size_t k = 0; k < e.stages.size(); ++k) v[static_cast<Eigen::Index>(k)] = e.stages[k].regret;
    return FromVector(v);
          },
          "per-stage regret (K + 1,)")
      .def_property_readonly(
          "predicted",
          [](const curricula::CurriculumEvaluation& e) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(e.stages.size()));
    for (size_t k = 0; k < e.stages.size(); ++k) v[static_cast<Eigen::Index>(k)] = e.stages[k].predicted;
    return FromVector(v);
          },
          "per-stage predicted excess work W_k (K + 1,)")
      .def("to_csv", &curricula::CurriculumEvaluation::ToCsv)
      .def("__str__", &curricula::CurriculumEvaluation::BriefReport);

  m.def(
      "evaluate_curriculum",
      [](const mdp::Mdp& x, const curricula::Schedule& schedule, double alpha, const std::string& agent,
         const std::string& method, int horizon, const py::kwargs& kwargs) {
    py::dict kw(kwargs);
    curricula::CurriculumOptions o;
    o.alpha = alpha;
    o.agent.model = curricula::AgentModelFromString(agent);
    o.agent.solver.alpha = alpha;
    o.friction.method = FromString<geometry::FrictionMethod>(method);
    o.friction.horizon = horizon;
    ApplyKeywords(py::cast(&o.friction, py::return_value_policy::reference), kw);
    ApplyMaxEntKeywords(&o.agent.solver, kw);
    RejectLeftover(kw, "evaluate_curriculum");
    return Interruptible([&] { return curricula::EvaluateCurriculum(x, schedule, o); });
      },
      py::arg("mdp"), py::arg("schedule"), py::arg("alpha") = 0.2, py::arg("agent") = "lag",
      py::arg("method") = "exact", py::arg("horizon") = 2000,
      "Exact regret of the schedule under an agent model (lag, vi:M, q:ETA) and the friction's prediction "
      "(method exact or truncated with horizon T)");

  py::class_<curricula::RegretOptimalScheduleSummary>(m, "OptimalScheduleSummary")
      .def_readonly("lattice_nodes", &curricula::RegretOptimalScheduleSummary::lattice_nodes)
      .def_readonly("steps_per_node", &curricula::RegretOptimalScheduleSummary::steps_per_node)
      .def_readonly("lattice_cost", &curricula::RegretOptimalScheduleSummary::lattice_cost)
      .def_readonly("lattice_seconds", &curricula::RegretOptimalScheduleSummary::lattice_seconds)
      .def_readonly("refined", &curricula::RegretOptimalScheduleSummary::refined)
      .def_readonly("initial_exact_cost", &curricula::RegretOptimalScheduleSummary::initial_exact_cost)
      .def_readonly("refined_cost", &curricula::RegretOptimalScheduleSummary::refined_cost)
      .def_readonly("refine_iterations", &curricula::RegretOptimalScheduleSummary::refine_iterations)
      .def_readonly("cost_evaluations", &curricula::RegretOptimalScheduleSummary::cost_evaluations)
      .def_readonly("refine_message", &curricula::RegretOptimalScheduleSummary::refine_message)
      .def_readonly("refine_seconds", &curricula::RegretOptimalScheduleSummary::refine_seconds)
      .def("__str__", &curricula::RegretOptimalScheduleSummary::BriefReport);

  py::class_<curricula::RegretOptimalScheduleOptions> oo(m, "OptimalScheduleOptions", "curricula/optimal_schedule.h");
  DefKeywordInit(oo);
  oo.def_readwrite("stages", &curricula::RegretOptimalScheduleOptions::stages)
      .def_readwrite("radius", &curricula::RegretOptimalScheduleOptions::radius)
      .def_readwrite("refine", &curricula::RegretOptimalScheduleOptions::refine)
      .def_readwrite("maxent", &curricula::RegretOptimalScheduleOptions::maxent)
      .def_readwrite("function_tolerance", &curricula::RegretOptimalScheduleOptions::function_tolerance)
      .def_readwrite("gradient_tolerance", &curricula::RegretOptimalScheduleOptions::gradient_tolerance)
      .def_readwrite("parameter_tolerance", &curricula::RegretOptimalScheduleOptions::parameter_tolerance)
      .def_readwrite("max_iterations", &curricula::RegretOptimalScheduleOptions::max_iterations)
      .def_readwrite("hessian_step", &curricula::RegretOptimalScheduleOptions::hessian_step);

  m.def(
      "optimal_schedule",
      [](const mdp::Mdp& x, const py::object& field, const py::object& a, const py::object& b, int stages,
         double radius, bool refine, const py::kwargs& kwargs) {
    const geometry::MetricField& f = FieldOf(field);
    py::dict kw(kwargs);
    curricula::RegretOptimalScheduleOptions o;
    o.stages = stages;
    o.radius = radius;
    o.refine = refine;
    o.maxent.alpha = f.alpha;
    ApplyKeywords(py::cast(&o, py::return_value_policy::reference), kw);
    ApplyMaxEntKeywords(&o.maxent, kw);
    RejectLeftover(kw, "optimal_schedule");
    const Eigen::VectorXd from = ToVector(a, "start", x.num_features());
    const Eigen::VectorXd to = ToVector(b, "end", x.num_features());
    curricula::RegretOptimalScheduleSummary summary;
    const curricula::Schedule s =
        Interruptible([&] { return curricula::RegretOptimalSchedule(x, f, from, to, o, &summary); });
    return py::make_tuple(s, summary);
      },
      py::arg("mdp"), py::arg("field"), py::arg("start"), py::arg("end"), py::arg("stages") = 100,
      py::arg("radius") = 3.0, py::arg("refine") = true,
      "The lag agent's regret-optimal schedule: exact DP on the field's lattice, then (refine) Ceres off it. "
      "Keywords: RegretOptimalScheduleOptions fields (max_iterations, function_tolerance, ...). "
      "Returns (schedule, summary).");
}

}  // namespace taskgeo::python
