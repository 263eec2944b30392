#include "taskgeo/geometry/friction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/interrupt.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::geometry {

using mdp::MaxEntSolution;
using mdp::Mdp;

const SpellingTable<FrictionMethod>& Spellings(FrictionMethod) {
  static const SpellingTable<FrictionMethod> table{"friction method",
                                                   {{FrictionMethod::kExact, "exact"},
                                                    {FrictionMethod::kTruncated, "truncated"},
                                                    {FrictionMethod::kSampled, "sampled"},
                                                    {FrictionMethod::kSampled, "fft"}}};
  return table;
}

bool FrictionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (horizon < 0) return fail("horizon T must be >= 0, got " + std::to_string(horizon));
  if (!(power_tolerance > 0) || power_max_iterations < 1) return fail("power iteration settings must be positive");
  // The FFT pads a trajectory to twice its length, indexed by int.
  if (trajectory_length < 16 || trajectory_length > std::numeric_limits<int>::max() / 2)
    return fail("trajectory_length must lie in 16.." + std::to_string(std::numeric_limits<int>::max() / 2) + ", got " +
                std::to_string(trajectory_length));
  if (replicas < 1) return fail("replicas must be >= 1");
  if (!(lags.sokal_c > 0)) return fail("sokal_c must be positive");
  return true;
}

std::string FrictionTensor::BriefReport() const {
  std::ostringstream s;
  s.precision(12);
  s << "friction (" << ToString(method) << "): zeta = [";
  for (int i = 0; i < zeta.rows(); ++i) {
    s << (i ? "; " : "");
    for (int j = 0; j < zeta.cols(); ++j) s << (j ? ", " : "") << zeta(i, j);
  }
  s << "], accuracy " << accuracy << ", condition " << condition;
  return s.str();
}

namespace {

Eigen::VectorXd PairDistribution(const Mdp& mdp, const Eigen::VectorXd& mu, const Eigen::MatrixXd& pi) {
  Eigen::VectorXd rho(mdp.num_pairs());
  for (int s = 0; s < mdp.num_states(); ++s)
    for (int a = 0; a < mdp.num_actions(); ++a) rho[mdp.Pair(s, a)] = mu[s] * pi(s, a);
  return rho;
}

Eigen::MatrixXd Centred(const Eigen::MatrixXd& f, const Eigen::VectorXd& rho) {
  const Eigen::RowVectorXd mean = rho.transpose() * f;
  return f.rowwise() - mean;
}

// fbar(s) = sum_a pi(a|s) f(s,a)
Eigen::MatrixXd PolicyAverage(const Mdp& mdp, const Eigen::MatrixXd& pi, const Eigen::MatrixXd& f) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(mdp.num_states(), f.cols());
  for (int s = 0; s < mdp.num_states(); ++s)
    for (int a = 0; a < mdp.num_actions(); ++a) out.row(s) += pi(s, a) * f.row(mdp.Pair(s, a));
  return out;
}

// Exact: g = Z f solves (I - P_x) g = f on the pair chain; it reduces to
// the state chain, G = Z_state fbar, g = f + P G, so one state reduction
// serves any features.
FrictionTensor Exact(const Mdp& mdp, const MaxEntSolution& sol, const Eigen::MatrixXd& phi) {
  FrictionTensor out;
  const Eigen::VectorXd& rho = sol.pair_distribution;
  const Eigen::MatrixXd f = Centred(phi, rho);
  const mdp::ChainReduction& chain = *sol.chain;
  const Eigen::MatrixXd G = chain.SolvePoisson(PolicyAverage(mdp, sol.policy, f));
  const Eigen::MatrixXd g = f + mdp::ExpectNext(mdp, G);
  const Eigen::MatrixXd weighted = f.array().colwise() * rho.array();
  out.zeta = g.transpose() * weighted;
  out.covariance = f.transpose() * weighted;
  const Eigen::MatrixXd magnitude = g.cwiseAbs().transpose() * weighted.cwiseAbs();
  const double scale = out.zeta.cwiseAbs().maxCoeff();
  const double eps = std::numeric_limits<double>::epsilon();
  const double error = 4.0 * mdp.num_states() * eps + chain.precision_error();
  out.accuracy = scale > 0 ? error * magnitude.maxCoeff() / scale : 0.0;
  const double fmax = f.cwiseAbs().maxCoeff();
  out.condition = fmax > 0 ? g.cwiseAbs().maxCoeff() / fmax : 0.0;
  return out;
}

