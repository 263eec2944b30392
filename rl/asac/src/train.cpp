#include "taskgeo/asac/train.h"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>

#include "directory_lock.h"
#include "taskgeo/asac/provenance.h"
#include "taskgeo/core/blas.h"
#include "taskgeo/core/checksum.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/progress.h"

namespace taskgeo::asac {

const std::vector<std::string> kLogColumns = {
    "step",     "eval_return",     "reward_rate", "episode_length", "alpha",
    "friction", "friction_stderr", "window",      "held_updates",   "capped_updates",
    "rho",      "critic_loss",     "actor_loss",  "steps_per_s"};

namespace {

using json = nlohmann::json;

// The first line of a message, without what a parser appends after it.
std::string FirstLine(const std::string& text) { return text.substr(0, std::min(text.find('\n'), size_t{160})); }
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Version 2: the magic, a CRC-32 (zlib) of everything after it, then the
// sections. Version 1 (no CRC) is still read.
constexpr const char* kCheckpointMagic = "taskgeo-asac-checkpoint-2\n";
constexpr const char* kCheckpointMagicV1 = "taskgeo-asac-checkpoint-1\n";

// SplitMix64 of (seed, stream): independent seeds for the environment, the
// evaluation environment and the trainer's RNG from one user seed.
uint64_t Mix(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string Path(const std::string& dir, const char* name) { return dir + "/" + name; }

// The last `capacity` rewards, contiguous and oldest first at every moment:
// each reward is written twice, at i and i + capacity, so the window is
// always data_[head, head + capacity) with no copy per update.
class RewardWindow {
 public:
  explicit RewardWindow(int64_t capacity) : capacity_(std::max<int64_t>(1, capacity)), data_(2 * capacity_, 0.0) {}
  void Push(double r) {
    data_[static_cast<size_t>(head_)] = r;
    data_[static_cast<size_t>(head_ + capacity_)] = r;
    head_ = (head_ + 1) % capacity_;
    count_ = std::min(count_ + 1, capacity_);
  }
  const double* data() const { return &data_[static_cast<size_t>(head_ + capacity_ - count_)]; }
  int64_t size() const { return count_; }
  json Save() const { return {{"head", head_}, {"count", count_}, {"data", data_}}; }
  void Load(const json& j) {
    Require(j.at("data").size() == data_.size(), "checkpoint reward window has another recency");
    head_ = j.at("head").get<int64_t>();
    count_ = j.at("count").get<int64_t>();
    data_ = j.at("data").get<std::vector<double>>();
  }

 private:
  int64_t capacity_;
  std::vector<double> data_;
  int64_t head_ = 0, count_ = 0;
};

std::string EncodeSections(const std::map<std::string, std::string>& sections) {
  std::string payload;
  for (const auto& [name, data] : sections) {
    const uint64_t n = name.size(), d = data.size();
    payload.append(reinterpret_cast<const char*>(&n), sizeof(n)).append(name);
    payload.append(reinterpret_cast<const char*>(&d), sizeof(d)).append(data);
  }
  const uint32_t crc = Crc32(payload);
  std::string out = kCheckpointMagic;
  out.append(reinterpret_cast<const char*>(&crc), sizeof(crc));
  return out + payload;
}

std::map<std::string, std::string> DecodeSections(const std::string& bytes, const std::string& path) {
  const size_t magic = std::strlen(kCheckpointMagic);
  size_t pos = magic;
  if (bytes.compare(0, magic, kCheckpointMagic) == 0) {
    uint32_t stored = 0;
    Require(bytes.size() >= magic + sizeof(stored), "checkpoint '" + path + "' is truncated");
    std::memcpy(&stored, bytes.data() + magic, sizeof(stored));
    pos += sizeof(stored);
    const uint32_t actual = Crc32(bytes.substr(pos));
    const std::string hex = "stored " + Crc32Hex(stored) + ", computed " + Crc32Hex(actual);
    Require(stored == actual,
            "checkpoint '" + path + "' is corrupt (CRC-32 " + hex + "); restore it or start the run again");
  } else {
    Require(bytes.compare(0, magic, kCheckpointMagicV1) == 0, "'" + path + "' is not a taskgeo ASAC checkpoint");
  }
  std::map<std::string, std::string> out;
  auto take = [&](std::string* dst) {
    uint64_t n = 0;
    Require(pos + sizeof(n) <= bytes.size(), "checkpoint '" + path + "' is truncated");
    std::memcpy(&n, bytes.data() + pos, sizeof(n));
    pos += sizeof(n);
    Require(n <= bytes.size() - pos, "checkpoint '" + path + "' is truncated");
    dst->assign(bytes, pos, n);
    pos += n;
  };
  while (pos < bytes.size()) {
    std::string name, data;
    take(&name);
    take(&data);
    out[name] = std::move(data);
  }
  for (const char* s : {"meta", "agent", "replay", "env", "obs"})
    Require(out.count(s) == 1, "checkpoint '" + path + "' lacks its '" + s + "' section");
  return out;
}

std::string FormatRow(const std::vector<double>& v) {
  std::string line;
  char buf[64];
  for (size_t i = 0; i < v.size(); ++i) {
    if (i == 0)
      std::snprintf(buf, sizeof(buf), "%lld", static_cast<long long>(v[0]));
    else
      std::snprintf(buf, sizeof(buf), ",%.9g", v[i]);
    line += buf;
  }
  return line + "\n";
}

std::string Header() {
  std::string h;
  for (size_t i = 0; i < kLogColumns.size(); ++i) h += (i ? "," : "") + kLogColumns[i];
  return h + "\n";
}

// Keeps the header and the complete rows up to `step`: what a run that
// stopped at its checkpoint would have written. For checkpoints that do not
// record the log's length and CRC-32.
void TruncateLogToStep(const std::string& path, int64_t step) {
  const std::string text = FileExists(path) ? ReadFile(path) : std::string();
  std::string kept = Header();
  size_t pos = text.find('\n');
  while (pos != std::string::npos && pos + 1 < text.size()) {
    const size_t end = text.find('\n', pos + 1);
    if (end == std::string::npos) break;  // a torn last line
    const std::string line = text.substr(pos + 1, end - pos);
    if (std::stoll(line) > step) break;
    kept += line;
    pos = end;
  }
  WriteFileAtomically(path, kept);
}

// Where a checkpoint was taken: its step and the log as it stood then.
struct CheckpointRecord {
  int64_t step = 0;
  std::optional<size_t> log_bytes;  // absent in checkpoints of older versions
  uint32_t log_crc = 0;
};

// The job a checkpoint belongs to: every option but the step count, which a
// resume may extend, and the directory, which may move.
json JobOf(const TrainOptions& o) {
  json j = json::parse(o.ToJson());
  j.erase("steps");
  j.erase("run_dir");
  return j;
}

// Refuses a checkpoint of another job (its meta section's "job"), naming the
// first option that differs. Checkpoints of older versions record no job.
void RequireSameJob(const json& meta, const TrainOptions& o) {
  if (!meta.contains("job")) return;
  const json& was_job = meta.at("job");
  const json now_job = JobOf(o);
  const json ops = json::diff(was_job, now_job);
  if (ops.empty()) return;
  const std::string pointer = ops[0].at("path").get<std::string>();
  const json::json_pointer at(pointer);
  const std::string was = was_job.contains(at) ? was_job.at(at).dump() : "absent";
  const std::string now = now_job.contains(at) ? now_job.at(at).dump() : "absent";
  throw Error("'" + Path(o.run_dir, "run.json") + "' does not match its checkpoint: " + pointer.substr(1) + " is " +
              now + " there and " + was + " in checkpoint.bin; the run cannot be resumed");
}

// Brings log.csv back to what it held when the checkpoint was taken, after
// checking that those bytes are unchanged.
void RestoreLog(const std::string& path, const CheckpointRecord& record) {
  if (!record.log_bytes) {
    TruncateLogToStep(path, record.step);
    return;
  }
  const size_t n = *record.log_bytes;
  const std::string at = " when the checkpoint at step " + std::to_string(record.step) + " was taken";
  Require(FileExists(path),
          "'" + path + "' is missing; it held " + std::to_string(n) + " bytes" + at + "; the run cannot be resumed");
  const std::string text = ReadFile(path);
  Require(text.size() >= n, "'" + path + "' holds " + std::to_string(text.size()) + " bytes, fewer than the " +
                                std::to_string(n) + " it held" + at + "; the run cannot be resumed");
  const uint32_t crc = Crc32(text.substr(0, n));
  Require(crc == record.log_crc, "'" + path + "' differs from what it held" + at + " (CRC-32 of its first " +
                                     std::to_string(n) + " bytes " + Crc32Hex(crc) + ", recorded " +
                                     Crc32Hex(record.log_crc) + "); the run cannot be resumed");
  if (text.size() > n) WriteFileAtomically(path, text.substr(0, n));
}

// run.json: the options, the provenance of the process that started the run
// (provenance.h), and a CRC-32 of their content, so that an edited or damaged
// file is refused on resume instead of changing the run.
std::string RunConfigText(const TrainOptions& o, const json& provenance) {
  json j = json::parse(o.ToJson());
  if (!provenance.is_null()) j["provenance"] = provenance;
  j["checksum"] = Crc32Hex(Crc32(j.dump()));
  return j.dump(2) + "\n";
}

TrainOptions ReadRunConfig(const std::string& path) {
  const std::string damaged = "'" + path + "' is damaged (";
  const std::string cannot = "); the run cannot be resumed from it";
  json j;
  try {
    j = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    throw Error(damaged + FirstLine(e.what()) + cannot);
  }
  if (j.is_object() && j.contains("checksum")) {  // files of older versions carry none
    const json stored = j.at("checksum");
    j.erase("checksum");
    const std::string actual = Crc32Hex(Crc32(j.dump()));
    if (!stored.is_string() || stored.get<std::string>() != actual)
      throw Error(damaged + "its checksum " + stored.dump() + " does not match its content, " + actual + cannot);
  }
  try {
    return TrainOptions::FromJson(j.dump());
  } catch (const Error& e) {
    throw Error(damaged + FirstLine(e.what()) + cannot);
  }
}

class LogFile {
 public:
  explicit LogFile(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd_ < 0) throw Error("cannot open log '" + path + "': " + std::strerror(errno));
  }
  ~LogFile() { ::close(fd_); }
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  // One write per row: a kill leaves whole rows in the file.
  void Write(const std::string& line) {
    if (::write(fd_, line.data(), line.size()) != static_cast<ssize_t>(line.size()))
      throw Error("cannot append to log '" + path_ + "': " + std::strerror(errno));
  }

 private:
  std::string path_;
  int fd_;
};

// One line per training process in provenance.jsonl: which binary and which
// kernels made the steps from `step` on.
void AppendProvenance(const std::string& dir, const char* event, int64_t step, const RunProvenance& p) {
  json line = json::parse(p.ToJson());
  line["event"] = event;
  line["step"] = step;
  LogFile(Path(dir, "provenance.jsonl")).Write(line.dump() + "\n");
}

}  // namespace

bool TrainOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string sub;
  if (!env.IsValid(&sub)) return fail(sub);
  if (!agent.IsValid(&sub)) return fail(sub);
  if (!temperature.IsValid(&sub)) return fail(sub);
  if (steps < 1) return fail("steps " + std::to_string(steps) + " is below 1");
  if (log_every < 1) return fail("log_every " + std::to_string(log_every) + " is below 1");
  if (warmup < 0) return fail("warmup " + std::to_string(warmup) + " is negative");
  if (buffer < 1) return fail("buffer " + std::to_string(buffer) + " is below 1");
  if (batch < 1) return fail("batch " + std::to_string(batch) + " is below 1");
  if (buffer < batch)
    return fail("buffer " + std::to_string(buffer) + " is smaller than the batch " + std::to_string(batch) +
                " it must hold");
  if (updates_per_step < 1) return fail("updates per step " + std::to_string(updates_per_step) + " is below 1");
  if (eval_every < 1 || eval_every % log_every != 0)
    return fail("eval_every " + std::to_string(eval_every) + " is not a positive multiple of log_every " +
                std::to_string(log_every));
  if (eval_episodes < 1) return fail("eval_episodes " + std::to_string(eval_episodes) + " is below 1");
  if (checkpoint_every < 1 || checkpoint_every % log_every != 0)
    return fail("checkpoint_every " + std::to_string(checkpoint_every) + " is not a positive multiple of log_every " +
                std::to_string(log_every));
  if (run_dir.empty()) return fail("run directory is empty");
  return true;
}

