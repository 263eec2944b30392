#include "taskgeo/solvers/shooting.h"

#include <arkode/arkode_erkstep.h>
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
    case OdeMethod::kErk:
      return "erk";
    case OdeMethod::kAdams:
      return "adams";
    case OdeMethod::kBdf:
      return "bdf";
  }
  return "unknown";
}

OdeMethod OdeMethodFromString(const std::string& name) {
  if (name == "erk") return OdeMethod::kErk;
  if (name == "adams") return OdeMethod::kAdams;
  if (name == "bdf") return OdeMethod::kBdf;
  throw Error("unknown ODE method '" + name + "' (expected erk, adams or bdf)");
}

bool ShootingOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (segments < 1) return fail("shooting: segments must be >= 1");
  if (!(relative_tolerance > 0) || !(absolute_tolerance > 0))
    return fail("shooting: CVODES tolerances must be positive");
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
  bool out_of_budget = false;

  // CVODES's and ARKODE's return codes: 0, 1 (recoverable: the integrator
  // retries a smaller step; lambda left the domain or the metric failed
  // there), -1 (the budget).
  int Status(const Eigen::VectorXd& lambda) {
    if (metric.evaluations() >= evaluation_limit) {
      out_of_budget = true;
      failure = "the budget of metric evaluations (max_evaluations, --max-evaluations) is spent";
      return -1;
    }
    return metric.domain().Contains(lambda) ? 0 : 1;
  }
  // a = -(g + eps I)^{-1} c. The inputs are views into the integrator's
  // state; every buffer is a member, so the inner loop allocates nothing.
  using ConstView = Eigen::Ref<const Eigen::VectorXd>;
  int Acceleration(const ConstView& lambda, const ConstView& v, Eigen::VectorXd* a) {
    lambda_ = lambda;
    v_ = v;
    if (const int status = Status(lambda_)) return status;
    try {
      metric.Evaluate(lambda_, &g, &dg);
    } catch (const Error& e) {
      failure = e.what();
      return 1;
    }
    Christoffel();
    *a = -c;
    ldlt.solveInPlace(*a);
    return a->allFinite() ? 0 : 1;
  }
  // J = [[0, I], [da/dlambda, da/dv]] at y.
  int Jacobian(const ConstView& lambda, const ConstView& v, Eigen::MatrixXd* J) {
    lambda_ = lambda;
    v_ = v;
    if (const int status = Status(lambda_)) return status;
    try {
      metric.EvaluateSecond(lambda_, &g, &dg, &d2g);
    } catch (const Error& e) {
      failure = e.what();
      return 1;
    }
    Christoffel();
    a_ = -c;
    ldlt.solveInPlace(a_);
    // rhs_ = [dc/dlambda + dg a, dc/dv], solved in one call (a small
    // system's solve costs its call more than its columns).
    rhs_.resize(L, 2 * L);
    // dc/dv: column j = d_j g v + W e_j - (d_l g v)_j over l.
    auto dcdv = rhs_.rightCols(L);
    dcdv = W;
    for (int j = 0; j < L; ++j) {
      gv_.noalias() = dg[static_cast<size_t>(j)].lazyProduct(v_);
      dcdv.col(j) += gv_;
      dcdv.row(j) -= gv_.transpose();
    }
    for (int m = 0; m < L; ++m) {
      Wm_.setZero(L, L);
      for (int i = 0; i < L; ++i) Wm_ += v_[i] * d2g[static_cast<size_t>(i)][static_cast<size_t>(m)];
      gv_.noalias() = Wm_.lazyProduct(v_);
      gv_.noalias() += dg[static_cast<size_t>(m)].lazyProduct(a_);
      for (int l = 0; l < L; ++l) {
        tmp_.noalias() = d2g[static_cast<size_t>(l)][static_cast<size_t>(m)].lazyProduct(v_);
        gv_[l] -= 0.5 * v_.dot(tmp_);
      }
      rhs_.col(m) = gv_;
    }
    ldlt.solveInPlace(rhs_);
    J->setZero(2 * L, 2 * L);
    J->topRightCorner(L, L).setIdentity();
    J->bottomRows(L) = -rhs_;
    return J->allFinite() ? 0 : 1;
  }
  const Eigen::VectorXd& acceleration() const { return a_; }  // a at the last Jacobian's y
  Eigen::VectorXd acceleration_buffer;                        // the callbacks' output for Acceleration
  Eigen::MatrixXd jacobian_buffer;                            // and for Jacobian

 private:
  // (Products of these L x L matrices are lazy: coefficient loops, no
  // general matrix-vector kernel call per product.)
  // From g and dg at lambda: W = sum_i v_i d_i g, c = W v - 1/2 (v^T d_l g v)_l,
  // and the factorisation of g + eps I.
  void Christoffel() {
    W.setZero(L, L);
    for (int i = 0; i < L; ++i) W += v_[i] * dg[static_cast<size_t>(i)];
    c.noalias() = W.lazyProduct(v_);
    for (int l = 0; l < L; ++l) {
      tmp_.noalias() = dg[static_cast<size_t>(l)].lazyProduct(v_);
      c[l] -= 0.5 * v_.dot(tmp_);
    }
    g.diagonal().array() += eps;
    ldlt.compute(g);
  }
  Eigen::MatrixXd g, W, rhs_, Wm_;
  Eigen::VectorXd lambda_, v_, a_, gv_, tmp_;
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
  Eigen::VectorXd& a = ode.acceleration_buffer;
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
  Eigen::MatrixXd& jac = ode.jacobian_buffer;
  if (const int status = ode.Jacobian(state.head(L), state.tail(L), &jac)) return status;
  for (int j = 0; j < 2 * L; ++j) Eigen::Map<Eigen::VectorXd>(SUNDenseMatrix_Column(J, j), 2 * L) = jac.col(j);
  return 0;
}

