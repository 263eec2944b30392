#include "taskgeo/rl/reward_friction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "taskgeo/core/error.h"

namespace taskgeo::rl {

namespace {

// Bartlett's standard error of sum_{k=0}^{M} C(k) (see RewardFriction).
double LagWindowStandardError(const std::vector<double>& c, int M, double two_sided, int64_t n) {
  double g0 = c[0] * c[0];
  for (int k = 1; k <= M; ++k) g0 += 2 * c[static_cast<size_t>(k)] * c[static_cast<size_t>(k)];
  return std::sqrt(((M + 1.5) * two_sided * two_sided + 0.5 * g0) / double(n));
}

}  // namespace

RewardFriction SumFriction(const std::vector<double>& c, int64_t n, const FrictionOptions& options) {
  Require(!c.empty(), "friction: empty autocovariance");
  Require(options.window != FrictionWindow::kBatchMeans, "friction: batch means needs the series, not its lags");
  const int L = static_cast<int>(c.size()) - 1;
  RewardFriction f;
  f.variance = c[0];
  f.samples = n;
  if (!(c[0] > 0)) return f;  // a constant series: no fluctuation, zeta = 0 exactly
  double one = c[0];
  int M = 0;
  switch (options.window) {
    case FrictionWindow::kSokal: {
      f.resolved = false;
      double tau = 0.5;  // tau_int(M)
      for (int k = 1; k <= L; ++k) {
        tau += c[static_cast<size_t>(k)] / c[0];
        one += c[static_cast<size_t>(k)];
        M = k;
        if (k >= options.sokal_c * tau) {
          f.resolved = true;
          break;
        }
      }
      break;
    }
    case FrictionWindow::kGeyerMonotone:
    case FrictionWindow::kGeyerPositive: {
      f.resolved = false;
      one = 0;
      double previous = std::numeric_limits<double>::infinity();
      for (int m = 0; 2 * m + 1 <= L; ++m) {
        double pair = c[static_cast<size_t>(2 * m)] + c[static_cast<size_t>(2 * m + 1)];
        if (pair <= 0) {
          f.resolved = true;
          break;
        }
        if (options.window == FrictionWindow::kGeyerMonotone) pair = std::min(pair, previous);
        previous = pair;
        one += pair;
        M = 2 * m + 1;
      }
      break;
    }
    case FrictionWindow::kReferenceCode:
      for (int k = 1; k <= L; ++k) one += c[static_cast<size_t>(k)];
      M = L;
      break;
    case FrictionWindow::kBatchMeans:
      break;  // refused above
  }
  f.one_sided = one;
  f.two_sided = 2 * one - c[0];
  f.window = M;
  f.standard_error = LagWindowStandardError(c, M, f.two_sided, n);
  return f;
}

RewardFriction BatchMeansFriction(const double* x, int64_t n, double variance) {
  Require(n >= 8, "friction: batch means needs at least 8 rewards, got " + std::to_string(n));
  const int64_t b = static_cast<int64_t>(std::floor(std::sqrt(double(n)))), B = n / b;
  // The most recent B * b rewards.
  const double* first = x + (n - B * b);
  std::vector<double> means(static_cast<size_t>(B));
  double grand = 0;
  for (int64_t j = 0; j < B; ++j) {
    double s = 0;
    for (int64_t i = 0; i < b; ++i) s += first[j * b + i];
    grand += (means[static_cast<size_t>(j)] = s / double(b));
  }
  grand /= double(B);
  double ss = 0;
  for (double m : means) ss += (m - grand) * (m - grand);
  RewardFriction f;
  f.variance = variance;
  f.samples = n;
  f.window = static_cast<int>(b);
  f.two_sided = double(b) * ss / double(B - 1);
  f.one_sided = 0.5 * (f.two_sided + variance);
  f.standard_error = 0.5 * f.two_sided * std::sqrt(2.0 / double(B - 1));
  return f;
}

RewardFrictionEstimator::RewardFrictionEstimator(FrictionOptions options) : options_(options) {}

RewardFriction RewardFrictionEstimator::Estimate(const double* rewards, int64_t n) {
  Require(n >= 2, "reward friction: needs at least 2 rewards, got " + std::to_string(n));
  Require(n <= INT32_MAX, "reward friction: window of " + std::to_string(n) + " rewards is too long");
  for (int64_t i = 0; i < n; ++i)
    if (!std::isfinite(rewards[i])) throw Error("reward friction: reward " + std::to_string(i) + " is not finite");
  if (!fft_ || fft_->length() != n) fft_ = std::make_unique<geometry::AutocovarianceFft>(static_cast<int>(n));
  const std::vector<double> c = fft_->Autocovariance(rewards);
  if (options_.window == FrictionWindow::kBatchMeans) return BatchMeansFriction(rewards, n, c[0]);
  return SumFriction(c, n, options_);
}

RollingAutocovariance::RollingAutocovariance(int64_t capacity, int max_lag) : capacity_(capacity), max_lag_(max_lag) {
  Require(capacity >= 2, "rolling autocovariance: capacity must be >= 2, got " + std::to_string(capacity));
  Require(max_lag >= 0 && max_lag < capacity,
          "rolling autocovariance: max_lag must lie in [0, capacity - 1], got " + std::to_string(max_lag));
  ring_.assign(2 * static_cast<size_t>(capacity), 0.0);
  products_.assign(static_cast<size_t>(max_lag) + 1, 0.0);
}

void RollingAutocovariance::Push(double reward) {
  if (!std::isfinite(reward))
    throw Error("rolling autocovariance: reward " + std::to_string(reward) + " is not finite");
  if (!has_shift_) {
    shift_ = reward;
    has_shift_ = true;
  }
  const double y = reward - shift_;
  if (size_ == capacity_) {
    const double oldest = At(0);
    const int64_t lags = std::min<int64_t>(max_lag_, size_ - 1);
    const double* w = ring_.data() + head_;
    double* p = products_.data();
    for (int64_t k = 0; k <= lags; ++k) p[k] -= oldest * w[k];
    total_ -= oldest;
    head_ = (head_ + 1) % capacity_;
    --size_;
  }
  const size_t slot = static_cast<size_t>((head_ + size_) % capacity_);
  ring_[slot] = ring_[slot + static_cast<size_t>(capacity_)] = y;
  ++size_;
  const int64_t lags = std::min<int64_t>(max_lag_, size_ - 1);
  const double* newest = ring_.data() + head_ + size_ - 1;
  double* p = products_.data();
  for (int64_t k = 0; k <= lags; ++k) p[k] += y * newest[-k];
  total_ += y;
  if (++pushes_since_refresh_ >= capacity_) Refresh();
}

void RollingAutocovariance::Refresh() {
  std::fill(products_.begin(), products_.end(), 0.0);
  total_ = 0;
  for (int64_t i = 0; i < size_; ++i) {
    const double y = At(i);
    total_ += y;
    const int64_t lags = std::min<int64_t>(max_lag_, i);
    for (int64_t k = 0; k <= lags; ++k) products_[static_cast<size_t>(k)] += y * At(i - k);
  }
  pushes_since_refresh_ = 0;
}

std::vector<double> RollingAutocovariance::Autocovariance() const {
  Require(size_ >= 2, "rolling autocovariance: needs at least 2 rewards, has " + std::to_string(size_));
  const int64_t n = size_, lags = std::min<int64_t>(max_lag_, n - 1);
  const double mean = total_ / double(n);
  std::vector<double> c(static_cast<size_t>(lags) + 1);
  double head = 0, tail = 0;  // sums of the first / last k values
  for (int64_t k = 0; k <= lags; ++k) {
    if (k > 0) {
      head += At(k - 1);
      tail += At(n - k);
    }
    const double m = double(n - k);
    c[static_cast<size_t>(k)] =
        (products_[static_cast<size_t>(k)] - mean * (total_ - head) - mean * (total_ - tail) + m * mean * mean) / m;
  }
  return c;
}

RewardFriction RollingAutocovariance::Estimate(const FrictionOptions& options) const {
  const std::vector<double> c = Autocovariance();
  if (options.window == FrictionWindow::kBatchMeans) {
    const std::vector<double> w = Window();
    return BatchMeansFriction(w.data(), size_, c[0]);
  }
  return SumFriction(c, size_, options);
}

std::vector<double> RollingAutocovariance::Window() const {
  std::vector<double> w(static_cast<size_t>(size_));
  for (int64_t i = 0; i < size_; ++i) w[static_cast<size_t>(i)] = At(i) + shift_;
  return w;
}

RollingAutocovariance::State RollingAutocovariance::GetState() const {
  State s;
  s.capacity = capacity_;
  s.max_lag = max_lag_;
  s.shift = shift_;
  s.has_shift = has_shift_;
  s.pushes_since_refresh = pushes_since_refresh_;
  s.window.resize(static_cast<size_t>(size_));
  for (int64_t i = 0; i < size_; ++i) s.window[static_cast<size_t>(i)] = At(i);
  s.products = products_;
  s.total = total_;
  return s;
}

RollingAutocovariance RollingAutocovariance::FromState(const State& s) {
  RollingAutocovariance r(s.capacity, s.max_lag);
  Require(static_cast<int64_t>(s.window.size()) <= s.capacity && s.products.size() == size_t(s.max_lag) + 1,
          "rolling autocovariance: inconsistent saved state");
  r.shift_ = s.shift;
  r.has_shift_ = s.has_shift;
  r.pushes_since_refresh_ = s.pushes_since_refresh;
  r.size_ = static_cast<int64_t>(s.window.size());
  for (int64_t i = 0; i < r.size_; ++i)
    r.ring_[static_cast<size_t>(i)] = r.ring_[static_cast<size_t>(i + s.capacity)] = s.window[static_cast<size_t>(i)];
  r.products_ = s.products;
  r.total_ = s.total;
  return r;
}

std::vector<double> SampleRewardSeries(const mdp::Mdp& mdp, const Eigen::MatrixXd& policy,
                                       const Eigen::VectorXd& pair_distribution, const Eigen::VectorXd& reward,
                                       int64_t n, uint64_t seed) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Require(policy.rows() == S && policy.cols() == A, "reward series: policy must be S x A");
  Require(pair_distribution.size() == mdp.num_pairs() && reward.size() == mdp.num_pairs(),
          "reward series: pair distribution and reward need S*A entries");
  Require(n >= 1, "reward series: length must be >= 1, got " + std::to_string(n));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto draw = [&](auto weight, int count) {
    double u = uniform(rng), acc = 0;
    for (int i = 0; i < count - 1; ++i)
      if (u < (acc += weight(i))) return i;
    return count - 1;
  };
  int x = draw([&](int i) { return pair_distribution[i]; }, mdp.num_pairs());
  std::vector<double> out(static_cast<size_t>(n));
  for (int64_t t = 0; t < n; ++t) {
    out[static_cast<size_t>(t)] = reward[x];
    const mdp::Transition* first = mdp.begin(x);
    const int count = static_cast<int>(mdp.end(x) - first);
    const int s = first[draw([&](int i) { return first[i].probability; }, count)].next_state;
    x = mdp.Pair(s, draw([&](int a) { return policy(s, a); }, A));
  }
  return out;
}

}  // namespace taskgeo::rl