std::string TrainOptions::ToJson() const { return WriteJson(*this).dump(2) + "\n"; }

TrainOptions TrainOptions::FromJson(const std::string& text) {
  TrainOptions o;
  try {
    json j = json::parse(text);
    // run.json files written before the rename call the full lag sum "full".
    if (j.contains("temperature") && j["temperature"].value("window", "") == "full")
      j["temperature"]["window"] = ToString(rl::FrictionWindow::kReferenceCode);
    ReadJson(j, &o);
  } catch (const json::exception& e) {
    throw Error(std::string("training options JSON: ") + e.what());
  }
  return o;
}

void ParseTemperature(const std::string& text, rl::TemperatureOptions* out) {
  const size_t colon = text.find(':');
  try {
    out->mode = FromString<rl::TemperatureSchedule>(text.substr(0, colon));
  } catch (const Error& e) {
    throw Error("temperature '" + text + "': " + e.what() + "; const:ALPHA sets alpha0");
  }
  if (colon != std::string::npos)
    out->alpha0 = ParseFinite(text.substr(colon + 1), "temperature alpha in '" + text + "'");
}

std::string TrainSummary::Brief() const {
  std::ostringstream o;
  o << "trained " << steps << " steps (" << updates << " updates, " << episodes << " episodes"
    << (resumed_from >= 0 ? ", resumed from step " + std::to_string(resumed_from) : std::string()) << ") in " << seconds
    << " s; last eval return " << last_eval_return << ", alpha " << final_alpha << " (" << scheduler << "), rho " << rho
    << "; " << env << "; BLAS: " << blas;
  return o.str();
}

