// The replay ring (wrap-around, sampling, save/load) and how a step's
// transition is stored: ASAC's non-terminal fall into the next episode.
#include <gtest/gtest.h>

#include "taskgeo/asac/replay.h"
#include "taskgeo/asac/train.h"
#include "taskgeo/core/error.h"

namespace {

using namespace taskgeo::asac;

void AddNumbered(ReplayBuffer* r, int k) {
  const float obs[2] = {float(k), float(-k)}, next[2] = {float(k + 1), float(-k - 1)}, act[1] = {0.5f * float(k)};
  r->Add(obs, act, float(10 * k), next, k % 2 == 1);
}

TEST(Replay, WrapsAroundOverwritingTheOldest) {
  ReplayBuffer r(3, 2, 1);
  for (int k = 0; k < 5; ++k) AddNumbered(&r, k);
  EXPECT_EQ(r.size(), 3);
  EXPECT_EQ(r.next_index(), 5 % 3);
  // Slots hold 3, 4, 2 (0 and 1 overwritten).
  ReplayBatch t;
  const int expected[3] = {3, 4, 2};
  for (int i = 0; i < 3; ++i) {
    r.Get(i, &t);
    const int k = expected[i];
    EXPECT_EQ(t.obs, (std::vector<float>{float(k), float(-k)}));
    EXPECT_EQ(t.next_obs, (std::vector<float>{float(k + 1), float(-k - 1)}));
    EXPECT_EQ(t.action[0], 0.5f * float(k));
    EXPECT_EQ(t.reward[0], float(10 * k));
    EXPECT_EQ(t.done[0], k % 2 == 1 ? 1.0f : 0.0f);
  }
}

TEST(Replay, SamplesOnlyStoredTransitionsConsistently) {
  ReplayBuffer r(1000, 2, 1);
  for (int k = 0; k < 7; ++k) AddNumbered(&r, k);
  std::mt19937_64 rng(1);
  ReplayBatch b;
  r.Sample(500, rng, &b);
  std::vector<int> seen(7, 0);
  for (int i = 0; i < 500; ++i) {
    const int k = static_cast<int>(b.obs[2 * static_cast<size_t>(i)]);
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 7);
    ++seen[static_cast<size_t>(k)];
    EXPECT_EQ(b.reward[static_cast<size_t>(i)], float(10 * k));  // rows stay together
    EXPECT_EQ(b.next_obs[2 * static_cast<size_t>(i)], float(k + 1));
  }
  for (int c : seen) EXPECT_GT(c, 30);  // uniform: ~71 each
}

TEST(Replay, SaveLoadRoundTripAndGrowsAfterLoad) {
  ReplayBuffer a(5000, 2, 1);
  for (int k = 0; k < 1500; ++k) AddNumbered(&a, k);  // past the first growth step
  ReplayBuffer b(5000, 2, 1);
  b.Load(a.Save());
  EXPECT_EQ(b.size(), 1500);
  EXPECT_EQ(b.Save(), a.Save());
  AddNumbered(&a, 7);
  AddNumbered(&b, 7);
  EXPECT_EQ(b.Save(), a.Save());
  ReplayBuffer wrong(10, 2, 1);
  EXPECT_THROW(wrong.Load(a.Save()), taskgeo::Error);
  ReplayBuffer empty(10, 2, 1);
  std::mt19937_64 rng(0);
  ReplayBatch batch;
  EXPECT_THROW(empty.Sample(4, rng, &batch), taskgeo::Error);
}

TEST(StoreTransition, AsacFallLeadsNonTerminallyIntoNextEpisode) {
  const float obs[2] = {1, 1}, act[1] = {0.3f}, fallen[2] = {9, 9}, first[2] = {0, 0};
  StepResult fall;
  fall.reward = -100;
  fall.terminated = true;
  ReplayBuffer r(10, 2, 1);
  StoreTransition(&r, Variant::kAverageReward, obs, act, fall, fallen, first);
  ReplayBatch t;
  r.Get(0, &t);
  EXPECT_EQ(t.next_obs, (std::vector<float>{0, 0}));  // the next episode's first state
  EXPECT_EQ(t.done[0], 0.0f);                         // bootstrapped: no absorbing state
  EXPECT_EQ(t.reward[0], -100.0f);

  StoreTransition(&r, Variant::kDiscounted, obs, act, fall, fallen, first);
  r.Get(1, &t);
  EXPECT_EQ(t.next_obs, (std::vector<float>{9, 9}));  // SAC: terminal, value after it 0
  EXPECT_EQ(t.done[0], 1.0f);

  StepResult limit;
  limit.truncated = true;
  for (Variant v : {Variant::kAverageReward, Variant::kDiscounted}) {
    StoreTransition(&r, v, obs, act, limit, fallen, first);
    r.Get(r.size() - 1, &t);
    EXPECT_EQ(t.next_obs, (std::vector<float>{9, 9})) << ToString(v);  // a time limit is not a fall
    EXPECT_EQ(t.done[0], 0.0f);
  }
}

}  // namespace
