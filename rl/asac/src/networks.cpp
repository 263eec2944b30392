#include "taskgeo/asac/networks.h"

#include <ATen/ops/addmm.h>
#include <ATen/ops/mm.h>
#include <ATen/ops/sqrt.h>
#include <ATen/ops/sum.h>

#include <cmath>
#include <string>

#include "taskgeo/core/error.h"

namespace taskgeo::asac {

namespace {

// d = 0 where a <= 0 (ReLU's backward, a its output); both [rows, cols] with
// unit column stride.
void ReluBackward(const torch::Tensor& a, const torch::Tensor& d) {
  const int64_t rows = a.size(0), cols = a.size(1), sa = a.stride(0), sd = d.stride(0);
  const float* pa = a.data_ptr<float>();
  float* pd = d.data_ptr<float>();
  for (int64_t r = 0; r < rows; ++r, pa += sa, pd += sd)
    for (int64_t c = 0; c < cols; ++c) pd[c] = pa[c] > 0.0f ? pd[c] : 0.0f;
}

void RequireFloatVector(const torch::Tensor& t, int64_t size, const char* what) {
  Require(t.scalar_type() == torch::kFloat32 && t.dim() == 1 && t.size(0) == size && t.is_contiguous(),
          std::string(what) + " is not a contiguous float32 vector of " + std::to_string(size));
}

}  // namespace

ParallelMlp::ParallelMlp(int64_t in, const std::vector<int64_t>& hidden, int64_t out, int64_t copies)
    : copies_(copies) {
  Require(in > 0 && out > 0 && copies > 0 && !hidden.empty(), "MLP shape is empty");
  widths_.push_back(in);
  for (int64_t h : hidden) {
    Require(h > 0, "MLP hidden width " + std::to_string(h) + " is not positive");
    widths_.push_back(h);
  }
  widths_.push_back(out);
}

int64_t ParallelMlp::num_params() const {
  int64_t n = (widths_[0] + 1) * copies_ * widths_[1];
  for (size_t l = 1; l + 1 < widths_.size(); ++l) n += copies_ * (widths_[l] + 1) * widths_[l + 1];
  return n;
}

std::vector<torch::Tensor> ParallelMlp::Layers(const torch::Tensor& flat) const {
  RequireFloatVector(flat, num_params(), "MLP parameter tensor");
  std::vector<torch::Tensor> out;
  int64_t offset = 0;
  auto take = [&](at::IntArrayRef shape) {
    int64_t n = 1;
    for (int64_t s : shape) n *= s;
    out.push_back(flat.narrow(0, offset, n).view(shape));
    offset += n;
  };
  take({widths_[0], copies_ * widths_[1]});
  take({copies_ * widths_[1]});
  for (size_t l = 1; l + 1 < widths_.size(); ++l) {
    take({copies_, widths_[l], widths_[l + 1]});
    take({copies_, 1, widths_[l + 1]});
  }
  return out;
}

void ParallelMlp::Initialise(const torch::Tensor& flat) const {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> layers = Layers(flat);
  for (size_t i = 0; i < layers.size(); ++i) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(widths_[i / 2]));
    layers[i].uniform_(-bound, bound);
  }
}

torch::Tensor ParallelMlp::Rows(const std::vector<torch::Tensor>& buffers, size_t l, int64_t k) const {
  return l == 0 ? buffers[0].narrow(0, 0, rows_) : buffers[l][k].narrow(0, 0, rows_);
}

torch::Tensor ParallelMlp::Input(size_t l, int64_t k) const {
  if (l == 0) return x_;
  if (l == 1) return Rows(act_, 0, k).narrow(1, k * widths_[1], widths_[1]);
  return Rows(act_, l - 1, k);
}

