#include "taskgeo/geometry/metric.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/error.h"
#include "taskgeo/core/interrupt.h"
#include "taskgeo/core/parse.h"

namespace taskgeo::geometry {

namespace {

std::string Format(const Eigen::VectorXd& v) { return "(" + FormatVector(v, 10) + ")"; }

}  // namespace

bool Domain::Contains(const Eigen::VectorXd& x) const {
  if (x.size() != lower.size() || !x.allFinite()) return false;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    if (open ? !(x[k] > lower[k] && x[k] < upper[k]) : !(x[k] >= lower[k] && x[k] <= upper[k])) return false;
  }
  return true;
}

std::string Domain::ToString() const {
  std::ostringstream s;
  s.precision(10);
  for (Eigen::Index k = 0; k < lower.size(); ++k)
    s << (k ? " x " : "") << (open ? "(" : "[") << lower[k] << ", " << upper[k] << (open ? ")" : "]");
  return s.str();
}

Domain Domain::Unbounded(int dimension) {
  const double inf = std::numeric_limits<double>::infinity();
  return Domain{Eigen::VectorXd::Constant(dimension, -inf), Eigen::VectorXd::Constant(dimension, inf), false};
}

Metric::Metric(Domain domain) : domain_(std::move(domain)) {
  Require(domain_.dimension() >= 1 && domain_.upper.size() == domain_.lower.size(),
          "metric: the domain needs matching lower and upper bounds");
  for (int k = 0; k < domain_.dimension(); ++k)
    Require(domain_.lower[k] < domain_.upper[k], "metric: empty domain " + domain_.ToString());
}

// Messages are built only on failure (Require builds its message first):
// these checks run once per evaluation, millions of times in a lattice solve.
void Metric::CheckAndCount(const Eigen::VectorXd& lambda) const {
  ThrowIfInterrupted();  // every solver's inner loop passes here (core/interrupt.h)
  if (lambda.size() != dimension())
    throw Error("metric " + name() + ": lambda has " + std::to_string(lambda.size()) +
                " entries, the metric has dimension " + std::to_string(dimension()));
  if (!domain_.Contains(lambda))
    throw Error("metric " + name() + ": lambda = " + Format(lambda) + " lies outside the domain " + domain_.ToString());
  evaluations_.fetch_add(1, std::memory_order_relaxed);
}

void Metric::Evaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const {
  if (!g) throw Error("metric: Evaluate needs an output matrix");
  CheckAndCount(lambda);
  const int L = dimension();
  g->resize(L, L);
  if (dg) {
    // Reuses the caller's matrices: solvers call this in their inner loops.
    dg->resize(static_cast<size_t>(L));
    for (auto& d : *dg) d.setZero(L, L);
  }
  DoEvaluate(lambda, g, dg);
  bool finite = g->allFinite();
  if (dg)
    for (const auto& d : *dg) finite = finite && d.allFinite();
  if (!finite) throw Error("metric " + name() + ": non-finite metric or derivative at lambda = " + Format(lambda));
}

Eigen::MatrixXd Metric::G(const Eigen::VectorXd& lambda) const {
  Eigen::MatrixXd g;
  Evaluate(lambda, &g);
  return g;
}

double Metric::SquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const {
  if (velocity.size() != dimension())
    throw Error("metric " + name() + ": the velocity has " + std::to_string(velocity.size()) +
                " entries, the metric has dimension " + std::to_string(dimension()));
  CheckAndCount(lambda);
  const double s = DoSquaredSpeed(lambda, velocity);
  if (!std::isfinite(s)) throw Error("metric " + name() + ": non-finite squared speed at lambda = " + Format(lambda));
  return s;
}

void Metric::EvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                            std::vector<std::vector<Eigen::MatrixXd>>* d2g) const {
  if (!g || !dg || !d2g) throw Error("metric: EvaluateSecond needs g, dg and d2g outputs");
  CheckAndCount(lambda);
  const int L = dimension();
  g->resize(L, L);
  dg->resize(static_cast<size_t>(L));
  for (auto& d : *dg) d.setZero(L, L);
  d2g->resize(static_cast<size_t>(L));
  for (auto& row : *d2g) {
    row.resize(static_cast<size_t>(L));
    for (auto& d : row) d.setZero(L, L);
  }
  DoEvaluateSecond(lambda, g, dg, d2g);
  bool finite = g->allFinite();
  for (const auto& d : *dg) finite = finite && d.allFinite();
  for (const auto& row : *d2g)
    for (const auto& d : row) finite = finite && d.allFinite();
  if (!finite) throw Error("metric " + name() + ": non-finite metric or derivatives at lambda = " + Format(lambda));
}

