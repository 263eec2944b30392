#pragma once
// The metric field: the friction tensor sampled over a rectilinear grid of
// reward parameters lambda (any dimension L).
//
// The grid's points, in C order (last axis fastest), are cut into chunks of
// consecutive points. A chunk is the unit of work: computed independently
// (warm starts run along it, from each point to the next), written to its
// own file (with a CRC-32 of its job, index and bytes in its name) when a
// checkpoint directory is given, and skipped when that file exists already
// and passes its checksum, so an interrupted run resumes where it stopped. The same
// chunks are what a distributed run hands out: with options.shard = I/N a
// process reads back and computes only the chunks c with c mod N = I, and
// the processes' chunk files (or, under MPI, their chunk data: ChunkData)
// together make the field a single process would compute, bit for bit.
#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "taskgeo/core/shard.h"
#include "taskgeo/core/spellings.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/mdp/maxent.h"
#include "taskgeo/mdp/mdp.h"

namespace taskgeo::geometry {

struct GridAxes {
  std::vector<std::vector<double>> axes;  // one strictly increasing axis per feature

  int dimension() const { return static_cast<int>(axes.size()); }
  int64_t num_points() const;
  std::vector<int64_t> shape() const;
  Eigen::VectorXd Point(int64_t flat_index) const;
  // n equally spaced points from lo to hi inclusive on each of L axes.
  static GridAxes Uniform(int L, double lo, double hi, int n);
};

struct MetricFieldOptions {
  mdp::MaxEntOptions maxent;   // alpha, tolerance, method
  FrictionOptions friction;    // exact, truncated or sampled
  int threads = 0;             // 0: all hardware threads; at most kMaxThreads,
                               // and never more than there are chunks
  int64_t chunk_size = 0;      // points per chunk; 0: the length of the last axis
  std::string checkpoint_dir;  // empty: no chunk files, nothing to resume
  Shard shard;                 // 0/1: every chunk; I/N: chunks c with c mod N = I
                               // (the others stay zero and count as missing)
  bool progress = true;        // a progress bar when stderr is a terminal

  bool IsValid(std::string* why) const;
};

// The MDP a field was computed for, as F.json records it: a consumer with an
// MDP of its own compares it (RequireFieldOfMdp). An empty content_crc32
// means unknown (a field set written before taskgeo recorded it).
struct FieldMdp {
  std::string name;
  int num_states = 0, num_actions = 0, num_features = 0;
  std::string content_crc32;  // mdp::ContentChecksum: P, phi and r0
  std::string parameters;     // how it was made (the CLI's "--env gridworld --size 5 --slip 0.3"); may be empty
  std::string ToString() const;
};
FieldMdp DescribeMdp(const mdp::Mdp& mdp, const std::string& parameters = "");

// What became of one grid point. A point is retried by the next, more
// robust way before it is given up (ComputeChunk): the warm-started solve
// as configured, the cold start, then the dense cancellation-free state
// reduction (where its S^2 memory fits), then policy iteration in extended
// precision (MPFR, mdp::MaxEntPrecision::kExtended, under precision auto
// only; a solve as configured that escalated to it by itself counts as
// that rung too), then the Perron iteration (precision auto, deterministic
// MDPs, where it was not the configured method: it finds the MaxEnt solution as the tilted
// matrix's leading eigenvector, with no Poisson solve, and converges on a
// metastable ridge where policy iteration's evaluations need more digits
// than MPFR's 320). The code is what F.status.npy stores (docs/formats.md).
enum class PointStatus : int {
  kFailed = 0,                   // every way failed: the point's numbers are NaN, its reason in failures
  kConverged = 1,                // the solve as configured
  kConvergedColdStart = 2,       // the retry without the neighbour's warm start
  kConvergedStateReduction = 3,  // the retry with the dense state reduction
  kConvergedExtended = 4,        // extended precision
  kConvergedPerron = 5,          // the Perron iteration
};
constexpr int kNumPointStatuses = 6;
// Spellings: "failed", "converged", "converged-cold-start",
// "converged-state-reduction", "converged-extended", "converged-perron".
const SpellingTable<PointStatus>& Spellings(PointStatus);

// Everything the field holds per point, in flat C order.
struct MetricField {
  GridAxes grid;
  double alpha = 0;
  FrictionMethod method = FrictionMethod::kExact;
  FieldMdp mdp;
  Eigen::VectorXd gain;          // theta*(lambda)
  Eigen::MatrixXd feature_mean;  // N x L: E[phi] = grad theta*
  Eigen::MatrixXd zeta;          // N x L*L, row-major per point: zeta_ij at i*L + j
  Eigen::VectorXd accuracy;      // FrictionTensor::accuracy per point
  Eigen::VectorXd condition;     // FrictionTensor::condition per point
  Eigen::VectorXd residual;      // Bellman residual per point
  // Per point; failed points hold NaN numbers. Empty (a field assembled by
  // hand): every point converged.
  std::vector<PointStatus> status;
  std::vector<std::string> reason;  // per point: why each way failed (empty unless failed)

