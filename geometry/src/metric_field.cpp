#include "taskgeo/geometry/metric_field.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>
#include <thread>

#include "taskgeo/core/checksum.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/json.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/progress.h"
#include "taskgeo/core/resources.h"

namespace taskgeo::geometry {

int64_t GridAxes::num_points() const {
  int64_t n = axes.empty() ? 0 : 1;
  for (const auto& a : axes) n *= static_cast<int64_t>(a.size());
  return n;
}

std::vector<int64_t> GridAxes::shape() const {
  std::vector<int64_t> s;
  for (const auto& a : axes) s.push_back(static_cast<int64_t>(a.size()));
  return s;
}

Eigen::VectorXd GridAxes::Point(int64_t flat) const {
  Eigen::VectorXd p(dimension());
  for (int k = dimension() - 1; k >= 0; --k) {
    const int64_t n = static_cast<int64_t>(axes[static_cast<size_t>(k)].size());
    p[k] = axes[static_cast<size_t>(k)][static_cast<size_t>(flat % n)];
    flat /= n;
  }
  return p;
}

GridAxes GridAxes::Uniform(int L, double lo, double hi, int n) {
  Require(L >= 1, "grid: dimension must be >= 1");
  Require(n >= 2, "grid: resolution must be >= 2, got " + std::to_string(n));
  Require(std::isfinite(lo) && std::isfinite(hi) && lo < hi, "grid: range must satisfy lo < hi");
  std::vector<double> axis(static_cast<size_t>(n));
  // i * h + lo would put rounding noise on nodes like 0; interpolate instead.
  for (int i = 0; i < n; ++i) axis[static_cast<size_t>(i)] = (lo * (n - 1 - i) + hi * i) / (n - 1);
  for (const double x : axis)
    Require(std::isfinite(x), "grid: the nodes of " + FormatNumber(lo) + ":" + FormatNumber(hi) + " at resolution " +
                                  std::to_string(n) + " overflow a double; use a smaller range");
  return GridAxes{std::vector<std::vector<double>>(static_cast<size_t>(L), axis)};
}

std::string FieldMdp::ToString() const {
  if (content_crc32.empty()) return "an unrecorded MDP";
  std::string text = name + " (" + std::to_string(num_states) + " states x " + std::to_string(num_actions) +
                     " actions, " + std::to_string(num_features) + " features, content CRC-32 " + content_crc32;
  return text + (parameters.empty() ? "" : "; " + parameters) + ")";
}

FieldMdp DescribeMdp(const mdp::Mdp& m, const std::string& parameters) {
  return {m.name(), m.num_states(), m.num_actions(), m.num_features(), mdp::ContentChecksum(m), parameters};
}

void RequireFieldOfMdp(const MetricField& field, const mdp::Mdp& m, const std::string& what,
                       const std::string& parameters) {
  Require(!field.mdp.content_crc32.empty(),
          what + " records no MDP (written by an older taskgeo): recompute it with metric-field");
  const FieldMdp now = DescribeMdp(m, parameters);
  Require(field.mdp.content_crc32 == now.content_crc32,
          what + " was computed for " + field.mdp.ToString() + ", not for " + now.ToString());
}

bool MetricFieldOptions::IsValid(std::string* why) const {
  if (!maxent.IsValid(why) || !friction.IsValid(why)) return false;
  if (threads < 0 || threads > kMaxThreads) {
    if (why) *why = "threads must lie in 0.." + std::to_string(kMaxThreads) + ", got " + std::to_string(threads);
    return false;
  }
  if (chunk_size < 0) {
    if (why) *why = "chunk_size must be >= 0, got " + std::to_string(chunk_size);
    return false;
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    if (why) *why = "shard must satisfy 0 <= index < count, got " + shard.ToString();
    return false;
  }
  return true;
}

const SpellingTable<PointStatus>& Spellings(PointStatus) {
  static const SpellingTable<PointStatus> table{"point status",
                                                {{PointStatus::kFailed, "failed"},
                                                 {PointStatus::kConverged, "converged"},
                                                 {PointStatus::kConvergedColdStart, "converged-cold-start"},
                                                 {PointStatus::kConvergedStateReduction, "converged-state-reduction"},
                                                 {PointStatus::kConvergedExtended, "converged-extended"},
                                                 {PointStatus::kConvergedPerron, "converged-perron"}}};
  return table;
}

int64_t MetricField::NumFailed() const { return std::count(status.begin(), status.end(), PointStatus::kFailed); }

void RequireNoFailedPoints(const MetricField& field, const std::string& what) {
  const int64_t failed = field.NumFailed();
  if (failed == 0) return;
  int64_t first = 0;
  while (!field.Failed(first)) ++first;
  throw Error(what + ": the field has " + std::to_string(failed) + " failed point" + (failed > 1 ? "s" : "") +
              " (the first at lambda = (" + FormatVector(field.grid.Point(first)) + "): " +
              (field.reason.empty() ? std::string("no reason recorded") : field.reason[static_cast<size_t>(first)]) +
              "); it needs every node: recompute the field, or use a grid that avoids them");
}

Eigen::MatrixXd MetricField::Zeta(int64_t i) const {
  const int L = grid.dimension();
  Eigen::MatrixXd z(L, L);
  for (int a = 0; a < L; ++a)
    for (int b = 0; b < L; ++b) z(a, b) = zeta(i, a * L + b);
  return z;
}

Eigen::MatrixXd MetricField::Metric(int64_t i) const {
  const Eigen::MatrixXd z = Zeta(i);
  return 0.5 * (z + z.transpose());
}

std::string MetricFieldSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(4);
  s << points << " points in " << wall_seconds << " s on ";
  if (ranks > 1) s << ranks << " ranks, ";
  s << threads << " threads (" << (wall_seconds > 0 ? points / wall_seconds : 0) << " points/s); per point: solve "
    << 1e6 * solve_seconds / std::max<int64_t>(1, points) << " us, friction "
    << 1e6 * friction_seconds / std::max<int64_t>(1, points) << " us; " << chunks << " chunks (" << chunks_resumed
    << " resumed";
  if (chunks_missing > 0) s << ", " << chunks_computed << " computed, " << chunks_missing << " other shards'";
  s << "); max residual " << max_residual << ", max accuracy " << max_accuracy << ", mean iterations "
    << mean_iterations << "; points:";
  for (int k = 0; k < kNumPointStatuses; ++k)
    s << (k ? ", " : " ") << status_counts[static_cast<size_t>(k)] << " " << ToString(static_cast<PointStatus>(k));
  return s.str();
}

