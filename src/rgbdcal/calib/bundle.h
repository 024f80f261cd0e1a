// Joint refinement of one set's camera poses over all its views (beyond the paper: it places each
// view by one source at a time), with Ceres.
//
// Frames: base (robot base), tcp (tool flange), cam (colour camera, x right, y down, z forward),
// rig (the rig file's frame), board (a rig board's frame, target/board.h). Metres and radians.
//
// Unknowns: base_from_cam of every camera and base_from_rig of every placement of the rig (it
// stands still during a set: one placement per set, several when fixed cameras see it moved);
// optionally tcp_from_cam (one hand-eye for all views), the rig_from_board of every board but the
// first (the first board fixes the rig frame), a depth correction per camera unit,
//   z_true = scale * z_measured + offset   (applied along the pixel's ray),
// and the colour camera's pinhole part (fx, fy, cx, cy) per unit, the lens held as recorded.
// Observations:
//  - reprojection: every ChArUco corner of the view's board, in pixels (undistorted once with the
//    view's lens model and compared in normalised coordinates scaled by fx, fy), robust loss;
//  - depth (optional): every lifted marker corner (depth-aligned, colour camera frame) against the
//    plane z = 0 of its board, in units of the D415 depth noise sigma(z) = sigma_1m * z^2, robust;
//  - TCP chain (optional): base_from_cam_i = base_from_tcp_i * E_i * tcp_from_cam with E_i a
//    robot pose error of the stated per-axis sigmas (the arm's absolute accuracy, repeating per
//    pose), and tcp_from_cam = nominal * F with F of the hand-eye calibration's sigmas;
//  - rig (when refined): rig_from_board = nominal * G_b, G_b of the build tolerance's sigmas;
//  - intrinsics (when estimated): the recorded ones, within the factory calibration's stated
//    sigmas. The corners then reproject through the estimated pinhole and the recorded lens. The
//    lifted corners stay as lifted: depth aligned to colour through the recorded intrinsics holds,
//    at a pixel, the depth where the recorded intrinsics' ray meets the surface, so the point
//    lifted along that ray lies on the board whichever intrinsics are right.
// Without the TCP chain nothing ties the set to the base frame but a view whose pose is known
// (BundleView::fixed_base_from_cam); without one either, base_from_rig is held at its initial
// value (the caller's, e.g. the rig chain anchored by one robot pose).
//
// Noise levels: the robot, hand-eye and rig sigmas are taken as stated; the pixel and depth noise
// are estimated from their own residuals (robustly, 1.4826 x the median absolute residual) and the
// problem is solved again with them until they settle, so the weights between observations and
// priors follow the data. The standard deviations reported are from the covariance of that
// weighted problem (ceres::Covariance, factor 1).
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/calib/hand_eye_refine.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

// What one view contributes.
struct BundleView {
  // Camera position (the result's key). Views of one camera share its pose: a fixed camera seen
  // in several placements of the rig.
  int camera = 0;
  // The rig's placement it sees (each placement has its own base_from_rig): one per set where the
  // rig is moved between sets in front of fixed cameras; 0 for one set.
  int placement = 0;
  int board = -1;         // index into the rig's boards of the board it sees; -1: none
  int unit = 0;           // the physical camera: views of one unit share its depth correction
  Intrinsics intrinsics;  // colour camera
  std::vector<Eigen::Vector2d> pixels;           // ChArUco corners, px (pixel-centre convention)
  std::vector<Eigen::Vector3d> points_in_board;  // ... and their positions on the board, m
  std::vector<Eigen::Vector3d> depth_points;     // lifted corners, colour camera frame, m
  std::optional<Rigid3d> base_from_tcp;          // the robot's reported pose
  std::optional<Rigid3d> cam_from_board;         // initial board pose (PnP), if any
  // A pose known exactly, held (a cell without a robot: its world camera, at the identity). It
  // fixes the gauge in place of the TCP priors: base_from_rig is then free.
  std::optional<Rigid3d> fixed_base_from_cam;
};

struct BundleOptions {
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale = 3.0;      // where the robust loss bends, in sigmas (pixels and depth)
  double pixel_sigma_px = 0.1;  // initial corner noise (then estimated)
  int min_corners = 4;          // a view with fewer corners is placed by its TCP prior alone

  bool use_depth = false;
  double depth_sigma_1m_m = 0.0015;    // initial depth noise at 1 m (then estimated), ~ z^2
  bool estimate_depth_scale = false;   // needs use_depth
  bool estimate_depth_offset = false;  // needs use_depth

  bool use_tcp_priors = true;
  double robot_translation_sigma_m = 0.00015;  // per axis (an ABB-class arm's absolute accuracy)
  double robot_rotation_sigma_deg = 0.015;
  bool estimate_tcp_from_cam = true;
  double handeye_translation_sigma_m = 0.0004;  // per axis (a hand-eye calibration's error)
  double handeye_rotation_sigma_deg = 0.03;

