#include "rgbdcal/target/board_pose.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>

#include "rgbdcal/geometry/align_points.h"
#include "rgbdcal/geometry/symmetric_eigen.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/statistics.h"

namespace rgbdcal {
namespace {

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

// Ratio of the second to the first singular value of the centred 2-D layout: 0 for collinear.
double Spread(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p.head<2>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector3d& p : points) {
    scatter += (p.head<2>() - mean) * (p.head<2>() - mean).transpose();
  }
  const Eigen::Vector2d values = DecomposeSymmetric(scatter).values;
  const double largest = values(1);
  return largest > 0 ? std::sqrt(std::max(0.0, values(0)) / largest) : 0;
}

double ReprojectionRms(const Rigid3d& cam_from_board, const std::vector<Eigen::Vector2d>& pixels,
                       const std::vector<Eigen::Vector3d>& points, const Intrinsics& intrinsics) {
  double squared = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d in_cam = cam_from_board * points[i];
    const Eigen::Vector2d projected = intrinsics.Project(in_cam);
    squared += projected.allFinite() ? (projected - pixels[i]).squaredNorm() : 1e12;
  }
  return std::sqrt(squared / static_cast<double>(pixels.size()));
}

Rigid3d FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat rotation;
  cv::Rodrigues(rvec, rotation);
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = rotation.at<double>(i, j);
  }
  return Rigid3d(r, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

}  // namespace

BoardPose EstimatePosePnp(const std::vector<Eigen::Vector2d>& pixels,
                          const std::vector<Eigen::Vector3d>& points_in_board,
                          const Intrinsics& intrinsics, const PnpPoseOptions& options) {
  THROW_CHECK(pixels.size() == points_in_board.size()) << "PnP needs one pixel per point";
  THROW_CHECK(options.Check()) << "invalid PnpPoseOptions";
  BoardPose pose;
  BoardPoseSummary& summary = pose.summary;
  summary.points_given = static_cast<int>(pixels.size());
  if (summary.points_given < options.min_points) {
    summary.reason = "only " + std::to_string(summary.points_given) +
                     " ChArUco corners; PnP needs at least " + std::to_string(options.min_points);
    return pose;
  }
  if (Spread(points_in_board) < 0.02) {
    summary.reason = "the " + std::to_string(summary.points_given) +
                     " ChArUco corners lie on one line of the board; their pose is undetermined";
    return pose;
  }
  // Undistort with our lens model, then solve a pinhole problem in undistorted pixels.
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = intrinsics.Deproject(pixels[i], 1.0);
    image.emplace_back(intrinsics.fx * ray.x() + intrinsics.cx,
                       intrinsics.fy * ray.y() + intrinsics.cy);
    object.emplace_back(points_in_board[i].x(), points_in_board[i].y(), points_in_board[i].z());
  }
  const cv::Matx33d camera(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0,
                           1);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat errors;
  int solutions = 0;
  try {
    solutions = cv::solvePnPGeneric(object, image, camera, cv::noArray(), rvecs, tvecs, false,
                                    cv::SOLVEPNP_IPPE, cv::noArray(), cv::noArray(), errors);
  } catch (const cv::Exception& e) {
    summary.reason = std::string("the PnP solver failed: ") + e.what();
    return pose;
  }
  if (solutions < 1) {
    summary.reason = "the PnP solver found no pose";
    return pose;
  }
  cv::Mat rvec = rvecs[0].clone(), tvec = tvecs[0].clone();
  rvec.convertTo(rvec, CV_64F);
  tvec.convertTo(tvec, CV_64F);
  cv::solvePnPRefineLM(
      object, image, camera, cv::noArray(), rvec, tvec,
      cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-12));
  pose.cam_from_board = FromRvecTvec(rvec, tvec);
  if (solutions >= 2) {
    errors.convertTo(errors, CV_64F);
    const double best = errors.at<double>(0), second = errors.at<double>(1);
    summary.ambiguity_ratio = second > 0 ? best / second : 1.0;
  }
  summary.points_used = summary.points_given;
  summary.reprojection_rms_px =
      ReprojectionRms(pose.cam_from_board, pixels, points_in_board, intrinsics);
  if (pose.cam_from_board.translation.z() <= 0) {
    summary.reason = "the PnP pose puts the board behind the camera";
    return pose;
  }
  if (!(summary.reprojection_rms_px <= options.max_reprojection_rms_px)) {
    summary.reason = "reprojection RMS " + Format("%.2f", summary.reprojection_rms_px) +
                     " px exceeds " + Format("%.2f", options.max_reprojection_rms_px) +
                     " px (wrong intrinsics, a bent board or misdetected corners)";
    return pose;
  }
  summary.success = true;
  if (summary.ambiguity_ratio > options.ambiguity_warning_ratio) {
    summary.reason = "tilt ambiguous: the mirrored planar pose fits almost as well (ratio " +
                     Format("%.2f", summary.ambiguity_ratio) + ")";
  }
  return pose;
}

