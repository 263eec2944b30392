#include "maxent_extended.h"

#include <boost/multiprecision/mpfr.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "sparse_state_reduction.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/interrupt.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::mdp {

namespace {

namespace bmp = boost::multiprecision;
template <unsigned Digits>
using Mp = bmp::number<bmp::mpfr_float_backend<Digits>, bmp::et_off>;

// A precision is accepted once its Newton iteration brings the Bellman
// residual (in MPFR) to this: far below what the double-precision answer
// can resolve, so that the answer's error is its final rounding.
constexpr double kExtendedTarget = 1e-25;

// The state chain's pattern under any full-support policy (every MaxEnt
// policy has full support): the union of the pairs' successors, and the
// slot of P_pi's row-major non-zeros each transition adds to.
struct ChainPattern {
  Eigen::SparseMatrix<double, Eigen::RowMajor> P;  // values 1 on the pattern
  std::vector<int64_t> slot;                       // per transition, in the Mdp's order
};

ChainPattern PatternOf(const Mdp& mdp) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  std::vector<Eigen::Triplet<double>> entries;
  for (int x = 0; x < mdp.num_pairs(); ++x)
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) entries.emplace_back(x / A, t->next_state, 1.0);
  ChainPattern c;
  c.P.resize(S, S);
  c.P.setFromTriplets(entries.begin(), entries.end(), [](double a, double) { return a; });
  c.P.makeCompressed();
  const Transition* first = mdp.begin(0);
  c.slot.assign(static_cast<size_t>(mdp.end(mdp.num_pairs() - 1) - first), -1);
  const int* outer = c.P.outerIndexPtr();
  const int* inner = c.P.innerIndexPtr();
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    const int s = x / A;
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      c.slot[static_cast<size_t>(t - first)] =
          std::lower_bound(inner + outer[s], inner + outer[s + 1], t->next_state) - inner;
  }
  return c;
}

// What one precision's Newton iteration holds and returns.
template <class T>
struct Iterate {
  std::vector<T> log_pi;  // per pair
  T gain = 0;
  std::vector<T> bias, next_log_pi;
  double residual = INFINITY;
  std::shared_ptr<const SparseStateReduction<T>> chain;
};

struct Context {
  const Mdp& mdp;
  const Eigen::VectorXd& reward;
  double alpha;
  ChainPattern chain;
  std::shared_ptr<const SparseReductionPattern> reduction;
};

template <class T>
Iterate<T> Evaluate(Context& c, std::vector<T> log_pi) {
  const Mdp& mdp = c.mdp;
  const int S = mdp.num_states(), A = mdp.num_actions();
  const T alpha = c.alpha;
  const Transition* first = mdp.begin(0);
  std::vector<T> rates(static_cast<size_t>(c.chain.P.nonZeros()), T(0)), total(static_cast<size_t>(S), T(0));
  // Each pair's successor probabilities, renormalised in T: the MDP's rows
  // sum to 1 only within double rounding, and the reduction's pivots (the
  // off-diagonal rates) assume exact sums; the Bellman residual would
  // otherwise stall at that rounding whatever the precision.
  std::vector<T> next_p(static_cast<size_t>(mdp.end(mdp.num_pairs() - 1) - first));
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    T sum = 0;
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) sum += T(t->probability);
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      next_p[static_cast<size_t>(t - first)] = T(t->probability) / sum;
  }
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    const T p = exp(log_pi[static_cast<size_t>(x)]);
    total[static_cast<size_t>(x / A)] += p * (T(c.reward[x]) - alpha * log_pi[static_cast<size_t>(x)]);
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      rates[static_cast<size_t>(c.chain.slot[static_cast<size_t>(t - first)])] +=
          p * next_p[static_cast<size_t>(t - first)];
  }
  auto chain = std::make_shared<SparseStateReduction<T>>(c.reduction, rates);
  {
    // The reference should carry much stationary mass (the Poisson rows are
    // relative to it): move it to the heaviest state when it is far lighter,
    // as the policy concentrates (the pattern is re-analysed then).
    const std::vector<T>& mu = chain->stationary();
    const int heaviest = static_cast<int>(std::max_element(mu.begin(), mu.end()) - mu.begin());
    if (mu[static_cast<size_t>(chain->reference())] < T(1e-3) * mu[static_cast<size_t>(heaviest)]) {
      c.reduction = std::make_shared<const SparseReductionPattern>(AnalyseSparseReduction(c.chain.P, heaviest));
      chain = std::make_shared<SparseStateReduction<T>>(c.reduction, rates);
    }
  }
  Iterate<T> ev;
  const std::vector<T>& mu = chain->stationary();
  for (int s = 0; s < S; ++s) ev.gain += mu[static_cast<size_t>(s)] * total[static_cast<size_t>(s)];
  for (T& v : total) v -= ev.gain;
  ev.bias = chain->SolvePoisson(total);
  ev.next_log_pi.resize(static_cast<size_t>(mdp.num_pairs()));
  T residual = 0;
  std::vector<T> q(static_cast<size_t>(A));
  for (int s = 0; s < S; ++s) {
    for (int a = 0; a < A; ++a) {
      T next = 0;
      for (const Transition* t = mdp.begin(s * A + a); t != mdp.end(s * A + a); ++t)
        next += next_p[static_cast<size_t>(t - first)] * ev.bias[static_cast<size_t>(t->next_state)];
      q[static_cast<size_t>(a)] = T(c.reward[s * A + a]) + next;
    }
    const T m = *std::max_element(q.begin(), q.end());
    T z = 0;
    for (int a = 0; a < A; ++a) z += exp((q[static_cast<size_t>(a)] - m) / alpha);
    const T v = m + alpha * log(z);
    for (int a = 0; a < A; ++a)
      ev.next_log_pi[static_cast<size_t>(s * A + a)] = (q[static_cast<size_t>(a)] - v) / alpha;
    residual = std::max(residual, T(abs(ev.gain + ev.bias[static_cast<size_t>(s)] - v)));
  }
  ev.residual = static_cast<double>(residual);
  ev.log_pi = std::move(log_pi);
  ev.chain = std::move(chain);
  return ev;
}