void Metric::DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                              std::vector<std::vector<Eigen::MatrixXd>>* d2g) const {
  DoEvaluate(lambda, g, dg);
  const int L = dimension();
  // Per-thread buffers: solvers call this once per quadrature node.
  thread_local Eigen::VectorXd shifted;
  thread_local Eigen::MatrixXd g_shifted;
  thread_local std::vector<Eigen::MatrixXd> dg_shifted;
  // (*d2g)[i][j] = d/d lambda_j of dg_i, then symmetrised.
  for (int j = 0; j < L; ++j) {
    double h = 1e-7 * std::max(1.0, std::abs(lambda[j]));
    shifted = lambda;
    shifted[j] += h;
    if (!domain_.Contains(shifted)) {
      h = -h;
      shifted[j] = lambda[j] + h;
    }
    if (!domain_.Contains(shifted))
      throw Error("metric " + name() + ": no finite-difference step for d^2 g fits in the domain");
    Evaluate(shifted, &g_shifted, &dg_shifted);
    for (int i = 0; i < L; ++i)
      (*d2g)[static_cast<size_t>(i)][static_cast<size_t>(j)] =
          (dg_shifted[static_cast<size_t>(i)] - (*dg)[static_cast<size_t>(i)]) / h;
  }
  for (size_t i = 0; i < d2g->size(); ++i)
    for (size_t j = i + 1; j < d2g->size(); ++j) (*d2g)[i][j] = (*d2g)[j][i] = 0.5 * ((*d2g)[i][j] + (*d2g)[j][i]);
}

double Metric::DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const {
  const int L = dimension();
  Eigen::MatrixXd g(L, L);
  DoEvaluate(lambda, &g, nullptr);
  return velocity.dot(g * velocity);
}

Eigen::MatrixXd Regularized(const Eigen::MatrixXd& g, double eps) {
  Eigen::MatrixXd out = g;
  out.diagonal().array() += eps;
  return out;
}

std::vector<Eigen::MatrixXd> Christoffel(const Eigen::MatrixXd& g, const std::vector<Eigen::MatrixXd>& dg) {
  const int L = static_cast<int>(g.rows());
  // LDLT keeps working for an ill-conditioned (but regularised) g.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(g);
  Require(ldlt.info() == Eigen::Success, "Christoffel symbols: g is not factorizable (regularise it)");
  std::vector<Eigen::MatrixXd> gamma(static_cast<size_t>(L), Eigen::MatrixXd::Zero(L, L));
  Eigen::VectorXd lowered(L);
  for (int i = 0; i < L; ++i)
    for (int j = i; j < L; ++j) {
      // Gamma_lij, first kind.
      for (int l = 0; l < L; ++l)
        lowered[l] = 0.5 * (dg[static_cast<size_t>(i)](l, j) + dg[static_cast<size_t>(j)](l, i) -
                            dg[static_cast<size_t>(l)](i, j));
      const Eigen::VectorXd raised = ldlt.solve(lowered);
      for (int k = 0; k < L; ++k) gamma[static_cast<size_t>(k)](i, j) = gamma[static_cast<size_t>(k)](j, i) = raised[k];
    }
  return gamma;
}

std::vector<Eigen::MatrixXd> ChristoffelSymbols(const Metric& metric, const Eigen::VectorXd& lambda,
                                                double regularization) {
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  metric.Evaluate(lambda, &g, &dg);
  return Christoffel(Regularized(g, regularization), dg);
}

