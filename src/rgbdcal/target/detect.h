// Finding a rig's ChArUco boards in a colour image (paper §2.4-2.5, the authors' program's steps,
// plus sub-pixel refinement).
//
// Steps, per image:
//  1. Grey conversion; sharpening with the paper's 3x3 kernel [-1 -1 -1; -1 9 -1; -1 -1 -1]
//     (on grey; the kernel is linear, so this equals sharpening each colour channel and then
//     converting, up to clipping) always, never, or where markers are missing (SharpenMode).
//  2. Marker detection (OpenCV's detectMarkers), once per dictionary the considered boards use.
//  3. Assignment of markers to boards: a board is *considered* for a view when the rig's `views`
//     assigns that view to it, or, without an assignment, always. A marker goes to the considered
//     board whose id range holds it; when several do (boards sharing ids, as the cuboid's), it goes
//     to the first and the boards are flagged ambiguous.
//  4. Refinement against each board (refineDetectedMarkers): markers the detector rejected but the
//     board's layout predicts are recovered.
//  5. Sub-pixel refinement of marker corners (corner_refine.h): kEdges before interpolation.
//  6. ChArUco corner interpolation by local homographies of the adjacent markers (OpenCV's
//     interpolateCornersCharuco, or the same without its cornerSubPix), then our refinement of
//     those corners by point symmetry (corner_refine.h).
//  7. With CornerRefinement::kBoard, marker corners from local homographies of the ChArUco
//     corners; markers without enough ChArUco corners around them fall back to kEdges.
// Pixels are in the pixel-centre convention of sensor/intrinsics.h; colour images are RGB.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/target/rig.h"

namespace rgbdcal {

enum class CornerRefinement {
  kNone,           // corners of the detector's polygon (integer contour pixels)
  kOpenCvSubpix,   // OpenCV's cornerSubPix (biased on ChArUco marker corners)
  kOpenCvContour,  // OpenCV's contour line fit
  kEdges,          // our edge-line fit (corner_refine.h, method 1)
  kBoard,          // kEdges, then from the ChArUco corners around each marker (method 2)
};
// "none", "opencv_subpix", "opencv_contour", "edges", "board".
const char* CornerRefinementName(CornerRefinement refinement);
std::optional<CornerRefinement> ParseCornerRefinement(const std::string& name);

// When to detect markers on the sharpened image (paper §2.4).
enum class SharpenMode {
  kNever,
  kAlways,  // the paper's program: every image, before detection
  // Detect on the plain image first; where a considered board then lacks markers (fewer than
  // DetectionOptions::sharpen_below of those the found ones predict wholly inside the image),
  // detect again on the sharpened image, around each missing marker as the markers found predict
  // it (the whole image if none were found). The paper's kernel amplifies pixel noise ~9x, which
  // makes OpenCV's contour search 8-15x slower on noisy 1280x720 images; this keeps its benefit
  // (markers at 45 deg and 1.3 m) where it is needed, and only there.
  kWhenMarkersMissing,
};
// "never", "always", "when_missing".
const char* SharpenModeName(SharpenMode mode);
std::optional<SharpenMode> ParseSharpenMode(const std::string& name);

// How ChArUco corners are first placed, before the point-symmetry refinement.
enum class CharucoInterpolation {
  kOpenCv,  // interpolateCornersCharuco (local homographies, then its own cornerSubPix)
  // The same local homographies without OpenCV's cornerSubPix (corner_refine.h,
  // PredictCharucoCorners): the point-symmetry refinement replaces it, at a fraction of the cost.
  kLocalHomography,
};

struct DetectionOptions {
  SharpenMode sharpen = SharpenMode::kWhenMarkersMissing;
  // For kWhenMarkersMissing: a board with fewer than this fraction of its markers in view found
  // is searched again on the sharpened image (1: whenever one in view is missing).
  double sharpen_below = 1.0;
  // refineDetectedMarkers against each considered board.
  bool refine_against_board = true;
  CornerRefinement corner_refinement = CornerRefinement::kBoard;
  CharucoInterpolation charuco_interpolation = CharucoInterpolation::kLocalHomography;
  // Refine the interpolated ChArUco corners by point symmetry (corner_refine.h).
  bool refine_charuco_corners = true;
  // A ChArUco corner is interpolated when at least this many of its adjacent markers are found
  // (OpenCV's minMarkers, 1 or 2).
  int min_adjacent_markers = 2;
  // OpenCV's adaptive threshold windows (px), as OpenCV's defaults.
  int adaptive_threshold_window_min = 3;
  int adaptive_threshold_window_max = 23;
  int adaptive_threshold_window_step = 10;
  // Smallest marker perimeter as a fraction of the larger image side. OpenCV's default, 0.03, is
  // ~10 px sides at 1280 px: the paper's 15.56 mm markers at 1.3 m and 25 deg tilt fall below it
  // (46 of 63 markers found on a synthetic view; 59 with 0.02; detect_test.cc).
  double min_marker_perimeter_rate = 0.02;
  // A marker whose corners miss, by more than this many of its sides, where the homography of its
  // nearest found neighbours puts them is dropped (a wrong id or corner order; 0: keep all).
  double max_marker_inconsistency_sides = 0.3;
  // Threads for the per-corner refinements (util/parallel.h: 0 all, 1 inline). Results do not
  // depend on it. Inline by default: the ~170 refinements of a view take ~1 ms in all, less than
  // handing them to the thread pool costs (the 1280x720 benchmark, bench/target_bench.cc, is
  // faster inline in both wall and CPU time), and pipelines run views in parallel already.
  int num_threads = 1;

