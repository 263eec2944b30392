#include "taskgeo/geometry/autocovariance.h"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <mutex>

#include "taskgeo/core/error.h"

namespace taskgeo::geometry {

const SpellingTable<LagWindow>& Spellings(LagWindow) {
  static const SpellingTable<LagWindow> table{"lag window", {{LagWindow::kFull, "full"}, {LagWindow::kSokal, "sokal"}}};
  return table;
}

namespace {
std::mutex& PlannerMutex() {
  static std::mutex m;
  return m;
}
// Smallest 2^a 3^b 5^c >= n: sizes FFTW transforms fast.
int GoodSize(int n) {
  for (int m = n;; ++m) {
    int r = m;
    for (int p : {2, 3, 5})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}
}  // namespace

struct AutocovarianceFft::Plans {
  int padded;
  double* real;
  fftw_complex* spectrum;
  fftw_complex* spectrum2;
  fftw_plan forward, backward;
};

AutocovarianceFft::AutocovarianceFft(int n) : n_(n), plans_(std::make_unique<Plans>()) {
  Require(n >= 2, "autocovariance: a series needs at least 2 samples, got " + std::to_string(n));
  Plans& p = *plans_;
  p.padded = GoodSize(2 * n);
  const int half = p.padded / 2 + 1;
  std::lock_guard<std::mutex> lock(PlannerMutex());
  p.real = fftw_alloc_real(static_cast<size_t>(p.padded));
  p.spectrum = fftw_alloc_complex(static_cast<size_t>(half));
  p.spectrum2 = fftw_alloc_complex(static_cast<size_t>(half));
  p.forward = fftw_plan_dft_r2c_1d(p.padded, p.real, p.spectrum, FFTW_ESTIMATE);
  p.backward = fftw_plan_dft_c2r_1d(p.padded, p.spectrum, p.real, FFTW_ESTIMATE);
}

AutocovarianceFft::~AutocovarianceFft() {
  std::lock_guard<std::mutex> lock(PlannerMutex());
  fftw_destroy_plan(plans_->forward);
  fftw_destroy_plan(plans_->backward);
  fftw_free(plans_->real);
  fftw_free(plans_->spectrum);
  fftw_free(plans_->spectrum2);
}

std::vector<double> AutocovarianceFft::Autocovariance(const double* x) {
  Plans& p = *plans_;
  double mean = 0;
  for (int t = 0; t < n_; ++t) mean += x[t];
  mean /= n_;
  for (int t = 0; t < n_; ++t) p.real[t] = x[t] - mean;
  for (int t = n_; t < p.padded; ++t) p.real[t] = 0;
  fftw_execute(p.forward);
  const int half = p.padded / 2 + 1;
  for (int k = 0; k < half; ++k) {
    const double re = p.spectrum[k][0], im = p.spectrum[k][1];
    p.spectrum[k][0] = re * re + im * im;
    p.spectrum[k][1] = 0;
  }
  fftw_execute(p.backward);
  std::vector<double> c(static_cast<size_t>(n_));
  for (int k = 0; k < n_; ++k) c[static_cast<size_t>(k)] = p.real[k] / (double(p.padded) * double(n_ - k));
  return c;
}

std::vector<Eigen::MatrixXd> AutocovarianceFft::CrossCovariance(const Eigen::MatrixXd& series, int max_lag) {
  Require(series.rows() == n_, "autocovariance: series length does not match the plan");
  Require(max_lag >= 0 && max_lag < n_, "autocovariance: max_lag out of range");
  Plans& p = *plans_;
  const int m = static_cast<int>(series.cols()), half = p.padded / 2 + 1;
  std::vector<std::vector<std::complex<double>>> spectra(static_cast<size_t>(m),
                                                         std::vector<std::complex<double>>(static_cast<size_t>(half)));
  for (int i = 0; i < m; ++i) {
    const double mean = series.col(i).mean();
    for (int t = 0; t < n_; ++t) p.real[t] = series(t, i) - mean;
    for (int t = n_; t < p.padded; ++t) p.real[t] = 0;
    fftw_execute(p.forward);
    for (int k = 0; k < half; ++k)
      spectra[static_cast<size_t>(i)][static_cast<size_t>(k)] = {p.spectrum[k][0], p.spectrum[k][1]};
  }
  std::vector<Eigen::MatrixXd> out(static_cast<size_t>(max_lag) + 1, Eigen::MatrixXd(m, m));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      // sum_t a(t+k) b(t) = IFFT( A conj(B) )[k]
      for (int k = 0; k < half; ++k) {
        const std::complex<double> v = spectra[static_cast<size_t>(i)][static_cast<size_t>(k)] *
                                       std::conj(spectra[static_cast<size_t>(j)][static_cast<size_t>(k)]);
        p.spectrum[k][0] = v.real();
        p.spectrum[k][1] = v.imag();
      }
      fftw_execute(p.backward);
      for (int k = 0; k <= max_lag; ++k)
        out[static_cast<size_t>(k)](i, j) = p.real[k] / (double(p.padded) * double(n_ - k));
    }
  return out;
}

LagSum SumLags(const std::vector<double>& c, const LagSumOptions& options) {
  const int n = static_cast<int>(c.size());
  Require(n >= 1, "lag sum: empty autocovariance");
  LagSum out;
  out.variance = c[0];
  out.samples = n;
  int M = n - 1;
  if (options.window == LagWindow::kSokal && c[0] > 0) {
    out.resolved = false;
    double tau = 0.5;  // tau_int(M) = 1/2 + sum_{k=1}^{M} C(k)/C(0)
    M = n - 1;
    for (int k = 1; k < n; ++k) {
      tau += c[static_cast<size_t>(k)] / c[0];
      if (k >= options.sokal_c * tau) {
        M = k;
        out.resolved = true;
        break;
      }
    }
  }
  double one = 0;
  for (int k = 0; k <= M; ++k) one += c[static_cast<size_t>(k)];
  out.one_sided = one;
  out.two_sided = 2 * one - c[0];
  out.window = M;
  out.standard_error = std::sqrt(2.0 * (2.0 * M + 1.0) / n) * std::abs(out.two_sided);
  return out;
}

}  // namespace taskgeo::geometry
