#pragma once
// The relaxation's discrete energy of an N-point polyline,
//   E_N = (N - 1) sum_k int_0^1 d_k^T (g(x_k + s d_k) + eps I) d_k ds,  d_k = x_{k+1} - x_k,
// each integral by 2-point Gauss-Legendre on pieces bisected adaptively. Why not the midpoint
// rule: on a sampled ridge (the grid world's one-cell wall, definitions §2) a long
// segment whose midpoint sits off the wall "jumps" it, and the minimiser of
// a midpoint energy is such a cheating path (measured: a midpoint length
// 1e-3 for a segment whose true length is 5e2). With the pieces refined
// until they agree with their halves, E_N is the polyline's energy, an
// upper bound of L^2 that no path can undercut. The rules are frozen for
// a Newton step's model and re-chosen where they drift from the adaptive
// E_N by more than 1e-6 of it (Minimize).
//
// Newton's method on E_N uses the full Hessian (second derivatives of g
// from Metric::EvaluateSecond: forward differences of the exact dg unless
// a metric overrides it). Why not only Gauss-Newton:
// where a path crosses a ridge at a mountain pass, the force that holds the
// crossing at the pass is r^T d^2 r, the curvature of the residuals along
// the ridge, which Gauss-Newton drops; its model is then wrong at every
// step size and Levenberg-Marquardt crawls.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taskgeo/geometry/metric.h"

namespace taskgeo::solvers::internal {

// Nodes s_q in (0, 1) and weights w_q (summing to 1) of a segment's rule.
struct SegmentRule {
  std::vector<double> s, w;
};

struct DiscreteEnergyOptions {
  double regularization = 0;  // eps
  // A segment's rule: 2-point Gauss-Legendre on pieces of [0, 1], a piece
  // of width w bisected while its halves change its integral by more than
  // quadrature_tolerance * w * (the segment's integral + the mean segment's),
  // at most max_depth times.
  double quadrature_tolerance = 1e-8;
  int max_depth = 8;
};

// The points are the rows of x; rows 0 and N - 1 (the endpoints) are fixed.
class DiscreteEnergy {
 public:
  DiscreteEnergy(const geometry::Metric& metric, DiscreteEnergyOptions options);

  // E_N with each segment's rule chosen adaptively (returned in rules);
  // +infinity when a point lies outside the domain.
  double Energy(const Eigen::MatrixXd& x, std::vector<SegmentRule>* rules = nullptr) const;
  // E_N with the given rules.
  double EnergyAt(const Eigen::MatrixXd& x, const std::vector<SegmentRule>& rules) const;
  // The stationarity residual of relaxation.h at x, max_k |dE_N/dx_k| h / E_N,
  // h = |x_{N-1} - x_0| / (N - 1), components pressed against a domain
  // bound excluded, with the rules chosen adaptively at x (returned in
  // rules); +infinity when a point lies outside the domain.
  double Residual(const Eigen::MatrixXd& x, std::vector<SegmentRule>* rules) const;

  struct NewtonReport {
    int iterations = 0;
    double residual = 0;  // Stationarity at the returned points
    bool converged = false;
    std::string message;
  };
  // Levenberg-damped Newton, (H + mu I) dx = -grad, from x (overwritten by
  // the last accepted points) until Stationarity <= tolerance; rules: x's
  // adaptive rules (from Energy) in, the rules in use at the end out.
  NewtonReport Minimize(Eigen::MatrixXd* x, std::vector<SegmentRule>* rules, double tolerance,
                        int max_iterations) const;

 private:
  class Minimizer;  // Minimize's steps (discrete_energy.cpp)
  struct Segment {
    double energy;
    Eigen::VectorXd grad_a, grad_b;    // d e / d x_k, d e / d x_{k+1}
    Eigen::MatrixXd h_aa, h_bb, h_ab;  // second derivatives (h_ab: rows x_k, columns x_{k+1})
  };
  // Buffers reused across a segment's nodes and segments (these loops are
  // the solve's cost: per-node temporaries took 6% of a grid-world solve).
  struct Scratch {
    Eigen::VectorXd d, x, gd, grad_x;
    Eigen::MatrixXd g, dx, dx_sym, xx;
    std::vector<Eigen::MatrixXd> dg;
    std::vector<std::vector<Eigen::MatrixXd>> d2g;
  };
  // order 0: energy; 1: + gradient; 2: + Hessian, of int_0^1 d^T g d ds by `rule`.
  bool EvaluateSegment(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const SegmentRule& rule, int order,
                       Segment* s, Scratch* scratch) const;
  // E_N and its gradient at the given rules, and with D (and U) its
  // Hessian's diagonal blocks D[i] (point i + 1) and couplings U[i]
  // (rows point i + 1, columns point i + 2).
  double Assemble(const Eigen::MatrixXd& x, const std::vector<SegmentRule>& rules, Eigen::MatrixXd* gradient,
                  std::vector<Eigen::MatrixXd>* D, std::vector<Eigen::MatrixXd>* U) const;
  // Residual's measure, from E_N and its gradient at x.
  double Stationarity(const Eigen::MatrixXd& x, const Eigen::MatrixXd& gradient, double energy) const;
  // Component c of a point at x, with that gradient, pressed against a domain bound.
  bool Pressed(double x, double gradient, int c) const;
  // The adaptive rule of segment a -> b and its integral.
  SegmentRule AdaptiveRule(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double mean, double* integral) const;

  const geometry::Metric& metric_;
  DiscreteEnergyOptions options_;
  int L_;
};

}  // namespace taskgeo::solvers::internal