double GaussianCurvature(const Metric& metric, const Eigen::VectorXd& lambda, double regularization, double step) {
  Require(metric.dimension() == 2, "Gaussian curvature is defined for 2-D metrics; " + metric.name() +
                                       " has dimension " + std::to_string(metric.dimension()));
  Require(step > 0, "Gaussian curvature: step must be positive");
  const auto gamma = ChristoffelSymbols(metric, lambda, regularization);
  // dgamma[c][a](b, d) = d_c Gamma^a_bd
  std::vector<std::vector<Eigen::MatrixXd>> dgamma(2);
  for (int c = 0; c < 2; ++c) {
    const double h = step * std::max(1.0, std::abs(lambda[c]));
    Eigen::VectorXd plus = lambda, minus = lambda;
    plus[c] += h;
    minus[c] -= h;
    const auto gp = ChristoffelSymbols(metric, plus, regularization);
    const auto gm = ChristoffelSymbols(metric, minus, regularization);
    for (int a = 0; a < 2; ++a)
      dgamma[static_cast<size_t>(c)].push_back((gp[static_cast<size_t>(a)] - gm[static_cast<size_t>(a)]) / (2 * h));
  }
  auto G = [&](int a, int b, int d) { return gamma[static_cast<size_t>(a)](b, d); };
  auto dG = [&](int c, int a, int b, int d) { return dgamma[static_cast<size_t>(c)][static_cast<size_t>(a)](b, d); };
  // R^a_{1 0 1} with indices (b, c, d) = (1, 0, 1): R_0101 = g_0a R^a_101.
  Eigen::Vector2d R;
  for (int a = 0; a < 2; ++a) {
    double r = dG(0, a, 1, 1) - dG(1, a, 0, 1);
    for (int e = 0; e < 2; ++e) r += G(a, 0, e) * G(e, 1, 1) - G(a, 1, e) * G(e, 0, 1);
    R[a] = r;
  }
  const Eigen::MatrixXd g = Regularized(metric.G(lambda), regularization);
  return g.row(0).dot(R) / g.determinant();
}

// ---- Callback ----------------------------------------------------------------

CallbackMetric::CallbackMetric(std::string name, Domain domain, MetricFn g_fn, DerivativeFn dg_fn, double fd_step)
    : Metric(std::move(domain)),
      name_(std::move(name)),
      g_fn_(std::move(g_fn)),
      dg_fn_(std::move(dg_fn)),
      fd_step_(fd_step) {
  Require(static_cast<bool>(g_fn_), "callback metric " + name_ + ": g callback is empty");
  Require(fd_step_ > 0, "callback metric " + name_ + ": fd_step must be positive");
}

namespace {

// A user's g must be a metric: finite, symmetric (to 1e-10 of its largest
// entry) and positive semi-definite (lambda_min >= -1e-6 max |lambda|, the
// bound SampledMetric's nodes meet). Without this, an indefinite g gives
// "converged" lengths of an energy that is not one, or a lattice length 0.
void RequireMetricValues(const Eigen::MatrixXd& g, const Eigen::VectorXd& lambda, const std::string& name) {
  auto where = [&] { return "callback metric " + name + ": g at lambda = " + Format(lambda); };
  if (!g.allFinite()) throw Error(where() + " is not finite");
  const double scale = g.cwiseAbs().maxCoeff(), asymmetry = (g - g.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-10 * scale)
    throw Error(where() + " is not symmetric (max |g - g^T| = " + FormatNumber(asymmetry) +
                ", max |g| = " + FormatNumber(scale) + ")");
  if (g.rows() == 0) return;
  const Eigen::VectorXd eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (g + g.transpose()), Eigen::EigenvaluesOnly).eigenvalues();
  const double largest = eig.cwiseAbs().maxCoeff();
  if (eig.minCoeff() < -1e-6 * largest)
    throw Error(where() + " is not positive semi-definite (eigenvalue " + FormatNumber(eig.minCoeff()) + " against " +
                FormatNumber(largest) + ")");
}

}  // namespace

