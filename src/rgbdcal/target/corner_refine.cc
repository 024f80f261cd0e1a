#include "rgbdcal/target/corner_refine.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "rgbdcal/geometry/symmetric_eigen.h"
#include "rgbdcal/util/parallel.h"

namespace rgbdcal {
namespace {

// Bilinear intensity at a pixel-centre-convention position; NaN off the image.
double Bilinear(const cv::Mat& gray, const Eigen::Vector2d& p) {
  const double x = p.x(), y = p.y();
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= gray.cols || y0 + 1 >= gray.rows) return NAN;
  const double ax = x - x0, ay = y - y0;
  const uint8_t* r0 = gray.ptr<uint8_t>(y0);
  const uint8_t* r1 = gray.ptr<uint8_t>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
         ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// A line n . x = c with |n| = 1.
struct Line {
  Eigen::Vector2d normal;
  double offset = 0;
};

std::optional<Line> FitLine(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 3) return std::nullopt;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& p : points) scatter += (p - mean) * (p - mean).transpose();
  Line line;
  line.normal = DecomposeSymmetric(scatter).vectors.col(0);  // smallest eigenvalue: across the line
  line.offset = line.normal.dot(mean);
  return line;
}

std::optional<Eigen::Vector2d> Intersect(const Line& a, const Line& b) {
  Eigen::Matrix2d m;
  m << a.normal.transpose(), b.normal.transpose();
  const double det = m.determinant();
  if (std::abs(det) < 1e-6) return std::nullopt;
  return m.inverse() * Eigen::Vector2d(a.offset, b.offset);
}

// Locates the dark-to-bright step along `normal` (pointing out of the marker) near `centre`,
// searching [-inward, outward] px; nullopt if there is no clear step.
std::optional<double> StepOffset(const cv::Mat& gray, const Eigen::Vector2d& centre,
                                 const Eigen::Vector2d& normal, double inward, double outward) {
  constexpr double kStep = 0.25;  // px between derivative samples
  constexpr int kMaxSamples = 64;
  const int first = -static_cast<int>(std::ceil(inward / kStep));
  const int last = static_cast<int>(std::ceil(outward / kStep));
  if (last < first || last - first + 1 > kMaxSamples) return std::nullopt;
  double derivative[kMaxSamples] = {};
  int count = 0;
  for (int k = first; k <= last; ++k, ++count) {
    const double s = k * kStep;
    const double ahead = Bilinear(gray, centre + (s + 0.5) * normal);
    const double behind = Bilinear(gray, centre + (s - 0.5) * normal);
    if (std::isnan(ahead) || std::isnan(behind)) return std::nullopt;
    derivative[count] = ahead - behind;  // intensity per pixel along the normal
  }
  const int peak = static_cast<int>(std::max_element(derivative, derivative + count) - derivative);
  // Weak steps are noise, not the marker's border (8-bit images; the border step is ~100+).
  if (derivative[peak] < 8) return std::nullopt;
  // Centroid of the positive lobe around the peak: exact for any symmetric blur of a step.
  double weight = 0, moment = 0;
  for (int k = peak; k >= 0 && derivative[k] > 0; --k) {
    weight += derivative[k];
    moment += derivative[k] * (first + k) * kStep;
  }
  for (int k = peak + 1; k < count && derivative[k] > 0; ++k) {
    weight += derivative[k];
    moment += derivative[k] * (first + k) * kStep;
  }
  return moment / weight;
}

