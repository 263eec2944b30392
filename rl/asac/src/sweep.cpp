#include "taskgeo/asac/sweep.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "directory_lock.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/json.h"

namespace taskgeo::asac {
namespace {

std::string Compact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

bool SweepConfig::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (out.empty()) return fail("'out' is empty");
  if (processes < 1) return fail("'processes' " + std::to_string(processes) + " is below 1");
  if (methods.empty()) return fail("'methods' is empty");
  if (seeds.empty()) return fail("'seeds' is empty");
  if (eta.empty() || recency.empty()) return fail("'eta' and 'recency' need at least one value each");
  for (const std::string& a : args)
    for (const char* reserved : {"--seed", "--run-dir", "--temperature", "--eta", "--recency", "--resume"})
      if (a == reserved) return fail("'args' may not contain " + a + " (the sweep sets it)");
  // A method becomes part of a directory name: no path separators, no
  // leading dot (".." would leave 'out').
  for (const std::string& m : methods)
    if (m.empty() || m.find('/') != std::string::npos || m[0] == '.' || m.find('\0') != std::string::npos)
      return fail("method '" + m + "' cannot name a run directory (no '/', no leading '.')");
  std::set<std::string> names;
  for (const SweepRun& r : Expand())
    if (!names.insert(r.name).second) return fail("it lists run '" + r.name + "' twice");
  return true;
}

namespace {

using Json = nlohmann::json;

// Reads one config entry, naming it in every refusal: "<source>: 'seeds'[2]
// is -1 (number); it must be an integer from 0 to 18446744073709551615".
class ConfigReader {
 public:
  explicit ConfigReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Refuse(const std::string& where, const Json& value, const std::string& expected) const {
    throw Error(source_ + ": " + where + " is " + value.dump() + " (" + value.type_name() + "); it must be " +
                expected);
  }
  std::string String(const Json& value, const std::string& where) const {
    if (!value.is_string()) Refuse(where, value, "a string");
    return value.get<std::string>();
  }
  // An integer from lo to hi (a number with a fraction, or out of range, refused).
  uint64_t Unsigned(const Json& value, const std::string& where, uint64_t lo, uint64_t hi) const {
    const std::string expected = "an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
    if (!value.is_number_unsigned()) Refuse(where, value, expected);
    const uint64_t v = value.get<uint64_t>();
    if (v < lo || v > hi) Refuse(where, value, expected);
    return v;
  }
  double Finite(const Json& value, const std::string& where) const {
    if (!value.is_number() || !std::isfinite(value.get<double>())) Refuse(where, value, "a finite number");
    return value.get<double>();
  }
  // A list, each element read by element(json, "'key'[i]").
  template <typename T, typename Element>
  std::vector<T> List(const Json& value, const std::string& key, Element element) const {
    const std::string where = "'" + key + "'";
    if (!value.is_array()) Refuse(where, value, "a list");
    std::vector<T> out;
    for (size_t i = 0; i < value.size(); ++i) out.push_back(element(value[i], where + "[" + std::to_string(i) + "]"));
    return out;
  }
  const Json& Required(const Json& j, const std::string& key, const std::string& what) const {
    if (!j.contains(key)) throw Error(source_ + ": the required key '" + key + "' is missing (" + what + ")");
    return j.at(key);
  }

