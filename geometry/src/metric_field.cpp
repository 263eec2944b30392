#include "taskgeo/geometry/metric_field.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/progress.h"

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
  return GridAxes{std::vector<std::vector<double>>(static_cast<size_t>(L), axis)};
}

bool MetricFieldOptions::IsValid(std::string* why) const {
  if (!maxent.IsValid(why) || !friction.IsValid(why)) return false;
  if (threads < 0 || chunk_size < 0) {
    if (why) *why = "threads and chunk_size must be >= 0";
    return false;
  }
  return true;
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
  s << points << " points in " << wall_seconds << " s on " << threads << " threads ("
    << (wall_seconds > 0 ? points / wall_seconds : 0) << " points/s); per point: solve "
    << 1e6 * solve_seconds / std::max<int64_t>(1, points) << " us, friction "
    << 1e6 * friction_seconds / std::max<int64_t>(1, points) << " us; " << chunks << " chunks (" << chunks_resumed
    << " resumed); max residual " << max_residual << ", max accuracy " << max_accuracy << ", mean iterations "
    << mean_iterations;
  return s.str();
}

namespace {

int64_t ChunkSize(const GridAxes& grid, const MetricFieldOptions& o) {
  return o.chunk_size > 0 ? o.chunk_size : static_cast<int64_t>(grid.axes.back().size());
}

int RecordLength(int L) { return 1 + L + L * L + 3; }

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
  return f;
}

std::string ChunkPath(const std::string& dir, int64_t chunk) {
  char name[64];
  std::snprintf(name, sizeof name, "/chunk-%08lld.npy", static_cast<long long>(chunk));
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
  }
  return a;
}

void RestoreRecords(const NpyArray& a, MetricField& f, int64_t begin, int64_t end, const std::string& path) {
  const int L = f.grid.dimension(), R = RecordLength(L);
  Require(a.shape.size() == 2 && a.shape[0] == end - begin && a.shape[1] == R,
          "checkpoint '" + path + "' does not match this grid");
  const double* d = a.data.data();
  for (int64_t i = begin; i < end; ++i) {
    f.gain[i] = *d++;
    for (int k = 0; k < L; ++k) f.feature_mean(i, k) = *d++;
    for (int k = 0; k < L * L; ++k) f.zeta(i, k) = *d++;
    f.accuracy[i] = *d++;
    f.condition[i] = *d++;
    f.residual[i] = *d++;
  }
}

nlohmann::json Manifest(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& o) {
  return {{"format", "taskgeo.metric-field-checkpoint/1"},
          {"mdp", mdp.name()},
          {"num_states", mdp.num_states()},
          {"num_actions", mdp.num_actions()},
          {"alpha", o.maxent.alpha},
          {"tolerance", o.maxent.tolerance},
          {"method", ToString(o.friction.method)},
          {"horizon", o.friction.horizon},
          {"axes", grid.axes},
          {"chunk_size", ChunkSize(grid, o)}};
}

}  // namespace

