#include "taskgeo/mdp/maxent.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "maxent_extended.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/interrupt.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::mdp {

const SpellingTable<MaxEntMethod>& Spellings(MaxEntMethod) {
  static const SpellingTable<MaxEntMethod> table{"MaxEnt method",
                                                 {{MaxEntMethod::kPolicyIteration, "policy-iteration"},
                                                  {MaxEntMethod::kPolicyIteration, "pi"},
                                                  {MaxEntMethod::kPolicyIteration, "newton"},
                                                  {MaxEntMethod::kRelativeValueIteration, "rvi"},
                                                  {MaxEntMethod::kRelativeValueIteration, "value-iteration"},
                                                  {MaxEntMethod::kPerron, "perron"}}};
  return table;
}

const SpellingTable<MaxEntPrecision>& Spellings(MaxEntPrecision) {
  static const SpellingTable<MaxEntPrecision> table{"MaxEnt precision",
                                                    {{MaxEntPrecision::kAuto, "auto"},
                                                     {MaxEntPrecision::kDouble, "double"},
                                                     {MaxEntPrecision::kExtended, "extended"},
                                                     {MaxEntPrecision::kExtended, "mpfr"}}};
  return table;
}

bool MaxEntOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(alpha) && alpha > 0))
    return fail("alpha must be a positive finite number, got " + FormatNumber(alpha));
  // A Bellman residual is computed in double: below ~1e-15 of the rewards it cannot be met,
  // and a solve would iterate to its limit at every point.
  if (!(std::isfinite(tolerance) && tolerance >= 1e-15))
    return fail("tolerance must be >= 1e-15 (a smaller Bellman residual is below double rounding), got " +
                FormatNumber(tolerance));
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (precision == MaxEntPrecision::kExtended && method != MaxEntMethod::kPolicyIteration)
    return fail("extended precision is policy iteration's; method " + ToString(method) + " runs in double");
  if (!chain.IsValid(why)) return false;
  if (initial_bias.size() > 0 && !initial_bias.allFinite()) return fail("initial_bias contains a non-finite number");
  return true;
}

std::string MaxEntSolution::BriefReport() const {
  std::ostringstream s;
  s.precision(15);
  s << "MaxEnt " << ToString(method) << ": gain " << gain << ", residual " << residual << " after " << iterations
    << " iterations (alpha " << alpha << ")";
  return s.str();
}

Eigen::MatrixXd SoftmaxPolicy(const Mdp& mdp, const Eigen::VectorXd& q, double alpha) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::MatrixXd pi(S, A);
  for (int s = 0; s < S; ++s) {
    const double m = q.segment(s * A, A).maxCoeff();
    double z = 0;
    for (int a = 0; a < A; ++a) z += pi(s, a) = std::exp((q[s * A + a] - m) / alpha);
    pi.row(s) /= z;
  }
  return pi;
}

Eigen::VectorXd SoftMaxValue(const Mdp& mdp, const Eigen::VectorXd& q, double alpha) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::VectorXd v(S);
  for (int s = 0; s < S; ++s) {
    const double m = q.segment(s * A, A).maxCoeff();
    double z = 0;
    for (int a = 0; a < A; ++a) z += std::exp((q[s * A + a] - m) / alpha);
    v[s] = m + alpha * std::log(z);
  }
  return v;
}

PolicyEvaluation EvaluatePolicy(const Mdp& mdp, const Eigen::VectorXd& reward, const Eigen::MatrixXd& policy,
                                double alpha, const ChainOptions& chain) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Require(reward.size() == mdp.num_pairs(), "policy evaluation: reward must have S*A entries");
  Require(policy.rows() == S && policy.cols() == A, "policy evaluation: policy must be S x A");
  Require(
      policy.allFinite() && policy.minCoeff() >= 0 && (policy.rowwise().sum().array() - 1.0).abs().maxCoeff() <= 1e-10,
      "policy evaluation: every row of the policy must be a probability distribution");
  PolicyEvaluation ev;
  ev.chain = std::make_shared<ChainReduction>(SparseStateChain(mdp, policy), chain);
  ev.stationary = ev.chain->stationary();
  Eigen::VectorXd r_pi(S), ent(S);
  for (int s = 0; s < S; ++s) {
    double rs = 0, hs = 0;
    for (int a = 0; a < A; ++a) {
      const double p = policy(s, a);
      if (p <= 0) continue;
      rs += p * reward[s * A + a];
      hs -= p * std::log(p);
    }
    r_pi[s] = rs;
    ent[s] = hs;
  }
  ev.reward_rate = ev.stationary.dot(r_pi);
  ev.entropy_rate = ev.stationary.dot(ent);
  const Eigen::VectorXd total = r_pi + alpha * ent;
  ev.gain = ev.stationary.dot(total);
  ev.bias = ev.chain->SolvePoisson((total.array() - ev.gain).matrix());
  return ev;
}

