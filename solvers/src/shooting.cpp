#include "taskgeo/solvers/shooting.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <memory>
#include <sstream>

#include "common.h"
#include "taskgeo/core/error.h"

namespace taskgeo::solvers {

std::string ToString(OdeMethod method) {
  switch (method) {
    case OdeMethod::kAdams: return "adams";
    case OdeMethod::kBdf: return "bdf";
  }
  return "unknown";
}

OdeMethod OdeMethodFromString(const std::string& name) {
  if (name == "adams") return OdeMethod::kAdams;
  if (name == "bdf") return OdeMethod::kBdf;
  throw Error("unknown ODE method '" + name + "' (expected adams or bdf)");
}

bool ShootingOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (segments < 1) return fail("shooting: segments must be >= 1");
  if (!(relative_tolerance > 0) || !(absolute_tolerance > 0)) return fail("shooting: CVODES tolerances must be positive");
  if (!(boundary_tolerance > 0)) return fail("shooting: boundary_tolerance must be positive");
  if (max_steps < 1 || max_newton_iterations < 1 || max_step_halvings < 1)
    return fail("shooting: step, iteration and halving limits must be >= 1");
  if (max_evaluations < 1) return fail("shooting: max_evaluations must be >= 1");
  if (max_order < 0) return fail("shooting: max_order must be >= 0 (0: automatic)");
  if (output_points < 3) return fail("shooting: output_points must be >= 3");
  if (!(regularization >= 0) || !std::isfinite(regularization)) return fail("shooting: regularization must be >= 0");
  return true;
}

ShootingSolver::ShootingSolver(ShootingOptions options) : options_(std::move(options)) {
  std::string why;
  Require(options_.IsValid(&why), why);
}

namespace {

void Silence(int, const char*, const char*, char*, void*) {}

// The geodesic ODE y = (lambda, v) -> f(y) = (v, a) and its Jacobian df/dy.
struct Ode {
  Ode(const geometry::Metric& m, double e, int dimension, int64_t limit)
      : metric(m), eps(e), L(dimension), evaluation_limit(limit) {}
  const geometry::Metric& metric;
  double eps;
  int L;
  int64_t evaluation_limit;  // metric.evaluations() may not pass this
  std::string failure;       // the last metric error or exhausted budget, for the summary
  Eigen::MatrixXd jacobian;  // SensRhs's buffer
  bool out_of_budget = false;

  // CVODES return codes: 0, 1 (recoverable: CVODES retries a smaller step;
  // lambda left the domain or the metric failed there), -1 (the budget).
  int Status(const Eigen::VectorXd& lambda) {
    if (metric.evaluations() >= evaluation_limit) {
      out_of_budget = true;
      failure = "the budget of metric evaluations (max_evaluations, --max-evaluations) is spent";
      return -1;
    }
    return metric.domain().Contains(lambda) ? 0 : 1;
  }
  // a = -(g + eps I)^{-1} c.
  int Acceleration(const Eigen::VectorXd& lambda, const Eigen::VectorXd& v, Eigen::VectorXd* a) {
    if (const int status = Status(lambda)) return status;
    try {
      metric.Evaluate(lambda, &g, &dg);
    } catch (const Error& e) {
      failure = e.what();
      return 1;
    }
    Christoffel(v);
    *a = -ldlt.solve(c);
    return a->allFinite() ? 0 : 1;
  }
  // J = [[0, I], [da/dlambda, da/dv]] at y.
  int Jacobian(const Eigen::VectorXd& lambda, const Eigen::VectorXd& v, Eigen::MatrixXd* J) {
    if (const int status = Status(lambda)) return status;
    try {
      metric.EvaluateSecond(lambda, &g, &dg, &d2g);
    } catch (const Error& e) {
      failure = e.what();
      return 1;
    }
    Christoffel(v);
    a_ = -ldlt.solve(c);
    // dc/dv: column j = d_j g v + W e_j - (d_l g v)_j over l.
    dcdv_ = W;
    dcdl_.resize(L, L);
    for (int j = 0; j < L; ++j) {
      gv_.noalias() = dg[static_cast<size_t>(j)] * v;
      dcdv_.col(j) += gv_;
      dcdv_.row(j) -= gv_.transpose();
    }
    for (int m = 0; m < L; ++m) {
      Wm_.setZero(L, L);
      for (int i = 0; i < L; ++i) Wm_ += v[i] * d2g[static_cast<size_t>(i)][static_cast<size_t>(m)];
      gv_.noalias() = Wm_ * v;
      gv_.noalias() += dg[static_cast<size_t>(m)] * a_;
      for (int l = 0; l < L; ++l) gv_[l] -= 0.5 * v.dot(d2g[static_cast<size_t>(l)][static_cast<size_t>(m)] * v);
      dcdl_.col(m) = gv_;
    }
    J->setZero(2 * L, 2 * L);
    J->topRightCorner(L, L).setIdentity();
    J->bottomLeftCorner(L, L) = -ldlt.solve(dcdl_);
    J->bottomRightCorner(L, L) = -ldlt.solve(dcdv_);
    return J->allFinite() ? 0 : 1;
  }

