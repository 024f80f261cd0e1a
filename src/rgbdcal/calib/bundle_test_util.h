// The paper's cuboid cell as exact bundle observations, shared by the bundle tests.
#pragma once

#include <random>
#include <vector>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/target/board.h"

namespace rgbdcal::bundle_test {

inline Rigid3d Perturbation(double sigma_m, double sigma_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0, 1);
  const Eigen::Vector3d r(normal(rng), normal(rng), normal(rng));
  const Eigen::Vector3d t(normal(rng), normal(rng), normal(rng));
  return Rigid3d(QuaternionFromRotationVector(r * DegToRad(sigma_deg)), t * sigma_m);
}

// The paper's cuboid cell with exact observations: six views, two per face, ~1 m away.
struct Cell {
  RigSpec rig_true = PaperCuboidRig();
  RigSpec rig_nominal = PaperCuboidRig();
  Rigid3d tcp_from_cam =
      Rigid3d::FromTranslationEulerXyzDeg({-0.05, -0.044, 0.078}, 90.9, 1.2, 0.5);
  Rigid3d base_from_rig = Rigid3d::FromTranslationEulerXyzDeg({1.3, -0.1, 1.0}, -90, 0, 3);
  Intrinsics intrinsics;
  std::vector<Rigid3d> board_from_cam;
  std::vector<Rigid3d> base_from_cam;
  std::vector<Rigid3d> base_from_tcp_true;
  double depth_scale_true = 1;  // z_true = scale * z_measured + offset
  double depth_offset_true = 0;

  Cell() {
    intrinsics.width = 1280;
    intrinsics.height = 720;
    intrinsics.fx = 920;
    intrinsics.fy = 918;
    intrinsics.cx = 641.5;
    intrinsics.cy = 362.25;
    intrinsics.model = DistortionModel::kInverseBrownConrady;
    for (int camera = 0; camera < 6; ++camera) {
      // Looking at the board's centre from ~1 m, 15-35 deg off its normal.
      const double sign = camera % 2 == 0 ? 1 : -1;
      board_from_cam.push_back(
          Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.14, 0.09, 0)) *
          Rigid3d::FromTranslationEulerXyzDeg({0, 0, 0}, 8 * sign, 25 * sign, 3 * camera) *
          Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -1.0)));
    }
    Place();
  }

  // The true camera and TCP poses from the faces as built (rig_true).
  void Place() {
    base_from_cam.clear();
    base_from_tcp_true.clear();
    for (int camera = 0; camera < 6; ++camera) {
      const BoardSpec& board = rig_true.boards[static_cast<size_t>(camera / 2)];
      const Rigid3d cam =
          base_from_rig * board.rig_from_board * board_from_cam[static_cast<size_t>(camera)];
      base_from_cam.push_back(cam);
      base_from_tcp_true.push_back(cam * tcp_from_cam.Inverse());
    }
  }

  // A rig built off its CAD geometry: every board but the first off by a random error of these
  // per-axis sigmas; then the cell placed on it.
  void BuildOffCad(double sigma_m, double sigma_deg, std::mt19937_64& rng) {
    for (size_t b = 1; b < rig_true.boards.size(); ++b) {
      rig_true.boards[b].rig_from_board =
          rig_true.boards[b].rig_from_board * Perturbation(sigma_m, sigma_deg, rng);
    }
    Place();
  }

  // Exact observations of the true cell (robot poses `reported`, exact if empty).
  std::vector<BundleView> Views(const std::vector<Rigid3d>& reported = {}) const {
    std::vector<BundleView> views;
    for (int camera = 0; camera < 6; ++camera) {
      BundleView view;
      view.camera = camera;
      view.board = camera / 2;
      view.intrinsics = intrinsics;
      const BoardSpec& board = rig_true.boards[static_cast<size_t>(view.board)];
      const Rigid3d cam_from_board = base_from_cam[static_cast<size_t>(camera)].Inverse() *
                                     base_from_rig * board.rig_from_board;
      for (int id = 0; id < board.NumCharucoCorners(); ++id) {
        const Eigen::Vector3d in_board = CharucoCornerInBoard(board, id);
        view.pixels.push_back(intrinsics.Project(cam_from_board * in_board));
        view.points_in_board.push_back(in_board);
      }
      for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4; ++label) {
        const Eigen::Vector3d point = cam_from_board * MarkerCornerInBoard(board, label);
        const double z_measured = (point.z() - depth_offset_true) / depth_scale_true;
        view.depth_points.push_back(point * (z_measured / point.z()));
      }
      view.base_from_tcp = reported.empty() ? base_from_tcp_true[static_cast<size_t>(camera)]
                                            : reported[static_cast<size_t>(camera)];
      // A start off by a few millimetres (as PnP on noisy corners).
      std::mt19937_64 rng(static_cast<uint64_t>(camera) + 7);
      view.cam_from_board = cam_from_board * Perturbation(0.003, 0.3, rng);
      views.push_back(view);
    }
    return views;
  }
};

}  // namespace rgbdcal::bundle_test