bool EdgePass(const cv::Mat& gray, double inward_fraction, double outward_fraction,
              MarkerQuad* corners) {
  const MarkerQuad& q = *corners;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : q) centroid += p / 4;
  std::array<Line, 4> lines;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = q[k];
    const Eigen::Vector2d b = q[(k + 1) % 4];
    const double length = (b - a).norm();
    if (length < 4) return false;
    const Eigen::Vector2d along = (b - a) / length;
    Eigen::Vector2d normal(along.y(), -along.x());
    if (normal.dot((a + b) / 2 - centroid) < 0) normal = -normal;
    const double inward = std::max(0.75, inward_fraction * length);
    const double outward = std::max(0.75, outward_fraction * length);
    // Profiles over the middle 70 % of the side, about one per 1.4 px: near the corners the
    // adjacent side's step and the chessboard corner interfere.
    const int profiles = std::max(4, static_cast<int>(std::lround(length * 0.7)));
    std::vector<Eigen::Vector2d> steps;
    steps.reserve(profiles);
    for (int i = 0; i < profiles; ++i) {
      const double t = 0.15 + 0.7 * (i + 0.5) / profiles;
      const Eigen::Vector2d centre = a + t * length * along;
      const std::optional<double> offset = StepOffset(gray, centre, normal, inward, outward);
      if (offset) steps.push_back(centre + *offset * normal);
    }
    if (static_cast<int>(steps.size()) < std::max(3, profiles / 2)) return false;
    const std::optional<Line> line = FitLine(steps);
    if (!line) return false;
    lines[k] = *line;
  }
  MarkerQuad refined;
  for (int k = 0; k < 4; ++k) {
    // Corner k joins side k-1 (from corner k-1 to k) and side k (from k to k+1).
    const std::optional<Eigen::Vector2d> corner = Intersect(lines[(k + 3) % 4], lines[k]);
    if (!corner) return false;
    refined[k] = *corner;
  }
  *corners = refined;
  return true;
}

}  // namespace

bool RefineMarkerByEdges(const cv::Mat& gray, const BoardSpec& board, MarkerQuad* corners,
                         double max_shift_px) {
  const DictionaryInfo* info = FindDictionary(board.dictionary);
  if (info == nullptr || gray.type() != CV_8UC1) return false;
  // Search ranges as fractions of the marker side: inwards less than one bit cell (the first
  // inner edge), outwards less than the white margin (the chessboard square beyond it).
  const double cell = 1.0 / (info->marker_bits + 2);
  const double margin = (board.square_length - board.marker_length) / 2 / board.marker_length;
  MarkerQuad quad = *corners;
  // First pass from the detector's quad (up to ~1.5 px off), second pass around the fitted lines.
  if (!EdgePass(gray, 0.7 * cell, 0.7 * margin, &quad)) return false;
  if (!EdgePass(gray, 0.45 * cell, 0.45 * margin, &quad)) return false;
  for (int k = 0; k < 4; ++k) {
    if (!quad[k].allFinite() || (quad[k] - (*corners)[k]).norm() > max_shift_px) return false;
  }
  *corners = quad;
  return true;
}

