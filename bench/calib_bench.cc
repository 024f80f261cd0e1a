// The bundle method (calib/bundle.h) on one set of the paper's cuboid cell: six views, 104 ChArUco
// corners each for the reprojection and 252 lifted marker corners each for the depth (issue 9:
// at most 100 ms per set of ~1,000 corners on one core). Ceres runs single-threaded.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/target/board.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {
namespace {

Rigid3d Perturbation(double sigma_m, double sigma_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  const Eigen::Vector3d r =
      DegToRad(sigma_deg) * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  const Eigen::Vector3d t = sigma_m * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r.normalized())), t);
}

// One noisy set: corner noise 0.1 px, depth noise 1.5 mm at 1 m and a 0.3 % scale error, the
// simulator's rig build, hand-eye and robot errors, PnP starts off by millimetres. With several
// `placements`: a cell of fixed cameras without a robot (bundle-sets), the rig moved by ~2 cm and
// ~5 deg per axis between them, camera 0 the known origin.
struct NoisySet {
  RigSpec rig = PaperCuboidRig();
  Rigid3d tcp_from_cam =
      Rigid3d::FromTranslationEulerXyzDeg({-0.05, -0.044, 0.078}, 90.9, 1.2, 0.5);
  std::vector<BundleView> views;

  explicit NoisySet(int placements = 1) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> normal(0, 1);
    RigSpec built = rig;
    for (size_t b = 1; b < built.boards.size(); ++b) {
      built.boards[b].rig_from_board =
          built.boards[b].rig_from_board * Perturbation(0.0006, 0.12, rng);
    }
    const Rigid3d base_from_rig = Rigid3d::FromTranslationEulerXyzDeg({1.3, -0.1, 1.0}, -90, 0, 3);
    const Rigid3d handeye = tcp_from_cam * Perturbation(0.0004, 0.03, rng);
    Intrinsics intrinsics;
    intrinsics.width = 1280;
    intrinsics.height = 720;
    intrinsics.fx = intrinsics.fy = 920;
    intrinsics.cx = 640;
    intrinsics.cy = 360;
    for (int placement = 0; placement < placements; ++placement) {
      const Rigid3d base_from_placed_rig =
          placement == 0 ? base_from_rig : base_from_rig * Perturbation(0.02, 5, rng);
      AddViews(built, base_from_rig, base_from_placed_rig, handeye, intrinsics, placement,
               placements > 1, rng);
    }
  }

  void AddViews(const RigSpec& built, const Rigid3d& base_from_rig,
                const Rigid3d& base_from_placed_rig, const Rigid3d& handeye,
                const Intrinsics& intrinsics, int placement, bool fixed_cameras,
                std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0, 1);
    for (int camera = 0; camera < 6; ++camera) {
      const double sign = camera % 2 == 0 ? 1 : -1;
      const BoardSpec& board = built.boards[static_cast<size_t>(camera / 2)];
      const Rigid3d board_from_cam =
          Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.14, 0.09, 0)) *
          Rigid3d::FromTranslationEulerXyzDeg({0, 0, 0}, 8 * sign, 25 * sign, 3 * camera) *
          Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -1.0));
      const Rigid3d base_from_cam = base_from_rig * board.rig_from_board * board_from_cam;
      const Rigid3d cam_from_board =
          base_from_cam.Inverse() * base_from_placed_rig * board.rig_from_board;
      BundleView view;
      view.camera = camera;
      view.board = camera / 2;
      view.intrinsics = intrinsics;
      for (int id = 0; id < board.NumCharucoCorners(); ++id) {
        const Eigen::Vector3d in_board = CharucoCornerInBoard(board, id);
        view.pixels.push_back(intrinsics.Project(cam_from_board * in_board) +
                              0.1 * Eigen::Vector2d(normal(rng), normal(rng)));
        view.points_in_board.push_back(in_board);
      }
      for (int label = 0; label < board.EndMarkerId() * 4; ++label) {
        const Eigen::Vector3d p = cam_from_board * MarkerCornerInBoard(board, label);
        const double z = p.z() * 1.003 + 0.0015 * p.z() * p.z() * normal(rng);
        view.depth_points.push_back(p * (z / p.z()));
      }
      view.base_from_tcp = base_from_cam * handeye.Inverse() * Perturbation(0.00015, 0.015, rng);
      view.cam_from_board = cam_from_board * Perturbation(0.002, 0.1, rng);
      if (fixed_cameras) {
        view.placement = placement;
        view.unit = camera;
        view.base_from_tcp.reset();
        if (camera == 0) view.fixed_base_from_cam = base_from_cam;
      }
      views.push_back(view);
    }
  }
};

// range(0): 0 = reprojection and robot priors (the bundle method), 1 = with depth and its scale
// (bundle-depth); range(1): 1 = with the covariance (the pipeline's setting), 0 = without. The
// pipeline's options otherwise: rig refined, hand-eye estimated.
void BM_BundleAdjustSet(benchmark::State& state) {
  const NoisySet set;
  BundleOptions options;
  options.refine_rig = true;
  options.use_depth = state.range(0) == 1;
  options.estimate_depth_scale = options.use_depth;
  options.compute_covariance = state.range(1) == 1;
  size_t residuals = 0;
  int passes = 0, iterations = 0;
  for (auto _ : state) {
    const BundleResult result =
        BundleAdjustSet(set.views, set.rig, set.tcp_from_cam, std::nullopt, options);
    if (!result.summary.success) state.SkipWithError(result.summary.message.c_str());
    residuals = static_cast<size_t>(result.summary.residuals);
    passes = result.summary.passes;
    iterations = result.summary.iterations;
    benchmark::DoNotOptimize(result);
  }
  state.counters["residuals"] = static_cast<double>(residuals);
  state.counters["passes"] = passes;
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_BundleAdjustSet)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond);

// bundle-sets: one bundle over range(0) placements of the rig before six fixed cameras (the
// pipeline's options for it: rig refined, no robot, camera 0 held; with the covariance).
// range(1): 1 = with depth and each camera's scale (bundle-sets-depth), 2 = with each camera's
// colour fx, fy, cx, cy (bundle-sets-intrinsics).
void BM_BundleFixedCameras(benchmark::State& state) {
  const NoisySet cell(static_cast<int>(state.range(0)));
  BundleOptions options;
  options.refine_rig = true;
  options.use_tcp_priors = false;
  options.estimate_tcp_from_cam = false;
  options.use_depth = state.range(1) == 1;
  options.estimate_depth_scale = options.use_depth;
  options.estimate_intrinsics = state.range(1) == 2;
  size_t residuals = 0;
  for (auto _ : state) {
    const BundleResult result =
        BundleAdjustSet(cell.views, cell.rig, std::nullopt, std::nullopt, options);
    if (!result.summary.success) state.SkipWithError(result.summary.message.c_str());
    residuals = static_cast<size_t>(result.summary.residuals);
    benchmark::DoNotOptimize(result);
  }
  state.counters["residuals"] = static_cast<double>(residuals);
}
BENCHMARK(BM_BundleFixedCameras)
    ->Args({5, 0})
    ->Args({20, 0})
    ->Args({20, 1})
    ->Args({20, 2})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rgbdcal