// Newton in precision T from log_pi until the residual meets the target
// (then one more step, as the evaluated residual is quadratic in the
// policy's error), stalls or the budget runs out. Stalled: below 1e-8 (in
// the quadratic phase), two steps without a tenfold gain, which is the
// precision's floor; above it, eight steps without halving the best
// residual (a precision too low for the chain wanders). Returns the last
// iterate that met the target, or the best one.
template <class T>
Iterate<T> RunPrecision(Context& c, std::vector<T> log_pi, int budget, int* used, bool* converged) {
  Iterate<T> best;
  bool met = false;
  int since_gain = 0, since_halving = 0;
  *converged = false;
  for (int it = 0; it < budget; ++it) {
    ThrowIfInterrupted();
    ++*used;
    Iterate<T> ev;
    try {
      ev = Evaluate(c, std::move(log_pi));
    } catch (const Error&) {
      // A precision too low for the chain wandered to a policy whose
      // probabilities leave even MPFR's exponent range (a zero pivot): the
      // next precision starts from the best iterate.
      break;
    }
    log_pi = ev.next_log_pi;
    if (!std::isfinite(ev.residual)) break;
    since_gain = ev.residual < 0.1 * best.residual ? 0 : since_gain + 1;
    since_halving = ev.residual < 0.5 * best.residual ? 0 : since_halving + 1;
    if (met && ev.residual <= kExtendedTarget) {
      *converged = true;
      return ev;
    }
    met = ev.residual <= kExtendedTarget;
    if (ev.residual < best.residual || met) best = std::move(ev);
    if (!met && ((best.residual < 1e-8 && since_gain >= 2) || since_halving >= 8)) break;
  }
  *converged = met;
  return best;
}

template <class To, class From>
std::vector<To> Convert(const std::vector<From>& v) {
  std::vector<To> out;
  out.reserve(v.size());
  for (const From& x : v) out.push_back(To(x));
  return out;
}

