#include "rgbdcal/target/detect.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "rgbdcal/target/aruco_adapter.h"
#include "rgbdcal/target/corner_refine.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

constexpr std::pair<CornerRefinement, const char*> kRefinementNames[] = {
    {CornerRefinement::kNone, "none"},
    {CornerRefinement::kOpenCvSubpix, "opencv_subpix"},
    {CornerRefinement::kOpenCvContour, "opencv_contour"},
    {CornerRefinement::kEdges, "edges"},
    {CornerRefinement::kBoard, "board"},
};

aruco_adapter::MarkerDetectorParameters DetectorParameters(const DetectionOptions& options) {
  aruco_adapter::MarkerDetectorParameters p;
  p.adaptive_threshold_window_min = options.adaptive_threshold_window_min;
  p.adaptive_threshold_window_max = options.adaptive_threshold_window_max;
  p.adaptive_threshold_window_step = options.adaptive_threshold_window_step;
  p.min_marker_perimeter_rate = options.min_marker_perimeter_rate;
  if (options.corner_refinement == CornerRefinement::kOpenCvSubpix) {
    p.corner_refinement_method = 1;
  } else if (options.corner_refinement == CornerRefinement::kOpenCvContour) {
    p.corner_refinement_method = 2;
  }
  return p;
}

MarkerQuad ToQuad(const std::vector<cv::Point2f>& corners) {
  MarkerQuad quad;
  for (int j = 0; j < 4; ++j) quad[j] = Eigen::Vector2d(corners[j].x, corners[j].y);
  return quad;
}

std::vector<cv::Point2f> ToPoints(const MarkerQuad& quad) {
  std::vector<cv::Point2f> points;
  for (const Eigen::Vector2d& p : quad) {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  return points;
}

std::string JoinNames(const RigSpec& rig, const std::vector<int>& boards) {
  std::string text;
  for (size_t i = 0; i < boards.size(); ++i) {
    text += (i == 0 ? "" : i + 1 == boards.size() ? " and " : ", ") + rig.boards[boards[i]].name;
  }
  return text;
}

}  // namespace

const char* CornerRefinementName(CornerRefinement refinement) {
  for (const auto& [value, name] : kRefinementNames) {
    if (value == refinement) return name;
  }
  return "?";
}

std::optional<CornerRefinement> ParseCornerRefinement(const std::string& name) {
  for (const auto& [value, text] : kRefinementNames) {
    if (name == text) return value;
  }
  return std::nullopt;
}

bool DetectionOptions::Check() const {
  return (min_adjacent_markers == 1 || min_adjacent_markers == 2) &&
         adaptive_threshold_window_min >= 3 &&
         adaptive_threshold_window_max >= adaptive_threshold_window_min &&
         adaptive_threshold_window_step >= 1 && min_marker_perimeter_rate > 0 &&
         min_marker_perimeter_rate < 4;
}

std::vector<const MarkerDetection*> Detection::MarkersOf(int board) const {
  std::vector<const MarkerDetection*> result;
  for (const MarkerDetection& m : markers) {
    if (m.board == board) result.push_back(&m);
  }
  return result;
}

std::vector<const CharucoCornerDetection*> Detection::CharucoCornersOf(int board) const {
  std::vector<const CharucoCornerDetection*> result;
  for (const CharucoCornerDetection& c : charuco_corners) {
    if (c.board == board) result.push_back(&c);
  }
  return result;
}

cv::Mat SharpenPaperKernel(const cv::Mat& image) {
  const cv::Mat kernel = (cv::Mat_<float>(3, 3) << -1, -1, -1, -1, 9, -1, -1, -1, -1);
  cv::Mat sharpened;
  cv::filter2D(image, sharpened, -1, kernel);
  return sharpened;
}

struct BoardDetector::Boards {
  std::vector<aruco_adapter::ArucoBoard> aruco;
};

BoardDetector::BoardDetector(RigSpec rig, DetectionOptions options)
    : rig_(std::move(rig)), options_(options), boards_(std::make_unique<Boards>()) {
  rig_.Check();
  if (!options_.Check()) throw std::invalid_argument("BoardDetector: invalid DetectionOptions");
  for (const BoardSpec& board : rig_.boards) boards_->aruco.emplace_back(board);
}