 private:
  std::string source_;
};

}  // namespace

SweepConfig SweepConfig::FromJson(const std::string& text, const std::string& source) {
  const ConfigReader read(source);
  const Json j = ParseStrictJson(text, source);
  if (!j.is_object()) read.Refuse("the config", j, "a JSON object");
  for (const auto& [key, value] : j.items())
    if (key != "out" && key != "processes" && key != "args" && key != "methods" && key != "seeds" && key != "eta" &&
        key != "recency" && key != "order")
      throw Error(source + ": unknown key '" + key + "'");
  auto string = [&](const Json& v, const std::string& where) { return read.String(v, where); };
  SweepConfig c;
  c.out = read.String(read.Required(j, "out", "the directory of its runs"), "'out'");
  if (j.contains("processes")) c.processes = static_cast<int>(read.Unsigned(j.at("processes"), "'processes'", 1, 1024));
  if (j.contains("args")) c.args = read.List<std::string>(j.at("args"), "args", string);
  c.methods = read.List<std::string>(read.Required(j, "methods", "the temperature methods, e.g. [\"mew\", \"auto\"]"),
                                     "methods", string);
  // train's --seed is a 64-bit unsigned integer.
  c.seeds = read.List<uint64_t>(read.Required(j, "seeds", "the training seeds, e.g. [0, 1]"), "seeds",
                                [&](const Json& v, const std::string& where) {
    return read.Unsigned(v, where, 0, std::numeric_limits<uint64_t>::max());
  });
  if (j.contains("eta"))
    c.eta = read.List<double>(j.at("eta"), "eta", [&](const Json& v, const std::string& where) {
      const double eta = read.Finite(v, where);
      if (eta < 0) read.Refuse(where, v, "a finite number >= 0");
      return eta;
    });
  if (j.contains("recency"))
    c.recency = read.List<int64_t>(j.at("recency"), "recency", [&](const Json& v, const std::string& where) {
      return static_cast<int64_t>(read.Unsigned(v, where, 2, std::numeric_limits<int64_t>::max()));
    });
  if (j.contains("order")) {
    const Json& order = j.at("order");
    const std::string name = read.String(order, "'order'");
    if (name != "by-method" && name != "by-seed") read.Refuse("'order'", order, "\"by-method\" or \"by-seed\"");
    c.by_seed = name == "by-seed";
  }
  std::string why;
  if (!c.IsValid(&why)) throw Error(source + ": " + why);
  return c;
}

std::vector<SweepRun> SweepConfig::Expand() const {
  std::vector<SweepRun> runs;
  for (const std::string& method : methods) {
    const bool mew = method.rfind("mew", 0) == 0;
    const std::vector<double> etas = mew ? eta : std::vector<double>{0};
    const std::vector<int64_t> recencies = mew ? recency : std::vector<int64_t>{0};
    for (double e : etas)
      for (int64_t n : recencies)
        for (uint64_t seed : seeds) {
          SweepRun r;
          std::string label = method;
          for (char& ch : label)
            if (ch == ':') ch = '_';
          if (mew) label += "_eta" + Compact(e) + "_N" + std::to_string(n);
          r.name = label + "_seed" + std::to_string(seed);
          r.dir = out + "/" + r.name;
          r.args = args;
          r.args.insert(r.args.end(), {"--temperature", method, "--seed", std::to_string(seed), "--run-dir", r.dir});
          if (mew) r.args.insert(r.args.end(), {"--eta", Compact(e), "--recency", std::to_string(n)});
          runs.push_back(std::move(r));
        }
  }
  if (by_seed) {
    // Expand's loops put the seed innermost: run i has seed i mod |seeds|.
    std::vector<SweepRun> by_seed_runs;
    for (size_t s = 0; s < seeds.size(); ++s)
      for (size_t i = s; i < runs.size(); i += seeds.size()) by_seed_runs.push_back(runs[i]);
    return by_seed_runs;
  }
  return runs;
}

std::vector<SweepRun> ShardRuns(const SweepConfig& config, const Shard& shard) {
  std::vector<SweepRun> runs;
  const std::vector<SweepRun> all = config.Expand();
  for (size_t i = 0; i < all.size(); ++i)
    if (shard.Owns(static_cast<int64_t>(i))) runs.push_back(all[i]);
  return runs;
}

std::string SweepSummary::Brief() const {
  std::ostringstream o;
  o << "sweep of " << runs << " runs";
  if (!shard.IsWhole()) o << ", shard " << shard.ToString() << " takes " << shard_runs;
  o << ": " << skipped << " already finished, " << resumed << " resumed, " << started << " started, " << failed
    << " failed";
  for (const std::string& f : failures) o << "; " << f;
  return o.str();
}

namespace {

// Starts `argv` with stdout and stderr appended to `log`; the child gets
// SIGTERM when the sweep dies, so no run outlives it.
pid_t Spawn(const std::string& executable, std::vector<std::string> argv, const std::string& log) {
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error(std::string("sweep: fork failed: ") + std::strerror(errno));
  if (pid == 0) {  // only async-signal-safe calls until exec
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd < 0 || ::dup2(fd, STDOUT_FILENO) < 0 || ::dup2(fd, STDERR_FILENO) < 0) ::_exit(127);
    if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || ::getppid() != parent) ::_exit(127);
    ::execv(executable.c_str(), cargv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

SweepSummary RunSweep(const SweepConfig& config, const std::string& executable, const Shard& shard) {
  std::string why;
  if (!config.IsValid(&why)) throw Error("sweep: " + why);
  Require(shard.count >= 1 && shard.index >= 0 && shard.index < shard.count,
          "sweep: shard " + shard.ToString() + " is not I/N with 0 <= I < N");
  SweepSummary summary;
  const std::vector<SweepRun> runs = ShardRuns(config, shard);
  summary.runs = static_cast<int64_t>(config.Expand().size());
  summary.shard = shard;
  summary.shard_runs = static_cast<int64_t>(runs.size());
  MakeDirectories(config.out);
  const DirectoryLock lock(config.out, ".sweep.lock", "sweep output directory", !shard.IsWhole());
  std::unique_ptr<DirectoryLock> shard_lock;
  if (!shard.IsWhole())
    shard_lock = std::make_unique<DirectoryLock>(
        config.out, ".sweep.shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + ".lock",
        "sweep shard " + shard.ToString() + " of output directory");
  std::map<pid_t, std::string> running;
  auto wait_one = [&]() {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) throw Error("sweep: waitpid failed");
    const auto it = running.find(pid);
    if (it == running.end()) return;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      ++summary.failed;
      summary.failures.push_back(it->second + ": " +
                                 (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                                    : "signal " + std::to_string(WTERMSIG(status))));
    }
    running.erase(it);
  };
  for (const SweepRun& run : runs) {
    if (FileExists(run.dir + "/summary.json")) {
      ++summary.skipped;
      continue;
    }
    std::vector<std::string> argv{executable, "train"};
    if (FileExists(run.dir + "/run.json")) {
      argv.insert(argv.end(), {"--resume", run.dir});
      ++summary.resumed;
    } else {
      argv.insert(argv.end(), run.args.begin(), run.args.end());
      ++summary.started;
    }
    while (static_cast<int>(running.size()) >= config.processes) wait_one();
    MakeDirectories(run.dir);
    running[Spawn(executable, argv, run.dir + "/train.out")] = run.name;
    std::fprintf(stderr, "sweep: %s %s (%zu running)\n", argv[2] == "--resume" ? "resuming" : "starting",
                 run.name.c_str(), running.size());
  }
  while (!running.empty()) wait_one();
  return summary;
}

}  // namespace taskgeo::asac