namespace {

int64_t ChunkSize(const GridAxes& grid, const MetricFieldOptions& o) {
  return o.chunk_size > 0 ? o.chunk_size : static_cast<int64_t>(grid.axes.back().size());
}

int RecordLength(int L) { return 1 + L + L * L + 4; }

// Doubles per piece of a streamed file (1 MiB).
constexpr size_t kPieceDoubles = 1 << 17;

MetricField EmptyField(const GridAxes& grid, const MetricFieldOptions& o) {
  const int L = grid.dimension();
  const int64_t n = grid.num_points();
  MetricField f;
  f.grid = grid;
  f.alpha = o.maxent.alpha;
  f.method = o.friction.method;
  f.gain = Eigen::VectorXd::Zero(n);
  f.feature_mean = Eigen::MatrixXd::Zero(n, L);
  f.zeta = Eigen::MatrixXd::Zero(n, L * L);
  f.accuracy = f.condition = f.residual = Eigen::VectorXd::Zero(n);
  f.status.assign(static_cast<size_t>(n), PointStatus::kConverged);
  f.reason.assign(static_cast<size_t>(n), std::string());
  return f;
}

// The retry a status stands for, as a failure's reason names it.
std::string WayName(PointStatus way) {
  switch (way) {
    case PointStatus::kConverged:
      return "as configured";
    case PointStatus::kConvergedColdStart:
      return "cold start";
    case PointStatus::kConvergedStateReduction:
      return "dense state reduction";
    case PointStatus::kConvergedPerron:
      return "Perron iteration";
    default:
      return "extended precision";
  }
}

// A failed point: NaN numbers, so that no reader can take them for values.
void MarkFailed(MetricField& f, int64_t i, const std::string& reason) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.gain[i] = f.accuracy[i] = f.condition[i] = f.residual[i] = nan;
  f.feature_mean.row(i).setConstant(nan);
  f.zeta.row(i).setConstant(nan);
  f.status[static_cast<size_t>(i)] = PointStatus::kFailed;
  f.reason[static_cast<size_t>(i)] = reason;
}

// A chunk's file: "chunk-<index, 8 digits>-<CRC-32, 8 hex digits>.npy".
// The CRC runs over the job (the manifest), the chunk's index and the
// file's bytes, so a damaged chunk, one copied over another and one of
// another job all fail it. One file, one rename: a chunk and its checksum
// appear together.
constexpr size_t kChunkNameLength = 6 + 8 + 1 + 8 + 4;

uint32_t ChunkCrc(const std::string& job, int64_t chunk, const std::string& bytes) {
  return Crc32(bytes, Crc32(job + "\n" + std::to_string(chunk) + "\n"));
}

std::string ChunkPath(const std::string& dir, int64_t chunk, uint32_t crc) {
  char name[64];
  std::snprintf(name, sizeof name, "/chunk-%08lld-%s.npy", static_cast<long long>(chunk), Crc32Hex(crc).c_str());
  return dir + name;
}

// Serialises a chunk's records (one row per point) for its checkpoint file.
NpyArray ChunkRecords(const MetricField& f, int64_t begin, int64_t end) {
  const int L = f.grid.dimension(), R = RecordLength(L);
  NpyArray a{{end - begin, R}, {}};
  for (int64_t i = begin; i < end; ++i) {
    a.data.push_back(f.gain[i]);
    for (int k = 0; k < L; ++k) a.data.push_back(f.feature_mean(i, k));
    for (int k = 0; k < L * L; ++k) a.data.push_back(f.zeta(i, k));
    a.data.push_back(f.accuracy[i]);
    a.data.push_back(f.condition[i]);
    a.data.push_back(f.residual[i]);
    a.data.push_back(static_cast<double>(f.status[static_cast<size_t>(i)]));
  }
  return a;
}

void RestoreRecords(const NpyArray& a, MetricField& f, int64_t begin, int64_t end, const std::string& path) {
  const int L = f.grid.dimension(), R = RecordLength(L);
  Require(a.shape.size() == 2 && a.shape[0] == end - begin && a.shape[1] == R,
          "checkpoint chunk '" + path + "' does not match this grid");
  const double* d = a.data.data();
  for (int64_t i = begin; i < end; ++i, d += R) {
    const double code = d[R - 1];
    Require(code == std::floor(code) && code >= 0 && code < kNumPointStatuses,
            "checkpoint chunk '" + path + "' holds an unknown point status");
    const PointStatus status = static_cast<PointStatus>(static_cast<int>(code));
    if (status == PointStatus::kFailed) {
      MarkFailed(f, i, "failed on another rank (its stderr names the reason)");
      continue;
    }
    for (int k = 0; k + 1 < R; ++k)
      Require(std::isfinite(d[k]), "checkpoint chunk '" + path + "' holds a non-finite number");
    f.gain[i] = d[0];
    for (int k = 0; k < L; ++k) f.feature_mean(i, k) = d[1 + k];
    for (int k = 0; k < L * L; ++k) f.zeta(i, k) = d[1 + L + k];
    f.accuracy[i] = d[1 + L + L * L];
    f.condition[i] = d[2 + L + L * L];
    f.residual[i] = d[3 + L + L * L];
    f.status[static_cast<size_t>(i)] = status;
  }
}

