// Sub-pixel refinement of ChArUco marker corners (our own methods).
//
// Why not OpenCV's: on a ChArUco board a marker corner sits ~2 px (at 1 m with a D415) from the
// chessboard squares, with only a thin white margin between, and next to the marker's own bits.
// cornerSubPix's window then sees several edges and is biased by 0.5-2 px; the contour method is
// bounded by the thresholded contour (~0.7 px RMS). Measured on synthetic views at 1 m, see
// detect_test.cc.
//
// Two methods for marker corners (detect.h: kEdges uses 1; kBoard uses 2, and 1 where 2 cannot):
//  1. Edges: each side of the marker is the step from its black border to the white margin.
//     Along ~L/1.4 profiles across each side (L the side in pixels, away from the corners), the
//     step is located at the centroid of the positive intensity derivative, a line is fitted to
//     the steps, and corners are the intersections of adjacent lines. Two passes. Independent of
//     the chessboard; ~0.15 px RMS at 1 m, biased inwards by up to ~0.3 px when the margin is
//     narrower than 2 px (the next edge's blur overlaps).
//  2. Board: the marker's white square is surrounded by up to 16 ChArUco corners (X-corners,
//     located to ~0.03 px by RefineCharucoCorners); a homography fitted to those within one
//     square of the marker's square (up to three where corners are missing) maps the marker's
//     exact board-frame corners into the image. A planar, locally undistorted board is assumed (a
//     lens distorts a 60 mm patch at 1 m by far less than 0.1 px for D415-class optics).
// Pixels use the pixel-centre convention of sensor/intrinsics.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "rgbdcal/target/board.h"
#include "rgbdcal/util/parallel.h"

namespace rgbdcal {

using MarkerQuad = std::array<Eigen::Vector2d, 4>;  // corners j = 0..3, pixels

// Method 1. `gray` is 8-bit grey. Returns false and leaves `corners` unchanged if a side has too
// few usable profiles (image border, weak contrast) or the result moves a corner by more than
// `max_shift_px`.
bool RefineMarkerByEdges(const cv::Mat& gray, const BoardSpec& board, MarkerQuad* corners,
                         double max_shift_px = 3.0);

// Method 2. `charuco_pixels[id]` is the detected pixel of ChArUco corner `id` of `board`, or NaN
// where it was not detected (size board.NumCharucoCorners()). Needs at least `min_corners` (>= 5)
// corners around the marker and a homography fit with RMS below `max_fit_rms_px` (the worst
// corner is dropped until it is); returns false and leaves `corners` unchanged otherwise, or if a
// corner would move by more than `max_shift_px` (a wrong homography rather than a better corner).
bool RefineMarkerFromCharuco(const BoardSpec& board, int marker_id,
                             const std::vector<Eigen::Vector2d>& charuco_pixels,
                             MarkerQuad* corners, int min_corners = 6, double max_fit_rms_px = 0.3,
                             double max_shift_px = 5.0);

// Re-refines ChArUco (chessboard X-) corners by point symmetry. Around an inner chessboard corner
// the board is point-symmetric (the four squares, and the two markers' black borders, which sit
// diagonally opposite each other) out to the first bits inside the markers, at
// (inset + cell) * sqrt(2) on the board; a symmetric optical blur keeps that symmetry. The corner
// is the centre p minimising sum_d (I(p + d) - I(p - d))^2 over offsets d in a disc of that radius
// (as measured in the image from the distance to the nearest marker corner), on the slightly
// smoothed image, solved by Gauss-Newton. OpenCV 4.6's interpolation instead stops cornerSubPix at
// 0.1 px steps with a 3x3 window near 1 m and leaves 0.2-0.4 px errors, up to 1 px with blur.
// `marker_corners` are the detected corners of the board's markers. A corner whose refinement
// fails (no convergence within `max_shift_px`) is not where the markers predicted it, or not
// symmetric (occluded, glare): it becomes NaN. Returns how many were refined.
int RefineCharucoCorners(const cv::Mat& gray, const BoardSpec& board,
                         const std::vector<MarkerQuad>& marker_corners,
                         std::vector<Eigen::Vector2d>* charuco_pixels, double max_shift_px = 1.5,
                         const ParallelOptions& parallel = {});

// Point-symmetry centre (as above) of the pattern around `start` within `radius_px`, or nullopt
// if Gauss-Newton does not converge within `max_shift_px` of `start`.
std::optional<Eigen::Vector2d> SymmetryCentre(const cv::Mat& gray, const Eigen::Vector2d& start,
                                              double radius_px, double max_shift_px);

// ChArUco corners predicted from the detected markers, as OpenCV's interpolateCornersCharuco does
// without a camera model (a local homography per corner) but without its final cornerSubPix:
// each inner corner is mapped by the homography of the markers in the two white squares touching
// it (both needed when `min_adjacent_markers` is 2, either when 1). Their diagonal placement
// about the corner cancels a common inward or outward bias of the marker corners to first order.
// Returns (id, pixel) pairs in id order; corners predicted within 2 px of the image border (for an
// `image_size` with positive width) are left out.
std::vector<std::pair<int, Eigen::Vector2d>> PredictCharucoCorners(
    const BoardSpec& board, const std::vector<int>& marker_ids,
    const std::vector<MarkerQuad>& marker_corners, int min_adjacent_markers,
    const cv::Size& image_size = cv::Size());

// Least-squares homography (normalised DLT) with dst ~ H * src; nullopt for fewer than 4 points or
// a degenerate configuration.
std::optional<Eigen::Matrix3d> FitHomography(const std::vector<Eigen::Vector2d>& src,
                                             const std::vector<Eigen::Vector2d>& dst);

}  // namespace rgbdcal