void CallbackMetric::DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                                std::vector<Eigen::MatrixXd>* dg) const {
  const int L = dimension();
  *g = g_fn_(lambda);
  Require(g->rows() == L && g->cols() == L,
          "callback metric " + name_ + ": g must be " + std::to_string(L) + " x " + std::to_string(L));
  RequireMetricValues(*g, lambda, name_);
  if (!dg) return;
  if (dg_fn_) {
    *dg = dg_fn_(lambda);
    Require(dg->size() == static_cast<size_t>(L),
            "callback metric " + name_ + ": dg must hold one matrix per coordinate");
    return;
  }
  for (int k = 0; k < L; ++k) {
    const double h = fd_step_ * std::max(1.0, std::abs(lambda[k]));
    Eigen::VectorXd plus = lambda, minus = lambda;
    plus[k] += h;
    minus[k] -= h;
    const bool up = domain().Contains(plus), down = domain().Contains(minus);
    Require(up || down, "callback metric " + name_ + ": no finite-difference step fits in the domain");
    if (up && down) {
      (*dg)[static_cast<size_t>(k)] = (g_fn_(plus) - g_fn_(minus)) / (2 * h);
    } else {
      // One-sided, second order: (-3 g0 + 4 g1 - g2) / 2h.
      const double s = up ? 1.0 : -1.0;
      Eigen::VectorXd far = lambda;
      far[k] += 2 * s * h;
      Require(domain().Contains(far), "callback metric " + name_ + ": no finite-difference step fits in the domain");
      (*dg)[static_cast<size_t>(k)] = s * (-3 * *g + 4 * g_fn_(up ? plus : minus) - g_fn_(far)) / (2 * h);
    }
  }
}

// ---- Budget --------------------------------------------------------------------

BudgetedMetric::BudgetedMetric(std::shared_ptr<const Metric> inner, int64_t budget, std::string flag)
    : Metric(inner ? inner->domain() : Domain::Unbounded(1)),
      inner_(std::move(inner)),
      budget_(budget),
      flag_(std::move(flag)) {
  Require(inner_ != nullptr, "budgeted metric: no metric");
  Require(budget_ >= 1, "budgeted metric: the budget must be >= 1");
}

// Called after CheckAndCount has counted the evaluation being made.
void BudgetedMetric::Spend() const {
  if (evaluations() <= budget_) return;
  exhausted_.store(true, std::memory_order_relaxed);
  throw Error(Exhausted());
}

std::string BudgetedMetric::Exhausted() const {
  // Below ~1e4 evaluations no solve of any metric can finish: the budget itself is the problem.
  if (budget_ < 10000)
    return "metric " + name() + ": " + flag_ + " " + std::to_string(budget_) +
           " is too small for a solve (a few thousand evaluations at the least; 0 means the default)";
  return "metric " + name() + ": " + std::to_string(budget_) + " evaluations spent (" + flag_ +
         ") without an answer: the solve or a path integral is stuck, most often because an endpoint lies "
         "on, or the path runs along, a wall of the field (g jumps by orders of magnitude there and the "
         "adaptive quadrature keeps bisecting); move the endpoint off the wall or raise the budget";
}

void BudgetedMetric::DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                                std::vector<Eigen::MatrixXd>* dg) const {
  Spend();
  inner_->Evaluate(lambda, g, dg);
}

double BudgetedMetric::DoSquaredSpeed(const Eigen::VectorXd& lambda, const Eigen::VectorXd& velocity) const {
  Spend();
  return inner_->SquaredSpeed(lambda, velocity);
}

void BudgetedMetric::DoEvaluateSecond(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g,
                                      std::vector<Eigen::MatrixXd>* dg,
                                      std::vector<std::vector<Eigen::MatrixXd>>* d2g) const {
  Spend();
  inner_->EvaluateSecond(lambda, g, dg, d2g);
}

// ---- Closed forms ------------------------------------------------------------------

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// The hyperbolic half-space of dimension n, g = I / x_n^2 (the half-plane for n = 2).
class Poincare : public Metric {
 public:
  explicit Poincare(int n)
      : Metric(Domain{HalfSpaceLower(n), Eigen::VectorXd::Constant(n, kInf), true}),
        name_(n == 2 ? "poincare" : "hyperbolic-" + std::to_string(n)) {}
  std::string name() const override { return name_; }

 protected:
  void DoEvaluate(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override {
    const int n = dimension();
    const double y = x[n - 1];
    *g = Eigen::MatrixXd::Identity(n, n) / (y * y);
    if (dg) (*dg)[static_cast<size_t>(n - 1)] = Eigen::MatrixXd::Identity(n, n) * (-2.0 / (y * y * y));
  }
  void DoEvaluateSecond(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                        std::vector<std::vector<Eigen::MatrixXd>>* d2g) const override {
    DoEvaluate(x, g, dg);
    const int n = dimension();
    const double y = x[n - 1];
    (*d2g)[static_cast<size_t>(n - 1)][static_cast<size_t>(n - 1)] =
        Eigen::MatrixXd::Identity(n, n) * (6.0 / (y * y * y * y));
  }

 private:
  static Eigen::VectorXd HalfSpaceLower(int n) {
    Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -kInf);
    lower[n - 1] = 0;
    return lower;
  }
  std::string name_;
};