int64_t NumChunks(const GridAxes& grid, const MetricFieldOptions& options) {
  const int64_t c = ChunkSize(grid, options);
  return (grid.num_points() + c - 1) / c;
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
    const auto t0 = Clock::now();
    mdp::MaxEntSolution sol;
    try {
      sol = mdp::SolveMaxEnt(mdp, lambda, maxent);
    } catch (const Error& e) {
      std::ostringstream s;
      s.precision(17);
      s << "metric field at lambda = (";
      for (int k = 0; k < L; ++k) s << (k ? ", " : "") << lambda[k];
      s << "): " << e.what();
      throw Error(s.str());
    }
    const auto t1 = Clock::now();
    const FrictionTensor z = ComputeFriction(mdp, sol, o.friction);
    const auto t2 = Clock::now();
    solve_s += std::chrono::duration<double>(t1 - t0).count();
    friction_s += std::chrono::duration<double>(t2 - t1).count();
    iterations += sol.iterations;
    // Warm start the next point of the chunk, extrapolating linearly along
    // it: the first Newton residual drops from O(step) to O(step^2).
    maxent.initial_bias = i > begin ? Eigen::VectorXd(2.0 * sol.bias - previous_bias) : sol.bias;
    previous_bias = sol.bias;
    f.gain[i] = sol.gain;
    f.feature_mean.row(i) = sol.feature_mean.transpose();
    for (int a = 0; a < L; ++a)
      for (int b = 0; b < L; ++b) f.zeta(i, a * L + b) = z.zeta(a, b);
    f.accuracy[i] = z.accuracy;
    f.condition[i] = z.condition;
    f.residual[i] = sol.residual;
  }
  if (summary) {
    summary->solve_seconds += solve_s;
    summary->friction_seconds += friction_s;
    summary->mean_iterations += iterations;  // normalised by the caller
  }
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
  const auto start = std::chrono::steady_clock::now();
  MetricField field = EmptyField(grid, o);
  const int64_t chunks = NumChunks(grid, o), size = ChunkSize(grid, o);
  std::vector<char> done(static_cast<size_t>(chunks), 0);
  MetricFieldSummary total;
  if (!o.checkpoint_dir.empty()) {
    MakeDirectories(o.checkpoint_dir);
    const std::string manifest_path = o.checkpoint_dir + "/manifest.json";
    const nlohmann::json manifest = Manifest(mdp, grid, o);
    if (FileExists(manifest_path)) {
      Require(nlohmann::json::parse(ReadFile(manifest_path)) == manifest,
              "checkpoint directory '" + o.checkpoint_dir + "' holds chunks of a different job; use another directory");
      for (int64_t c = 0; c < chunks; ++c) {
        const std::string path = ChunkPath(o.checkpoint_dir, c);
        if (!FileExists(path)) continue;
        RestoreRecords(ReadNpy(path), field, c * size, std::min(grid.num_points(), (c + 1) * size), path);
        done[static_cast<size_t>(c)] = 1;
        ++total.chunks_resumed;
      }
    } else {
      WriteFileAtomically(manifest_path, manifest.dump(1) + "\n");
    }
  }
  const int threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<int64_t> next{0};
  std::mutex mutex;
  std::exception_ptr failure;
  ProgressBar progress("metric field", chunks, o.progress);
  progress.Advance(total.chunks_resumed);
  auto worker = [&]() {
    MetricFieldSummary local;
    while (true) {
      const int64_t c = next++;
      if (c >= chunks) break;
      if (done[static_cast<size_t>(c)]) continue;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure) break;
      }
      try {
        ComputeChunk(mdp, o, c, field, &local);
        if (!o.checkpoint_dir.empty())
          WriteNpy(ChunkPath(o.checkpoint_dir, c),
                   ChunkRecords(field, c * size, std::min(grid.num_points(), (c + 1) * size)));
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
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  progress.Finish();
  const int64_t computed = grid.num_points() - std::min(grid.num_points(), total.chunks_resumed * size);
  total.points = grid.num_points();
  total.chunks = chunks;
  total.threads = threads;
  total.mean_iterations = computed > 0 ? total.mean_iterations / double(computed) : 0;
  total.max_residual = field.residual.maxCoeff();
  total.max_accuracy = field.accuracy.maxCoeff();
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

void SaveMetricField(const std::string& path, const MetricField& f) {
  const std::string stem = Stem(path);
  const int L = f.grid.dimension();
  std::vector<int64_t> shape = f.grid.shape();
  auto with = [&](std::vector<int64_t> tail) {
    std::vector<int64_t> s = shape;
    s.insert(s.end(), tail.begin(), tail.end());
    return s;
  };
  auto rows = [](const Eigen::MatrixXd& m) {
    std::vector<double> d;
    d.reserve(static_cast<size_t>(m.size()));
    for (int64_t i = 0; i < m.rows(); ++i)
      for (int64_t j = 0; j < m.cols(); ++j) d.push_back(m(i, j));
    return d;
  };
  for (int k = 0; k < L; ++k)
    WriteNpy(stem + ".axis" + std::to_string(k) + ".npy",
             {{static_cast<int64_t>(f.grid.axes[static_cast<size_t>(k)].size())}, f.grid.axes[static_cast<size_t>(k)]});
  WriteNpy(stem + ".gain.npy", {shape, rows(f.gain)});
  WriteNpy(stem + ".grad.npy", {with({L}), rows(f.feature_mean)});
  WriteNpy(stem + ".accuracy.npy", {shape, rows(f.accuracy)});
  std::ostringstream csv;
  csv.precision(17);
  for (int k = 0; k < L; ++k) csv << "lambda_" << k + 1 << ",";
  csv << "gain";
  for (int k = 0; k < L; ++k) csv << ",grad_" << k + 1;
  for (int a = 0; a < L; ++a)
    for (int b = 0; b < L; ++b) csv << ",zeta_" << a + 1 << b + 1;
  csv << ",accuracy,condition,residual\n";
  for (int64_t i = 0; i < f.num_points(); ++i) {
    const Eigen::VectorXd p = f.grid.Point(i);
    for (int k = 0; k < L; ++k) csv << p[k] << ",";
    csv << f.gain[i];
    for (int k = 0; k < L; ++k) csv << "," << f.feature_mean(i, k);
    for (int k = 0; k < L * L; ++k) csv << "," << f.zeta(i, k);
    csv << "," << f.accuracy[i] << "," << f.condition[i] << "," << f.residual[i] << "\n";
  }
  WriteFileAtomically(stem + ".csv", csv.str());
  const nlohmann::json meta = {{"format", "taskgeo.metric-field/1"}, {"alpha", f.alpha},
                               {"method", ToString(f.method)},   {"shape", shape},
                               {"dimension", L}};
  WriteFileAtomically(stem + ".json", meta.dump(1) + "\n");
  // The main array last: its presence means the whole set is complete.
  WriteNpy(path, {with({L, L}), rows(f.zeta)});
}

MetricField LoadMetricField(const std::string& path) {
  const std::string stem = Stem(path);
  const NpyArray zeta = ReadNpy(path);
  Require(zeta.shape.size() >= 3, path + ": expected a metric field of shape (n_1, ..., n_L, L, L)");
  const int L = static_cast<int>(zeta.shape.back());
  Require(static_cast<int>(zeta.shape.size()) == L + 2 && zeta.shape[static_cast<size_t>(L)] == L,
          path + ": shape does not match (n_1, ..., n_L, L, L)");
  MetricField f;
  for (int k = 0; k < L; ++k) {
    const NpyArray axis = ReadNpy(stem + ".axis" + std::to_string(k) + ".npy");
    Require(axis.shape.size() == 1 && axis.shape[0] == zeta.shape[static_cast<size_t>(k)],
            path + ": axis " + std::to_string(k) + " does not match the field");
    f.grid.axes.push_back(axis.data);
  }
  const int64_t n = f.grid.num_points();
  f.zeta = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(zeta.data.data(), n, L * L);
  Require(f.zeta.allFinite(), path + ": the field holds non-finite numbers");
  const nlohmann::json meta = nlohmann::json::parse(ReadFile(stem + ".json"));
  f.alpha = meta.at("alpha").get<double>();
  f.method = FrictionMethodFromString(meta.at("method").get<std::string>());
  const NpyArray gain = ReadNpy(stem + ".gain.npy"), grad = ReadNpy(stem + ".grad.npy"),
                 accuracy = ReadNpy(stem + ".accuracy.npy");
  Require(int64_t(gain.data.size()) == n && int64_t(grad.data.size()) == n * L && int64_t(accuracy.data.size()) == n,
          path + ": companion arrays do not match the field");
  f.gain = Eigen::Map<const Eigen::VectorXd>(gain.data.data(), n);
  f.feature_mean = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(grad.data.data(), n, L);
  f.accuracy = Eigen::Map<const Eigen::VectorXd>(accuracy.data.data(), n);
  f.condition = f.residual = Eigen::VectorXd::Zero(n);
  return f;
}

}  // namespace taskgeo::geometry