// s' = (df/dy) s for every sensitivity, one Jacobian for all of them.
int SensRhs(int Ns, sunrealtype, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot, void* data, N_Vector, N_Vector) {
  Ode& ode = *static_cast<Ode*>(data);
  const int L = ode.L;
  const Eigen::Map<const Eigen::VectorXd> state(N_VGetArrayPointer(y), 2 * L);
  Eigen::MatrixXd& jac = ode.jacobian_buffer;
  if (const int status = ode.Jacobian(state.head(L), state.tail(L), &jac)) return status;
  for (int i = 0; i < Ns; ++i)
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(ySdot[i]), 2 * L) =
        jac * Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(yS[i]), 2 * L);
  return 0;
}

// One integration of the geodesic ODE over a segment, with or without the
// sensitivities dy(t1)/dy(t0) along the columns of a fixed seed matrix.
class Integrator {
 public:
  virtual ~Integrator() = default;
  // rtol, with atol in the options' ratio to it.
  virtual void SetTolerance(double rtol) = 0;
  virtual double tolerance() const = 0;
  // Integrates y(t0) = y0 to t1. With S: S = dy(t1)/dy0 times the seed.
  // With samples: the state at each time of `times` in (t0, t1].
  virtual bool Run(const Eigen::VectorXd& y0, double t0, double t1, Eigen::VectorXd* y1, Eigen::MatrixXd* S,
                   const std::vector<double>& times = {}, std::vector<Eigen::VectorXd>* samples = nullptr) = 0;
  virtual long steps() const = 0;
};

// One CVODES instance, re-initialised for every segment, with forward
// sensitivities (simultaneous corrector, not in the error test).
class CvodesIntegrator : public Integrator {
 public:
  CvodesIntegrator(Ode& ode, const ShootingOptions& o, int max_order, SUNContext ctx, Eigen::MatrixXd seed)
      : ode_(ode),
        n_(2 * ode.L),
        seed_(std::move(seed)),
        ns_(static_cast<int>(seed_.cols())),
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
  ~CvodesIntegrator() override {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroyVectorArray(yS_, ns_);
    N_VDestroy(y_);
  }
  CvodesIntegrator(const CvodesIntegrator&) = delete;
  CvodesIntegrator& operator=(const CvodesIntegrator&) = delete;

  void SetTolerance(double rtol) override {
    Check(CVodeSStolerances(mem_, rtol, ratio_ * rtol), "CVodeSStolerances");
    rtol_ = rtol;
  }
  double tolerance() const override { return rtol_; }

