#include "taskgeo/mdp/mdp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "graph.h"
#include "taskgeo/core/checksum.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::mdp {

namespace {
int ClassPeriod(const Mdp& mdp);
}  // namespace

Mdp::Mdp(int num_states, int num_actions, std::vector<std::vector<Transition>> kernel, Eigen::MatrixXd features,
         Eigen::VectorXd base_reward, std::string name)
    : num_states_(num_states),
      num_actions_(num_actions),
      features_(std::move(features)),
      base_reward_(std::move(base_reward)),
      name_(std::move(name)) {
  const std::string where = "MDP '" + name_ + "': ";
  Require(num_states_ > 0, where + "num_states must be positive, got " + std::to_string(num_states_));
  Require(num_actions_ > 0, where + "num_actions must be positive, got " + std::to_string(num_actions_));
  const int pairs = num_pairs();
  Require(static_cast<int>(kernel.size()) == pairs,
          where + "kernel has " + std::to_string(kernel.size()) + " rows, expected S*A = " + std::to_string(pairs));
  Require(features_.rows() == pairs, where + "features have " + std::to_string(features_.rows()) +
                                         " rows, expected S*A = " + std::to_string(pairs));
  Require(features_.cols() >= 1, where + "at least one feature is required");
  Require(features_.allFinite(), where + "features contain a non-finite number");
  if (base_reward_.size() == 0) base_reward_ = Eigen::VectorXd::Zero(pairs);
  Require(base_reward_.size() == pairs, where + "base_reward has " + std::to_string(base_reward_.size()) +
                                            " entries, expected S*A = " + std::to_string(pairs));
  Require(base_reward_.allFinite(), where + "base_reward contains a non-finite number");

  row_start_.assign(static_cast<size_t>(pairs) + 1, 0);
  for (int x = 0; x < pairs; ++x) {
    // Messages are built only on failure: this loop runs over every pair.
    auto row = [&] {
      return where + "P(.|s=" + std::to_string(x / num_actions_) + ",a=" + std::to_string(x % num_actions_) + ")";
    };
    if (kernel[static_cast<size_t>(x)].empty()) throw Error(row() + " has no successor");
    double sum = 0.0;
    for (const Transition& t : kernel[static_cast<size_t>(x)]) {
      if (t.next_state < 0 || t.next_state >= num_states_)
        throw Error(row() + " names state " + std::to_string(t.next_state) + ", outside 0.." +
                    std::to_string(num_states_ - 1));
      if (!(std::isfinite(t.probability) && t.probability >= 0.0))
        throw Error(row() + " has an invalid probability " + FormatNumber(t.probability));
      sum += t.probability;
    }
    if (!(std::abs(sum - 1.0) <= 1e-12)) throw Error(row() + " sums to " + FormatNumber(sum) + ", not 1");
    // Merge duplicate successors and drop zeros so the kernel is canonical.
    auto& succ = kernel[static_cast<size_t>(x)];
    std::sort(succ.begin(), succ.end(),
              [](const Transition& l, const Transition& r) { return l.next_state < r.next_state; });
    size_t count = 0;
    for (const Transition& t : succ) {
      if (t.probability == 0.0) continue;
      if (count > 0 && transitions_.back().next_state == t.next_state) {
        transitions_.back().probability += t.probability;
      } else {
        transitions_.push_back(t);
        ++count;
      }
    }
    deterministic_ = deterministic_ && count == 1;
    row_start_[static_cast<size_t>(x) + 1] = transitions_.size();
  }
  for (int s = 0; s < num_states_ && state_only_features_; ++s)
    for (int a = 1; a < num_actions_; ++a)
      if ((features_.row(Pair(s, a)) - features_.row(Pair(s, 0))).cwiseAbs().maxCoeff() != 0.0) {
        state_only_features_ = false;
        break;
      }
  try {
    period_ = ClassPeriod(*this);
  } catch (const Error& e) {
    unichain_error_ = e.what();
  }
}

Eigen::VectorXd Mdp::Reward(const Eigen::VectorXd& lambda) const {
  Require(lambda.size() == num_features(), "MDP '" + name_ + "': lambda has " + std::to_string(lambda.size()) +
                                               " entries, the MDP has " + std::to_string(num_features()) + " features");
  Require(lambda.allFinite(), "MDP '" + name_ + "': lambda contains a non-finite number");
  return base_reward_ + features_ * lambda;
}

