#include "taskgeo/geometry/metric_mdp.h"

#include "taskgeo/core/error.h"

namespace taskgeo::geometry {

bool MdpMetricOptions::IsValid(std::string* why) const {
  if (!maxent.IsValid(why)) return false;
  if (domain.lower.size() != domain.upper.size()) {
    if (why) *why = "domain bounds must have equal sizes";
    return false;
  }
  return true;
}

namespace {

Domain MdpDomain(const mdp::Mdp& mdp, const MdpMetricOptions& o) {
  std::string why;
  Require(o.IsValid(&why), "MDP metric options: " + why);
  if (o.domain.lower.size() == 0) return Domain::Unbounded(mdp.num_features());
  Require(o.domain.dimension() == mdp.num_features(), "MDP metric: the domain has dimension " +
                                                          std::to_string(o.domain.dimension()) + ", the MDP has " +
                                                          std::to_string(mdp.num_features()) + " features");
  return o.domain;
}

}  // namespace

MdpMetric::MdpMetric(mdp::Mdp m, MdpMetricOptions options, std::string name)
    : Metric(MdpDomain(m, options)), mdp_(std::move(m)), options_(std::move(options)), name_(std::move(name)) {
  const int period = mdp::CheckUnichain(mdp_);
  Require(period == 1, "MDP metric: the chain of MDP '" + mdp_.name() + "' is periodic; the friction diverges");
}

void MdpMetric::Friction(const Eigen::VectorXd& lambda, Eigen::MatrixXd* zeta,
                         std::vector<Eigen::MatrixXd>* dzeta) const {
  Require(domain().Contains(lambda), "MDP metric: lambda outside the domain " + domain().ToString());
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(mdp_, lambda, options_.maxent);
  const int S = mdp_.num_states(), A = mdp_.num_actions(), L = mdp_.num_features(), X = mdp_.num_pairs();
  const double beta = 1.0 / sol.alpha;
  const Eigen::MatrixXd& pi = sol.policy;
  const Eigen::VectorXd& mu = sol.stationary;
  const Eigen::VectorXd& rho = sol.pair_distribution;
  const Eigen::MatrixXd& phi = mdp_.features();
  const mdp::ChainReduction& chain = *sol.chain;

  // (Pi u)(s) = sum_a w(s,a) u(s,a) for a weight w (pi, or d pi_k).
  auto average = [&](const Eigen::MatrixXd& w, const Eigen::MatrixXd& u) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(S, u.cols());
    for (int s = 0; s < S; ++s)
      for (int a = 0; a < A; ++a) out.row(s) += w(s, a) * u.row(s * A + a);
    return out;
  };
  auto centre = [&](Eigen::MatrixXd y) {
    const Eigen::RowVectorXd m = mu.transpose() * y;
    y.rowwise() -= m;
    return y;
  };

  const Eigen::MatrixXd f = phi.rowwise() - (rho.transpose() * phi);
  const Eigen::MatrixXd G = chain.SolvePoisson(centre(average(pi, f)));
  const Eigen::MatrixXd g = f + mdp::ExpectNext(mdp_, G);  // X x L
  const Eigen::MatrixXd weighted = f.array().colwise() * rho.array();
  *zeta = beta * g.transpose() * weighted;
  if (!dzeta) return;

  // d pi_k(a|s) = beta pi (g_k - Pi g_k), S x A per k.
  const Eigen::MatrixXd gbar = average(pi, g);
  std::vector<Eigen::MatrixXd> dpi(static_cast<size_t>(L), Eigen::MatrixXd(S, A));
  for (int k = 0; k < L; ++k)
    for (int s = 0; s < S; ++s)
      for (int a = 0; a < A; ++a) dpi[static_cast<size_t>(k)](s, a) = beta * pi(s, a) * (g(s * A + a, k) - gbar(s, k));
  // dP_k w = dPi_k (P w).
  auto dchain = [&](int k, const Eigen::MatrixXd& w) {
    return average(dpi[static_cast<size_t>(k)], mdp::ExpectNext(mdp_, w));
  };

  // Hessian of theta*: H_jk = mu^T dP_k G_j + mu^T dPi_k phi_j.
  Eigen::MatrixXd H(L, L);
  for (int k = 0; k < L; ++k) {
    const Eigen::RowVectorXd row = mu.transpose() * (dchain(k, G) + average(dpi[static_cast<size_t>(k)], phi));
    H.col(k) = row.transpose();
  }
  // u_ij = f_j g_i (pairs): zeta_ij = beta E_rho[u_ij]; column i * L + j.
  Eigen::MatrixXd u(X, L * L);
  for (int i = 0; i < L; ++i)
    for (int j = 0; j < L; ++j) u.col(i * L + j) = f.col(j).cwiseProduct(g.col(i));
  const Eigen::MatrixXd w = chain.SolvePoisson(centre(average(pi, u)));
  // d G_{i,k}: column i * L + k.
  Eigen::MatrixXd rhs(S, L * L);
  for (int i = 0; i < L; ++i)
    for (int k = 0; k < L; ++k)
      rhs.col(i * L + k) = average(dpi[static_cast<size_t>(k)], f.col(i)) + dchain(k, G.col(i));
  const Eigen::MatrixXd dG = chain.SolvePoisson(centre(rhs));
  const Eigen::MatrixXd PdG = mdp::ExpectNext(mdp_, dG);  // X x L^2
  const Eigen::RowVectorXd mean_g = rho.transpose() * g;

  dzeta->assign(static_cast<size_t>(L), Eigen::MatrixXd(L, L));
  for (int k = 0; k < L; ++k) {
    const Eigen::MatrixXd dmu_w = mu.transpose() * dchain(k, w);                             // 1 x L^2
    const Eigen::MatrixXd dpi_u = mu.transpose() * average(dpi[static_cast<size_t>(k)], u);  // 1 x L^2
    for (int i = 0; i < L; ++i)
      for (int j = 0; j < L; ++j) {
        const int c = i * L + j;
        // d f_j = -H_jk (a constant); d g_i = -H_ik + P dG_{i,k}, whose
        // constant part meets the centred f_j and vanishes.
        const double explicit_part = -H(j, k) * mean_g[i] + weighted.col(j).dot(PdG.col(i * L + k));
        (*dzeta)[static_cast<size_t>(k)](i, j) = beta * (dmu_w(0, c) + dpi_u(0, c) + explicit_part);
      }
  }
}

void MdpMetric::DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const {
  Eigen::MatrixXd zeta;
  std::vector<Eigen::MatrixXd> dzeta;
  Friction(lambda, &zeta, dg ? &dzeta : nullptr);
  *g = 0.5 * (zeta + zeta.transpose());
  if (dg)
    for (size_t k = 0; k < dzeta.size(); ++k) (*dg)[k] = 0.5 * (dzeta[k] + dzeta[k].transpose());
}

}  // namespace taskgeo::geometry
