#include "taskgeo/rl/anneal.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/error.h"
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

bool OptimalScheduleOptions::IsValid(std::string* why) const {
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

std::string OptimalSchedule::BriefReport() const {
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
    return ExactTemperaturePoint(mdp_, reward_, beta, solver_, false,
                                 near ? near->solution.bias : Eigen::VectorXd());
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

}  // namespace

OptimalSchedule OptimalLagSchedule(const Mdp& mdp, const Eigen::VectorXd& reward, double beta0, double beta_final,
                                   int steps, const mdp::MaxEntOptions& solver, const OptimalScheduleOptions& options) {
  RequireValid(options, "optimal schedule options");
  Require(std::isfinite(beta0) && beta0 > 0 && std::isfinite(beta_final) && beta_final > beta0,
          "optimal schedule: needs 0 < beta0 < beta_final (cooling), got beta0 " + std::to_string(beta0) +
              ", beta_final " + std::to_string(beta_final));
  Require(steps >= 1, "optimal schedule: steps must be >= 1, got " + std::to_string(steps));
  PointCache cache(mdp, reward, solver);

  // Grid placement from a few log-uniform points: half the nodes uniform in
  // the bregman arc length (where the optimum for many steps is equispaced),
  // half in log beta (so no region is left bare where theta_s'' is small).
  const int P = options.placement_points;
  std::vector<TemperaturePoint> coarse;
  for (int i = 0; i < P; ++i) {
    const double b = beta0 * std::pow(beta_final / beta0, double(i) / (P - 1));
    coarse.push_back(cache.At(i == P - 1 ? beta_final : b, coarse.empty() ? nullptr : &coarse.back()));
  }
  std::vector<double> arc(static_cast<size_t>(P), 0.0), logs(static_cast<size_t>(P), 0.0);
  for (int i = 1; i < P; ++i) {
    const TemperaturePoint &u = coarse[size_t(i - 1)], &v = coarse[size_t(i)];
    arc[size_t(i)] = arc[size_t(i - 1)] + 0.5 * (v.beta - u.beta) *
                                              (std::sqrt(u.curvature / u.beta) + std::sqrt(v.curvature / v.beta));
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
    const size_t i = std::min<size_t>(size_t(P - 2), size_t(std::upper_bound(quantile.begin(), quantile.end(), q) -
                                                             quantile.begin() - 1));
    const double f = (q - quantile[i]) / (quantile[i + 1] - quantile[i]);
    const double b = j == 0 ? beta0 : j == G - 1 ? beta_final : coarse[i].beta + f * (coarse[i + 1].beta - coarse[i].beta);
    nodes.push_back(cache.At(b, nodes.empty() ? &coarse[0] : &nodes.back()));
  }

  // Shortest path: layer k holds the best cost of reaching each node in k
  // steps from node 0; any node may follow any node.
  const size_t nodes_count = static_cast<size_t>(G);
  std::vector<double> cost(nodes_count, std::numeric_limits<double>::infinity()), next(nodes_count);
  std::vector<std::vector<int>> from(size_t(steps), std::vector<int>(size_t(G), -1));
  std::vector<double> C(size_t(G) * size_t(G));
  for (int i = 0; i < G; ++i)
    for (int j = 0; j < G; ++j) C[size_t(i) * size_t(G) + size_t(j)] = LagStepRegret(nodes[size_t(i)], nodes[size_t(j)]);
  cost[0] = 0;
  for (int k = 0; k < steps; ++k) {
    std::fill(next.begin(), next.end(), std::numeric_limits<double>::infinity());
    for (int i = 0; i < G; ++i) {
      if (!std::isfinite(cost[size_t(i)])) continue;
      const double* row = &C[size_t(i) * size_t(G)];
      for (int j = 0; j < G; ++j) {
        const double v = cost[size_t(i)] + row[j];
        if (v < next[size_t(j)]) {
          next[size_t(j)] = v;
          from[size_t(k)][size_t(j)] = i;
        }
      }
    }
    cost.swap(next);
  }
  OptimalSchedule out;
  out.grid_points = G;
  out.grid_regret = cost[size_t(G - 1)];
  std::vector<int> path(size_t(steps) + 1);
  path[size_t(steps)] = G - 1;
  for (int k = steps; k > 0; --k) path[size_t(k - 1)] = from[size_t(k - 1)][size_t(path[size_t(k)])];
  std::vector<TemperaturePoint> x;
  for (int idx : path) x.push_back(nodes[size_t(idx)]);

  // theta_s''' at the nodes by differences of theta_s'', for the Hessian only.
  std::vector<double> node_beta(nodes_count), third(nodes_count);
  for (int j = 0; j < G; ++j) node_beta[size_t(j)] = nodes[size_t(j)].beta;
  for (int j = 0; j < G; ++j) {
    const int l = std::max(0, j - 1), r = std::min(G - 1, j + 1);
    third[size_t(j)] = (nodes[size_t(r)].curvature - nodes[size_t(l)].curvature) / (node_beta[size_t(r)] - node_beta[size_t(l)]);
  }
  auto third_at = [&](double b) {
    const size_t i = std::min<size_t>(size_t(G - 2), size_t(std::max<long>(
        0, long(std::upper_bound(node_beta.begin(), node_beta.end(), b) - node_beta.begin()) - 1)));
    const double f = std::clamp((b - node_beta[i]) / (node_beta[i + 1] - node_beta[i]), 0.0, 1.0);
    return third[i] + f * (third[i + 1] - third[i]);
  };
  auto total = [&](const std::vector<TemperaturePoint>& p) {
    double F = 0;
    for (int k = 1; k <= steps; ++k) F += LagStepRegret(p[size_t(k - 1)], p[size_t(k)]);
    return F;
  };
  double F = total(x);
  if (options.refine && steps >= 2) {
    const int n = steps - 1;  // free values x_1 .. x_{S-1}
    bool converged = false;
    for (int it = 0; it < options.refine_max_iterations; ++it) {
      std::vector<double> g(size_t(n), 0.0), diag(size_t(n), 0.0), off(size_t(std::max(0, n - 1)), 0.0);
      for (int k = 1; k <= steps; ++k) {
        const StepDerivatives d = Derivatives(x[size_t(k - 1)], x[size_t(k)], third_at(x[size_t(k - 1)].beta));
        const int a = k - 2, b = k - 1;  // free indices of x_{k-1}, x_k
        if (a >= 0) {
          g[size_t(a)] += d.da;
          diag[size_t(a)] += d.daa;
        }
        if (b < n) {
          g[size_t(b)] += d.db;
          diag[size_t(b)] += d.dbb;
        }
        if (a >= 0 && b < n) off[size_t(a)] += d.dab;
      }
      std::vector<double> step;
      double damping = 0, scale = 0;
      for (double v : diag) scale = std::max(scale, std::abs(v));
      for (int tries = 0;; ++tries) {
        step = g;
        for (double& v : step) v = -v;
        std::vector<double> damped = diag;
        for (double& v : damped) v += damping;
        if (SolveTridiagonal(damped, off, step)) break;
        Require(tries < 60, "optimal schedule: no positive-definite damping of the Newton system");
        damping = damping == 0 ? 1e-8 * scale : 4 * damping;
      }
      double decrement = 0;
      for (int j = 0; j < n; ++j) decrement -= g[size_t(j)] * step[size_t(j)];
      out.newton_decrement = decrement;
      if (decrement <= options.refine_tolerance * F) {
        converged = true;
        break;
      }
      ++out.newton_iterations;
      bool accepted = false;
      for (double t = 1; t > 1e-12; t *= 0.5) {
        std::vector<TemperaturePoint> trial = x;
        bool positive = true;
        for (int j = 0; j < n && positive; ++j) {
          const double b = x[size_t(j + 1)].beta + t * step[size_t(j)];
          if (!(b > 0)) positive = false;
          else trial[size_t(j + 1)] = cache.At(b, &x[size_t(j + 1)]);
        }
        if (!positive) continue;
        const double Ft = total(trial);
        if (Ft < F && Ft <= F - 1e-4 * t * decrement) {
          x = std::move(trial);
          F = Ft;
          accepted = true;
          break;
        }
      }
      if (!accepted) {
        // No strict descent: the gradient is at the rounding level of the
        // cost (F carries ~1e-13 relative rounding from the cancellation in
        // each Bregman term); accepted only while the decrement is that small.
        Require(decrement <= 1e-8 * F,
                "optimal schedule: Newton line search failed with decrement " + std::to_string(decrement) +
                    " (cumulative regret " + std::to_string(F) + ")");
        converged = true;
        break;
      }
    }
    Require(converged, "optimal schedule: refinement did not meet -g.d <= " + std::to_string(options.refine_tolerance) +
                           " F after " + std::to_string(options.refine_max_iterations) + " iterations (decrement " +
                           std::to_string(out.newton_decrement) + ")");
  }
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
    return fail("alpha_final must lie in (0, alpha0 = " + std::to_string(alpha0) + "), got " + std::to_string(alpha_final));
  if (steps < 1) return fail("steps S must be >= 1, got " + std::to_string(steps));
  if (schedule == TemperatureSchedule::kConstant) return fail("schedule const never reaches alpha_final");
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
    Require(++trials <= max_iterations, what + ": calibration did not converge in " + std::to_string(max_iterations) +
                                            " trials");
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

}  // namespace

AnnealResult RunAnnealing(const Mdp& mdp, const Eigen::VectorXd& reward, const AnnealOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RequireValid(options, "anneal options");
  Require(reward.size() == mdp.num_pairs() && reward.allFinite(), "anneal: reward must be finite with S*A entries");
  AnnealResult res;
  res.options = options;
  const int S = options.steps;
  const double beta0 = 1.0 / options.alpha0, beta_final = 1.0 / options.alpha_final;
  curricula::AgentOptions agent;
  agent.model = options.agent;
  agent.solver = options.solver;
  std::vector<double> alphas;

  switch (options.schedule) {
    case TemperatureSchedule::kLinearBeta:
    case TemperatureSchedule::kExponential: {
      TemperatureOptions t;
      t.mode = options.schedule;
      t.alpha0 = options.alpha0;
      t.alpha_final = options.alpha_final;
      t.total_steps = S;
      auto scheduler = MakeTemperatureScheduler(t);
      alphas.push_back(scheduler->alpha());
      for (int k = 1; k <= S; ++k) alphas.push_back(scheduler->Update({}).alpha);
      break;
    }
    case TemperatureSchedule::kOptimal: {
      res.optimal = OptimalLagSchedule(mdp, reward, beta0, beta_final, S, options.solver, options.optimal);
      alphas = Alphas(res.optimal.betas);
      break;
    }
    case TemperatureSchedule::kMew: {
      RewardFrictionEstimator estimator(FrictionOptions{options.window, options.sokal_c});
      // The friction the scheduler sees at beta (stage k): exact, or the FFT
      // estimate from N fresh rewards of pi*(beta).
      auto friction_at = [&](double beta, int k, const TemperaturePoint* near) {
        const bool exact = options.friction == FrictionSource::kExact;
        TemperaturePoint p = ExactTemperaturePoint(mdp, reward, beta, options.solver, exact,
                                                   near ? near->solution.bias : Eigen::VectorXd());
        RewardFriction f;
        if (exact) {
          f.one_sided = p.friction;
          f.two_sided = p.two_sided;
          f.variance = p.variance;
        } else {
          const std::vector<double> r = SampleRewardSeries(mdp, p.solution.policy, p.solution.pair_distribution, reward,
                                                           options.samples, options.seed + uint64_t(k));
          f = estimator.Estimate(r.data(), options.samples);
        }
        return std::make_pair(f, p);
      };
      struct Trial {
        std::vector<double> betas, friction, stderr_;
        bool complete = true;
      };
      auto run = [&](double eta) {
        TemperatureOptions t;
        t.alpha0 = options.alpha0;
        t.convention = options.convention;
        t.eta = eta;
        t.eps = options.eps;
        // The tabular experiments take every step the rule gives (the
        // published tables; exact friction has no error bar): no hold, no cap.
        t.hold_unresolved = false;
        t.max_relative_step = 0;
        MewScheduler scheduler(t);
        Trial trial;
        trial.betas.push_back(beta0);
        TemperaturePoint last;
        for (int k = 1; k <= S; ++k) {
          auto [f, p] = friction_at(trial.betas.back(), k, k > 1 ? &last : nullptr);
          last = std::move(p);
          scheduler.Step(f);
          trial.betas.push_back(scheduler.beta());
          trial.friction.push_back(f.one_sided);
          trial.stderr_.push_back(f.standard_error);
          if (k < S && scheduler.beta() > beta_final * (1 + 1e-6)) {
            trial.complete = false;  // beta_S can only be larger
            break;
          }
        }
        return trial;
      };
      // First guess: the continuous geodesic's speed, length / S, from the
      // exact metric density of the convention at a few points.
      const int P = 9;
      double length = 0, prev_density = 0, prev_beta = 0;
      TemperaturePoint near;
      for (int i = 0; i < P; ++i) {
        const double b = beta0 * std::pow(beta_final / beta0, double(i) / (P - 1));
        near = ExactTemperaturePoint(mdp, reward, b, options.solver, true, i ? near.solution.bias : Eigen::VectorXd());
        const double z = std::max(near.friction, 0.0) + options.eps, s2 = std::max(near.two_sided, 0.0) + options.eps;
        double density = 0;
        switch (options.convention) {
          case MewConvention::kText: density = std::sqrt(z); break;
          case MewConvention::kAlgorithm1: density = b * std::sqrt(z); break;
          case MewConvention::kReferenceCode: density = std::sqrt(std::max(b * near.friction, 1e-3)); break;
          case MewConvention::kBregman: density = std::sqrt(s2 / b); break;
        }
        if (i) length += 0.5 * (b - prev_beta) * (density + prev_density);
        prev_density = density;
        prev_beta = b;
      }
      Trial best;
      auto f = [&](double u) {
        best = run(std::exp(u));
        if (!best.complete) return std::numeric_limits<double>::infinity();
        return std::log(best.betas.back() / beta_final);
      };
      const double u = FindRoot(f, std::log(std::max(length, 1e-300) / S), std::log(2.0), options.calibration_tolerance,
                                options.calibration_max_iterations, res.calibration_trials, "mew");
      res.speed = std::exp(u);
      best = run(res.speed);
      res.calibration_mismatch = best.complete ? best.betas.back() / beta_final - 1 : INFINITY;
      Require(best.complete, "mew: the calibrated speed overshoots alpha_final before stage S");
      best.betas.back() = beta_final;
      alphas = Alphas(best.betas);
      res.friction = best.friction;
      if (options.friction == FrictionSource::kSampled) res.friction_stderr = best.stderr_;
      break;
    }
    case TemperatureSchedule::kEntropyTarget: {
      // The controller's fixed point is alpha_final when its target is the
      // entropy rate of pi*(alpha_final); the learning rate is the one with
      // which it first reaches alpha_final at stage S.
      res.target_entropy =
          ExactTemperaturePoint(mdp, reward, beta_final, options.solver, false).entropy_rate;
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
          // A rate that passes alpha_final before stage S overshoots: the
          // root lies at smaller rates (and the exact solves need not go
          // below alpha_final).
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
      alphas = trial_alphas;
      break;
    }
    case TemperatureSchedule::kConstant: break;  // refused by IsValid
  }
  alphas.back() = options.alpha_final;
  res.alphas = alphas;
  res.run = curricula::RunAgent(mdp, curricula::TemperatureStages(reward, alphas), agent);
  res.cumulative_regret = res.run.cumulative_regret;
  res.final_alpha = alphas.back();
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

}  // namespace taskgeo::rl