void StoreTransition(ReplayBuffer* replay, Variant variant, const float* obs, const float* action,
                     const StepResult& result, const float* next_obs, const float* first_obs) {
  const float reward = static_cast<float>(result.reward);
  if (result.terminated && variant == Variant::kAverageReward)
    replay->Add(obs, action, reward, first_obs, false);
  else
    replay->Add(obs, action, reward, next_obs, result.terminated && variant == Variant::kDiscounted);
}

double Evaluate(Agent& agent, const EnvOptions& env_options, int64_t episodes, uint64_t eval_seed) {
  if (episodes <= 0) return kNaN;
  Env env(env_options);
  env.Seed(eval_seed);
  std::vector<float> obs(static_cast<size_t>(env.obs_dim())), action(static_cast<size_t>(env.act_dim()));
  double total = 0;
  for (int64_t e = 0; e < episodes; ++e) {
    env.Reset(obs.data());
    for (;;) {
      agent.Act(obs.data(), true, action.data());
      const StepResult r = env.Step(action.data(), obs.data());
      total += r.reward;
      if (r.terminated || r.truncated) break;
    }
  }
  return total / static_cast<double>(episodes);
}

namespace {

// The state of a run and its loop; Train and Resume differ only in how it
// starts.
class Run {
 public:
  explicit Run(TrainOptions options)
      : o_(std::move(options)),
        env_(o_.env),
        agent_(env_.obs_dim(), env_.act_dim(), o_.agent, o_.seed),
        replay_(o_.buffer, env_.obs_dim(), env_.act_dim()),
        window_(std::max<int64_t>(1, o_.temperature.recency)),
        rng_(Mix(o_.seed, 0)),
        obs_(static_cast<size_t>(env_.obs_dim())) {
    rl::TemperatureOptions t = o_.temperature;
    if (t.mode == rl::TemperatureSchedule::kEntropyTarget && t.target_entropy == 0)
      t.target_entropy = -static_cast<double>(env_.act_dim());
    std::string why;
    if (!t.IsValid(&why)) throw Error("temperature options: " + why);
    scheduler_ = rl::MakeTemperatureScheduler(t);
    env_.Seed(Mix(o_.seed, 1));
    env_.Reset(obs_.data());
  }