// Everything that changes a chunk's bytes: the MDP's content, the MaxEnt
// and friction options the chosen method reads, the grid and the chunking.
// (The thread count does not: each chunk is computed alone.)
nlohmann::json Manifest(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& o) {
  const mdp::MaxEntOptions& m = o.maxent;
  const FrictionOptions& f = o.friction;
  nlohmann::json friction = {{"method", ToString(f.method)}};
  if (f.method == FrictionMethod::kTruncated) {
    friction["horizon"] = f.horizon;
    friction["power_iteration_stationary"] = f.power_iteration_stationary;
    if (f.power_iteration_stationary) {
      friction["power_tolerance"] = f.power_tolerance;
      friction["power_max_iterations"] = f.power_max_iterations;
    }
  }
  if (f.method == FrictionMethod::kSampled) {
    friction["trajectory_length"] = f.trajectory_length;
    friction["replicas"] = f.replicas;
    friction["seed"] = f.seed;
    friction["lag_window"] = ToString(f.lags.window);
    friction["sokal_c"] = f.lags.sokal_c;
  }
  return {
      {"format", "taskgeo.metric-field-checkpoint/3"},
      {"mdp",
       {{"name", mdp.name()},
        {"num_states", mdp.num_states()},
        {"num_actions", mdp.num_actions()},
        {"num_features", mdp.num_features()},
        {"content_crc32", mdp::ContentChecksum(mdp)}}},
      {"maxent",
       {{"alpha", m.alpha},
        {"tolerance", m.tolerance},
        {"method", mdp::ToString(m.method)},
        {"max_iterations", m.max_iterations},
        {"extended_precision", m.chain.extended_precision},
        {"precision", mdp::ToString(m.precision)},
        {"chain",
         {{"solver", mdp::ToString(m.chain.solver)},
          {"dense_state_limit", m.chain.dense_state_limit},
          {"dense_fallback_limit", m.chain.dense_fallback_limit},
          {"sparse_tolerance", m.chain.sparse_tolerance},
          {"max_refinement_steps", m.chain.max_refinement_steps}}},
        {"initial_bias", std::vector<double>(m.initial_bias.data(), m.initial_bias.data() + m.initial_bias.size())}}},
      {"friction", friction},
      {"axes", grid.axes},
      {"chunk_size", ChunkSize(grid, o)}};
}

// "maxent/alpha: 0.2 in the checkpoint, 0.3 now; ..." for the first few
// entries that differ.
std::string Differences(const nlohmann::json& recorded, const nlohmann::json& now) {
  const nlohmann::json a = recorded.flatten(), b = now.flatten();
  std::vector<std::string> d;
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key))
      d.push_back(key + ": absent in the checkpoint, " + value.dump() + " now");
    else if (a[key] != value)
      d.push_back(key + ": " + a[key].dump() + " in the checkpoint, " + value.dump() + " now" +
                  (key == "/mdp/content_crc32" ? " (the MDP's P, phi or r0 differ)" : ""));
  }
  for (const auto& [key, value] : a.items())
    if (!b.contains(key)) d.push_back(key + ": " + value.dump() + " in the checkpoint, absent now");
  std::string text;
  for (size_t i = 0; i < d.size() && i < 3; ++i) text += (i ? "; " : "") + d[i];
  if (d.size() > 3) text += "; and " + std::to_string(d.size() - 3) + " more";
  return text;
}

// Reads the chunks of `shard` present in dir, verifying each one's
// checksum; returns the indices restored. Throws naming the file on any
// damage.
std::vector<char> ResumeChunks(const std::string& dir, const std::string& job, const GridAxes& grid, int64_t size,
                               int64_t chunks, const Shard& shard, MetricField& field) {
  std::vector<char> done(static_cast<size_t>(chunks), 0);
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("chunk-", 0) != 0 || name.size() < 4 || name.compare(name.size() - 4, 4, ".npy") != 0) continue;
    const std::string path = entry.path().string();
    const bool well_formed = name.size() == kChunkNameLength && name[14] == '-' &&
                             name.find_first_not_of("0123456789", 6) == 14 &&
                             name.find_first_not_of("0123456789abcdef", 15) == 23;
    Require(well_formed, "checkpoint chunk '" + path +
                             "' is not named chunk-<index>-<crc32>.npy (written by another "
                             "taskgeo version, or renamed); delete it and rerun to recompute it");
    const int64_t c = std::stoll(name.substr(6, 8));
    Require(c < chunks, "checkpoint chunk '" + path + "' names chunk " + std::to_string(c) + ", but this job has " +
                            std::to_string(chunks) + " chunks");
    if (!shard.Owns(c)) continue;  // another shard's: it reads that file itself
    Require(!done[static_cast<size_t>(c)], "checkpoint directory '" + dir + "' holds two files for chunk " +
                                               std::to_string(c) + "; delete them and rerun to recompute it");
    const std::string bytes = ReadFile(path);
    Require(Crc32Hex(ChunkCrc(job, c, bytes)) == name.substr(15, 8),
            "checkpoint chunk '" + path +
                "' fails its checksum (damaged, or copied from another chunk or job); "
                "delete it and rerun to recompute it");
    RestoreRecords(DecodeNpy(bytes, path), field, c * size, std::min(grid.num_points(), (c + 1) * size), path);
    done[static_cast<size_t>(c)] = 1;
  }
  return done;
}

}  // namespace