std::optional<Eigen::Vector2d> SymmetryCentre(const cv::Mat& gray, const Eigen::Vector2d& start,
                                              double radius_px, double max_shift_px) {
  if (gray.type() != CV_8UC1 || !start.allFinite() || radius_px < 1) return std::nullopt;
  // A smoothed float patch around the start, big enough for every sample of every iteration
  // (samples reach radius + shift from the start, plus one pixel for bilinear interpolation).
  const int half = static_cast<int>(std::ceil(radius_px + max_shift_px)) + 2;
  const int x0 = static_cast<int>(std::lround(start.x())) - half;
  const int y0 = static_cast<int>(std::lround(start.y())) - half;
  const int size = 2 * half + 1;
  if (x0 < 1 || y0 < 1 || x0 + size + 1 > gray.cols || y0 + size + 1 > gray.rows) {
    return std::nullopt;
  }
  // A little symmetric smoothing makes bilinear interpolation of sharp renders or prints smooth
  // enough for Gauss-Newton, and keeps the point symmetry: the binomial [1 2 1] / 4 in x and y
  // (sigma 0.71 px; 0.5-1.0 px do about equally well on synthetic views).
  cv::Mat patch(size, size, CV_32F);
  for (int r = 0; r < size; ++r) {
    const uint8_t* above = gray.ptr<uint8_t>(y0 + r - 1) + x0;
    const uint8_t* row = gray.ptr<uint8_t>(y0 + r) + x0;
    const uint8_t* below = gray.ptr<uint8_t>(y0 + r + 1) + x0;
    float* out = patch.ptr<float>(r);
    for (int c = 0; c < size; ++c) {
      auto column = [&](int k) { return above[k] + 2.0f * row[k] + below[k]; };
      out[c] = (column(c - 1) + 2.0f * column(c) + column(c + 1)) * (1.0f / 16);
    }
  }
  auto sample = [&](const Eigen::Vector2d& p, double* value, Eigen::Vector2d* gradient) {
    const double x = p.x() - x0, y = p.y() - y0;
    const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
    if (ix < 0 || iy < 0 || ix + 1 >= patch.cols || iy + 1 >= patch.rows) return false;
    const double ax = x - ix, ay = y - iy;
    const float* r0 = patch.ptr<float>(iy);
    const float* r1 = patch.ptr<float>(iy + 1);
    const double v00 = r0[ix], v01 = r0[ix + 1], v10 = r1[ix], v11 = r1[ix + 1];
    *value = (1 - ay) * ((1 - ax) * v00 + ax * v01) + ay * ((1 - ax) * v10 + ax * v11);
    *gradient = Eigen::Vector2d((1 - ay) * (v01 - v00) + ay * (v11 - v10),
                                (1 - ax) * (v10 - v00) + ax * (v11 - v01));
    return true;
  };
  // Offsets on a 0.75 px grid in a half disc (d and -d give the same term); 0.5 px is no more
  // accurate on synthetic views, 1 px is ~30 % worse.
  constexpr double spacing = 0.75;
  std::vector<Eigen::Vector2d> offsets;
  const int steps = static_cast<int>(radius_px / spacing);
  for (int j = 0; j <= steps; ++j) {
    for (int i = -steps; i <= steps; ++i) {
      if (j == 0 && i <= 0) continue;
      const Eigen::Vector2d d(spacing * i, spacing * j);
      if (d.norm() <= radius_px) offsets.push_back(d);
    }
  }
  Eigen::Vector2d p = start;
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& d : offsets) {
      double a, b;
      Eigen::Vector2d ga, gb;
      if (!sample(p + d, &a, &ga) || !sample(p - d, &b, &gb)) return std::nullopt;
      const Eigen::Vector2d jacobian = ga - gb;  // of r = I(p + d) - I(p - d) w.r.t. p
      normal += jacobian * jacobian.transpose();
      rhs -= jacobian * (a - b);
    }
    if (normal.determinant() < 1e-9 * (normal.trace() * normal.trace() + 1e-30))
      return std::nullopt;
    Eigen::Vector2d step = normal.ldlt().solve(rhs);
    if (step.norm() > 1.0) step *= 1.0 / step.norm();  // stay in the basin
    p += step;
    if ((p - start).norm() > max_shift_px || !p.allFinite()) return std::nullopt;
    if (step.norm() < 1e-3) break;
  }
  return p;
}

int RefineCharucoCorners(const cv::Mat& gray, const BoardSpec& board,
                         const std::vector<MarkerQuad>& marker_corners,
                         std::vector<Eigen::Vector2d>* charuco_pixels, double max_shift_px,
                         const ParallelOptions& parallel) {
  const DictionaryInfo* info = FindDictionary(board.dictionary);
  if (info == nullptr || gray.type() != CV_8UC1) return 0;
  const double inset = (board.square_length - board.marker_length) / 2;
  const double cell = board.marker_length / (info->marker_bits + 2);
  // Symmetric radius relative to the X-corner-to-marker-corner distance (inset * sqrt(2)).
  const double radius_ratio = 0.9 * (inset + cell) / inset;
  std::vector<char> refined(charuco_pixels->size(), 0);
  ParallelFor(
      charuco_pixels->size(),
      [&](size_t i) {
        Eigen::Vector2d& pixel = (*charuco_pixels)[i];
        if (!pixel.allFinite()) return;
        double nearest = 1e9;
        for (const MarkerQuad& quad : marker_corners) {
          for (const Eigen::Vector2d& corner : quad) {
            nearest = std::min(nearest, (corner - pixel).squaredNorm());
          }
        }
        const double radius = std::clamp(radius_ratio * std::sqrt(nearest), 1.5, 8.0);
        const std::optional<Eigen::Vector2d> centre =
            SymmetryCentre(gray, pixel, radius, max_shift_px);
        if (centre) {
          pixel = *centre;
          refined[i] = 1;
        } else {
          pixel = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
        }
      },
      parallel);
  return static_cast<int>(std::count(refined.begin(), refined.end(), 1));
}

