#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#ifdef TASKGEO_HAVE_MPI
#include <mpi.h>
#endif

#include "command.h"
#include "env_options.h"
#include "friction_options.h"
#include "json_output.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"
#include "taskgeo/core/shard.h"
#include "taskgeo/geometry/metric_field.h"

namespace taskgeo::apps {
namespace {

// The processes of one metric-field job. Under an MPI launcher (mpirun, or
// srun with PMIx or PMI-2) and with TASKGEO_WITH_MPI, every rank computes
// the chunks of its shard (rank/size) and sends them to rank 0, which
// writes the field; a failing rank aborts them all. Otherwise one process.
class Ranks {
 public:
  Ranks() {
#ifdef TASKGEO_HAVE_MPI
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) {
      MPI_Init(nullptr, nullptr);
      mpi_ = true;
      MPI_Comm_rank(MPI_COMM_WORLD, &shard_.index);
      MPI_Comm_size(MPI_COMM_WORLD, &shard_.count);
      MPI_Comm local;
      MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, shard_.index, MPI_INFO_NULL, &local);
      MPI_Comm_size(local, &local_size_);
      MPI_Comm_free(&local);
    }
#endif
  }
  ~Ranks() {
#ifdef TASKGEO_HAVE_MPI
    if (mpi_) MPI_Finalize();
#endif
  }
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  const Shard& shard() const { return shard_; }
  bool root() const { return shard_.index == 0; }
  // Ranks on this machine, which share its cores.
  int local_size() const { return local_size_; }

  // Ends every rank after an error on this one (the others may wait for it).
  [[noreturn]] void Abort(const std::string& message) const {
    std::fprintf(stderr, "taskgeo: %s%s\n",
                 shard_.IsWhole() ? "" : ("rank " + std::to_string(shard_.index) + ": ").c_str(), message.c_str());
#ifdef TASKGEO_HAVE_MPI
    if (mpi_) MPI_Abort(MPI_COMM_WORLD, 1);
#endif
    std::exit(1);
  }