  CheckpointRecord LoadCheckpoint(const std::string& path) {
    const auto sections = DecodeSections(ReadFile(path), path);
    const json meta = json::parse(sections.at("meta"));
    RequireSameJob(meta, o_);
    step_ = meta.at("step").get<int64_t>();
    episodes_ = meta.at("episodes").get<int64_t>();
    last_eval_ = meta.at("last_eval").is_null() ? kNaN : meta.at("last_eval").get<double>();
    last_.friction = meta.at("friction").get<double>();
    last_.friction_stderr = meta.value("friction_stderr", 0.0);
    last_.lag_window = meta.value("window", 0);
    last_.held_updates = meta.value("held_updates", int64_t{0});
    last_.capped_updates = meta.value("capped_updates", int64_t{0});
    window_.Load(meta.at("rewards"));
    std::istringstream rng(meta.at("rng").get<std::string>());
    rng >> rng_;
    Require(!rng.fail(), "checkpoint '" + path + "' has a corrupt RNG state");
    scheduler_->LoadState(meta.at("scheduler").get<std::string>());
    agent_.Load(sections.at("agent"));
    replay_.Load(sections.at("replay"));
    env_.LoadState(sections.at("env"));
    const std::string& obs = sections.at("obs");
    Require(obs.size() == obs_.size() * sizeof(float), "checkpoint '" + path + "' has an observation of another size");
    std::memcpy(obs_.data(), obs.data(), obs.size());
    CheckpointRecord record;
    record.step = step_;
    if (meta.contains("log_bytes")) {
      record.log_bytes = meta.at("log_bytes").get<size_t>();
      record.log_crc = static_cast<uint32_t>(std::stoul(meta.at("log_crc").get<std::string>(), nullptr, 16));
    }
    return record;
  }

