#pragma once
// The ASAC / SAC losses and targets as functions of batch tensors, and the
// gradients the agent back-propagates from them (it runs no autograd),
// exposed (with libtorch) so that tests check them on hand-computed batches
// and against autograd; the agent computes nothing else.
#include <torch/types.h>

namespace taskgeo::asac {

// Critic target. ASAC (average_reward): y = r - rho + min_i Qbar_i(s',a') - alpha log pi(a'|s').
// SAC: y = r + gamma (1 - done) (min_i Qbar_i(s',a') - alpha log pi(a'|s')).
// All tensors are [B]; rho and gamma are ignored by the variant that has none.
torch::Tensor CriticTarget(const torch::Tensor& reward, const torch::Tensor& done, const torch::Tensor& next_q1,
                           const torch::Tensor& next_q2, const torch::Tensor& next_log_pi, double alpha,
                           bool average_reward, double rho, double gamma);

// 0.5 (mean((q1 - y)^2) + mean((q2 - y)^2)), SAC's J_Q summed over the twins.
torch::Tensor CriticLoss(const torch::Tensor& q1, const torch::Tensor& q2, const torch::Tensor& y);
// Its gradient with respect to [q1; q2]: (q_i - y) / B, [2, B].
torch::Tensor CriticLossGrad(const torch::Tensor& q1, const torch::Tensor& q2, const torch::Tensor& y);

// The reward-rate step: rho <- rho - step * mean(min_i Qbar_i(s,a) - y). At a
// consistent solution Qbar(s,a) = r - rho + V(s') on average, so the residual
// is the excess of rho over the rate the critic implies.
double UpdateRho(double rho, const torch::Tensor& target_q1_sa, const torch::Tensor& target_q2_sa,
                 const torch::Tensor& y, double step);

// mean(alpha log pi(a|s) - min_i Q_i(s, a)), a ~ pi(.|s).
torch::Tensor ActorLoss(const torch::Tensor& log_pi, const torch::Tensor& q1, const torch::Tensor& q2, double alpha);
// Its gradient: alpha / B for each log pi ([B]), and -1 / B on the smaller
// critic ([2, B]; a tie splits it in halves, as autograd's minimum does).
struct ActorLossGrads {
  torch::Tensor log_pi, q;
};
ActorLossGrads ActorLossGrad(const torch::Tensor& log_pi, const torch::Tensor& q1, const torch::Tensor& q2,
                             double alpha);

// The tanh-squashed Gaussian: action = tanh(mean + exp(log_std) noise) and
// its log density (summed over action dimensions, [B]), with the Jacobian of
// tanh written stably as 2 (log 2 - u - softplus(-2u)).
struct SquashedSample {
  torch::Tensor action, log_pi;
};
SquashedSample SquashedGaussian(const torch::Tensor& mean, const torch::Tensor& log_std, const torch::Tensor& noise);
// The reparameterised gradient through it (noise held fixed): dL/dmean and
// dL/dlog_std from dL/daction [B, A] and dL/dlog_pi [B], with action its
// output. d log_pi / du = 2 tanh(u), the derivative of the stable Jacobian.
struct SquashedGrads {
  torch::Tensor mean, log_std;
};
SquashedGrads SquashedGaussianBackward(const torch::Tensor& action, const torch::Tensor& log_std,
                                       const torch::Tensor& noise, const torch::Tensor& d_action,
                                       const torch::Tensor& d_log_pi);

}  // namespace taskgeo::asac
