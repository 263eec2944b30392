#include "taskgeo/geometry/path.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "taskgeo/core/bisection.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/core/roots.h"

namespace taskgeo::geometry {

const SpellingTable<PathInterpolation>& Spellings(PathInterpolation) {
  static const SpellingTable<PathInterpolation> table{
      "path interpolation", {{PathInterpolation::kLinear, "linear"}, {PathInterpolation::kCubic, "cubic"}}};
  return table;
}

bool Path::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (points.rows() < 2 || points.cols() < 1) return fail("a path needs at least 2 points");
  if (times.size() != points.rows()) return fail("a path needs one time per point");
  if (!points.allFinite() || !times.allFinite()) return fail("a path has non-finite points or times");
  if (times[0] != 0.0 || times[times.size() - 1] != 1.0) return fail("path times must run from 0 to 1");
  for (Eigen::Index k = 1; k < times.size(); ++k)
    if (!(times[k] > times[k - 1])) return fail("path times must be strictly increasing");
  return true;
}

namespace {

void Check(const Path& path) {
  std::string why;
  Require(path.IsValid(&why), "path: " + why);
}

// Node k's tangent of the cubic form: the derivative at t_k of the parabola
// through samples k - 1, k, k + 1 (second order on non-uniform times;
// one-sided at the ends, the chord for a 2-point path). Computed where
// needed, so sampling a path is O(1) beyond locating its segment.
Eigen::RowVectorXd Tangent(const Path& p, int k) {
  const int n = p.size();
  if (n == 2) return (p.points.row(1) - p.points.row(0)) / (p.times[1] - p.times[0]);
  const int a = std::clamp(k - 1, 0, n - 3), b = a + 1, c = a + 2;
  const double ta = p.times[a], tb = p.times[b], tc = p.times[c], t = p.times[k];
  const double wa = (2 * t - tb - tc) / ((ta - tb) * (ta - tc));
  const double wb = (2 * t - ta - tc) / ((tb - ta) * (tb - tc));
  const double wc = (2 * t - ta - tb) / ((tc - ta) * (tc - tb));
  return wa * p.points.row(a) + wb * p.points.row(b) + wc * p.points.row(c);
}

// Position and velocity on segment k at local u in [0, 1].
struct Segments {
  const Path& path;
  explicit Segments(const Path& p) : path(p) {}
  void At(int k, double u, Eigen::VectorXd* x, Eigen::VectorXd* v) const {
    const double h = path.times[k + 1] - path.times[k];
    const Eigen::VectorXd a = path.points.row(k).transpose(), b = path.points.row(k + 1).transpose();
    if (path.interpolation == PathInterpolation::kLinear) {
      if (x) *x = a + u * (b - a);
      if (v) *v = (b - a) / h;
      return;
    }
    const Eigen::VectorXd da = Tangent(path, k).transpose() * h, db = Tangent(path, k + 1).transpose() * h;
    if (x)
      *x = (1 - u * u * (3 - 2 * u)) * a + u * (1 - u) * (1 - u) * da + u * u * (3 - 2 * u) * b + u * u * (u - 1) * db;
    if (v) *v = (6 * u * (u - 1) * a + (1 - u) * (1 - 3 * u) * da + 6 * u * (1 - u) * b + u * (3 * u - 2) * db) / h;
  }
};

// The local u in (0, 1) where a cubic segment's coordinate c may be
// extreme: the zeros of its derivative, the quadratic
// (6a + 3da - 6b + 3db) u^2 + (6b - 6a - 4da - 2db) u + da.
std::vector<double> CriticalPoints(const Path& path, int k, int c) {
  const double h = path.times[k + 1] - path.times[k];
  const double a = path.points(k, c), b = path.points(k + 1, c);
  const double da = Tangent(path, k)[c] * h, db = Tangent(path, k + 1)[c] * h;
  const double A = 6 * a + 3 * da - 6 * b + 3 * db, B = 6 * b - 6 * a - 4 * da - 2 * db, C = da;
  std::vector<double> roots;
  if (A == 0) {
    if (B != 0) roots.push_back(-C / B);
  } else {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
      roots.push_back(q / A);
      if (q != 0) roots.push_back(C / q);
    }
  }
  std::vector<double> inside;
  for (double u : roots)
    if (u > 0 && u < 1) inside.push_back(u);
  return inside;
}

int SegmentOf(const Path& p, double t) {
  const auto it = std::upper_bound(p.times.data(), p.times.data() + p.times.size(), t);
  const int k = static_cast<int>(it - p.times.data()) - 1;
  return std::clamp(k, 0, p.size() - 2);
}

// 4-point Gauss-Legendre on [0, 1].
constexpr double kNodes[4] = {0.0694318442029737, 0.3300094782075719, 0.6699905217924281, 0.9305681557970263};
constexpr double kWeights[4] = {0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269};
constexpr double kRelativeTolerance = 1e-10;
constexpr int kMaxDepth = 30;
// Pieces one segment's integral may take (a smooth segment needs a few, one
// crossing a sampled wall ~60): beyond, the integrand is not integrable to
// the tolerance there and the integral fails instead of bisecting for hours.
constexpr size_t kMaxPieces = size_t{1} << 16;

