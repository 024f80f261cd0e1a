#include "rgbdcal/target/synthetic_view.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

namespace rgbdcal::testing {
namespace {

// A plate's plane in camera coordinates and the inverse pose.
struct Plane {
  const BoardPattern* pattern;
  Rigid3d board_from_cam;
  Eigen::Vector3d normal_in_cam;
  double offset;    // normal . x = offset on the plane
  cv::Rect pixels;  // pixels whose footprint the plate can reach
};

// The plate's projected outline's box, a pixel wider each way for samples off the pixel centre;
// the whole image for a lens with distortion (curved edges) or a plate reaching behind the camera.
cv::Rect PlatePixels(const BoardSpec& board, const Rigid3d& cam_from_board,
                     const Intrinsics& intrinsics) {
  const cv::Rect whole(0, 0, intrinsics.width, intrinsics.height);
  if (intrinsics.HasDistortion()) return whole;
  double u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  for (double x : {-board.margin, board.width() + board.margin}) {
    for (double y : {-board.margin, board.height() + board.margin}) {
      const Eigen::Vector3d corner = cam_from_board * Eigen::Vector3d(x, y, 0);
      if (!(corner.z() > 1e-6)) return whole;
      const Eigen::Vector2d pixel = intrinsics.Project(corner);
      u_min = std::min(u_min, pixel.x());
      u_max = std::max(u_max, pixel.x());
      v_min = std::min(v_min, pixel.y());
      v_max = std::max(v_max, pixel.y());
    }
  }
  const double u0 = std::max(0.0, std::floor(u_min) - 1), v0 = std::max(0.0, std::floor(v_min) - 1);
  const double u1 = std::min<double>(intrinsics.width, std::ceil(u_max) + 2);
  const double v1 = std::min<double>(intrinsics.height, std::ceil(v_max) + 2);
  if (!(u1 > u0 && v1 > v0)) return cv::Rect();
  return cv::Rect(static_cast<int>(u0), static_cast<int>(v0), static_cast<int>(u1 - u0),
                  static_cast<int>(v1 - v0));
}

std::vector<Plane> Planes(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics) {
  std::vector<Plane> planes;
  for (const PlacedBoard& b : boards) {
    Plane plane;
    plane.pattern = b.pattern;
    plane.board_from_cam = b.cam_from_board.Inverse();
    plane.normal_in_cam = b.cam_from_board.rotation * Eigen::Vector3d::UnitZ();
    plane.offset = plane.normal_in_cam.dot(b.cam_from_board.translation);
    plane.pixels = PlatePixels(b.pattern->spec(), b.cam_from_board, intrinsics);
    planes.push_back(plane);
  }
  return planes;
}

// Whether any plate can reach pixel (u, v): elsewhere every ray misses them all.
bool AnyPlateReaches(const std::vector<Plane>& planes, int u, int v) {
  for (const Plane& plane : planes) {
    if (plane.pixels.contains(cv::Point(u, v))) return true;
  }
  return false;
}

// Nearest plate hit by the ray through `ray` (z = 1): reflectance and depth, or depth = inf.
std::pair<double, double> Trace(const std::vector<Plane>& planes, const Eigen::Vector3d& ray) {
  double best_z = std::numeric_limits<double>::infinity();
  double best_value = -1;
  for (const Plane& plane : planes) {
    const double denominator = plane.normal_in_cam.dot(ray);
    if (std::abs(denominator) < 1e-12) continue;
    const double z = plane.offset / denominator;
    if (z <= 0 || z >= best_z) continue;
    const Eigen::Vector3d in_board = plane.board_from_cam * (z * ray);
    const double value = plane.pattern->ReflectanceAt(in_board.head<2>());
    if (value < 0) continue;  // beyond the plate
    best_z = z;
    best_value = value;
  }
  return {best_value, best_z};
}

}  // namespace

cv::Mat RenderGray(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                   const RenderOptions& options) {
  const std::vector<Plane> planes = Planes(boards, intrinsics);
  cv::Mat image(intrinsics.height, intrinsics.width, CV_32FC1);
  const int n = options.supersampling;
  // A pixel no plate reaches: n x n background samples, summed as below.
  double background_sum = 0;
  for (int i = 0; i < n * n; ++i) background_sum += options.background;
  const float background = static_cast<float>(background_sum / (n * n));
  for (int v = 0; v < intrinsics.height; ++v) {
    float* row = image.ptr<float>(v);
    for (int u = 0; u < intrinsics.width; ++u) {
      if (!AnyPlateReaches(planes, u, v)) {
        row[u] = background;
        continue;
      }
      double sum = 0;
      for (int a = 0; a < n; ++a) {
        for (int b = 0; b < n; ++b) {
          const Eigen::Vector2d sample(u - 0.5 + (b + 0.5) / n, v - 0.5 + (a + 0.5) / n);
          const Eigen::Vector3d ray = intrinsics.Deproject(sample, 1.0);
          const double value = Trace(planes, ray).first;
          sum += value < 0 ? options.background
                           : options.black + value * (options.white - options.black);
        }
      }
      row[u] = static_cast<float>(sum / (n * n));
    }
  }
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(image, image, cv::Size(0, 0), options.blur_sigma_px);
  }
  if (options.noise_sigma > 0) {
    std::mt19937_64 rng(options.seed);
    std::normal_distribution<float> noise(0.f, static_cast<float>(options.noise_sigma));
    for (int v = 0; v < image.rows; ++v) {
      float* row = image.ptr<float>(v);
      for (int u = 0; u < image.cols; ++u) row[u] += noise(rng);
    }
  }
  cv::Mat gray;
  image.convertTo(gray, CV_8UC1);  // rounds and saturates
  return gray;
}

