#include "taskgeo/curricula/optimal_schedule.h"

#include <ceres/ceres.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/error.h"

namespace taskgeo::curricula {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string PointText(const Eigen::VectorXd& p) {
  std::ostringstream s;
  s.precision(12);
  for (Eigen::Index i = 0; i < p.size(); ++i) s << (i ? "," : "") << p[i];
  return s.str();
}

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

// theta* and E[phi] at the K + 1 points, with warm starts kept between calls.
class ExactBregmanChain : public ceres::FirstOrderFunction {
 public:
  ExactBregmanChain(const mdp::Mdp& mdp, const Eigen::MatrixXd& ends, int stages, double alpha,
                    const OptimalScheduleOptions& options)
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
  OptimalScheduleOptions options_;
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

bool OptimalScheduleOptions::IsValid(std::string* why) const {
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

std::string OptimalScheduleSummary::BriefReport() const {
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
                                const Eigen::VectorXd& to, const OptimalScheduleOptions& options,
                                OptimalScheduleSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "optimal schedule options");
  const geometry::GridAxes& grid = field.grid;
  const int L = grid.dimension();
  const int64_t N = grid.num_points();
  Require(N > 0 && field.gain.size() == N && field.feature_mean.rows() == N && field.feature_mean.cols() == L,
          "optimal schedule: the metric field is empty or inconsistent");
  const std::vector<int64_t> shape = grid.shape();
  std::vector<int64_t> stride(static_cast<size_t>(L), 1);
  for (int d = L - 2; d >= 0; --d) stride[static_cast<size_t>(d)] = stride[static_cast<size_t>(d) + 1] * shape[static_cast<size_t>(d) + 1];
  const std::vector<int64_t> a = NodeOf(grid, from, "from"), b = NodeOf(grid, to, "to");

  // The integer offsets within the radius, the zero step among them.
  const int r = static_cast<int>(std::floor(options.radius + 1e-12));
  std::vector<std::vector<int>> offsets;
  std::vector<int> d(static_cast<size_t>(L), -r);
  while (true) {
    double n2 = 0;
    for (int v : d) n2 += double(v) * v;
    if (n2 <= options.radius * options.radius + 1e-12) offsets.push_back(d);
    int i = L - 1;
    while (i >= 0 && d[static_cast<size_t>(i)] == r) d[static_cast<size_t>(i--)] = -r;
    if (i < 0) break;
    ++d[static_cast<size_t>(i)];
  }
  // K steps of length <= radius cover at most K * radius cells (Euclidean).
  double reach = 0;
  for (int k = 0; k < L; ++k) reach += std::pow(double(a[static_cast<size_t>(k)] - b[static_cast<size_t>(k)]), 2);
  reach = std::sqrt(reach);
  Require(reach <= options.stages * options.radius,
          "optimal schedule: 'to' (" + PointText(to) + ") is " + std::to_string(reach) + " cells from 'from', beyond " +
              std::to_string(options.stages) + " stages of radius " + std::to_string(options.radius) +
              " (raise the radius or the stages)");

  const int K = options.stages;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(static_cast<size_t>(N), inf), next(static_cast<size_t>(N));
  std::vector<int32_t> parent(static_cast<size_t>(K) * static_cast<size_t>(N), -1);
  auto flat = [&](const std::vector<int64_t>& idx) {
    int64_t f = 0;
    for (int k = 0; k < L; ++k) f += idx[static_cast<size_t>(k)] * stride[static_cast<size_t>(k)];
    return f;
  };
  cost[static_cast<size_t>(flat(a))] = 0;
  const Eigen::MatrixXd& grad = field.feature_mean;
  // Row-major copy of E[phi], so a node's gradient is contiguous.
  std::vector<double> g(static_cast<size_t>(N * L));
  for (int64_t n = 0; n < N; ++n)
    for (int k = 0; k < L; ++k) g[static_cast<size_t>(n * L + k)] = grad(n, k);
  std::vector<double> step(static_cast<size_t>(L));
  std::vector<int64_t> idx(static_cast<size_t>(L)), to_idx(static_cast<size_t>(L));
  for (int k = 1; k <= K; ++k) {
    std::fill(next.begin(), next.end(), inf);
    int32_t* par = parent.data() + static_cast<size_t>(k - 1) * static_cast<size_t>(N);
    for (int64_t m = 0; m < N; ++m) {
      const double c = cost[static_cast<size_t>(m)];
      if (c == inf) continue;
      int64_t rest = m;
      for (int q = 0; q < L; ++q) {
        idx[static_cast<size_t>(q)] = rest / stride[static_cast<size_t>(q)];
        rest %= stride[static_cast<size_t>(q)];
      }
      for (const std::vector<int>& off : offsets) {
        bool inside = true;
        for (int q = 0; q < L && inside; ++q) {
          to_idx[static_cast<size_t>(q)] = idx[static_cast<size_t>(q)] + off[static_cast<size_t>(q)];
          inside = to_idx[static_cast<size_t>(q)] >= 0 && to_idx[static_cast<size_t>(q)] < shape[static_cast<size_t>(q)];
        }
        if (!inside) continue;
        const int64_t n = flat(to_idx);
        for (int q = 0; q < L; ++q)
          step[static_cast<size_t>(q)] = grid.axes[static_cast<size_t>(q)][static_cast<size_t>(to_idx[static_cast<size_t>(q)])] -
                                         grid.axes[static_cast<size_t>(q)][static_cast<size_t>(idx[static_cast<size_t>(q)])];
        const double v = c + BregmanCost(field.gain[m], g.data() + m * L, field.gain[n], step.data(), L);
        if (v < next[static_cast<size_t>(n)]) {
          next[static_cast<size_t>(n)] = v;
          par[n] = static_cast<int32_t>(m);
        }
      }
    }
    cost.swap(next);
  }
  const int64_t end = flat(b);
  Require(cost[static_cast<size_t>(end)] < inf, "optimal schedule: 'to' (" + PointText(to) + ") is unreachable in " +
                                                   std::to_string(K) + " stages of radius " +
                                                   std::to_string(options.radius) + " (raise the radius or the stages)");
  Schedule s;
  s.kind = ScheduleKind::kOptimal;
  s.points.resize(K + 1, L);
  int64_t n = end;
  for (int k = K; k >= 0; --k) {
    s.points.row(k) = grid.Point(n).transpose();
    if (k > 0) n = parent[static_cast<size_t>(k - 1) * static_cast<size_t>(N) + static_cast<size_t>(n)];
  }
  // The exact ends, not their node coordinates.
  s.points.row(0) = from.transpose();
  s.points.row(K) = to.transpose();
  if (summary) {
    summary->lattice_nodes = static_cast<int>(N);
    summary->steps_per_node = static_cast<int>(offsets.size());
    summary->lattice_cost = cost[static_cast<size_t>(end)];
    summary->lattice_seconds = Seconds(start);
  }
  return s;
}

Schedule RefineOptimalSchedule(const mdp::Mdp& mdp, const Schedule& initial, double alpha,
                               const OptimalScheduleOptions& options, OptimalScheduleSummary* summary) {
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

Schedule OptimalSchedule(const mdp::Mdp& mdp, const geometry::MetricField& field, const Eigen::VectorXd& from,
                         const Eigen::VectorXd& to, const OptimalScheduleOptions& options,
                         OptimalScheduleSummary* summary) {
  const Schedule lattice = LatticeOptimalSchedule(field, from, to, options, summary);
  if (!options.refine) return lattice;
  // The refinement is local: it is run from the lattice schedule and from the
  // straight line, and the cheaper result is kept (off the first-order line
  // the straight line is often the better start: the lattice's whole-cell
  // steps cost more than its detour saves).
  OptimalScheduleSummary from_lattice = summary ? *summary : OptimalScheduleSummary{};
  OptimalScheduleSummary from_line = from_lattice;
  const Schedule a = RefineOptimalSchedule(mdp, lattice, field.alpha, options, &from_lattice);
  const Schedule b = RefineOptimalSchedule(mdp, LinearSchedule(from, to, options.stages), field.alpha, options,
                                           &from_line);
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
