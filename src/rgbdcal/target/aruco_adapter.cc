#include "rgbdcal/target/aruco_adapter.h"

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>

#include "rgbdcal/util/error.h"

namespace rgbdcal::aruco_adapter {
namespace {

cv::Ptr<cv::aruco::Dictionary> Dictionary(int opencv_id) {
  return cv::aruco::getPredefinedDictionary(opencv_id);
}

cv::Ptr<cv::aruco::DetectorParameters> ToOpenCv(const MarkerDetectorParameters& p) {
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->adaptiveThreshWinSizeMin = p.adaptive_threshold_window_min;
  params->adaptiveThreshWinSizeMax = p.adaptive_threshold_window_max;
  params->adaptiveThreshWinSizeStep = p.adaptive_threshold_window_step;
  params->adaptiveThreshConstant = p.adaptive_threshold_constant;
  params->minMarkerPerimeterRate = p.min_marker_perimeter_rate;
  params->maxMarkerPerimeterRate = p.max_marker_perimeter_rate;
  params->polygonalApproxAccuracyRate = p.polygonal_approx_accuracy_rate;
  params->cornerRefinementMethod = p.corner_refinement_method;
  params->cornerRefinementWinSize = p.corner_refinement_window;
  params->errorCorrectionRate = p.error_correction_rate;
  return params;
}

// OpenCV 4.6's interpolateCornersCharuco refines with cornerSubPix at (p - 0.5) and returns the
// result + 0.5; cornerSubPix itself uses pixel centres at integers, so the output is 0.5 px off.
constexpr float kOpenCv46CharucoShift = 0.5f;

}  // namespace

struct ArucoBoard::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::CharucoBoard> board;
  int dictionary_opencv_id = 0;
};

ArucoBoard::ArucoBoard(const BoardSpec& spec) {
  const DictionaryInfo* info = FindDictionary(spec.dictionary);
  THROW_CHECK(info != nullptr) << "unchecked board spec: dictionary " << spec.dictionary;
  auto impl = std::make_shared<Impl>();
  impl->dictionary_opencv_id = info->opencv_id;
  impl->dictionary = Dictionary(info->opencv_id);
  impl->board = cv::aruco::CharucoBoard::create(
      spec.squares_x, spec.squares_y, static_cast<float>(spec.square_length),
      static_cast<float>(spec.marker_length), impl->dictionary);
  // create() numbers the markers from 0 in the order of board.h; shift to first_marker_id.
  for (int& id : impl->board->ids) id += spec.first_marker_id;
  impl_ = std::move(impl);
}

ArucoBoard::~ArucoBoard() = default;
ArucoBoard::ArucoBoard(const ArucoBoard&) = default;
ArucoBoard& ArucoBoard::operator=(const ArucoBoard&) = default;

int ArucoBoard::dictionary_opencv_id() const { return impl_->dictionary_opencv_id; }

RawMarkers DetectMarkers(const cv::Mat& gray, int dictionary_opencv_id,
                         const MarkerDetectorParameters& parameters) {
  THROW_CHECK(gray.type() == CV_8UC1) << "DetectMarkers needs an 8-bit grey image";
  RawMarkers markers;
  cv::aruco::detectMarkers(gray, Dictionary(dictionary_opencv_id), markers.corners, markers.ids,
                           ToOpenCv(parameters), markers.rejected);
  return markers;
}

int RefineAgainstBoard(const cv::Mat& gray, const ArucoBoard& board,
                       std::vector<std::vector<cv::Point2f>>* corners, std::vector<int>* ids,
                       std::vector<std::vector<cv::Point2f>>* rejected,
                       const MarkerDetectorParameters& parameters) {
  if (rejected->empty()) return 0;
  const size_t before = ids->size();
  cv::Ptr<cv::aruco::Board> plain = board.impl().board.staticCast<cv::aruco::Board>();
  cv::aruco::refineDetectedMarkers(
      gray, plain, *corners, *ids, *rejected, cv::noArray(), cv::noArray(), /*minRepDistance=*/10.f,
      /*errorCorrectionRate=*/3.f, /*checkAllOrders=*/true, cv::noArray(), ToOpenCv(parameters));
  return static_cast<int>(ids->size() - before);
}

void InterpolateCharucoCorners(const cv::Mat& gray, const ArucoBoard& board,
                               const std::vector<std::vector<cv::Point2f>>& marker_corners,
                               const std::vector<int>& marker_ids, int min_markers,
                               std::vector<cv::Point2f>* charuco_corners,
                               std::vector<int>* charuco_ids) {
  charuco_corners->clear();
  charuco_ids->clear();
  if (marker_ids.empty()) return;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board.impl().board,
                                       *charuco_corners, *charuco_ids, cv::noArray(), cv::noArray(),
                                       min_markers);
  for (cv::Point2f& p : *charuco_corners) {
    p.x -= kOpenCv46CharucoShift;
    p.y -= kOpenCv46CharucoShift;
  }
}

cv::Mat MarkerCells(int dictionary_opencv_id, int marker_id) {
  const cv::Ptr<cv::aruco::Dictionary> dictionary = Dictionary(dictionary_opencv_id);
  THROW_CHECK(marker_id >= 0 && marker_id < dictionary->bytesList.rows)
      << "marker " << marker_id << " not in dictionary " << dictionary_opencv_id;
  cv::Mat cells;
  dictionary->drawMarker(marker_id, dictionary->markerSize + 2, cells, 1);
  return cells;
}

int BareDetectAndInterpolate(const cv::Mat& gray, const ArucoBoard& board) {
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, board.impl().dictionary, corners, ids);
  if (ids.empty()) return 0;
  std::vector<cv::Point2f> charuco_corners;
  std::vector<int> charuco_ids;
  return cv::aruco::interpolateCornersCharuco(corners, ids, gray, board.impl().board,
                                              charuco_corners, charuco_ids);
}

}  // namespace rgbdcal::aruco_adapter
