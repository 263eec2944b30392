#include "taskgeo/solvers/relaxation.h"

#include <ceres/ceres.h>

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "common.h"
#include "discrete_energy.h"
#include "taskgeo/core/blas.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool RelaxationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (points < 3) return fail("relax: points must be >= 3");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("relax: regularization must be >= 0");
  if (!(energy_tolerance > 0) || !(gradient_tolerance > 0) || !(stationarity_tolerance > 0))
    return fail("relax: tolerances must be positive");
  if (max_iterations < 1 || newton_iterations < 0 || polish_steps < 0)
    return fail("relax: max_iterations must be >= 1, newton_iterations and polish_steps >= 0");
  if (stall_window < 1 || !(stall_decrease >= 0)) return fail("relax: stall_window must be >= 1, stall_decrease >= 0");
  if (!(newton_handover >= 0)) return fail("relax: newton_handover must be >= 0");
  if (!(length_tolerance >= 0) || !std::isfinite(length_tolerance)) return fail("relax: length_tolerance must be >= 0");
  // Two Richardson estimates need three levels: N, 2N - 1, 4N - 3.
  if (length_tolerance > 0 && max_points < 4 * points - 3)
    return fail("relax: max_points must be >= 4 points - 3 (three levels) when length_tolerance > 0");
  if (!(quadrature_tolerance > 0) || max_quadrature_depth < 0)
    return fail("relax: quadrature_tolerance must be > 0, max_quadrature_depth >= 0");
  return true;
}

