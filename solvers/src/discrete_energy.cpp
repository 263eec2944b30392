#include "discrete_energy.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "taskgeo/core/bisection.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers::internal {

DiscreteEnergy::DiscreteEnergy(const geometry::Metric& metric, DiscreteEnergyOptions options)
    : metric_(metric), options_(options), L_(metric.dimension()) {}

// Per node x = a + s d, e = d^T g(x) d: in (d, x), de/dd = 2 g d,
// de/dx_j = d^T g_j d, d2e/dd dd = 2 g, d2e/dd_i dx_j = 2 (g_j d)_i,
// d2e/dx_i dx_j = d^T g_ij d; mapped to (a, b) by d/da = -d/dd + (1 - s) d/dx,
// d/db = d/dd + s d/dx.
bool DiscreteEnergy::EvaluateSegment(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const SegmentRule& rule,
                                     int order, Segment* seg, Scratch* scratch) const {
  const geometry::Domain& domain = metric_.domain();
  // The domain is a box: a segment with both ends inside lies inside.
  if (!domain.Contains(a) || !domain.Contains(b)) return false;
  Scratch& t = *scratch;
  t.d = b - a;
  const Eigen::VectorXd& d = t.d;
  seg->energy = 0;
  if (order >= 1) {
    seg->grad_a.setZero(L_);
    seg->grad_b.setZero(L_);
  }
  if (order >= 2) {
    seg->h_aa.setZero(L_, L_);
    seg->h_bb.setZero(L_, L_);
    seg->h_ab.setZero(L_, L_);
  }
  const double eps_d2 = options_.regularization * d.squaredNorm();
  for (size_t q = 0; q < rule.s.size(); ++q) {
    const double s = rule.s[q], w = rule.w[q];
    t.x = a + s * d;
    if (order == 0) {
      try {
        seg->energy += w * (metric_.SquaredSpeed(t.x, d) + eps_d2);
      } catch (const Error&) {
        return false;
      }
      continue;
    }
    try {
      if (order >= 2) {
        metric_.EvaluateSecond(t.x, &t.g, &t.dg, &t.d2g);
      } else {
        metric_.Evaluate(t.x, &t.g, &t.dg);
      }
    } catch (const Error&) {
      return false;
    }
    t.g.diagonal().array() += options_.regularization;
    t.gd.noalias() = t.g * d;
    seg->energy += w * d.dot(t.gd);
    t.grad_x.resize(L_);
    t.dx.resize(L_, L_);  // dx(i, j) = d2e / dd_i dx_j
    for (int j = 0; j < L_; ++j) {
      t.dx.col(j).noalias() = 2 * t.dg[static_cast<size_t>(j)] * d;
      t.grad_x[j] = 0.5 * d.dot(t.dx.col(j));
    }
    seg->grad_a.noalias() += w * (-2 * t.gd + (1 - s) * t.grad_x);
    seg->grad_b.noalias() += w * (2 * t.gd + s * t.grad_x);
    if (order < 2) continue;
    t.xx.resize(L_, L_);
    for (int i = 0; i < L_; ++i)
      for (int j = 0; j < L_; ++j) t.xx(i, j) = d.dot(t.d2g[static_cast<size_t>(i)][static_cast<size_t>(j)] * d);
    t.dx_sym = t.dx + t.dx.transpose();
    seg->h_aa.noalias() += w * (2 * t.g - (1 - s) * t.dx_sym + (1 - s) * (1 - s) * t.xx);
    seg->h_bb.noalias() += w * (2 * t.g + s * t.dx_sym + s * s * t.xx);
    seg->h_ab.noalias() += w * (-2 * t.g - s * t.dx + (1 - s) * t.dx.transpose() + s * (1 - s) * t.xx);
  }
  return true;
}