// The Poisson solves of a chain factorised in T, for ChainReduction.
template <class T>
class Engine : public ExtendedPoisson {
 public:
  explicit Engine(std::shared_ptr<const SparseStateReduction<T>> chain) : chain_(std::move(chain)) {}
  Eigen::MatrixXd SolvePoisson(const Eigen::MatrixXd& f) const override {
    const std::vector<T>& mu = chain_->stationary();
    Eigen::MatrixXd g(f.rows(), f.cols());
    for (Eigen::Index col = 0; col < f.cols(); ++col) {
      std::vector<T> b(static_cast<size_t>(f.rows()));
      T mean = 0;
      for (Eigen::Index s = 0; s < f.rows(); ++s)
        mean += mu[static_cast<size_t>(s)] * (b[static_cast<size_t>(s)] = T(f(s, col)));
      // Centred in T: a right-hand side inconsistent by its rounding would
      // move the solution by that rounding times the mixing time.
      for (T& v : b) v -= mean;
      const std::vector<T> x = chain_->SolvePoisson(b);
      for (Eigen::Index s = 0; s < f.rows(); ++s) g(s, col) = static_cast<double>(x[static_cast<size_t>(s)]);
    }
    return g;
  }

 private:
  std::shared_ptr<const SparseStateReduction<T>> chain_;
};

// The quantities the friction reads, in T: the stationary law and the
// Poisson solutions of the policy-averaged, centred features and reward.
template <class T>
std::vector<std::vector<T>> Checked(const Context& c, const Iterate<T>& ev) {
  const Mdp& mdp = c.mdp;
  const int S = mdp.num_states(), A = mdp.num_actions(), L = mdp.num_features();
  const std::vector<T>& mu = ev.chain->stationary();
  std::vector<std::vector<T>> out{mu};
  for (int col = 0; col <= L; ++col) {
    std::vector<T> fbar(static_cast<size_t>(S), T(0));
    for (int x = 0; x < mdp.num_pairs(); ++x) {
      const double f = col < L ? mdp.features()(x, col) : c.reward[x];
      fbar[static_cast<size_t>(x / A)] += exp(ev.log_pi[static_cast<size_t>(x)]) * T(f);
    }
    T mean = 0;
    for (int s = 0; s < S; ++s) mean += mu[static_cast<size_t>(s)] * fbar[static_cast<size_t>(s)];
    for (T& v : fbar) v -= mean;
    out.push_back(ev.chain->SolvePoisson(fbar));
  }
  return out;
}

// max over the vectors of max |a - b| / max |b| (the stationary law entrywise, relative).
template <class Low, class High>
double Disagreement(const std::vector<std::vector<Low>>& a, const std::vector<std::vector<High>>& b) {
  double worst = 0;
  for (size_t v = 0; v < a.size(); ++v) {
    High scale = 0, diff = 0;
    for (size_t i = 0; i < b[v].size(); ++i) {
      const High d = abs(High(a[v][i]) - b[v][i]);
      if (v == 0) {
        if (b[v][i] > 0) diff = std::max(diff, High(d / b[v][i]));
      } else {
        diff = std::max(diff, d);
        scale = std::max(scale, High(abs(b[v][i])));
      }
    }
    worst = std::max(worst, static_cast<double>(v == 0 ? diff : (scale > 0 ? High(diff / scale) : High(0))));
  }
  return worst;
}

template <class T>
MaxEntSolution Package(const Context& c, const Iterate<T>& ev, double precision_error, int digits, int iterations) {
  const Mdp& mdp = c.mdp;
  const int S = mdp.num_states(), A = mdp.num_actions();
  MaxEntSolution sol;
  sol.gain = static_cast<double>(ev.gain);
  sol.bias.resize(S);
  sol.stationary.resize(S);
  const std::vector<T>& mu = ev.chain->stationary();
  for (int s = 0; s < S; ++s) {
    sol.bias[s] = static_cast<double>(ev.bias[static_cast<size_t>(s)]);
    sol.stationary[s] = static_cast<double>(mu[static_cast<size_t>(s)]);
  }
  sol.policy.resize(S, A);
  sol.pair_distribution.resize(mdp.num_pairs());
  std::vector<T> feature_mean(static_cast<size_t>(mdp.num_features()), T(0));
  for (int s = 0; s < S; ++s) {
    for (int a = 0; a < A; ++a) {
      const T p = exp(ev.log_pi[static_cast<size_t>(s * A + a)]);
      sol.policy(s, a) = static_cast<double>(p);
      const T rho = mu[static_cast<size_t>(s)] * p;
      sol.pair_distribution[s * A + a] = static_cast<double>(rho);
      for (int k = 0; k < mdp.num_features(); ++k)
        feature_mean[static_cast<size_t>(k)] += rho * T(mdp.features()(s * A + a, k));
    }
  }
  sol.feature_mean.resize(mdp.num_features());
  for (int k = 0; k < mdp.num_features(); ++k)
    sol.feature_mean[k] = static_cast<double>(feature_mean[static_cast<size_t>(k)]);
  sol.residual = ev.residual;
  sol.iterations = iterations;
  sol.extended_iterations = iterations;
  sol.extended_digits = digits;
  sol.method = MaxEntMethod::kPolicyIteration;
  sol.alpha = c.alpha;
  sol.chain = std::make_shared<ChainReduction>(std::make_shared<Engine<T>>(ev.chain), sol.stationary,
                                               ev.chain->reference(), precision_error);
  return sol;
}

