#include "taskgeo/solvers/shooting.h"

#include <cvodes/cvodes.h>
#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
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
  if (max_steps < 1 || max_newton_iterations < 1) return fail("shooting: step and iteration limits must be >= 1");
  if (!(sensitivity_step > 0)) return fail("shooting: sensitivity_step must be positive");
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

// The ODE y = (lambda, v) -> (v, a(lambda, v)).
struct Ode {
  const geometry::Metric& metric;
  double eps;
  int L;
  double fd_step;
  std::string failure;  // the last metric error, for the summary

  // Returns 0, or 1 (recoverable: CVODES retries a smaller step) when lambda
  // leaves the domain or the metric fails there.
  int Acceleration(const Eigen::VectorXd& lambda, const Eigen::VectorXd& v, Eigen::VectorXd* a) {
    if (!metric.domain().Contains(lambda)) return 1;
    try {
      Eigen::MatrixXd g;
      std::vector<Eigen::MatrixXd> dg;
      metric.Evaluate(lambda, &g, &dg);
      *a = geometry::GeodesicAcceleration(geometry::Regularized(g, eps), dg, v);
      return a->allFinite() ? 0 : 1;
    } catch (const Error& e) {
      failure = e.what();
      return 1;
    }
  }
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

// s' = (df/dy) s for every sensitivity: (s_v, da/dlambda s_lambda + da/dv s_v).
int SensRhs(int Ns, sunrealtype, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot, void* data, N_Vector, N_Vector) {
  Ode& ode = *static_cast<Ode*>(data);
  const int L = ode.L;
  const Eigen::Map<const Eigen::VectorXd> state(N_VGetArrayPointer(y), 2 * L);
  const Eigen::VectorXd lambda = state.head(L), v = state.tail(L);
  Eigen::MatrixXd g;
  std::vector<Eigen::MatrixXd> dg;
  if (!ode.metric.domain().Contains(lambda)) return 1;
  try {
    ode.metric.Evaluate(lambda, &g, &dg);
  } catch (const Error& e) {
    ode.failure = e.what();
    return 1;
  }
  const auto gamma = geometry::Christoffel(geometry::Regularized(g, ode.eps), dg);
  Eigen::MatrixXd dadv(L, L);  // -2 Gamma^k_mj v^j
  for (int k = 0; k < L; ++k) dadv.row(k) = -2.0 * (gamma[static_cast<size_t>(k)] * v).transpose();
  for (int i = 0; i < Ns; ++i) {
    const Eigen::Map<const Eigen::VectorXd> s(N_VGetArrayPointer(yS[i]), 2 * L);
    Eigen::Map<Eigen::VectorXd> out(N_VGetArrayPointer(ySdot[i]), 2 * L);
    out.head(L) = s.tail(L);
    out.tail(L) = dadv * s.tail(L);
    const double norm = s.head(L).norm();
    if (norm == 0) continue;
    const double h = ode.fd_step * std::max(1.0, lambda.norm()) / norm;
    Eigen::VectorXd ap, am;
    if (ode.Acceleration(lambda + h * s.head(L), v, &ap) || ode.Acceleration(lambda - h * s.head(L), v, &am)) return 1;
    out.tail(L) += (ap - am) / (2 * h);
  }
  return 0;
}

// One CVODES instance, re-initialised for every segment.
class Integrator {
 public:
  Integrator(Ode& ode, const ShootingOptions& o, SUNContext ctx) : ode_(ode), n_(2 * ode.L) {
    y_ = N_VNew_Serial(n_, ctx);
    N_VConst(0.0, y_);
    yS_ = N_VCloneVectorArray(n_, y_);
    mem_ = CVodeCreate(o.method == OdeMethod::kAdams ? CV_ADAMS : CV_BDF, ctx);
    Require(mem_ != nullptr, "shooting: CVodeCreate failed");
    Check(CVodeInit(mem_, Rhs, 0.0, y_), "CVodeInit");
    Check(CVodeSetErrHandlerFn(mem_, Silence, nullptr), "CVodeSetErrHandlerFn");
    Check(CVodeSStolerances(mem_, o.relative_tolerance, o.absolute_tolerance), "CVodeSStolerances");
    Check(CVodeSetUserData(mem_, &ode_), "CVodeSetUserData");
    Check(CVodeSetMaxNumSteps(mem_, o.max_steps), "CVodeSetMaxNumSteps");
    A_ = SUNDenseMatrix(n_, n_, ctx);
    ls_ = SUNLinSol_Dense(y_, A_, ctx);
    Check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
    for (int i = 0; i < n_; ++i) N_VConst(0.0, yS_[i]);
    Check(CVodeSensInit(mem_, n_, CV_SIMULTANEOUS, SensRhs, yS_), "CVodeSensInit");
    Check(CVodeSensEEtolerances(mem_), "CVodeSensEEtolerances");
    Check(CVodeSetSensErrCon(mem_, SUNFALSE), "CVodeSetSensErrCon");
  }
  ~Integrator() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroyVectorArray(yS_, n_);
    N_VDestroy(y_);
  }
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // Integrates y(t0) = y0 to t1. With S: S = dy(t1)/dy0. With samples:
  // the state at each time of `times` in (t0, t1].
  bool Run(const Eigen::VectorXd& y0, double t0, double t1, Eigen::VectorXd* y1, Eigen::MatrixXd* S,
           const std::vector<double>& times = {}, std::vector<Eigen::VectorXd>* samples = nullptr) {
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_) = y0;
    if (CVodeReInit(mem_, t0, y_) != CV_SUCCESS) return false;
    if (S) {
      for (int i = 0; i < n_; ++i) {
        N_VConst(0.0, yS_[i]);
        N_VGetArrayPointer(yS_[i])[i] = 1.0;
      }
      if (CVodeSensReInit(mem_, CV_SIMULTANEOUS, yS_) != CV_SUCCESS) return false;
    } else {
      CVodeSensToggleOff(mem_);
    }
    if (CVodeSetStopTime(mem_, t1) != CV_SUCCESS) return false;
    sunrealtype t = t0;
    for (double tout : times) {
      if (tout <= t0 || tout > t1) continue;
      if (CVode(mem_, tout, y_, &t, CV_NORMAL) < 0) return false;
      samples->push_back(Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_));
    }
    if (t < t1 && CVode(mem_, t1, y_, &t, CV_NORMAL) < 0) return false;
    *y1 = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(y_), n_);
    long steps = 0;
    CVodeGetNumSteps(mem_, &steps);
    steps_ += steps;
    if (S) {
      if (CVodeGetSens(mem_, &t, yS_) != CV_SUCCESS) return false;
      S->resize(n_, n_);
      for (int i = 0; i < n_; ++i) S->col(i) = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(yS_[i]), n_);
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
  N_Vector y_ = nullptr;
  N_Vector* yS_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  long steps_ = 0;
};

