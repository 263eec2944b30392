// Training end to end: a short Humanoid run that logs every column, the
// options' validation and JSON round trip, and the learning tests: ASAC
// with each temperature mode (constant, SAC automatic, MEW) on the
// project's small tasks, fixed seeds, one thread, reaching a stated return
// within a stated number of steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "taskgeo/asac/train.h"
#include "taskgeo/core/error.h"

namespace {

using namespace taskgeo;
using namespace taskgeo::asac;

std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("taskgeo_asac_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Train, ShortHumanoidRunLogsEveryColumn) {
  TrainOptions o;
  o.steps = 2000;
  o.warmup = 1500;
  o.log_every = 500;
  o.eval_every = 1000;
  o.eval_episodes = 1;
  o.checkpoint_every = 1000;
  o.buffer = 5000;
  o.run_dir = TempDir("humanoid");
  o.progress = false;
  const TrainSummary s = Train(o);
  EXPECT_EQ(s.steps, 2000);
  EXPECT_EQ(s.updates, 500);  // one per step after the warm-up
  EXPECT_GT(s.episodes, 0);   // an untrained humanoid falls
  EXPECT_EQ(s.scheduler.rfind("mew", 0), 0u) << s.scheduler;
  const auto rows = ReadCsv(o.run_dir + "/log.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0], kLogColumns);
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), kLogColumns.size()) << "row " << r;
    EXPECT_EQ(std::stoll(rows[r][0]), 500 * static_cast<long long>(r));
    for (size_t c = 1; c < rows[r].size(); ++c) {
      const bool may_be_nan = (c == 1 && r % 2 == 1) || ((c == 11 || c == 12) && r <= 3);
      if (!may_be_nan) {
        EXPECT_TRUE(std::isfinite(std::stod(rows[r][c]))) << kLogColumns[c] << " in row " << r;
      }
    }
  }
  // Alive reward 5 per step minus costs: the reward rate of falling is positive.
  EXPECT_GT(std::stod(rows[4][2]), 0.0);
  for (const char* f : {"run.json", "checkpoint.bin", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(o.run_dir + "/" + f)) << f;
  std::filesystem::remove_all(o.run_dir);
}

TEST(Train, OptionsValidateAndRoundTripThroughJson) {
  TrainOptions o;
  o.run_dir = "/tmp/x";
  o.temperature.eta = 3e-6;
  o.agent.hidden = {64, 32};
  o.env.task = TaskKind::kCartPole;
  const TrainOptions back = TrainOptions::FromJson(o.ToJson());
  EXPECT_EQ(back.ToJson(), o.ToJson());
  // A run.json from before the estimator rename still resumes.
  EXPECT_EQ(TrainOptions::FromJson(R"({"temperature": {"window": "full"}})").temperature.window,
            rl::FrictionWindow::kReferenceCode);
  std::string why;
  o.eval_every = 1500;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("1500"), std::string::npos);
  rl::TemperatureOptions t;
  ParseTemperature("const:0.05", &t);
  EXPECT_EQ(t.mode, rl::TemperatureSchedule::kConstant);
  EXPECT_DOUBLE_EQ(t.alpha0, 0.05);
  EXPECT_THROW(ParseTemperature("const:x", &t), Error);
  EXPECT_THROW(ParseTemperature("warm", &t), Error);
  TrainOptions fresh;
  fresh.run_dir = TempDir("exists");
  std::filesystem::create_directories(fresh.run_dir);
  std::ofstream(fresh.run_dir + "/run.json") << "{}";
  EXPECT_THROW(Train(fresh), Error);
  std::filesystem::remove_all(fresh.run_dir);
}

struct LearningCase {
  const char* name;
  TaskKind task;
  const char* temperature;
  int64_t steps;
  double threshold;  // the best evaluation must reach it
};

class Learning : public ::testing::TestWithParam<LearningCase> {};

TEST_P(Learning, ReachesStatedReturn) {
  const LearningCase& c = GetParam();
  TrainOptions o;
  o.env.task = c.task;
  ParseTemperature(c.temperature, &o.temperature);
  o.temperature.eta = 1e-5;
  o.temperature.recency = 2000;
  o.temperature.window = rl::FrictionWindow::kSokal;
  o.agent.hidden = {64, 64};
  o.batch = 128;
  o.steps = c.steps;
  o.warmup = 1000;
  o.buffer = c.steps;
  o.log_every = 1000;
  o.eval_every = 1000;
  o.eval_episodes = 3;
  o.checkpoint_every = c.steps;
  o.seed = 1;
  o.run_dir = TempDir(c.name);
  o.progress = false;
  const TrainSummary s = Train(o);
  double best = -1e300;
  for (const auto& row : ReadCsv(o.run_dir + "/log.csv"))
    if (row[0] != "step" && row[1] != "nan") best = std::max(best, std::stod(row[1]));
  const auto rows = ReadCsv(o.run_dir + "/log.csv");
  const double first = std::stod(rows[1][1]);  // after the random warm-up
  std::filesystem::remove_all(o.run_dir);
  std::printf("[ learning ] %s: best eval return %.1f within %lld steps (first, after warm-up: %.1f; threshold %.1f)\n",
              c.name, best, static_cast<long long>(c.steps), first, c.threshold);
  EXPECT_GE(best, c.threshold) << c.name << ": best eval " << best << " (first " << first << "), " << s.Brief();
  EXPECT_LT(first, c.threshold) << "the task is solved by the random warm-up policy: the test proves nothing";
}

INSTANTIATE_TEST_SUITE_P(SmallTasks, Learning,
                         ::testing::Values(LearningCase{"pendulum_auto", TaskKind::kPendulum, "auto", 10000, -600},
                                           LearningCase{"pendulum_const", TaskKind::kPendulum, "const:0.05", 10000,
                                                        -600},
                                           LearningCase{"pendulum_mew", TaskKind::kPendulum, "mew", 10000, -600},
                                           LearningCase{"cartpole_auto", TaskKind::kCartPole, "auto", 8000, 50},
                                           LearningCase{"cartpole_const", TaskKind::kCartPole, "const:0.05", 8000, 50},
                                           LearningCase{"cartpole_mew", TaskKind::kCartPole, "mew", 8000, 50}),
                         [](const ::testing::TestParamInfo<LearningCase>& p) { return std::string(p.param.name); });

}  // namespace
