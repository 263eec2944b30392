#include "taskgeo/curricula/optimal_schedule.h"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/layered_path.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::curricula {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string PointText(const Eigen::VectorXd& p) { return FormatVector(p, 12, ","); }

// Index of p on each axis, or throws: the DP's ends must be lattice nodes.
std::vector<int64_t> NodeOf(const geometry::GridAxes& grid, const Eigen::VectorXd& p, const std::string& what) {
  Require(p.size() == grid.dimension(), "optimal schedule: " + what + " has " + std::to_string(p.size()) +
                                            " entries, the field " + std::to_string(grid.dimension()) + " axes");
  std::vector<int64_t> index(static_cast<size_t>(grid.dimension()));
  for (int d = 0; d < grid.dimension(); ++d) {
    const std::vector<double>& axis = grid.axes[static_cast<size_t>(d)];
    const double cell = axis.size() > 1 ? (axis.back() - axis.front()) / double(axis.size() - 1) : 1.0;
    size_t best = 0;
    for (size_t i = 1; i < axis.size(); ++i)
      if (std::abs(axis[i] - p[d]) < std::abs(axis[best] - p[d])) best = i;
    Require(std::abs(axis[best] - p[d]) <= 1e-9 * cell,
            "optimal schedule: " + what + " (" + PointText(p) + ") is not a node of the field's grid (axis " +
                std::to_string(d + 1) + ", nearest node " + std::to_string(axis[best]) + ")");
    index[static_cast<size_t>(d)] = static_cast<int64_t>(best);
  }
  return index;
}

// The integer offsets d with |d|_2 <= radius (in cells), the zero step among them.
std::vector<std::vector<int>> LatticeOffsets(int L, double radius) {
  const int r = static_cast<int>(std::floor(radius + 1e-12));
  std::vector<std::vector<int>> offsets;
  std::vector<int> d(static_cast<size_t>(L), -r);
  while (true) {
    double n2 = 0;
    for (int v : d) n2 += double(v) * v;
    if (n2 <= radius * radius + 1e-12) offsets.push_back(d);
    int i = L - 1;
    while (i >= 0 && d[static_cast<size_t>(i)] == r) d[static_cast<size_t>(i--)] = -r;
    if (i < 0) break;
    ++d[static_cast<size_t>(i)];
  }
  return offsets;
}

// K steps of length <= radius cover at most K * radius cells (Euclidean).
void RequireWithinReach(const std::vector<int64_t>& a, const std::vector<int64_t>& b, const Eigen::VectorXd& to,
                        const RegretOptimalScheduleOptions& options) {
  double reach = 0;
  for (size_t k = 0; k < a.size(); ++k) reach += std::pow(double(a[k] - b[k]), 2);
  reach = std::sqrt(reach);
  Require(reach <= options.stages * options.radius,
          "optimal schedule: 'to' (" + PointText(to) + ") is " + std::to_string(reach) + " cells from 'from', beyond " +
              std::to_string(options.stages) + " stages of radius " + std::to_string(options.radius) +
              " (raise the radius or the stages)");
}

// The field's grid as a graph: node m joins every node m + d, d a lattice
// offset inside the grid, at the Bregman cost of the step from the field's
// gains and E[phi].
class LatticeGraph {
 public:
  LatticeGraph(const geometry::MetricField& field, std::vector<std::vector<int>> offsets)
      : field_(field), L_(field.grid.dimension()), shape_(field.grid.shape()), offsets_(std::move(offsets)) {
    stride_.assign(static_cast<size_t>(L_), 1);
    for (int d = L_ - 2; d >= 0; --d)
      stride_[static_cast<size_t>(d)] = stride_[static_cast<size_t>(d) + 1] * shape_[static_cast<size_t>(d) + 1];
    // Row-major copy of E[phi], so a node's gradient is contiguous.
    const int64_t N = field.grid.num_points();
    g_.resize(static_cast<size_t>(N * L_));
    for (int64_t n = 0; n < N; ++n)
      for (int k = 0; k < L_; ++k) g_[static_cast<size_t>(n * L_ + k)] = field.feature_mean(n, k);
    idx_.resize(static_cast<size_t>(L_));
    to_idx_.resize(static_cast<size_t>(L_));
    step_.resize(static_cast<size_t>(L_));
  }