// The ladder: precision Low, checked by High; on Low's failure, the next rung.
template <unsigned Low, unsigned High, unsigned... Rest>
MaxEntSolution Ladder(Context& c, const std::vector<Mp<Low>>& start, int budget, int used, std::string* history) {
  bool converged = false;
  Iterate<Mp<Low>> low = RunPrecision(c, start, budget - used, &used, &converged);
  std::ostringstream m;
  m << (history->empty() ? "" : "; ") << Low << " digits: residual " << low.residual;
  *history += m.str();
  if (!converged) {
    if constexpr (sizeof...(Rest) > 0) {
      if (used < budget && low.log_pi.size())
        return Ladder<High, Rest...>(c, Convert<Mp<High>>(low.log_pi), budget, used, history);
    }
    throw Error("MaxEnt policy-iteration in extended precision did not converge (" + *history + ", " +
                std::to_string(used) + " of " + std::to_string(budget) + " iterations)");
  }
  bool checked = false;
  Iterate<Mp<High>> high = RunPrecision(c, Convert<Mp<High>>(low.log_pi), budget - used, &used, &checked);
  if (!checked)
    throw Error("MaxEnt policy-iteration in extended precision: " + std::to_string(Low) +
                " digits converged but the check at " + std::to_string(High) + " digits did not (" + *history +
                "; residual " + FormatNumber(high.residual) + ")");
  // Low's solution is re-evaluated at its own policy for the comparison.
  const double error = Disagreement(Checked(c, low), Checked(c, high));
  return Package(c, high, error, static_cast<int>(High), used);
}

}  // namespace

MaxEntSolution SolveMaxEntExtended(const Mdp& mdp, const Eigen::VectorXd& reward, const MaxEntOptions& options) {
  Context c{mdp, reward, options.alpha, PatternOf(mdp), nullptr};
  c.reduction = std::make_shared<const SparseReductionPattern>(AnalyseSparseReduction(c.chain.P, mdp.num_states() - 1));
  // Two reductions alive at once (an iterate and the next, or the two
  // precisions compared), two numbers per slot of the pattern, estimated at
  // 320 digits (an MPFR number of D digits holds ~ 48 + 0.42 D bytes).
  const double number_bytes = 48.0 + 0.42 * 320;
  RequireMemory(2.0 * (2.0 * double(c.reduction->fill()) + 4.0 * mdp.num_pairs()) * number_bytes,
                "MaxEnt in extended precision on MDP '" + mdp.name() + "' (" + std::to_string(mdp.num_states()) +
                    " states, " + std::to_string(c.reduction->fill()) + " slots in the reduction's pattern)");
  using Start = Mp<40>;
  std::vector<Start> log_pi(static_cast<size_t>(mdp.num_pairs()), -log(Start(mdp.num_actions())));
  if (options.initial_bias.size()) {
    // The warm start's policy, softmax of r + P h in the starting precision.
    const Eigen::VectorXd q = reward + ExpectNext(mdp, options.initial_bias);
    const int A = mdp.num_actions();
    for (int s = 0; s < mdp.num_states(); ++s) {
      const double m = q.segment(s * A, A).maxCoeff();
      Start z = 0;
      for (int a = 0; a < A; ++a) z += exp(Start((q[s * A + a] - m) / options.alpha));
      for (int a = 0; a < A; ++a)
        log_pi[static_cast<size_t>(s * A + a)] = Start((q[s * A + a] - m) / options.alpha) - log(z);
    }
  }
  const int budget = options.max_iterations > 0 ? options.max_iterations : 200;
  std::string history;
  return Ladder<40, 80, 160, 320, 640>(c, log_pi, budget, 0, &history);
}

}  // namespace taskgeo::mdp