std::vector<std::pair<int, Eigen::Vector2d>> PredictCharucoCorners(
    const BoardSpec& board, const std::vector<int>& marker_ids,
    const std::vector<MarkerQuad>& marker_corners, int min_adjacent_markers,
    const cv::Size& image_size) {
  std::vector<int> index_of(board.NumMarkers(), -1);
  for (size_t i = 0; i < marker_ids.size(); ++i) {
    if (board.HasMarker(marker_ids[i])) {
      index_of[marker_ids[i] - board.first_marker_id] = static_cast<int>(i);
    }
  }
  std::vector<std::pair<int, Eigen::Vector2d>> predicted;
  std::vector<Eigen::Vector2d> in_board, in_image;
  for (int gy = 1; gy < board.squares_y; ++gy) {
    for (int gx = 1; gx < board.squares_x; ++gx) {
      in_board.clear();
      in_image.clear();
      int adjacent = 0;
      for (const auto& [ix, iy] : {std::pair{gx - 1, gy - 1}, std::pair{gx, gy - 1},
                                   std::pair{gx - 1, gy}, std::pair{gx, gy}}) {
        const std::optional<int> id = MarkerInSquare(board, ix, iy);
        if (!id || index_of[*id - board.first_marker_id] < 0) continue;
        ++adjacent;
        const MarkerQuad& quad = marker_corners[index_of[*id - board.first_marker_id]];
        for (int j = 0; j < 4; ++j) {
          in_board.push_back(MarkerCornerInBoard(board, MakeLabel(*id, j)).head<2>());
          in_image.push_back(quad[j]);
        }
      }
      if (adjacent < std::max(1, min_adjacent_markers)) continue;
      const std::optional<Eigen::Matrix3d> homography = FitHomography(in_board, in_image);
      if (!homography) continue;
      const int id = *CharucoCornerAtGrid(board, gx, gy);
      // FitHomography scales H(2, 2) to 1, so points near the markers have h.z() > 0.
      const Eigen::Vector3d h =
          *homography * CharucoCornerInBoard(board, id).head<2>().homogeneous();
      if (!(h.z() > 0)) continue;
      const Eigen::Vector2d pixel = h.hnormalized();
      if (!pixel.allFinite()) continue;
      if (image_size.width > 0 &&
          (pixel.x() < 2 || pixel.y() < 2 || pixel.x() > image_size.width - 3 ||
           pixel.y() > image_size.height - 3)) {
        continue;
      }
      predicted.emplace_back(id, pixel);
    }
  }
  return predicted;
}

