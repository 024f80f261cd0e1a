// Progress reporting for long work: a one-line bar with counts, rate and ETA on stderr.
//
// The bar is drawn only when stderr is a terminal and progress is not disabled (the CLI's --quiet);
// otherwise the reporter is silent. Advance() is thread-safe and cheap: it redraws at most ~10
// times a second, so it can be called once per item from a ParallelFor.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace rgbdcal {

struct ProgressOptions {
  // false: never draw (the CLI's --quiet).
  bool enabled = true;
  // Draw even when the stream is not a terminal (tests).
  bool force = false;
  // Where to draw; stderr when null.
  std::FILE* stream = nullptr;
};

class Progress {
 public:
  Progress(std::string label, size_t total, ProgressOptions options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Marks `n` more items done.
  void Advance(size_t n = 1);
  // Draws the final state and ends the line. Called by the destructor if not called before.
  void Finish();

  size_t done() const { return done_.load(); }
  size_t total() const { return total_; }
  bool drawing() const { return drawing_; }

  // The bar text for `done` of `total` items after `elapsed_s` seconds, `width` characters of bar.
  // Exposed for tests.
  static std::string FormatLine(const std::string& label, size_t done, size_t total,
                                double elapsed_s, int width);

 private:
  void Draw(bool final);

  std::string label_;
  size_t total_;
  std::FILE* stream_;
  bool drawing_;
  std::atomic<size_t> done_{0};
  std::atomic<bool> finished_{false};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex draw_mutex_;
};

}  // namespace rgbdcal
