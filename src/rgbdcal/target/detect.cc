#include "rgbdcal/target/detect.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "rgbdcal/target/aruco_adapter.h"
#include "rgbdcal/target/corner_refine.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"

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

const char* SharpenModeName(SharpenMode mode) {
  switch (mode) {
    case SharpenMode::kNever:
      return "never";
    case SharpenMode::kAlways:
      return "always";
    default:
      return "when_missing";
  }
}

std::optional<SharpenMode> ParseSharpenMode(const std::string& name) {
  for (const SharpenMode mode :
       {SharpenMode::kNever, SharpenMode::kAlways, SharpenMode::kWhenMarkersMissing}) {
    if (name == SharpenModeName(mode)) return mode;
  }
  return std::nullopt;
}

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
  return (min_adjacent_markers == 1 || min_adjacent_markers == 2) && sharpen_below >= 0 &&
         sharpen_below <= 1 && adaptive_threshold_window_min >= 3 &&
         adaptive_threshold_window_max >= adaptive_threshold_window_min &&
         adaptive_threshold_window_step >= 1 && min_marker_perimeter_rate > 0 && num_threads >= 0 &&
         min_marker_perimeter_rate < 4 && max_marker_inconsistency_sides >= 0;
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

namespace {

// Markers of the considered boards of one dictionary, as they accumulate over the passes.
struct BoardMarkers {
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  std::vector<bool> recovered;
};

// The board-plane-to-image homography of `markers` (board frame metres -> pixels), nullopt if
// none can be fitted.
std::optional<Eigen::Matrix3d> BoardHomography(const BoardSpec& spec, const BoardMarkers& markers) {
  if (markers.ids.empty()) return std::nullopt;
  std::vector<Eigen::Vector2d> in_board, in_image;
  for (size_t i = 0; i < markers.ids.size(); ++i) {
    for (int j = 0; j < 4; ++j) {
      in_board.push_back(MarkerCornerInBoard(spec, MakeLabel(markers.ids[i], j)).head<2>());
      in_image.emplace_back(markers.corners[i][j].x, markers.corners[i][j].y);
    }
  }
  return FitHomography(in_board, in_image);
}

// Drops the markers that their neighbours on the board do not place where they were found: a
// marker decoded with another marker's id, or with its corners in the wrong order (seen at steep
// views, where the cells are little more than a pixel). Each marker is predicted by the
// homography of up to kNeighbours nearest other markers (near, so lens distortion hardly bends
// it), and the marker whose corners miss their prediction by the most, relative to its side, goes
// first while that exceeds `max_error_sides`; then the rest are checked again without it. Boards
// with fewer than kMinMarkers markers are left alone (too few to outvote one). Returns the
// markers dropped.
BoardMarkers DropInconsistentMarkers(const BoardSpec& spec, double max_error_sides,
                                     BoardMarkers* markers) {
  constexpr size_t kMinMarkers = 5, kNeighbours = 6;
  BoardMarkers dropped;
  // Each marker's corners on the board and in the image, and its centre on the board.
  struct Marker {
    std::array<Eigen::Vector2d, 4> in_board, in_image;
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  };
  std::vector<Marker> all(markers->ids.size());
  for (size_t i = 0; i < all.size(); ++i) {
    for (int j = 0; j < 4; ++j) {
      all[i].in_board[j] = MarkerCornerInBoard(spec, MakeLabel(markers->ids[i], j)).head<2>();
      all[i].in_image[j] = Eigen::Vector2d(markers->corners[i][j].x, markers->corners[i][j].y);
      all[i].centre += 0.25 * all[i].in_board[j];
    }
  }
  std::vector<size_t> alive(all.size());
  std::iota(alive.begin(), alive.end(), size_t{0});
  std::vector<std::pair<double, size_t>> by_distance;
  std::vector<Eigen::Vector2d> in_board, in_image;
  while (alive.size() >= kMinMarkers) {
    double worst_error = 0;
    size_t worst = alive.size();  // index into alive
    for (size_t a = 0; a < alive.size(); ++a) {
      const Marker& marker = all[alive[a]];
      // The nearest other markers on the board (ties by index, so the result is deterministic).
      by_distance.clear();
      for (size_t b = 0; b < alive.size(); ++b) {
        if (b != a)
          by_distance.emplace_back((all[alive[b]].centre - marker.centre).squaredNorm(), b);
      }
      const size_t k = std::min(kNeighbours, by_distance.size());
      std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(k),
                        by_distance.end());
      in_board.clear();
      in_image.clear();
      for (size_t m = 0; m < k; ++m) {
        const Marker& other = all[alive[by_distance[m].second]];
        in_board.insert(in_board.end(), other.in_board.begin(), other.in_board.end());
        in_image.insert(in_image.end(), other.in_image.begin(), other.in_image.end());
      }
      const std::optional<Eigen::Matrix3d> homography = FitHomography(in_board, in_image);
      if (!homography) continue;
      std::array<Eigen::Vector2d, 4> predicted;
      bool finite = true;
      for (int j = 0; j < 4; ++j) {
        const Eigen::Vector3d p = *homography * marker.in_board[j].homogeneous();
        predicted[j] = p.hnormalized();
        finite = finite && p.z() > 0 && predicted[j].allFinite();
      }
      if (!finite) continue;
      double side_px = 0, miss_px = 0;
      for (int j = 0; j < 4; ++j) {
        side_px += 0.25 * (predicted[(j + 1) % 4] - predicted[j]).norm();
        miss_px = std::max(miss_px, (marker.in_image[j] - predicted[j]).norm());
      }
      const double error = miss_px / std::max(side_px, 1.0);
      if (error > worst_error) {
        worst_error = error;
        worst = a;
      }
    }
    if (worst == alive.size() || worst_error <= max_error_sides) break;
    alive.erase(alive.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  if (alive.size() == all.size()) return dropped;
  BoardMarkers kept;
  std::vector<bool> keep(all.size(), false);
  for (const size_t i : alive) keep[i] = true;
  for (size_t i = 0; i < all.size(); ++i) {
    BoardMarkers& to = keep[i] ? kept : dropped;
    to.ids.push_back(markers->ids[i]);
    to.corners.push_back(std::move(markers->corners[i]));
    to.recovered.push_back(markers->recovered[i]);
  }
  *markers = std::move(kept);
  return dropped;
}

// The pixel rectangle, clipped to the image, around the board-plane points `in_board` placed by
// `homography` (it may be empty); nullopt if a point lies beyond the horizon.
std::optional<cv::Rect> ImageBounds(const Eigen::Matrix3d& homography,
                                    const std::array<Eigen::Vector2d, 4>& in_board,
                                    const cv::Size& image_size) {
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const Eigen::Vector2d& point : in_board) {
    const Eigen::Vector3d p = homography * point.homogeneous();
    if (!(p.z() > 0) || !p.allFinite()) return std::nullopt;
    x0 = std::min(x0, p.x() / p.z());
    y0 = std::min(y0, p.y() / p.z());
    x1 = std::max(x1, p.x() / p.z());
    y1 = std::max(y1, p.y() / p.z());
  }
  const cv::Rect bounds(cv::Point(static_cast<int>(std::max(-1.0, std::floor(x0))),
                                  static_cast<int>(std::max(-1.0, std::floor(y0)))),
                        cv::Point(static_cast<int>(std::min(1e6, std::ceil(x1))) + 1,
                                  static_cast<int>(std::min(1e6, std::ceil(y1))) + 1));
  return bounds & cv::Rect(0, 0, image_size.width, image_size.height);
}

// The image region where board `spec`'s plate is, predicted by `homography`; nullopt if it
// cannot be predicted (the outline crosses the horizon or misses the image).
std::optional<cv::Rect> BoardRegion(const BoardSpec& spec, const Eigen::Matrix3d& homography,
                                    const cv::Size& image_size) {
  const double m = spec.margin + spec.square_length;
  const std::optional<cv::Rect> region =
      ImageBounds(homography,
                  {Eigen::Vector2d(-m, -m), Eigen::Vector2d(spec.width() + m, -m),
                   Eigen::Vector2d(spec.width() + m, spec.height() + m),
                   Eigen::Vector2d(-m, spec.height() + m)},
                  image_size);
  if (!region || region->area() == 0) return std::nullopt;
  return region;
}

// Whether `homography` places all four corners of marker `id` inside the image, at least
// `border_px` from its edges (OpenCV's detector drops quads closer than 3 px).
bool MarkerPredictedInImage(const BoardSpec& spec, const Eigen::Matrix3d& homography, int id,
                            const cv::Size& image_size, double border_px = 3) {
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector3d p =
        homography * MarkerCornerInBoard(spec, MakeLabel(id, j)).head<2>().homogeneous();
    const bool in = p.z() > 0 && p.allFinite() && p.x() / p.z() >= border_px &&
                    p.y() / p.z() >= border_px &&
                    p.x() / p.z() <= image_size.width - 1 - border_px &&
                    p.y() / p.z() <= image_size.height - 1 - border_px;
    if (!in) return false;
  }
  return true;
}