  const std::vector<std::vector<int>>& offsets() const { return offsets_; }

  int64_t Flat(const std::vector<int64_t>& idx) const {
    int64_t f = 0;
    for (int k = 0; k < L_; ++k) f += idx[static_cast<size_t>(k)] * stride_[static_cast<size_t>(k)];
    return f;
  }

  template <class Visit>
  void ForEachEdge(int64_t m, Visit& visit) const {
    const std::vector<std::vector<double>>& axes = field_.grid.axes;
    int64_t rest = m;
    for (int q = 0; q < L_; ++q) {
      idx_[static_cast<size_t>(q)] = rest / stride_[static_cast<size_t>(q)];
      rest %= stride_[static_cast<size_t>(q)];
    }
    for (const std::vector<int>& off : offsets_) {
      bool inside = true;
      for (int q = 0; q < L_ && inside; ++q) {
        to_idx_[static_cast<size_t>(q)] = idx_[static_cast<size_t>(q)] + off[static_cast<size_t>(q)];
        inside =
            to_idx_[static_cast<size_t>(q)] >= 0 && to_idx_[static_cast<size_t>(q)] < shape_[static_cast<size_t>(q)];
      }
      if (!inside) continue;
      const int64_t n = Flat(to_idx_);
      for (int q = 0; q < L_; ++q)
        step_[static_cast<size_t>(q)] =
            axes[static_cast<size_t>(q)][static_cast<size_t>(to_idx_[static_cast<size_t>(q)])] -
            axes[static_cast<size_t>(q)][static_cast<size_t>(idx_[static_cast<size_t>(q)])];
      visit(n, BregmanCost(field_.gain[m], g_.data() + m * L_, field_.gain[n], step_.data(), L_));
    }
  }

 private:
  const geometry::MetricField& field_;
  int L_;
  std::vector<int64_t> shape_, stride_;
  std::vector<std::vector<int>> offsets_;
  std::vector<double> g_;
  mutable std::vector<int64_t> idx_, to_idx_;  // scratch of ForEachEdge
  mutable std::vector<double> step_;
};

// The schedule through the path's nodes, with the exact ends (not their node
// coordinates).
Schedule ScheduleThrough(const geometry::GridAxes& grid, const LayeredPath& path, const Eigen::VectorXd& from,
                         const Eigen::VectorXd& to) {
  const int K = static_cast<int>(path.nodes.size()) - 1;
  Schedule s;
  s.kind = ScheduleKind::kOptimal;
  s.points.resize(K + 1, grid.dimension());
  for (int k = 0; k <= K; ++k) s.points.row(k) = grid.Point(path.nodes[static_cast<size_t>(k)]).transpose();
  s.points.row(0) = from.transpose();
  s.points.row(K) = to.transpose();
  return s;
}

// theta* and E[phi] at the K + 1 points, with warm starts kept between calls.
class ExactBregmanChain : public ceres::FirstOrderFunction {
 public:
  ExactBregmanChain(const mdp::Mdp& mdp, const Eigen::MatrixXd& ends, int stages, double alpha,
                    const RegretOptimalScheduleOptions& options)
      : mdp_(mdp), ends_(ends), K_(stages), L_(static_cast<int>(ends.cols())), options_(options) {
    maxent_ = options.maxent;
    maxent_.alpha = alpha;
    bias_.resize(static_cast<size_t>(K_) + 1);
  }

  int NumParameters() const override { return (K_ - 1) * L_; }

