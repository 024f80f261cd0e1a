// The pose of one board in one view, `cam_from_board` (x_in_cam = cam_from_board * x_in_board;
// board frame of board.h, colour camera frame of sensor/intrinsics.h, metres), two ways:
//  - PnP (as the paper's program, via estimatePoseCharucoBoard): ChArUco corner pixels against
//    their board positions. The pixels are undistorted with the camera's own lens model
//    (Intrinsics::Deproject, so RealSense's inverse Brown-Conrady works too), the planar IPPE
//    solver gives both mirror-ambiguous candidates, and the better is refined by Levenberg-
//    Marquardt on the reprojection error (OpenCV calib3d). The RMS reprojection error is measured
//    with Intrinsics::Project against the observed pixels.
//  - RGB-D: the depth-lifted marker corners (labelled_corners.h) against their board positions by
//    weighted Kabsch (geometry/align_points.h), with iterative rejection of corners whose residual
//    exceeds `outlier_sigma` robust standard deviations (floored at `min_outlier_threshold_m`).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/board.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/target/labelled_corners.h"

namespace rgbdcal {

struct BoardPoseSummary {
  bool success = false;
  std::string reason;              // why it failed, or caveats on success
  int points_given = 0;            // correspondences offered
  int points_used = 0;             // after outlier rejection
  double reprojection_rms_px = 0;  // PnP: over the used points; RGB-D: of the used corners' pixels
  double rms_residual_m = 0;       // RGB-D only: 3-D residual of the used points
  // PnP only: reprojection error of the best planar candidate divided by that of the mirrored one
  // (IPPE). Near 1 the two poses explain the corners equally well: the board is seen nearly
  // frontally from far or through few corners, and its tilt is uncertain.
  double ambiguity_ratio = 0;
};

struct BoardPose {
  Rigid3d cam_from_board;
  BoardPoseSummary summary;
};

struct PnpPoseOptions {
  int min_points = 6;  // >= 4
  double max_reprojection_rms_px = 2.0;
  // Ratio above which the pose is reported as ambiguous (still successful; see above).
  double ambiguity_warning_ratio = 0.7;

  bool Check() const { return min_points >= 4 && max_reprojection_rms_px > 0; }
};

// `pixels[i]` observes `points_in_board[i]` (z = 0). Fails (success=false, reason) for too few
// points, collinear points, a solver failure, or a reprojection RMS above the maximum.
BoardPose EstimatePosePnp(const std::vector<Eigen::Vector2d>& pixels,
                          const std::vector<Eigen::Vector3d>& points_in_board,
                          const Intrinsics& intrinsics, const PnpPoseOptions& options = {});

// PnP on the ChArUco corners of board `board` in `detection`.
BoardPose EstimateBoardPosePnp(const Detection& detection, int board, const BoardSpec& spec,
                               const Intrinsics& intrinsics, const PnpPoseOptions& options = {});

struct RgbdPoseOptions {
  int min_points = 6;  // >= 3, after rejection
  double outlier_sigma = 3.0;
  double min_outlier_threshold_m = 0.003;
  int max_iterations = 10;

  bool Check() const { return min_points >= 3 && outlier_sigma > 0 && max_iterations >= 1; }
};

// Rigid fit of the corners of board `board` that have points (LabelledCorner::has_point) onto the
// board model. `intrinsics` (optional) adds the reprojection RMS of the result to the summary.
BoardPose EstimateBoardPoseRgbd(const std::vector<LabelledCorner>& corners, int board,
                                const BoardSpec& spec, const Intrinsics* intrinsics = nullptr,
                                const RgbdPoseOptions& options = {});

}  // namespace rgbdcal
