#include "maxent_quad.h"

#include <boost/multiprecision/eigen.hpp>
#include <boost/multiprecision/float128.hpp>

#include "state_reduction.h"

namespace taskgeo::mdp {

namespace {

using Quad = boost::multiprecision::float128;
using QMatrix = Eigen::Matrix<Quad, -1, -1>;
using QVector = Eigen::Matrix<Quad, -1, 1>;

struct QuadEvaluation {
  Quad gain;
  QVector bias;
  Quad residual;
  QMatrix improved;
};

QuadEvaluation Evaluate(const Mdp& mdp, const QVector& r, const QMatrix& pi, const Quad& alpha) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  QMatrix P = QMatrix::Zero(S, S);
  QVector total(S);
  for (int s = 0; s < S; ++s) {
    Quad t = 0;
    for (int a = 0; a < A; ++a) {
      const Quad p = pi(s, a);
      if (p <= 0) continue;
      t += p * (r[s * A + a] - alpha * log(p));
      for (const Transition* tr = mdp.begin(s * A + a); tr != mdp.end(s * A + a); ++tr)
        P(s, tr->next_state) += p * Quad(tr->probability);
    }
    total[s] = t;
  }
  const Eigen::MatrixXd support = P.cast<double>();
  StateReduction<Quad> chain(P, RecurrentOrder(support, -1));
  int best = 0;
  chain.stationary().cast<double>().maxCoeff(&best);
  if (chain.stationary()[chain.reference()] < 0.5 * chain.stationary()[best])
    chain = StateReduction<Quad>(P, RecurrentOrder(support, best));
  QuadEvaluation ev;
  ev.gain = chain.stationary().dot(total);
  ev.bias = chain.SolvePoisson((total.array() - ev.gain).matrix());
  ev.residual = 0;
  ev.improved.resize(S, A);
  for (int s = 0; s < S; ++s) {
    QVector q(A);
    for (int a = 0; a < A; ++a) {
      Quad next = 0;
      for (const Transition* tr = mdp.begin(s * A + a); tr != mdp.end(s * A + a); ++tr)
        next += Quad(tr->probability) * ev.bias[tr->next_state];
      q[a] = r[s * A + a] + next;
    }
    const Quad m = q.maxCoeff();
    Quad z = 0;
    for (int a = 0; a < A; ++a) z += ev.improved(s, a) = exp((q[a] - m) / alpha);
    ev.improved.row(s) /= z;
    const Quad v = m + alpha * log(z);
    ev.residual = std::max(ev.residual, Quad(abs(ev.gain + ev.bias[s] - v)));
  }
  return ev;
}

}  // namespace

QuadPolish PolishInQuad(const Mdp& mdp, const Eigen::VectorXd& reward, const Eigen::MatrixXd& policy, double alpha,
                        double tolerance, int max_iterations) {
  const QVector r = reward.cast<Quad>();
  QMatrix pi = policy.cast<Quad>();
  const Quad a = alpha;
  QuadPolish out;
  bool polished = false;
  for (int it = 1; it <= max_iterations; ++it) {
    const QuadEvaluation ev = Evaluate(mdp, r, pi, a);
    out.iterations = it;
    out.residual = static_cast<double>(ev.residual);
    out.gain = static_cast<double>(ev.gain);
    out.bias = ev.bias.cast<double>();
    out.policy = pi.cast<double>();
    // As in double: the evaluated residual is quadratic in the policy
    // error, so one more step follows meeting the tolerance.
    if (polished && ev.residual <= tolerance) {
      out.converged = true;
      return out;
    }
    polished = ev.residual <= tolerance;
    pi = ev.improved;
  }
  return out;
}

}  // namespace taskgeo::mdp