void RequireTabularSize(int64_t S, int64_t A, int64_t L, int64_t successors, const std::string& what) {
  const int64_t max_int = std::numeric_limits<int>::max();
  Require(S >= 1 && A >= 1 && L >= 1 && successors >= 1, what + ": sizes must be positive");
  Require(S <= max_int && A <= max_int && double(S) * double(A) <= double(max_int),
          what + ": " + std::to_string(S) + " x " + std::to_string(A) + " = " + FormatNumber(double(S) * double(A)) +
              " state-action pairs, more than the " + std::to_string(max_int) + " taskgeo can index");
  RequireMemory(double(S) * double(A) * (56.0 + 8.0 * double(L) + 32.0 * double(successors)), what);
}

double DenseChainBytes(int64_t S) { return 3.0 * sizeof(double) * double(S) * double(S); }

std::string ContentChecksum(const Mdp& mdp) {
  auto bytes = [](const void* data, size_t n) { return std::string(static_cast<const char*>(data), n); };
  const int64_t sizes[3] = {mdp.num_states(), mdp.num_actions(), mdp.num_features()};
  uint32_t crc = Crc32(bytes(sizes, sizeof sizes));
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    crc = Crc32(bytes(&x, sizeof x), crc);
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) {
      crc = Crc32(bytes(&t->next_state, sizeof t->next_state), crc);
      crc = Crc32(bytes(&t->probability, sizeof t->probability), crc);
    }
  }
  const Eigen::MatrixXd& phi = mdp.features();
  crc = Crc32(bytes(phi.data(), sizeof(double) * size_t(phi.size())), crc);
  crc = Crc32(bytes(mdp.base_reward().data(), sizeof(double) * size_t(mdp.base_reward().size())), crc);
  return Crc32Hex(crc);
}

Eigen::MatrixXd StateChain(const Mdp& mdp, const Eigen::MatrixXd& policy) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(S, S);
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a) {
      const double p = policy(s, a);
      const int x = mdp.Pair(s, a);
      for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) P(s, t->next_state) += p * t->probability;
    }
  return P;
}

Eigen::SparseMatrix<double, Eigen::RowMajor> SparseStateChain(const Mdp& mdp, const Eigen::MatrixXd& policy) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  Eigen::SparseMatrix<double, Eigen::RowMajor> P(S, S);
  std::vector<double> row(static_cast<size_t>(S), 0.0);
  std::vector<int> touched;
  std::vector<char> seen(static_cast<size_t>(S), 0);
  size_t nonzeros = 0;
  for (int x = 0; x < mdp.num_pairs(); ++x) nonzeros += static_cast<size_t>(mdp.end(x) - mdp.begin(x));
  P.reserve(static_cast<Eigen::Index>(nonzeros));
  for (int s = 0; s < S; ++s) {
    P.startVec(s);
    for (int a = 0; a < A; ++a) {
      const double p = policy(s, a);
      const int x = mdp.Pair(s, a);
      for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) {
        const size_t j = static_cast<size_t>(t->next_state);
        if (!seen[j]) {
          seen[j] = 1;
          touched.push_back(t->next_state);
        }
        row[j] += p * t->probability;
      }
    }
    std::sort(touched.begin(), touched.end());
    for (int j : touched) {
      P.insertBack(s, j) = row[static_cast<size_t>(j)];
      row[static_cast<size_t>(j)] = 0.0;
      seen[static_cast<size_t>(j)] = 0;
    }
    touched.clear();
  }
  P.finalize();
  return P;
}

Eigen::MatrixXd ExpectNext(const Mdp& mdp, const Eigen::MatrixXd& state_values) {
  Eigen::MatrixXd out(mdp.num_pairs(), state_values.cols());
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    out.row(x).setZero();
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t)
      out.row(x) += t->probability * state_values.row(t->next_state);
  }
  return out;
}

Eigen::VectorXd ExpectNext(const Mdp& mdp, const Eigen::VectorXd& state_values) {
  Eigen::VectorXd out(mdp.num_pairs());
  for (int x = 0; x < mdp.num_pairs(); ++x) {
    double v = 0.0;
    for (const Transition* t = mdp.begin(x); t != mdp.end(x); ++t) v += t->probability * state_values[t->next_state];
    out[x] = v;
  }
  return out;
}

