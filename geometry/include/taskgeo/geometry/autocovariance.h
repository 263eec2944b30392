#pragma once
// Autocovariance of a recorded sequence and sums over its lags: what an RL
// agent can compute from its own rewards or features (definitions §2, §5).
//
//   C(k) = 1/(n-k) sum_{t=0}^{n-1-k} (x_{t+k} - xbar)(x_t - xbar),
//
// computed by FFT with zero padding to >= 2n (Wiener-Khinchin), so the
// circular wrap-around never mixes lags.
#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "taskgeo/core/spellings.h"

namespace taskgeo::geometry {

// Which lags enter the sum.
enum class LagWindow {
  kFull,   // all n lags: the reference implementation; very noisy
  kSokal,  // Sokal's automatic window: the smallest M with M >= c tau_int(M)
};
// Spellings: "full", "sokal".
const SpellingTable<LagWindow>& Spellings(LagWindow);
using taskgeo::ToString;

struct LagSumOptions {
  LagWindow window = LagWindow::kSokal;
  double sokal_c = 5.0;  // window constant c (Sokal suggests 4..10)
};

// A sum over the lags of an autocovariance: the one home of these numbers,
// for the geometry's feature traces and the rl layer's reward windows
// (rl::RewardFriction is this type).
struct LagSum {
  double one_sided = 0;  // sum_{k=0}^{M} C(k): the friction's sum (definitions §2)
  double two_sided = 0;  // C(0) + 2 sum_{k=1}^{M} C(k)
  double variance = 0;   // C(0)
  int window = 0;        // M, the last lag summed (batch means: the batch length)
  // Standard error of one_sided, by the estimator's own formula: SumLags
  // uses Madras-Sokal's large-n error sqrt(2 (2M + 1) / n) |two_sided| (for
  // the full window it shows how noisy that sum is); rl/reward_friction.h
  // documents its lag windows' and batch means'.
  double standard_error = 0;
  // The window rule was met within the lags available (sokal: some M with
  // M >= c tau_int(M); geyer: a non-positive pair ended the sequence). When
  // false the estimate is a lower bound of unknown quality.
  bool resolved = true;
  int64_t samples = 0;  // n, the length of the series
};

// Reusable FFT plans for sequences of one length n (FFTW). Plan creation is
// serialised internally; Compute() may run concurrently on distinct objects.
class AutocovarianceFft {
 public:
  explicit AutocovarianceFft(int n);
  ~AutocovarianceFft();
  AutocovarianceFft(const AutocovarianceFft&) = delete;
  AutocovarianceFft& operator=(const AutocovarianceFft&) = delete;

  int length() const { return n_; }
  // C(k) for k = 0..n-1 of x[0..n-1].
  std::vector<double> Autocovariance(const double* x);
  // Cross-covariances C_ij(k) = 1/(n-k) sum_t x~_i(t+k) x~_j(t) of the
  // columns of an n x m series: result[k] is the m x m matrix at lag k,
  // for k = 0..max_lag.
  std::vector<Eigen::MatrixXd> CrossCovariance(const Eigen::MatrixXd& series, int max_lag);

 private:
  struct Plans;
  int n_;
  std::unique_ptr<Plans> plans_;
};

// Sums the lags of an autocovariance sequence of a series of length n.
LagSum SumLags(const std::vector<double>& autocovariance, const LagSumOptions& options = {});

}  // namespace taskgeo::geometry