  TrainSummary Loop(int64_t resumed_from) {
    const auto start = Clock::now();
    const std::string dir = o_.run_dir;
    LogFile log(Path(dir, "log.csv"));
    std::optional<ProgressBar> progress;
    if (o_.progress) progress.emplace("train " + ToString(o_.env.task), o_.steps - step_);
    std::vector<float> action(static_cast<size_t>(env_.act_dim())), next(obs_.size()), first(obs_.size());
    std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
    ReplayBatch batch;
    // Accumulators of the current log window; zero at every checkpoint,
    // which falls on a row.
    double reward_sum = 0, length_sum = 0, critic_sum = 0, actor_sum = 0;
    int64_t ended = 0, updates = 0, row_start = step_;
    auto window_start = Clock::now();
    while (step_ < o_.steps) {
      if (step_ < o_.warmup) {
        for (float& a : action) a = uniform(rng_);
      } else {
        agent_.Act(obs_.data(), false, action.data());
      }
      const StepResult r = env_.Step(action.data(), next.data());
      ++step_;
      reward_sum += r.reward;
      window_.Push(r.reward);
      if (r.terminated || r.truncated) {
        ++episodes_;
        ++ended;
        length_sum += static_cast<double>(env_.episode_step());
        env_.Reset(first.data());
        StoreTransition(&replay_, o_.agent.variant, obs_.data(), action.data(), r, next.data(), first.data());
        obs_ = first;
      } else {
        StoreTransition(&replay_, o_.agent.variant, obs_.data(), action.data(), r, next.data(), nullptr);
        obs_.swap(next);
      }
      if (step_ > o_.warmup) {
        for (int64_t k = 0; k < o_.updates_per_step; ++k) {
          replay_.Sample(o_.batch, rng_, &batch);
          const UpdateReport u = agent_.Update(batch, scheduler_->alpha());
          rl::SchedulerInput in;
          in.rewards = window_.data();
          in.num_rewards = window_.size();
          in.mean_log_pi = u.mean_log_pi;
          in.step = agent_.updates();
          last_ = scheduler_->Update(in);
          critic_sum += u.critic_loss;
          actor_sum += u.actor_loss;
          ++updates;
        }
      }
      // A row every log_every steps and one for the last, partial interval.
      if (step_ % o_.log_every == 0 || step_ == o_.steps) {
        const double seconds = std::chrono::duration<double>(Clock::now() - window_start).count();
        double eval = kNaN;
        if ((step_ % o_.eval_every == 0 || step_ == o_.steps) && o_.eval_episodes > 0) {
          eval = Evaluate(agent_, o_.env, o_.eval_episodes, Mix(o_.seed, 2));
          last_eval_ = eval;
        }
        const double n = static_cast<double>(step_ - row_start);
        log.Write(FormatRow({static_cast<double>(step_), eval, reward_sum / n,
                             ended ? length_sum / static_cast<double>(ended) : kNaN, scheduler_->alpha(),
                             last_.friction, last_.friction_stderr, static_cast<double>(last_.lag_window),
                             static_cast<double>(last_.held_updates), static_cast<double>(last_.capped_updates),
                             agent_.rho(), updates ? critic_sum / static_cast<double>(updates) : kNaN,
                             updates ? actor_sum / static_cast<double>(updates) : kNaN, n / seconds}));
        reward_sum = length_sum = critic_sum = actor_sum = 0;
        ended = updates = 0;
        row_start = step_;
        if (step_ % o_.checkpoint_every == 0 || step_ == o_.steps) SaveCheckpoint();
        window_start = Clock::now();
      }
      if (progress) progress->Advance();
    }
    if (progress) progress->Finish();

    TrainSummary s;
    s.steps = step_;
    s.resumed_from = resumed_from;
    s.updates = agent_.updates();
    s.episodes = episodes_;
    s.last_eval_return = last_eval_;
    s.final_alpha = scheduler_->alpha();
    s.rho = agent_.rho();
    s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    s.scheduler = scheduler_->name();
    s.env = env_.Describe();
    s.blas = DescribeBlas();
    const json j = {{"steps", s.steps},
                    {"resumed_from", s.resumed_from},
                    {"updates", s.updates},
                    {"episodes", s.episodes},
                    {"last_eval_return", std::isnan(s.last_eval_return) ? json() : json(s.last_eval_return)},
                    {"final_alpha", s.final_alpha},
                    {"temperature", WriteJson(o_.temperature)},
                    {"held_updates", last_.held_updates},
                    {"capped_updates", last_.capped_updates},
                    {"last_friction", last_.friction},
                    {"last_friction_stderr", last_.friction_stderr},
                    {"last_window", last_.lag_window},
                    {"rho", s.rho},
                    {"seconds", s.seconds},
                    {"scheduler", s.scheduler},
                    {"env", s.env},
                    {"blas", s.blas},
                    {"provenance", json::parse(CollectRunProvenance().ToJson())}};
    WriteFileAtomically(Path(dir, "summary.json"), j.dump(2) + "\n");
    return s;
  }