void CountStatuses(const MetricField& field, MetricFieldSummary& summary) {
  summary.status_counts.fill(0);
  summary.max_residual = summary.max_accuracy = 0;
  for (int64_t i = 0; i < field.num_points(); ++i) {
    ++summary.status_counts[static_cast<size_t>(field.status.empty() ? PointStatus::kConverged
                                                                     : field.status[static_cast<size_t>(i)])];
    if (field.Failed(i)) continue;
    summary.max_residual = std::max(summary.max_residual, field.residual[i]);
    summary.max_accuracy = std::max(summary.max_accuracy, field.accuracy[i]);
  }
}

int64_t NumChunks(const GridAxes& grid, const MetricFieldOptions& options) {
  const int64_t c = ChunkSize(grid, options), n = grid.num_points();
  return c >= n ? 1 : (n + c - 1) / c;  // (n + c - 1) would overflow for a huge c
}

double MetricFieldBytes(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& options, int threads) {
  double points = 1;
  for (const auto& axis : grid.axes) points *= double(axis.size());
  const double record = RecordLength(grid.dimension()) * 8.0;
  // A chunk's records are held twice while written: as numbers and as .npy bytes.
  const double chunk = std::min<double>(points, double(ChunkSize(grid, options))) * record * 2.0;
  // Per point also its status and its (usually empty) reason.
  return points * (record + sizeof(PointStatus) + sizeof(std::string)) +
         threads * (2.0 * mdp::ChainFactorBytes(mdp, options.maxent.chain) + chunk) + 3.0 * 8.0 * kPieceDoubles;
}

std::pair<int64_t, int64_t> ChunkRange(const GridAxes& grid, const MetricFieldOptions& options, int64_t chunk) {
  const int64_t size = ChunkSize(grid, options);
  return {chunk * size, std::min(grid.num_points(), (chunk + 1) * size)};
}

std::vector<double> ChunkData(const MetricField& field, const MetricFieldOptions& options, int64_t chunk) {
  const auto [begin, end] = ChunkRange(field.grid, options, chunk);
  return ChunkRecords(field, begin, end).data;
}

void RestoreChunkData(std::vector<double> data, const MetricFieldOptions& options, int64_t chunk, MetricField& field,
                      const std::string& what) {
  const auto [begin, end] = ChunkRange(field.grid, options, chunk);
  const int64_t R = RecordLength(field.grid.dimension());
  Require(int64_t(data.size()) == (end - begin) * R, what + " does not match chunk " + std::to_string(chunk));
  RestoreRecords(NpyArray{{end - begin, R}, std::move(data)}, field, begin, end, what);
}

void ComputeChunk(const mdp::Mdp& mdp, const MetricFieldOptions& o, int64_t chunk, MetricField& f,
                  MetricFieldSummary* summary) {
  const int L = f.grid.dimension();
  const int64_t size = ChunkSize(f.grid, o);
  const int64_t begin = chunk * size, end = std::min(f.grid.num_points(), begin + size);
  Require(begin < end, "metric field: chunk " + std::to_string(chunk) + " is out of range");
  mdp::MaxEntOptions maxent = o.maxent;
  Eigen::VectorXd previous_bias;
  double solve_s = 0, friction_s = 0, iterations = 0;
  using Clock = std::chrono::steady_clock;
  for (int64_t i = begin; i < end; ++i) {
    const Eigen::VectorXd lambda = f.grid.Point(i);
    mdp::MaxEntSolution sol;
    FrictionTensor z;
    // The ways to the point, each more robust than the one before; each
    // failure's message is kept for the point's reason.
    std::string reasons;
    PointStatus status = PointStatus::kFailed;
    for (const PointStatus way :
         {PointStatus::kConverged, PointStatus::kConvergedColdStart, PointStatus::kConvergedStateReduction,
          PointStatus::kConvergedExtended, PointStatus::kConvergedPerron}) {
      mdp::MaxEntOptions attempt = maxent;
      if (way != PointStatus::kConverged) attempt.initial_bias.resize(0);
      // Each rung is skipped where the configured solve was that one already.
      if (way == PointStatus::kConvergedStateReduction) {
        if (o.maxent.chain.solver == mdp::ChainSolver::kStateReduction) continue;
        attempt.chain.solver = mdp::ChainSolver::kStateReduction;
        attempt.precision = mdp::MaxEntPrecision::kDouble;
      }
      if (way == PointStatus::kConvergedExtended) {
        // Precision double asks for no extended arithmetic at all.
        if (o.maxent.precision != mdp::MaxEntPrecision::kAuto || o.maxent.method != mdp::MaxEntMethod::kPolicyIteration)
          continue;
        attempt.precision = mdp::MaxEntPrecision::kExtended;
      }
      if (way == PointStatus::kConvergedPerron) {
        // Like extended precision, a rescue of precision auto's.
        if (o.maxent.precision != mdp::MaxEntPrecision::kAuto || o.maxent.method == mdp::MaxEntMethod::kPerron ||
            !mdp.IsDeterministic())
          continue;
        attempt.method = mdp::MaxEntMethod::kPerron;
        attempt.precision = mdp::MaxEntPrecision::kDouble;
      }
      // The warm start is the configured solve itself when there is none.
      if (way == PointStatus::kConvergedColdStart && maxent.initial_bias.size() == 0) continue;
      const auto t0 = Clock::now();
      try {
        if (way == PointStatus::kConvergedStateReduction)
          RequireMemory(mdp::ChainFactorBytes(mdp, attempt.chain), "the dense state reduction");
        sol = mdp::SolveMaxEnt(mdp, lambda, attempt);
        const auto t1 = Clock::now();
        z = ComputeFriction(mdp, sol, o.friction);
        solve_s += std::chrono::duration<double>(t1 - t0).count();
        friction_s += std::chrono::duration<double>(Clock::now() - t1).count();
        status = sol.chain->solver() == mdp::ChainSolver::kExtended ? PointStatus::kConvergedExtended : way;
        break;
      } catch (const std::exception& e) {
        solve_s += std::chrono::duration<double>(Clock::now() - t0).count();
        reasons += (reasons.empty() ? "" : "; ") + WayName(way) + ": " + e.what();
      }
    }
    if (status == PointStatus::kFailed) {
      MarkFailed(f, i, reasons);
      // The next point starts cold: there is no neighbour to start from.
      maxent.initial_bias.resize(0);
      previous_bias.resize(0);
      continue;
    }
    iterations += sol.iterations;
    // Warm start the next point of the chunk, extrapolating linearly along
    // it: the first Newton residual drops from O(step) to O(step^2).
    maxent.initial_bias = previous_bias.size() ? Eigen::VectorXd(2.0 * sol.bias - previous_bias) : sol.bias;
    previous_bias = sol.bias;
    f.gain[i] = sol.gain;
    f.feature_mean.row(i) = sol.feature_mean.transpose();
    for (int a = 0; a < L; ++a)
      for (int b = 0; b < L; ++b) f.zeta(i, a * L + b) = z.zeta(a, b);
    f.accuracy[i] = z.accuracy;
    f.condition[i] = z.condition;
    f.residual[i] = sol.residual;
    f.status[static_cast<size_t>(i)] = status;
    f.reason[static_cast<size_t>(i)].clear();
  }
  if (summary) {
    summary->solve_seconds += solve_s;
    summary->friction_seconds += friction_s;
    summary->mean_iterations += iterations;  // normalised by the caller
  }
}

