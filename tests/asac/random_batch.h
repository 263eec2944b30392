#pragma once
// A replay batch of standard normal observations and tanh-squashed normal
// actions with one reward everywhere and no terminal transitions, for the
// agent tests.
#include <cmath>
#include <cstdint>
#include <random>

#include "taskgeo/asac/replay.h"

namespace taskgeo::asac::test_support {

inline ReplayBatch RandomBatch(int64_t size, int obs_dim, int act_dim, uint64_t seed, float reward) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  ReplayBatch b;
  b.size = size;
  for (int64_t i = 0; i < size * obs_dim; ++i) b.obs.push_back(n(rng));
  for (int64_t i = 0; i < size * obs_dim; ++i) b.next_obs.push_back(n(rng));
  for (int64_t i = 0; i < size * act_dim; ++i) b.action.push_back(std::tanh(n(rng)));
  b.reward.assign(static_cast<size_t>(size), reward);
  b.done.assign(static_cast<size_t>(size), 0.0f);
  return b;
}

}  // namespace taskgeo::asac::test_support