namespace {

struct Finished {
  PolicyEvaluation ev;
  double residual;
};

// Evaluates a policy exactly and measures the Bellman residual of its
// (gain, bias): the same yardstick for every method.
Finished Finish(const Mdp& mdp, const Eigen::VectorXd& reward, const Eigen::MatrixXd& pi, double alpha,
                ChainOptions chain, int hint = -1) {
  chain.preferred = hint;
  Finished f{EvaluatePolicy(mdp, reward, pi, alpha, chain), 0};
  const Eigen::VectorXd v = SoftMaxValue(mdp, reward + ExpectNext(mdp, f.ev.bias), alpha);
  f.residual = ((f.ev.gain + f.ev.bias.array()) - v.array()).abs().maxCoeff();
  return f;
}

MaxEntSolution Package(const Mdp& mdp, Finished&& f, const Eigen::MatrixXd& pi, int iterations,
                       const MaxEntOptions& options) {
  Require(std::isfinite(f.ev.gain) && f.ev.bias.allFinite() && f.ev.stationary.allFinite() && std::isfinite(f.residual),
          "MaxEnt " + ToString(options.method) +
              ": the solution is not finite (alpha = " + FormatNumber(options.alpha) + ")");
  MaxEntSolution sol;
  sol.gain = f.ev.gain;
  sol.bias = f.ev.bias;
  sol.policy = pi;
  sol.stationary = f.ev.stationary;
  const int S = mdp.num_states(), A = mdp.num_actions();
  sol.pair_distribution.resize(mdp.num_pairs());
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) sol.pair_distribution[s * A + a] = sol.stationary[s] * pi(s, a);
  sol.feature_mean = mdp.features().transpose() * sol.pair_distribution;
  sol.residual = f.residual;
  sol.iterations = iterations;
  sol.method = options.method;
  sol.alpha = options.alpha;
  sol.chain = std::move(f.ev.chain);
  return sol;
}

[[noreturn]] void NotConverged(const MaxEntOptions& options, int iterations, double residual) {
  std::ostringstream s;
  s << "MaxEnt " << ToString(options.method) << " did not converge: Bellman residual " << residual << " > tolerance "
    << options.tolerance << " after " << iterations << " iterations";
  throw Error(s.str());
}

// Far from the solution, a Newton step to probabilities below this risks
// hitting times (products of inverse rates) that overflow in the chain
// reduction; near it (residual < 1e-3) steps are small and always taken.
constexpr double kSafeProbability = 1e-60;

// Double precision has stalled (a metastable chain) or failed: policy
// iteration in MPFR, from the uniform policy. Not from a warm start
// (initial_bias, a neighbour's solution, as along a metric field's chunks):
// the neighbour may sit in the other well with a bias difference that
// Newton undoes only by about alpha per step (docs/performance.md has the
// iteration counts); nor from the stalled double iterate, whose small
// probabilities may have underflowed.
// Double precision converges on a metastable chain but not to its answer:
// the optimal policy is conditioned like the mixing time tau (an error eps
// in one well's local gain moves the well weights by ~ eps tau / alpha), so
// on the 7 x 7 ridge (tau ~ 1e10) a double solve meets its tolerance with
// zeta 4e-12 off. Precision auto measures tau by the features' Poisson
// solution, max |Z fbar| / max |fbar| (what the friction's `condition`
// reports), and re-solves in extended precision above this.
constexpr double kMaxDoubleCondition = 1e6;