int RequireMetricFieldFits(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& o) {
  // Sizes before any allocation: the grid's point count in floating point
  // (a product of axis lengths can overflow int64), then the memory of the
  // field, its chunk records and the saved files, and each thread's chain.
  std::string shape_text;
  double points = 1;
  for (const auto& axis : grid.axes) {
    shape_text += (shape_text.empty() ? "" : " x ") + std::to_string(axis.size());
    points *= double(axis.size());
  }
  Require(points < 1e15, "metric field: a " + shape_text + " grid has " + FormatNumber(points) + " points, too many");
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int64_t chunks = NumChunks(grid, o);
  const Shard& shard = o.shard;
  const int64_t owned = chunks / shard.count + (shard.index < chunks % shard.count ? 1 : 0);
  const int threads =
      static_cast<int>(std::min<int64_t>(o.threads > 0 ? o.threads : hardware, std::max<int64_t>(1, owned)));
  RequireMemory(MetricFieldBytes(mdp, grid, o, threads), "metric field on a " + shape_text + " grid (" +
                                                             FormatNumber(points) + " points, " +
                                                             std::to_string(threads) + " threads)");
  return threads;
}

MetricField SampleMetricField(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& o,
                              MetricFieldSummary* summary) {
  RequireValid(o, "metric field options");
  Require(grid.dimension() == mdp.num_features(), "metric field: the grid has " + std::to_string(grid.dimension()) +
                                                      " axes but the MDP has " + std::to_string(mdp.num_features()) +
                                                      " features");
  for (const auto& axis : grid.axes) {
    Require(!axis.empty(), "metric field: an axis is empty");
    for (size_t i = 0; i < axis.size(); ++i)
      Require(std::isfinite(axis[i]) && (i == 0 || axis[i] > axis[i - 1]),
              "metric field: axes must be finite and strictly increasing");
  }
  const int threads = RequireMetricFieldFits(mdp, grid, o);
  const int64_t chunks = NumChunks(grid, o), size = ChunkSize(grid, o);
  const Shard& shard = o.shard;
  const int64_t owned = chunks / shard.count + (shard.index < chunks % shard.count ? 1 : 0);
  const auto start = std::chrono::steady_clock::now();
  MetricField field = EmptyField(grid, o);
  field.mdp = DescribeMdp(mdp);
  std::vector<char> done(static_cast<size_t>(chunks), 0);
  MetricFieldSummary total;
  const nlohmann::json manifest = Manifest(mdp, grid, o);
  const std::string job = manifest.dump();
  if (!o.checkpoint_dir.empty()) {
    MakeDirectories(o.checkpoint_dir);
    const std::string manifest_path = o.checkpoint_dir + "/manifest.json";
    // Shards starting together: one writes the manifest before its first
    // chunk, so a chunk seen with no manifest before the scan has one after it.
    bool chunk_files = false;
    if (!FileExists(manifest_path))
      for (const auto& entry : std::filesystem::directory_iterator(o.checkpoint_dir))
        chunk_files = chunk_files || entry.path().filename().string().rfind("chunk-", 0) == 0;
    if (FileExists(manifest_path)) {
      nlohmann::json recorded;
      try {
        recorded = ParseStrictJson(ReadFile(manifest_path), "checkpoint manifest '" + manifest_path + "'");
      } catch (const Error& e) {
        throw Error(std::string(e.what()) + ": damaged; use another directory");
      }
      Require(recorded == manifest, "checkpoint directory '" + o.checkpoint_dir +
                                        "' holds chunks of a different job (" + Differences(recorded, manifest) +
                                        "); use another directory");
      done = ResumeChunks(o.checkpoint_dir, job, grid, size, chunks, shard, field);
      total.chunks_resumed = std::count(done.begin(), done.end(), 1);
    } else {
      // Chunks without a manifest cannot be told from another job's.
      Require(!chunk_files, "checkpoint directory '" + o.checkpoint_dir +
                                "' holds chunk files but no manifest.json; use another directory");
      WriteFileAtomically(manifest_path, manifest.dump(1) + "\n");
    }
  }
  std::atomic<int64_t> next{0};
  std::mutex mutex;
  std::exception_ptr failure;
  ProgressBar progress("metric field", owned, o.progress);
  progress.Advance(total.chunks_resumed);
  auto worker = [&]() {
    MetricFieldSummary local;
    while (true) {
      const int64_t c = next++;
      if (c >= chunks) break;
      if (done[static_cast<size_t>(c)] || !shard.Owns(c)) continue;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure) break;
      }
      try {
        ComputeChunk(mdp, o, c, field, &local);
        const auto [first, last] = ChunkRange(grid, o, c);
        const bool complete = std::none_of(field.status.begin() + first, field.status.begin() + last,
                                           [](PointStatus s) { return s == PointStatus::kFailed; });
        // A chunk with a failed point stays out of the checkpoint: a resumed run retries it.
        if (!o.checkpoint_dir.empty() && complete) {
          const std::string bytes =
              EncodeNpy(ChunkRecords(field, c * size, std::min(grid.num_points(), (c + 1) * size)));
          WriteFileAtomically(ChunkPath(o.checkpoint_dir, c, ChunkCrc(job, c, bytes)), bytes);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        break;
      }
      progress.Advance();
    }
    std::lock_guard<std::mutex> lock(mutex);
    total.solve_seconds += local.solve_seconds;
    total.friction_seconds += local.friction_seconds;
    total.mean_iterations += local.mean_iterations;
  };
  std::vector<std::thread> pool;
  try {
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  } catch (const std::system_error& e) {
    // The process's thread limit: stop the workers started, then report.
    next = chunks;
    for (auto& t : pool) t.join();
    throw Error("metric field: cannot start thread " + std::to_string(pool.size() + 1) + " of " +
                std::to_string(threads) + " (" + e.what() + "); use fewer threads");
  }
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  progress.Finish();
  int64_t computed = 0;
  for (int64_t c = 0; c < chunks; ++c)
    if (shard.Owns(c) && !done[static_cast<size_t>(c)]) computed += ChunkRange(grid, o, c).second - c * size;
  total.points = grid.num_points();
  total.chunks = chunks;
  total.chunks_computed = owned - total.chunks_resumed;
  total.chunks_missing = chunks - owned;
  total.points_computed = computed;
  total.threads = threads;
  total.mean_iterations = computed > 0 ? total.mean_iterations / double(computed) : 0;
  CountStatuses(field, total);
  total.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = total;
  return field;
}

