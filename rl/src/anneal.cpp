#include "taskgeo/rl/anneal.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/layered_path.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/core/roots.h"
#include "taskgeo/geometry/friction.h"

namespace taskgeo::rl {

using mdp::MaxEntSolution;
using mdp::Mdp;

TemperaturePoint ExactTemperaturePoint(const Mdp& mdp, const Eigen::VectorXd& reward, double beta,
                                       const mdp::MaxEntOptions& solver, bool with_friction,
                                       const Eigen::VectorXd& warm_bias) {
  Require(std::isfinite(beta) && beta > 0, "temperature point: beta must be positive, got " + std::to_string(beta));
  mdp::MaxEntOptions so = solver;
  so.alpha = 1.0 / beta;
  if (warm_bias.size()) so.initial_bias = warm_bias;
  TemperaturePoint p;
  p.beta = beta;
  p.solution = mdp::SolveMaxEntForReward(mdp, reward, so);
  const MaxEntSolution& sol = p.solution;
  p.gain = sol.gain;
  p.scaled_gain = beta * sol.gain;
  p.reward_rate = sol.pair_distribution.dot(reward);
  p.entropy_rate = beta * (sol.gain - p.reward_rate);
  p.residual = sol.residual;
  // h_r: the differential value of r alone under pi*, from the solve's own
  // chain reduction; then A_r and theta_s'' = E_rho[A_r^2].
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::VectorXd r_pi = Eigen::VectorXd::Zero(S);
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) r_pi[s] += sol.policy(s, a) * reward[mdp.Pair(s, a)];
  const Eigen::VectorXd h_r = sol.chain->SolvePoisson((r_pi.array() - p.reward_rate).matrix()).col(0);
  const Eigen::VectorXd q_r = reward + mdp::ExpectNext(mdp, h_r);
  double curvature = 0;
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) {
      const double adv = q_r[mdp.Pair(s, a)] - p.reward_rate - h_r[s];
      curvature += sol.pair_distribution[mdp.Pair(s, a)] * adv * adv;
    }
  p.curvature = curvature;
  if (with_friction) {
    const geometry::FrictionTensor z = geometry::IntegratedCorrelation(mdp, sol, reward);
    p.friction = z.zeta(0, 0);
    p.variance = z.covariance(0, 0);
    p.two_sided = 2 * p.friction - p.variance;
  }
  return p;
}

double LagStepRegret(const TemperaturePoint& a, const TemperaturePoint& b) {
  return (b.scaled_gain - a.scaled_gain - (b.beta - a.beta) * a.reward_rate) / b.beta;
}

bool OptimalLagScheduleOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (grid_points < 3) return fail("grid_points must be >= 3, got " + std::to_string(grid_points));
  if (placement_points < 2) return fail("placement_points must be >= 2, got " + std::to_string(placement_points));
  if (!(refine_tolerance > 0)) return fail("refine_tolerance must be positive");
  if (refine_max_iterations < 1) return fail("refine_max_iterations must be >= 1");
  return true;
}

std::string OptimalLagScheduleResult::BriefReport() const {
  std::ostringstream s;
  s.precision(12);
  s << "optimal lag schedule: " << betas.size() - 1 << " steps, grid (" << grid_points << " nodes) regret "
    << grid_regret << ", refined regret " << regret << " after " << newton_iterations
    << " Newton iterations (decrement " << newton_decrement << "), " << solves << " exact solves";
  return s.str();
}

namespace {

// Exact points at arbitrary betas, each solve warm-started from the bias of
// the nearest point already known.
class PointCache {
 public:
  PointCache(const Mdp& mdp, const Eigen::VectorXd& reward, const mdp::MaxEntOptions& solver)
      : mdp_(mdp), reward_(reward), solver_(solver) {}
  TemperaturePoint At(double beta, const TemperaturePoint* near) {
    ++solves_;
    return ExactTemperaturePoint(mdp_, reward_, beta, solver_, false, near ? near->solution.bias : Eigen::VectorXd());
  }
  int solves() const { return solves_; }

