// MDPs (builders, construction from arrays, JSON), the MaxEnt solve and the
// friction tensor at one lambda.
#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/io.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::python {
namespace {

// phi as (S, A, L) or, state-only, (S, L): the (S*A) x L feature matrix.
Eigen::MatrixXd PairFeatures(const py::handle& phi, int S, int A) {
  const py::array a = py::array::ensure(phi);
  if (a && a.ndim() == 2) {
    const Eigen::MatrixXd state = ToMatrix(phi, "phi (S, L)", S, -1);
    Eigen::MatrixXd pairs(S * A, state.cols());
    for (int s = 0; s < S; ++s)
      for (int b = 0; b < A; ++b) pairs.row(s * A + b) = state.row(s);
    return pairs;
  }
  const auto f = CheckedArray(phi, "phi (S, A, L)", {S, A, -1});
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(f.data(), S * A,
                                                                                                  f.shape(2));
}

Eigen::VectorXd BaseReward(const py::object& r0, int S, int A) {
  if (r0.is_none()) return {};
  const py::array a = py::array::ensure(r0);
  if (a && a.ndim() == 1) return ToVector(r0, "base_reward (S*A,)", S * A);
  const auto r = CheckedArray(r0, "base_reward (S, A)", {S, A});
  return Eigen::Map<const Eigen::VectorXd>(r.data(), S * A);
}

// P(s'|s,a) dense, shape (S, A, S): the nonzero entries become the kernel.
mdp::Mdp DenseMdp(const py::handle& P, const py::handle& phi, const py::object& r0, const std::string& name) {
  const py::array probe = py::array::ensure(P);
  if (!probe || probe.ndim() != 3)
    throw py::value_error(
        "P: expected a dense (S, A, S) array or a tuple (states, actions, next_states, probabilities)");
  const auto p = CheckedArray(P, "P (S, A, S)", {-1, -1, probe.shape(0)});
  const int S = static_cast<int>(p.shape(0)), A = static_cast<int>(p.shape(1));
  std::vector<std::vector<mdp::Transition>> kernel(static_cast<size_t>(S * A));
  for (int x = 0; x < S * A; ++x)
    for (int t = 0; t < S; ++t) {
      const double q = p.data()[static_cast<size_t>(x) * S + t];
      if (q != 0) kernel[static_cast<size_t>(x)].push_back({t, q});
    }
  return mdp::Mdp(S, A, std::move(kernel), PairFeatures(phi, S, A), BaseReward(r0, S, A), name);
}

// Sparse triples ((s, a) -> s', p) as four equal-length arrays.
mdp::Mdp SparseMdp(const py::tuple& P, const py::handle& phi, const py::object& r0, const std::string& name, int S,
                   int A) {
  if (P.size() != 4)
    throw py::value_error("P: a sparse kernel is a tuple (states, actions, next_states, probabilities)");
  const auto s = CheckedArray(P[0], "P states", {-1});
  const py::ssize_t n = s.shape(0);
  const auto a = CheckedArray(P[1], "P actions", {n}), t = CheckedArray(P[2], "P next_states", {n});
  const auto p = CheckedArray(P[3], "P probabilities", {n});
  const py::array f = py::array::ensure(phi);
  if (S <= 0 || A <= 0) {
    if (f && f.ndim() == 3) {
      S = static_cast<int>(f.shape(0));
      A = static_cast<int>(f.shape(1));
    } else {
      throw py::value_error("sparse P with phi (S, L) needs num_states and num_actions");
    }
  }
  std::vector<std::vector<mdp::Transition>> kernel(static_cast<size_t>(S * A));
  for (py::ssize_t k = 0; k < n; ++k) {
    const double sv = s.data()[k], av = a.data()[k], tv = t.data()[k];
    if (sv != std::floor(sv) || av != std::floor(av) || tv != std::floor(tv) || sv < 0 || sv >= S || av < 0 ||
        av >= A || tv < 0 || tv >= S)
      throw py::value_error("P entry " + std::to_string(k) + ": (s, a, s') = (" + std::to_string(sv) + ", " +
                            std::to_string(av) + ", " + std::to_string(tv) + ") is not a valid index triple for S = " +
                            std::to_string(S) + ", A = " + std::to_string(A));
    kernel[static_cast<size_t>(sv * A + av)].push_back({static_cast<int>(tv), p.data()[k]});
  }
  return mdp::Mdp(S, A, std::move(kernel), PairFeatures(phi, S, A), BaseReward(r0, S, A), name);
}

// P(s'|s,a) as a dense (S, A, S) array.
py::array_t<double> DenseKernel(const mdp::Mdp& m) {
  const int S = m.num_states(), A = m.num_actions();
  py::array_t<double> P({S, A, S});
  std::fill(P.mutable_data(), P.mutable_data() + P.size(), 0.0);
  for (int x = 0; x < S * A; ++x)
    for (const mdp::Transition* t = m.begin(x); t != m.end(x); ++t)
      P.mutable_data()[static_cast<size_t>(x) * S + t->next_state] += t->probability;
  return P;
}

// The friction tensor with the solution it was computed from.
struct FrictionResult {
  mdp::MaxEntSolution solution;
  geometry::FrictionTensor tensor;
};

}  // namespace

