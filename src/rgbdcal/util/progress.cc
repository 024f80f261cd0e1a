#include "rgbdcal/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace rgbdcal {
namespace {

std::string FormatSeconds(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600) {
    std::snprintf(text, sizeof(text), "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(text, sizeof(text), "%02ld:%02ld", s / 60, s % 60);
  }
  return text;
}

}  // namespace

Progress::Progress(std::string label, size_t total, ProgressOptions options)
    : label_(std::move(label)),
      total_(total),
      stream_(options.stream ? options.stream : stderr),
      drawing_(options.enabled && (options.force || ::isatty(::fileno(stream_)) == 1)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  if (drawing_) Draw(false);
}

Progress::~Progress() { Finish(); }

void Progress::Advance(size_t n) {
  done_.fetch_add(n);
  if (!drawing_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(false);
}

void Progress::Finish() {
  if (finished_.exchange(true)) return;
  if (!drawing_) return;
  std::lock_guard<std::mutex> lock(draw_mutex_);
  Draw(true);
}

void Progress::Draw(bool final) {
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string line = FormatLine(label_, done_.load(), total_, elapsed_s, 30);
  std::fprintf(stream_, "\r%s\033[K%s", line.c_str(), final ? "\n" : "");
  std::fflush(stream_);
}

std::string Progress::FormatLine(const std::string& label, size_t done, size_t total,
                                 double elapsed_s, int width) {
  const double fraction =
      total == 0 ? 1.0 : std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
  const int filled = static_cast<int>(fraction * width);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(static_cast<size_t>(width), '.');
  // ETA from the mean rate so far; unknown until the first item is done.
  const double eta_s = done == 0 ? -1.0 : elapsed_s * (1.0 - fraction) / fraction;
  char counts[96];
  std::snprintf(counts, sizeof(counts), " %zu/%zu %3.0f%% elapsed %s eta %s", done, total,
                100.0 * fraction, FormatSeconds(elapsed_s).c_str(),
                done >= total ? "00:00" : FormatSeconds(eta_s).c_str());
  return label + " [" + bar + "]" + counts;
}

}  // namespace rgbdcal