template <class F>
double GaussRule(const F& f, double l, double r) {
  double sum = 0;
  for (int q = 0; q < 4; ++q) sum += kWeights[q] * f(l + (r - l) * kNodes[q]);
  return sum * (r - l);
}

struct Piece {
  double l, r, integral;
};

// "segment k from (..) to (..)", for the errors of AdaptivePieces.
std::string DescribeSegment(const Path& path, int k) {
  return "segment " + std::to_string(k) + " from (" + FormatVector(path.points.row(k).transpose(), 6) + ") to (" +
         FormatVector(path.points.row(k + 1).transpose(), 6) + ")";
}

// [lo, hi] cut into pieces, left to right, each bisected until its halves'
// 4-point Gauss-Legendre sums agree with its own to kRelativeTolerance (of
// the running total); a piece's integral is its halves' sum (a pending
// piece's, its own estimate).
template <class F>
std::vector<Piece> AdaptivePieces(const F& f, double lo, double hi, const Path& path, int segment) {
  std::vector<Piece> pieces;
  double total = 0;
  auto split = [&](const Piece& p) {
    const double m = 0.5 * (p.l + p.r), left = GaussRule(f, p.l, m), right = GaussRule(f, m, p.r);
    return std::make_pair(Piece{p.l, m, left}, Piece{m, p.r, right});
  };
  auto accept = [&](const Piece& p, const Piece& left, const Piece& right, int depth) {
    const double sum = left.integral + right.integral, scale = std::abs(total) + std::abs(sum);
    if (depth < kMaxDepth && !(std::abs(sum - p.integral) <= kRelativeTolerance * scale)) return false;
    pieces.push_back({p.l, p.r, sum});
    total += sum;
    if (pieces.size() > kMaxPieces)
      throw Error("path integral: " + DescribeSegment(path, segment) + " needs more than " +
                  std::to_string(kMaxPieces) +
                  " Gauss pieces to reach relative 1e-10: the metric is not integrable to that accuracy along it (a "
                  "wall of the field, or an "
                  "endpoint on one)");
    return true;
  };
  Bisection<Piece>().Run(Piece{lo, hi, GaussRule(f, lo, hi)}, split, accept);
  return pieces;
}

// Segment k's speed (length) or speed^2 (energy) as a function of local u, in t.
struct SegmentIntegrand {
  const Metric& metric;
  const Segments& seg;
  int k;
  double regularization;
  bool squared;
  double operator()(double u) const {
    Eigen::VectorXd x, v;
    seg.At(k, u, &x, &v);
    const double h = seg.path.times[k + 1] - seg.path.times[k];
    const double e = std::max(0.0, metric.SquaredSpeed(x, v) + regularization * v.squaredNorm());
    return (squared ? e : std::sqrt(e)) * h;
  }
};

double SegmentIntegral(const Metric& metric, const Segments& seg, int k, double regularization, bool squared) {
  double total = 0;
  for (const Piece& p :
       AdaptivePieces(SegmentIntegrand{metric, seg, k, regularization, squared}, 0.0, 1.0, seg.path, k))
    total += p.integral;
  return total;
}

}  // namespace

Path StraightPath(const Eigen::VectorXd& from, const Eigen::VectorXd& to, int n, PathInterpolation interpolation) {
  Require(n >= 2, "straight path: needs at least 2 points");
  RequireResources(2.0 * n * double(from.size()) * 8, 0, "straight path: n " + std::to_string(n));
  Require(from.size() == to.size() && from.size() >= 1, "straight path: endpoints must have the same dimension");
  Path p;
  p.interpolation = interpolation;
  p.points.resize(n, from.size());
  p.times.resize(n);
  for (int k = 0; k < n; ++k) {
    const double t = double(k) / (n - 1);
    p.times[k] = t;
    p.points.row(k) = ((1 - t) * from + t * to).transpose();
  }
  return p;
}

namespace {

void Sample(const Path& path, double t, Eigen::VectorXd* x, Eigen::VectorXd* v) {
  Check(path);
  const int k = SegmentOf(path, t);
  Segments(path).At(k, (t - path.times[k]) / (path.times[k + 1] - path.times[k]), x, v);
}

}  // namespace

bool PathStaysInside(const Path& path, const Domain& domain) {
  Check(path);
  for (int k = 0; k < path.size(); ++k)
    if (!domain.Contains(path.points.row(k).transpose())) return false;
  if (path.interpolation == PathInterpolation::kLinear) return true;
  const Segments segments(path);
  Eigen::VectorXd x;
  for (int k = 0; k + 1 < path.size(); ++k)
    for (int c = 0; c < static_cast<int>(path.points.cols()); ++c)
      for (double u : CriticalPoints(path, k, c)) {
        segments.At(k, u, &x, nullptr);
        if (!domain.Contains(x)) return false;
      }
  return true;
}

Eigen::VectorXd PathPoint(const Path& path, double t) {
  Eigen::VectorXd x;
  Sample(path, t, &x, nullptr);
  return x;
}