 private:
  const Mdp& mdp_;
  const Eigen::VectorXd& reward_;
  mdp::MaxEntOptions solver_;
  int solves_ = 0;
};

// Partial derivatives of c(a, b) = D / b, D = theta(b) - theta(a) - (b - a) theta'(a).
struct StepDerivatives {
  double c, da, db, daa, dab, dbb;
};
StepDerivatives Derivatives(const TemperaturePoint& a, const TemperaturePoint& b, double third_a) {
  StepDerivatives d;
  const double D = b.scaled_gain - a.scaled_gain - (b.beta - a.beta) * a.reward_rate, B = b.beta;
  const double diff = b.reward_rate - a.reward_rate, gap = b.beta - a.beta;
  d.c = D / B;
  d.da = -gap * a.curvature / B;
  d.db = diff / B - D / (B * B);
  d.daa = (a.curvature - gap * third_a) / B;
  d.dab = -a.curvature * a.beta / (B * B);
  d.dbb = b.curvature / B - 2 * diff / (B * B) + 2 * D / (B * B * B);
  return d;
}

// Solves the symmetric tridiagonal system (diag, off) x = rhs; false if a
// pivot is not positive (the matrix is not positive definite).
bool SolveTridiagonal(std::vector<double> diag, const std::vector<double>& off, std::vector<double>& x) {
  const size_t n = diag.size();
  std::vector<double> c(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) {
      const double l = off[i - 1] / diag[i - 1];
      diag[i] -= l * off[i - 1];
      x[i] -= l * x[i - 1];
    }
    if (!(diag[i] > 0)) return false;
  }
  for (size_t i = n; i-- > 0;) {
    if (i + 1 < n) x[i] -= off[i] * x[i + 1];
    x[i] /= diag[i];
  }
  return true;
}

// Grid placement from a few log-uniform points: half the nodes uniform in
// the bregman arc length (where the optimum for many steps is equispaced),
// half in log beta (so no region is left bare where theta_s'' is small).
std::vector<TemperaturePoint> PlaceGrid(PointCache& cache, double beta0, double beta_final,
                                        const OptimalLagScheduleOptions& options) {
  const int P = options.placement_points;
  std::vector<TemperaturePoint> coarse;
  for (int i = 0; i < P; ++i) {
    const double b = beta0 * std::pow(beta_final / beta0, double(i) / (P - 1));
    coarse.push_back(cache.At(i == P - 1 ? beta_final : b, coarse.empty() ? nullptr : &coarse.back()));
  }
  std::vector<double> arc(static_cast<size_t>(P), 0.0), logs(static_cast<size_t>(P), 0.0);
  for (int i = 1; i < P; ++i) {
    const TemperaturePoint &u = coarse[size_t(i - 1)], &v = coarse[size_t(i)];
    arc[size_t(i)] = arc[size_t(i - 1)] +
                     0.5 * (v.beta - u.beta) * (std::sqrt(u.curvature / u.beta) + std::sqrt(v.curvature / v.beta));
    logs[size_t(i)] = std::log(v.beta / beta0);
  }
  const double arc_total = arc.back(), log_total = logs.back();
  std::vector<double> quantile(static_cast<size_t>(P));
  for (int i = 0; i < P; ++i)
    quantile[size_t(i)] = arc_total > 0 ? 0.5 * arc[size_t(i)] / arc_total + 0.5 * logs[size_t(i)] / log_total
                                        : logs[size_t(i)] / log_total;
  const int G = options.grid_points;
  std::vector<TemperaturePoint> nodes;
  nodes.reserve(size_t(G));
  for (int j = 0; j < G; ++j) {
    const double q = double(j) / (G - 1);
    const size_t i = std::min<size_t>(
        size_t(P - 2), size_t(std::upper_bound(quantile.begin(), quantile.end(), q) - quantile.begin() - 1));
    const double f = (q - quantile[i]) / (quantile[i + 1] - quantile[i]);
    const double b = j == 0       ? beta0
                     : j == G - 1 ? beta_final
                                  : coarse[i].beta + f * (coarse[i + 1].beta - coarse[i].beta);
    nodes.push_back(cache.At(b, nodes.empty() ? &coarse[0] : &nodes.back()));
  }
  return nodes;
}

// The shortest path in `steps` steps from the first node to the last; any
// node may follow any node.
LayeredPath GridOptimum(const std::vector<TemperaturePoint>& nodes, int steps) {
  const size_t G = nodes.size();
  std::vector<double> C(G * G);
  for (size_t i = 0; i < G; ++i)
    for (size_t j = 0; j < G; ++j) C[i * G + j] = LagStepRegret(nodes[i], nodes[j]);
  return ShortestLayeredPath(int64_t(G), steps, 0, int64_t(G) - 1, [&](int64_t i, auto visit) {
    const double* row = &C[size_t(i) * G];
    for (size_t j = 0; j < G; ++j) visit(int64_t(j), row[j]);
  });
}