  int64_t num_points() const { return gain.size(); }
  bool Failed(int64_t flat_index) const {
    return !status.empty() && status[static_cast<size_t>(flat_index)] == PointStatus::kFailed;
  }
  int64_t NumFailed() const;
  // The L x L friction and metric at a flat index.
  Eigen::MatrixXd Zeta(int64_t flat_index) const;
  Eigen::MatrixXd Metric(int64_t flat_index) const;
};

struct MetricFieldSummary {
  int64_t points = 0;
  int64_t chunks = 0;
  int64_t chunks_resumed = 0;   // read back from the checkpoint directory
  int64_t chunks_computed = 0;  // computed by this call
  int64_t chunks_missing = 0;   // other shards' (neither resumed nor computed)
  int64_t points_computed = 0;
  int threads = 0;  // summed over the ranks
  int ranks = 1;    // MPI ranks that shared the job
  double wall_seconds = 0;
  double solve_seconds = 0;     // summed over threads
  double friction_seconds = 0;  // summed over threads
  double max_residual = 0;
  double max_accuracy = 0;
  double mean_iterations = 0;  // MaxEnt iterations per computed point
  // Points of each PointStatus (indexed by its code), over the whole field.
  std::array<int64_t, kNumPointStatuses> status_counts{};
  std::string BriefReport() const;
};

int64_t NumChunks(const GridAxes& grid, const MetricFieldOptions& options);
// Sets summary's status_counts, max_residual and max_accuracy (over the
// points not failed) from the field.
void CountStatuses(const MetricField& field, MetricFieldSummary& summary);
// The flat indices [first, second) of a chunk's points.
std::pair<int64_t, int64_t> ChunkRange(const GridAxes& grid, const MetricFieldOptions& options, int64_t chunk);

// A chunk's numbers as its checkpoint file holds them, one record of
// 1 + L + L^2 + 4 doubles per point (gain, E[phi], zeta, accuracy,
// condition, residual, status code): what a distributed run sends its root.
// A failed point's reason does not travel: the root records it as failed
// on another rank (whose stderr names it).
std::vector<double> ChunkData(const MetricField& field, const MetricFieldOptions& options, int64_t chunk);
// Puts ChunkData's numbers back; throws Error naming `what` unless their
// size fits the chunk and all are finite.
void RestoreChunkData(std::vector<double> data, const MetricFieldOptions& options, int64_t chunk, MetricField& field,
                      const std::string& what);

// The peak memory of SampleMetricField followed by SaveMetricField, in
// bytes: the field once (8 (1 + L + L^2 + 4) bytes per point, and a status
// and a reason string), plus per
// thread twice the MaxEnt chain's factorisation and a chunk's records, plus
// the 1 MiB pieces the files are streamed in.
double MetricFieldBytes(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& options, int threads);

// The memory estimate SampleMetricField makes before allocating (the
// grid's points, MetricFieldBytes against the machine's memory); throws
// Error naming the grid's shape. Returns the threads it would start. For a
// caller that allocates the whole field itself (Python's blocks).
int RequireMetricFieldFits(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& options);

// Computes one chunk's points into `field` (which must be sized for the
// grid); the building block of SampleMetricField and of distributed runs.
// A point whose every way fails is marked kFailed (NaN numbers, its reason
// in field.reason), never thrown: the rest of the chunk goes on.
void ComputeChunk(const mdp::Mdp& mdp, const MetricFieldOptions& options, int64_t chunk, MetricField& field,
                  MetricFieldSummary* summary = nullptr);

// Samples the whole grid on options.threads threads, resuming chunks found
// in options.checkpoint_dir. A point whose solve fails every way is marked
// failed (summary->status_counts counts each status); a chunk holding a
// failed point is not written to the checkpoint, so a resumed run retries
// it. Throws taskgeo::Error before computing, when the memory
// the grid needs exceeds the machine's; and on resume, naming what differs,
// when the checkpoint's manifest records another job (other MDP content,
// MaxEnt or friction options, grid or chunking), or naming the file when a
// chunk fails its checksum.
MetricField SampleMetricField(const mdp::Mdp& mdp, const GridAxes& grid, const MetricFieldOptions& options = {},
                              MetricFieldSummary* summary = nullptr);

// Files (docs/formats.md) for path "F.npy":
//   F.npy            zeta, shape (n_1, ..., n_L, L, L)
//   F.axis<k>.npy    the k-th axis, shape (n_k,)
//   F.gain.npy       theta*, shape (n_1, ..., n_L)
//   F.grad.npy       E[phi], shape (n_1, ..., n_L, L)
//   F.accuracy.npy   per-point accuracy, shape (n_1, ..., n_L)
//   F.status.npy     per-point PointStatus code, shape (n_1, ..., n_L)
//   F.csv            one row per point: lambda_k, gain, grad_k, zeta_ij, accuracy, condition, residual, status
//   F.json           alpha, method, shape, the MDP (FieldMdp), the failed points with their
//                    reasons, and the CRC-32 of every other file
// All are written under temporary names first and renamed with F.npy last
// (an old F.npy is removed before the others are renamed), so an F.npy
// always sits beside the files of its own run. Each file is streamed from
// the field in 1 MiB pieces: saving needs no second copy of the grid.
void SaveMetricField(const std::string& npy_path, const MetricField& field);
// Verifies every file (F.csv included) against F.json's checksums and the
// metric's positive semi-definiteness (within the stored accuracy) at every
// point not marked failed; throws Error naming the file or the point
// otherwise. A set written before F.status.npy existed reads as every point
// converged.
MetricField LoadMetricField(const std::string& npy_path);
// Throws Error "<what> was computed for <field.mdp>, not for <mdp>" unless
// the field records this MDP's content (or records none: "<what> records no
// MDP ... recompute it"). `parameters` describes mdp in the message.
void RequireFieldOfMdp(const MetricField& field, const mdp::Mdp& mdp, const std::string& what,
                       const std::string& parameters = "");
// Throws Error, naming `what`, the number of failed points, the first one's
// lambda and its reason, unless every point of the field converged: for the
// consumers that need every node (smoothing, the regret-optimal schedule).
void RequireNoFailedPoints(const MetricField& field, const std::string& what);
// The files SaveMetricField writes for npy_path, F.npy last (throws unless
// the path ends in .npy): for checking an output before computing.
std::vector<std::string> MetricFieldFiles(const std::string& npy_path, int dimension);

}  // namespace taskgeo::geometry