  bool Run(const Eigen::VectorXd& y0, double t0, double t1, Eigen::VectorXd* y1, Eigen::MatrixXd* S,
           const std::vector<double>& times = {}, std::vector<Eigen::VectorXd>* samples = nullptr) override {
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
  long steps() const override { return steps_; }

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

// The augmented state z = (y, S_1..S_ns) of y' = f(y), S_i' = (df/dy) S_i:
// the variational equations integrated with the state, one d^2 g per stage.
struct Augmented {
  Ode& ode;
  int ns = 0;  // sensitivities carried (0: the state alone)
};

int AugmentedRhs(sunrealtype, N_Vector z, N_Vector zdot, void* data) {
  Augmented& aug = *static_cast<Augmented*>(data);
  Ode& ode = aug.ode;
  const int L = ode.L, n = 2 * L;
  const sunrealtype* in = N_VGetArrayPointer(z);
  sunrealtype* out = N_VGetArrayPointer(zdot);
  const Eigen::Map<const Eigen::VectorXd> lambda(in, L), v(in + L, L);
  Eigen::Map<Eigen::VectorXd>(out, L) = v;
  Eigen::Map<Eigen::VectorXd> a(out + L, L);
  if (aug.ns == 0) {
    if (const int status = ode.Acceleration(lambda, v, &ode.acceleration_buffer)) return status;
    a = ode.acceleration_buffer;
    return 0;
  }
  if (const int status = ode.Jacobian(lambda, v, &ode.jacobian_buffer)) return status;
  a = ode.acceleration();
  // J s = (s_v, da/dlambda s_lambda + da/dv s_v) for J = [[0, I], [da/dlambda, da/dv]].
  for (int i = 0; i < aug.ns; ++i) {
    const Eigen::Map<const Eigen::VectorXd> s(in + n * (i + 1), n);
    Eigen::Map<Eigen::VectorXd> ds(out + n * (i + 1), n);
    ds.head(L) = s.tail(L);
    ds.tail(L).noalias() = ode.jacobian_buffer.bottomRows(L).lazyProduct(s);
  }
  return 0;
}

// The explicit Runge-Kutta table of the highest order <= `order`.
ARKODE_ERKTableID ErkTable(int order) {
  if (order >= 8) return ARKODE_FEHLBERG_13_7_8;
  if (order >= 6) return ARKODE_VERNER_8_5_6;
  if (order >= 5) return ARKODE_DORMAND_PRINCE_7_4_5;
  if (order >= 4) return ARKODE_ZONNEVELD_5_3_4;
  return ARKODE_BOGACKI_SHAMPINE_4_2_3;
}

// ARKODE's explicit Runge-Kutta (ERKStep) on the augmented state,
// re-initialised for every segment. Unlike a multistep method it starts
// every segment at full order: no order ramp-up, which dominated CVODES's
// short integrations. The error test covers the state only (the
// sensitivities' tolerances are 1e30: Newton needs its Jacobian only to
// the accuracy of its convergence rate, as with CVODES's SensErrCon off).
// One ERKStep instance per (sensitivities or none) x (table): the table of
// the options' order below rtol 1e-7, else order <= 5 (Dormand-Prince:
// the loose early Newton iterates need few steps, and 7 stages cost half
// of Fehlberg's 13 there).
class ErkIntegrator : public Integrator {
 public:
  ErkIntegrator(Ode& ode, const ShootingOptions& o, int order, SUNContext ctx, Eigen::MatrixXd seed)
      : seed_(std::move(seed)),
        n_(2 * ode.L),
        ratio_(o.absolute_tolerance / o.relative_tolerance),
        max_steps_(o.max_steps),
        ctx_(ctx) {
    for (int k = 0; k < 4; ++k) {
      instances_[k].aug = std::make_unique<Augmented>(Augmented{ode, k / 2 ? static_cast<int>(seed_.cols()) : 0});
      instances_[k].table = ErkTable(k % 2 ? std::min(order, 5) : order);
    }
  }
  void SetTolerance(double rtol) override { rtol_ = rtol; }
  double tolerance() const override { return rtol_; }

  bool Run(const Eigen::VectorXd& y0, double t0, double t1, Eigen::VectorXd* y1, Eigen::MatrixXd* S,
           const std::vector<double>& times = {}, std::vector<Eigen::VectorXd>* samples = nullptr) override {
    Instance& in = instances_[2 * (S != nullptr) + (rtol_ >= 1e-7)];
    const int ns = in.aug->ns;
    const int size = n_ * (1 + ns);
    Eigen::Map<Eigen::VectorXd> z0(N_VGetArrayPointer(in.Prepare(*this, size, t0)), size);
    z0.head(n_) = y0;
    for (int i = 0; i < ns; ++i) z0.segment(n_ * (i + 1), n_) = seed_.col(i);
    if (ERKStepReInit(in.mem, AugmentedRhs, t0, in.z) != ARK_SUCCESS) return false;
    in.Tolerances(*this, size);
    if (ERKStepSetStopTime(in.mem, t1) != ARK_SUCCESS) return false;
    sunrealtype t = t0;
    bool ok = true;
    for (double tout : times) {
      if (tout <= t0 || tout > t1) continue;
      if (ERKStepEvolve(in.mem, tout, in.z, &t, ARK_NORMAL) < 0) {
        ok = false;
        break;
      }
      samples->push_back(Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(in.z), n_));
    }
    if (ok && t < t1 && ERKStepEvolve(in.mem, t1, in.z, &t, ARK_NORMAL) < 0) ok = false;
    long steps = 0;
    ERKStepGetNumSteps(in.mem, &steps);
    steps_ += steps;
    if (!ok) return false;
    const Eigen::Map<const Eigen::VectorXd> z(N_VGetArrayPointer(in.z), size);
    *y1 = z.head(n_);
    if (S) {
      S->resize(n_, ns);
      for (int i = 0; i < ns; ++i) S->col(i) = z.segment(n_ * (i + 1), n_);
    }
    return z.allFinite();
  }
  long steps() const override { return steps_; }

 private:
  struct Instance {
    std::unique_ptr<Augmented> aug;
    ARKODE_ERKTableID table{};
    N_Vector z = nullptr, atol = nullptr;
    void* mem = nullptr;
    double rtol = -1;  // the rtol mem holds
    ~Instance() {
      if (mem) ERKStepFree(&mem);
      if (atol) N_VDestroy(atol);
      if (z) N_VDestroy(z);
    }
    // Created on first use.
    N_Vector Prepare(const ErkIntegrator& e, int size, double t0) {
      if (mem) return z;
      z = N_VNew_Serial(size, e.ctx_);
      // Fused vector operations: one pass per stage combination (the
      // default composes them from pairwise sums).
      Check(N_VEnableFusedOps_Serial(z, SUNTRUE), "N_VEnableFusedOps_Serial");
      N_VConst(0.0, z);
      atol = N_VClone(z);
      mem = ERKStepCreate(AugmentedRhs, t0, z, e.ctx_);
      Require(mem != nullptr, "shooting: ERKStepCreate failed");
      Check(ERKStepSetErrHandlerFn(mem, Silence, nullptr), "ERKStepSetErrHandlerFn");
      Check(ERKStepSetUserData(mem, aug.get()), "ERKStepSetUserData");
      Check(ERKStepSetTableNum(mem, table), "ERKStepSetTableNum");
      Check(ERKStepSetMaxNumSteps(mem, e.max_steps_), "ERKStepSetMaxNumSteps");
      // Samples from the polynomial through the last accepted states:
      // no right-hand sides beyond the steps' own (the Hermite interpolant
      // of degree 5 evaluates some 12 more per step).
      Check(ERKStepSetInterpolantType(mem, ARK_INTERP_LAGRANGE), "ERKStepSetInterpolantType");
      return z;
    }
    void Tolerances(const ErkIntegrator& e, int size) {
      if (rtol == e.rtol_) return;
      Eigen::Map<Eigen::VectorXd> a(N_VGetArrayPointer(atol), size);
      a.setConstant(1e30);
      a.head(e.n_).setConstant(e.ratio_ * e.rtol_);
      Check(ERKStepSVtolerances(mem, e.rtol_, atol), "ERKStepSVtolerances");
      rtol = e.rtol_;
    }
  };
  static void Check(int flag, const char* what) {
    Require(flag >= 0, std::string("shooting: ") + what + " failed with flag " + std::to_string(flag));
  }
  Eigen::MatrixXd seed_;
  int n_;
  double ratio_, rtol_ = 0;
  long max_steps_;
  SUNContext ctx_;
  Instance instances_[4];  // [2 * sensitivities + loose]
  long steps_ = 0;
};

// The multiple-shooting system: unknowns u = (v_0, (lambda_j, v_j)_{j=1..M-1}).
// The first segment needs the sensitivities to v_0 only (its lambda_0 is
// fixed): its integrator carries L of them, the others 2 L.
const std::vector<double> kNoTimes;

struct Shooter {
  Integrator& first;
  Integrator* rest;  // null for single shooting
  const Eigen::VectorXd& from;
  const Eigen::VectorXd& to;
  int M, L;
  const std::vector<double>& times;  // the returned path's sample times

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
  // domain, the metric failed, the budget ran out). With samples: the
  // trajectory's states at `times` too.
  bool Evaluate(const Eigen::VectorXd& u, Eigen::VectorXd* F, Eigen::MatrixXd* J,
                std::vector<Eigen::VectorXd>* samples = nullptr) {
    const int n = size();
    F->resize(n);
    J->setZero(n, n);
    if (samples) samples->clear();
    for (int j = 0; j < M; ++j) {
      Eigen::VectorXd end;
      Eigen::MatrixXd dS;  // d end / d unknowns of segment j
      if (!For(j).Run(State(u, j), double(j) / M, double(j + 1) / M, &end, &dS, samples ? times : kNoTimes, samples))
        return false;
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

// The start velocity from a second-order expansion of the geodesic about
// its midpoint: lambda(t) = m + w (t - 1/2) + a (t - 1/2)^2 / 2 with
// a = a(m, w) joins the endpoints for w = to - from and
// m = (from + to) / 2 - a / 8, to an error O(|d|^3); then v(0) = w - a / 2.
// a is evaluated at the straight midpoint, then once more at the corrected
// m (when it lies in the domain). Where an acceleration fails it falls back
// to the straight line's direction at constant metric speed.
Eigen::VectorXd StartVelocity(Ode& ode, const geometry::Metric& metric, const Eigen::VectorXd& from,
                              const Eigen::VectorXd& to, double eps) {
  const Eigen::VectorXd d = to - from;
  Eigen::VectorXd m = 0.5 * (from + to), a;
  if (ode.Acceleration(m, d, &a) == 0) {
    const Eigen::VectorXd corrected = m - a / 8;
    Eigen::VectorXd a2;
    if (metric.domain().Contains(corrected) && ode.Acceleration(corrected, d, &a2) == 0) a = a2;
    const Eigen::VectorXd v = d - a / 2;
    if (v.allFinite()) return v;
  }
  const double length =
      geometry::Length(metric, geometry::StraightPath(from, to, 2, geometry::PathInterpolation::kLinear), eps);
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
  std::string stop;                      // why it stopped short of the tolerance
  double smallest_singular_value = NAN;  // of the last Jacobian, relative to its largest
  // The states at the shooter's times along u's trajectory, when its F was
  // integrated at the options' rtol (else empty: Solve re-integrates).
  std::vector<Eigen::VectorXd> samples;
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
  std::vector<Eigen::VectorXd> samples_try;
  // At the options' rtol the trajectory is sampled as it is integrated:
  // the converged one then needs no integration of its own.
  auto evaluate = [&](const Eigen::VectorXd& at, Eigen::VectorXd* F_at, Eigen::MatrixXd* J_at,
                      std::vector<Eigen::VectorXd>* samples) {
    const bool final_rtol = shooter.tolerance() == o.relative_tolerance;
    const bool ok = shooter.Evaluate(at, F_at, J_at, final_rtol ? samples : nullptr);
    if (!final_rtol || !ok) samples->clear();
    return ok;
  };
  auto schedule = [&](double residual) { return std::min(1e-6, std::max(o.relative_tolerance, 1e-5 * residual)); };
  shooter.SetTolerance(schedule(INFINITY));
  // The start: velocities halved until the trajectory stays in the domain.
  for (int h = 0; h <= o.max_step_halvings && !budget_spent; ++h) {
    r.evaluated = evaluate(u, &F, &J, &r.samples);
    if (r.evaluated) break;
    ++r.start_halvings;
    u = ScaleVelocities(u, L, M, 0.5);
  }
  r.u = u;
  if (!r.evaluated) {
    r.stop = "every start velocity down to 2^-" + std::to_string(o.max_step_halvings) +
             " of the straight line's left the domain";
    return r;
  }
  r.residual = F.cwiseAbs().maxCoeff();
  double F_tolerance = shooter.tolerance();  // the rtol F was integrated at
  while (!(r.residual <= tolerance && F_tolerance == o.relative_tolerance)) {
    if (r.residual <= tolerance) {
      // Met at a loose rtol: confirm at the options' own.
      shooter.SetTolerance(o.relative_tolerance);
      F_tolerance = o.relative_tolerance;
      if (!evaluate(u, &F, &J, &r.samples)) {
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
      if (evaluate(u + step * du, &F_try, &J_try, &samples_try) && F_try.norm() <= (1 - 1e-4 * step) * F.norm()) {
        accepted = true;
        break;
      }
      ++r.halvings;
    }
    if (!accepted && F_tolerance > shooter.tolerance()) {
      // F was integrated more loosely than the trials: compare like with like.
      --r.iterations;
      F_tolerance = shooter.tolerance();
      if (!evaluate(u, &F, &J, &r.samples)) {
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
    std::swap(r.samples, samples_try);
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
  const int method_order = o.method == OdeMethod::kErk ? 8 : o.method == OdeMethod::kAdams ? 12 : 5;
  const int order = o.max_order > 0 ? std::min(o.max_order, method_order)
                                    : std::min(method_order, std::max(2, metric.smoothness() + 2));
  auto make = [&](Eigen::MatrixXd seed) -> std::unique_ptr<Integrator> {
    if (o.method == OdeMethod::kErk)
      return std::make_unique<ErkIntegrator>(ode, o, order, sundials.ctx, std::move(seed));
    return std::make_unique<CvodesIntegrator>(ode, o, order, sundials.ctx, std::move(seed));
  };
  const std::unique_ptr<Integrator> first = make(velocity_seed);
  std::unique_ptr<Integrator> rest;
  if (M > 1) rest = make(Eigen::MatrixXd::Identity(2 * L, 2 * L));
  std::vector<double> times(static_cast<size_t>(o.output_points));
  for (int k = 0; k < o.output_points; ++k) times[static_cast<size_t>(k)] = double(k) / (o.output_points - 1);
  Shooter shooter{*first, rest.get(), from, to, M, L, times};

  Eigen::VectorXd u(shooter.size());
  if (!initial && M == 1) {
    u = StartVelocity(ode, metric, from, to, o.regularization);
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
  NewtonOutcome newton = Newton(shooter, u, tolerance, o, ode.out_of_budget);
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
      << newton.halvings << " step halvings; " << ToString(o.method) << " order <= " << order << ", " << M << " segment"
      << (M > 1 ? "s" : "");
  if (!s.tolerance_met) msg << "; stopped on " << (ode.out_of_budget ? ode.failure : newton.stop);
  // Near a conjugate point the boundary-value problem is ill-posed: the
  // geodesic is (nearly) not unique there, which the summary says.
  if (newton.smallest_singular_value < 1e-8)
    msg << "; the shooting Jacobian's singular values span " << 1 / newton.smallest_singular_value
        << ": near a conjugate point, the geodesic is not locally unique";
  if (!ode.failure.empty() && !ode.out_of_budget) msg << "; last metric failure: " << ode.failure;

  geometry::Path path = geometry::StraightPath(from, to, o.output_points);
  if (s.tolerance_met) {
    // The converged trajectory, sampled segment by segment (as Newton
    // integrated it, else once more).
    std::vector<Eigen::VectorXd> samples = std::move(newton.samples);
    bool ok = static_cast<int>(samples.size()) == o.output_points - 1;
    if (!ok) {
      samples.clear();
      Eigen::VectorXd end;
      ok = true;
      for (int j = 0; j < M && ok; ++j)
        ok = shooter.For(j).Run(shooter.State(u, j), double(j) / M, double(j + 1) / M, &end, nullptr, times, &samples);
      ok = ok && static_cast<int>(samples.size()) == o.output_points - 1;
    }
    if (ok) {
      const Eigen::VectorXd end = samples.back();  // the state at t = 1
      path.points.row(0) = from.transpose();
      for (int k = 1; k < o.output_points; ++k)
        path.points.row(k) = samples[static_cast<size_t>(k - 1)].head(L).transpose();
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
  msg << "; " << shooter.steps() << " ODE steps";
  s.message = msg.str();
  s.termination = s.tolerance_met ? TerminationType::kConverged
                                  : (newton.evaluated && !ode.out_of_budget ? TerminationType::kNoConvergence
                                                                            : TerminationType::kFailure);
  const bool measured = s.tolerance_met;  // length and energy from the ODE's invariant
  return internal::Finish(metric, std::move(path), std::move(s), evaluations, clock, measured);
}

}  // namespace taskgeo::solvers