  // Brings every chunk to rank 0: rank r sends its chunks in increasing
  // order, rank 0 receives them in increasing order from their owners (MPI
  // keeps the order of messages between two ranks). Adds the ranks'
  // counts and times into rank 0's summary.
  void Gather(const geometry::MetricFieldOptions& o, int64_t chunks, geometry::MetricField& field,
              geometry::MetricFieldSummary& summary) const {
    if (shard_.IsWhole()) return;
#ifdef TASKGEO_HAVE_MPI
    for (int64_t c = 0; c < chunks; ++c) {
      const int owner = static_cast<int>(c % shard_.count);
      if (owner == 0 && root()) continue;
      if (root()) {
        std::vector<double> data = geometry::ChunkData(field, o, c);  // the chunk's size; received over
        MPI_Recv(data.data(), static_cast<int>(data.size()), MPI_DOUBLE, owner, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        geometry::RestoreChunkData(std::move(data), o, c, field,
                                   "chunk " + std::to_string(c) + " from rank " + std::to_string(owner));
      } else if (owner == shard_.index) {
        std::vector<double> data = geometry::ChunkData(field, o, c);
        MPI_Send(data.data(), static_cast<int>(data.size()), MPI_DOUBLE, 0, 0, MPI_COMM_WORLD);
      }
    }
    double local[6] = {double(summary.chunks_resumed), double(summary.chunks_computed),
                       double(summary.threads),        summary.solve_seconds,
                       summary.friction_seconds,       summary.mean_iterations * double(summary.points_computed)},
           total[6];
    const double points = double(summary.points_computed);
    double all_points = 0;
    MPI_Reduce(local, total, 6, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    MPI_Reduce(&points, &all_points, 1, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    if (!root()) return;
    summary.chunks_resumed = int64_t(total[0]);
    summary.chunks_computed = int64_t(total[1]);
    summary.chunks_missing = 0;
    summary.threads = int(total[2]);
    summary.ranks = shard_.count;
    summary.solve_seconds = total[3];
    summary.friction_seconds = total[4];
    summary.points_computed = int64_t(all_points);
    summary.mean_iterations = all_points > 0 ? total[5] / all_points : 0;
    geometry::CountStatuses(field, summary);
#else
    (void)o, (void)chunks, (void)field, (void)summary;
#endif
  }

 private:
  Shard shard_;
  bool mpi_ = false;
  int local_size_ = 1;
};

// Each failed point on stderr (the first few), then, under --strict, a
// non-zero exit: the field is written either way, its failed points marked.
void ReportFailures(const geometry::MetricField& field, bool strict) {
  const int64_t failed = field.NumFailed();
  if (failed == 0) return;
  int64_t shown = 0;
  for (int64_t i = 0; i < field.num_points() && shown < 5; ++i)
    if (field.Failed(i)) {
      std::fprintf(stderr, "taskgeo: warning: no metric at lambda = (%s): %s\n",
                   FormatVector(field.grid.Point(i)).c_str(), field.reason[static_cast<size_t>(i)].c_str());
      ++shown;
    }
  std::fprintf(stderr, "taskgeo: warning: %lld of %lld points failed (marked in the field's status)%s\n",
               static_cast<long long>(failed), static_cast<long long>(field.num_points()),
               strict ? "" : "; --strict makes that an error");
  if (strict) throw Error("metric-field --strict: " + std::to_string(failed) + " points failed");
}

Registration metric_field_command(
    {"metric-field", "Sample the friction tensor over a lambda grid", [](CLI::App& app) -> std::function<void()> {
       auto env = std::make_shared<EnvOptions>();
       auto fr = std::make_shared<FrictionCliOptions>();
       auto range = std::make_shared<std::string>("-1:1");
       auto resolution = std::make_shared<int>(101);
       auto out = std::make_shared<std::string>("field.npy");
       auto threads = std::make_shared<int>(0);
       auto chunk = std::make_shared<int64_t>(0);
       auto resume_dir = std::make_shared<std::string>();
       auto shard_text = std::make_shared<std::string>();
       auto json = std::make_shared<bool>(false);
       auto strict = std::make_shared<bool>(false);
       env->Add(app);
       fr->Add(app);
       app.add_option("--range", *range, "lo:hi on every axis")->capture_default_str();
       app.add_option("--resolution", *resolution, "points per axis")->capture_default_str();
       app.add_option("--out", *out, "output .npy (companions F.axis<k>.npy, F.gain.npy, F.grad.npy, F.csv, F.json)")
           ->capture_default_str();
       app.add_option("--threads", *threads, "worker threads (0: all cores, shared among the MPI ranks on a machine)")
           ->capture_default_str()
           ->check(CLI::Range(0, kMaxThreads));
       app.add_option("--chunk", *chunk, "points per chunk (0: one row of the last axis)")->capture_default_str();
       app.add_option("--checkpoint", *resume_dir, "directory for chunk files; rerun with the same to resume");
       app.add_option("--shard", *shard_text,
                      "I/N or 'array' (a Slurm job array's task): compute only chunks c with c mod N = I into "
                      "--checkpoint, write no field; a run without --shard then assembles it (docs/cluster.md)");
       app.add_flag("--json", *json, "print the summary as JSON");
       app.add_flag("--strict", *strict,
                    "exit 1 when a point failed (the field is written all the same, failed points marked)");
       return [=]() {
         const Ranks ranks;
         try {
           const Shard launcher = Shard::FromLauncher();
           Require(launcher.count == ranks.shard().count,
                   "launched as task " + launcher.ToString() + " of an MPI or Slurm job, but " +
#ifdef TASKGEO_HAVE_MPI
                       std::string("not through MPI (srun needs --mpi=pmix or --mpi=pmi2)") +
#else
                  std::string("this taskgeo is built without MPI (TASKGEO_WITH_MPI=OFF)") +
#endif
                       ": every task would compute the whole field; use --shard I/N with --checkpoint and a merge run");
           Shard shard = ranks.shard();
           if (!shard_text->empty()) {
             Require(shard.IsWhole(), "--shard: the " + std::to_string(shard.count) +
                                          " MPI ranks split the chunks already; use one or the other");
             shard = Shard::Parse(*shard_text, "--shard");
             Require(!resume_dir->empty(), "--shard needs --checkpoint: the shards' chunks meet in that directory");
           }
           const bool writes = shard_text->empty() && ranks.root();
           const mdp::Mdp m = env->Build();
           // The output is checked before the computation, not after it: writable, and no
           // member of the set the MDP file the field is computed from.
           if (writes) {
             std::vector<NamedPath> outputs;
             for (const std::string& file : geometry::MetricFieldFiles(*out, m.num_features())) {
               RequireWritable(file, "--out");
               outputs.push_back({"--out (its field set)", file});
             }
             RequireOutputsAreNotInputs(outputs, {{"--mdp", env->mdp_file}});
           }
           const auto [lo, hi] = ParseRange(*range, "--range");
           const geometry::GridAxes grid =
               Led("--range " + *range + " --resolution " + std::to_string(*resolution),
                   [&] { return geometry::GridAxes::Uniform(m.num_features(), lo, hi, *resolution); });
           geometry::MetricFieldOptions o;
           o.maxent = env->MaxEnt();
           o.friction = fr->Build();
           o.threads = *threads;
           if (o.threads == 0 && ranks.local_size() > 1)
             o.threads = std::max(1, int(std::thread::hardware_concurrency()) / ranks.local_size());
           Require(*chunk >= 0, "--chunk must be >= 0 (0: one row of the last axis), got " + std::to_string(*chunk));
           o.chunk_size = *chunk;
           o.checkpoint_dir = *resume_dir;
           o.shard = shard;
           o.progress = ranks.root();
           const auto start = std::chrono::steady_clock::now();
           geometry::MetricFieldSummary summary;
           geometry::MetricField field = geometry::SampleMetricField(m, grid, o, &summary);
           ranks.Gather(o, summary.chunks, field, summary);
           summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
           if (!ranks.root()) return;
           field.mdp.parameters = env->Describe();
           if (writes) geometry::SaveMetricField(*out, field);
           if (*json) {
             nlohmann::json j{{"points", summary.points},
                              {"wall_seconds", summary.wall_seconds},
                              {"points_per_second", summary.points / summary.wall_seconds},
                              {"max_residual", summary.max_residual},
                              {"max_accuracy", summary.max_accuracy},
                              {"chunks", summary.chunks},
                              {"chunks_resumed", summary.chunks_resumed},
                              {"chunks_computed", summary.chunks_computed},
                              {"chunks_missing", summary.chunks_missing},
                              {"ranks", summary.ranks},
                              {"shard", shard.ToString()},
                              {"method", geometry::ToString(o.friction.method)}};
             for (int k = 0; k < geometry::kNumPointStatuses; ++k)
               j["points_" + geometry::ToString(static_cast<geometry::PointStatus>(k))] =
                   summary.status_counts[static_cast<size_t>(k)];
             if (writes) j["out"] = *out;
             std::cout << j.dump(2) << "\n";
           } else if (writes) {
             std::printf("%s\nwrote %s\n", summary.BriefReport().c_str(), out->c_str());
           } else {
             std::printf("shard %s: %s\nthe same options with --checkpoint %s and no --shard assemble the field\n",
                         shard.ToString().c_str(), summary.BriefReport().c_str(), resume_dir->c_str());
           }
           ReportFailures(field, *strict);
         } catch (const std::exception& e) {
           if (ranks.shard().IsWhole()) throw;
           ranks.Abort(e.what());
         }
       };
     }});

}  // namespace
}  // namespace taskgeo::apps
