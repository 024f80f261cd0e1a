#include "rgbdcal/target/view.h"

#include <chrono>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

std::string Join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return a + "; " + b;
}

// Why a board with no pose has none, from the detection alone.
std::string DetectionReason(const BoardSpec& spec, const BoardDetectionStats& stats,
                            const DetectionSummary& summary, int min_points) {
  if (stats.markers_found == 0) {
    std::string reason = "no marker of this board found (ids " +
                         std::to_string(spec.first_marker_id) + ".." +
                         std::to_string(spec.EndMarkerId() - 1) + ", " + spec.dictionary + ")";
    if (summary.markers_unassigned > 0) {
      reason += "; " + std::to_string(summary.markers_unassigned) +
                " markers with ids of no considered board were seen";
    }
    if (summary.rejected_candidates > 0) {
      reason += "; " + std::to_string(summary.rejected_candidates) +
                " marker-like quads did not decode (blur, glare, too small or wrong dictionary?)";
    }
    return reason;
  }
  if (stats.charuco_corners < min_points) {
    std::string reason = std::to_string(stats.markers_found) + " of " +
                         std::to_string(stats.markers_expected) + " markers found but only " +
                         std::to_string(stats.charuco_corners) +
                         " ChArUco corners interpolated (a corner needs its adjacent markers)";
    if (stats.charuco_rejected > 0) {
      reason += ", " + std::to_string(stats.charuco_rejected) + " more rejected as not symmetric";
    }
    return reason + "; a pose needs " + std::to_string(min_points);
  }
  return "";
}

}  // namespace

ViewResult AnalyzeView(const BoardDetector& detector, const cv::Mat& color,
                       const Intrinsics* color_intrinsics, const DepthImage* depth_in_color,
                       std::optional<int> view, const ViewOptions& options) {
  THROW_CHECK(options.Check()) << "invalid ViewOptions";
  const auto start = std::chrono::steady_clock::now();
  if (color_intrinsics != nullptr &&
      (color.cols != color_intrinsics->width || color.rows != color_intrinsics->height)) {
    throw InputError("the colour image is " + std::to_string(color.cols) + "x" +
                     std::to_string(color.rows) + " but the intrinsics are for " +
                     std::to_string(color_intrinsics->width) + "x" +
                     std::to_string(color_intrinsics->height));
  }
  ViewResult result;
  result.detection = detector.Detect(color, view);
  result.corners = LabelCorners(result.detection);
  if (depth_in_color != nullptr && color_intrinsics != nullptr) {
    CornerPoints lifted =
        LiftCorners(std::move(result.corners), *depth_in_color, *color_intrinsics, options.depth);
    result.corners = std::move(lifted.corners);
    result.depth_summary = lifted.summary;
  }
  const RigSpec& rig = detector.rig();
  for (int b = 0; b < static_cast<int>(rig.boards.size()); ++b) {
    const BoardSpec& spec = rig.boards[b];
    const BoardDetectionStats& stats = result.detection.summary.boards[b];
    BoardViewResult board;
    board.board = b;
    board.name = spec.name;
    board.considered = stats.considered;
    board.markers_found = stats.markers_found;
    board.markers_expected = stats.markers_expected;
    board.charuco_corners = stats.charuco_corners;
    board.charuco_expected = stats.charuco_expected;
    board.ambiguous_ids = stats.ambiguous;
    for (const LabelledCorner& corner : result.corners) {
      if (corner.board != b || !result.depth_summary) continue;
      if (corner.has_point) {
        ++board.corners_with_depth;
      } else {
        ++board.corners_without_depth;
      }
    }
    if (!stats.considered) {
      board.reason = stats.note;
      result.boards.push_back(board);
      continue;
    }
    const std::string detection_reason =
        DetectionReason(spec, stats, result.detection.summary, options.pnp.min_points);
    if (color_intrinsics != nullptr) {
      board.has_pnp = true;
      if (detection_reason.empty()) {
        board.pnp = EstimateBoardPosePnp(result.detection, b, spec, *color_intrinsics, options.pnp);
      } else {
        board.pnp.summary.reason = detection_reason;
        board.pnp.summary.points_given = stats.charuco_corners;
      }
      board.found = board.pnp.summary.success;
      board.reason = board.pnp.summary.reason;
    } else {
      board.found = detection_reason.empty();
      board.reason = Join(detection_reason, "no camera intrinsics, so no pose (detection only)");
    }
    if (result.depth_summary) {
      board.has_rgbd = true;
      if (stats.markers_found > 0) {
        board.rgbd = EstimateBoardPoseRgbd(result.corners, b, spec, color_intrinsics, options.rgbd);
      } else {
        board.rgbd.summary.reason = detection_reason;
      }
    }
    if (stats.ambiguous) board.reason = Join(board.reason, stats.note);
    if (board.found && board.corners_without_depth > 0) {
      board.reason = Join(
          board.reason, std::to_string(board.corners_without_depth) + " of " +
                            std::to_string(board.corners_without_depth + board.corners_with_depth) +
                            " marker corners have no valid depth");
    }
    result.boards.push_back(board);
  }
  ViewSummary& summary = result.summary;
  std::string found;
  for (const BoardViewResult& board : result.boards) {
    if (!board.found) continue;
    ++summary.boards_found;
    found += (found.empty() ? "" : ", ") + board.name;
  }
  summary.success = summary.boards_found > 0;
  summary.message = summary.success ? "found " + found : "no board found";
  summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rgbdcal
