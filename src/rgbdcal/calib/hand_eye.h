// Hand-eye calibration, AX = XB (paper §2.7: the robot-TCP method needs `tcp_from_cam`).
//
// Input: N poses, each a pair (base_from_tcp_i from the robot, cam_from_target_i from the camera,
// e.g. PnP on a ChArUco board). Two configurations:
//  - eye-in-hand: the camera rides on the flange, the target is fixed in the cell. Unknown
//    X = tcp_from_cam; base_from_target = base_from_tcp_i * X * cam_from_target_i is constant.
//  - eye-to-hand: the camera is fixed, the target rides on the flange. Unknown X = base_from_cam;
//    tcp_from_target = tcp_from_base_i * X * cam_from_target_i is constant.
// Both reduce to A_i X B_i = const with A_i = base_from_tcp_i (eye-in-hand) or its inverse
// (eye-to-hand) and B_i = cam_from_target_i. For a pair of poses (i, j) the relative motions
// A = A_j^-1 A_i and B = B_j B_i^-1 satisfy A X = X B.
//
// Closed forms:
//  - kHoraud: our own Horaud & Dornaika ("Hand-eye calibration", IJRR 14(3), 1995, §4): the
//    rotation is the unit quaternion q minimising sum ||a q - q b||^2 over all pose pairs, where
//    a and b are the relative rotations as quaternions: the eigenvector of the smallest eigenvalue
//    of a 4x4 symmetric matrix. Since a quaternion and its negative are the same rotation, the
//    signs of a and b are first made consistent (both with w >= 0: their angles are equal, so
//    are their w); pairs whose rotation is within `max_rotation_deg` of 180 deg, where the sign
//    of w is noise, are left out. OpenCV 4.6's HORAUD omits the alignment (opencv/opencv#24871).
//    The
//    translation is linear least squares over all pairs: (R_A - I) t_X = R_X t_B - t_A.
//  - OpenCV's calibrateHandEye: TSAI (Tsai & Lenz 1989), PARK (Park & Martin 1994), HORAUD,
//    ANDREFF (Andreff, Horaud & Espiau 1999), DANIILIDIS (dual quaternions, 1999), as OpenCV
//    returns them (Debian's 4.6 HORAUD and DANIILIDIS carry the sign defect; not patched here).
//
// Residuals (per method): for every pose pair (i < j), the rotation angle and translation length
// of (A X)^-1 (X B), the AX = XB inconsistency. Per pose: the deviation of A_i X B_i from their
// average, which names poses that disagree with the rest.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

enum class HandEyeConfiguration {
  kEyeInHand,  // result tcp_from_cam; target fixed: base_from_target constant
  kEyeToHand,  // result base_from_cam; target on the flange: tcp_from_target constant
};
// "eye_in_hand", "eye_to_hand".
const char* HandEyeConfigurationName(HandEyeConfiguration configuration);
std::optional<HandEyeConfiguration> ParseHandEyeConfiguration(const std::string& name);
// "tcp_from_cam" or "base_from_cam": the name of the unknown.
const char* HandEyeResultName(HandEyeConfiguration configuration);

// One robot pose and the target pose the camera measured there.
struct HandEyePose {
  Rigid3d base_from_tcp;
  Rigid3d cam_from_target;
  std::string name;  // for messages (file name, index); may be empty
};

enum class HandEyeMethod {
  kHoraud,            // ours (sign-safe)
  kOpenCvTsai,        //
  kOpenCvPark,        //
  kOpenCvHoraud,      // OpenCV's, as is
  kOpenCvAndreff,     //
  kOpenCvDaniilidis,  //
};
// "horaud", "opencv_tsai", "opencv_park", "opencv_horaud", "opencv_andreff", "opencv_daniilidis".
const char* HandEyeMethodName(HandEyeMethod method);
std::optional<HandEyeMethod> ParseHandEyeMethod(const std::string& name);
std::vector<HandEyeMethod> AllHandEyeMethods();

// AX = XB consistency of one solution over every pose pair, and per pose.
struct HandEyeResiduals {
  int pairs = 0;
  double rotation_rms_deg = 0;
  double rotation_max_deg = 0;
  double translation_rms_mm = 0;
  double translation_max_mm = 0;
  // Per pose: angle and distance of A_i X B_i from the average over all poses (the constant
  // base_from_target or tcp_from_target).
  std::vector<double> pose_rotation_deg;
  std::vector<double> pose_translation_mm;
};

struct HandEyeOptions {
  HandEyeConfiguration configuration = HandEyeConfiguration::kEyeInHand;
  // Degeneracy warnings. Relative rotations smaller than this carry little information about the
  // rotation axis; warn when no pose pair rotates more than `small_rotation_deg`.
  double small_rotation_deg = 5.0;
  // Two rotation axes (as lines) at least this far apart are "well separated"; the rotation is
  // unobservable about a single axis.
  double min_axis_separation_deg = 10.0;
  // Our Horaud: pose pairs rotating more than this are left out of the rotation (see above).
  double max_rotation_deg = 179.0;
  // A pose disagrees with the rest when its deviation (HandEyeResiduals::pose_*) exceeds
  // `outlier_factor` times the median deviation and the floors below.
  double outlier_factor = 5.0;
  double outlier_min_rotation_deg = 0.2;
  double outlier_min_translation_mm = 2.0;
  // The chosen result fits the poses badly when its AX = XB residuals exceed these (rms): a
  // sound calibration of a D415 on an industrial arm leaves under a millimetre and a tenth of a
  // degree; tens of millimetres mean wrong units, a wrong quaternion order or a failed solver.
  double implausible_translation_rms_mm = 10.0;
  double implausible_rotation_rms_deg = 1.0;
  bool Check() const;
};

struct HandEyeSummary {
  bool success = false;
  std::string message;  // why it failed
  HandEyeMethod method = HandEyeMethod::kHoraud;
  int poses = 0;
  double time_ms = 0;
};

struct HandEyeResult {
  // tcp_from_cam (eye-in-hand) or base_from_cam (eye-to-hand).
  Rigid3d x;
  // base_from_target (eye-in-hand) or tcp_from_target (eye-to-hand): the average of A_i X B_i.
  Rigid3d fixed_from_target;
  HandEyeResiduals residuals;
  HandEyeSummary summary;
};

// Solves AX = XB with one method. Needs >= 3 poses (success=false otherwise, or when OpenCV
// fails or returns non-finite values). Throws std::invalid_argument for bad options.
HandEyeResult SolveHandEye(const std::vector<HandEyePose>& poses, HandEyeMethod method,
                           const HandEyeOptions& options = {});

// The residuals of a given X over `poses` (>= 2 poses).
HandEyeResiduals ComputeHandEyeResiduals(const std::vector<HandEyePose>& poses, const Rigid3d& x,
                                         HandEyeConfiguration configuration,
                                         Rigid3d* fixed_from_target = nullptr);

// Warnings about the motion (independent of the method): too few poses, only small rotations,
// fewer than two well-separated rotation axes. With `residuals` of a solution, also the poses that
// disagree with the rest, by name (or index).
std::vector<std::string> HandEyeMotionWarnings(const std::vector<HandEyePose>& poses,
                                               const HandEyeOptions& options,
                                               const HandEyeResiduals* residuals = nullptr);

// The A_i of the configuration (base_from_tcp_i or its inverse).
Rigid3d HandEyeA(const HandEyePose& pose, HandEyeConfiguration configuration);

}  // namespace rgbdcal