// How many of the board's markers `homography` places wholly inside the image: the ones a second
// pass could find. Markers cut by the image border are not missing.
int MarkersPredictedInImage(const BoardSpec& spec, const Eigen::Matrix3d& homography,
                            const cv::Size& image_size) {
  int inside = 0;
  for (int id = spec.first_marker_id; id < spec.EndMarkerId(); ++id) {
    inside += MarkerPredictedInImage(spec, homography, id, image_size) ? 1 : 0;
  }
  return inside;
}

// The image windows to search again for board `spec`'s missing markers (predicted wholly in view
// by `homography`, not among `found_ids`): each marker with one square of margin on every side, so
// its white surround and the adaptive threshold's largest window (23 px) fit inside. At the
// paper's 1 m a window is ~55 px wide, where the board's outline is ~300 px: sharpening amplifies
// pixel noise ~9x and OpenCV's contour search slows with it, so the area searched is the cost.
void AppendMissingMarkerWindows(const BoardSpec& spec, const Eigen::Matrix3d& homography,
                                const std::vector<int>& found_ids, const cv::Size& image_size,
                                std::vector<cv::Rect>* windows) {
  const double scale = 1 + 2 * spec.square_length / spec.marker_length;
  for (int id = spec.first_marker_id; id < spec.EndMarkerId(); ++id) {
    if (std::find(found_ids.begin(), found_ids.end(), id) != found_ids.end()) continue;
    if (!MarkerPredictedInImage(spec, homography, id, image_size)) continue;
    std::array<Eigen::Vector2d, 4> corners;
    for (int j = 0; j < 4; ++j) corners[j] = MarkerCornerInBoard(spec, MakeLabel(id, j)).head<2>();
    const Eigen::Vector2d centre = (corners[0] + corners[1] + corners[2] + corners[3]) / 4;
    for (Eigen::Vector2d& corner : corners) corner = centre + scale * (corner - centre);
    const std::optional<cv::Rect> window = ImageBounds(homography, corners, image_size);
    if (!window) {
      // A margin beyond the horizon: the marker itself is in view, so search the whole image.
      windows->push_back(cv::Rect(0, 0, image_size.width, image_size.height));
    } else if (window->area() > 0) {
      windows->push_back(*window);
    }
  }
}