  Eigen::MatrixXd Points(const double* x) const {
    Eigen::MatrixXd p(K_ + 1, L_);
    p.row(0) = ends_.row(0);
    p.row(K_) = ends_.row(1);
    for (int k = 1; k < K_; ++k)
      for (int d = 0; d < L_; ++d) p(k, d) = x[(k - 1) * L_ + d];
    return p;
  }

  bool Evaluate(const double* x, double* cost, double* gradient) const override {
    ++evaluations_;
    const Eigen::MatrixXd p = Points(x);
    std::vector<double> gain(static_cast<size_t>(K_) + 1);
    Eigen::MatrixXd grad(K_ + 1, L_);
    try {
      for (int k = 0; k <= K_; ++k) {
        const mdp::MaxEntSolution s = Solve(p.row(k).transpose(), static_cast<size_t>(k));
        gain[static_cast<size_t>(k)] = s.gain;
        grad.row(k) = s.feature_mean.transpose();
      }
      double c = 0;
      for (int k = 1; k <= K_; ++k) {
        const Eigen::VectorXd step = (p.row(k) - p.row(k - 1)).transpose();
        const Eigen::VectorXd g = grad.row(k - 1).transpose();
        c += BregmanCost(gain[static_cast<size_t>(k) - 1], g.data(), gain[static_cast<size_t>(k)], step.data(), L_);
      }
      *cost = c;
      if (gradient) {
        // dC/dlambda_j = E[phi](lambda_j) - E[phi](lambda_{j-1}) - H(lambda_j) (lambda_{j+1} - lambda_j).
        for (int j = 1; j < K_; ++j) {
          Eigen::VectorXd gj = (grad.row(j) - grad.row(j - 1)).transpose();
          const Eigen::VectorXd next = (p.row(j + 1) - p.row(j)).transpose();
          const double n = next.norm();
          if (n > 0) {
            const Eigen::VectorXd u = next / n, at = p.row(j).transpose();
            const double h = options_.hessian_step;
            const Eigen::VectorXd plus = Solve(at + h * u, static_cast<size_t>(j)).feature_mean;
            const Eigen::VectorXd minus = Solve(at - h * u, static_cast<size_t>(j)).feature_mean;
            gj -= (plus - minus) * (n / (2 * h));
          }
          for (int d = 0; d < L_; ++d) gradient[(j - 1) * L_ + d] = gj[d];
        }
      }
    } catch (const Error&) {
      return false;  // an unconverged solve: Ceres shortens the step
    }
    return true;
  }

  int evaluations() const { return evaluations_; }

 private:
  mdp::MaxEntSolution Solve(const Eigen::VectorXd& lambda, size_t k) const {
    mdp::MaxEntOptions o = maxent_;
    o.initial_bias = bias_[k];
    mdp::MaxEntSolution s = mdp::SolveMaxEnt(mdp_, lambda, o);
    bias_[k] = s.bias;
    return s;
  }

  const mdp::Mdp& mdp_;
  Eigen::MatrixXd ends_;
  int K_, L_;
  RegretOptimalScheduleOptions options_;
  mdp::MaxEntOptions maxent_;
  mutable std::vector<Eigen::VectorXd> bias_;
  mutable int evaluations_ = 0;
};

}  // namespace

double BregmanCost(double gain_from, const double* grad_from, double gain_to, const double* step, int dimension) {
  double linear = 0;
  for (int d = 0; d < dimension; ++d) linear += step[d] * grad_from[d];
  return gain_to - gain_from - linear;
}

bool RegretOptimalScheduleOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (stages < 1) return fail("stages must be >= 1, got " + std::to_string(stages));
  if (!(std::isfinite(radius) && radius >= 1 && radius <= 50))
    return fail("radius must lie in [1, 50] lattice cells, got " + std::to_string(radius));
  if (!(function_tolerance >= 0 && gradient_tolerance >= 0 && parameter_tolerance >= 0))
    return fail("the refinement tolerances must be >= 0");
  if (max_iterations < 0) return fail("max_iterations must be >= 0, got " + std::to_string(max_iterations));
  if (!(std::isfinite(hessian_step) && hessian_step > 0))
    return fail("hessian_step must be finite and > 0, got " + std::to_string(hessian_step));
  mdp::MaxEntOptions m = maxent;
  m.alpha = 1.0;  // the field's alpha is used
  return m.IsValid(why);
}

