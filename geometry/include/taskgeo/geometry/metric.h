#pragma once
// The Metric interface (definitions §3): a Riemannian metric g(lambda) on a box of
// reward parameters, with its first derivatives, from which every geodesic
// solver works. Implementations:
//   - closed-form manifolds (this header): the Poincare half-plane, the unit
//     sphere and a flat metric in warped coordinates, each with its distance;
//   - CallbackMetric (this header): a user's g(lambda), with or without dg;
//   - SampledMetric (metric_sampled.h): a MetricField interpolated smoothly;
//   - MdpMetric (metric_mdp.h): the exact friction metric of an MDP,
//     evaluated on the fly with exact derivatives.
//
// Degenerate (semi-definite) and huge metrics are normal in RL task spaces
// (definitions §2: rank one where a corner is never visited, ~1e9 on the grid
// world's ridge). A Metric returns g as it is; a solver that needs g to be
// invertible works with the regularised g + eps I (Regularized()) and
// reports the eps it used.
#include <Eigen/Dense>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace taskgeo::geometry {

// A box lower <= lambda <= upper (infinite bounds allowed); with open = true
// the inequalities are strict (the half-plane's y > 0, the sphere's poles).
struct Domain {
  Eigen::VectorXd lower, upper;
  bool open = false;

  int dimension() const { return static_cast<int>(lower.size()); }
  bool Contains(const Eigen::VectorXd& lambda) const;
  std::string ToString() const;
  // The whole of R^L.
  static Domain Unbounded(int dimension);
};

class Metric {
 public:
  virtual ~Metric() = default;
  Metric(const Metric&) = delete;
  Metric& operator=(const Metric&) = delete;

  virtual std::string name() const = 0;
  const Domain& domain() const { return domain_; }
  int dimension() const { return domain_.dimension(); }

  // g(lambda), L x L symmetric positive semi-definite, and, when dg is not
  // null, (*dg)[k] = d g / d lambda_k. Throws taskgeo::Error naming lambda
  // when it lies outside the domain or when g or dg is not finite.
  void Evaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg = nullptr) const;
  Eigen::MatrixXd G(const Eigen::VectorXd& lambda) const;
  // v^T g(lambda) v, the squared speed of the velocity v at lambda: all a
  // length integrand needs. One evaluation, checked like Evaluate; a
  // metric may compute it without forming g (SampledMetric does).
  double SquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const;
  // Evaluate with dg, plus (*d2g)[i][j] = d^2 g / d lambda_i d lambda_j
  // (for Newton's method on a path energy). One evaluation where the metric
  // has them in closed form (SampledMetric); otherwise forward differences
  // of dg, step 1e-7 max(1, |lambda_j|) towards the inside of the domain,
  // which cost (and count) dimension() more evaluations.
  void EvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                      std::vector<std::vector<Eigen::MatrixXd>>* d2g) const;

  // g is C^k on its domain (its derivatives up to order k are continuous):
  // kAnalytic for the closed forms, callbacks and the MDP metric; 1 or 2
  // for a sampled field (monotone or spline patches). An ODE integrator
  // caps its order by it (shooting.h).
  static constexpr int kAnalytic = 1000;
  virtual int smoothness() const { return kAnalytic; }
  // How g between samples is made: a sampled field's interpolant
  // ("limited", "monotone", "spline"); empty for a metric evaluated exactly.
  // Solvers copy it into their summary, so a result names the metric it
  // was computed on.
  virtual std::string interpolant() const { return ""; }

  // Calls of Evaluate so far (thread-safe): the solvers' cost measure.
  int64_t evaluations() const { return evaluations_.load(std::memory_order_relaxed); }

 protected:
  explicit Metric(Domain domain);
  // lambda is finite and inside the domain; g is to be filled, and dg (when
  // not null) sized to dimension() matrices.
  virtual void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                          std::vector<Eigen::MatrixXd>* dg) const = 0;
  // lambda as for DoEvaluate, velocity of size dimension(). Default: from DoEvaluate's g.
  virtual double DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const;
  // lambda as for DoEvaluate; g, dg and d2g sized. Default: the differences above.
  virtual void DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                                std::vector<std::vector<Eigen::MatrixXd>>* d2g) const;

 private:
  // Throws unless lambda has the right size and lies in the domain; counts an evaluation.
  void CheckAndCount(const Eigen::VectorXd& lambda) const;
  Domain domain_;
  mutable std::atomic<int64_t> evaluations_{0};
};

// g + eps I: what a solver with regularisation eps works with.
Eigen::MatrixXd Regularized(const Eigen::MatrixXd& g, double eps);

