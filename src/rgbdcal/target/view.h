// Everything target/ knows about one RGB-D view: detection, labelled corners with 3-D points,
// per-board poses (PnP and RGB-D) and a diagnosis of each board, saying exactly why a pose was or
// was not found. This is what `rgbdcal detect` prints and what the pipeline calls per view.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/detect.h"
#include "rgbdcal/target/labelled_corners.h"

namespace rgbdcal {

struct ViewOptions {
  CornerDepthOptions depth;
  PnpPoseOptions pnp;
  RgbdPoseOptions rgbd;

  bool Check() const { return depth.Check() && pnp.Check() && rgbd.Check(); }
};

// One board in one view.
struct BoardViewResult {
  int board = 0;
  std::string name;
  bool considered = true;  // assigned to this view (or the rig has no assignment for it)
  // The board was found: PnP gave a pose (with intrinsics), or, without intrinsics, enough ChArUco
  // corners for one were detected.
  bool found = false;
  // Why it was not found, or caveats when it was (ambiguity, corners without depth); empty if none.
  std::string reason;
  BoardPose pnp;   // attempted when intrinsics are given
  BoardPose rgbd;  // attempted when depth is given
  bool has_pnp = false;
  bool has_rgbd = false;
  // Diagnostics.
  int markers_found = 0;
  int markers_expected = 0;
  int charuco_corners = 0;
  int charuco_expected = 0;
  int corners_with_depth = 0;     // labelled corners of this board with a 3-D point
  int corners_without_depth = 0;  // ... without one
  bool ambiguous_ids = false;     // shares marker ids with another considered board
};

struct ViewSummary {
  bool success = false;  // at least one board found
  std::string message;
  int boards_found = 0;
  double time_ms = 0;
};

struct ViewResult {
  Detection detection;
  std::vector<LabelledCorner> corners;  // every labelled corner, with points when depth was given
  std::optional<CornerDepthSummary> depth_summary;
  std::vector<BoardViewResult> boards;  // one per rig board, same order
  ViewSummary summary;
};

// `color` is CV_8UC3 RGB or CV_8UC1. `color_intrinsics` (optional) enables PnP; `depth_in_color`
// (optional; needs intrinsics) is depth aligned to the colour camera and enables 3-D corners and
// the RGB-D pose. `view` is the camera position for the rig's `views`.
ViewResult AnalyzeView(const BoardDetector& detector, const cv::Mat& color,
                       const Intrinsics* color_intrinsics, const DepthImage* depth_in_color,
                       std::optional<int> view, const ViewOptions& options = {});

}  // namespace rgbdcal