// theta_s''' at a beta, linear between the nodes' differences of theta_s''
// (for the Hessian only).
class ThirdDerivative {
 public:
  explicit ThirdDerivative(const std::vector<TemperaturePoint>& nodes) {
    const int G = static_cast<int>(nodes.size());
    for (const TemperaturePoint& p : nodes) beta_.push_back(p.beta);
    for (int j = 0; j < G; ++j) {
      const int l = std::max(0, j - 1), r = std::min(G - 1, j + 1);
      third_.push_back((nodes[size_t(r)].curvature - nodes[size_t(l)].curvature) /
                       (beta_[size_t(r)] - beta_[size_t(l)]));
    }
  }
  double operator()(double b) const {
    const size_t G = beta_.size();
    const size_t i = std::min<size_t>(
        G - 2, size_t(std::max<long>(0, long(std::upper_bound(beta_.begin(), beta_.end(), b) - beta_.begin()) - 1)));
    const double f = std::clamp((b - beta_[i]) / (beta_[i + 1] - beta_[i]), 0.0, 1.0);
    return third_[i] + f * (third_[i + 1] - third_[i]);
  }

 private:
  std::vector<double> beta_, third_;
};

double CumulativeLagRegret(const std::vector<TemperaturePoint>& p) {
  double F = 0;
  for (size_t k = 1; k < p.size(); ++k) F += LagStepRegret(p[k - 1], p[k]);
  return F;
}

// Gradient and tridiagonal Hessian of the cumulative regret in the free
// values x_1 .. x_{S-1}.
struct NewtonSystem {
  std::vector<double> g, diag, off;
};
NewtonSystem Linearize(const std::vector<TemperaturePoint>& x, const ThirdDerivative& third) {
  const int steps = static_cast<int>(x.size()) - 1, n = steps - 1;
  NewtonSystem sys{std::vector<double>(size_t(n), 0.0), std::vector<double>(size_t(n), 0.0),
                   std::vector<double>(size_t(std::max(0, n - 1)), 0.0)};
  for (int k = 1; k <= steps; ++k) {
    const StepDerivatives d = Derivatives(x[size_t(k - 1)], x[size_t(k)], third(x[size_t(k - 1)].beta));
    const int a = k - 2, b = k - 1;  // free indices of x_{k-1}, x_k
    if (a >= 0) {
      sys.g[size_t(a)] += d.da;
      sys.diag[size_t(a)] += d.daa;
    }
    if (b < n) {
      sys.g[size_t(b)] += d.db;
      sys.diag[size_t(b)] += d.dbb;
    }
    if (a >= 0 && b < n) sys.off[size_t(a)] += d.dab;
  }
  return sys;
}

// The Newton step -H^{-1} g, the diagonal damped (1e-8 max|H_ii|, then 4x
// per try) until the system is positive definite.
std::vector<double> DampedNewtonStep(const NewtonSystem& sys) {
  double damping = 0, scale = 0;
  for (double v : sys.diag) scale = std::max(scale, std::abs(v));
  for (int tries = 0;; ++tries) {
    std::vector<double> step = sys.g;
    for (double& v : step) v = -v;
    std::vector<double> damped = sys.diag;
    for (double& v : damped) v += damping;
    if (SolveTridiagonal(damped, sys.off, step)) return step;
    Require(tries < 60, "optimal schedule: no positive-definite damping of the Newton system");
    damping = damping == 0 ? 1e-8 * scale : 4 * damping;
  }
}

// Backtracking from t = 1, halving: accepts x + t step when every beta stays
// positive and F(x + t step) < F and F(x + t step) <= F - 1e-4 t decrement
// (Armijo); false when no t > 1e-12 does.
bool LineSearch(PointCache& cache, const std::vector<double>& step, double decrement, std::vector<TemperaturePoint>& x,
                double& F) {
  const size_t n = step.size();
  for (double t = 1; t > 1e-12; t *= 0.5) {
    std::vector<TemperaturePoint> trial = x;
    bool positive = true;
    for (size_t j = 0; j < n && positive; ++j) {
      const double b = x[j + 1].beta + t * step[j];
      if (!(b > 0))
        positive = false;
      else
        trial[j + 1] = cache.At(b, &x[j + 1]);
    }
    if (!positive) continue;
    const double Ft = CumulativeLagRegret(trial);
    if (Ft < F && Ft <= F - 1e-4 * t * decrement) {
      x = std::move(trial);
      F = Ft;
      return true;
    }
  }
  return false;
}