SegmentRule DiscreteEnergy::AdaptiveRule(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double mean,
                                         double* integral) const {
  const Eigen::VectorXd d = b - a;
  const double offset = 0.5 / std::sqrt(3.0);
  const double eps_d2 = options_.regularization * d.squaredNorm();
  Eigen::VectorXd x(L_);
  auto speed2 = [&](double s) {
    x = a + s * d;
    return metric_.SquaredSpeed(x, d) + eps_d2;
  };
  auto gauss = [&](double l, double r) {
    const double m = 0.5 * (l + r), h = r - l;
    return 0.5 * h * (speed2(m - offset * h) + speed2(m + offset * h));
  };
  struct Piece {
    double l, r, whole;
  };
  const Piece all{0.0, 1.0, gauss(0.0, 1.0)};
  const double scale = all.whole + mean;
  SegmentRule rule;
  *integral = 0;
  auto split = [&](const Piece& p) {
    const double m = 0.5 * (p.l + p.r), left = gauss(p.l, m), right = gauss(m, p.r);
    return std::make_pair(Piece{p.l, m, left}, Piece{m, p.r, right});
  };
  auto accept = [&](const Piece& p, const Piece& left, const Piece& right, int depth) {
    if (depth < options_.max_depth &&
        !(std::abs(left.whole + right.whole - p.whole) <= options_.quadrature_tolerance * (p.r - p.l) * scale))
      return false;
    const double h = p.r - p.l;
    for (double node : {0.5 - offset, 0.5 + offset}) {
      rule.s.push_back(p.l + node * h);
      rule.w.push_back(0.5 * h);
    }
    *integral += p.whole;
    return true;
  };
  Bisection<Piece>().Run(all, split, accept, BisectionOrder::kRightFirst);
  return rule;
}

double DiscreteEnergy::Energy(const Eigen::MatrixXd& x, std::vector<SegmentRule>* rules) const {
  const Eigen::Index N = x.rows();
  const geometry::Domain& domain = metric_.domain();
  for (Eigen::Index k = 0; k < N; ++k)
    if (!domain.Contains(x.row(k).transpose())) return std::numeric_limits<double>::infinity();
  // The mean segment's integral, by the midpoint rule: only a scale.
  double mean = 0;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    const Eigen::VectorXd d = (x.row(k + 1) - x.row(k)).transpose();
    mean += metric_.SquaredSpeed(0.5 * (x.row(k) + x.row(k + 1)).transpose(), d) +
            options_.regularization * d.squaredNorm();
  }
  mean /= double(N - 1);
  if (rules) rules->clear();
  double e = 0;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    double integral = 0;
    SegmentRule rule = AdaptiveRule(x.row(k).transpose(), x.row(k + 1).transpose(), mean, &integral);
    if (rules) rules->push_back(std::move(rule));
    e += integral;
  }
  return double(N - 1) * e;
}

double DiscreteEnergy::EnergyAt(const Eigen::MatrixXd& x, const std::vector<SegmentRule>& rules) const {
  const Eigen::Index N = x.rows();
  double e = 0;
  Segment s;
  Scratch scratch;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    if (!EvaluateSegment(x.row(k).transpose(), x.row(k + 1).transpose(), rules[static_cast<size_t>(k)], 0, &s,
                         &scratch))
      return std::numeric_limits<double>::infinity();
    e += s.energy;
  }
  return double(N - 1) * e;
}

double DiscreteEnergy::Assemble(const Eigen::MatrixXd& x, const std::vector<SegmentRule>& rules,
                                Eigen::MatrixXd* gradient, std::vector<Eigen::MatrixXd>* D,
                                std::vector<Eigen::MatrixXd>* U) const {
  const Eigen::Index N = x.rows(), n = N - 2;
  const double C = double(N - 1);
  gradient->setZero(n, L_);
  if (D) {
    D->assign(static_cast<size_t>(n), Eigen::MatrixXd::Zero(L_, L_));
    U->assign(static_cast<size_t>(std::max<Eigen::Index>(n - 1, 0)), Eigen::MatrixXd::Zero(L_, L_));
  }
  double e = 0;
  Segment s;
  Scratch scratch;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    Require(EvaluateSegment(x.row(k).transpose(), x.row(k + 1).transpose(), rules[static_cast<size_t>(k)], D ? 2 : 1,
                            &s, &scratch),
            "relax: a path segment leaves the metric's domain");
    e += s.energy;
    if (k >= 1) gradient->row(k - 1) += C * s.grad_a.transpose();
    if (k + 1 <= n) gradient->row(k) += C * s.grad_b.transpose();
    if (!D) continue;
    if (k >= 1) (*D)[static_cast<size_t>(k - 1)] += C * s.h_aa;
    if (k + 1 <= n) (*D)[static_cast<size_t>(k)] += C * s.h_bb;
    if (k >= 1 && k + 1 <= n) (*U)[static_cast<size_t>(k - 1)] = C * s.h_ab;
  }
  return C * e;
}