RelaxationSolver::RelaxationSolver(RelaxationOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

namespace {

// The residuals of one segment, one block per quadrature node x_q = a + s_q d:
// r_q = c sqrt(w_q) A(x_q) d, A = (g + eps I)^{1/2}, d = b - a, so that
// sum_q |r_q|^2 is c^2 times the segment's integral in discrete_energy.h.
class SegmentCost : public ceres::CostFunction {
 public:
  SegmentCost(const geometry::Metric& metric, double scale, double eps, internal::SegmentRule rule)
      : metric_(metric), c_(scale), eps_(eps), L_(metric.dimension()), rule_(std::move(rule)) {
    set_num_residuals(L_ * static_cast<int>(rule_.s.size()));
    mutable_parameter_block_sizes()->assign(2, L_);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> a(parameters[0], L_), b(parameters[1], L_);
    const Eigen::VectorXd d = b - a;
    const geometry::Domain& domain = metric_.domain();
    // A step that leaves the domain is rejected; Ceres shrinks its trust region.
    if (!domain.Contains(a) || !domain.Contains(b)) return false;
    const int rows = num_residuals();
    for (size_t q = 0; q < rule_.s.size(); ++q) {
      const double s = rule_.s[q], c = c_ * std::sqrt(rule_.w[q]);
      const Eigen::Index row = static_cast<Eigen::Index>(q) * L_;
      Eigen::MatrixXd g;
      std::vector<Eigen::MatrixXd> dg;
      try {
        metric_.Evaluate(a + s * d, &g, jacobians ? &dg : nullptr);
      } catch (const Error&) {
        return false;
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(geometry::Regularized(g, eps_));
      const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
      const Eigen::MatrixXd& Q = eig.eigenvectors();
      const Eigen::MatrixXd A = Q * root.asDiagonal() * Q.transpose();
      Eigen::Map<Eigen::VectorXd>(residuals + row, L_) = c * A * d;
      if (!jacobians) continue;
      // Daleckii-Krein: dA_k = Q ((Q^T dg_k Q) o Phi) Q^T, Phi_ij = 1 / (sqrt d_i + sqrt d_j).
      Eigen::MatrixXd phi(L_, L_);
      for (int i = 0; i < L_; ++i)
        for (int j = 0; j < L_; ++j) {
          const double sum = root[i] + root[j];
          phi(i, j) = sum > 0 ? 1.0 / sum : 0.0;
        }
      Eigen::MatrixXd dA_d(L_, L_);  // column k: dA_k d
      for (int k = 0; k < L_; ++k)
        dA_d.col(k) = Q * (Q.transpose() * dg[static_cast<size_t>(k)] * Q).cwiseProduct(phi) * Q.transpose() * d;
      for (int p = 0; p < 2; ++p) {
        if (!jacobians[p]) continue;
        Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> J(jacobians[p], rows, L_);
        J.middleRows(row, L_) = c * (p == 0 ? Eigen::MatrixXd(-A + (1 - s) * dA_d) : Eigen::MatrixXd(A + s * dA_d));
      }
    }
    return true;
  }

 private:
  const geometry::Metric& metric_;
  double c_, eps_;
  int L_;
  internal::SegmentRule rule_;
};

// Ends the Gauss-Newton stage for Newton (see relaxation.h): once the
// stationarity residual, estimated from Ceres's max-norm gradient, is at
// most `near`, or once it crawls: E_N fell by less than `decrease`
// (relative) over the last `window` iterations. With bounds Ceres reports
// the projected gradient |x - P(x - grad)|, which saturates at the box's
// size however large the gradient (measured: 1.4 for a straight start
// across the grid world's wall, cost 7.7e9), so the estimate is trusted
// only below `trusted` (1 % of the smallest finite box width).
class HandOverCallback : public ceres::IterationCallback {
 public:
  HandOverCallback(int window, double decrease, double chord, double near, double trusted)
      : window_(window), decrease_(decrease), chord_(chord), near_(near), trusted_(trusted) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    costs_.push_back(summary.cost);
    const size_t n = costs_.size();
    if (!(summary.cost > 0)) return ceres::SOLVER_CONTINUE;
    // Ceres's cost is E_N / 2 and its gradient that of E_N / 2.
    if (summary.gradient_max_norm < trusted_ && summary.gradient_max_norm * chord_ / summary.cost <= near_)
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    if (n <= static_cast<size_t>(window_)) return ceres::SOLVER_CONTINUE;
    const double before = costs_[n - 1 - static_cast<size_t>(window_)];
    return before - summary.cost < decrease_ * before ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  int window_;
  double decrease_, chord_, near_, trusted_;
  std::vector<double> costs_;
};

// Stage 1 (relaxation.h): Ceres's Levenberg-Marquardt on the residuals of
// the rules in use, from the points (overwritten).
struct CeresStage {
  int iterations = 0;
  bool failed = false;
  std::string message;
};

CeresStage RunCeres(const geometry::Metric& metric, const RelaxationOptions& o,
                    const std::vector<internal::SegmentRule>& rules, double chord, Eigen::MatrixXd* points) {
  const int N = static_cast<int>(points->rows()), L = metric.dimension();
  // Ceres works on contiguous parameter blocks: one per point.
  std::vector<double> x(static_cast<size_t>(N * L));
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) x[static_cast<size_t>(k * L + i)] = (*points)(k, i);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const double scale = std::sqrt(double(N - 1));
  for (int k = 0; k + 1 < N; ++k)
    problem.AddResidualBlock(new SegmentCost(metric, scale, o.regularization, rules[static_cast<size_t>(k)]), nullptr,
                             &x[static_cast<size_t>(k * L)], &x[static_cast<size_t>((k + 1) * L)]);
  problem.SetParameterBlockConstant(&x[0]);
  problem.SetParameterBlockConstant(&x[static_cast<size_t>((N - 1) * L)]);
  const geometry::Domain& domain = metric.domain();
  for (int k = 1; k + 1 < N; ++k)
    for (int i = 0; i < L; ++i) {
      if (std::isfinite(domain.lower[i]))
        problem.SetParameterLowerBound(&x[static_cast<size_t>(k * L)], i, domain.lower[i]);
      if (std::isfinite(domain.upper[i]))
        problem.SetParameterUpperBound(&x[static_cast<size_t>(k * L)], i, domain.upper[i]);
    }

  double initial_cost = 0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr, nullptr, nullptr);
  double trusted = std::numeric_limits<double>::infinity();
  for (int i = 0; i < L; ++i)
    if (std::isfinite(domain.upper[i] - domain.lower[i]))
      trusted = std::min(trusted, 0.01 * (domain.upper[i] - domain.lower[i]));
  HandOverCallback hand_over(o.stall_window, o.stall_decrease, chord, o.newton_handover, trusted);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                                  ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                              ? ceres::SPARSE_NORMAL_CHOLESKY
                              : ceres::DENSE_QR;
  so.function_tolerance = o.energy_tolerance;
  // Ceres's cost is E_N / 2 and its gradient tolerance absolute.
  so.gradient_tolerance = o.gradient_tolerance * 2 * initial_cost;
  so.parameter_tolerance = 1e-14;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  if (o.newton_iterations > 0) so.callbacks.push_back(&hand_over);
  ceres::Solver::Summary cs;
  {
    // The normal equations are banded and tiny (2N unknowns): OpenBLAS's
    // thread pool, which SuiteSparse reaches through libblas, only spins
    // against the solve, so it runs on one thread.
    const ScopedBlasThreads single(1);
    ceres::Solve(so, &problem, &cs);
  }
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) (*points)(k, i) = x[static_cast<size_t>(k * L + i)];
  CeresStage stage;
  stage.iterations = static_cast<int>(cs.iterations.size()) - 1;
  stage.failed = cs.termination_type == ceres::FAILURE;
  std::ostringstream message;
  message << "Ceres " << ceres::LinearSolverTypeToString(so.linear_solver_type) << ": " << cs.message;
  stage.message = message.str();
  return stage;
}

