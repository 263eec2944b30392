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
    mean += metric_.SquaredSpeed(0.5 * (x.row(k) + x.row(k + 1)).transpose(), d) + options_.regularization * d.squaredNorm();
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
    if (!EvaluateSegment(x.row(k).transpose(), x.row(k + 1).transpose(), rules[static_cast<size_t>(k)], 0, &s, &scratch))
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
    Require(EvaluateSegment(x.row(k).transpose(), x.row(k + 1).transpose(), rules[static_cast<size_t>(k)], D ? 2 : 1, &s,
                            &scratch),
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

DiscreteEnergy::NewtonReport DiscreteEnergy::Minimize(Eigen::MatrixXd* x, std::vector<SegmentRule>* rules_in_out,
                                                      double tolerance, int max_iterations) const {
  const Eigen::Index n = x->rows() - 2;
  NewtonReport report;
  BlockTridiagonal H;
  Eigen::MatrixXd gradient, step;
  double mu = -1, nu = 2;
  std::vector<SegmentRule>& rules = *rules_in_out;
  // The rules come adaptive at x: E_N with them is the adaptive E_N there.
  double adaptive_energy = NAN;
  double unchecked = 0;      // E_N gained by steps accepted without the adaptive check
  bool fresh_here = false;  // the rules in use were chosen at x
  for (;;) {
    const double energy = Assemble(*x, rules, &gradient, &H.D, &H.U);
    if (std::isnan(adaptive_energy)) adaptive_energy = energy;
    report.residual = Stationarity(*x, gradient, energy);
    if (report.residual <= tolerance) {
      // Converged on the rules in use: accepted only if they are still
      // good here (steps too small to check skipped the adaptive E_N).
      std::vector<SegmentRule> fresh;
      adaptive_energy = Energy(*x, &fresh);
      if (std::abs(adaptive_energy - energy) <= kRuleSlack * energy) {
        report.converged = true;
        break;
      }
      rules = std::move(fresh);
      unchecked = 0;
      fresh_here = true;
      continue;
    }
    if (report.iterations >= max_iterations) {
      report.message = "iteration limit";
      break;
    }
    // A component pressed against a domain bound by its gradient stays there.
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < L_; ++c) {
        if (!Pressed((*x)(i + 1, c), gradient(i, c), c)) continue;
        gradient(i, c) = 0;
        H.D[static_cast<size_t>(i)].row(c).setZero();
        H.D[static_cast<size_t>(i)].col(c).setZero();
        H.D[static_cast<size_t>(i)](c, c) = 1;
        if (i > 0) H.U[static_cast<size_t>(i - 1)].col(c).setZero();
        if (i + 1 < n) H.U[static_cast<size_t>(i)].row(c).setZero();
      }
    double largest = 0;
    for (const auto& block : H.D) largest = std::max(largest, block.diagonal().cwiseAbs().maxCoeff());
    if (mu < 0) mu = 1e-6 * largest;
    bool accepted = false, refresh = false;
    while (!accepted) {
      // Damping this far above the Hessian leaves steps of gradient descent
      // too short to matter: the iteration has stalled.
      if (!(mu <= 1e8 * largest)) {
        report.message = "stalled: no damped step decreases the energy";
        break;
      }
      if (!H.Solve(mu, -gradient, &step)) {
        mu *= nu;
        nu *= 2;
        continue;
      }
      Eigen::MatrixXd trial = *x;
      trial.middleRows(1, n) += step;
      // rho compares the model with E_N at the current rules (what the
      // model is of). The adaptive E_N checks them: a step that gains only
      // by slipping a wall between the current rules' nodes (the adaptive
      // E_N falls by less than half as much as the frozen one, beyond
      // kRuleSlack) is refused, and the rules are re-chosen at an accepted
      // point where they are off by more than kRuleSlack relative. Adaptive
      // rules jump by up to ~1e-6 relative as pieces split or merge under
      // tiny moves (measured on the grid world's wall), so re-choosing them
      // at every step, or comparing adaptive values across points, would
      // stall the iteration on that noise.
      const double frozen = EnergyAt(trial, rules);
      const double predicted = -((gradient.cwiseProduct(step)).sum() + 0.5 * (step.cwiseProduct(H.Multiply(step))).sum());
      const double actual = energy - frozen;
      // Near the minimum both decreases are rounding noise of E_N.
      const double noise = 1e-14 * energy;
      const double rho = predicted > noise ? actual / predicted : (actual >= -noise ? 1.0 : -1.0);
      // The adaptive E_N only for a step the model accepts, and big enough
      // to slip a wall past the rules: a step that gains less than
      // kRuleSlack E_N cannot gain by it more than the rules' slack, but
      // such steps add up (measured on the truncated T = 2000 field: 3000
      // unchecked steps each "gaining" 6e-8 of E_N while the adaptive E_N
      // did not fall), so their sum is checked once it exceeds kRuleSlack E_N.
      // A refused slip re-chooses the rules at x once before the damping
      // grows: the Newton model is then of rules that resolve the wall where
      // the path now crosses it.
      std::vector<SegmentRule> trial_rules;
      const bool check = predicted > kRuleSlack * energy || unchecked + actual > kRuleSlack * energy;
      double trial_energy = std::numeric_limits<double>::infinity();
      if (std::isfinite(frozen) && rho > 0) trial_energy = check ? Energy(trial, &trial_rules) : adaptive_energy - actual;
      const double discrepancy = trial_energy - frozen;
      const bool honest = adaptive_energy - trial_energy >= 0.5 * actual - kRuleSlack * energy;
      if (std::isfinite(trial_energy) && rho > 0 && honest) {
        *x = std::move(trial);
        if (check && std::abs(discrepancy) > kRuleSlack * energy) rules = std::move(trial_rules);
        unchecked = check ? 0.0 : unchecked + actual;
        adaptive_energy = trial_energy;
        mu *= std::max(0.1, 1.0 - std::pow(2 * rho - 1, 3));
        nu = 2;
        accepted = true;
      } else if (std::isfinite(trial_energy) && rho > 0 && !fresh_here) {
        // The model's gain is a slip past the rules in use: re-choose them here.
        adaptive_energy = Energy(*x, &rules);
        unchecked = 0;
        fresh_here = refresh = true;
        break;
      } else {
        mu *= nu;
        nu *= 2;
      }
    }
    if (refresh) continue;
    if (!accepted) break;
    fresh_here = false;
    ++report.iterations;
  }
  std::ostringstream m;
  m << "Newton (full Hessian) " << report.iterations << " iterations";
  if (!report.message.empty()) m << ", " << report.message;
  report.message = m.str();
  return report;
}

}  // namespace taskgeo::solvers::internal