  bool refine_rig = false;
  double rig_translation_sigma_m = 0.0006;  // per axis (a hand-built rig's tolerance)
  double rig_rotation_sigma_deg = 0.12;

  // Each unit's colour fx, fy, cx, cy. A board seen from one direction cannot tell a focal length
  // from a distance: this needs a unit's views to see its board from several, e.g. the rig moved
  // between sets in front of fixed cameras. Views of one unit must state the same intrinsics.
  bool estimate_intrinsics = false;
  double intrinsics_focal_sigma = 0.005;  // relative, per focal length (a factory calibration's)
  double intrinsics_center_sigma_px = 2;  // per axis, px at 1280 px width (scaled with it)

  bool estimate_noise = true;  // re-solve with the pixel / depth noise estimated from residuals
  int max_iterations = 50;
  bool compute_covariance = true;

  // Throws std::invalid_argument naming the bad value.
  void Check() const;
};

struct BundleCameraPose {
  Rigid3d base_from_cam;
  // Standard deviations: rotation about the base axes, deg; camera centre along them, mm. Zero
  // when the covariance was not computed.
  Eigen::Vector3d rotation_std_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_std_mm = Eigen::Vector3d::Zero();
  // The full covariance of the pose error (rotation vector about the base axes, rad; camera
  // centre, m): estimate = exp(d_rotation) * truth, centre + d_centre. Zero when not computed.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int corners = 0;       // reprojection residuals used
  int depth_points = 0;  // depth residuals used
};

struct BundleDepthCorrection {
  double scale = 1;  // z_true = scale * z_measured + offset_m
  double offset_m = 0;
  double scale_std = 0;
  double offset_std_m = 0;
  int points = 0;
};

struct BundleIntrinsics {
  Intrinsics intrinsics;                                 // estimated (the lens as recorded)
  Eigen::Vector4d std_px = Eigen::Vector4d::Zero();      // fx, fy, cx, cy; zero without covariance
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();  // of fx, fy, cx, cy, px^2
  int corners = 0;
};

// How far the solution pulled one kind of prior from its stated values: the sum of its squared
// residuals in their stated sigmas over its scalar components. Were the sigmas right and the
// model too, its expectation is at most `components` (less where the data alone pin a value down
// and the prior's residual stays small); far more says the data and the stated errors disagree.
struct BundlePriorFit {
  double chi2 = 0;
  int components = 0;
};

// One view's reprojection at the solution: its corners used and their squared residuals (px^2).
struct BundleViewFit {
  int corners = 0;
  double ss_px2 = 0;
};

struct BundleSummary {
  bool success = false;
  std::string message;
  int views = 0;       // cameras placed (over several placements, a camera's views are one)
  int residuals = 0;   // scalar residuals
  int iterations = 0;  // over all passes
  int passes = 0;
  double initial_cost = 0, final_cost = 0;
  double reprojection_rms_px = 0;  // 2-D RMS over corners
  double depth_rms_m = 0;          // plane distance RMS over depth points
  double pixel_sigma_px = 0;       // the noise levels finally used
  double depth_sigma_1m_m = 0;
  // The priors at the solution: the robot's pose errors, the hand-eye's, the rig's build, the
  // intrinsics' (components 0 when not in the problem).
  BundlePriorFit robot_prior, hand_eye_prior, rig_prior, intrinsics_prior;
  // The free parameters' count (tangent dimensions) but the depth corrections': what the
  // reprojections and the priors are fitted with.
  int free_parameters = 0;
  bool covariance_ok = false;
  double time_ms = 0;
};

struct BundleResult {
  std::map<int, BundleCameraPose> cameras;                 // camera -> pose
  std::map<int, std::string> failures;                     // camera -> why it has no pose
  std::map<int, BundleDepthCorrection> depth_corrections;  // unit -> correction
  std::map<int, BundleIntrinsics> intrinsics;              // unit -> (estimate_intrinsics)
  Rigid3d base_from_rig;                                   // of the first placement
  std::map<int, Rigid3d> placements;                       // placement -> its base_from_rig
  Rigid3d tcp_from_cam;
  std::vector<Rigid3d> rig_from_board;   // as used (refined or nominal), one per rig board
  std::vector<BundleViewFit> view_fits;  // per input view
  BundleSummary summary;
};

// `tcp_from_cam` is the hand-eye calibration (required with use_tcp_priors; else only the initial
// guess). `initial_base_from_rig`: with one placement, the start (and, without TCP priors or a
// fixed view, the fixed value); nullopt, or several placements: each from its first view with a
// fixed or TCP pose and a board pose, else from a camera started in another placement. Views
// without a board pose start from their TCP pose. Fails (success = false) when no view has corners
// or nothing anchors the set.
BundleResult BundleAdjustSet(const std::vector<BundleView>& views, const RigSpec& rig,
                             const std::optional<Rigid3d>& tcp_from_cam,
                             const std::optional<Rigid3d>& initial_base_from_rig,
                             const BundleOptions& options = {});

}  // namespace rgbdcal