Eigen::VectorXd PathVelocity(const Path& path, double t) {
  Eigen::VectorXd v;
  Sample(path, t, nullptr, &v);
  return v;
}

Eigen::VectorXd CumulativeLength(const Metric& metric, const Path& path, double regularization) {
  Check(path);
  Require(path.dimension() == metric.dimension(), "path: dimension " + std::to_string(path.dimension()) +
                                                      " does not match the metric's " +
                                                      std::to_string(metric.dimension()));
  const Segments seg(path);
  Eigen::VectorXd s(path.size());
  s[0] = 0;
  for (int k = 0; k + 1 < path.size(); ++k) s[k + 1] = s[k] + SegmentIntegral(metric, seg, k, regularization, false);
  return s;
}

double Length(const Metric& metric, const Path& path, double regularization) {
  const Eigen::VectorXd s = CumulativeLength(metric, path, regularization);
  return s[s.size() - 1];
}

double Energy(const Metric& metric, const Path& path, double regularization) {
  Check(path);
  Require(path.dimension() == metric.dimension(), "path: dimension does not match the metric");
  const Segments seg(path);
  double e = 0;
  for (int k = 0; k + 1 < path.size(); ++k) e += SegmentIntegral(metric, seg, k, regularization, true);
  return e;
}

double ExcessWork(const Metric& metric, const Path& path, double duration, double regularization) {
  Require(duration > 0 && std::isfinite(duration), "excess work: the duration tau must be positive");
  return Energy(metric, path, regularization) / duration;
}

Path ReparameterizeConstantSpeed(const Metric& metric, const Path& path, int points, double regularization) {
  Check(path);
  Require(path.dimension() == metric.dimension(), "path: dimension does not match the metric");
  // Each output point is found by a root search of a few metric evaluations.
  RequireResources(2.0 * points * (path.dimension() + 1) * 8, points * 1000.0,
                   "constant-speed reparameterisation: points " + std::to_string(points));
  const Segments seg(path);
  // Each segment's adaptive pieces, once: they give the cumulative length,
  // and a target length falls in one piece, where the 4-point rule on
  // [piece start, u] is as good as the piece's own (it passed the adaptive
  // test), so u is found by regula falsi on that rule alone.
  std::vector<std::vector<Piece>> pieces;
  Eigen::VectorXd s(path.size());
  s[0] = 0;
  for (int k = 0; k + 1 < path.size(); ++k) {
    pieces.push_back(AdaptivePieces(SegmentIntegrand{metric, seg, k, regularization, false}, 0.0, 1.0, path, k));
    s[k + 1] = s[k];
    for (const Piece& p : pieces.back()) s[k + 1] += p.integral;
  }
  const double L = s[s.size() - 1];
  Require(L > 0, "constant-speed reparameterisation: the path has zero metric length");
  if (points == 0) {
    Path out = path;
    out.times = s / L;
    out.times[0] = 0;
    out.times[out.times.size() - 1] = 1;
    for (Eigen::Index k = 1; k < out.times.size(); ++k)
      Require(out.times[k] > out.times[k - 1], "constant-speed reparameterisation: a segment has zero metric length");
    return out;
  }
  Require(points >= 2, "constant-speed reparameterisation: needs at least 2 points");
  Path out;
  out.interpolation = path.interpolation;
  out.points.resize(points, path.dimension());
  out.times.resize(points);
  Eigen::VectorXd x;
  for (int j = 0; j < points; ++j) {
    const double target = L * j / (points - 1);
    out.times[j] = double(j) / (points - 1);
    int k = static_cast<int>(std::upper_bound(s.data(), s.data() + s.size(), target) - s.data()) - 1;
    k = std::clamp(k, 0, path.size() - 2);
    const SegmentIntegrand speed{metric, seg, k, regularization, false};
    const auto& segment_pieces = pieces[static_cast<size_t>(k)];
    double need = target - s[k];
    size_t i = 0;
    while (i + 1 < segment_pieces.size() && need > segment_pieces[i].integral) need -= segment_pieces[i++].integral;
    const Piece& p = segment_pieces[i];
    const double u = IllinoisRoot([&](double v) { return GaussRule(speed, p.l, v) - need; }, p.l, p.r, -need,
                                  p.integral - need, 1e-14 * L, 0.0, 1e-12);
    seg.At(k, u, &x, nullptr);
    out.points.row(j) = x.transpose();
  }
  out.points.row(0) = path.points.row(0);
  out.points.row(points - 1) = path.points.row(path.size() - 1);
  return out;
}

std::string PathToCsv(const Metric& metric, const Path& path, double regularization) {
  const Eigen::VectorXd s = CumulativeLength(metric, path, regularization);
  std::ostringstream out;
  out.precision(17);
  out << "t";
  for (int k = 0; k < path.dimension(); ++k) out << ",lambda_" << k + 1;
  out << ",s\n";
  for (int i = 0; i < path.size(); ++i) {
    out << path.times[i];
    for (int k = 0; k < path.dimension(); ++k) out << "," << path.points(i, k);
    out << "," << s[i] << "\n";
  }
  return out.str();
}

}  // namespace taskgeo::geometry