  bool Check() const;
};

struct MarkerDetection {
  int id = 0;      // dictionary id
  int board = -1;  // index into RigSpec::boards; -1: no considered board has this id
  std::array<Eigen::Vector2d, 4> corners;  // px, j = 0..3 in OpenCV's order (board.h)
  bool recovered = false;  // found by refinement against the board, not by the detector
};

struct CharucoCornerDetection {
  int id = 0;  // ChArUco corner id on its board (board.h)
  int board = 0;
  Eigen::Vector2d pixel;
};

// Per board of the rig.
struct BoardDetectionStats {
  std::string name;
  bool considered = true;     // assigned to this view (or no assignment)
  int markers_found = 0;      // including recovered ones
  int markers_recovered = 0;  // by refinement against the board
  int markers_sharpened = 0;  // found only on the sharpened image (kWhenMarkersMissing)
  int markers_expected = 0;   // markers on the board
  int markers_refined = 0;    // whose corners the chosen refinement improved
  int markers_inconsistent =
      0;                     // dropped: their neighbours place them elsewhere (not counted found)
  int charuco_corners = 0;   // interpolated and kept
  int charuco_rejected = 0;  // interpolated but dropped by the re-refinement (not symmetric)
  int charuco_expected = 0;  // inner corners of the board
  bool ambiguous = false;    // shares ids with another considered board
  std::string note;          // why not considered / what the ambiguity is
};

struct DetectionSummary {
  bool success = false;  // at least one marker of a considered board
  std::string message;
  int markers_total = 0;        // decoded markers of every dictionary used
  int markers_unassigned = 0;   // ids no considered board holds
  int rejected_candidates = 0;  // quads that did not decode (after recovery)
  bool sharpened = false;       // the sharpened image was searched
  double time_ms = 0;
  std::vector<BoardDetectionStats> boards;  // one per rig board, same order
};

struct Detection {
  std::vector<MarkerDetection> markers;  // assigned ones first by board, then unassigned
  // Markers dropped because their board's layout puts them elsewhere (DetectionOptions's
  // max_marker_inconsistency_sides), where they were found: not in `markers`, not used.
  std::vector<MarkerDetection> inconsistent_markers;
  std::vector<CharucoCornerDetection> charuco_corners;
  DetectionSummary summary;

  // The markers / ChArUco corners of one board.
  std::vector<const MarkerDetection*> MarkersOf(int board) const;
  std::vector<const CharucoCornerDetection*> CharucoCornersOf(int board) const;
};

// Detects a rig's boards. Construct once per rig and options (it builds OpenCV's boards); Detect()
// is const and may run concurrently on several images.
class BoardDetector {
 public:
  // Throws InputError if the rig fails RigSpec::Check, std::invalid_argument for bad options.
  BoardDetector(RigSpec rig, DetectionOptions options = {});
  ~BoardDetector();
  BoardDetector(BoardDetector&&) noexcept;
  BoardDetector& operator=(BoardDetector&&) noexcept;

  const RigSpec& rig() const { return rig_; }
  const DetectionOptions& options() const { return options_; }

  // `image` is CV_8UC1 grey or CV_8UC3 RGB (as ColorImage). `view` is the camera position, used
  // with the rig's `views`; nullopt considers every board.
  Detection Detect(const cv::Mat& image, std::optional<int> view = std::nullopt) const;
  Detection Detect(const ColorImage& image, std::optional<int> view = std::nullopt) const {
    return Detect(image.data, view);
  }

 private:
  struct Boards;
  RigSpec rig_;
  DetectionOptions options_;
  std::unique_ptr<Boards> boards_;
};

// The paper's sharpening (§2.4): filter2D with [-1 -1 -1; -1 9 -1; -1 -1 -1], same depth,
// saturated. (A local copy of the one-line filter so target/ does not depend on depth/.)
cv::Mat SharpenPaperKernel(const cv::Mat& image);

}  // namespace rgbdcal
