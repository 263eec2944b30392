#include "taskgeo/asac/sweep.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "directory_lock.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"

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
  if (out.empty()) return fail("sweep 'out' is empty");
  if (processes < 1) return fail("sweep 'processes' " + std::to_string(processes) + " is below 1");
  if (methods.empty()) return fail("sweep 'methods' is empty");
  if (seeds.empty()) return fail("sweep 'seeds' is empty");
  if (eta.empty() || recency.empty()) return fail("sweep 'eta' and 'recency' need at least one value each");
  for (const std::string& a : args)
    for (const char* reserved : {"--seed", "--run-dir", "--temperature", "--eta", "--recency", "--resume"})
      if (a == reserved) return fail("sweep 'args' may not contain " + a + " (the sweep sets it)");
  // A method becomes part of a directory name: no path separators, no
  // leading dot (".." would leave 'out').
  for (const std::string& m : methods)
    if (m.empty() || m.find('/') != std::string::npos || m[0] == '.' || m.find('\0') != std::string::npos)
      return fail("sweep method '" + m + "' cannot name a run directory (no '/', no leading '.')");
  for (int64_t seed : seeds)
    if (seed < 0) return fail("sweep seed " + std::to_string(seed) + " is negative");
  std::set<std::string> names;
  for (const SweepRun& r : Expand())
    if (!names.insert(r.name).second) return fail("sweep lists run '" + r.name + "' twice");
  return true;
}

SweepConfig SweepConfig::FromJson(const std::string& text) {
  SweepConfig c;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object()) throw Error("sweep config is not a JSON object (it is " + std::string(j.type_name()) + ")");
    for (const auto& [key, value] : j.items())
      if (key != "out" && key != "processes" && key != "args" && key != "methods" && key != "seeds" && key != "eta" &&
          key != "recency" && key != "order")
        throw Error("sweep config has an unknown field '" + key + "'");
    if (!j.contains("out")) throw Error("sweep config has no 'out' (the directory of its runs)");
    c.out = j.at("out").get<std::string>();
    if (j.contains("processes")) c.processes = j.at("processes").get<int>();
    if (j.contains("args")) c.args = j.at("args").get<std::vector<std::string>>();
    c.methods = j.at("methods").get<std::vector<std::string>>();
    for (const nlohmann::json& seed : j.at("seeds")) {
      if (!seed.is_number_integer()) throw Error("sweep seed " + seed.dump() + " is not an integer");
      c.seeds.push_back(seed.get<int64_t>());
    }
    if (j.contains("eta")) c.eta = j.at("eta").get<std::vector<double>>();
    if (j.contains("recency")) c.recency = j.at("recency").get<std::vector<int64_t>>();
    if (j.contains("order")) {
      const std::string order = j.at("order").get<std::string>();
      if (order != "by-method" && order != "by-seed")
        throw Error("sweep 'order' is '" + order + "'; it is 'by-method' or 'by-seed'");
      c.by_seed = order == "by-seed";
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("sweep config: ") + e.what());
  }
  std::string why;
  if (!c.IsValid(&why)) throw Error(why);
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
        for (int64_t seed : seeds) {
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
  if (!config.IsValid(&why)) throw Error(why);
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