void BindMdp(py::module_& m) {
  py::class_<mdp::Mdp>(m, "Mdp",
                       "A tabular MDP: kernel P(s'|s,a), features phi(s,a) in R^L, base reward r0(s,a); "
                       "r_lambda = r0 + phi . lambda. Pair (s, a) has flat index s*A + a.")
      .def(py::init([](const py::object& P, const py::object& phi, const py::object& base_reward,
                       const std::string& name, int num_states, int num_actions) {
             if (py::isinstance<py::tuple>(P))
               return SparseMdp(P.cast<py::tuple>(), phi, base_reward, name, num_states, num_actions);
             return DenseMdp(P, phi, base_reward, name);
           }),
           py::arg("P"), py::arg("phi"), py::arg("base_reward") = py::none(), py::arg("name") = "mdp",
           py::arg("num_states") = 0, py::arg("num_actions") = 0,
           "P: dense (S, A, S) array, or sparse (states, actions, next_states, probabilities); phi: (S, A, L) or "
           "state-only (S, L); base_reward: (S, A) or (S*A,). Rows must sum to 1 and entries be finite.")
      .def_property_readonly("num_states", &mdp::Mdp::num_states)
      .def_property_readonly("num_actions", &mdp::Mdp::num_actions)
      .def_property_readonly("num_pairs", &mdp::Mdp::num_pairs)
      .def_property_readonly("num_features", &mdp::Mdp::num_features)
      .def_property_readonly("name", &mdp::Mdp::name)
      .def_property_readonly(
          "features", [](const mdp::Mdp& x) { return FromMatrix(x.features()); }, "(S*A, L) features, pair s*A + a")
      .def_property_readonly(
          "base_reward",
          [](const mdp::Mdp& x) {
    return FromVector(x.base_reward().size() ? x.base_reward() : Eigen::VectorXd::Zero(x.num_pairs()));
          })
      .def_property_readonly("is_deterministic", &mdp::Mdp::IsDeterministic)
      .def_property_readonly("has_state_only_features", &mdp::Mdp::HasStateOnlyFeatures)
      .def(
          "reward",
          [](const mdp::Mdp& x, const py::object& lam) {
    return FromVector(x.Reward(ToVector(lam, "lambda", x.num_features())));
          },
          py::arg("lam"), "r0 + phi . lambda, one entry per pair (S*A,)")
      .def("kernel", &DenseKernel, "P(s'|s,a) as a dense (S, A, S) array")
      .def("period", &mdp::CheckUnichain, "the period of the closed class (raises unless unichain)")
      .def("to_json", &mdp::MdpToJson, "schema taskgeo.mdp/1 (docs/formats.md)")
      .def(
          "save", [](const mdp::Mdp& x, const std::string& path) { mdp::SaveMdp(path, x); }, py::arg("path"))
      .def_static("load", &mdp::LoadMdp, py::arg("path"))
      .def_static(
          "from_json", [](const std::string& text) { return mdp::MdpFromJson(text); }, py::arg("text"))
      .def("__repr__", [](const mdp::Mdp& x) {
        return "<taskgeo.Mdp '" + x.name() + "': S=" + std::to_string(x.num_states()) +
               ", A=" + std::to_string(x.num_actions()) + ", L=" + std::to_string(x.num_features()) + ">";
      });

  m.def(
      "gridworld",
      [](int size, double slip, int features) {
    return mdp::GridWorld({size, slip, features});
      },
      py::arg("size") = 7, py::arg("slip") = 0.0, py::arg("features") = 2,
      "The paper's N x N grid world (features: the top-right and bottom-left corners; 3: + the bottom-right "
      "corner; 4: + the centre cell as a hazard, phi = -1)");
  m.def("two_state", &mdp::TwoStateChain, py::arg("switch_cost") = 1.0, "Two states, actions stay/switch");
  m.def(
      "bandit", [](const py::object& arms) { return mdp::Bandit(ToMatrix(arms, "arm_features (K, L)")); },
      py::arg("arm_features"), "One state, K arms with the given (K, L) features");
  m.def(
      "random_mdp",
      [](int states, int actions, int features, int branching, bool deterministic, bool state_only, uint64_t seed) {
    mdp::RandomMdpOptions o;
    o.num_states = states;
    o.num_actions = actions;
    o.num_features = features;
    o.branching = branching;
    o.deterministic = deterministic;
    o.state_only_features = state_only;
    o.seed = seed;
    return mdp::RandomErgodicMdp(o);
      },
      py::arg("states") = 10, py::arg("actions") = 3, py::arg("features") = 2, py::arg("branching") = 3,
      py::arg("deterministic") = false, py::arg("state_only_features") = false, py::arg("seed") = 1,
      "A random strongly connected, aperiodic MDP (reproducible for a seed)");

  py::class_<mdp::MaxEntOptions> maxent(m, "MaxEntOptions", "Options of the MaxEnt solve (mdp/maxent.h)");
  DefKeywordInit(maxent);
  maxent.def_readwrite("alpha", &mdp::MaxEntOptions::alpha)
      .def_property(
          "method", [](const mdp::MaxEntOptions& o) { return mdp::ToString(o.method); },
          [](mdp::MaxEntOptions& o, const std::string& s) { o.method = FromString<mdp::MaxEntMethod>(s); })
      .def_readwrite("tolerance", &mdp::MaxEntOptions::tolerance)
      .def_readwrite("max_iterations", &mdp::MaxEntOptions::max_iterations)
      .def_readwrite("initial_bias", &mdp::MaxEntOptions::initial_bias)
      .def_property(
          "extended_precision", [](const mdp::MaxEntOptions& o) { return o.chain.extended_precision; },
          [](mdp::MaxEntOptions& o, bool on) { o.chain.extended_precision = on; })
      .def_property(
          "chain_solver", [](const mdp::MaxEntOptions& o) { return mdp::ToString(o.chain.solver); },
          [](mdp::MaxEntOptions& o, const std::string& s) { o.chain.solver = FromString<mdp::ChainSolver>(s); });

  py::class_<mdp::MaxEntSolution>(m, "MaxEntSolution")
      .def_readonly("gain", &mdp::MaxEntSolution::gain)
      .def_readonly("bias", &mdp::MaxEntSolution::bias)
      .def_readonly("policy", &mdp::MaxEntSolution::policy)
      .def_readonly("stationary", &mdp::MaxEntSolution::stationary)
      .def_readonly("pair_distribution", &mdp::MaxEntSolution::pair_distribution)
      .def_readonly("feature_mean", &mdp::MaxEntSolution::feature_mean)
      .def_readonly("residual", &mdp::MaxEntSolution::residual)
      .def_readonly("iterations", &mdp::MaxEntSolution::iterations)
      .def_property_readonly("chain_solver",
                             [](const mdp::MaxEntSolution& s) { return mdp::ToString(s.chain->solver()); })
      .def_readonly("extended_iterations", &mdp::MaxEntSolution::extended_iterations)
      .def_readonly("alpha", &mdp::MaxEntSolution::alpha)
      .def_property_readonly("method", [](const mdp::MaxEntSolution& s) { return mdp::ToString(s.method); })
      .def("__str__", &mdp::MaxEntSolution::BriefReport);

  m.def(
      "solve",
      [](const mdp::Mdp& x, const py::object& lam, double alpha, const py::kwargs& kwargs) {
    py::dict kw(kwargs);
    mdp::MaxEntOptions o;
    o.alpha = alpha;
    ApplyMaxEntKeywords(&o, kw);  // here "method" is the MaxEnt method too
    RejectLeftover(kw, "solve");
    const Eigen::VectorXd l = ToVector(lam, "lambda", x.num_features());
    return Interruptible([&] { return mdp::SolveMaxEnt(x, l, o); });
      },
      py::arg("mdp"), py::arg("lam"), py::arg("alpha") = 0.2,
      "The MaxEnt average-reward solution at lambda; keywords: MaxEntOptions fields (method, tolerance, ...)");
  m.def(
      "evaluate_policy",
      [](const mdp::Mdp& x, const py::object& reward, const py::object& policy, double alpha) {
    const Eigen::VectorXd r = ToVector(reward, "reward", x.num_pairs());
    const Eigen::MatrixXd p = ToMatrix(policy, "policy (S, A)", x.num_states(), x.num_actions());
    const mdp::PolicyEvaluation e = mdp::EvaluatePolicy(x, r, p, alpha);
    return py::dict(py::arg("gain") = e.gain, py::arg("reward_rate") = e.reward_rate,
                    py::arg("entropy_rate") = e.entropy_rate, py::arg("stationary") = FromVector(e.stationary),
                    py::arg("bias") = FromVector(e.bias));
      },
      py::arg("mdp"), py::arg("reward"), py::arg("policy"), py::arg("alpha") = 0.2,
      "Exact gain, reward and entropy rates of any policy (S, A) for a reward (S*A,)");

  py::class_<geometry::FrictionOptions> fo(m, "FrictionOptions",
                                           "Options of the friction tensor (geometry/friction.h)");
  DefKeywordInit(fo);
  fo.def_property(
        "method", [](const geometry::FrictionOptions& o) { return geometry::ToString(o.method); },
        [](geometry::FrictionOptions& o, const std::string& s) { o.method = FromString<geometry::FrictionMethod>(s); })
      .def_readwrite("horizon", &geometry::FrictionOptions::horizon)
      .def_readwrite("power_iteration_stationary", &geometry::FrictionOptions::power_iteration_stationary)
      .def_readwrite("power_tolerance", &geometry::FrictionOptions::power_tolerance)
      .def_readwrite("power_max_iterations", &geometry::FrictionOptions::power_max_iterations)
      .def_readwrite("trajectory_length", &geometry::FrictionOptions::trajectory_length)
      .def_readwrite("replicas", &geometry::FrictionOptions::replicas)
      .def_readwrite("seed", &geometry::FrictionOptions::seed)
      .def_property(
          "window", [](const geometry::FrictionOptions& o) { return geometry::ToString(o.lags.window); },
          [](geometry::FrictionOptions& o, const std::string& s) {
    o.lags.window = FromString<geometry::LagWindow>(s);
          })
      .def_property(
          "sokal_c", [](const geometry::FrictionOptions& o) { return o.lags.sokal_c; },
          [](geometry::FrictionOptions& o, double c) { o.lags.sokal_c = c; });

  py::class_<FrictionResult>(m, "Friction", "The friction tensor at one lambda, with its MaxEnt solution")
      .def_property_readonly("gain", [](const FrictionResult& r) { return r.solution.gain; })
      .def_property_readonly("feature_mean",
                             [](const FrictionResult& r) { return FromVector(r.solution.feature_mean); })
      .def_property_readonly("residual", [](const FrictionResult& r) { return r.solution.residual; })
      .def_readonly("solution", &FrictionResult::solution)
      .def_property_readonly("method", [](const FrictionResult& r) { return geometry::ToString(r.tensor.method); })
      .def_property_readonly("beta", [](const FrictionResult& r) { return r.tensor.beta; })
      .def_property_readonly("zeta", [](const FrictionResult& r) { return FromMatrix(r.tensor.zeta); })
      .def_property_readonly("metric", [](const FrictionResult& r) { return FromMatrix(r.tensor.metric); })
      .def_property_readonly("covariance", [](const FrictionResult& r) { return FromMatrix(r.tensor.covariance); })
      .def_property_readonly("accuracy", [](const FrictionResult& r) { return r.tensor.accuracy; })
      .def_property_readonly("condition", [](const FrictionResult& r) { return r.tensor.condition; })
      .def_property_readonly(
          "standard_error",
          [](const FrictionResult& r) -> py::object {
            if (!r.tensor.standard_error.size()) return py::none();
            return FromMatrix(r.tensor.standard_error);
          },
          "sampled: the standard error of each zeta entry (None otherwise)")
      .def_property_readonly("lag_window", [](const FrictionResult& r) { return r.tensor.lag_window; })
      .def("__str__", [](const FrictionResult& r) { return r.solution.BriefReport() + "\n" + r.tensor.BriefReport(); });

  m.def(
      "friction",
      [](const mdp::Mdp& x, const py::object& lam, double alpha, const std::string& method, const py::kwargs& kwargs) {
    py::dict kw(kwargs);
    mdp::MaxEntOptions mo;
    mo.alpha = alpha;
    ApplyMaxEntKeywords(&mo, kw);
    geometry::FrictionOptions o;
    o.method = FromString<geometry::FrictionMethod>(method);
    ApplyKeywords(py::cast(&o, py::return_value_policy::reference), kw);
    RejectLeftover(kw, "friction");
    RequireValid(o, "friction options");
    const Eigen::VectorXd l = ToVector(lam, "lambda", x.num_features());
    return Interruptible([&] {
      FrictionResult r;
      r.solution = mdp::SolveMaxEnt(x, l, mo);
      r.tensor = geometry::ComputeFriction(x, r.solution, o);
      return r;
    });
      },
      py::arg("mdp"), py::arg("lam"), py::arg("alpha") = 0.2, py::arg("method") = "exact",
      "The friction tensor zeta at lambda: method exact (T = infinity), truncated (horizon=T) or sampled "
      "(trajectory_length, replicas, seed, window; error bars in standard_error). Other keywords: "
      "FrictionOptions and MaxEntOptions fields (the MaxEnt method as maxent_method).");
}

}  // namespace taskgeo::python
