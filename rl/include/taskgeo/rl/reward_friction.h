#pragma once
// The 1-D friction of the inverse temperature, estimated from a recorded
// reward sequence (SPEC 5):
//
//   zeta(beta) = sum_{k>=0} C(k),  C(k) = E[dr_{t+k} dr_t],  dr = r - E[r]
//
// (no beta prefactor). Two estimators, both normalising lag k by (n - k):
//   - RewardFrictionEstimator: the whole window at once by FFT (what the
//     reference code recomputes at every gradient step);
//   - RollingAutocovariance: lagged sums for lags 0..L kept up to date as
//     rewards arrive and leave a sliding window, O(L) per reward.
#include <cstdint>
#include <memory>
#include <vector>

#include "taskgeo/geometry/autocovariance.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::rl {

struct RewardFriction {
  double one_sided = 0;       // zeta = sum_{k=0}^{M} C(k): the MEW friction
  double two_sided = 0;       // S2 = C(0) + 2 sum_{k=1}^{M} C(k): the bregman metric's sum
  double variance = 0;        // C(0)
  double standard_error = 0;  // of one_sided (geometry::SumLags: Madras-Sokal)
  int window = 0;             // M, the last lag summed
  int64_t samples = 0;        // n
};

// FFT estimate over a whole window; keeps the FFTW plan of the last length.
class RewardFrictionEstimator {
 public:
  explicit RewardFrictionEstimator(geometry::LagSumOptions lags = {});
  // rewards[0..n-1], oldest first; n >= 2. Throws taskgeo::Error on n < 2
  // or a non-finite reward (naming its index).
  RewardFriction Estimate(const double* rewards, int64_t n);
  const geometry::LagSumOptions& lags() const { return lags_; }

 private:
  geometry::LagSumOptions lags_;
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
  // The friction from the lags held (window rule of `lags`, within max_lag).
  RewardFriction Estimate(const geometry::LagSumOptions& lags) const;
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
