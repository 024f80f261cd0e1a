// The one place that calls OpenCV's aruco module (docs: DESIGN.md, target/).
//
// Debian 12 ships OpenCV 4.6 with the contrib aruco API (cv::aruco::detectMarkers,
// refineDetectedMarkers, interpolateCornersCharuco). Later OpenCV versions move this into
// objdetect (cv::aruco::ArucoDetector, CharucoDetector); porting means rewriting aruco_adapter.cc
// only. Nothing here exposes an aruco type: boards are opaque, points are cv::Point2f in the
// pixel-centre convention of sensor/intrinsics.h (the centre of pixel (u, v) is at (u, v)).
#pragma once

#include <memory>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

#include "rgbdcal/target/board.h"

namespace rgbdcal::aruco_adapter {

// The subset of cv::aruco::DetectorParameters we expose (defaults are OpenCV's).
struct MarkerDetectorParameters {
  int adaptive_threshold_window_min = 3;    // px
  int adaptive_threshold_window_max = 23;   // px
  int adaptive_threshold_window_step = 10;  // px
  double adaptive_threshold_constant = 7;
  // Candidate perimeter relative to the larger image side.
  double min_marker_perimeter_rate = 0.03;
  double max_marker_perimeter_rate = 4.0;
  double polygonal_approx_accuracy_rate = 0.03;
  // OpenCV's own corner refinement: 0 none, 1 subpix (cornerSubPix), 2 contour, 3 AprilTag.
  int corner_refinement_method = 0;
  int corner_refinement_window = 5;  // px, half size, for method 1
  double error_correction_rate = 0.6;
};

// Marker candidates and decoded markers of one dictionary in one image.
struct RawMarkers {
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;   // 4 per marker, OpenCV order
  std::vector<std::vector<cv::Point2f>> rejected;  // quads that did not decode
};

// An OpenCV ChArUco board built from a BoardSpec (ids first_marker_id ...). Cheap to copy.
class ArucoBoard {
 public:
  explicit ArucoBoard(const BoardSpec& spec);
  ~ArucoBoard();
  ArucoBoard(const ArucoBoard&);
  ArucoBoard& operator=(const ArucoBoard&);

  int dictionary_opencv_id() const;
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

// detectMarkers on an 8-bit grey image.
RawMarkers DetectMarkers(const cv::Mat& gray, int dictionary_opencv_id,
                         const MarkerDetectorParameters& parameters);

// refineDetectedMarkers: looks among `rejected` for the board's markers that `corners`/`ids`
// (this board's markers only) miss, appends them, and removes them from `rejected`. Returns how
// many were recovered.
int RefineAgainstBoard(const cv::Mat& gray, const ArucoBoard& board,
                       std::vector<std::vector<cv::Point2f>>* corners, std::vector<int>* ids,
                       std::vector<std::vector<cv::Point2f>>* rejected,
                       const MarkerDetectorParameters& parameters);

// interpolateCornersCharuco (local homographies, no camera model), then OpenCV's cornerSubPix.
// OpenCV 4.6 returns these corners shifted by +0.5 px in x and y relative to its marker corners
// and to the pixel-centre convention (it offsets them around cornerSubPix); the shift is removed
// here, so the result is in the pixel-centre convention.
void InterpolateCharucoCorners(const cv::Mat& gray, const ArucoBoard& board,
                               const std::vector<std::vector<cv::Point2f>>& marker_corners,
                               const std::vector<int>& marker_ids, int min_markers,
                               std::vector<cv::Point2f>* charuco_corners,
                               std::vector<int>* charuco_ids);

// The bit pattern of a marker with a one-cell black border: (marker_bits + 2)^2 cells, CV_8UC1,
// 255 white and 0 black, row 0 at the top of the marker (board y = smallest).
cv::Mat MarkerCells(int dictionary_opencv_id, int marker_id);

// OpenCV's bare pipeline, for benchmarks: detectMarkers with default parameters and
// interpolateCornersCharuco, nothing else. Returns the number of ChArUco corners.
int BareDetectAndInterpolate(const cv::Mat& gray, const ArucoBoard& board);

}  // namespace rgbdcal::aruco_adapter