double DiscreteEnergy::Residual(const Eigen::MatrixXd& x, std::vector<SegmentRule>* rules) const {
  if (!std::isfinite(Energy(x, rules))) return std::numeric_limits<double>::infinity();
  Eigen::MatrixXd gradient;
  const double e = Assemble(x, *rules, &gradient, nullptr, nullptr);
  return Stationarity(x, gradient, e);
}

bool DiscreteEnergy::Pressed(double x, double gradient, int c) const {
  const geometry::Domain& domain = metric_.domain();
  return (std::isfinite(domain.lower[c]) && x <= domain.lower[c] && gradient > 0) ||
         (std::isfinite(domain.upper[c]) && x >= domain.upper[c] && gradient < 0);
}

double DiscreteEnergy::Stationarity(const Eigen::MatrixXd& x, const Eigen::MatrixXd& gradient, double energy) const {
  const Eigen::Index N = x.rows();
  double gmax = 0;
  for (Eigen::Index k = 1; k + 1 < N; ++k)
    for (int i = 0; i < L_; ++i)
      if (!Pressed(x(k, i), gradient(k - 1, i), i)) gmax = std::max(gmax, std::abs(gradient(k - 1, i)));
  const double h = (x.row(N - 1) - x.row(0)).norm() / double(N - 1);
  return energy > 0 ? gmax * h / energy : 0.0;
}

namespace {

constexpr double kRuleSlack = 1e-6;

// The interior points' Hessian: diagonal blocks D[i] (point i + 1) and
// couplings U[i] between points i + 1 (rows) and i + 2 (columns).
struct BlockTridiagonal {
  std::vector<Eigen::MatrixXd> D, U;

  Eigen::MatrixXd Multiply(const Eigen::MatrixXd& v) const {
    Eigen::MatrixXd out(v.rows(), v.cols());
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      Eigen::VectorXd r = D[static_cast<size_t>(i)] * v.row(i).transpose();
      if (i > 0) r += U[static_cast<size_t>(i - 1)].transpose() * v.row(i - 1).transpose();
      if (i + 1 < v.rows()) r += U[static_cast<size_t>(i)] * v.row(i + 1).transpose();
      out.row(i) = r.transpose();
    }
    return out;
  }

  // Solves (this + mu I) x = rhs by block Cholesky; false if not positive definite.
  bool Solve(double mu, const Eigen::MatrixXd& rhs, Eigen::MatrixXd* x) const {
    const Eigen::Index n = rhs.rows(), L = rhs.cols();
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(L, L);
    std::vector<Eigen::LLT<Eigen::MatrixXd>> S(static_cast<size_t>(n));
    Eigen::MatrixXd z = rhs;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::MatrixXd Si = D[static_cast<size_t>(i)] + mu * I;
      if (i > 0) {
        const Eigen::MatrixXd& Ui = U[static_cast<size_t>(i - 1)];
        const Eigen::MatrixXd W = S[static_cast<size_t>(i - 1)].solve(Ui);
        Si -= Ui.transpose() * W;
        z.row(i) -= (W.transpose() * z.row(i - 1).transpose()).transpose();
      }
      S[static_cast<size_t>(i)].compute(Si);
      if (S[static_cast<size_t>(i)].info() != Eigen::Success) return false;
    }
    x->resize(n, L);
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      Eigen::VectorXd r = z.row(i).transpose();
      if (i + 1 < n) r -= U[static_cast<size_t>(i)] * x->row(i + 1).transpose();
      x->row(i) = S[static_cast<size_t>(i)].solve(r).transpose();
    }
    return x->allFinite();
  }
};

}  // namespace

// Levenberg-damped Newton on E_N over named steps. The rules are frozen
// for each step's model; the adaptive E_N checks them (IsStepAcceptable).
class DiscreteEnergy::Minimizer {
 public:
  Minimizer(const DiscreteEnergy& e, Eigen::MatrixXd* x, std::vector<SegmentRule>* rules)
      : e_(e), x_(*x), rules_(*rules), n_(x->rows() - 2) {}