 private:
  // From g and dg at lambda: W = sum_i v_i d_i g, c = W v - 1/2 (v^T d_l g v)_l,
  // and the factorisation of g + eps I.
  void Christoffel(const Eigen::VectorXd& v) {
    W.setZero(L, L);
    for (int i = 0; i < L; ++i) W += v[i] * dg[static_cast<size_t>(i)];
    c = W * v;
    for (int l = 0; l < L; ++l) c[l] -= 0.5 * v.dot(dg[static_cast<size_t>(l)] * v);
    g.diagonal().array() += eps;
    ldlt.compute(g);
  }
  Eigen::MatrixXd g, W, dcdv_, dcdl_, Wm_;
  Eigen::VectorXd a_, gv_;
  std::vector<Eigen::MatrixXd> dg;
  std::vector<std::vector<Eigen::MatrixXd>> d2g;
  Eigen::VectorXd c;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
};

int Rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
  Ode& ode = *static_cast<Ode*>(data);
  const int L = ode.L;
  const Eigen::Map<const Eigen::VectorXd> state(N_VGetArrayPointer(y), 2 * L);
  Eigen::Map<Eigen::VectorXd> out(N_VGetArrayPointer(ydot), 2 * L);
  Eigen::VectorXd a;
  const int status = ode.Acceleration(state.head(L), state.tail(L), &a);
  if (status) return status;
  out.head(L) = state.tail(L);
  out.tail(L) = a;
  return 0;
}

int OdeJacobian(sunrealtype, N_Vector y, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector, N_Vector) {
  Ode& ode = *static_cast<Ode*>(data);
  const int L = ode.L;
  const Eigen::Map<const Eigen::VectorXd> state(N_VGetArrayPointer(y), 2 * L);
  Eigen::MatrixXd jac;
  if (const int status = ode.Jacobian(state.head(L), state.tail(L), &jac)) return status;
  for (int j = 0; j < 2 * L; ++j) Eigen::Map<Eigen::VectorXd>(SUNDenseMatrix_Column(J, j), 2 * L) = jac.col(j);
  return 0;
}

// s' = (df/dy) s for every sensitivity, one Jacobian for all of them.
int SensRhs(int Ns, sunrealtype, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot, void* data, N_Vector, N_Vector) {
  Ode& ode = *static_cast<Ode*>(data);
  const int L = ode.L;
  const Eigen::Map<const Eigen::VectorXd> state(N_VGetArrayPointer(y), 2 * L);
  Eigen::MatrixXd& jac = ode.jacobian;
  if (const int status = ode.Jacobian(state.head(L), state.tail(L), &jac)) return status;
  for (int i = 0; i < Ns; ++i)
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ySdot[i]), 2 * L) =
        jac * Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(yS[i]), 2 * L);
  return 0;
}

