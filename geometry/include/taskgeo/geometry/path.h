#pragma once
// A path lambda(t), t in [0, 1], as plain data (points + times), and its
// functionals under a metric (definitions §3):
//   length       L = int_0^1 sqrt(lambda'^T g lambda') dt
//   energy       E = int_0^1 lambda'^T g lambda' dt  >=  L^2  (equality at constant metric speed)
//   excess work  W = E / tau   (linear response, driven over a duration tau)
//
// Between samples the path is either the polyline (kLinear: a lattice path
// is exactly that) or the piecewise cubic Hermite curve whose tangents are
// second-order finite differences of the samples (kCubic: for samples of a
// smooth curve). Along a geodesic the length is stationary, so the O(h^2)
// tangent error of the cubic form costs only O(h^4) in L, against O(h^2)
// for the polyline's chords.
// Every integral is adaptive Gauss-Legendre: 4 nodes per piece, each
// segment's pieces bisected until the halves agree with the whole to 1e-10
// relative. A fixed rule would misjudge a segment that crosses a sampled
// wall (definitions §2: g changes by e^40 within one cell of the grid world). A
// segment that needs more than 65536 pieces throws taskgeo::Error naming
// it (the integrand is not integrable to 1e-10 there: a wall, or an endpoint
// on one) instead of bisecting for minutes.
#include <Eigen/Dense>
#include <string>

#include "taskgeo/core/spellings.h"
#include "taskgeo/geometry/metric.h"

namespace taskgeo::geometry {

enum class PathInterpolation { kLinear, kCubic };
// Spellings: "linear", "cubic".
const SpellingTable<PathInterpolation>& Spellings(PathInterpolation);
using taskgeo::ToString;

struct Path {
  Eigen::MatrixXd points;  // n x L: row k is lambda(t_k)
  Eigen::VectorXd times;   // n, t_0 = 0 < t_1 < ... < t_{n-1} = 1
  PathInterpolation interpolation = PathInterpolation::kCubic;

  int size() const { return static_cast<int>(points.rows()); }
  int dimension() const { return static_cast<int>(points.cols()); }
  bool IsValid(std::string* why) const;
};

// n equally timed points on the straight segment from -> to.
Path StraightPath(const Eigen::VectorXd& from, const Eigen::VectorXd& to, int n,
                  PathInterpolation interpolation = PathInterpolation::kCubic);

// lambda(t) and lambda'(t) of the interpolated path.
Eigen::VectorXd PathPoint(const Path& path, double t);
Eigen::VectorXd PathVelocity(const Path& path, double t);

// Whether the interpolated curve, not only its samples, lies in the domain:
// exact for both forms (a cubic segment's coordinates are checked at their
// end points and at the zeros of their derivative).
bool PathStaysInside(const Path& path, const Domain& domain);

// The metric is g + regularization * I in all of these.
double Length(const Metric& metric, const Path& path, double regularization = 0);
double Energy(const Metric& metric, const Path& path, double regularization = 0);
double ExcessWork(const Metric& metric, const Path& path, double duration, double regularization = 0);
// s_k = length from t_0 to t_k, k = 0..n-1.
Eigen::VectorXd CumulativeLength(const Metric& metric, const Path& path, double regularization = 0);

// The same curve at constant metric speed: the times become s / L. With
// points > 0 the curve is resampled at that many points equally spaced in
// metric length (each found by regula falsi to 1e-12 in t or 1e-14 L); points = 0 keeps
// the samples and only changes their times.
Path ReparameterizeConstantSpeed(const Metric& metric, const Path& path, int points = 0, double regularization = 0);

// CSV with header t,lambda_1..lambda_L,s (s = cumulative metric length).
std::string PathToCsv(const Metric& metric, const Path& path, double regularization = 0);

}  // namespace taskgeo::geometry