std::optional<Eigen::Matrix3d> FitHomography(const std::vector<Eigen::Vector2d>& src,
                                             const std::vector<Eigen::Vector2d>& dst) {
  const size_t n = src.size();
  if (n < 4 || dst.size() != n) return std::nullopt;
  // Hartley normalisation: centroid at the origin, mean distance sqrt(2).
  auto normaliser = [](const std::vector<Eigen::Vector2d>& points) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    double distance = 0;
    for (const Eigen::Vector2d& p : points) distance += (p - mean).norm();
    distance /= static_cast<double>(points.size());
    const double scale = distance > 0 ? std::sqrt(2.0) / distance : 1.0;
    Eigen::Matrix3d t;
    t << scale, 0, -scale * mean.x(), 0, scale, -scale * mean.y(), 0, 0, 1;
    return t;
  };
  const Eigen::Matrix3d ts = normaliser(src);
  const Eigen::Matrix3d td = normaliser(dst);
  // The DLT in normalised coordinates with h(2, 2) = 1, so 8 unknowns in a linear least-squares
  // problem whose normal equations LDLT solves (an eigen-decomposition of the 9x9 normal matrix
  // cost ~4x more). Fixing h(2, 2) is safe: it is the homogeneous scale at src's centroid, a
  // convex combination of points that map to finite pixels, so it cannot be 0.
  Eigen::Matrix<double, 8, 8> normal = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> rhs = Eigen::Matrix<double, 8, 1>::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = ts * src[i].homogeneous();
    const Eigen::Vector3d d = td * dst[i].homogeneous();
    Eigen::Matrix<double, 8, 1> r1, r2;
    r1 << s.x(), s.y(), 1, 0, 0, 0, -d.x() * s.x(), -d.x() * s.y();
    r2 << 0, 0, 0, s.x(), s.y(), 1, -d.y() * s.x(), -d.y() * s.y();
    normal.selfadjointView<Eigen::Lower>().rankUpdate(r1);
    normal.selfadjointView<Eigen::Lower>().rankUpdate(r2);
    rhs += d.x() * r1 + d.y() * r2;
  }
  const Eigen::Matrix<double, 8, 8> full = normal.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(full);
  // A unique solution needs a well-conditioned system (not all points on one line).
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-14)) return std::nullopt;
  const Eigen::Matrix<double, 8, 1> h = ldlt.solve(rhs);
  if (!h.allFinite()) return std::nullopt;
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1;
  Eigen::Matrix3d homography = td.inverse() * hn * ts;
  if (std::abs(homography(2, 2)) < 1e-15 || !homography.allFinite()) return std::nullopt;
  homography /= homography(2, 2);
  return homography;
}

bool RefineMarkerFromCharuco(const BoardSpec& board, int marker_id,
                             const std::vector<Eigen::Vector2d>& charuco_pixels,
                             MarkerQuad* corners, int min_corners, double max_fit_rms_px,
                             double max_shift_px) {
  if (!board.HasMarker(marker_id) ||
      static_cast<int>(charuco_pixels.size()) != board.NumCharucoCorners()) {
    return false;
  }
  const Eigen::Vector2i square = MarkerSquare(board, marker_id);
  std::vector<Eigen::Vector2d> in_board, in_image;
  // Grid points of the marker's square and the ring one square further out; up to three rings
  // for squares at the board's corners or next to missing markers, with fewer inner corners.
  for (int ring = 1; ring <= 3 && static_cast<int>(in_board.size()) < min_corners; ++ring) {
    in_board.clear();
    in_image.clear();
    for (int gy = square.y() - ring; gy <= square.y() + 1 + ring; ++gy) {
      for (int gx = square.x() - ring; gx <= square.x() + 1 + ring; ++gx) {
        const std::optional<int> id = CharucoCornerAtGrid(board, gx, gy);
        if (!id || !charuco_pixels[*id].allFinite()) continue;
        in_board.push_back(CharucoCornerInBoard(board, *id).head<2>());
        in_image.push_back(charuco_pixels[*id]);
      }
    }
  }
  // Robust to a few bad ChArUco corners: drop the worst-fitting one until the fit is good.
  std::optional<Eigen::Matrix3d> homography;
  while (static_cast<int>(in_board.size()) >= std::max(5, min_corners)) {
    homography = FitHomography(in_board, in_image);
    if (!homography) return false;
    double squared = 0, worst = -1;
    size_t worst_index = 0;
    for (size_t i = 0; i < in_board.size(); ++i) {
      const double e =
          ((*homography * in_board[i].homogeneous()).hnormalized() - in_image[i]).squaredNorm();
      squared += e;
      if (e > worst) {
        worst = e;
        worst_index = i;
      }
    }
    if (std::sqrt(squared / in_board.size()) <= max_fit_rms_px) break;
    homography.reset();
    in_board.erase(in_board.begin() + worst_index);
    in_image.erase(in_image.begin() + worst_index);
  }
  if (!homography) return false;
  MarkerQuad predicted;
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector2d xy = MarkerCornerInBoard(board, MakeLabel(marker_id, j)).head<2>();
    predicted[j] = (*homography * xy.homogeneous()).hnormalized();
    if (!predicted[j].allFinite() || (predicted[j] - (*corners)[j]).norm() > max_shift_px) {
      return false;
    }
  }
  *corners = predicted;
  return true;
}

}  // namespace rgbdcal