// One CVODES instance, re-initialised for every segment, with sensitivities
// along the columns of a fixed seed matrix (dy(t0) directions).
class Integrator {
 public:
  Integrator(Ode& ode, const ShootingOptions& o, int max_order, SUNContext ctx, Eigen::MatrixXd seed)
      : ode_(ode), n_(2 * ode.L), seed_(std::move(seed)), ns_(static_cast<int>(seed_.cols())),
        ratio_(o.absolute_tolerance / o.relative_tolerance) {
    y_ = N_VNew_Serial(n_, ctx);
    N_VConst(0.0, y_);
    yS_ = N_VCloneVectorArray(ns_, y_);
    mem_ = CVodeCreate(o.method == OdeMethod::kAdams ? CV_ADAMS : CV_BDF, ctx);
    Require(mem_ != nullptr, "shooting: CVodeCreate failed");
    Check(CVodeInit(mem_, Rhs, 0.0, y_), "CVodeInit");
    Check(CVodeSetErrHandlerFn(mem_, Silence, nullptr), "CVodeSetErrHandlerFn");
    SetTolerance(o.relative_tolerance);
    Check(CVodeSetUserData(mem_, &ode_), "CVodeSetUserData");
    Check(CVodeSetMaxNumSteps(mem_, o.max_steps), "CVodeSetMaxNumSteps");
    Check(CVodeSetMaxOrd(mem_, max_order), "CVodeSetMaxOrd");
    A_ = SUNDenseMatrix(n_, n_, ctx);
    ls_ = SUNLinSol_Dense(y_, A_, ctx);
    Check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
    Check(CVodeSetJacFn(mem_, OdeJacobian), "CVodeSetJacFn");
    for (int i = 0; i < ns_; ++i) N_VConst(0.0, yS_[i]);
    Check(CVodeSensInit(mem_, ns_, CV_SIMULTANEOUS, SensRhs, yS_), "CVodeSensInit");
    Check(CVodeSensEEtolerances(mem_), "CVodeSensEEtolerances");
    Check(CVodeSetSensErrCon(mem_, SUNFALSE), "CVodeSetSensErrCon");
  }
  ~Integrator() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroyVectorArray(yS_, ns_);
    N_VDestroy(y_);
  }
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // rtol, with atol in the options' ratio to it.
  void SetTolerance(double rtol) {
    Check(CVodeSStolerances(mem_, rtol, ratio_ * rtol), "CVodeSStolerances");
    rtol_ = rtol;
  }
  double tolerance() const { return rtol_; }

  // Integrates y(t0) = y0 to t1. With S: S = dy(t1)/dy0 times the seed.
  // With samples: the state at each time of `times` in (t0, t1].
  bool Run(const Eigen::VectorXd& y0, double t0, double t1, Eigen::VectorXd* y1, Eigen::MatrixXd* S,
           const std::vector<double>& times = {}, std::vector<Eigen::VectorXd>* samples = nullptr) {
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_) = y0;
    if (CVodeReInit(mem_, t0, y_) != CV_SUCCESS) return false;
    if (S) {
      for (int i = 0; i < ns_; ++i) Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(yS_[i]), n_) = seed_.col(i);
      if (CVodeSensReInit(mem_, CV_SIMULTANEOUS, yS_) != CV_SUCCESS) return false;
    } else {
      CVodeSensToggleOff(mem_);
    }
    if (CVodeSetStopTime(mem_, t1) != CV_SUCCESS) return false;
    sunrealtype t = t0;
    bool ok = true;
    for (double tout : times) {
      if (tout <= t0 || tout > t1) continue;
      if (CVode(mem_, tout, y_, &t, CV_NORMAL) < 0) {
        ok = false;
        break;
      }
      samples->push_back(Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_));
    }
    if (ok && t < t1 && CVode(mem_, t1, y_, &t, CV_NORMAL) < 0) ok = false;
    long steps = 0;
    CVodeGetNumSteps(mem_, &steps);
    steps_ += steps;
    if (!ok) return false;
    *y1 = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_);
    if (S) {
      if (CVodeGetSens(mem_, &t, yS_) != CV_SUCCESS) return false;
      S->resize(n_, ns_);
      for (int i = 0; i < ns_; ++i) S->col(i) = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(yS_[i]), n_);
    }
    return y1->allFinite();
  }
  long steps() const { return steps_; }

 private:
  static void Check(int flag, const char* what) {
    Require(flag >= 0, std::string("shooting: ") + what + " failed with flag " + std::to_string(flag));
  }
  Ode& ode_;
  int n_;
  Eigen::MatrixXd seed_;
  int ns_;
  double ratio_, rtol_ = 0;
  N_Vector y_ = nullptr;
  N_Vector* yS_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  long steps_ = 0;
};

// The multiple-shooting system: unknowns u = (v_0, (lambda_j, v_j)_{j=1..M-1}).
// The first segment needs the sensitivities to v_0 only (its lambda_0 is
// fixed): its integrator carries L of them, the others 2 L.
struct Shooter {
  Integrator& first;
  Integrator* rest;  // null for single shooting
  const Eigen::VectorXd& from;
  const Eigen::VectorXd& to;
  int M, L;