double FeatureCondition(const Mdp& mdp, const MaxEntSolution& sol) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::MatrixXd fbar = Eigen::MatrixXd::Zero(S, mdp.num_features());
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) fbar.row(s) += sol.policy(s, a) * mdp.features().row(s * A + a);
  const Eigen::RowVectorXd mean = sol.stationary.transpose() * fbar;
  fbar.rowwise() -= mean;
  const double scale = fbar.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return 0;
  return sol.chain->SolvePoisson(fbar).cwiseAbs().maxCoeff() / scale;
}

MaxEntSolution Extended(const Mdp& mdp, const Eigen::VectorXd& r, MaxEntOptions o) {
  o.initial_bias.resize(0);
  return SolveMaxEntExtended(mdp, r, o);
}

MaxEntSolution PolicyIteration(const Mdp& mdp, const Eigen::VectorXd& r, const MaxEntOptions& o, int max_it) {
  Eigen::MatrixXd pi = o.initial_bias.size()
                           ? SoftmaxPolicy(mdp, r + ExpectNext(mdp, o.initial_bias), o.alpha)
                           : Eigen::MatrixXd::Constant(mdp.num_states(), mdp.num_actions(), 1.0 / mdp.num_actions());
  double residual = INFINITY;
  bool polished = false;
  std::vector<double> history;
  double best_residual = INFINITY;
  int hint = -1;
  for (int it = 1; it <= max_it; ++it) {
    ThrowIfInterrupted();
    Finished f = Finish(mdp, r, pi, o.alpha, o.chain, hint);
    hint = f.ev.chain->reference();
    residual = f.residual;
    history.push_back(residual);
    best_residual = std::min(best_residual, residual);
    const size_t n = history.size();
    const bool stalled = n >= 6 && *std::min_element(history.end() - 3, history.end()) >
                                       0.5 * *std::min_element(history.begin(), history.end() - 3);
    if (stalled) {
      // Precision auto takes this to the extended solve (SolveMaxEntForReward).
      std::ostringstream m;
      m << "MaxEnt policy-iteration: double precision stalled at Bellman residual " << best_residual << " (tolerance "
        << o.tolerance << ", alpha " << o.alpha << "): the chain is metastable; precision auto or extended resolves it";
      throw Error(m.str());
    }
    // The residual of an evaluated policy is quadratic in its error, so a
    // residual at the tolerance still allows a policy error near
    // sqrt(tolerance). One more Newton step after meeting it makes the
    // returned policy, gain and mu agree to rounding.
    if (polished && residual <= o.tolerance) return Package(mdp, std::move(f), pi, it, o);
    polished = residual <= o.tolerance;
    const Eigen::MatrixXd improved = SoftmaxPolicy(mdp, r + ExpectNext(mdp, f.ev.bias), o.alpha);
    // Safeguard: from a metastable policy (a warm start off the ridge, say)
    // the Newton step can overshoot to probabilities that underflow, and the
    // next chain is numerically reducible. Any mixture (1-t) pi + t pi'
    // still improves the gain (the soft advantage is concave in the
    // policy), so halve the step then; near the solution t = 1 always.
    Require(improved.allFinite(),
            "MaxEnt policy-iteration: the bias of an iterate is not finite (the chain is too "
            "close to decomposable for double precision at alpha = " +
                FormatNumber(o.alpha) + ")");
    const bool near_solution = residual < 1e-3;
    pi = near_solution || improved.minCoeff() >= kSafeProbability ? improved : Eigen::MatrixXd(0.5 * (pi + improved));
  }
  NotConverged(o, max_it, residual);
}

MaxEntSolution RelativeValueIteration(const Mdp& mdp, const Eigen::VectorXd& r, const MaxEntOptions& o, int max_it,
                                      int period) {
  const int S = mdp.num_states();
  Eigen::VectorXd h = o.initial_bias.size() ? o.initial_bias : Eigen::VectorXd::Zero(S);
  h.array() -= h[0];
  // A periodic chain makes plain RVI oscillate; a damped step has the same
  // fixed points and converges.
  const double step = period > 1 ? 0.5 : 1.0;
  double residual = INFINITY;
  for (int it = 1; it <= max_it; ++it) {
    ThrowIfInterrupted();
    const Eigen::VectorXd v = SoftMaxValue(mdp, r + ExpectNext(mdp, h), o.alpha);
    const double gain = v[0] - h[0];
    const Eigen::VectorXd delta = v.array() - gain - h.array();
    residual = delta.cwiseAbs().maxCoeff();
    if (residual <= o.tolerance) {
      const Eigen::MatrixXd pi = SoftmaxPolicy(mdp, r + ExpectNext(mdp, h), o.alpha);
      Finished f = Finish(mdp, r, pi, o.alpha, o.chain);
      f.residual = std::max(f.residual, residual);
      return Package(mdp, std::move(f), pi, it, o);
    }
    h += step * delta;
    h.array() -= h[0];
  }
  NotConverged(o, max_it, residual);
}