// Newton on the free stage values until the stopping rule of
// OptimalLagScheduleOptions; x and F are updated in place.
void RefineByNewton(PointCache& cache, const ThirdDerivative& third, const OptimalLagScheduleOptions& options,
                    std::vector<TemperaturePoint>& x, double& F, OptimalLagScheduleResult& out) {
  for (int it = 0; it < options.refine_max_iterations; ++it) {
    const NewtonSystem sys = Linearize(x, third);
    const std::vector<double> step = DampedNewtonStep(sys);
    double decrement = 0;
    for (size_t j = 0; j < step.size(); ++j) decrement -= sys.g[j] * step[j];
    out.newton_decrement = decrement;
    if (decrement <= options.refine_tolerance * F) return;
    ++out.newton_iterations;
    if (LineSearch(cache, step, decrement, x, F)) continue;
    // No strict descent: the gradient is at the rounding level of the
    // cost (F carries ~1e-13 relative rounding from the cancellation in
    // each Bregman term); accepted only while the decrement is that small.
    Require(decrement <= 1e-8 * F, "optimal schedule: Newton line search failed with decrement " +
                                       std::to_string(decrement) + " (cumulative regret " + std::to_string(F) + ")");
    return;
  }
  throw Error("optimal schedule: refinement did not meet -g.d <= " + std::to_string(options.refine_tolerance) +
              " F after " + std::to_string(options.refine_max_iterations) + " iterations (decrement " +
              std::to_string(out.newton_decrement) + ")");
}

}  // namespace

OptimalLagScheduleResult OptimalLagSchedule(const Mdp& mdp, const Eigen::VectorXd& reward, double beta0,
                                            double beta_final, int steps, const mdp::MaxEntOptions& solver,
                                            const OptimalLagScheduleOptions& options) {
  RequireValid(options, "optimal schedule options");
  Require(std::isfinite(beta0) && beta0 > 0 && std::isfinite(beta_final) && beta_final > beta0,
          "optimal schedule: needs 0 < beta0 < beta_final (cooling), got beta0 " + std::to_string(beta0) +
              ", beta_final " + std::to_string(beta_final));
  Require(steps >= 1, "optimal schedule: steps must be >= 1, got " + std::to_string(steps));
  PointCache cache(mdp, reward, solver);
  const std::vector<TemperaturePoint> nodes = PlaceGrid(cache, beta0, beta_final, options);
  const LayeredPath path = GridOptimum(nodes, steps);
  OptimalLagScheduleResult out;
  out.grid_points = options.grid_points;
  out.grid_regret = path.cost;
  std::vector<TemperaturePoint> x;
  for (int64_t idx : path.nodes) x.push_back(nodes[size_t(idx)]);
  double F = CumulativeLagRegret(x);
  if (options.refine && steps >= 2) RefineByNewton(cache, ThirdDerivative(nodes), options, x, F, out);
  out.regret = F;
  for (const TemperaturePoint& p : x) out.betas.push_back(p.beta);
  out.solves = cache.solves();
  return out;
}

bool AnnealOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(alpha0) && alpha0 > 0)) return fail("alpha0 must be positive, got " + std::to_string(alpha0));
  if (!(std::isfinite(alpha_final) && alpha_final > 0 && alpha_final < alpha0))
    return fail("alpha_final must lie in (0, alpha0 = " + std::to_string(alpha0) + "), got " +
                std::to_string(alpha_final));
  if (steps < 1) return fail("steps S must be >= 1, got " + std::to_string(steps));
  if (!AnnealRuns(schedule)) return fail("schedule const never reaches alpha_final");
  if (!(std::isfinite(eps) && eps >= 0)) return fail("eps must be >= 0, got " + std::to_string(eps));
  if (friction == FrictionSource::kSampled && samples < 16)
    return fail("samples N must be >= 16, got " + std::to_string(samples));
  if (!(sokal_c > 0)) return fail("sokal_c must be positive, got " + std::to_string(sokal_c));
  if (!(calibration_tolerance > 0) || calibration_max_iterations < 1)
    return fail("calibration tolerance and iterations must be positive");
  if (!optimal.IsValid(why) || !agent.IsValid(why)) return false;
  mdp::MaxEntOptions s = solver;
  s.alpha = alpha0;
  return s.IsValid(why);
}