  NewtonReport Run(double tolerance, int max_iterations) {
    for (;;) {
      const double energy = Linearize();
      if (report_.residual <= tolerance) {
        if (RulesHoldAtTheStationaryPoint(energy)) {
          report_.converged = true;
          break;
        }
        continue;
      }
      if (report_.iterations >= max_iterations) {
        report_.message = "iteration limit";
        break;
      }
      FreezePressedComponents();
      const StepOutcome outcome = TakeDampedStep(energy);
      if (outcome == StepOutcome::kRulesRechosen) continue;
      if (outcome == StepOutcome::kStalled) break;
      fresh_here_ = false;
      ++report_.iterations;
    }
    std::ostringstream m;
    m << "Newton (full Hessian) " << report_.iterations << " iterations";
    if (!report_.message.empty()) m << ", " << report_.message;
    report_.message = m.str();
    return report_;
  }

 private:
  enum class StepOutcome { kAccepted, kRulesRechosen, kStalled };
  // A trial step x + step, measured against the model and the rules.
  struct Trial {
    Eigen::MatrixXd points;
    double frozen = 0;                                          // E_N at the rules in use
    double predicted = 0;                                       // the model's decrease
    double actual = 0;                                          // E_N's decrease at the rules in use
    double rho = 0;                                             // actual / predicted
    bool checked = false;                                       // the adaptive E_N was evaluated (else extrapolated)
    double adaptive = std::numeric_limits<double>::infinity();  // the adaptive E_N there
    std::vector<SegmentRule> rules;                             // its rules, when checked
  };

  // E_N, its gradient and Hessian at x on the rules in use, and the residual.
  double Linearize() {
    const double energy = e_.Assemble(x_, rules_, &gradient_, &H_.D, &H_.U);
    // The rules come adaptive at x: E_N with them is the adaptive E_N there.
    if (std::isnan(adaptive_energy_)) adaptive_energy_ = energy;
    report_.residual = e_.Stationarity(x_, gradient_, energy);
    return energy;
  }

  // Converged on the rules in use: accepted only if they are still good
  // here (steps too small to check skipped the adaptive E_N); else the
  // rules are re-chosen at x.
  bool RulesHoldAtTheStationaryPoint(double energy) {
    std::vector<SegmentRule> fresh;
    adaptive_energy_ = e_.Energy(x_, &fresh);
    if (std::abs(adaptive_energy_ - energy) <= kRuleSlack * energy) return true;
    rules_ = std::move(fresh);
    unchecked_ = 0;
    fresh_here_ = true;
    return false;
  }

  // A component pressed against a domain bound by its gradient stays there.
  void FreezePressedComponents() {
    for (Eigen::Index i = 0; i < n_; ++i)
      for (int c = 0; c < e_.L_; ++c) {
        if (!e_.Pressed(x_(i + 1, c), gradient_(i, c), c)) continue;
        gradient_(i, c) = 0;
        H_.D[static_cast<size_t>(i)].row(c).setZero();
        H_.D[static_cast<size_t>(i)].col(c).setZero();
        H_.D[static_cast<size_t>(i)](c, c) = 1;
        if (i > 0) H_.U[static_cast<size_t>(i - 1)].col(c).setZero();
        if (i + 1 < n_) H_.U[static_cast<size_t>(i)].row(c).setZero();
      }
  }

  // Damped steps (H + mu I) dx = -grad, the damping raised until one is
  // acceptable, or the rules re-chosen once when the model's gain is a slip
  // past them.
  StepOutcome TakeDampedStep(double energy) {
    double largest = 0;
    for (const auto& block : H_.D) largest = std::max(largest, block.diagonal().cwiseAbs().maxCoeff());
    if (mu_ < 0) mu_ = 1e-6 * largest;
    for (;;) {
      // Damping this far above the Hessian leaves steps of gradient descent
      // too short to matter: the iteration has stalled.
      if (!(mu_ <= 1e8 * largest)) {
        report_.message = "stalled: no damped step decreases the energy";
        return StepOutcome::kStalled;
      }
      if (!H_.Solve(mu_, -gradient_, &step_)) {
        RaiseDamping();
        continue;
      }
      Trial trial = MeasureTrial(energy);
      const bool model_gains = std::isfinite(trial.adaptive) && trial.rho > 0;
      if (model_gains && IsStepAcceptable(trial, energy)) {
        AcceptStep(std::move(trial), energy);
        return StepOutcome::kAccepted;
      }
      if (model_gains && !fresh_here_) {
        // The model's gain is a slip past the rules in use: re-choose them
        // here, so the next model is of rules that resolve the wall where
        // the path now crosses it.
        adaptive_energy_ = e_.Energy(x_, &rules_);
        unchecked_ = 0;
        fresh_here_ = true;
        return StepOutcome::kRulesRechosen;
      }
      RaiseDamping();
    }
  }

