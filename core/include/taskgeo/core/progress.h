#pragma once
// A progress bar on stderr, drawn only when stderr is a terminal so that logs
// and CI output stay clean. Thread-safe: workers call Advance().
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace taskgeo {

class ProgressBar {
 public:
  // enabled = false keeps it silent even on a terminal (a caller's option).
  ProgressBar(std::string label, int64_t total, bool enabled = true);
  ~ProgressBar();
  void Advance(int64_t n = 1);
  void Finish();

 private:
  void Draw(bool final_line);
  std::string label_;
  int64_t total_;
  std::atomic<int64_t> done_{0};
  bool enabled_;
  bool finished_ = false;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace taskgeo
