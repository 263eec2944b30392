#include "taskgeo/solvers/spectral.h"

#include <nlopt.hpp>

#include <cmath>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

bool SpectralOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (terms < 1) return fail("spectral: terms must be >= 1");
  if (quadrature_nodes != 0 && quadrature_nodes < terms + 2)
    return fail("spectral: quadrature_nodes must be 0 or >= terms + 2");
  try {
    if (algorithm != "auto") nlopt::opt probe(algorithm.c_str(), 1);
  } catch (const std::exception&) {
    return fail("spectral: unknown NLopt algorithm '" + algorithm + "'");
  }
  if (!(energy_tolerance > 0) || !(gradient_tolerance > 0)) return fail("spectral: tolerances must be positive");
  if (max_evaluations < 1 || restarts < 0) return fail("spectral: max_evaluations must be >= 1, restarts >= 0");
  if (output_points < 3) return fail("spectral: output_points must be >= 3");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("spectral: regularization must be >= 0");
  return true;
}

SpectralSolver::SpectralSolver(SpectralOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

namespace {

// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n).
void GaussLegendre(int n, std::vector<double>* t, std::vector<double>* w) {
  t->resize(static_cast<size_t>(n));
  w->resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    double x = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-16) break;
    }
    (*t)[static_cast<size_t>(i)] = 0.5 * (1 - x);
    (*w)[static_cast<size_t>(i)] = 1.0 / ((1 - x * x) * dp * dp);  // = 2 / ((1 - x^2) P'^2), halved for [0, 1]
  }
}

// b_m(t) = t (1 - t) T_m(2t - 1) and b_m'(t), m = 0..M-1.
void Basis(int M, double t, Eigen::VectorXd* b, Eigen::VectorXd* db) {
  const double x = 2 * t - 1, bump = t * (1 - t);
  // T_m and U_m by their recurrences; dT_m/dx = m U_{m-1}.
  std::vector<double> T(static_cast<size_t>(M) + 1), U(static_cast<size_t>(M) + 1);
  T[0] = U[0] = 1;
  if (M >= 1) {
    T[1] = x;
    U[1] = 2 * x;
  }
  for (size_t m = 2; m <= static_cast<size_t>(M); ++m) {
    T[m] = 2 * x * T[m - 1] - T[m - 2];
    U[m] = 2 * x * U[m - 1] - U[m - 2];
  }
  b->resize(M);
  db->resize(M);
  for (int m = 0; m < M; ++m) {
    const double Tm = T[static_cast<size_t>(m)], dTm = m == 0 ? 0.0 : m * U[static_cast<size_t>(m - 1)];
    (*b)[m] = bump * Tm;
    (*db)[m] = (1 - 2 * t) * Tm + bump * 2 * dTm;
  }
}

struct Objective {
  const geometry::Metric& metric;
  const Eigen::VectorXd& from;
  const Eigen::VectorXd& to;
  int M, L;
  double eps;
  std::vector<double> t, w;
  std::vector<Eigen::VectorXd> b, db;
  double last_gradient_norm = 0;