namespace {
std::string Stem(const std::string& npy_path) {
  Require(npy_path.size() > 4 && npy_path.compare(npy_path.size() - 4, 4, ".npy") == 0,
          "metric field path must end in .npy, got '" + npy_path + "'");
  return npy_path.substr(0, npy_path.size() - 4);
}
}  // namespace

std::vector<std::string> MetricFieldFiles(const std::string& path, int dimension) {
  const std::string stem = Stem(path);
  std::vector<std::string> files;
  for (int k = 0; k < dimension; ++k) files.push_back(stem + ".axis" + std::to_string(k) + ".npy");
  for (const char* tail : {".gain.npy", ".grad.npy", ".accuracy.npy", ".status.npy", ".csv", ".json"})
    files.push_back(stem + tail);
  files.push_back(path);
  return files;
}

namespace {

// A member's key in F.json: its name after the stem ("npy", "gain.npy"),
// so that a set renamed as a whole (F.* to G.*) still verifies.
std::string MemberKey(const std::string& stem, const std::string& path) { return path.substr(stem.size() + 1); }

// F.json without its own "checksum" entry, as the checksum covers it.
uint32_t MetaCrc(nlohmann::json meta) {
  meta.erase("checksum");
  return Crc32(meta.dump());
}

}  // namespace

namespace {

// An .npy file of m's rows in order (C order for a point-major matrix),
// written a piece at a time instead of copied whole.
template <typename Matrix>
FileProducer MatrixNpy(std::vector<int64_t> shape, const Matrix& m) {
  return [shape, &m](const std::function<void(std::string_view)>& write) {
    write(NpyHeader(shape));
    std::vector<double> piece;
    piece.reserve(kPieceDoubles + static_cast<size_t>(m.cols()));
    auto flush = [&]() {
      write(std::string_view(reinterpret_cast<const char*>(piece.data()), piece.size() * sizeof(double)));
      piece.clear();
    };
    for (int64_t i = 0; i < m.rows(); ++i) {
      for (int64_t j = 0; j < m.cols(); ++j) piece.push_back(m(i, j));
      if (piece.size() >= kPieceDoubles) flush();
    }
    flush();
  };
}

// The CSV, one line per point, a block of points at a time.
FileProducer FieldCsv(const MetricField& f) {
  return [&f](const std::function<void(std::string_view)>& write) {
    const int L = f.grid.dimension();
    std::ostringstream csv;
    csv.precision(17);
    for (int k = 0; k < L; ++k) csv << "lambda_" << k + 1 << ",";
    csv << "gain";
    for (int k = 0; k < L; ++k) csv << ",grad_" << k + 1;
    for (int a = 0; a < L; ++a)
      for (int b = 0; b < L; ++b) csv << ",zeta_" << a + 1 << b + 1;
    csv << ",accuracy,condition,residual,status\n";
    for (int64_t i = 0; i < f.num_points(); ++i) {
      const Eigen::VectorXd p = f.grid.Point(i);
      for (int k = 0; k < L; ++k) csv << p[k] << ",";
      csv << f.gain[i];
      for (int k = 0; k < L; ++k) csv << "," << f.feature_mean(i, k);
      for (int k = 0; k < L * L; ++k) csv << "," << f.zeta(i, k);
      csv << "," << f.accuracy[i] << "," << f.condition[i] << "," << f.residual[i] << ","
          << ToString(f.status.empty() ? PointStatus::kConverged : f.status[static_cast<size_t>(i)]) << "\n";
      if (csv.tellp() >= std::streamoff(8 * kPieceDoubles)) {
        write(csv.str());
        csv.str("");
      }
    }
    write(csv.str());
  };
}

// F.json's "failures": every failed point's flat index, lambda and reason.
nlohmann::json Failures(const MetricField& f) {
  nlohmann::json list = nlohmann::json::array();
  for (int64_t i = 0; i < f.num_points(); ++i)
    if (f.Failed(i)) {
      const Eigen::VectorXd p = f.grid.Point(i);
      list.push_back({{"index", i},
                      {"lambda", std::vector<double>(p.data(), p.data() + p.size())},
                      {"reason", f.reason.empty() ? std::string() : f.reason[static_cast<size_t>(i)]}});
    }
  return list;
}

// The producer, also accumulating the CRC-32 of what it writes into *crc.
FileProducer Checksummed(FileProducer produce, uint32_t* crc) {
  return [produce, crc](const std::function<void(std::string_view)>& write) {
    *crc = 0;
    produce([&](std::string_view piece) {
      *crc = Crc32(piece, *crc);
      write(piece);
    });
  };
}

}  // namespace