MaxEntSolution Perron(const Mdp& mdp, const Eigen::VectorXd& r, const MaxEntOptions& o, int max_it) {
  Require(mdp.IsDeterministic(), "MaxEnt perron: the Perron form needs deterministic dynamics; MDP '" + mdp.name() +
                                     "' is stochastic (use policy-iteration)");
  const int S = mdp.num_states(), A = mdp.num_actions();
  const double rmax = r.maxCoeff();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(S, S);
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) M(s, mdp.begin(s * A + a)->next_state) += std::exp((r[s * A + a] - rmax) / o.alpha);
  // Noda iteration: shifted inverse iteration whose shift is the
  // Collatz-Wielandt upper bound, converging quadratically to the Perron root.
  Eigen::VectorXd x = o.initial_bias.size()
                          ? Eigen::VectorXd(((o.initial_bias.array() - o.initial_bias.maxCoeff()) / o.alpha).exp())
                          : Eigen::VectorXd::Ones(S);
  double lambda = (M * x).cwiseQuotient(x).maxCoeff();
  double residual = INFINITY;
  for (int it = 1; it <= max_it; ++it) {
    ThrowIfInterrupted();
    // Converged when the Perron pair (theta, h) itself satisfies the Bellman
    // equation: a residual linear in the error of h, unlike that of an
    // evaluated policy.
    const Eigen::VectorXd h = o.alpha * x.array().log();
    const Eigen::VectorXd q = r + ExpectNext(mdp, h);
    const double theta = rmax + o.alpha * std::log(lambda);
    residual = ((theta + h.array()) - SoftMaxValue(mdp, q, o.alpha).array()).abs().maxCoeff();
    if (residual <= o.tolerance) {
      const Eigen::MatrixXd pi = SoftmaxPolicy(mdp, q, o.alpha);
      Finished f = Finish(mdp, r, pi, o.alpha, o.chain);
      f.residual = std::max(f.residual, residual);
      return Package(mdp, std::move(f), pi, it, o);
    }
    // Solve (lambda I - M) y = x as (lambda I - D^-1 M D) u = 1, y = D u,
    // D = diag(x): the scaled matrix has O(1) entries even where x spans
    // many orders of magnitude (x = e^{h/alpha}). Once the shift meets the
    // root in rounding, y loses positivity: lift the shift by a few ulps.
    Eigen::VectorXd y;
    for (int lift = 0;; ++lift) {
      const Eigen::MatrixXd scaled =
          lambda * Eigen::MatrixXd::Identity(S, S) - x.cwiseInverse().asDiagonal() * M * x.asDiagonal();
      y = x.cwiseProduct(scaled.partialPivLu().solve(Eigen::VectorXd::Ones(S)));
      if (y.allFinite() && y.minCoeff() > 0) break;
      if (lift == 20) NotConverged(o, it, residual);
      lambda *= 1.0 + std::ldexp(std::numeric_limits<double>::epsilon(), lift);
    }
    lambda -= x.cwiseQuotient(y).minCoeff();
    x = y / y.maxCoeff();
  }
  // On a periodic chain the matrix has as many eigenvalues of the Perron
  // root's modulus as the period, and at a small alpha (entries spanning hundreds of
  // orders of magnitude) the shifted iteration stalls short of the root;
  // the MaxEnt solution exists all the same and the other methods find it.
  if (const int period = CheckUnichain(mdp); period > 1) {
    std::ostringstream s;
    s << "MaxEnt perron did not converge (Bellman residual " << residual << " > tolerance " << o.tolerance << " after "
      << max_it << " iterations): the chain of MDP '" << mdp.name() << "' is periodic (period " << period
      << "), on which the Perron iteration can stall; policy-iteration and rvi solve periodic chains";
    throw Error(s.str());
  }
  NotConverged(o, max_it, residual);
}

}  // namespace