// The multiple-shooting system: unknowns u = (v_0, (lambda_j, v_j)_{j=1..M-1}).
struct Shooter {
  Integrator& integrator;
  const Eigen::VectorXd& from;
  const Eigen::VectorXd& to;
  int M, L;
  Eigen::VectorXd cached_u, cached_F;
  Eigen::MatrixXd cached_J;

  int size() const { return L + 2 * L * (M - 1); }
  Eigen::VectorXd State(const Eigen::VectorXd& u, int j) const {
    Eigen::VectorXd y(2 * L);
    if (j == 0) {
      y << from, u.head(L);
    } else {
      y = u.segment(L + 2 * L * (j - 1), 2 * L);
    }
    return y;
  }
  // Fills F and J at u; false when an integration failed.
  bool Evaluate(const Eigen::VectorXd& u) {
    const int n = size();
    Eigen::VectorXd F(n);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
    for (int j = 0; j < M; ++j) {
      Eigen::VectorXd end;
      Eigen::MatrixXd S;
      if (!integrator.Run(State(u, j), double(j) / M, double(j + 1) / M, &end, &S)) return false;
      const int row = 2 * L * j;
      const int col = j == 0 ? 0 : L + 2 * L * (j - 1);
      const Eigen::MatrixXd dS = j == 0 ? Eigen::MatrixXd(S.rightCols(L)) : S;  // d end / d unknowns of segment j
      if (j + 1 < M) {
        F.segment(row, 2 * L) = end - State(u, j + 1);
        J.block(row, col, 2 * L, dS.cols()) = dS;
        J.block(row, L + 2 * L * j, 2 * L, 2 * L) -= Eigen::MatrixXd::Identity(2 * L, 2 * L);
      } else {
        F.segment(row, L) = end.head(L) - to;
        J.block(row, col, L, dS.cols()) = dS.topRows(L);
      }
    }
    cached_u = u;
    cached_F = F;
    cached_J = J;
    return true;
  }
};

int KinsolResidual(N_Vector u, N_Vector f, void* data) {
  Shooter& s = *static_cast<Shooter*>(data);
  const Eigen::Map<const Eigen::VectorXd> uu(N_VGetArrayPointer(u), s.size());
  if (!s.Evaluate(uu)) return 1;
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(f), s.size()) = s.cached_F;
  return 0;
}

int KinsolJacobian(N_Vector u, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector) {
  Shooter& s = *static_cast<Shooter*>(data);
  const Eigen::Map<const Eigen::VectorXd> uu(N_VGetArrayPointer(u), s.size());
  if ((s.cached_u.size() != uu.size() || s.cached_u != uu) && !s.Evaluate(uu)) return 1;
  for (int j = 0; j < s.size(); ++j)
    Eigen::Map<Eigen::VectorXd>(SUNDenseMatrix_Column(J, j), s.size()) = s.cached_J.col(j);
  return 0;
}