// The length of the polyline through a path's points.
double PolylineLength(const geometry::Metric& metric, const geometry::Path& path, double eps) {
  geometry::Path polyline = path;
  polyline.interpolation = geometry::PathInterpolation::kLinear;
  return geometry::Length(metric, polyline, eps);
}

// One solve with N points (relaxation.h, stages 1 and 2); throws unless it converged.
GeodesicResult RelaxAt(const RelaxationOptions& o, const std::string& name, const geometry::Metric& metric,
                       const Eigen::VectorXd& from, const Eigen::VectorXd& to, const geometry::Path* initial, int N) {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  geometry::Path path = internal::StartingPath(metric, from, to, initial, N, o.regularization);

  internal::DiscreteEnergyOptions eo;
  eo.regularization = o.regularization;
  eo.quadrature_tolerance = o.quadrature_tolerance;
  eo.max_depth = o.max_quadrature_depth;
  const internal::DiscreteEnergy energy(metric, eo);
  Eigen::MatrixXd points = path.points;
  std::vector<internal::SegmentRule> rules;
  SolverSummary s;
  s.solver = name;
  s.regularization = o.regularization;
  s.tolerance = o.stationarity_tolerance;
  s.residual = energy.Residual(points, &rules);
  Require(std::isfinite(s.residual), "relax: the initial path leaves the metric's domain");
  const bool newton = o.newton_iterations > 0;
  std::ostringstream message;
  bool ceres_failed = false;
  if (!newton || s.residual > o.newton_handover) {
    const int64_t before = metric.evaluations();
    const CeresStage stage = RunCeres(metric, o, rules, (to - from).norm() / (N - 1), &points);
    ceres_failed = stage.failed;
    s.iterations = stage.iterations;
    message << stage.message << " (" << stage.iterations << " iterations, " << metric.evaluations() - before
            << " metric evaluations)";
    // Ceres may also stop on a stalled step (a tiny |cost change| after a
    // rejected step); the stationarity residual is what says it is a geodesic.
    s.residual = energy.Residual(points, &rules);
    Require(std::isfinite(s.residual), "relax: the path left the metric's domain");
  } else {
    message << "start within the Newton hand-over (stationarity " << s.residual << "): Ceres skipped";
  }
  if (s.residual > o.stationarity_tolerance && !ceres_failed && newton) {
    const int64_t before = metric.evaluations();
    const auto report = energy.Minimize(&points, &rules, o.stationarity_tolerance, o.newton_iterations);
    s.iterations += report.iterations;
    s.residual = report.residual;
    message << "; then " << report.message << " (" << metric.evaluations() - before << " metric evaluations)";
  }
  if (newton && o.polish_steps > 0 && s.residual <= o.stationarity_tolerance) {
    // The stationarity test bounds the gradient, not the length: the
    // energy's soft modes (points sliding along the path, curvature
    // ~1/N^2) leave a length error that grows like N^3 r^2 (warped flat,
    // N = 129, r = 1e-6: 3.7e-7), and a finer resampling of a converged
    // path can meet the tolerance without moving at all (grid world,
    // 4097 points from 2049). Newton converges quadratically, so a step or
    // two more reach rounding on a smooth metric; kept only if they lower
    // the residual (each accepted step lowers E_N).
    Eigen::MatrixXd polished = points;
    std::vector<internal::SegmentRule> polished_rules = rules;
    const int64_t at = metric.evaluations();
    const auto polish = energy.Minimize(&polished, &polished_rules, 1e-3 * o.stationarity_tolerance, o.polish_steps);
    // Stopped by its step limit, its residual is on the rules in use: it
    // counts only once the adaptive rules agree there (no step is taken).
    const auto checked = polish.converged ? polish : energy.Minimize(&polished, &polished_rules, polish.residual, 0);
    if (checked.converged && checked.residual < s.residual) {
      points = std::move(polished);
      s.iterations += polish.iterations;
      s.residual = checked.residual;
      message << "; polished by " << polish.iterations << " Newton steps (residual " << checked.residual << ", "
              << metric.evaluations() - at << " metric evaluations)";
    }
  }
  s.tolerance_met = s.residual <= o.stationarity_tolerance;
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (ceres_failed ? TerminationType::kFailure : TerminationType::kNoConvergence);
  s.message = message.str();
  path.points = points;
  path.times = geometry::StraightPath(from, to, N).times;
  // The cubic form through the points is O(h^4) in length on a smooth
  // metric; across a sampled wall it can overshoot into the wall, and the
  // polyline (what E_N measured) is then the shorter curve: return the shorter.
  // Next to the domain's edge the cubic may leave the domain: the polyline then.
  path.interpolation = geometry::PathInterpolation::kCubic;
  if (s.tolerance_met &&
      (!geometry::PathStaysInside(path, metric.domain()) ||
       PolylineLength(metric, path, o.regularization) < geometry::Length(metric, path, o.regularization)))
    path.interpolation = geometry::PathInterpolation::kLinear;
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
}

}  // namespace