  int size() const { return L + 2 * L * (M - 1); }
  long steps() const { return first.steps() + (rest ? rest->steps() : 0); }
  void SetTolerance(double rtol) {
    first.SetTolerance(rtol);
    if (rest) rest->SetTolerance(rtol);
  }
  double tolerance() const { return first.tolerance(); }
  Integrator& For(int j) { return j == 0 ? first : *rest; }
  Eigen::VectorXd State(const Eigen::VectorXd& u, int j) const {
    Eigen::VectorXd y(2 * L);
    if (j == 0) {
      y << from, u.head(L);
    } else {
      y = u.segment(L + 2 * L * (j - 1), 2 * L);
    }
    return y;
  }
  // F and J = dF/du at u; false when an integration failed (left the
  // domain, the metric failed, the budget ran out).
  bool Evaluate(const Eigen::VectorXd& u, Eigen::VectorXd* F, Eigen::MatrixXd* J) {
    const int n = size();
    F->resize(n);
    J->setZero(n, n);
    for (int j = 0; j < M; ++j) {
      Eigen::VectorXd end;
      Eigen::MatrixXd dS;  // d end / d unknowns of segment j
      if (!For(j).Run(State(u, j), double(j) / M, double(j + 1) / M, &end, &dS)) return false;
      const int row = 2 * L * j;
      const int col = j == 0 ? 0 : L + 2 * L * (j - 1);
      if (j + 1 < M) {
        F->segment(row, 2 * L) = end - State(u, j + 1);
        J->block(row, col, 2 * L, dS.cols()) = dS;
        J->block(row, L + 2 * L * j, 2 * L, 2 * L) -= Eigen::MatrixXd::Identity(2 * L, 2 * L);
      } else {
        F->segment(row, L) = end.head(L) - to;
        J->block(row, col, L, dS.cols()) = dS.topRows(L);
      }
    }
    return true;
  }
};

// Velocities scaled by theta: the start's fallback when its trajectory leaves the domain.
Eigen::VectorXd ScaleVelocities(Eigen::VectorXd u, int L, int M, double theta) {
  u.head(L) *= theta;
  for (int j = 1; j < M; ++j) u.segment(L + 2 * L * (j - 1) + L, L) *= theta;
  return u;
}

// The straight line's velocity at constant metric speed at its start: its
// metric length times the unit direction in g(from).
Eigen::VectorXd StraightStartVelocity(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                      const Eigen::VectorXd& to, double eps) {
  const Eigen::VectorXd d = to - from;
  const double length = geometry::Length(metric, geometry::StraightPath(from, to, 2, geometry::PathInterpolation::kLinear), eps);
  const double speed = std::sqrt(metric.SquaredSpeed(from, d) + eps * d.squaredNorm());
  return d * (length / speed);
}

struct Sundials {
  SUNContext ctx = nullptr;
  Sundials() { Require(SUNContext_Create(nullptr, &ctx) == 0, "shooting: SUNContext_Create failed"); }
  ~Sundials() { SUNContext_Free(&ctx); }
};

// What the Newton iteration ended with.
struct NewtonOutcome {
  Eigen::VectorXd u;
  double residual = INFINITY;
  int iterations = 0, halvings = 0, start_halvings = 0;
  bool evaluated = false;
  std::string stop;  // why it stopped short of the tolerance
  double smallest_singular_value = NAN;  // of the last Jacobian, relative to its largest
};