std::string AnnealResult::BriefReport() const {
  std::ostringstream s;
  s.precision(10);
  s << "anneal " << ToString(options.schedule);
  if (options.schedule == TemperatureSchedule::kMew)
    s << "/" << ToString(options.convention) << " (" << ToString(options.friction) << " friction, eta " << speed << ")";
  if (options.schedule == TemperatureSchedule::kEntropyTarget)
    s << " (target entropy " << target_entropy << ", learning rate " << speed << ")";
  s << ": alpha " << options.alpha0 << " -> " << final_alpha << " in " << options.steps << " steps, agent "
    << curricula::ToString(options.agent) << ", cumulative regret " << cumulative_regret << " (" << wall_seconds
    << " s)";
  return s.str();
}

namespace {

// Finds u with f(u) = 0 for an increasing f, starting from u0 with the
// bracket grown by `stride`; f may return +infinity for "certainly above".
// Illinois regula falsi inside the bracket, bisection where a side is
// infinite. Stops when |f| <= tolerance, or when the bracket is narrower
// than 1e-13 |u| + 1e-300 (f jumps there: sampled friction), returning the
// side with the smaller finite |f|.
template <class F>
double FindRoot(F f, double u0, double stride, double tolerance, int max_iterations, int& trials,
                const std::string& what) {
  auto eval = [&](double u) {
    Require(++trials <= max_iterations,
            what + ": calibration did not converge in " + std::to_string(max_iterations) + " trials");
    return f(u);
  };
  double ua = u0, fa = eval(u0);
  if (std::abs(fa) <= tolerance) return ua;
  double ub = ua, fb = fa;
  while ((fa < 0) == (fb < 0)) {
    ub = ua;
    fb = fa;
    ua += fa < 0 ? stride : -stride;
    fa = eval(ua);
    if (std::abs(fa) <= tolerance) return ua;
  }
  if (ua > ub) {
    std::swap(ua, ub);
    std::swap(fa, fb);
  }
  return IllinoisRoot(eval, ua, ub, fa, fb, tolerance, 1e-13, 1e-300);
}

std::vector<double> Alphas(const std::vector<double>& betas) {
  std::vector<double> a;
  for (double b : betas) a.push_back(1.0 / b);
  return a;
}

// linear-beta and exp: the online scheduler's S updates.
std::vector<double> ProgrammedAlphas(const AnnealOptions& options) {
  TemperatureOptions t;
  t.mode = options.schedule;
  t.alpha0 = options.alpha0;
  t.alpha_final = options.alpha_final;
  t.total_steps = options.steps;
  auto scheduler = MakeTemperatureScheduler(t);
  std::vector<double> alphas{scheduler->alpha()};
  for (int k = 1; k <= options.steps; ++k) alphas.push_back(scheduler->Update({}).alpha);
  return alphas;
}

// The friction the MEW scheduler sees at beta (stage k): exact, or the FFT
// estimate from N fresh rewards of pi*(beta); with the exact point, whose
// bias warm-starts the next stage's solve.
class MewFriction {
 public:
  MewFriction(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options)
      : mdp_(mdp), reward_(reward), options_(options), estimator_(FrictionOptions{options.window, options.sokal_c}) {}
  std::pair<RewardFriction, TemperaturePoint> At(double beta, int k, const TemperaturePoint* near) {
    const bool exact = options_.friction == FrictionSource::kExact;
    TemperaturePoint p = ExactTemperaturePoint(mdp_, reward_, beta, options_.solver, exact,
                                               near ? near->solution.bias : Eigen::VectorXd());
    RewardFriction f;
    if (exact) {
      f.one_sided = p.friction;
      f.two_sided = p.two_sided;
      f.variance = p.variance;
    } else {
      const std::vector<double> r = SampleRewardSeries(mdp_, p.solution.policy, p.solution.pair_distribution, reward_,
                                                       options_.samples, options_.seed + uint64_t(k));
      f = estimator_.Estimate(r.data(), options_.samples);
    }
    return {f, std::move(p)};
  }