void SaveMetricField(const std::string& path, const MetricField& f) {
  const int L = f.grid.dimension();
  const std::vector<std::string> names = MetricFieldFiles(path, L);
  std::vector<int64_t> shape = f.grid.shape();
  auto with = [&](std::vector<int64_t> tail) {
    std::vector<int64_t> s = shape;
    s.insert(s.end(), tail.begin(), tail.end());
    return s;
  };
  // Streamed from the field, never copied whole: the largest, F.npy and
  // F.csv, would otherwise double the memory a 4-D grid needs.
  // In the order of MetricFieldFiles: axes, gain, grad, accuracy, status, csv, json, F.npy.
  std::vector<FileProducer> members;
  for (int k = 0; k < L; ++k) {
    const std::vector<double>& axis = f.grid.axes[static_cast<size_t>(k)];
    members.push_back([bytes = EncodeNpy({{static_cast<int64_t>(axis.size())}, axis})](
                          const std::function<void(std::string_view)>& write) { write(bytes); });
  }
  members.push_back(MatrixNpy(shape, f.gain));
  members.push_back(MatrixNpy(with({L}), f.feature_mean));
  members.push_back(MatrixNpy(shape, f.accuracy));
  Eigen::VectorXd codes(f.num_points());
  for (int64_t i = 0; i < f.num_points(); ++i)
    codes[i] = static_cast<double>(f.status.empty() ? PointStatus::kConverged : f.status[static_cast<size_t>(i)]);
  members.push_back(MatrixNpy(shape, codes));
  members.push_back(FieldCsv(f));
  const FileProducer zeta = MatrixNpy(with({L, L}), f.zeta);
  std::vector<uint32_t> crcs(members.size() + 1, 0);
  std::vector<StreamedFile> files;
  for (size_t i = 0; i < members.size(); ++i) files.push_back({names[i], Checksummed(members[i], &crcs[i])});
  // F.json names every file's CRC-32 (and its own), so a reader can tell a
  // set written together from a mix of two runs or a damaged file. F.npy's
  // comes from a pass over the field before it is written.
  const std::string stem = Stem(path);
  files.push_back({names[static_cast<size_t>(L) + 5], [&](const std::function<void(std::string_view)>& write) {
                     Checksummed(zeta, &crcs.back())([](std::string_view) {});
                     nlohmann::json files_crc = nlohmann::json::object();
                     for (size_t i = 0; i < members.size(); ++i)
                       files_crc[MemberKey(stem, names[i])] = Crc32Hex(crcs[i]);
                     files_crc[MemberKey(stem, path)] = Crc32Hex(crcs.back());
                     nlohmann::json meta = {{"format", "taskgeo.metric-field/2"},
                                            {"alpha", f.alpha},
                                            {"method", ToString(f.method)},
                                            {"shape", shape},
                                            {"dimension", L},
                                            {"failures", Failures(f)},
                                            {"files", files_crc}};
                     if (!f.mdp.content_crc32.empty())
                       meta["mdp"] = {{"name", f.mdp.name},
                                      {"num_states", f.mdp.num_states},
                                      {"num_actions", f.mdp.num_actions},
                                      {"num_features", f.mdp.num_features},
                                      {"content_crc32", f.mdp.content_crc32},
                                      {"parameters", f.mdp.parameters}};
                     meta["checksum"] = Crc32Hex(MetaCrc(meta));
                     write(meta.dump(1) + "\n");
                   }});
  // The main array last: its presence means the whole set is complete.
  files.push_back({path, zeta});
  WriteFileSetAtomically(files);
}