  // x holds c_{m,i} at m * L + i.
  void Curve(const std::vector<double>& x, size_t q, Eigen::VectorXd* lambda, Eigen::VectorXd* v) const {
    *lambda = from + t[q] * (to - from);
    *v = to - from;
    for (int m = 0; m < M; ++m)
      for (int i = 0; i < L; ++i) {
        (*lambda)[i] += b[q][m] * x[static_cast<size_t>(m * L + i)];
        (*v)[i] += db[q][m] * x[static_cast<size_t>(m * L + i)];
      }
  }
  double Energy(const std::vector<double>& x, std::vector<double>& grad) {
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    double E = 0;
    Eigen::VectorXd lambda, v;
    Eigen::MatrixXd g;
    std::vector<Eigen::MatrixXd> dg;
    for (size_t q = 0; q < t.size(); ++q) {
      Curve(x, q, &lambda, &v);
      // Outside the domain the energy is infinite: the line search backs off.
      if (!metric.domain().Contains(lambda)) return HUGE_VAL;
      metric.Evaluate(lambda, &g, grad.empty() ? nullptr : &dg);
      const Eigen::VectorXd gv = geometry::Regularized(g, eps) * v;
      E += w[q] * v.dot(gv);
      if (grad.empty()) continue;
      for (int i = 0; i < L; ++i) {
        const double curvature_term = v.dot(dg[static_cast<size_t>(i)] * v);
        for (int m = 0; m < M; ++m)
          grad[static_cast<size_t>(m * L + i)] += w[q] * (2 * gv[i] * db[q][m] + curvature_term * b[q][m]);
      }
    }
    if (!grad.empty()) {
      double gmax = 0;
      for (double gi : grad) gmax = std::max(gmax, std::abs(gi));
      last_gradient_norm = gmax;
    }
    return E;
  }
};

double NloptEnergy(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  return static_cast<Objective*>(data)->Energy(x, grad);
}

// One NLopt minimisation of the energy from x, started again while it stops
// on its own tolerances short of stationarity and the energy still falls
// (a fresh start drops L-BFGS's curvature memory and often goes on).
struct NloptRun {
  std::string algorithm;  // NLopt's name of it
  nlopt::result result = nlopt::FAILURE;
  std::string stop;                               // an error that ended it
  double energy = 0, energy_gradient = INFINITY;  // E, max |dE/dc| / E
  int evaluations = 0, restarts = 0;
  bool stationary = false;
};

NloptRun RunNlopt(const std::string& algorithm, const SpectralOptions& o, Objective* obj, std::vector<double>* x) {
  nlopt::opt opt(algorithm.c_str(), static_cast<unsigned>(x->size()));
  opt.set_min_objective(NloptEnergy, obj);
  opt.set_ftol_rel(o.energy_tolerance);
  opt.set_xtol_rel(1e-12);
  opt.set_maxeval(o.max_evaluations);
  NloptRun run;
  run.algorithm = opt.get_algorithm_name();
  std::vector<double> grad(x->size());
  for (double previous = INFINITY;; ++run.restarts) {
    double value = 0;
    try {
      run.result = opt.optimize(*x, value);
    } catch (const nlopt::roundoff_limited&) {
      run.result = nlopt::ROUNDOFF_LIMITED;
    } catch (const std::exception& e) {
      run.stop = e.what();
    }
    run.evaluations += opt.get_numevals();
    run.energy = obj->Energy(*x, grad);
    const bool stalled = run.result == nlopt::SUCCESS || run.result == nlopt::FTOL_REACHED ||
                         run.result == nlopt::XTOL_REACHED || run.result == nlopt::ROUNDOFF_LIMITED;
    run.energy_gradient = std::isfinite(run.energy) && run.energy > 0 ? obj->last_gradient_norm / run.energy : INFINITY;
    run.stationary = std::isfinite(run.energy) && obj->last_gradient_norm <= o.gradient_tolerance * run.energy;
    if (!run.stop.empty() || !stalled || run.stationary || run.restarts >= o.restarts || !(run.energy < previous))
      break;
    previous = run.energy;
  }
  return run;
}

}  // namespace