BoardDetector::~BoardDetector() = default;
BoardDetector::BoardDetector(BoardDetector&&) noexcept = default;
BoardDetector& BoardDetector::operator=(BoardDetector&&) noexcept = default;

Detection BoardDetector::Detect(const cv::Mat& image, std::optional<int> view) const {
  const auto start = std::chrono::steady_clock::now();
  cv::Mat gray;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  } else if (image.type() == CV_8UC1) {
    gray = image;
  } else {
    throw std::invalid_argument("BoardDetector::Detect: expected an 8-bit grey or RGB image");
  }
  const cv::Mat detect_input = options_.sharpen ? SharpenPaperKernel(gray) : gray;
  const int num_boards = static_cast<int>(rig_.boards.size());

  Detection detection;
  DetectionSummary& summary = detection.summary;
  const int assigned = view ? rig_.BoardForView(*view).value_or(-1) : -1;
  std::vector<bool> considered(num_boards, assigned < 0);
  if (assigned >= 0) considered[assigned] = true;
  for (int b = 0; b < num_boards; ++b) {
    BoardDetectionStats stats;
    const BoardSpec& spec = rig_.boards[b];
    stats.name = spec.name;
    stats.considered = considered[b];
    stats.markers_expected = spec.NumMarkers();
    stats.charuco_expected = spec.NumCharucoCorners();
    if (!considered[b]) {
      stats.note = "not assigned to view " + std::to_string(*view) + " (the rig's views give " +
                   rig_.boards[assigned].name + ")";
    }
    summary.boards.push_back(stats);
  }

  // Which considered boards can claim each dictionary id.
  std::vector<std::vector<int>> claimants_of(num_boards);
  for (int b = 0; b < num_boards; ++b) {
    if (!considered[b]) continue;
    for (int other = 0; other < num_boards; ++other) {
      if (other != b && considered[other] && rig_.BoardsShareIds(b, other)) {
        claimants_of[b].push_back(other);
      }
    }
  }

  const aruco_adapter::MarkerDetectorParameters parameters = DetectorParameters(options_);
  std::vector<std::vector<std::vector<cv::Point2f>>> board_corners(num_boards);
  std::vector<std::vector<int>> board_ids(num_boards);
  std::vector<std::vector<bool>> board_recovered(num_boards);
  std::set<int> dictionaries;
  for (int b = 0; b < num_boards; ++b) {
    if (considered[b]) dictionaries.insert(boards_->aruco[b].dictionary_opencv_id());
  }
  for (const int dictionary : dictionaries) {
    aruco_adapter::RawMarkers raw =
        aruco_adapter::DetectMarkers(detect_input, dictionary, parameters);
    summary.markers_total += static_cast<int>(raw.ids.size());
    for (size_t i = 0; i < raw.ids.size(); ++i) {
      int owner = -1;
      for (int b = 0; b < num_boards && owner < 0; ++b) {
        if (considered[b] && boards_->aruco[b].dictionary_opencv_id() == dictionary &&
            rig_.boards[b].HasMarker(raw.ids[i])) {
          owner = b;
        }
      }
      if (owner < 0) {
        MarkerDetection stray;
        stray.id = raw.ids[i];
        stray.corners = ToQuad(raw.corners[i]);
        detection.markers.push_back(stray);
        ++summary.markers_unassigned;
        continue;
      }
      board_corners[owner].push_back(raw.corners[i]);
      board_ids[owner].push_back(raw.ids[i]);
      board_recovered[owner].push_back(false);
    }
    if (options_.refine_against_board) {
      for (int b = 0; b < num_boards; ++b) {
        if (!considered[b] || boards_->aruco[b].dictionary_opencv_id() != dictionary) continue;
        if (board_ids[b].empty()) continue;
        const int recovered =
            aruco_adapter::RefineAgainstBoard(detect_input, boards_->aruco[b], &board_corners[b],
                                              &board_ids[b], &raw.rejected, parameters);
        board_recovered[b].resize(board_ids[b].size(), true);
        summary.boards[b].markers_recovered = recovered;
        summary.markers_total += recovered;
      }
    }
    summary.rejected_candidates += static_cast<int>(raw.rejected.size());
  }

  const bool edges = options_.corner_refinement == CornerRefinement::kEdges ||
                     options_.corner_refinement == CornerRefinement::kBoard;
  std::vector<MarkerDetection> assigned_markers;
  for (int b = 0; b < num_boards; ++b) {
    BoardDetectionStats& stats = summary.boards[b];
    if (!considered[b]) continue;
    if (!claimants_of[b].empty()) {
      stats.ambiguous = true;
      std::vector<int> group = claimants_of[b];
      group.push_back(b);
      std::sort(group.begin(), group.end());
      stats.note = "boards " + JoinNames(rig_, group) + " share marker ids and the view does " +
                   "not say which one it sees; markers were assigned to " +
                   rig_.boards[group.front()].name;
    }
    const BoardSpec& spec = rig_.boards[b];
    std::vector<MarkerQuad> quads;
    for (size_t i = 0; i < board_ids[b].size(); ++i) {
      MarkerQuad quad = ToQuad(board_corners[b][i]);
      if (edges && RefineMarkerByEdges(gray, spec, &quad)) ++stats.markers_refined;
      quads.push_back(quad);
      board_corners[b][i] = ToPoints(quad);
    }
    std::vector<cv::Point2f> charuco;
    std::vector<int> charuco_ids;
    aruco_adapter::InterpolateCharucoCorners(gray, boards_->aruco[b], board_corners[b],
                                             board_ids[b], options_.min_adjacent_markers, &charuco,
                                             &charuco_ids);
    std::vector<Eigen::Vector2d> charuco_pixels;
    for (const cv::Point2f& p : charuco) charuco_pixels.emplace_back(p.x, p.y);
    if (options_.refine_charuco_corners) {
      RefineCharucoCorners(gray, spec, quads, &charuco_pixels);
    }
    // By id, NaN where not interpolated, for the marker refinement below.
    std::vector<Eigen::Vector2d> charuco_by_id(
        spec.NumCharucoCorners(),
        Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
    for (size_t i = 0; i < charuco_ids.size(); ++i) {
      if (!charuco_pixels[i].allFinite()) {
        ++stats.charuco_rejected;
        continue;
      }
      CharucoCornerDetection corner;
      corner.id = charuco_ids[i];
      corner.board = b;
      corner.pixel = charuco_pixels[i];
      charuco_by_id[corner.id] = corner.pixel;
      detection.charuco_corners.push_back(corner);
      ++stats.charuco_corners;
    }
    if (options_.corner_refinement == CornerRefinement::kBoard) {
      stats.markers_refined = 0;
      for (size_t i = 0; i < board_ids[b].size(); ++i) {
        if (RefineMarkerFromCharuco(spec, board_ids[b][i], charuco_by_id, &quads[i])) {
          ++stats.markers_refined;
        }
      }
    }
    for (size_t i = 0; i < board_ids[b].size(); ++i) {
      MarkerDetection marker;
      marker.id = board_ids[b][i];
      marker.board = b;
      marker.corners = quads[i];
      marker.recovered = board_recovered[b][i];
      assigned_markers.push_back(marker);
    }
    stats.markers_found = static_cast<int>(board_ids[b].size());
  }
  // Assigned markers first (by board, in detection order), then the unassigned ones.
  detection.markers.insert(detection.markers.begin(), assigned_markers.begin(),
                           assigned_markers.end());

  int found_boards = 0;
  std::string found;
  for (const BoardDetectionStats& stats : summary.boards) {
    if (stats.considered && stats.markers_found > 0) {
      ++found_boards;
      found += (found.empty() ? "" : "; ") + stats.name + ": " +
               std::to_string(stats.markers_found) + "/" + std::to_string(stats.markers_expected) +
               " markers, " + std::to_string(stats.charuco_corners) + " ChArUco corners";
    }
  }
  summary.success = found_boards > 0;
  if (summary.success) {
    summary.message = found;
  } else {
    summary.message = "no marker of a considered board found";
    if (summary.markers_total > 0) {
      summary.message += " (" + std::to_string(summary.markers_total) +
                         " markers with other ids or dictionaries seen)";
    }
  }
  summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return detection;
}

}  // namespace rgbdcal
