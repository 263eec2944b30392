#include "taskgeo/asac/replay.h"

#include <cstring>

#include "taskgeo/core/error.h"

namespace taskgeo::asac {
namespace {

void Put(float* dst, const float* src, int n) { std::memcpy(dst, src, sizeof(float) * static_cast<size_t>(n)); }

template <typename T>
void AppendPod(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

ReplayBuffer::ReplayBuffer(int64_t capacity, int obs_dim, int act_dim)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim) {
  Require(capacity > 0, "replay capacity " + std::to_string(capacity) + " is not positive");
  Require(obs_dim > 0 && act_dim > 0,
          "replay dimensions " + std::to_string(obs_dim) + "x" + std::to_string(act_dim) + " are not positive");
}

void ReplayBuffer::Add(const float* obs, const float* action, float reward, const float* next_obs, bool done) {
  if (size_ < capacity_) {
    // Grow geometrically up to capacity: memory follows use.
    const size_t rows = static_cast<size_t>(size_ + 1);
    if (reward_.size() < rows) {
      const size_t grown = std::min(static_cast<size_t>(capacity_), std::max<size_t>(1024, 2 * reward_.size()));
      obs_.resize(grown * static_cast<size_t>(obs_dim_));
      next_obs_.resize(grown * static_cast<size_t>(obs_dim_));
      action_.resize(grown * static_cast<size_t>(act_dim_));
      reward_.resize(grown);
      done_.resize(grown);
    }
  }
  const size_t i = static_cast<size_t>(next_);
  Put(&obs_[i * static_cast<size_t>(obs_dim_)], obs, obs_dim_);
  Put(&next_obs_[i * static_cast<size_t>(obs_dim_)], next_obs, obs_dim_);
  Put(&action_[i * static_cast<size_t>(act_dim_)], action, act_dim_);
  reward_[i] = reward;
  done_[i] = done ? 1.0f : 0.0f;
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::Sample(int64_t batch, std::mt19937_64& rng, ReplayBatch* out) const {
  Require(size_ > 0, "cannot sample from an empty replay buffer");
  Require(batch > 0, "batch size " + std::to_string(batch) + " is not positive");
  out->size = batch;
  out->obs.resize(static_cast<size_t>(batch * obs_dim_));
  out->next_obs.resize(static_cast<size_t>(batch * obs_dim_));
  out->action.resize(static_cast<size_t>(batch * act_dim_));
  out->reward.resize(static_cast<size_t>(batch));
  out->done.resize(static_cast<size_t>(batch));
  std::uniform_int_distribution<int64_t> pick(0, size_ - 1);
  for (int64_t b = 0; b < batch; ++b) {
    const size_t i = static_cast<size_t>(pick(rng)), k = static_cast<size_t>(b);
    Put(&out->obs[k * obs_dim_], &obs_[i * obs_dim_], obs_dim_);
    Put(&out->next_obs[k * obs_dim_], &next_obs_[i * obs_dim_], obs_dim_);
    Put(&out->action[k * act_dim_], &action_[i * act_dim_], act_dim_);
    out->reward[k] = reward_[i];
    out->done[k] = done_[i];
  }
}

void ReplayBuffer::Get(int64_t i, ReplayBatch* out) const {
  Require(i >= 0 && i < size_, "replay index " + std::to_string(i) + " is outside [0, " + std::to_string(size_) + ")");
  const size_t k = static_cast<size_t>(i);
  out->size = 1;
  out->obs.assign(&obs_[k * obs_dim_], &obs_[(k + 1) * obs_dim_]);
  out->next_obs.assign(&next_obs_[k * obs_dim_], &next_obs_[(k + 1) * obs_dim_]);
  out->action.assign(&action_[k * act_dim_], &action_[(k + 1) * act_dim_]);
  out->reward.assign(1, reward_[k]);
  out->done.assign(1, done_[k]);
}

std::string ReplayBuffer::Save() const {
  std::string out;
  AppendPod(&out, capacity_);
  AppendPod(&out, obs_dim_);
  AppendPod(&out, act_dim_);
  AppendPod(&out, size_);
  AppendPod(&out, next_);
  const size_t n = static_cast<size_t>(size_);
  auto put = [&](const std::vector<float>& v, size_t row) {
    out.append(reinterpret_cast<const char*>(v.data()), sizeof(float) * n * row);
  };
  put(obs_, obs_dim_);
  put(next_obs_, obs_dim_);
  put(action_, act_dim_);
  put(reward_, 1);
  put(done_, 1);
  return out;
}

void ReplayBuffer::Load(const std::string& bytes) {
  size_t pos = 0;
  auto get = [&](void* dst, size_t n) {
    Require(pos + n <= bytes.size(), "replay buffer state is truncated");
    std::memcpy(dst, bytes.data() + pos, n);
    pos += n;
  };
  int64_t capacity = 0, size = 0, next = 0;
  int obs_dim = 0, act_dim = 0;
  get(&capacity, sizeof(capacity));
  get(&obs_dim, sizeof(obs_dim));
  get(&act_dim, sizeof(act_dim));
  get(&size, sizeof(size));
  get(&next, sizeof(next));
  Require(capacity == capacity_ && obs_dim == obs_dim_ && act_dim == act_dim_,
          "replay buffer state is for capacity " + std::to_string(capacity) + " and dimensions " +
              std::to_string(obs_dim) + "x" + std::to_string(act_dim) + ", this buffer is " +
              std::to_string(capacity_) + ", " + std::to_string(obs_dim_) + "x" + std::to_string(act_dim_));
  Require(size >= 0 && size <= capacity && next >= 0 && next < capacity, "replay buffer state is corrupt");
  const size_t n = static_cast<size_t>(size);
  obs_.resize(n * obs_dim_);
  next_obs_.resize(n * obs_dim_);
  action_.resize(n * act_dim_);
  reward_.resize(n);
  done_.resize(n);
  get(obs_.data(), sizeof(float) * n * obs_dim_);
  get(next_obs_.data(), sizeof(float) * n * obs_dim_);
  get(action_.data(), sizeof(float) * n * act_dim_);
  get(reward_.data(), sizeof(float) * n);
  get(done_.data(), sizeof(float) * n);
  Require(pos == bytes.size(), "replay buffer state has trailing bytes");
  size_ = size;
  next_ = next;
}

}  // namespace taskgeo::asac