// Newton's method on F(u) = 0 with backtracking: a step is halved until
// its integration stays inside the domain and |F|_2 decreases by the
// Armijo factor (1 - 1e-4 step). Inexact early on: each F is integrated at
//   rtol_k = min(1e-6, max(rtol, 1e-5 |F_{k-1}|_inf))
// (the global error, some 10-100 rtol, far below the residual it corrects);
// a failed line search first re-integrates F at the current rtol (its old
// value may be that much off), and convergence is declared only on an F
// integrated at the options' rtol.
NewtonOutcome Newton(Shooter& shooter, Eigen::VectorXd u, double tolerance, const ShootingOptions& o,
                     const bool& budget_spent) {
  NewtonOutcome r;
  const int L = shooter.L, M = shooter.M;
  Eigen::VectorXd F, F_try;
  Eigen::MatrixXd J, J_try;
  auto schedule = [&](double residual) { return std::min(1e-6, std::max(o.relative_tolerance, 1e-5 * residual)); };
  shooter.SetTolerance(schedule(INFINITY));
  // The start: velocities halved until the trajectory stays in the domain.
  for (int h = 0; h <= o.max_step_halvings && !budget_spent; ++h) {
    r.evaluated = shooter.Evaluate(u, &F, &J);
    if (r.evaluated) break;
    ++r.start_halvings;
    u = ScaleVelocities(u, L, M, 0.5);
  }
  r.u = u;
  if (!r.evaluated) {
    r.stop = "every start velocity down to 2^-" + std::to_string(o.max_step_halvings) + " of the straight line's left the domain";
    return r;
  }
  r.residual = F.cwiseAbs().maxCoeff();
  double F_tolerance = shooter.tolerance();  // the rtol F was integrated at
  while (!(r.residual <= tolerance && F_tolerance == o.relative_tolerance)) {
    if (r.residual <= tolerance) {
      // Met at a loose rtol: confirm at the options' own.
      shooter.SetTolerance(o.relative_tolerance);
      F_tolerance = o.relative_tolerance;
      if (!shooter.Evaluate(u, &F, &J)) {
        r.stop = "the converged trajectory failed at the full tolerance";
        break;
      }
      r.residual = F.cwiseAbs().maxCoeff();
      continue;
    }
    if (r.iterations >= o.max_newton_iterations) {
      r.stop = "the Newton iteration limit";
      break;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd sigma = svd.singularValues();
    r.smallest_singular_value = sigma[sigma.size() - 1] / sigma[0];
    if (!(r.smallest_singular_value > 1e-14)) {
      r.stop = "a singular shooting Jacobian (a conjugate point: the geodesic is not locally unique)";
      break;
    }
    const Eigen::VectorXd du = -svd.solve(F);
    ++r.iterations;
    shooter.SetTolerance(schedule(r.residual));
    double step = 1;
    bool accepted = false;
    for (int h = 0; h <= o.max_step_halvings && !budget_spent; ++h, step *= 0.5) {
      if (shooter.Evaluate(u + step * du, &F_try, &J_try) && F_try.norm() <= (1 - 1e-4 * step) * F.norm()) {
        accepted = true;
        break;
      }
      ++r.halvings;
    }
    if (!accepted && F_tolerance > shooter.tolerance()) {
      // F was integrated more loosely than the trials: compare like with like.
      --r.iterations;
      F_tolerance = shooter.tolerance();
      if (!shooter.Evaluate(u, &F, &J)) {
        r.stop = "the current trajectory failed at a tighter tolerance";
        break;
      }
      r.residual = F.cwiseAbs().maxCoeff();
      continue;
    }
    if (!accepted) {
      std::ostringstream m;
      m.precision(3);
      m << "no step along the Newton direction (down to 2^-" << o.max_step_halvings << ") decreased |F|_2 below "
        << F.norm() << " (the integration's accuracy at rtol " << shooter.tolerance() << " may be the floor)";
      r.stop = m.str();
      break;
    }
    u += step * du;
    F = F_try;
    J = J_try;
    F_tolerance = shooter.tolerance();
    r.u = u;
    r.residual = F.cwiseAbs().maxCoeff();
  }
  return r;
}

}  // namespace

