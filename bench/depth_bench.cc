// depth/ kernels on one 1280x720 D415-like frame, single thread, each next to a peer from OpenCV
// (contrib) or Open3D doing comparable work (issue 5). Every figure is per frame.
//
// The frame: boxes in front of a tilted wall at 0.6-1.5 m, D415 noise (0.08 px subpixel), the
// D415 colour camera ~15 mm to the side and rotated by ~0.5 degrees
// (src/rgbdcal/depth/test_scene.h).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/rgbd/depth.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

// Open3D: the specific headers only (open3d/Open3D.h costs seconds per translation unit).
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/PointCloud.h>

#include <cstring>
#include <memory>

#include "rgbdcal/depth/align.h"
#include "rgbdcal/depth/disparity.h"
#include "rgbdcal/depth/filter_chain.h"
#include "rgbdcal/depth/point_cloud.h"
#include "rgbdcal/depth/sharpen.h"
#include "rgbdcal/depth/spatial_filter.h"
#include "rgbdcal/depth/temporal_filter.h"
#include "rgbdcal/depth/test_scene.h"

namespace rgbdcal {
namespace {

struct Frame {
  RgbdGeometry geometry;
  DepthImage depth;
  DepthImage depth_next;  // a second noise draw, for sequences
  DisparityImage disparity;
  ColorImage color;
};

const Frame& D415Frame() {
  static const Frame* frame = [] {
    auto* f = new Frame;
    f->geometry = depth_test::D415Geometry();
    const depth_test::Scene scene = depth_test::BoxesScene();
    depth_test::RenderOptions render;
    render.subpixel_noise_px = 0.08;
    f->depth = depth_test::RenderDepth(scene, f->geometry.depth_intrinsics, Rigid3d(), render);
    render.seed = 2;
    f->depth_next = depth_test::RenderDepth(scene, f->geometry.depth_intrinsics, Rigid3d(), render);
    f->disparity =
        DepthToDisparity(f->depth, depth_test::kD415BaselineM, f->geometry.depth_intrinsics.fx);
    f->color = depth_test::PatternColor(1280, 720);
    return f;
  }();
  return *frame;
}

cv::Matx33d CameraMatrix(const Intrinsics& intrinsics) {
  return cv::Matx33d(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1);
}

void SetPixelsPerFrame(benchmark::State& state) {
  state.SetItemsProcessed(state.iterations() * 1280 * 720);
}

// --- Align depth to colour -----------------------------------------------------------------------

void BM_AlignDepthToColor(benchmark::State& state) {
  const Frame& frame = D415Frame();
  DepthAligner aligner;
  DepthImage aligned;
  for (auto _ : state) {
    aligner.AlignDepthToColor(frame.depth, frame.geometry, &aligned);
    benchmark::DoNotOptimize(aligned.data.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_AlignDepthToColor)->Unit(benchmark::kMillisecond);

// cv::rgbd::registerDepth: re-projects every depth pixel into the colour camera with a z-buffer
// (Arg 0: one target pixel per point, its default and the measurement; Arg 1:
// depthDilation, a 2x2 splat like our footprint rectangles).
void BM_OpenCV_RegisterDepth(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frame& frame = D415Frame();
  const cv::Matx33d depth_k = CameraMatrix(frame.geometry.depth_intrinsics);
  const cv::Matx33d color_k = CameraMatrix(frame.geometry.color_intrinsics);
  const Eigen::Matrix4d rt = frame.geometry.color_from_depth.ToMatrix();
  cv::Matx44d color_from_depth;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) color_from_depth(r, c) = rt(r, c);
  }
  const cv::Mat no_distortion = cv::Mat::zeros(1, 5, CV_64F);
  cv::Mat registered;
  for (auto _ : state) {
    cv::rgbd::registerDepth(depth_k, color_k, no_distortion, color_from_depth, frame.depth.data,
                            cv::Size(1280, 720), registered, state.range(0) != 0);
    benchmark::DoNotOptimize(registered.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_OpenCV_RegisterDepth)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_AlignColorToDepth(benchmark::State& state) {
  const Frame& frame = D415Frame();
  DepthAligner aligner;
  ColorImage aligned;
  for (auto _ : state) {
    aligner.AlignColorToDepth(frame.color, frame.depth, frame.geometry, &aligned);
    benchmark::DoNotOptimize(aligned.data.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_AlignColorToDepth)->Unit(benchmark::kMillisecond);

// --- Spatial filter
// --------------------------------------------------------------------------------

// The viewer's settings (alpha 0.5, delta 20, magnitude 2) on disparity. The filter works in place,
// so each frame starts with a copy of the input (included: it is what a non-destructive call
// costs).
void BM_SpatialFilter(benchmark::State& state) {
  const Frame& frame = D415Frame();
  SpatialFilterOptions options;
  options.magnitude = 2;
  DisparityImage work = frame.disparity.Clone();
  for (auto _ : state) {
    frame.disparity.data.copyTo(work.data);
    SpatialFilter(options, &work);
    benchmark::DoNotOptimize(work.data.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_SpatialFilter)->Unit(benchmark::kMillisecond);

// Gastal & Oliveira's domain transform in recursive mode, 2 iterations, on the same disparity
// image as its own guide (sigma_spatial 10 px, sigma_color 20 disparity units).
void BM_OpenCV_DtFilter(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frame& frame = D415Frame();
  cv::Mat out;
  for (auto _ : state) {
    cv::ximgproc::dtFilter(frame.disparity.data, frame.disparity.data, out, 10.0, 20.0,
                           cv::ximgproc::DTF_RF, 2);
    benchmark::DoNotOptimize(out.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_OpenCV_DtFilter)->Unit(benchmark::kMillisecond);

// --- Temporal filter
// -------------------------------------------------------------------------------

// Both temporal benchmarks measure the steady state of a static scene, the filter's use case: the
// same 1280x720 float disparity frame comes in again and again, and the state (ours: last values
// and histories; the peer's: its accumulator) exists and is warm before the timing starts. The
// kernels are branch-free, so their cost does not depend on the values. Ours filters the frame in
// place (its API), reading and writing it; the peer reads it and updates its accumulator.
//
// The default settings (0.4, 20, persistence 3) on disparity. Arg: the kernel (0 = the best this
// CPU supports, 1 portable, 2 AVX2, 3 AVX-512); the label names the one that ran.
void BM_TemporalFilter(benchmark::State& state) {
  const auto kernel = static_cast<internal::TemporalKernel>(state.range(0));
  if (!internal::TemporalKernelSupported(kernel)) {
    state.SkipWithError("kernel not supported on this CPU");
    return;
  }
  internal::ForceTemporalKernel(kernel);
  const Frame& frame = D415Frame();
  TemporalFilter filter;
  DisparityImage work = frame.disparity.Clone();
  filter.Apply(&work);  // allocates the state: not part of a frame's cost
  for (auto _ : state) {
    filter.Apply(&work);
    benchmark::DoNotOptimize(work.data.data);
  }
  SetPixelsPerFrame(state);
  const char* names[] = {"best", "portable", "avx2", "avx512"};
  state.SetLabel(names[static_cast<int>(internal::ActiveTemporalKernel())]);
  internal::ForceTemporalKernel(internal::TemporalKernel::kBest);
}
BENCHMARK(BM_TemporalFilter)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// A plain running average of float frames, acc = 0.6 acc + 0.4 frame: the least work a per-pixel
// temporal filter can do, on the same frame.
void BM_OpenCV_AccumulateWeighted(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frame& frame = D415Frame();
  cv::Mat accumulator = frame.disparity.data.clone();
  cv::accumulateWeighted(frame.disparity.data, accumulator, 0.4);  // as ours: warm
  for (auto _ : state) {
    cv::accumulateWeighted(frame.disparity.data, accumulator, 0.4);
    benchmark::DoNotOptimize(accumulator.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_OpenCV_AccumulateWeighted)->Unit(benchmark::kMillisecond);

// --- Deprojection
// ----------------------------------------------------------------------------------

// Every pixel with data into a cloud whose buffers are reused from frame to frame.
void BM_Deproject(benchmark::State& state) {
  const Frame& frame = D415Frame();
  PointCloud cloud;
  for (auto _ : state) {
    DeprojectDepth(frame.depth, frame.geometry.depth_intrinsics, DeprojectOptions(), &cloud);
    benchmark::DoNotOptimize(cloud.points_m.data());
  }
  SetPixelsPerFrame(state);
  state.counters["points"] = static_cast<double>(cloud.size());
}
BENCHMARK(BM_Deproject)->Unit(benchmark::kMillisecond);

// open3d::geometry::PointCloud::CreateFromDepthImage on the same Z16 image (copied into an Open3D
// image once, outside the loop), OpenMP pinned to one thread.
void BM_Open3D_CreateFromDepth(benchmark::State& state) {
  omp_set_num_threads(1);
  const Frame& frame = D415Frame();
  const Intrinsics& k = frame.geometry.depth_intrinsics;
  open3d::geometry::Image image;
  image.Prepare(k.width, k.height, 1, 2);
  for (int v = 0; v < k.height; ++v) {
    std::memcpy(image.data_.data() + static_cast<size_t>(v) * k.width * 2,
                frame.depth.data.ptr<uint16_t>(v), static_cast<size_t>(k.width) * 2);
  }
  const open3d::camera::PinholeCameraIntrinsic intrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy);
  size_t points = 0;
  for (auto _ : state) {
    const std::shared_ptr<open3d::geometry::PointCloud> cloud =
        open3d::geometry::PointCloud::CreateFromDepthImage(image, intrinsic);
    points = cloud->points_.size();
    benchmark::DoNotOptimize(cloud->points_.data());
  }
  SetPixelsPerFrame(state);
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_Open3D_CreateFromDepth)->Unit(benchmark::kMillisecond);

// --- The paper's whole preset
// ----------------------------------------------------------------------

// Depth -> disparity -> spatial (0.4, 4, 3, 1) -> temporal (0.1, 20, 3) -> depth, per frame of a
// sequence alternating two noise draws.
void BM_PaperChain(benchmark::State& state) {
  const Frame& frame = D415Frame();
  DepthFilterChain chain(DepthFilterChainOptions::Paper());
  DepthImage out;
  bool next = false;
  for (auto _ : state) {
    chain.Process(next ? frame.depth_next : frame.depth, frame.geometry.depth_intrinsics,
                  depth_test::kD415BaselineM, &out);
    next = !next;
    benchmark::DoNotOptimize(out.data.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_PaperChain)->Unit(benchmark::kMillisecond);

void BM_SharpenColor(benchmark::State& state) {
  const Frame& frame = D415Frame();
  ColorImage sharpened;
  for (auto _ : state) {
    SharpenColor(frame.color, &sharpened);
    benchmark::DoNotOptimize(sharpened.data.data);
  }
  SetPixelsPerFrame(state);
}
BENCHMARK(BM_SharpenColor)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rgbdcal