torch::Tensor ParallelMlp::Forward(const torch::Tensor& flat, const torch::Tensor& x) {
  Require(x.scalar_type() == torch::kFloat32 && x.dim() == 2 && x.size(1) == in(),
          "MLP input is not a float32 [N, " + std::to_string(in()) + "] matrix");
  const int64_t n = x.size(0);
  if (n > capacity_) {
    // Buffers only grow, so alternating batch sizes (the target's 2B rows,
    // the updates' B, acting's 1) allocate once.
    act_.clear();
    delta_.clear();
    for (size_t l = 0; l + 1 < widths_.size(); ++l) {
      const std::vector<int64_t> shape =
          l == 0 ? std::vector<int64_t>{n, copies_ * widths_[1]} : std::vector<int64_t>{copies_, n, widths_[l + 1]};
      act_.push_back(torch::empty(shape));
      delta_.push_back(torch::empty(shape));
    }
    capacity_ = n;
  }
  x_ = x;
  rows_ = n;
  const std::vector<torch::Tensor> p = Layers(flat);
  torch::Tensor first = Rows(act_, 0, 0);
  at::addmm_out(first, p[1], x, p[0]);
  first.relu_();
  const size_t layers = widths_.size() - 1;
  for (size_t l = 1; l < layers; ++l) {
    for (int64_t k = 0; k < copies_; ++k) {
      torch::Tensor y = Rows(act_, l, k);
      at::addmm_out(y, p[2 * l + 1][k], Input(l, k), p[2 * l][k]);
      if (l + 1 < layers) y.relu_();
    }
  }
  return act_[layers - 1].narrow(1, 0, n);
}

void ParallelMlp::Backward(const torch::Tensor& flat, const torch::Tensor& d_out, const torch::Tensor& grad,
                           const torch::Tensor& d_input, int64_t input_from) {
  Require(rows_ > 0, "MLP backward pass without a forward pass");
  Require(d_out.dim() == 3 && d_out.size(0) == copies_ && d_out.size(1) == rows_ && d_out.size(2) == out(),
          "MLP output gradient does not match the last forward pass");
  const std::vector<torch::Tensor> p = Layers(flat);
  std::vector<torch::Tensor> g;
  if (grad.defined()) g = Layers(grad);
  const size_t layers = widths_.size() - 1;
  for (size_t l = layers - 1; l >= 1; --l) {
    for (int64_t k = 0; k < copies_; ++k) {
      const torch::Tensor d = l + 1 == layers ? d_out[k] : Rows(delta_, l, k);
      const torch::Tensor in = Input(l, k);
      if (grad.defined()) {
        torch::Tensor w = g[2 * l][k], b = g[2 * l + 1][k];
        at::mm_out(w, in.t(), d);
        at::sum_out(b, d, at::IntArrayRef{0}, true);
      }
      torch::Tensor d_in = l == 1 ? Rows(delta_, 0, k).narrow(1, k * widths_[1], widths_[1]) : Rows(delta_, l - 1, k);
      at::mm_out(d_in, d, p[2 * l][k].t());
      ReluBackward(in, d_in);
    }
  }
  const torch::Tensor d0 = Rows(delta_, 0, 0);
  if (grad.defined()) {
    at::mm_out(g[0], x_.t(), d0);
    at::sum_out(g[1], d0, at::IntArrayRef{0});
  }
  if (d_input.defined()) {
    Require(input_from >= 0 && input_from < in() && d_input.size(0) == rows_ && d_input.size(1) == in() - input_from,
            "MLP input gradient has the wrong shape");
    torch::Tensor out = d_input;
    at::mm_out(out, d0, p[0].narrow(0, input_from, in() - input_from).t());
  }
}

FlatAdam::FlatAdam(int64_t size, double learning_rate_, double beta1_, double beta2_, double eps_)
    : learning_rate(learning_rate_),
      beta1(beta1_),
      beta2(beta2_),
      eps(eps_),
      exp_avg(torch::zeros({size})),
      exp_avg_sq(torch::zeros({size})),
      denom_(torch::empty({size})) {}

void FlatAdam::Step(const torch::Tensor& param, const torch::Tensor& grad) {
  const int64_t n = exp_avg.size(0);
  RequireFloatVector(param, n, "Adam parameter tensor");
  RequireFloatVector(grad, n, "Adam gradient tensor");
  torch::NoGradGuard no_grad;
  ++steps;
  const double correction1 = 1.0 - std::pow(beta1, static_cast<double>(steps));
  const double correction2 = 1.0 - std::pow(beta2, static_cast<double>(steps));
  // torch::optim::Adam's own sequence of operations (libtorch's vectorised
  // kernels; a scalar loop with sqrt and division is three times slower),
  // with the denominator in a kept buffer instead of a fresh tensor.
  exp_avg.mul_(beta1).add_(grad, 1.0 - beta1);
  exp_avg_sq.mul_(beta2).addcmul_(grad, grad, 1.0 - beta2);
  at::sqrt_out(denom_, exp_avg_sq);
  denom_.div_(std::sqrt(correction2)).add_(eps);
  param.addcdiv_(exp_avg, denom_, -learning_rate / correction1);
}

}  // namespace taskgeo::asac