GeodesicResult ShootingSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                     const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const ShootingOptions& o = options_;
  const int L = metric.dimension(), M = o.segments;
  Sundials sundials;
  Ode ode(metric, o.regularization, L, evaluations + o.max_evaluations);
  Eigen::MatrixXd velocity_seed = Eigen::MatrixXd::Zero(2 * L, L);
  velocity_seed.bottomRows(L).setIdentity();
  const int method_order = o.method == OdeMethod::kAdams ? 12 : 5;
  const int order = o.max_order > 0 ? std::min(o.max_order, method_order)
                                    : std::min(method_order, std::max(2, metric.smoothness() + 2));
  Integrator first(ode, o, order, sundials.ctx, velocity_seed);
  std::unique_ptr<Integrator> rest;
  if (M > 1) rest = std::make_unique<Integrator>(ode, o, order, sundials.ctx, Eigen::MatrixXd::Identity(2 * L, 2 * L));
  Shooter shooter{first, rest.get(), from, to, M, L};

  Eigen::VectorXd u(shooter.size());
  if (!initial && M == 1) {
    u = StraightStartVelocity(metric, from, to, o.regularization);
  } else {
    // Points and velocities at constant metric speed, as a geodesic has them.
    const geometry::Path start = geometry::ReparameterizeConstantSpeed(
        metric, initial ? *initial : geometry::StraightPath(from, to, 65), 0, o.regularization);
    u.head(L) = geometry::PathVelocity(start, 0.0);
    for (int j = 1; j < M; ++j) {
      u.segment(L + 2 * L * (j - 1), L) = geometry::PathPoint(start, double(j) / M);
      u.segment(L + 2 * L * (j - 1) + L, L) = geometry::PathVelocity(start, double(j) / M);
    }
  }

  const double scale = std::max(1.0, (to - from).cwiseAbs().maxCoeff());
  const double tolerance = o.boundary_tolerance * scale;
  const NewtonOutcome newton = Newton(shooter, u, tolerance, o, ode.out_of_budget);
  u = newton.u;

  SolverSummary s;
  s.solver = name();
  s.regularization = o.regularization;
  s.iterations = newton.iterations;
  s.tolerance = tolerance;
  s.residual = newton.residual;
  s.tolerance_met = newton.evaluated && s.residual <= tolerance;
  std::ostringstream msg;
  msg.precision(3);
  msg << "start velocity halved " << newton.start_halvings << " times; Newton " << newton.iterations << " iterations, "
      << newton.halvings << " step halvings; CVODES "
      << ToString(o.method) << " order <= " << order << ", " << M << " segment" << (M > 1 ? "s" : "");
  if (!s.tolerance_met) msg << "; stopped on " << (ode.out_of_budget ? ode.failure : newton.stop);
  // Near a conjugate point the boundary-value problem is ill-posed: the
  // geodesic is (nearly) not unique there, which the summary says.
  if (newton.smallest_singular_value < 1e-8)
    msg << "; the shooting Jacobian's singular values span " << 1 / newton.smallest_singular_value
        << ": near a conjugate point, the geodesic is not locally unique";
  if (!ode.failure.empty() && !ode.out_of_budget) msg << "; last metric failure: " << ode.failure;

  geometry::Path path = geometry::StraightPath(from, to, o.output_points);
  if (s.tolerance_met) {
    // The converged trajectory, sampled segment by segment.
    std::vector<double> times(static_cast<size_t>(o.output_points));
    for (int k = 0; k < o.output_points; ++k) times[static_cast<size_t>(k)] = double(k) / (o.output_points - 1);
    std::vector<Eigen::VectorXd> samples;
    Eigen::VectorXd end;
    bool ok = true;
    for (int j = 0; j < M && ok; ++j)
      ok = shooter.For(j).Run(shooter.State(u, j), double(j) / M, double(j + 1) / M, &end, nullptr, times, &samples);
    ok = ok && static_cast<int>(samples.size()) == o.output_points - 1;
    if (ok) {
      path.points.row(0) = from.transpose();
      for (int k = 1; k < o.output_points; ++k) path.points.row(k) = samples[static_cast<size_t>(k - 1)].head(L).transpose();
      path.points.row(o.output_points - 1) = to.transpose();
      // v^T (g + eps I) v is conserved along a geodesic: L = |v(0)|, E = L^2.
      const Eigen::VectorXd v0 = u.head(L), v1 = end.tail(L);
      const double e0 = metric.SquaredSpeed(from, v0) + o.regularization * v0.squaredNorm();
      const double e1 = metric.SquaredSpeed(end.head(L), v1) + o.regularization * v1.squaredNorm();
      s.length = std::sqrt(e0);
      s.energy = e0;
      msg << "; speed drift |v(1)|/|v(0)| - 1 = " << std::sqrt(e1 / e0) - 1;
    } else {
      s.tolerance_met = false;
      msg << "; the converged trajectory could not be re-integrated";
    }
  }
  msg << "; " << shooter.steps() << " CVODES steps";
  s.message = msg.str();
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (newton.evaluated && !ode.out_of_budget ? TerminationType::kNoConvergence
                                                                            : TerminationType::kFailure);
  const bool measured = s.tolerance_met;  // length and energy from the ODE's invariant
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock, measured);
}

}  // namespace taskgeo::solvers