// The non-zero entries of a dense matrix, row by row in column order. Its
// product accumulates each output entry over the non-zeros in increasing
// column order, one rounded multiply and one rounded add per term: the
// sequence the dense product performs with its zero terms left out (adding
// an exact zero changes nothing), so the result is the dense one bit for bit
// at a fraction of the cost on sparse chains.
class SparseRows {
 public:
  explicit SparseRows(const Eigen::MatrixXd& a) : cols_(a.cols()) {
    start_.push_back(0);
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      for (Eigen::Index j = 0; j < a.cols(); ++j)
        if (a(i, j) != 0) {
          column_.push_back(j);
          value_.push_back(a(i, j));
        }
      start_.push_back(column_.size());
    }
  }
  // out = A x.
  void Multiply(const Eigen::MatrixXd& x, Eigen::MatrixXd* out) const {
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const double* in = x.col(c).data();
      double* y = out->col(c).data();
      for (size_t i = 0; i + 1 < start_.size(); ++i) {
        double acc = 0;
        for (size_t k = start_[i]; k < start_[i + 1]; ++k) acc += value_[k] * in[column_[k]];
        y[i] = acc;
      }
    }
  }

 private:
  Eigen::Index cols_;
  std::vector<size_t> start_;
  std::vector<Eigen::Index> column_;
  std::vector<double> value_;
};

FrictionTensor Truncated(const Mdp& mdp, const MaxEntSolution& sol, const Eigen::MatrixXd& phi,
                         const FrictionOptions& o) {
  FrictionTensor out;
  const Eigen::MatrixXd P = mdp::StateChain(mdp, sol.policy);
  Eigen::VectorXd mu = sol.stationary;
  double change = 0;
  if (o.power_iteration_stationary) {
    Eigen::RowVectorXd m = Eigen::RowVectorXd::Constant(mdp.num_states(), 1.0 / mdp.num_states());
    for (int it = 0; it < o.power_max_iterations; ++it) {
      const Eigen::RowVectorXd next = m * P;
      change = (next - m).cwiseAbs().sum();
      m = next / next.sum();
      if (change <= o.power_tolerance) break;
    }
    mu = m.transpose();
  }
  const Eigen::VectorXd rho = PairDistribution(mdp, mu, sol.policy);
  const Eigen::MatrixXd f = Centred(phi, rho);
  const Eigen::MatrixXd weighted = f.array().colwise() * rho.array();
  out.covariance = f.transpose() * weighted;
  // U(s', j) = sum_{s,a} rho(s,a) f_j(s,a) P(s'|s,a): the weighted x_0 pushed
  // one step; then C(t) = W_{t-1}^T U with W_k = P_pi^k fbar, t = 1..T.
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(mdp.num_states(), f.cols());
  for (int x = 0; x < mdp.num_pairs(); ++x)
    for (const mdp::Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      U.row(t->next_state) += t->probability * weighted.row(x);
  Eigen::MatrixXd W = PolicyAverage(mdp, sol.policy, f);
  Eigen::MatrixXd sum = out.covariance;
  const SparseRows rows(P);
  Eigen::MatrixXd next(W.rows(), W.cols());
  for (int t = 1; t <= o.horizon; ++t) {
    sum += W.transpose() * U;
    rows.Multiply(W, &next);
    W.swap(next);
  }
  out.zeta = sum;
  out.accuracy = o.power_iteration_stationary ? change * (o.horizon + 1) : 0.0;
  return out;
}

// Samples index i with probability weights[i] (non-negative, sum 1).
class Sampler {
 public:
  explicit Sampler(std::vector<double> weights) : cumulative_(std::move(weights)) {
    double s = 0;
    for (double& w : cumulative_) w = s += w;
  }
  template <class Rng>
  int operator()(Rng& rng) const {
    const double u = std::uniform_real_distribution<double>(0.0, cumulative_.back())(rng);
    const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), u);
    return static_cast<int>(std::min<size_t>(static_cast<size_t>(it - cumulative_.begin()), cumulative_.size() - 1));
  }

 private:
  std::vector<double> cumulative_;
};

