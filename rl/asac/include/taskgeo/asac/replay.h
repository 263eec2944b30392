#pragma once
// The replay buffer: a ring of transitions (s, a, r, s', done) in flat float
// arrays, grown as it fills (so a 1e6 capacity costs memory only once used),
// sampled uniformly with the caller's RNG so that a checkpoint captures all
// randomness. No libtorch: batches are plain row-major arrays.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace taskgeo::asac {

struct ReplayBatch {
  int64_t size = 0;
  std::vector<float> obs, action, reward, next_obs, done;  // size x dim, row-major
};

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t capacity, int obs_dim, int act_dim);  // throws Error on non-positive sizes

  // done = 1 only where the value after s' is not to be bootstrapped
  // (discounted SAC's terminal falls); ASAC stores every transition with 0.
  void Add(const float* obs, const float* action, float reward, const float* next_obs, bool done);
  // Uniform with replacement over the stored transitions; throws if empty.
  void Sample(int64_t batch, std::mt19937_64& rng, ReplayBatch* out) const;

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int64_t next_index() const { return next_; }  // where the next Add writes
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  // Transition i of the ring (0 <= i < size()), for tests and inspection.
  void Get(int64_t i, ReplayBatch* out) const;

  std::string Save() const;             // binary, only the stored part
  void Load(const std::string& bytes);  // throws Error on a size mismatch

 private:
  int64_t capacity_;
  int obs_dim_, act_dim_;
  int64_t size_ = 0, next_ = 0;
  std::vector<float> obs_, action_, reward_, next_obs_, done_;
};

}  // namespace taskgeo::asac