namespace {

// Throws unless unichain; returns the closed class's period.
int ClassPeriod(const Mdp& mdp) {
  const int S = mdp.num_states(), A = mdp.num_actions();
  std::vector<std::vector<int>> succ(static_cast<size_t>(S));
  for (int s = 0; s < S; ++s)
    for (int a = 0; a < A; ++a)
      for (const Transition* t = mdp.begin(mdp.Pair(s, a)); t != mdp.end(mdp.Pair(s, a)); ++t)
        succ[static_cast<size_t>(s)].push_back(t->next_state);
  const ClassStructure classes = CommunicatingClasses(succ);
  const std::vector<int>& comp = classes.component;
  const int num_closed = classes.num_closed();
  Require(num_closed == 1, "MDP '" + mdp.name() + "' is not unichain: its transition graph has " +
                               std::to_string(num_closed) +
                               " closed communicating classes, so the average-reward solution is not unique");
  const int cls = static_cast<int>(std::find(classes.closed.begin(), classes.closed.end(), 1) - classes.closed.begin());
  // Period of the closed class: gcd over its edges of level(u) + 1 - level(v).
  int start = 0;
  while (comp[static_cast<size_t>(start)] != cls) ++start;
  std::vector<int> level(static_cast<size_t>(S), -1), queue{start};
  level[static_cast<size_t>(start)] = 0;
  int period = 0;
  for (size_t q = 0; q < queue.size(); ++q) {
    const int u = queue[q];
    for (int v : succ[static_cast<size_t>(u)]) {
      if (level[static_cast<size_t>(v)] < 0) {
        level[static_cast<size_t>(v)] = level[static_cast<size_t>(u)] + 1;
        queue.push_back(v);
      } else {
        period = std::gcd(period, std::abs(level[static_cast<size_t>(u)] + 1 - level[static_cast<size_t>(v)]));
      }
    }
  }
  return period == 0 ? 1 : period;
}

}  // namespace

int CheckUnichain(const Mdp& mdp) {
  if (!mdp.unichain_error_.empty()) throw Error(mdp.unichain_error_);
  return mdp.period_;
}

int ClassStructure::num_closed() const { return static_cast<int>(std::count(closed.begin(), closed.end(), 1)); }

ClassStructure CommunicatingClasses(const std::vector<std::vector<int>>& succ) {
  const int S = static_cast<int>(succ.size());
  // Tarjan's strongly connected components, iteratively.
  std::vector<int> index(static_cast<size_t>(S), -1), low(static_cast<size_t>(S), 0), comp(static_cast<size_t>(S), -1),
      stack;
  std::vector<char> on_stack(static_cast<size_t>(S), 0);
  int next_index = 0, num_comp = 0;
  for (int root = 0; root < S; ++root) {
    if (index[static_cast<size_t>(root)] >= 0) continue;
    std::vector<std::pair<int, size_t>> frames{{root, 0}};
    index[static_cast<size_t>(root)] = low[static_cast<size_t>(root)] = next_index++;
    stack.push_back(root);
    on_stack[static_cast<size_t>(root)] = 1;
    while (!frames.empty()) {
      auto& [v, i] = frames.back();
      if (i < succ[static_cast<size_t>(v)].size()) {
        const int w = succ[static_cast<size_t>(v)][i++];
        if (index[static_cast<size_t>(w)] < 0) {
          index[static_cast<size_t>(w)] = low[static_cast<size_t>(w)] = next_index++;
          stack.push_back(w);
          on_stack[static_cast<size_t>(w)] = 1;
          frames.push_back({w, 0});
        } else if (on_stack[static_cast<size_t>(w)]) {
          low[static_cast<size_t>(v)] = std::min(low[static_cast<size_t>(v)], index[static_cast<size_t>(w)]);
        }
      } else {
        if (low[static_cast<size_t>(v)] == index[static_cast<size_t>(v)]) {
          int w;
          do {
            w = stack.back();
            stack.pop_back();
            on_stack[static_cast<size_t>(w)] = 0;
            comp[static_cast<size_t>(w)] = num_comp;
          } while (w != v);
          ++num_comp;
        }
        const int finished = v;
        frames.pop_back();
        if (!frames.empty())
          low[static_cast<size_t>(frames.back().first)] =
              std::min(low[static_cast<size_t>(frames.back().first)], low[static_cast<size_t>(finished)]);
      }
    }
  }
  ClassStructure out{comp, std::vector<char>(static_cast<size_t>(num_comp), 1)};
  for (int s = 0; s < S; ++s)
    for (int t : succ[static_cast<size_t>(s)])
      if (comp[static_cast<size_t>(t)] != comp[static_cast<size_t>(s)])
        out.closed[static_cast<size_t>(comp[static_cast<size_t>(s)])] = 0;
  return out;
}

}  // namespace taskgeo::mdp
