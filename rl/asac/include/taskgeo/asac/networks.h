#pragma once
// The agent's networks and optimiser without autograd (torch-facing, like
// losses.h). An update through autograd spent as long on graph building,
// per-layer optimiser loops and fresh (page-faulting) buffers as on its
// matrix products; here each network's parameters are views of one flat
// tensor, forward and backward passes are matrix products into buffers
// kept between calls, and Adam and Polyak are single passes over flat
// vectors. tests/asac check the gradients against autograd and the
// optimiser against torch::optim::Adam.
#include <torch/types.h>

#include <cstdint>
#include <vector>

namespace taskgeo::asac {

// `copies` ReLU MLPs in -> hidden... -> out reading the same input: the
// twin critics (copies = 2) and the actor (copies = 1). Layer 0 of all
// copies is one [in, copies * hidden[0]] matrix, so the copies share one
// product there; deeper layers are [copies, in, out].
class ParallelMlp {
 public:
  ParallelMlp(int64_t in, const std::vector<int64_t>& hidden, int64_t out, int64_t copies);

  int64_t num_params() const;
  int64_t in() const { return widths_.front(); }
  int64_t out() const { return widths_.back(); }
  int64_t copies() const { return copies_; }
  // Views of flat [num_params()]: W0 [in, copies h0], b0 [copies h0], then
  // W [copies, in, out] and b [copies, 1, out] for each further layer.
  std::vector<torch::Tensor> Layers(const torch::Tensor& flat) const;
  // PyTorch's nn.Linear initialisation U(+-1/sqrt(fan_in)), tensor by tensor
  // in Layers order, from libtorch's generator.
  void Initialise(const torch::Tensor& flat) const;

  // The outputs [copies, N, out] for x [N, in]. They and the activations
  // Backward needs live in this object's buffers until the next Forward; x
  // is read again by Backward and must outlive it unchanged.
  torch::Tensor Forward(const torch::Tensor& flat, const torch::Tensor& x);
  // Back-propagates d_out = dL/d(outputs of the last Forward) [copies, N, out]
  // with the same flat: writes dL/dflat into grad [num_params()] and
  // dL/dx[:, input_from:] into d_input [N, in - input_from]; an undefined
  // grad or d_input is not computed.
  void Backward(const torch::Tensor& flat, const torch::Tensor& d_out, const torch::Tensor& grad,
                const torch::Tensor& d_input, int64_t input_from);

 private:
  // Layer l's input for copy k, of the last Forward: [N, widths_[l]].
  torch::Tensor Input(size_t l, int64_t k) const;
  // act_[l] or delta_[l] (l >= 1: one copy's slice) over the rows in use.
  torch::Tensor Rows(const std::vector<torch::Tensor>& buffers, size_t l, int64_t k) const;

  std::vector<int64_t> widths_;  // in, hidden..., out
  int64_t copies_;
  // Layer l's output (after ReLU on hidden layers) and dL/d(its pre-activation):
  // [capacity, copies h0] for l = 0, [copies, capacity, width] after.
  std::vector<torch::Tensor> act_, delta_;
  torch::Tensor x_;
  int64_t rows_ = 0, capacity_ = 0;
};

// torch::optim::Adam's step (no weight decay, no AMSGrad) on one flat
// parameter tensor: its eight vector operations once per network instead
// of once per layer tensor.
class FlatAdam {
 public:
  FlatAdam(int64_t size, double learning_rate, double beta1 = 0.9, double beta2 = 0.999, double eps = 1e-8);
  void Step(const torch::Tensor& param, const torch::Tensor& grad);

  double learning_rate, beta1, beta2, eps;
  torch::Tensor exp_avg, exp_avg_sq;  // [size], float32: the state a checkpoint keeps
  int64_t steps = 0;

 private:
  torch::Tensor denom_;
};

}  // namespace taskgeo::asac
