// Geometry and camera kernels on the hot paths of deprojection and pose estimation.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "rgbdcal/geometry/align_points.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-0.5, 0.5);
  std::vector<Eigen::Vector3d> points(n);
  for (auto& p : points) p = Eigen::Vector3d(uniform(rng), uniform(rng), 1.0 + uniform(rng));
  return points;
}

// A whole frame's worth of points through one transform: the cost of moving a 1280x720 cloud.
void BM_Rigid3dTransformPoints(benchmark::State& state) {
  const std::vector<Eigen::Vector3d> points = RandomPoints(1280 * 720, 1);
  const Rigid3d base_from_cam =
      Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.1, 0.2, 0.3), 10, 20, 30);
  std::vector<Eigen::Vector3d> out(points.size());
  for (auto _ : state) {
    for (size_t i = 0; i < points.size(); ++i) out[i] = base_from_cam * points[i];
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(points.size()));
}
BENCHMARK(BM_Rigid3dTransformPoints)->Unit(benchmark::kMillisecond);

// Kabsch on the ~200 labelled corners of one board view.
void BM_AlignPoints(benchmark::State& state) {
  const std::vector<Eigen::Vector3d> source = RandomPoints(static_cast<size_t>(state.range(0)), 2);
  const Rigid3d truth = Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(1, 2, 3), 5, 6, 7);
  std::vector<Eigen::Vector3d> target;
  for (const auto& p : source) target.push_back(truth * p);
  for (auto _ : state) benchmark::DoNotOptimize(AlignPoints(source, target));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_AlignPoints)->Arg(252)->Arg(10000);

// Deprojection of every pixel of a 1280x720 image, pinhole vs. a distorted lens (Newton inverse):
// 0 none, 1 inverse Brown-Conrady (a D415-sized lens), 2 a rational lens of an Azure Kinect's size,
// 3 a strong rational pincushion (k4 = -3) whose outer pixels need the bisection restart.
void BM_IntrinsicsDeprojectImage(benchmark::State& state) {
  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = intrinsics.fy = 920;
  intrinsics.cx = 640;
  intrinsics.cy = 360;
  const char* label = "none";
  switch (state.range(0)) {
    case 1:
      intrinsics.model = DistortionModel::kInverseBrownConrady;
      intrinsics.coeffs = {0.12, -0.25, 0.0012, -0.0008, 0.09};
      label = "inverse_brown_conrady";
      break;
    case 2:
      intrinsics.model = DistortionModel::kRationalPolynomial;
      intrinsics.coeffs = {0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748};
      label = "rational_polynomial";
      break;
    case 3:
      intrinsics.model = DistortionModel::kRationalPolynomial;
      intrinsics.coeffs = {0, 0, 0, 0, 0, -3, 0, 0};
      label = "rational_pincushion";
      break;
  }
  for (auto _ : state) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int v = 0; v < intrinsics.height; ++v) {
      for (int u = 0; u < intrinsics.width; ++u) sum += intrinsics.Deproject({u, v}, 1.0);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * 1280 * 720);
  state.SetLabel(label);
}
BENCHMARK(BM_IntrinsicsDeprojectImage)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rgbdcal