FrictionTensor Sampled(const Mdp& mdp, const MaxEntSolution& sol, const Eigen::MatrixXd& phi,
                       const FrictionOptions& o) {
  const int S = mdp.num_states(), A = mdp.num_actions(), m = static_cast<int>(phi.cols());
  const int n = static_cast<int>(o.trajectory_length);
  // The trajectory's features, their FFT (complex, padded to 2n) and the
  // lag sums: about n (8 m + 48) bytes.
  RequireMemory(double(n) * (8.0 * m + 48.0),
                "sampled friction of " + std::to_string(n) + " steps x " + std::to_string(m) + " features");
  std::vector<Sampler> next_state, action;
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    std::vector<double> w;
    for (const mdp::Transition* t = mdp.begin(x); t != mdp.end(x); ++t) w.push_back(t->probability);
    next_state.emplace_back(std::move(w));
  }
  const Sampler initial(
      std::vector<double>(sol.pair_distribution.data(), sol.pair_distribution.data() + mdp.num_pairs()));
  for (int s = 0; s < S; ++s) {
    std::vector<double> w(static_cast<size_t>(A));
    for (int a = 0; a < A; ++a) w[static_cast<size_t>(a)] = sol.policy(s, a);
    action.emplace_back(std::move(w));
  }
  AutocovarianceFft fft(n);
  std::vector<Eigen::MatrixXd> estimates;
  Eigen::MatrixXd cov_sum = Eigen::MatrixXd::Zero(m, m);
  double window_sum = 0;
  Eigen::MatrixXd series(n, m);
  for (int r = 0; r < o.replicas; ++r) {
    std::mt19937_64 rng(o.seed * 1000003ULL + uint64_t(r));
    int x = initial(rng);
    for (int t = 0; t < n; ++t) {
      series.row(t) = phi.row(x);
      const mdp::Transition* first = mdp.begin(x);
      const int s_next = (first + next_state[static_cast<size_t>(x)](rng))->next_state;
      x = mdp.Pair(s_next, action[static_cast<size_t>(s_next)](rng));
    }
    // One window for all entries: Sokal's rule on the summed diagonal.
    std::vector<double> trace(static_cast<size_t>(n), 0.0);
    for (int i = 0; i < m; ++i) {
      const std::vector<double> c = fft.Autocovariance(series.col(i).data());
      for (int k = 0; k < n; ++k) trace[static_cast<size_t>(k)] += c[static_cast<size_t>(k)];
    }
    const int window = SumLags(trace, o.lags).window;
    const std::vector<Eigen::MatrixXd> cross = fft.CrossCovariance(series, window);
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(m, m);
    for (const Eigen::MatrixXd& c : cross) sum += c;
    estimates.push_back(sum);
    cov_sum += cross[0];
    window_sum += window;
  }
  FrictionTensor out;
  out.zeta = Eigen::MatrixXd::Zero(m, m);
  for (const auto& e : estimates) out.zeta += e;
  out.zeta /= double(o.replicas);
  out.covariance = cov_sum / double(o.replicas);
  out.lag_window = static_cast<int>(std::lround(window_sum / o.replicas));
  out.standard_error = Eigen::MatrixXd::Zero(m, m);
  if (o.replicas > 1) {
    for (const auto& e : estimates) out.standard_error += (e - out.zeta).cwiseAbs2();
    out.standard_error = (out.standard_error / double(o.replicas - 1) / double(o.replicas)).cwiseSqrt();
  } else {
    // One trajectory: the Madras-Sokal large-n error per entry.
    const double factor = std::sqrt(2.0 * (2.0 * out.lag_window + 1.0) / n);
    out.standard_error = (2.0 * out.zeta - out.covariance).cwiseAbs() * factor;
  }
  const double scale = out.zeta.cwiseAbs().maxCoeff();
  out.accuracy = scale > 0 ? out.standard_error.maxCoeff() / scale : 0.0;
  return out;
}

}  // namespace

FrictionTensor IntegratedCorrelation(const Mdp& mdp, const MaxEntSolution& solution,
                                     const Eigen::MatrixXd& pair_features, const FrictionOptions& options) {
  RequireValid(options, "friction options");
  Require(pair_features.rows() == mdp.num_pairs() && pair_features.cols() >= 1 && pair_features.allFinite(),
          "friction: features must be a finite (S*A) x m matrix");
  Require(solution.policy.rows() == mdp.num_states() && solution.chain,
          "friction: the MaxEnt solution does not belong to this MDP");
  const int period = mdp::CheckUnichain(mdp);
  Require(period == 1, "friction: the optimal chain of MDP '" + mdp.name() + "' has period " + std::to_string(period) +
                           "; sum_t C(t) does not converge for a periodic chain");
  FrictionTensor out;
  switch (options.method) {
    case FrictionMethod::kExact:
      out = Exact(mdp, solution, pair_features);
      break;
    case FrictionMethod::kTruncated:
      out = Truncated(mdp, solution, pair_features, options);
      break;
    case FrictionMethod::kSampled:
      out = Sampled(mdp, solution, pair_features, options);
      break;
  }
  out.method = options.method;
  out.beta = 1.0;
  Require(out.zeta.allFinite(), "friction: the " + ToString(options.method) + " sum is not finite");
  out.metric = 0.5 * (out.zeta + out.zeta.transpose());
  return out;
}

FrictionTensor ComputeFriction(const Mdp& mdp, const MaxEntSolution& solution, const FrictionOptions& options) {
  ThrowIfInterrupted();  // a curriculum computes one per stage (core/interrupt.h)
  FrictionTensor out = IntegratedCorrelation(mdp, solution, mdp.features(), options);
  const double beta = 1.0 / solution.alpha;
  out.beta = beta;
  out.zeta *= beta;
  out.metric *= beta;
  if (out.standard_error.size()) out.standard_error *= beta;
  return out;
}

}  // namespace taskgeo::geometry