MetricField LoadMetricField(const std::string& path) {
  const std::string stem = Stem(path);
  const std::string meta_path = stem + ".json";
  nlohmann::json meta = ParseStrictJson(ReadFile(meta_path), "metric field '" + path + "': " + meta_path);
  Require(
      meta.is_object() && meta.value("format", "") == "taskgeo.metric-field/2" && meta.contains("files") &&
          meta["files"].is_object() && meta.contains("checksum"),
      "metric field '" + path + "': " + meta_path +
          " is not a taskgeo.metric-field/2 description (damaged, or written by another version: rerun metric-field)");
  Require(meta["checksum"] == Crc32Hex(MetaCrc(meta)),
          "metric field '" + path + "': " + meta_path + " fails its checksum (damaged or edited)");
  // Reads a member of the set, checking it against the CRC-32 F.json records.
  auto verified = [&](const std::string& file) {
    const std::string bytes = ReadFile(file);
    const std::string name = MemberKey(stem, file);
    Require(meta["files"].contains(name) && meta["files"][name] == Crc32Hex(Crc32(bytes)),
            "metric field '" + path + "': " + file + " does not match the checksum " + meta_path +
                " records (damaged, or left from another run)");
    return bytes;
  };
  auto member = [&](const std::string& file) { return DecodeNpy(verified(file), file); };
  const NpyArray zeta = member(path);
  Require(zeta.shape.size() >= 3, path + ": expected a metric field of shape (n_1, ..., n_L, L, L)");
  const int L = static_cast<int>(zeta.shape.back());
  Require(static_cast<int>(zeta.shape.size()) == L + 2 && zeta.shape[static_cast<size_t>(L)] == L,
          path + ": shape does not match (n_1, ..., n_L, L, L)");
  MetricField f;
  for (int k = 0; k < L; ++k) {
    const NpyArray axis = member(stem + ".axis" + std::to_string(k) + ".npy");
    Require(axis.shape.size() == 1 && axis.shape[0] == zeta.shape[static_cast<size_t>(k)],
            path + ": axis " + std::to_string(k) + " does not match the field");
    f.grid.axes.push_back(axis.data);
  }
  const int64_t n = f.grid.num_points();
  f.zeta = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(zeta.data.data(), n, L * L);
  // F.status.npy: absent in a set written before point statuses, where every point converged.
  f.status.assign(static_cast<size_t>(n), PointStatus::kConverged);
  f.reason.assign(static_cast<size_t>(n), std::string());
  if (meta["files"].contains("status.npy")) {
    const NpyArray codes = member(stem + ".status.npy");
    Require(int64_t(codes.data.size()) == n, path + ": " + stem + ".status.npy does not match the field");
    for (int64_t i = 0; i < n; ++i) {
      const double c = codes.data[static_cast<size_t>(i)];
      Require(c == std::floor(c) && c >= 0 && c < kNumPointStatuses,
              path + ": " + stem + ".status.npy holds an unknown status " + FormatNumber(c));
      f.status[static_cast<size_t>(i)] = static_cast<PointStatus>(static_cast<int>(c));
    }
    if (meta.contains("failures") && meta["failures"].is_array())
      for (const auto& entry : meta["failures"])
        if (entry.is_object() && entry.contains("index") && entry["index"].is_number_integer() &&
            entry.contains("reason") && entry["reason"].is_string()) {
          const int64_t i = entry["index"].get<int64_t>();
          if (i >= 0 && i < n) f.reason[static_cast<size_t>(i)] = entry["reason"].get<std::string>();
        }
    for (int64_t i = 0; i < n; ++i)
      if (f.Failed(i) && f.reason[static_cast<size_t>(i)].empty())
        f.reason[static_cast<size_t>(i)] = "no reason recorded";
  }
  for (int64_t i = 0; i < n; ++i)
    Require(f.Failed(i) || f.zeta.row(i).allFinite(), path + ": the field holds non-finite numbers at lambda = (" +
                                                          FormatVector(f.grid.Point(i)) +
                                                          "), a point not marked failed");
  try {
    f.alpha = meta.at("alpha").get<double>();
    f.method = FromString<FrictionMethod>(meta.at("method").get<std::string>());
    if (meta.contains("mdp")) {
      const nlohmann::json& m = meta["mdp"];
      f.mdp = {m.at("name").get<std::string>(),          m.at("num_states").get<int>(),
               m.at("num_actions").get<int>(),           m.at("num_features").get<int>(),
               m.at("content_crc32").get<std::string>(), m.at("parameters").get<std::string>()};
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error("metric field '" + path + "': " + meta_path + " lacks alpha, method or its MDP (" + e.what() + ")");
  }
  // F.csv repeats the arrays as text; it is verified like the others (a reader may use it alone).
  verified(stem + ".csv");
  const NpyArray gain = member(stem + ".gain.npy"), grad = member(stem + ".grad.npy"),
                 accuracy = member(stem + ".accuracy.npy");
  Require(int64_t(gain.data.size()) == n && int64_t(grad.data.size()) == n * L && int64_t(accuracy.data.size()) == n,
          path + ": companion arrays do not match the field");
  f.gain = Eigen::Map<const Eigen::VectorXd>(gain.data.data(), n);
  f.feature_mean = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(grad.data.data(), n, L);
  f.accuracy = Eigen::Map<const Eigen::VectorXd>(accuracy.data.data(), n);
  for (int64_t i = 0; i < n; ++i)
    Require(f.Failed(i) || (std::isfinite(f.gain[i]) && f.feature_mean.row(i).allFinite() &&
                            std::isfinite(f.accuracy[i]) && f.accuracy[i] >= 0),
            path + ": a companion array holds non-finite or negative-accuracy entries");
  f.condition = f.residual = Eigen::VectorXd::Zero(n);
  // The metric (zeta + zeta^T) / 2 is positive semi-definite (an integrated
  // autocovariance). Accept rounding: at each point
  //   lambda_min(g) >= -(1e-10 + 8 accuracy) max |lambda(g)|.
  for (int64_t i = 0; i < n; ++i) {
    if (f.Failed(i)) continue;
    const Eigen::VectorXd eig =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(f.Metric(i), Eigen::EigenvaluesOnly).eigenvalues();
    const double scale = eig.cwiseAbs().maxCoeff(), allowed = (1e-10 + 8 * f.accuracy[i]) * scale;
    if (eig.minCoeff() < -allowed) {
      throw Error(path + ": the metric is not positive semi-definite at lambda = (" + FormatVector(f.grid.Point(i)) +
                  "): eigenvalue " + FormatNumber(eig.minCoeff()) + " against " + FormatNumber(scale));
    }
  }
  return f;
}

}  // namespace taskgeo::geometry