 private:
  const Mdp& mdp_;
  const Eigen::VectorXd& reward_;
  const AnnealOptions& options_;
  RewardFrictionEstimator estimator_;
};

// One MEW run at speed eta; incomplete when it passes beta_final before stage S.
struct MewTrial {
  std::vector<double> betas, friction, stderr_;
  bool complete = true;
};
MewTrial RunMew(MewFriction& friction, const AnnealOptions& options, double eta) {
  const double beta_final = 1.0 / options.alpha_final;
  TemperatureOptions t;
  t.alpha0 = options.alpha0;
  t.convention = options.convention;
  t.eta = eta;
  t.eps = options.eps;
  // The tabular experiments take every step the rule gives (the published
  // tables; exact friction has no error bar): no hold, no cap.
  t.hold_unresolved = false;
  t.max_relative_step = 0;
  MewScheduler scheduler(t);
  MewTrial trial;
  trial.betas.push_back(1.0 / options.alpha0);
  TemperaturePoint last;
  for (int k = 1; k <= options.steps; ++k) {
    auto [f, p] = friction.At(trial.betas.back(), k, k > 1 ? &last : nullptr);
    last = std::move(p);
    scheduler.Step(f);
    trial.betas.push_back(scheduler.beta());
    trial.friction.push_back(f.one_sided);
    trial.stderr_.push_back(f.standard_error);
    if (k < options.steps && scheduler.beta() > beta_final * (1 + 1e-6)) {
      trial.complete = false;  // beta_S can only be larger
      break;
    }
  }
  return trial;
}

// The first guess of eta: the continuous geodesic's speed, length / S, from
// the exact metric density of the convention at a few points.
double GeodesicSpeed(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options) {
  const double beta0 = 1.0 / options.alpha0, beta_final = 1.0 / options.alpha_final;
  const int P = 9;
  double length = 0, prev_density = 0, prev_beta = 0;
  TemperaturePoint near;
  for (int i = 0; i < P; ++i) {
    const double b = beta0 * std::pow(beta_final / beta0, double(i) / (P - 1));
    near = ExactTemperaturePoint(mdp, reward, b, options.solver, true, i ? near.solution.bias : Eigen::VectorXd());
    const double z = std::max(near.friction, 0.0) + options.eps, s2 = std::max(near.two_sided, 0.0) + options.eps;
    double density = 0;
    switch (options.convention) {
      case MewConvention::kText:
        density = std::sqrt(z);
        break;
      case MewConvention::kAlgorithm1:
        density = b * std::sqrt(z);
        break;
      case MewConvention::kReferenceCode:
        density = std::sqrt(std::max(b * near.friction, 1e-3));
        break;
      case MewConvention::kBregman:
        density = std::sqrt(s2 / b);
        break;
    }
    if (i) length += 0.5 * (b - prev_beta) * (density + prev_density);
    prev_density = density;
    prev_beta = b;
  }
  return std::max(length, 1e-300) / options.steps;
}

// mew: eta calibrated (log eta by FindRoot) so that beta_S = beta_final.
std::vector<double> CalibratedMewAlphas(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options,
                                        AnnealResult& res) {
  const double beta_final = 1.0 / options.alpha_final;
  MewFriction friction(mdp, reward, options);
  MewTrial best;
  auto mismatch = [&](double u) {
    best = RunMew(friction, options, std::exp(u));
    if (!best.complete) return std::numeric_limits<double>::infinity();
    return std::log(best.betas.back() / beta_final);
  };
  const double u =
      FindRoot(mismatch, std::log(GeodesicSpeed(mdp, reward, options)), std::log(2.0), options.calibration_tolerance,
               options.calibration_max_iterations, res.calibration_trials, "mew");
  res.speed = std::exp(u);
  best = RunMew(friction, options, res.speed);
  res.calibration_mismatch = best.complete ? best.betas.back() / beta_final - 1 : INFINITY;
  Require(best.complete, "mew: the calibrated speed overshoots alpha_final before stage S");
  best.betas.back() = beta_final;
  res.friction = best.friction;
  if (options.friction == FrictionSource::kSampled) res.friction_stderr = best.stderr_;
  return Alphas(best.betas);
}

// entropy-target: the controller's fixed point is alpha_final when its
// target is the entropy rate of pi*(alpha_final); the learning rate is the
// one with which it first reaches alpha_final at stage S.
std::vector<double> CalibratedEntropyTargetAlphas(const Mdp& mdp, const Eigen::VectorXd& reward,
                                                  const AnnealOptions& options, const curricula::AgentOptions& agent,
                                                  AnnealResult& res) {
  const int S = options.steps;
  res.target_entropy =
      ExactTemperaturePoint(mdp, reward, 1.0 / options.alpha_final, options.solver, false).entropy_rate;
  std::vector<double> trial_alphas;
  auto f = [&](double u) {
    TemperatureOptions t;
    t.mode = TemperatureSchedule::kEntropyTarget;
    t.alpha0 = options.alpha0;
    t.target_entropy = res.target_entropy;
    t.learning_rate = std::exp(u);
    auto scheduler = MakeTemperatureScheduler(t);
    curricula::AgentTracker tracker(mdp, agent);
    trial_alphas = {options.alpha0};
    double entropy = tracker.Advance({reward, options.alpha0}).entropy_rate;
    for (int k = 1; k <= S; ++k) {
      SchedulerInput in;
      in.mean_log_pi = -entropy;
      trial_alphas.push_back(scheduler->Update(in).alpha);
      // A rate that passes alpha_final before stage S overshoots: the root
      // lies at smaller rates (and the exact solves need not go below
      // alpha_final).
      if (k < S && trial_alphas.back() < options.alpha_final * (1 - 1e-6))
        return std::numeric_limits<double>::infinity();
      if (k < S) entropy = tracker.Advance({reward, trial_alphas.back()}).entropy_rate;
    }
    return std::log(options.alpha0 / trial_alphas.back()) - std::log(options.alpha0 / options.alpha_final);
  };
  // From below, so the root found is the smallest rate that arrives.
  const double u0 = std::log(0.25 * std::log(options.alpha0 / options.alpha_final) / S);
  const double u = FindRoot(f, u0, std::log(2.0), options.calibration_tolerance, options.calibration_max_iterations,
                            res.calibration_trials, "entropy-target");
  const double mismatch = f(u);
  Require(std::isfinite(mismatch), "entropy-target: the calibrated rate passes alpha_final before stage S");
  res.speed = std::exp(u);
  res.calibration_mismatch = std::exp(mismatch) - 1;
  trial_alphas.back() = options.alpha_final;
  return trial_alphas;
}

// The S + 1 stage temperatures of the schedule (the last not yet pinned).
std::vector<double> ScheduleAlphas(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options,
                                   const curricula::AgentOptions& agent, AnnealResult& res) {
  switch (options.schedule) {
    case TemperatureSchedule::kLinearBeta:
    case TemperatureSchedule::kExponential:
      return ProgrammedAlphas(options);
    case TemperatureSchedule::kOptimal:
      res.optimal = OptimalLagSchedule(mdp, reward, 1.0 / options.alpha0, 1.0 / options.alpha_final, options.steps,
                                       options.solver, options.optimal);
      return Alphas(res.optimal.betas);
    case TemperatureSchedule::kMew:
      return CalibratedMewAlphas(mdp, reward, options, res);
    case TemperatureSchedule::kEntropyTarget:
      return CalibratedEntropyTargetAlphas(mdp, reward, options, agent, res);
    case TemperatureSchedule::kConstant:
      break;  // refused by IsValid
  }
  throw Error("anneal: schedule " + ToString(options.schedule) + " does not anneal");
}

}  // namespace

