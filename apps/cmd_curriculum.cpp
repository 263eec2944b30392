#include <cmath>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "env_options.h"
#include "json_output.h"
#include "smooth_options.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/curricula/optimal_schedule.h"
#include "taskgeo/curricula/regret.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/geometry/metric_sampled.h"
#include "taskgeo/solvers/registry.h"

namespace taskgeo::apps {
namespace {

struct CurriculumCli {
  std::string from = "0.0,0.8", to = "0.8,0.0";
  std::string schedule = "linear";
  std::string agent = "lag";
  int stages = 100;
  std::string metric = "exact";
  std::string field;  // a saved metric field; empty: sampled here
  std::string range = "-1:1";
  int resolution = 101;
  int threads = 0;
  // The paper's 4-neighbour lattice: on the grid world's exact field the
  // wider stencils and auto spend minutes on edges across the 1e9 wall.
  std::string geodesic_solver = "lattice";
  int stencil = 4;
  SmoothCliOptions smooth;  // --smooth, --smooth-of
  double radius = 3.0;
  bool no_refine = false;
  int refine_iterations = 60;
  std::string out;
  bool json = false;
};

// "exact" or "truncated:T".
geometry::FrictionOptions ParseMetric(const std::string& text) {
  geometry::FrictionOptions o;
  if (text == "exact") {
    o.method = geometry::FrictionMethod::kExact;
  } else if (text.rfind("truncated:", 0) == 0) {
    const double T = ParseFinite(text.substr(10), "--metric truncated:T");
    Require(T == std::floor(T) && T >= 0 && T <= 1e9, "--metric truncated:T needs a whole T >= 0, got '" + text + "'");
    o.method = geometry::FrictionMethod::kTruncated;
    o.horizon = static_cast<int>(T);
  } else {
    throw Error("unknown --metric '" + text + "' (expected exact or truncated:T)");
  }
  RequireValid(o, "--metric " + text);
  return o;
}

// A named schedule (linear, geodesic, linear-metric-speed, optimal) or a CSV file.
curricula::ScheduleKind KindOf(const CurriculumCli& c) {
  const bool named = c.schedule == "linear" || c.schedule == "geodesic" || c.schedule == "linear-metric-speed" ||
                     c.schedule == "optimal";
  if (!named)
    Require(FileExists(c.schedule), "--schedule '" + c.schedule +
                                        "' is neither linear, geodesic, linear-metric-speed, optimal nor a "
                                        "readable CSV file");
  return named ? FromString<curricula::ScheduleKind>(c.schedule) : curricula::ScheduleKind::kFile;
}

void CheckSmoothing(const CurriculumCli& c, curricula::ScheduleKind kind) {
  c.smooth.Validate();
  Require(c.smooth.sigma == 0 || kind == curricula::ScheduleKind::kGeodesic ||
              kind == curricula::ScheduleKind::kLinearMetricSpeed,
          "--smooth applies to the geodesic and linear-metric-speed schedules only");
}

bool NeedsField(curricula::ScheduleKind kind) {
  return kind == curricula::ScheduleKind::kGeodesic || kind == curricula::ScheduleKind::kLinearMetricSpeed ||
         kind == curricula::ScheduleKind::kOptimal;
}

// The field the lattice, the sampled metric and the DP work on: --field
// (checked against --alpha and --metric), or sampled here on --range.
geometry::MetricField FieldFor(const CurriculumCli& c, const mdp::Mdp& m, const EnvOptions& env,
                               const geometry::FrictionOptions& friction) {
  if (!c.field.empty()) {
    geometry::MetricField field = geometry::LoadMetricField(c.field);
    geometry::RequireFieldOfMdp(field, m, "--field " + c.field, env.Describe());
    Require(std::abs(field.alpha - env.alpha) <= 1e-12 * env.alpha, "--field " + c.field + " was computed at alpha " +
                                                                        std::to_string(field.alpha) + ", not --alpha " +
                                                                        std::to_string(env.alpha));
    Require(field.method == friction.method, "--field " + c.field + " holds the " + geometry::ToString(field.method) +
                                                 " friction, --metric asks for " + c.metric);
    return field;
  }
  const auto [lo, hi] = ParseRange(c.range, "--range");
  geometry::MetricFieldOptions fo;
  fo.maxent = env.MaxEnt();
  fo.friction = friction;
  fo.threads = c.threads;
  const geometry::GridAxes grid = Led("--range " + c.range + " --resolution " + std::to_string(c.resolution), [&] {
    return geometry::GridAxes::Uniform(m.num_features(), lo, hi, c.resolution);
  });
  return geometry::SampleMetricField(m, grid, fo);
}

// The memory and time the stages ask for, before any is allocated: every
// stage holds its lambda and outcome and solves the MDP (a MaxEnt solve, some
// hundred sweeps over the pairs); the optimal schedule's DP visits, per stage
// and lattice node, the (2 radius + 1)^L cells within its radius, and its
// refinement evaluates every stage per iteration.
void RequireCurriculumFits(const CurriculumCli& c, const mdp::Mdp& m) {
  const double K = c.stages, L = m.num_features(), pairs = m.num_pairs();
  RequireResources(K * (2 * L + 8 + pairs) * 8.0, K * pairs * 1000, "--stages " + std::to_string(c.stages));
  if (c.schedule != "optimal") return;
  const double nodes = std::pow(double(c.resolution), L);
  Require(std::isfinite(c.radius) && c.radius > 0,
          "--radius must be a finite number > 0, got " + FormatNumber(c.radius));
  RequireResources(0, K * nodes * std::pow(2 * c.radius + 1, L),
                   "--radius " + FormatNumber(c.radius) + " with --stages " + std::to_string(c.stages));
  RequireResources(0, K * pairs * 1000 * c.refine_iterations,
                   "--refine-iterations " + std::to_string(c.refine_iterations));
}

// A schedule with what made it: the report line and the JSON schedule_info.
struct MadeSchedule {
  curricula::Schedule schedule;
  nlohmann::json info;
  std::string report;
};

MadeSchedule OptimalOne(const CurriculumCli& c, const mdp::Mdp& m, const EnvOptions& env,
                        const geometry::MetricField& field, const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
  curricula::RegretOptimalScheduleOptions oo;
  oo.stages = c.stages;
  oo.radius = c.radius;
  oo.refine = !c.no_refine;
  oo.max_iterations = c.refine_iterations;
  oo.maxent = env.MaxEnt();
  curricula::RegretOptimalScheduleSummary s;
  MadeSchedule made;
  made.schedule = curricula::RegretOptimalSchedule(m, field, from, to, oo, &s);
  made.report = s.BriefReport();
  made.info = {{"lattice_cost", s.lattice_cost},
               {"lattice_nodes", s.lattice_nodes},
               {"steps_per_node", s.steps_per_node},
               {"refined", s.refined},
               {"initial_exact_cost", s.initial_exact_cost},
               {"refined_cost", s.refined_cost},
               {"refine_iterations", s.refine_iterations},
               {"refine_message", s.refine_message},
               {"refine_start", s.start},
               {"other_start_cost", s.other_start_cost},
               {"radius", c.radius}};
  return made;
}

// The route's metric: the field's, or its Gaussian-smoothed one (--smooth-of)
// (the regret and W always use the unsmoothed friction).
std::shared_ptr<geometry::SampledMetric> RouteMetric(const CurriculumCli& c, const geometry::MetricField& field) {
  return c.smooth.Apply(field, {}, "field-" + c.metric);
}

// geodesic or linear-metric-speed on the route's metric.
MadeSchedule RouteOne(const CurriculumCli& c, curricula::ScheduleKind kind, const geometry::MetricField& field,
                      const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
  const std::shared_ptr<geometry::SampledMetric> metric = RouteMetric(c, field);
  solvers::GeodesicOptions go;
  go.lattice.axes = field.grid.axes;
  go.lattice.stencil = c.stencil;
  RequireValid(go, "geodesic solver options");
  if (kind == curricula::ScheduleKind::kGeodesic)
    solvers::RequireSolveFits(c.geodesic_solver, go, field.grid.dimension());
  MadeSchedule made;
  if (kind == curricula::ScheduleKind::kGeodesic) {
    const std::string& solver = c.geodesic_solver;
    solvers::SolverSummary s;
    made.schedule = curricula::GeodesicSchedule(*metric, from, to, c.stages, solver, go, &s);
    made.report = s.BriefReport();
    made.info = {
        {"solver", solver},   {"stencil", go.lattice.stencil},      {"length", s.length},
        {"energy", s.energy}, {"regularization", s.regularization}, {"termination", solvers::ToString(s.termination)}};
  } else {
    made.schedule = curricula::LinearMetricSpeedSchedule(*metric, from, to, c.stages, go.lattice.regularization);
  }
  made.info["smooth"] = c.smooth.sigma;
  if (c.smooth.sigma > 0) made.info["smooth_of"] = c.smooth.of;
  made.info["length_on_field"] = geometry::Length(
      *metric, geometry::Path{made.schedule.points, Eigen::VectorXd::LinSpaced(made.schedule.points.rows(), 0, 1),
                              geometry::PathInterpolation::kLinear});
  return made;
}

MadeSchedule MakeSchedule(const CurriculumCli& c, curricula::ScheduleKind kind, const mdp::Mdp& m,
                          const EnvOptions& env, const geometry::MetricField& field, const Eigen::VectorXd& from,
                          const Eigen::VectorXd& to) {
  switch (kind) {
    case curricula::ScheduleKind::kLinear:
      return {curricula::LinearSchedule(from, to, c.stages), {}, {}};
    case curricula::ScheduleKind::kFile:
      return {curricula::ScheduleFromCsv(ReadFile(c.schedule), m.num_features(), c.schedule), {}, {}};
    case curricula::ScheduleKind::kOptimal:
      return OptimalOne(c, m, env, field, from, to);
    case curricula::ScheduleKind::kGeodesic:
    case curricula::ScheduleKind::kLinearMetricSpeed:
      return RouteOne(c, kind, field, from, to);
  }
  throw Error("curriculum: unhandled schedule kind " + curricula::ToString(kind));
}

void Print(const CurriculumCli& c, const EnvOptions& env, curricula::ScheduleKind kind, const Eigen::VectorXd& from,
           const Eigen::VectorXd& to, const MadeSchedule& made, const curricula::CurriculumEvaluation& ev) {
  if (!c.json) {
    if (!made.report.empty()) std::printf("%s\n", made.report.c_str());
    std::printf("%s\n", ev.BriefReport().c_str());
    if (!c.out.empty()) std::printf("wrote %s\n", c.out.c_str());
    return;
  }
  nlohmann::json regret = nlohmann::json::array(), predicted = nlohmann::json::array();
  for (const curricula::CurriculumStage& st : ev.stages) {
    regret.push_back(st.regret);
    predicted.push_back(st.predicted);
  }
  nlohmann::json j = {{"schedule", curricula::ToString(kind)},
                      {"agent", curricula::ToString(ev.model)},
                      {"stages", made.schedule.stages()},
                      {"alpha", env.alpha},
                      {"metric", c.metric},
                      {"from", ToJson(from)},
                      {"to", ToJson(to)},
                      {"cumulative_regret", ev.cumulative_regret},
                      {"predicted_excess_work", ev.predicted_excess_work},
                      {"ratio", ev.ratio},
                      {"max_residual", ev.max_residual},
                      {"wall_seconds", ev.wall_seconds},
                      {"points", ToJson(made.schedule.points)},
                      {"regret", regret},
                      {"predicted", predicted}};
  if (!made.info.is_null()) j["schedule_info"] = made.info;
  if (kind == curricula::ScheduleKind::kFile) j["schedule_file"] = c.schedule;
  if (!c.out.empty()) j["out"] = c.out;
  std::cout << j.dump(2) << "\n";
}

Registration curriculum_command(
    {"curriculum", "Exact regret of a curriculum (linear, geodesic, metric-speed, optimal or CSV) under an agent model",
     [](CLI::App& app) -> std::function<void()> {
       auto env = std::make_shared<EnvOptions>();
       auto c = std::make_shared<CurriculumCli>();
       env->Add(app);
       app.add_option("--from", c->from, "first stage lambda_0")->capture_default_str();
       app.add_option("--to", c->to, "last stage lambda_K")->capture_default_str();
       app.add_option("--schedule", c->schedule, "linear, geodesic, linear-metric-speed, optimal, or a CSV file")
           ->capture_default_str();
       app.add_option("--agent", c->agent, "agent model: lag, vi:M or q:ETA")->capture_default_str();
       app.add_option("--stages", c->stages, "K stages (K + 1 points)")->capture_default_str();
       app.add_option("--metric", c->metric, "friction metric: exact (T = infinity) or truncated:T")
           ->capture_default_str();
       app.add_option("--field", c->field, "saved metric field F.npy for geodesic / metric-speed / optimal");
       app.add_option("--range", c->range, "field grid lo:hi on every axis when no --field")->capture_default_str();
       app.add_option("--resolution", c->resolution, "field grid points per axis when no --field")
           ->capture_default_str();
       app.add_option("--threads", c->threads, "field sampling threads (0: all cores)")->capture_default_str();
       app.add_option("--geodesic-solver", c->geodesic_solver, "shooting, relax, lattice, spectral or auto")
           ->capture_default_str();
       app.add_option("--stencil", c->stencil, "lattice stencil 4, 8, 16 or 32 (the lattice stage of lattice and auto)")
           ->capture_default_str();
       c->smooth.Add(app, "geodesic / linear-metric-speed");
       app.add_option("--radius", c->radius, "optimal: lattice step radius in cells")->capture_default_str();
       app.add_flag("--no-refine", c->no_refine, "optimal: keep the lattice DP schedule");
       app.add_option("--refine-iterations", c->refine_iterations, "optimal: Ceres L-BFGS iterations")
           ->capture_default_str();
       app.add_option("--out", c->out, "per-stage CSV (written atomically)");
       app.add_flag("--json", c->json, "machine-readable output");
       return
           [=]() {
    // --out must not name an input: the MDP, a schedule CSV, or the field set read (every companion).
    std::vector<NamedPath> inputs = {{"--mdp", env->mdp_file}};
    if (FileExists(c->schedule)) inputs.push_back({"--schedule", c->schedule});
    if (!c->field.empty())
      for (const std::string& file : geometry::MetricFieldFiles(c->field, FeatureCount(c->from)))
        inputs.push_back({"--field (its field set)", file});
    RequireOutputsAreNotInputs({{"--out", c->out}}, inputs);
    const mdp::Mdp m = env->Build();
    const Eigen::VectorXd from = ParseLambda(c->from, m, "--from"), to = ParseLambda(c->to, m, "--to");
    Require(c->stages >= 1, "--stages must be >= 1, got " + std::to_string(c->stages));
    RequireCurriculumFits(*c, m);
    curricula::CurriculumOptions co;
    co.alpha = env->alpha;
    co.agent.model = curricula::AgentModelFromString(c->agent);
    co.agent.solver = env->MaxEnt();
    co.friction = ParseMetric(c->metric);
    const curricula::ScheduleKind kind = KindOf(*c);
    CheckSmoothing(*c, kind);
    // Otherwise the field would be ignored unread (another MDP's field included).
    Require(c->field.empty() || NeedsField(kind), "--field '" + c->field +
                                                      "' is used by the geodesic, linear-metric-speed and optimal "
                                                      "schedules only, not --schedule " +
                                                      c->schedule);
    const geometry::MetricField field = NeedsField(kind) ? FieldFor(*c, m, *env, co.friction) : geometry::MetricField{};
    const MadeSchedule made = MakeSchedule(*c, kind, m, *env, field, from, to);
    const curricula::CurriculumEvaluation ev = curricula::EvaluateCurriculum(m, made.schedule, co);
    if (!c->out.empty()) WriteFileAtomically(c->out, ev.ToCsv());
    Print(*c, *env, kind, from, to, made, ev);
           };
     }});

}  // namespace
}  // namespace taskgeo::apps
