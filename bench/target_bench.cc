// ChArUco detection per 1280x720 view (target/) against OpenCV's bare detectMarkers +
// interpolateCornersCharuco on the same image (the overhead target: <= 1.3x).
//
// The view: the paper's board at 1 m, 25 deg yaw, -10 deg pitch, rendered through D415 colour
// intrinsics with 0.7 px optical blur and 2 grey levels of noise (fixed seed). A hard view (1.3 m,
// 45 deg) shows what the sharpened second pass costs where it is needed.
// CPU times are the process's (OpenCV's detector runs parallel loops), so they compare fairly on
// a busy machine; wall times are shown too.
//   build/bin/rgbdcal_bench --benchmark_filter='Charuco|OpenCV_Detect' --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
// The figure is the median of BM_DetectCharuco over that of BM_OpenCV_DetectInterpolate.
// The bare baseline uses OpenCV's default parameters (smallest marker perimeter 0.03 of the image
// side, no recovery against the board, no sharpening), so it finds fewer markers and corners on
// the same image (the counters say how many).
#include <benchmark/benchmark.h>

#include "rgbdcal/target/aruco_adapter.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/target/synthetic_view.h"

namespace rgbdcal {
namespace {

cv::Mat View(double distance_m, double yaw_deg) {
  const BoardSpec board;
  const BoardPattern pattern(board);
  testing::RenderOptions render;
  render.blur_sigma_px = 0.7;
  render.noise_sigma = 2.0;
  render.seed = 7;
  return testing::RenderGray({{&pattern, testing::LookAtBoard(board, distance_m, yaw_deg, -10, 5)}},
                             testing::D415ColorIntrinsics(), render);
}

const cv::Mat& TypicalView() {
  static const cv::Mat view = View(1.0, 25);
  return view;
}

const cv::Mat& HardView() {
  static const cv::Mat view = View(1.3, 45);
  return view;
}

void RunDetector(benchmark::State& state, const cv::Mat& image, const DetectionOptions& options) {
  const BoardDetector detector(HandEyeBoardRig(), options);
  Detection detection;
  for (auto _ : state) {
    detection = detector.Detect(image);
    benchmark::DoNotOptimize(detection.markers.data());
  }
  state.counters["markers"] = static_cast<double>(detection.summary.boards[0].markers_found);
  state.counters["charuco"] = static_cast<double>(detection.summary.boards[0].charuco_corners);
}

void RunBare(benchmark::State& state, const cv::Mat& image) {
  const aruco_adapter::ArucoBoard board(BoardSpec{});
  int corners = 0;
  for (auto _ : state) {
    corners = aruco_adapter::BareDetectAndInterpolate(image, board);
    benchmark::DoNotOptimize(corners);
  }
  state.counters["charuco"] = corners;
}

// Our default: plain detection, refinement against the board, sharpened second pass only where
// markers are missing, point-symmetry ChArUco corners, marker corners from the board.
void BM_DetectCharuco(benchmark::State& state) { RunDetector(state, TypicalView(), {}); }
BENCHMARK(BM_DetectCharuco)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_OpenCV_DetectInterpolate(benchmark::State& state) { RunBare(state, TypicalView()); }
BENCHMARK(BM_OpenCV_DetectInterpolate)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// The paper's program: every image sharpened before detection.
void BM_DetectCharuco_SharpenAlways(benchmark::State& state) {
  DetectionOptions options;
  options.sharpen = SharpenMode::kAlways;
  RunDetector(state, TypicalView(), options);
}
BENCHMARK(BM_DetectCharuco_SharpenAlways)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// The per-corner refinements on every hardware thread instead of inline (DetectionOptions's
// num_threads says why inline is the default).
void BM_DetectCharuco_AllThreads(benchmark::State& state) {
  DetectionOptions options;
  options.num_threads = 0;
  RunDetector(state, TypicalView(), options);
}
BENCHMARK(BM_DetectCharuco_AllThreads)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// Without the check of every marker against its neighbours (DetectionOptions's
// max_marker_inconsistency_sides): what that check costs.
void BM_DetectCharuco_NoLayoutCheck(benchmark::State& state) {
  DetectionOptions options;
  options.max_marker_inconsistency_sides = 0;
  RunDetector(state, TypicalView(), options);
}
BENCHMARK(BM_DetectCharuco_NoLayoutCheck)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_DetectCharuco_HardView(benchmark::State& state) { RunDetector(state, HardView(), {}); }
BENCHMARK(BM_DetectCharuco_HardView)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_OpenCV_DetectInterpolate_HardView(benchmark::State& state) { RunBare(state, HardView()); }
BENCHMARK(BM_OpenCV_DetectInterpolate_HardView)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
}  // namespace rgbdcal