AnnealResult RunAnnealing(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "anneal options");
  Require(reward.size() == mdp.num_pairs() && reward.allFinite(), "anneal: reward must be finite with S*A entries");
  // Every stage solves the MDP and keeps its outcome; the optimal schedule's
  // DP spans grid_points^2 per stage (the CLI's --steps and --grid-points estimates).
  const double stages = options.steps, pairs = mdp.num_pairs();
  RequireResources(stages * (pairs + 16) * 8.0, stages * pairs * 1000,
                   "anneal: steps " + std::to_string(options.steps));
  RequireResources(0, stages * double(options.optimal.grid_points) * options.optimal.grid_points,
                   "anneal: grid_points " + std::to_string(options.optimal.grid_points) + " with steps " +
                       std::to_string(options.steps));
  AnnealResult res;
  res.options = options;
  curricula::AgentOptions agent;
  agent.model = options.agent;
  agent.solver = options.solver;
  std::vector<double> alphas = ScheduleAlphas(mdp, reward, options, agent, res);
  alphas.back() = options.alpha_final;
  res.alphas = alphas;
  res.run = curricula::RunAgent(mdp, curricula::TemperatureStages(reward, alphas), agent);
  res.cumulative_regret = res.run.cumulative_regret;
  res.final_alpha = alphas.back();
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace taskgeo::rl