class Sphere : public Metric {
 public:
  Sphere() : Metric(Domain{Eigen::Vector2d(0.0, -kInf), Eigen::Vector2d(M_PI, kInf), true}) {}
  std::string name() const override { return "sphere"; }

 protected:
  void DoEvaluate(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override {
    const double s = std::sin(x[0]), c = std::cos(x[0]);
    *g = Eigen::Matrix2d::Zero();
    (*g)(0, 0) = 1;
    (*g)(1, 1) = s * s;
    if (dg) (*dg)[0](1, 1) = 2 * s * c;
  }
  void DoEvaluateSecond(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                        std::vector<std::vector<Eigen::MatrixXd>>* d2g) const override {
    DoEvaluate(x, g, dg);
    (*d2g)[0][0](1, 1) = 2 * std::cos(2 * x[0]);
  }
};

class Warped : public Metric {
 public:
  explicit Warped(double shear) : Metric(Domain::Unbounded(2)), c_(shear) {}
  std::string name() const override { return "warped-flat"; }

 protected:
  void DoEvaluate(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override {
    // J = [[1, 0], [2 c x, 1]], g = J^T J.
    const double b = 2 * c_ * x[0];
    (*g) << 1 + b * b, b, b, 1;
    if (dg) (*dg)[0] << 2 * b * 2 * c_, 2 * c_, 2 * c_, 0;
  }
  void DoEvaluateSecond(const Eigen::VectorXd& x, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg,
                        std::vector<std::vector<Eigen::MatrixXd>>* d2g) const override {
    DoEvaluate(x, g, dg);
    (*d2g)[0][0](0, 0) = 8 * c_ * c_;
  }

 private:
  double c_;
};

Eigen::Vector2d Warp(const Eigen::VectorXd& p, double c) { return {p[0], p[1] + c * p[0] * p[0]}; }

}  // namespace

std::shared_ptr<const Metric> PoincareHalfPlane() { return HyperbolicHalfSpace(2); }

std::shared_ptr<const Metric> HyperbolicHalfSpace(int dimension) {
  Require(dimension >= 2, "hyperbolic half-space: dimension must be >= 2, got " + std::to_string(dimension));
  return std::make_shared<Poincare>(dimension);
}

double PoincareDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  const Eigen::Index n = p.size();
  Require(n >= 2 && q.size() == n && p[n - 1] > 0 && q[n - 1] > 0,
          "Poincare distance: points of one dimension >= 2 with last coordinate > 0");
  // arccosh(1 + u) = log1p(u + sqrt(u (u + 2))): accurate for small u.
  const double u = (p - q).squaredNorm() / (2 * p[n - 1] * q[n - 1]);
  return std::log1p(u + std::sqrt(u * (u + 2)));
}

std::shared_ptr<const Metric> UnitSphere() { return std::make_shared<Sphere>(); }

double SphereDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  Require(p.size() == 2 && q.size() == 2, "sphere distance: points are (theta, phi)");
  const double a = std::sin(0.5 * (q[0] - p[0])), b = std::sin(0.5 * (q[1] - p[1]));
  const double h = a * a + std::sin(p[0]) * std::sin(q[0]) * b * b;
  return 2 * std::asin(std::sqrt(std::min(1.0, h)));
}

std::shared_ptr<const Metric> WarpedFlat(double shear) {
  Require(std::isfinite(shear), "warped flat metric: shear must be finite");
  return std::make_shared<Warped>(shear);
}

double WarpedFlatDistance(const Eigen::VectorXd& p, const Eigen::VectorXd& q, double shear) {
  Require(p.size() == 2 && q.size() == 2, "warped flat distance: points are 2-D");
  return (Warp(p, shear) - Warp(q, shear)).norm();
}

}  // namespace taskgeo::geometry