struct Sundials {
  SUNContext ctx = nullptr;
  Sundials() { Require(SUNContext_Create(nullptr, &ctx) == 0, "shooting: SUNContext_Create failed"); }
  ~Sundials() { SUNContext_Free(&ctx); }
};

}  // namespace

GeodesicResult ShootingSolver::Solve(const geometry::Metric& metric, const Eigen::VectorXd& from,
                                     const Eigen::VectorXd& to, const geometry::Path* initial) const {
  const internal::Stopwatch clock;
  const int64_t evaluations = metric.evaluations();
  internal::CheckProblem(metric, from, to, initial, name());
  const ShootingOptions& o = options_;
  const int L = metric.dimension(), M = o.segments;
  Sundials sundials;
  Ode ode{metric, o.regularization, L, o.sensitivity_step, {}};
  Integrator integrator(ode, o, sundials.ctx);
  Shooter shooter{integrator, from, to, M, L, {}, {}, {}};
  const int n = shooter.size();

  Eigen::VectorXd u(n);
  {
    // Velocities at constant metric speed, as a geodesic has them: the
    // straight line at uniform Euclidean speed is far from that on a
    // curved metric, and multiple shooting's Newton iteration starts from
    // its velocities at every segment.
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
  N_Vector uu = N_VNew_Serial(n, sundials.ctx);
  N_Vector ones = N_VNew_Serial(n, sundials.ctx);
  N_VConst(1.0, ones);
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(uu), n) = u;
  void* kin = KINCreate(sundials.ctx);
  SUNMatrix J = SUNDenseMatrix(n, n, sundials.ctx);
  SUNLinearSolver ls = SUNLinSol_Dense(uu, J, sundials.ctx);
  KINInit(kin, KinsolResidual, uu);
  KINSetErrHandlerFn(kin, Silence, nullptr);
  KINSetPrintLevel(kin, 0);
  KINSetUserData(kin, &shooter);
  KINSetLinearSolver(kin, ls, J);
  KINSetJacFn(kin, KinsolJacobian);
  KINSetMaxSetupCalls(kin, 1);  // a fresh Jacobian every Newton step
  KINSetFuncNormTol(kin, tolerance);
  KINSetScaledStepTol(kin, 1e-15);
  KINSetNumMaxIters(kin, o.max_newton_iterations);
  const int flag = KINSol(kin, uu, KIN_LINESEARCH, ones, ones);
  long newton = 0;
  KINGetNumNonlinSolvIters(kin, &newton);
  u = Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(uu), n);
  KINFree(&kin);
  SUNLinSolFree(ls);
  SUNMatDestroy(J);
  N_VDestroy(uu);
  N_VDestroy(ones);

  SolverSummary s;
  s.solver = name();
  s.regularization = o.regularization;
  s.iterations = static_cast<int>(newton);
  s.tolerance = tolerance;
  const bool evaluated = shooter.Evaluate(u);
  s.residual = evaluated ? shooter.cached_F.cwiseAbs().maxCoeff() : INFINITY;
  s.tolerance_met = evaluated && s.residual <= tolerance;
  std::ostringstream msg;
  msg << "KINSOL flag " << flag << ", CVODES " << ToString(o.method) << ", " << M << " segment" << (M > 1 ? "s" : "");
  if (!ode.failure.empty()) msg << "; last metric failure: " << ode.failure;

  geometry::Path path = geometry::StraightPath(from, to, o.output_points);
  if (s.tolerance_met) {
    // The converged trajectory, sampled segment by segment.
    std::vector<double> times(static_cast<size_t>(o.output_points));
    for (int k = 0; k < o.output_points; ++k) times[static_cast<size_t>(k)] = double(k) / (o.output_points - 1);
    std::vector<Eigen::VectorXd> samples;
    bool ok = true;
    for (int j = 0; j < M && ok; ++j) {
      Eigen::VectorXd end;
      ok = integrator.Run(shooter.State(u, j), double(j) / M, double(j + 1) / M, &end, nullptr, times, &samples);
    }
    ok = ok && static_cast<int>(samples.size()) == o.output_points - 1;
    if (ok) {
      path.points.row(0) = from.transpose();
      for (int k = 1; k < o.output_points; ++k) path.points.row(k) = samples[static_cast<size_t>(k - 1)].head(L).transpose();
      path.points.row(o.output_points - 1) = to.transpose();
    } else {
      s.tolerance_met = false;
      msg << "; the converged trajectory could not be re-integrated";
    }
  }
  msg << "; " << integrator.steps() << " CVODES steps";
  s.message = msg.str();
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (flag == KIN_MAXITER_REACHED || flag >= 0 ? TerminationType::kNoConvergence
                                                                             : TerminationType::kFailure);
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock);
}

}  // namespace taskgeo::solvers