  // rho compares the model with E_N at the current rules (what the model
  // is of). The adaptive E_N is evaluated only for a step the model
  // accepts and big enough to slip a wall past the rules: a step that gains
  // less than kRuleSlack E_N cannot gain by it more than the rules' slack,
  // but such steps add up (measured on the truncated T = 2000 field: 3000
  // unchecked steps each "gaining" 6e-8 of E_N while the adaptive E_N did
  // not fall), so their sum is checked once it exceeds kRuleSlack E_N;
  // below that the adaptive E_N is extrapolated by the frozen gain.
  Trial MeasureTrial(double energy) const {
    Trial t;
    t.points = x_;
    t.points.middleRows(1, n_) += step_;
    t.frozen = e_.EnergyAt(t.points, rules_);
    t.predicted = -((gradient_.cwiseProduct(step_)).sum() + 0.5 * (step_.cwiseProduct(H_.Multiply(step_))).sum());
    t.actual = energy - t.frozen;
    // Near the minimum both decreases are rounding noise of E_N.
    const double noise = 1e-14 * energy;
    t.rho = t.predicted > noise ? t.actual / t.predicted : (t.actual >= -noise ? 1.0 : -1.0);
    t.checked = t.predicted > kRuleSlack * energy || unchecked_ + t.actual > kRuleSlack * energy;
    if (std::isfinite(t.frozen) && t.rho > 0)
      t.adaptive = t.checked ? e_.Energy(t.points, &t.rules) : adaptive_energy_ - t.actual;
    return t;
  }

  // The acceptance rule: the adaptive E_N falls by at least half of what
  // the frozen one does, up to kRuleSlack E_N. A step that gains only by
  // slipping a wall between the current rules' nodes is refused. (Adaptive
  // rules jump by up to ~1e-6 relative as pieces split or merge under tiny
  // moves, measured on the grid world's wall: re-choosing them at every
  // step, or comparing adaptive values across points, would stall the
  // iteration on that noise.)
  bool IsStepAcceptable(const Trial& t, double energy) const {
    return adaptive_energy_ - t.adaptive >= 0.5 * t.actual - kRuleSlack * energy;
  }

  // x moves; the rules are re-chosen where the checked adaptive E_N is off
  // the frozen one by more than kRuleSlack; the damping shrinks with rho.
  void AcceptStep(Trial t, double energy) {
    x_ = std::move(t.points);
    if (t.checked && std::abs(t.adaptive - t.frozen) > kRuleSlack * energy) rules_ = std::move(t.rules);
    unchecked_ = t.checked ? 0.0 : unchecked_ + t.actual;
    adaptive_energy_ = t.adaptive;
    mu_ *= std::max(0.1, 1.0 - std::pow(2 * t.rho - 1, 3));
    nu_ = 2;
  }

  void RaiseDamping() {
    mu_ *= nu_;
    nu_ *= 2;
  }

  const DiscreteEnergy& e_;
  Eigen::MatrixXd& x_;
  std::vector<SegmentRule>& rules_;
  const Eigen::Index n_;
  NewtonReport report_;
  BlockTridiagonal H_;
  Eigen::MatrixXd gradient_, step_;
  double mu_ = -1, nu_ = 2;
  double adaptive_energy_ = NAN;
  double unchecked_ = 0;     // E_N gained by steps accepted without the adaptive check
  bool fresh_here_ = false;  // the rules in use were chosen at x
};

DiscreteEnergy::NewtonReport DiscreteEnergy::Minimize(Eigen::MatrixXd* x, std::vector<SegmentRule>* rules_in_out,
                                                      double tolerance, int max_iterations) const {
  return Minimizer(*this, x, rules_in_out).Run(tolerance, max_iterations);
}

}  // namespace taskgeo::solvers::internal
