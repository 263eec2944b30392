#pragma once
// The exact friction metric of an MDP (definitions §2, T = infinity), evaluated on
// the fly at any lambda, with exact derivatives by implicit differentiation.
//
// At lambda: the MaxEnt solution (pi, mu, rho), f = phi - E_rho[phi],
// G = Z Pi f (Poisson solution on the state chain), g = f + P G and
// zeta_ij = beta E_rho[f_j g_i]. Differentiating the fixed point:
//   - d h / d lambda_k = G_k (the Poisson solution of the centred feature),
//     so d pi_k(a|s) = beta pi(a|s) (g_k(s,a) - sum_a' pi(a'|s) g_k(s,a'));
//   - d mu_k^T y = mu^T dP_k Z y for any state function y (dP_k = the chain
//     of d pi_k), so mu is never differentiated explicitly;
//   - the Hessian of theta*, H_jk = d E[phi_j] / d lambda_k, shifts f;
//   - d G_k solves a Poisson equation with right-hand side dPi_k f + dP_k G.
// Every Poisson solve reuses the one state reduction (ChainReduction, GTH)
// of the MaxEnt solve: cancellation-free, so the derivatives stay accurate
// in the metastable region. L + 2 L^2 right-hand sides per evaluation.
// The metric is g = (zeta + zeta^T) / 2 and dg its symmetric part.
#include <string>

#include "taskgeo/geometry/metric.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::geometry {

struct MdpMetricOptions {
  mdp::MaxEntOptions maxent;  // alpha, method, Bellman tolerance
  // Where the metric may be evaluated; empty bounds mean all of R^L.
  Domain domain;
  bool IsValid(std::string* why) const;
};

class MdpMetric : public Metric {
 public:
  MdpMetric(mdp::Mdp mdp, MdpMetricOptions options = {}, std::string name = "mdp-exact");
  std::string name() const override { return name_; }
  const mdp::Mdp& mdp() const { return mdp_; }
  double alpha() const { return options_.maxent.alpha; }

  // The friction zeta (not symmetrised) and d zeta / d lambda_k.
  void Friction(const Eigen::VectorXd& lambda, Eigen::MatrixXd* zeta, std::vector<Eigen::MatrixXd>* dzeta) const;

 protected:
  void DoEvaluate(const Eigen::VectorXd& lambda, Eigen::MatrixXd* g, std::vector<Eigen::MatrixXd>* dg) const override;

 private:
  mdp::Mdp mdp_;
  MdpMetricOptions options_;
  std::string name_;
};

}  // namespace taskgeo::geometry