double ChainFactorBytes(const Mdp& mdp, const ChainOptions& chain) {
  const int64_t S = mdp.num_states();
  const bool dense =
      chain.solver == ChainSolver::kStateReduction ||
      (chain.solver == ChainSolver::kAuto && S <= std::max(chain.dense_state_limit, chain.dense_fallback_limit));
  if (dense) return DenseChainBytes(S);
  // The LU of a matrix of bandwidth b (|s' - s| <= b for every transition)
  // fits in S (3b + 1) entries even with row pivoting; COLAMD's ordering does
  // no worse in practice. 16 bytes (value and index) an entry, for the chain,
  // B and the factors.
  int64_t bandwidth = 0;
  for (int s = 0; s < mdp.num_states(); ++s)
    for (int a = 0; a < mdp.num_actions(); ++a)
      for (const Transition* t = mdp.begin(mdp.Pair(s, a)); t != mdp.end(mdp.Pair(s, a)); ++t)
        bandwidth = std::max<int64_t>(bandwidth, std::abs(t->next_state - s));
  return 16.0 * static_cast<double>(S) * (3.0 * static_cast<double>(bandwidth) + 4.0);
}

MaxEntSolution SolveMaxEntForReward(const Mdp& mdp, const Eigen::VectorXd& reward, const MaxEntOptions& options) {
  ThrowIfInterrupted();  // every schedule, curriculum and annealing step solves here (core/interrupt.h)
  RequireValid(options, "MaxEnt options");
  Require(reward.size() == mdp.num_pairs() && reward.allFinite(), "MaxEnt: reward must have S*A finite entries");
  Require(options.initial_bias.size() == 0 || options.initial_bias.size() == mdp.num_states(),
          "MaxEnt: initial_bias must have one entry per state");
  const int period = CheckUnichain(mdp);
  RequireMemory(ChainFactorBytes(mdp, options.chain), "MaxEnt on MDP '" + mdp.name() + "' (" +
                                                          std::to_string(mdp.num_states()) + " states, " +
                                                          ToString(options.chain.solver) + " chain factorisation)");
  // A failure deep in a method (a policy whose probabilities underflowed to
  // 0 makes a decomposable chain at a tiny alpha, say) is reported with the
  // method and alpha that led to it.
  if (options.precision == MaxEntPrecision::kExtended) return SolveMaxEntExtended(mdp, reward, options);
  try {
    switch (options.method) {
      case MaxEntMethod::kPolicyIteration:
        try {
          MaxEntSolution sol =
              PolicyIteration(mdp, reward, options, options.max_iterations ? options.max_iterations : 100);
          if (options.precision == MaxEntPrecision::kAuto && FeatureCondition(mdp, sol) > kMaxDoubleCondition)
            return Extended(mdp, reward, options);
          return sol;
        } catch (const Error& e) {
          // Double precision failed outright (an underflowed policy, a chain
          // too metastable for the sparse LU, a non-finite bias): extended.
          if (options.precision != MaxEntPrecision::kAuto) throw;
          try {
            return Extended(mdp, reward, options);
          } catch (const Error& x) {
            throw Error(std::string(e.what()) + "; then in extended precision: " + x.what());
          }
        }
      case MaxEntMethod::kRelativeValueIteration:
        return RelativeValueIteration(mdp, reward, options, options.max_iterations ? options.max_iterations : 1000000,
                                      period);
      case MaxEntMethod::kPerron:
        return Perron(mdp, reward, options, options.max_iterations ? options.max_iterations : 200);
    }
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.find("alpha") != std::string::npos) throw;
    throw Error("MaxEnt " + ToString(options.method) + " at alpha = " + FormatNumber(options.alpha) + ": " + what +
                (what.find("unichain") != std::string::npos
                     ? " (the policy's probabilities underflowed to 0: alpha is too small for double precision)"
                     : ""));
  }
  throw Error("MaxEnt: unknown method");
}

MaxEntSolution SolveMaxEnt(const Mdp& mdp, const Eigen::VectorXd& lambda, const MaxEntOptions& options) {
  return SolveMaxEntForReward(mdp, mdp.Reward(lambda), options);
}

}  // namespace taskgeo::mdp
