#pragma once
// The 1-D friction of the inverse temperature, estimated from a recorded
// reward sequence (docs/mew.md):
//
//   zeta(beta) = sum_{k>=0} C(k),  C(k) = E[dr_{t+k} dr_t],  dr = r - E[r]
//
// (no beta prefactor), i.e. the one-sided integrated autocovariance. The
// sample autocovariance normalises lag k by (n - k). Summing it over every
// lag (what the authors' code does) is not an estimate: with 1/n
// normalisation the full one-sided sum of a mean-centred series is exactly
// C(0)/2 whatever the data, and with 1/(n - k) its variance grows like
// log n. The consistent estimators here cut the lags off (Sokal's window,
// Geyer's initial sequences) or replace them by batch means, and each
// returns a standard error.
//
// Two ways to get the autocovariance:
//   - RewardFrictionEstimator: the whole window at once by FFT;
//   - RollingAutocovariance: lagged sums for lags 0..L kept up to date as
//     rewards arrive and leave a sliding window, O(L) per reward.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/geometry/autocovariance.h"
#include "taskgeo/mdp/mdp.h"
#include "taskgeo/rl/types.h"

namespace taskgeo::rl {

struct FrictionOptions {
  FrictionWindow window = FrictionWindow::kSokal;
  double sokal_c = 5.0;  // sokal: window constant c (Sokal suggests 4..10)
};

// The friction of a reward window: a lag sum (geometry/autocovariance.h).
// standard_error here: lag windows take Bartlett's large-n variance of a
// lag-window sum, sum_{|k|<=M} w_k C(k) with w_0 = 1, w_k = 1/2:
//   n Var = 2 sum_{k,l} w_k w_l g(l - k),  g(d) = sum_m C(m) C(m + d),
// which for M beyond the correlation time is (M + 3/2) S2^2 + g(0)/2
// (g(0) from the lags summed); batch means S2 sqrt(2/(B-1)) / 2.
using RewardFriction = geometry::LagSum;

// zeta from the autocovariance c[0..L] of a series of n samples (L <= n-1;
// lags beyond L count as unavailable). Lag windows only: batch means needs
// the series (BatchMeansFriction). Throws on an empty c.
RewardFriction SumFriction(const std::vector<double>& c, int64_t n, const FrictionOptions& options);
// zeta by batch means of x[0..n-1] (n >= 8).
RewardFriction BatchMeansFriction(const double* x, int64_t n, double variance);

// FFT estimate over a whole window; keeps the FFTW plan of the last length.
class RewardFrictionEstimator {
 public:
  explicit RewardFrictionEstimator(FrictionOptions options = {});
  // rewards[0..n-1], oldest first; n >= 2 (batch means: n >= 8). Throws
  // taskgeo::Error on too few rewards or a non-finite one (naming its index).
  RewardFriction Estimate(const double* rewards, int64_t n);
  const FrictionOptions& options() const { return options_; }

 private:
  FrictionOptions options_;
  std::unique_ptr<geometry::AutocovarianceFft> fft_;
};

// Sliding-window autocovariance for lags 0..max_lag.
//
// Keeps raw lagged products P_k = sum_t y_t y_{t-k} of y = r - shift over the
// window (shift = the first reward seen, so the products stay of the size of
// the fluctuations, not of the mean), adding the new reward's max_lag + 1
// products and removing the leaving reward's. The centred, (n - k)-normalised
// C(k) follows from P_k and the window's head and tail partial sums:
//
//   C(k) = [P_k - ybar (T - head_k) - ybar (T - tail_k) + (n - k) ybar^2] / (n - k),
//
// T = sum y, head_k / tail_k = sums of the first / last k values. Rounding
// from the incremental updates is cleared by an exact recomputation every
// `capacity` pushes (amortised O(max_lag) per reward).
class RollingAutocovariance {
 public:
  // capacity: the window N (>= 2); max_lag in [0, N-1].
  RollingAutocovariance(int64_t capacity, int max_lag);

  void Push(double reward);
  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int max_lag() const { return max_lag_; }
  // C(k) for k = 0..min(max_lag, size - 1); needs size >= 2.
  std::vector<double> Autocovariance() const;
  // The friction from the lags held (window rule of `options` within
  // max_lag; batch means from the window's rewards).
  RewardFriction Estimate(const FrictionOptions& options) const;
  // The window's rewards, oldest first.
  std::vector<double> Window() const;

  // Complete state for checkpoints (the window and the sums, exactly).
  struct State {
    int64_t capacity = 0;
    int max_lag = 0;
    double shift = 0;
    bool has_shift = false;
    int64_t pushes_since_refresh = 0;
    std::vector<double> window;    // oldest first
    std::vector<double> products;  // P_k, k = 0..max_lag
    double total = 0;              // sum of the window's y
  };
  State GetState() const;
  static RollingAutocovariance FromState(const State& state);

 private:
  // y, i from the oldest. Every value is stored twice, at p and p + N, so
  // the window is contiguous from head_ and the hot loops need no modulo.
  double At(int64_t i) const { return ring_[static_cast<size_t>(head_ + i)]; }
  void Refresh();

  int64_t capacity_;
  int max_lag_;
  std::vector<double> ring_;  // y = r - shift, 2N entries
  int64_t head_ = 0, size_ = 0;
  double shift_ = 0;
  bool has_shift_ = false;
  double total_ = 0;
  std::vector<double> products_;
  int64_t pushes_since_refresh_ = 0;
};

// Rewards r(x_t) of one trajectory x_0..x_{n-1} of the pair chain of
// `policy` (S x A), x_0 drawn from the stationary pair law `pair_distribution`,
// so the sequence is stationary from its first sample. Reproducible for a seed.
std::vector<double> SampleRewardSeries(const mdp::Mdp& mdp, const Eigen::MatrixXd& policy,
                                       const Eigen::VectorXd& pair_distribution, const Eigen::VectorXd& reward,
                                       int64_t n, uint64_t seed);

}  // namespace taskgeo::rl