std::string RegretOptimalScheduleSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(10);
  s << "lattice DP: " << lattice_nodes << " nodes x " << steps_per_node << " steps, cost " << lattice_cost << " ("
    << lattice_seconds << " s)";
  if (refine_iterations > 0 || !refine_message.empty())
    s << "; refinement: exact cost " << initial_exact_cost << " -> " << refined_cost << " in " << refine_iterations
      << " iterations, " << cost_evaluations << " evaluations, " << refine_seconds << " s ("
      << (refined ? "kept" : "not lower, start kept") << "; " << refine_message << ")";
  if (!start.empty()) s << "; from the " << start << " (the other start: " << other_start_cost << ")";
  return s.str();
}

Schedule LatticeOptimalSchedule(const geometry::MetricField& field, const Eigen::VectorXd& from,
                                const Eigen::VectorXd& to, const RegretOptimalScheduleOptions& options,
                                RegretOptimalScheduleSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "optimal schedule options");
  const geometry::GridAxes& grid = field.grid;
  const int64_t N = grid.num_points();
  Require(N > 0 && field.gain.size() == N && field.feature_mean.rows() == N &&
              field.feature_mean.cols() == grid.dimension(),
          "optimal schedule: the metric field is empty or inconsistent");
  // The DP's regret weights are read at every node: a failed one is unknown, not a number.
  geometry::RequireNoFailedPoints(field, "optimal schedule");
  const LatticeGraph graph(field, LatticeOffsets(grid.dimension(), options.radius));
  const std::vector<int64_t> a = NodeOf(grid, from, "from"), b = NodeOf(grid, to, "to");
  RequireWithinReach(a, b, to, options);
  const LayeredPath path = ShortestLayeredPath(N, options.stages, graph.Flat(a), graph.Flat(b),
                                               [&](int64_t m, auto visit) { graph.ForEachEdge(m, visit); });
  Require(path.cost < std::numeric_limits<double>::infinity(),
          "optimal schedule: 'to' (" + PointText(to) + ") is unreachable in " + std::to_string(options.stages) +
              " stages of radius " + std::to_string(options.radius) + " (raise the radius or the stages)");
  Schedule s = ScheduleThrough(grid, path, from, to);
  if (summary) {
    summary->lattice_nodes = static_cast<int>(N);
    summary->steps_per_node = static_cast<int>(graph.offsets().size());
    summary->lattice_cost = path.cost;
    summary->lattice_seconds = Seconds(start);
  }
  return s;
}