ColorImage RenderColor(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                       const RenderOptions& options) {
  ColorImage color;
  cv::cvtColor(RenderGray(boards, intrinsics, options), color.data, cv::COLOR_GRAY2RGB);
  return color;
}

DepthImage RenderDepth(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                       double depth_units_m) {
  const std::vector<Plane> planes = Planes(boards, intrinsics);
  DepthImage depth(intrinsics.width, intrinsics.height, depth_units_m);
  for (int v = 0; v < intrinsics.height; ++v) {
    uint16_t* row = depth.data.ptr<uint16_t>(v);
    for (int u = 0; u < intrinsics.width; ++u) {
      if (!AnyPlateReaches(planes, u, v)) {
        row[u] = 0;
        continue;
      }
      const Eigen::Vector3d ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0);
      const double z = Trace(planes, ray).second;
      const double value = std::round(z / depth_units_m);
      row[u] = std::isfinite(z) && value < 65535 ? static_cast<uint16_t>(value) : 0;
    }
  }
  return depth;
}

DepthImage AddDepthNoise(const DepthImage& depth, const DepthNoise& noise) {
  DepthImage noisy = depth.Clone();
  std::mt19937_64 rng(noise.seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int v = 0; v < noisy.height(); ++v) {
    uint16_t* row = noisy.data.ptr<uint16_t>(v);
    for (int u = 0; u < noisy.width(); ++u) {
      if (row[u] == 0) continue;
      double z = row[u] * noisy.depth_units_m;
      z += gauss(rng) * noise.sigma_at_1m * z * z;
      if (uniform(rng) < noise.flying) z *= 1.05 + 0.45 * uniform(rng);
      if (uniform(rng) < noise.dropout) z = 0;
      const double value = std::round(z / noisy.depth_units_m);
      row[u] = value > 0 && value < 65535 ? static_cast<uint16_t>(value) : 0;
    }
  }
  return noisy;
}

Intrinsics D415ColorIntrinsics() {
  Intrinsics k;
  k.width = 1280;
  k.height = 720;
  k.fx = 640.0 / std::tan(DegToRad(69.4 / 2));
  k.fy = k.fx;
  k.cx = 639.5;
  k.cy = 359.5;
  return k;
}

Rigid3d LookAtBoard(const BoardSpec& board, double distance_m, double yaw_deg, double pitch_deg,
                    double roll_deg, const Eigen::Vector2d& offset_m) {
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(DegToRad(roll_deg), Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(DegToRad(yaw_deg), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(DegToRad(pitch_deg), Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d centre_in_board(board.width() / 2, board.height() / 2, 0);
  const Eigen::Vector3d centre_in_cam(offset_m.x(), offset_m.y(), distance_m);
  return Rigid3d(rotation, centre_in_cam - rotation * centre_in_board);
}

}  // namespace rgbdcal::testing