BoardPose EstimateBoardPosePnp(const Detection& detection, int board, const BoardSpec& spec,
                               const Intrinsics& intrinsics, const PnpPoseOptions& options) {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  for (const CharucoCornerDetection* corner : detection.CharucoCornersOf(board)) {
    pixels.push_back(corner->pixel);
    points.push_back(CharucoCornerInBoard(spec, corner->id));
  }
  return EstimatePosePnp(pixels, points, intrinsics, options);
}

BoardPose EstimateBoardPoseRgbd(const std::vector<LabelledCorner>& corners, int board,
                                const BoardSpec& spec, const Intrinsics* intrinsics,
                                const RgbdPoseOptions& options) {
  THROW_CHECK(options.Check()) << "invalid RgbdPoseOptions";
  BoardPose pose;
  BoardPoseSummary& summary = pose.summary;
  std::vector<Eigen::Vector3d> model, measured;
  std::vector<Eigen::Vector2d> pixels;
  int without_depth = 0;
  for (const LabelledCorner& corner : corners) {
    if (corner.board != board) continue;
    if (!corner.has_point) {
      ++without_depth;
      continue;
    }
    model.push_back(MarkerCornerInBoard(spec, corner.label));
    measured.push_back(corner.point_in_cam);
    pixels.push_back(corner.pixel);
  }
  summary.points_given = static_cast<int>(model.size());
  const std::string depth_note =
      without_depth > 0 ? " (" + std::to_string(without_depth) + " corners had no valid depth)"
                        : "";
  if (summary.points_given < options.min_points) {
    summary.reason = "only " + std::to_string(summary.points_given) +
                     " corners with depth; the RGB-D pose needs at least " +
                     std::to_string(options.min_points) + depth_note;
    return pose;
  }
  if (Spread(model) < 0.02) {
    summary.reason = "the corners with depth lie on one line of the board" + depth_note;
    return pose;
  }
  std::vector<double> weights(model.size(), 1.0);
  AlignPointsResult fit;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    fit = AlignPoints(model, measured, weights);
    if (!fit.summary.success) {
      summary.reason = "Kabsch failed: " + fit.summary.message;
      return pose;
    }
    std::vector<double> residuals(model.size()), kept;
    for (size_t i = 0; i < model.size(); ++i) {
      residuals[i] = (fit.target_from_source * model[i] - measured[i]).norm();
      if (weights[i] > 0) kept.push_back(residuals[i]);
    }
    const double threshold =
        std::max(options.outlier_sigma * 1.4826 * Median(kept), options.min_outlier_threshold_m);
    bool changed = false;
    for (size_t i = 0; i < model.size(); ++i) {
      const double weight = residuals[i] <= threshold ? 1.0 : 0.0;
      changed |= weight != weights[i];
      weights[i] = weight;
    }
    if (!changed) break;
  }
  summary.points_used = static_cast<int>(std::count(weights.begin(), weights.end(), 1.0));
  if (summary.points_used < options.min_points) {
    summary.reason = "only " + std::to_string(summary.points_used) + " of " +
                     std::to_string(summary.points_given) +
                     " corners agree on a rigid pose (the rest are depth outliers)" + depth_note;
    return pose;
  }
  fit = AlignPoints(model, measured, weights);
  if (!fit.summary.success) {
    summary.reason = "Kabsch failed: " + fit.summary.message;
    return pose;
  }
  pose.cam_from_board = fit.target_from_source;
  summary.rms_residual_m = fit.summary.rms_residual_m;
  if (intrinsics != nullptr) {
    std::vector<Eigen::Vector2d> used_pixels;
    std::vector<Eigen::Vector3d> used_model;
    for (size_t i = 0; i < model.size(); ++i) {
      if (weights[i] > 0) {
        used_pixels.push_back(pixels[i]);
        used_model.push_back(model[i]);
      }
    }
    summary.reprojection_rms_px =
        ReprojectionRms(pose.cam_from_board, used_pixels, used_model, *intrinsics);
  }
  summary.success = true;
  if (without_depth > 0) {
    summary.reason = std::to_string(without_depth) + " corners had no valid depth";
  }
  return pose;
}

}  // namespace rgbdcal
