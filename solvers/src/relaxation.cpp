#include "taskgeo/solvers/relaxation.h"

#include <ceres/ceres.h>

#include <cmath>
#include <sstream>

#include "common.h"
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
  if (max_iterations < 1) return fail("relax: max_iterations must be >= 1");
  return true;
}

RelaxationSolver::RelaxationSolver(RelaxationOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

namespace {

// r = c A(m) (b - a), A = (g(m) + eps I)^{1/2}, m = (a + b) / 2.
class SegmentCost : public ceres::CostFunction {
 public:
  SegmentCost(const geometry::Metric& metric, double scale, double eps)
      : metric_(metric), c_(scale), eps_(eps), L_(metric.dimension()) {
    set_num_residuals(L_);
    mutable_parameter_block_sizes()->assign(2, L_);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> a(parameters[0], L_), b(parameters[1], L_);
    const Eigen::VectorXd m = 0.5 * (a + b), d = b - a;
    const geometry::Domain& domain = metric_.domain();
    // A step that leaves the domain is rejected; Ceres shrinks its trust region.
    if (!domain.Contains(a) || !domain.Contains(b) || !domain.Contains(m)) return false;
    Eigen::MatrixXd g;
    std::vector<Eigen::MatrixXd> dg;
    try {
      metric_.Evaluate(m, &g, jacobians ? &dg : nullptr);
    } catch (const Error&) {
      return false;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(geometry::Regularized(g, eps_));
    const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::MatrixXd& Q = eig.eigenvectors();
    const Eigen::MatrixXd A = Q * root.asDiagonal() * Q.transpose();
    Eigen::Map<Eigen::VectorXd>(residuals, L_) = c_ * A * d;
    if (!jacobians) return true;
    // Daleckii-Krein: dA_k = Q ((Q^T dg_k Q) o Phi) Q^T, Phi_ij = 1 / (sqrt d_i + sqrt d_j).
    Eigen::MatrixXd phi(L_, L_);
    for (int i = 0; i < L_; ++i)
      for (int j = 0; j < L_; ++j) {
        const double s = root[i] + root[j];
        phi(i, j) = s > 0 ? 1.0 / s : 0.0;
      }
    Eigen::MatrixXd half(L_, L_);  // column k: 0.5 dA_k d
    for (int k = 0; k < L_; ++k) {
      const Eigen::MatrixXd dA = Q * (Q.transpose() * dg[static_cast<size_t>(k)] * Q).cwiseProduct(phi) * Q.transpose();
      half.col(k) = 0.5 * dA * d;
    }
    for (int p = 0; p < 2; ++p) {
      if (!jacobians[p]) continue;
      Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> J(jacobians[p], L_, L_);
      J = c_ * ((p == 0 ? -A : A) + half);
    }
    return true;
  }

 private:
  const geometry::Metric& metric_;
  double c_, eps_;
  int L_;
};

}  // namespace

GeodesicResult RelaxationSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                       const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const RelaxationOptions& o = options_;
  const int N = o.points, L = metric.dimension();
  geometry::Path path = internal::StartingPath(metric, from, to, initial, N, o.regularization);
  // Ceres works on contiguous parameter blocks: one per point.
  std::vector<double> x(static_cast<size_t>(N * L));
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) x[static_cast<size_t>(k * L + i)] = path.points(k, i);

  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const double scale = std::sqrt(double(N - 1));
  for (int k = 0; k + 1 < N; ++k)
    problem.AddResidualBlock(new SegmentCost(metric, scale, o.regularization), nullptr, &x[static_cast<size_t>(k * L)],
                             &x[static_cast<size_t>((k + 1) * L)]);
  problem.SetParameterBlockConstant(&x[0]);
  problem.SetParameterBlockConstant(&x[static_cast<size_t>((N - 1) * L)]);
  const geometry::Domain& domain = metric.domain();
  for (int k = 1; k + 1 < N; ++k)
    for (int i = 0; i < L; ++i) {
      if (std::isfinite(domain.lower[i])) problem.SetParameterLowerBound(&x[static_cast<size_t>(k * L)], i, domain.lower[i]);
      if (std::isfinite(domain.upper[i])) problem.SetParameterUpperBound(&x[static_cast<size_t>(k * L)], i, domain.upper[i]);
    }

  double initial_cost = 0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr, nullptr, nullptr);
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
  ceres::Solver::Summary cs;
  ceres::Solve(so, &problem, &cs);

  SolverSummary s;
  s.solver = name();
  s.regularization = o.regularization;
  s.iterations = static_cast<int>(cs.iterations.size()) - 1;
  s.tolerance = o.stationarity_tolerance;
  // Ceres may also stop on a stalled step (a tiny |cost change| after a
  // rejected step); the stationarity residual is what says it is a geodesic.
  double cost = 0;
  std::vector<double> gradient;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, &gradient, nullptr);
  double gmax = 0;
  for (int k = 1, j = 0; k + 1 < N; ++k)
    for (int i = 0; i < L; ++i, ++j) {
      const double xi = x[static_cast<size_t>(k * L + i)], gi = gradient[static_cast<size_t>(j)];
      const bool at_lower = std::isfinite(domain.lower[i]) && xi <= domain.lower[i] && gi > 0;
      const bool at_upper = std::isfinite(domain.upper[i]) && xi >= domain.upper[i] && gi < 0;
      if (!at_lower && !at_upper) gmax = std::max(gmax, std::abs(gi));
    }
  // Ceres's gradient is that of E_N / 2.
  s.residual = cost > 0 ? 2 * gmax * ((to - from).norm() / (N - 1)) / (2 * cost) : 0.0;
  s.tolerance_met = cs.termination_type == ceres::CONVERGENCE && s.residual <= o.stationarity_tolerance;
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (cs.termination_type == ceres::FAILURE ? TerminationType::kFailure
                                                                           : TerminationType::kNoConvergence);
  s.message = std::string("Ceres ") + ceres::LinearSolverTypeToString(so.linear_solver_type) + ": " + cs.message;
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) path.points(k, i) = x[static_cast<size_t>(k * L + i)];
  path.times = geometry::StraightPath(from, to, N).times;
  path.interpolation = geometry::PathInterpolation::kCubic;
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