GeodesicResult SpectralSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                     const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const SpectralOptions& o = options_;
  const int M = o.terms, L = metric.dimension(), Q = o.quadrature_nodes ? o.quadrature_nodes : 2 * M + 16;
  Objective obj{metric, from, to, M, L, o.regularization, {}, {}, {}, {}, 0};
  GaussLegendre(Q, &obj.t, &obj.w);
  obj.b.resize(static_cast<size_t>(Q));
  obj.db.resize(static_cast<size_t>(Q));
  for (size_t q = 0; q < static_cast<size_t>(Q); ++q) Basis(M, obj.t[q], &obj.b[q], &obj.db[q]);

  std::vector<double> x(static_cast<size_t>(M * L), 0.0);
  if (initial) {
    // Least-squares fit of the initial path (at constant metric speed)
    // minus the straight line, at the quadrature nodes.
    const geometry::Path start = geometry::ReparameterizeConstantSpeed(metric, *initial, 0, o.regularization);
    Eigen::MatrixXd B(Q, M), R(Q, L);
    for (int q = 0; q < Q; ++q) {
      const double tq = obj.t[static_cast<size_t>(q)];
      B.row(q) = obj.b[static_cast<size_t>(q)].transpose();
      R.row(q) = (geometry::PathPoint(start, tq) - from - tq * (to - from)).transpose();
    }
    const Eigen::MatrixXd C = B.colPivHouseholderQr().solve(R);
    for (int m = 0; m < M; ++m)
      for (int i = 0; i < L; ++i) x[static_cast<size_t>(m * L + i)] = C(m, i);
  }

  // "auto": L-BFGS, then, if it stopped short of stationarity, LD_SLSQP
  // from the same start (on the exact grid-world metric L-BFGS stalls at a
  // relative gradient of ~9e-6 whatever M; SLSQP's dense quasi-Newton
  // reaches 1e-7 from the straight line, but stalls at 4e-7 from where
  // L-BFGS stopped).
  const bool automatic = o.algorithm == "auto";
  const std::vector<double> start = x;
  NloptRun run = RunNlopt(automatic ? "LD_LBFGS" : o.algorithm, o, &obj, &x);
  std::string switched;
  if (automatic && !run.stationary && run.stop.empty() && std::isfinite(run.energy)) {
    std::ostringstream m;
    m << "NLopt " << run.algorithm << " stopped at relative gradient " << run.energy_gradient << " after "
      << run.restarts << " restarts; then ";
    switched = m.str();
    const int used = run.evaluations;
    x = start;
    run = RunNlopt("LD_SLSQP", o, &obj, &x);
    run.evaluations += used;
  }
  const double energy = run.energy;
  const nlopt::result result = run.result;
  const std::string& stop = run.stop;

  SolverSummary s;
  s.solver = name();
  s.regularization = o.regularization;
  s.iterations = run.evaluations;
  s.tolerance = o.gradient_tolerance;
  s.residual = std::isfinite(energy) && energy > 0 ? obj.last_gradient_norm / energy : INFINITY;
  const bool stopped_on_tolerance =
      result == nlopt::SUCCESS || result == nlopt::FTOL_REACHED || result == nlopt::XTOL_REACHED;
  // NLopt's tolerances also stop a stalled line search: stationarity decides.
  s.tolerance_met = std::isfinite(energy) && (stopped_on_tolerance || result == nlopt::ROUNDOFF_LIMITED) &&
                    s.residual <= o.gradient_tolerance;
  // A run that ended (on NLopt's tolerances or its evaluation limit) short
  // of stationarity did not converge; one stopped by an error failed.
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (stop.empty() && std::isfinite(energy) ? TerminationType::kNoConvergence
                                                                           : TerminationType::kFailure);
  std::ostringstream msg;
  msg << switched << "NLopt " << run.algorithm << " result " << int(result) << " after " << run.restarts
      << " restarts, " << M << " Chebyshev terms, " << Q << " Gauss nodes, relative gradient " << s.residual;
  if (!stop.empty()) msg << "; stopped: " << stop;
  s.message = msg.str();

  geometry::Path path = geometry::StraightPath(from, to, o.output_points);
  Eigen::VectorXd bt, dbt;
  for (int k = 1; k + 1 < o.output_points; ++k) {
    const double t = path.times[k];
    Basis(M, t, &bt, &dbt);
    Eigen::VectorXd p = from + t * (to - from);
    for (int m = 0; m < M; ++m)
      for (int i = 0; i < L; ++i) p[i] += bt[m] * x[static_cast<size_t>(m * L + i)];
    path.points.row(k) = p.transpose();
  }
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