 private:
  void SaveCheckpoint() {
    std::ostringstream rng;
    rng << rng_;
    const std::string log = ReadFile(Path(o_.run_dir, "log.csv"));
    const json meta = {{"step", step_},
                       {"job", JobOf(o_)},
                       {"log_bytes", log.size()},
                       {"log_crc", Crc32Hex(Crc32(log))},
                       {"episodes", episodes_},
                       {"last_eval", std::isnan(last_eval_) ? json() : json(last_eval_)},
                       {"friction", last_.friction},
                       {"friction_stderr", last_.friction_stderr},
                       {"window", last_.lag_window},
                       {"held_updates", last_.held_updates},
                       {"capped_updates", last_.capped_updates},
                       {"rewards", window_.Save()},
                       {"rng", rng.str()},
                       {"scheduler", scheduler_->SaveState()}};
    std::map<std::string, std::string> sections;
    sections["meta"] = meta.dump();
    sections["agent"] = agent_.Save();
    sections["replay"] = replay_.Save();
    sections["env"] = env_.SaveState();
    sections["obs"].assign(reinterpret_cast<const char*>(obs_.data()), obs_.size() * sizeof(float));
    WriteFileAtomically(Path(o_.run_dir, "checkpoint.bin"), EncodeSections(sections));
  }