// Christoffel symbols of the second kind, gamma[k](i, j) = Gamma^k_ij =
// 1/2 g^{kl} (d_i g_lj + d_j g_li - d_l g_ij), from g (already regularised
// if it needs to be) and its derivatives.
std::vector<Eigen::MatrixXd> Christoffel(const Eigen::MatrixXd& g, const std::vector<Eigen::MatrixXd>& dg);
std::vector<Eigen::MatrixXd> ChristoffelSymbols(const Metric& metric, const Eigen::VectorXd& lambda,
                                                double regularization = 0);

// Gaussian curvature of a 2-D metric, K = R_1212 / det g with
// R^a_bcd = d_c Gamma^a_db - d_d Gamma^a_cb + Gamma^a_ce Gamma^e_db - Gamma^a_de Gamma^e_cb.
// The Christoffels use the metric's exact first derivatives; their own
// derivatives are central differences with step h_k = step * max(1, |lambda_k|)
// (error O(h^2), ~1e-8 relative at the default). Sign: the sphere has K = +1,
// the half-plane K = -1.
double GaussianCurvature(const Metric& metric, const Eigen::VectorXd& lambda, double regularization = 0,
                         double step = 1e-4);

// ---- User callback -------------------------------------------------------
// A metric given as a function. Without dg_fn the derivatives are central
// differences, h_k = fd_step * max(1, |lambda_k|) (one-sided where a central
// step would leave the domain): error O(h^2) relative to d^3 g.
class CallbackMetric : public Metric {
 public:
  using MetricFn = std::function<Eigen::MatrixXd(const Eigen::VectorXd&)>;
  using DerivativeFn = std::function<std::vector<Eigen::MatrixXd>(const Eigen::VectorXd&)>;
  CallbackMetric(std::string name, Domain domain, MetricFn g_fn, DerivativeFn dg_fn = {}, double fd_step = 1e-6);
  std::string name() const override { return name_; }

 protected:
  void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override;

 private:
  std::string name_;
  MetricFn g_fn_;
  DerivativeFn dg_fn_;
  double fd_step_;
};

// ---- Evaluation budget -----------------------------------------------------
// Another metric, unchanged, that throws taskgeo::Error once `budget`
// evaluations (of any kind) have been made through it: a solve or path
// integral that would run for hours ends with a message naming the budget
// and its flag instead. The message says what usually causes it (an
// endpoint on, or a path along, a wall of the field, where the quadrature
// keeps bisecting). Solvers treat a failed evaluation as a rejected step,
// so their own error may not name the budget: exhausted() tells, and
// Exhausted() is the message to report instead.
class BudgetedMetric : public Metric {
 public:
  BudgetedMetric(std::shared_ptr<const Metric> inner, int64_t budget, std::string flag = "the evaluation budget");
  std::string name() const override { return inner_->name(); }
  bool exhausted() const { return exhausted_.load(std::memory_order_relaxed); }
  std::string Exhausted() const;
  int smoothness() const override { return inner_->smoothness(); }
  std::string interpolant() const override { return inner_->interpolant(); }

 protected:
  void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override;
  double DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const override;
  void DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                        std::vector<std::vector<Eigen::MatrixXd>>* d2g) const override;

 private:
  void Spend() const;
  std::shared_ptr<const Metric> inner_;
  int64_t budget_;
  std::string flag_;
  mutable std::atomic<bool> exhausted_{false};
};

// ---- Closed-form manifolds (definitions §3) ----------------------------------------
// Poincare half-plane, (x, y), y > 0: g = (dx^2 + dy^2) / y^2, K = -1.
std::shared_ptr<const Metric> PoincareHalfPlane();
// The hyperbolic half-space of dimension n >= 2, x_n > 0: g = I / x_n^2
// (sectional curvature -1; n = 2 is the half-plane above, name "poincare",
// else "hyperbolic-n").
std::shared_ptr<const Metric> HyperbolicHalfSpace(int dimension);
// arccosh(1 + |p - q|^2 / (2 p_n q_n)), p_n, q_n the last coordinates (any dimension >= 2).
double PoincareDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// Unit sphere in (theta, phi), 0 < theta < pi: g = dtheta^2 + sin^2(theta) dphi^2, K = 1.
std::shared_ptr<const Metric> UnitSphere();
// Great-circle distance (haversine form: accurate for near and far points).
double SphereDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// The Euclidean plane in the warped coordinates u = (x, y + shear x^2):
// g = J^T J with J = du/d(x, y), K = 0, geodesics are parabola-like curves
// in (x, y) and the distance is |u(p) - u(q)|.
std::shared_ptr<const Metric> WarpedFlat(double shear = 0.5);
double WarpedFlatDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q, double shear = 0.5);

}  // namespace taskgeo::geometry