// Replaces overlapping windows by their bounding box until none overlap, so no pixel is
// searched twice for the same marker.
void MergeOverlapping(std::vector<cv::Rect>* windows) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (size_t i = 0; i < windows->size() && !merged; ++i) {
      for (size_t j = i + 1; j < windows->size() && !merged; ++j) {
        if (((*windows)[i] & (*windows)[j]).area() == 0) continue;
        (*windows)[i] |= (*windows)[j];
        windows->erase(windows->begin() + static_cast<std::ptrdiff_t>(j));
        merged = true;
      }
    }
  }
}

}  // namespace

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
  cv::Mat sharpened;  // made when first needed
  auto sharp = [&]() -> const cv::Mat& {
    if (sharpened.empty()) sharpened = SharpenPaperKernel(gray);
    return sharpened;
  };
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
  std::vector<BoardMarkers> found(num_boards);
  std::vector<std::set<int>> inconsistent(num_boards);  // ids dropped by the layout check
  std::set<int> dictionaries;
  for (int b = 0; b < num_boards; ++b) {
    if (considered[b]) dictionaries.insert(boards_->aruco[b].dictionary_opencv_id());
  }
  for (const int dictionary : dictionaries) {
    std::vector<int> boards_of_dictionary;
    for (int b = 0; b < num_boards; ++b) {
      if (considered[b] && boards_->aruco[b].dictionary_opencv_id() == dictionary) {
        boards_of_dictionary.push_back(b);
      }
    }
    // Assigns new markers (ids not yet found) to their boards; returns how many per board.
    auto assign = [&](const aruco_adapter::RawMarkers& raw, bool strays) {
      std::vector<int> added(num_boards, 0);
      for (size_t i = 0; i < raw.ids.size(); ++i) {
        int owner = -1;
        for (const int b : boards_of_dictionary) {
          if (rig_.boards[b].HasMarker(raw.ids[i])) {
            owner = b;
            break;
          }
        }
        if (owner < 0) {
          if (strays) {
            MarkerDetection stray;
            stray.id = raw.ids[i];
            stray.corners = ToQuad(raw.corners[i]);
            detection.markers.push_back(stray);
            ++summary.markers_unassigned;
            ++summary.markers_total;
          }
          continue;
        }
        BoardMarkers& markers = found[owner];
        if (std::find(markers.ids.begin(), markers.ids.end(), raw.ids[i]) != markers.ids.end()) {
          continue;  // already found (a second pass, or the same id twice)
        }
        markers.corners.push_back(raw.corners[i]);
        markers.ids.push_back(raw.ids[i]);
        markers.recovered.push_back(false);
        ++added[owner];
        ++summary.markers_total;
      }
      return added;
    };
    auto refine = [&](const cv::Mat& input, std::vector<std::vector<cv::Point2f>>* rejected) {
      if (!options_.refine_against_board) return;
      for (const int b : boards_of_dictionary) {
        if (found[b].ids.empty()) continue;
        const int recovered = aruco_adapter::RefineAgainstBoard(
            input, boards_->aruco[b], &found[b].corners, &found[b].ids, rejected, parameters);
        found[b].recovered.resize(found[b].ids.size(), true);
        summary.boards[b].markers_recovered += recovered;
        summary.markers_total += recovered;
      }
    };

    // Before the sharpened pass, whose windows the markers found so far place (it may find a
    // dropped marker again, and it is dropped again: counted once).
    auto drop_inconsistent = [&]() {
      if (!(options_.max_marker_inconsistency_sides > 0)) return;
      for (const int b : boards_of_dictionary) {
        const BoardMarkers dropped = DropInconsistentMarkers(
            rig_.boards[b], options_.max_marker_inconsistency_sides, &found[b]);
        for (size_t i = 0; i < dropped.ids.size(); ++i) {
          if (!inconsistent[b].insert(dropped.ids[i]).second) continue;  // kept as first found
          MarkerDetection marker;
          marker.id = dropped.ids[i];
          marker.board = b;
          marker.corners = ToQuad(dropped.corners[i]);
          marker.recovered = dropped.recovered[i];
          detection.inconsistent_markers.push_back(marker);
        }
        summary.boards[b].markers_inconsistent = static_cast<int>(inconsistent[b].size());
        summary.markers_total -= static_cast<int>(dropped.ids.size());
      }
    };

    const bool sharpen_first = options_.sharpen == SharpenMode::kAlways;
    if (sharpen_first) summary.sharpened = true;
    const cv::Mat& first_input = sharpen_first ? sharp() : gray;
    aruco_adapter::RawMarkers raw =
        aruco_adapter::DetectMarkers(first_input, dictionary, parameters);
    assign(raw, /*strays=*/true);
    refine(first_input, &raw.rejected);
    drop_inconsistent();

    if (options_.sharpen == SharpenMode::kWhenMarkersMissing) {
      // Where do boards lack markers that should be in view? Search the sharpened image there.
      std::vector<cv::Rect> windows;
      bool whole_image = false;
      for (const int b : boards_of_dictionary) {
        const BoardSpec& spec = rig_.boards[b];
        const std::optional<Eigen::Matrix3d> homography = BoardHomography(spec, found[b]);
        const int expected = homography ? MarkersPredictedInImage(spec, *homography, gray.size())
                                        : spec.NumMarkers();
        if (found[b].ids.size() >= options_.sharpen_below * expected) continue;
        // A homography fitted to few markers predicts the others too loosely for windows one
        // square wide: then the board's whole outline is searched.
        if (homography && 2 * found[b].ids.size() < static_cast<size_t>(expected)) {
          const std::optional<cv::Rect> outline = BoardRegion(spec, *homography, gray.size());
          if (outline) {
            windows.push_back(*outline);
          } else {
            whole_image = true;
          }
        } else if (homography) {
          AppendMissingMarkerWindows(spec, *homography, found[b].ids, gray.size(), &windows);
        } else {
          whole_image = true;
        }
      }
      if (whole_image) windows = {cv::Rect(0, 0, gray.cols, gray.rows)};
      MergeOverlapping(&windows);
      std::vector<std::vector<cv::Point2f>> rejected;
      for (const cv::Rect& window : windows) {
        summary.sharpened = true;
        aruco_adapter::MarkerDetectorParameters window_parameters = parameters;
        // The same smallest marker in pixels: the rate is relative to the searched image.
        window_parameters.min_marker_perimeter_rate *=
            static_cast<double>(std::max(gray.cols, gray.rows)) /
            std::max(window.width, window.height);
        aruco_adapter::RawMarkers more =
            aruco_adapter::DetectMarkers(sharp()(window), dictionary, window_parameters);
        const cv::Point2f offset(static_cast<float>(window.x), static_cast<float>(window.y));
        for (auto& quad : more.corners) {
          for (cv::Point2f& p : quad) p += offset;
        }
        for (auto& quad : more.rejected) {
          for (cv::Point2f& p : quad) p += offset;
          rejected.push_back(std::move(quad));
        }
        const std::vector<int> added = assign(more, /*strays=*/false);
        for (const int b : boards_of_dictionary) summary.boards[b].markers_sharpened += added[b];
      }
      if (!windows.empty()) {
        refine(sharp(), &rejected);
        drop_inconsistent();
        raw.rejected = std::move(rejected);
      }
    }
    summary.rejected_candidates += static_cast<int>(raw.rejected.size());
  }

  ParallelOptions parallel;
  parallel.num_threads = options_.num_threads;
  const bool edges_first = options_.corner_refinement == CornerRefinement::kEdges;
  const bool from_board = options_.corner_refinement == CornerRefinement::kBoard;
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
    BoardMarkers& markers = found[b];
    std::vector<MarkerQuad> quads;
    for (size_t i = 0; i < markers.ids.size(); ++i) {
      MarkerQuad quad = ToQuad(markers.corners[i]);
      if (edges_first && RefineMarkerByEdges(gray, spec, &quad)) ++stats.markers_refined;
      quads.push_back(quad);
      markers.corners[i] = ToPoints(quad);
    }
    std::vector<int> charuco_ids;
    std::vector<Eigen::Vector2d> charuco_pixels;
    if (options_.charuco_interpolation == CharucoInterpolation::kOpenCv) {
      std::vector<cv::Point2f> charuco;
      aruco_adapter::InterpolateCharucoCorners(gray, boards_->aruco[b], markers.corners,
                                               markers.ids, options_.min_adjacent_markers, &charuco,
                                               &charuco_ids);
      for (const cv::Point2f& p : charuco) charuco_pixels.emplace_back(p.x, p.y);
    } else {
      for (const auto& [id, pixel] : PredictCharucoCorners(
               spec, markers.ids, quads, options_.min_adjacent_markers, gray.size())) {
        charuco_ids.push_back(id);
        charuco_pixels.push_back(pixel);
      }
    }
    if (options_.refine_charuco_corners) {
      RefineCharucoCorners(gray, spec, quads, &charuco_pixels, 1.5, parallel);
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
    if (from_board) {
      std::vector<char> refined(markers.ids.size(), 0);
      ParallelFor(
          markers.ids.size(),
          [&](size_t i) {
            // From the ChArUco corners where there are enough around; else from the edges.
            refined[i] = RefineMarkerFromCharuco(spec, markers.ids[i], charuco_by_id, &quads[i]) ||
                         RefineMarkerByEdges(gray, spec, &quads[i]);
          },
          parallel);
      stats.markers_refined = static_cast<int>(std::count(refined.begin(), refined.end(), 1));
    }
    for (size_t i = 0; i < markers.ids.size(); ++i) {
      MarkerDetection marker;
      marker.id = markers.ids[i];
      marker.board = b;
      marker.corners = quads[i];
      marker.recovered = markers.recovered[i];
      assigned_markers.push_back(marker);
    }
    stats.markers_found = static_cast<int>(markers.ids.size());
  }
  // Assigned markers first (by board, in detection order), then the unassigned ones.
  detection.markers.insert(detection.markers.begin(), assigned_markers.begin(),
                           assigned_markers.end());

  int found_boards = 0;
  std::string found_text;
  for (const BoardDetectionStats& stats : summary.boards) {
    if (stats.considered && stats.markers_found > 0) {
      ++found_boards;
      found_text += (found_text.empty() ? "" : "; ") + stats.name + ": " +
                    std::to_string(stats.markers_found) + "/" +
                    std::to_string(stats.markers_expected) + " markers, " +
                    std::to_string(stats.charuco_corners) + " ChArUco corners";
    }
  }
  summary.success = found_boards > 0;
  if (summary.success) {
    summary.message = found_text;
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