  TrainOptions o_;
  Env env_;
  Agent agent_;
  ReplayBuffer replay_;
  RewardWindow window_;
  std::mt19937_64 rng_;
  std::unique_ptr<rl::TemperatureScheduler> scheduler_;
  std::vector<float> obs_;
  int64_t step_ = 0, episodes_ = 0;
  double last_eval_ = kNaN;
  rl::SchedulerReport last_;  // the scheduler's last report (friction, its error, holds)
};

}  // namespace

TrainSummary Train(const TrainOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("training options: " + why);
  const std::string& dir = options.run_dir;
  if (FileExists(Path(dir, "run.json")))
    throw Error("run directory '" + dir + "' holds a run already (continue it with --resume)");
  (void)Env(options.env);  // a model that does not load is refused before the directory is made
  MakeDirectories(dir);
  DirectoryLock lock(dir, ".lock", "run directory");
  if (FileExists(Path(dir, "run.json")))  // another process started it meanwhile
    throw Error("run directory '" + dir + "' holds a run already (continue it with --resume)");
  Run run(options);
  const RunProvenance provenance = CollectRunProvenance();
  WriteFileAtomically(Path(dir, "run.json"), RunConfigText(options, json::parse(provenance.ToJson())));
  WriteFileAtomically(Path(dir, "log.csv"), Header());
  AppendProvenance(dir, "start", 0, provenance);
  return run.Loop(-1);
}

TrainSummary Resume(const std::string& run_dir, int64_t steps, bool progress) {
  const std::string config = Path(run_dir, "run.json");
  Require(FileExists(config), "'" + run_dir + "' holds no run (no run.json)");
  DirectoryLock lock(run_dir, ".lock", "run directory");
  TrainOptions options = ReadRunConfig(config);
  options.run_dir = run_dir;
  options.progress = progress;
  if (steps > 0) options.steps = steps;
  std::string why;
  if (!options.IsValid(&why)) throw Error("training options in '" + config + "': " + why);
  Run run(options);
  const std::string checkpoint = Path(run_dir, "checkpoint.bin");
  CheckpointRecord record;
  if (FileExists(checkpoint)) record = run.LoadCheckpoint(checkpoint);
  if (steps > 0 && steps < record.step)
    throw Error("--steps " + std::to_string(steps) + " is below the " + std::to_string(record.step) + " steps '" +
                run_dir + "' has already done (a resume can only extend a run)");
  RestoreLog(Path(run_dir, "log.csv"), record);
  if (steps > 0) {
    const json stored = json::parse(ReadFile(config));
    WriteFileAtomically(config, RunConfigText(options, stored.value("provenance", json())));
  }
  AppendProvenance(run_dir, "resume", record.step, CollectRunProvenance());
  return run.Loop(record.step);
}

}  // namespace taskgeo::asac