Schedule RefineOptimalSchedule(const mdp::Mdp& mdp, const Schedule& initial, double alpha,
                               const RegretOptimalScheduleOptions& options, RegretOptimalScheduleSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "optimal schedule options");
  RequireValid(initial, "optimal schedule: the initial schedule");
  Require(initial.dimension() == mdp.num_features(), "optimal schedule: the schedule's dimension " +
                                                         std::to_string(initial.dimension()) + " is not the MDP's " +
                                                         std::to_string(mdp.num_features()));
  const int K = initial.stages(), L = initial.dimension();
  Eigen::MatrixXd ends(2, L);
  ends.row(0) = initial.points.row(0);
  ends.row(1) = initial.points.row(K);
  if (K < 2) {
    if (summary) summary->refine_message = "no interior points";
    return initial;
  }
  std::vector<double> x(static_cast<size_t>((K - 1) * L));
  for (int k = 1; k < K; ++k)
    for (int d = 0; d < L; ++d) x[static_cast<size_t>((k - 1) * L + d)] = initial.points(k, d);
  auto* chain = new ExactBregmanChain(mdp, ends, K, alpha, options);
  ceres::GradientProblem problem(chain);  // takes ownership
  double initial_cost = 0;
  Require(chain->Evaluate(x.data(), &initial_cost, nullptr),
          "optimal schedule: a MaxEnt solve failed on the initial schedule");
  ceres::GradientProblemSolver::Options o;
  o.line_search_direction_type = ceres::LBFGS;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.gradient_tolerance = options.gradient_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  o.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary cs;
  ceres::Solve(o, problem, x.data(), &cs);
  double final_cost = initial_cost;
  Require(chain->Evaluate(x.data(), &final_cost, nullptr),
          "optimal schedule: a MaxEnt solve failed on the refined schedule");
  Schedule s = initial;
  const bool better = final_cost < initial_cost;
  if (better) s.points = chain->Points(x.data());
  if (summary) {
    summary->refined = better;
    summary->initial_exact_cost = initial_cost;
    summary->refined_cost = better ? final_cost : initial_cost;
    summary->refine_iterations = static_cast<int>(cs.iterations.size());
    summary->cost_evaluations = chain->evaluations();
    summary->refine_message = cs.message;
    summary->refine_seconds = Seconds(start);
  }
  return s;
}

Schedule RegretOptimalSchedule(const mdp::Mdp& mdp, const geometry::MetricField& field, const Eigen::VectorXd& from,
                               const Eigen::VectorXd& to, const RegretOptimalScheduleOptions& options,
                               RegretOptimalScheduleSummary* summary) {
  // The refinement evaluates the regret on mdp: the field must be of the same MDP.
  geometry::RequireFieldOfMdp(field, mdp, "regret-optimal schedule: the field");
  // The DP visits (2 radius + 1)^L moves per node and stage; the refinement
  // evaluates the regret (every stage's MaxEnt solve) per iteration (the
  // CLI's --radius and --refine-iterations estimates).
  const double K = options.stages, L = field.grid.dimension(), pairs = mdp.num_pairs();
  Require(std::isfinite(options.radius) && options.radius > 0,
          "regret-optimal schedule: radius must be a finite number > 0, got " + FormatNumber(options.radius));
  RequireResources(K * (2 * L + 8) * 8.0, K * double(field.grid.num_points()) * std::pow(2 * options.radius + 1, L),
                   "regret-optimal schedule: radius " + FormatNumber(options.radius) + " with stages " +
                       std::to_string(options.stages));
  if (options.refine)
    RequireResources(0, K * pairs * 1000 * options.max_iterations,
                     "regret-optimal schedule: max_iterations " + std::to_string(options.max_iterations));
  const Schedule lattice = LatticeOptimalSchedule(field, from, to, options, summary);
  if (!options.refine) return lattice;
  // The refinement is local: it is run from the lattice schedule and from the
  // straight line, and the cheaper result is kept (off the first-order line
  // the straight line is often the better start: the lattice's whole-cell
  // steps cost more than its detour saves).
  RegretOptimalScheduleSummary from_lattice = summary ? *summary : RegretOptimalScheduleSummary{};
  RegretOptimalScheduleSummary from_line = from_lattice;
  const Schedule a = RefineOptimalSchedule(mdp, lattice, field.alpha, options, &from_lattice);
  const Schedule b =
      RefineOptimalSchedule(mdp, LinearSchedule(from, to, options.stages), field.alpha, options, &from_line);
  const bool line = from_line.refined_cost < from_lattice.refined_cost;
  if (summary) {
    *summary = line ? from_line : from_lattice;
    summary->start = line ? "straight line" : "lattice";
    summary->other_start_cost = line ? from_lattice.refined_cost : from_line.refined_cost;
  }
  Schedule out = line ? b : a;
  out.kind = lattice.kind;
  return out;
}

}  // namespace taskgeo::curricula