GeodesicResult RelaxationSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                       const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const RelaxationOptions& o = options_;
  GeodesicResult result = RelaxAt(o, name(), metric, from, to, initial, o.points);
  if (!(o.length_tolerance > 0)) return result;

  // Refinement by doubling (relaxation.h): each level starts from the one
  // before, so all of them follow one local minimum, whose length then
  // converges at second order (grid world, 41 x 41: differences 1.1e-4,
  // 2.6e-5, 6.9e-6, 1.7e-6 from N = 129 to 2049); cold starts at each N can
  // land in other minima, 1e-5 apart.
  SolverSummary s;
  s.solver = name();
  s.stages.push_back(result.summary);
  // The error left after the last level, from the last two changes
  // d_k = |L_k - L_(k-1)| / L_k: if they fall geometrically with ratio q,
  // what is left is d_k q / (1 - q). q is taken as observed but at least
  // 1/4 (second order, where this is Richardson's d_k / 3); an observed
  // q >= 1 leaves the estimate infinite. Richardson's d_k / 3 alone would
  // assume second order, which a path against a sampled wall need not
  // follow (docs/solvers.md).
  double estimate = std::numeric_limits<double>::infinity(), last_change = estimate;
  auto lengths = [&] {
    std::ostringstream m;
    m.precision(12);
    for (const SolverSummary& level : s.stages) m << " " << level.length << " (N = " << level.path_points << ")";
    return m.str();
  };
  // A level returns the shorter of its cubic form and its polyline; the
  // Richardson rule compares one kind of curve, so where the choice flips
  // between levels both are measured as polylines (an upper bound: the
  // returned curve is never longer, and no curve is shorter than the geodesic).
  while (estimate > o.length_tolerance) {
    const int n = 2 * result.path.size() - 1;
    if (n > o.max_points) {
      std::ostringstream m;
      m.precision(3);
      m << "relax: the length tolerance " << o.length_tolerance << " was not met within max_points = " << o.max_points
        << " (estimated error " << estimate << "; lengths" << lengths() << ")";
      throw Error(m.str());
    }
    // The stationarity residual is the first-order change of E_N from
    // moving one point by a chord, which shrinks like (N - 1)^-2 for the
    // same continuum force: each level's tolerance shrinks with it, so that
    // a finer level cannot pass without moving (grid world, 101 x 101:
    // N = 1025 started within tolerance and matched N = 513 to 8e-9, while
    // later levels fell by 4e-6).
    RelaxationOptions level = o;
    const double ratio = double(o.points - 1) / double(n - 1);
    level.stationarity_tolerance = o.stationarity_tolerance * ratio * ratio;
    GeodesicResult finer;
    try {
      finer = RelaxAt(level, name(), metric, from, to, &result.path, n);
    } catch (const Error& e) {
      throw Error("relax: refining to the length tolerance, the level N = " + std::to_string(n) +
                  " did not converge (lengths so far" + lengths() + "): " + e.what());
    }
    const bool same_kind = finer.path.interpolation == result.path.interpolation;
    const double coarse_length =
        same_kind ? result.summary.length : PolylineLength(metric, result.path, o.regularization);
    const double fine_length = same_kind ? finer.summary.length : PolylineLength(metric, finer.path, o.regularization);
    // Floored at the rounding of the quadrature: two levels can agree to
    // the last digit, and the ratio of two changes at rounding says
    // nothing about a rate (there q is taken as 1/4).
    constexpr double kRounding = 1e-14;
    const double change = std::max(std::abs(coarse_length - fine_length) / fine_length, kRounding);
    if (std::isfinite(last_change)) {
      const double q = last_change <= 10 * kRounding ? 0.25 : std::max(0.25, change / last_change);
      estimate = q < 1 ? std::max(change * q / (1 - q), kRounding) : std::numeric_limits<double>::infinity();
    }
    last_change = change;
    s.stages.push_back(finer.summary);
    result = std::move(finer);
  }
  internal::SummarizeStages(&s);
  s.length_error = estimate;
  const SolverSummary& last = s.stages.back();
  std::ostringstream m;
  m.precision(3);
  m << "refined by doubling to N = " << last.path_points << ": estimated length error " << estimate
    << " <= " << o.length_tolerance
    << " (the last change of L times q / (1 - q), q its observed ratio to the one before, >= 1/4); "
    << "last level: " << last.message;
  s.message = m.str();
  s.metric_evaluations = metric.evaluations() - evaluations;
  s.wall_ms = clock.ms();
  return GeodesicResult{std::move(result.path), std::move(s)};
}

}  // namespace taskgeo::solvers
