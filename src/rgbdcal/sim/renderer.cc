#include "rgbdcal/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace rgbdcal::sim {
namespace {

// The near plane: a renderer needs one to bound what a surface reaching behind the camera covers.
constexpr double kNearM = 1e-3;

// A rectangle in the camera frame, ready for per-pixel intersection: for a ray (x, y, 1) the
// surface-frame direction is R * ray, linear in x and y, so each pixel costs a few multiply-adds.
struct CameraRectangle {
  Eigen::Matrix3d R;  // surface_from_cam rotation
  Eigen::Vector3d o;  // camera centre in the surface frame
  double width = 0, height = 0;
  bool two_sided = false;
  PixelRays::Span pixels;  // pixels whose footprint the rectangle can cover

  // Z (== distance along a ray of unit camera z) of the hit of ray (x, y, 1), or -1; sets (s, t).
  double Intersect(double x, double y, Eigen::Vector2d* st) const {
    const double dz = R(2, 0) * x + R(2, 1) * y + R(2, 2);
    if (dz == 0 || (!two_sided && dz >= 0)) return -1;
    const double z = -o.z() / dz;
    if (z < kNearM) return -1;
    const double s = o.x() + z * (R(0, 0) * x + R(0, 1) * y + R(0, 2));
    const double t = o.y() + z * (R(1, 0) * x + R(1, 1) * y + R(1, 2));
    if (s < 0 || s > width || t < 0 || t > height) return -1;
    *st = Eigen::Vector2d(s, t);
    return z;
  }
};

// The pixels a rectangle can cover: the rays through it are those through the rectangle clipped
// to Z >= near (a convex polygon, so their (x, y) = (X, Y) / Z lie in its vertices' box).
PixelRays::Span PixelsOf(const Rectangle& rectangle, const Rigid3d& cam_from_base,
                         const PixelRays& rays) {
  std::vector<Eigen::Vector3d> polygon;
  for (const Eigen::Vector2d& st : {Eigen::Vector2d(0, 0), Eigen::Vector2d(rectangle.width_m, 0),
                                    Eigen::Vector2d(rectangle.width_m, rectangle.height_m),
                                    Eigen::Vector2d(0, rectangle.height_m)}) {
    polygon.push_back(cam_from_base *
                      (rectangle.base_from_surface * Eigen::Vector3d(st.x(), st.y(), 0)));
  }
  // Sutherland-Hodgman against the one plane Z = near.
  std::vector<Eigen::Vector3d> clipped;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector3d& a = polygon[i];
    const Eigen::Vector3d& b = polygon[(i + 1) % polygon.size()];
    const bool a_in = a.z() >= kNearM, b_in = b.z() >= kNearM;
    if (a_in) clipped.push_back(a);
    if (a_in != b_in) clipped.push_back(a + (b - a) * ((kNearM - a.z()) / (b.z() - a.z())));
  }
  if (clipped.empty()) return {};
  double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
  for (const Eigen::Vector3d& p : clipped) {
    // A vertex made by the clip may sit a rounding error before the plane.
    const double z = std::max(p.z(), kNearM);
    x_min = std::min(x_min, p.x() / z);
    x_max = std::max(x_max, p.x() / z);
    y_min = std::min(y_min, p.y() / z);
    y_max = std::max(y_max, p.y() / z);
  }
  return rays.PixelsOf(x_min, x_max, y_min, y_max);
}

// Every rectangle the camera can see, in the camera frame.
std::vector<CameraRectangle> PrepareView(const Scene& scene, const PixelRays& rays,
                                         const Rigid3d& base_from_cam) {
  const Rigid3d cam_from_base = base_from_cam.Inverse();
  std::vector<CameraRectangle> view(scene.rectangles.size());
  for (size_t i = 0; i < scene.rectangles.size(); ++i) {
    const Rectangle& rectangle = scene.rectangles[i];
    const Rigid3d surface_from_cam = rectangle.base_from_surface.Inverse() * base_from_cam;
    CameraRectangle& r = view[i];
    r.R = surface_from_cam.RotationMatrix();
    r.o = surface_from_cam.translation;
    r.width = rectangle.width_m;
    r.height = rectangle.height_m;
    r.two_sided = rectangle.two_sided;
    // A one-sided surface seen from behind covers nothing.
    if (r.two_sided || r.o.z() > 0) r.pixels = PixelsOf(rectangle, cam_from_base, rays);
  }
  return view;
}

}  // namespace

PixelRays::PixelRays(const Intrinsics& intrinsics)
    : intrinsics_(intrinsics),
      rays_(static_cast<size_t>(intrinsics.width) * intrinsics.height),
      row_y_min_(intrinsics.height, INFINITY),
      row_y_max_(intrinsics.height, -INFINITY),
      row_x_increasing_(intrinsics.height, 1) {
  const int width = intrinsics.width, height = intrinsics.height;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector2d ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0).head<2>();
      rays_[static_cast<size_t>(v) * width + u] = ray;
      row_y_min_[v] = std::min(row_y_min_[v], ray.y());
      row_y_max_[v] = std::max(row_y_max_[v], ray.y());
      if (u > 0) {
        const Eigen::Vector2d& left = at(u - 1, v);
        if (!(ray.x() > left.x())) row_x_increasing_[v] = 0;
      }
    }
  }
  double x_along_row = 0, y_along_row = 0, x_along_column = 0, y_along_column = 0;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      if (u > 0) {
        x_along_row = std::max(x_along_row, std::abs(at(u, v).x() - at(u - 1, v).x()));
        y_along_row = std::max(y_along_row, std::abs(at(u, v).y() - at(u - 1, v).y()));
      }
      if (v > 0) {
        x_along_column = std::max(x_along_column, std::abs(at(u, v).x() - at(u, v - 1).x()));
        y_along_column = std::max(y_along_column, std::abs(at(u, v).y() - at(u, v - 1).y()));
      }
    }
  }
  // A footprint reaches half a step each way; a whole step is kept for the lens's curvature.
  footprint_x_ = x_along_row + x_along_column;
  footprint_y_ = y_along_row + y_along_column;
}

PixelRays::Span PixelRays::PixelsOf(double x_min, double x_max, double y_min, double y_max) const {
  x_min -= footprint_x_;
  x_max += footprint_x_;
  y_min -= footprint_y_;
  y_max += footprint_y_;
  Span span;
  const int width = intrinsics_.width;
  int first = -1, last = -1;
  std::vector<std::pair<int, int>> columns(intrinsics_.height, {0, 0});
  for (int v = 0; v < intrinsics_.height; ++v) {
    if (row_y_max_[v] < y_min || row_y_min_[v] > y_max) continue;
    std::pair<int, int>& c = columns[v];
    if (row_x_increasing_[v]) {
      const Eigen::Vector2d* row = &rays_[static_cast<size_t>(v) * width];
      c.first = static_cast<int>(
          std::lower_bound(row, row + width, x_min,
                           [](const Eigen::Vector2d& ray, double x) { return ray.x() < x; }) -
          row);
      c.second = static_cast<int>(
          std::upper_bound(row, row + width, x_max,
                           [](double x, const Eigen::Vector2d& ray) { return x < ray.x(); }) -
          row);
    } else {
      c = {0, width};
    }
    if (c.first >= c.second) continue;
    if (first < 0) first = v;
    last = v;
  }
  if (first < 0) return span;
  span.rows_begin = first;
  span.columns.assign(columns.begin() + first, columns.begin() + last + 1);
  return span;
}

GeometryBuffer RenderGeometry(const Scene& scene, const Intrinsics& intrinsics,
                              const Rigid3d& base_from_cam) {
  return RenderGeometry(scene, PixelRays(intrinsics), base_from_cam);
}

GeometryBuffer RenderGeometry(const Scene& scene, const PixelRays& rays,
                              const Rigid3d& base_from_cam) {
  const Intrinsics& intrinsics = rays.intrinsics();
  GeometryBuffer buffer;
  buffer.z_m = cv::Mat1f(intrinsics.height, intrinsics.width, 0.0f);
  buffer.surface = cv::Mat1i(intrinsics.height, intrinsics.width, -1);
  buffer.cos_incidence = cv::Mat1f(intrinsics.height, intrinsics.width, 0.0f);
  const std::vector<CameraRectangle> view = PrepareView(scene, rays, base_from_cam);
  // Rasterise rectangle by rectangle over the pixels it can cover, keeping the nearest hit (a
  // z-buffer).
  for (size_t i = 0; i < view.size(); ++i) {
    const CameraRectangle& r = view[i];
    for (size_t row = 0; row < r.pixels.columns.size(); ++row) {
      const int v = r.pixels.rows_begin + static_cast<int>(row);
      float* z_row = buffer.z_m[v];
      int* surface_row = buffer.surface[v];
      float* cos_row = buffer.cos_incidence[v];
      for (int u = r.pixels.columns[row].first; u < r.pixels.columns[row].second; ++u) {
        const Eigen::Vector2d& ray = rays.at(u, v);
        Eigen::Vector2d st;
        const double z = r.Intersect(ray.x(), ray.y(), &st);
        if (z <= 0 || (z_row[u] > 0 && z >= z_row[u])) continue;
        z_row[u] = static_cast<float>(z);
        surface_row[u] = static_cast<int>(i);
        const double dz = r.R(2, 0) * ray.x() + r.R(2, 1) * ray.y() + r.R(2, 2);
        cos_row[u] = static_cast<float>(std::abs(dz) / std::sqrt(ray.squaredNorm() + 1.0));
      }
    }
  }
  return buffer;
}

cv::Mat3f RenderRadiance(const Scene& scene, const Intrinsics& intrinsics,
                         const Rigid3d& base_from_cam, const GeometryBuffer& geometry,
                         const RadianceOptions& options) {
  return RenderRadiance(scene, PixelRays(intrinsics), base_from_cam, geometry, options);
}

cv::Mat3f RenderRadiance(const Scene& scene, const PixelRays& rays, const Rigid3d& base_from_cam,
                         const GeometryBuffer& geometry, const RadianceOptions& options) {
  const Intrinsics& intrinsics = rays.intrinsics();
  const Eigen::Vector3f kVoid(0.05f, 0.05f, 0.06f);  // nothing hit: dark, far away
  cv::Mat3f radiance(intrinsics.height, intrinsics.width, cv::Vec3f(0, 0, 0));
  const std::vector<CameraRectangle> view = PrepareView(scene, rays, base_from_cam);
  const bool pinhole = !intrinsics.HasDistortion();
  std::vector<float> irradiance(view.size());
  for (size_t i = 0; i < view.size(); ++i) irradiance[i] = Irradiance(scene, static_cast<int>(i));
  // The rectangles that can reach the current row, then pixel: a sample tests only those.
  std::vector<int> row_candidates, candidates;
  row_candidates.reserve(view.size());
  candidates.reserve(view.size());
  // Radiance along the ray through (u, v) of the current pixel.
  auto sample = [&](double u, double v) -> Eigen::Vector3f {
    Eigen::Vector2d ray((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy);
    if (!pinhole) ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0).head<2>();
    int best = -1;
    double best_z = INFINITY;
    Eigen::Vector2d best_st;
    for (const int i : candidates) {
      Eigen::Vector2d st;
      const double z = view[static_cast<size_t>(i)].Intersect(ray.x(), ray.y(), &st);
      if (z > 0 && z < best_z) {
        best = i;
        best_z = z;
        best_st = st;
      }
    }
    return best < 0 ? kVoid
                    : Eigen::Vector3f(Albedo(scene, best, best_st) *
                                      irradiance[static_cast<size_t>(best)]);
  };
  for (int v = 0; v < intrinsics.height; ++v) {
    row_candidates.clear();
    for (size_t i = 0; i < view.size(); ++i) {
      const PixelRays::Span& pixels = view[i].pixels;
      const int row = v - pixels.rows_begin;
      if (row >= 0 && row < static_cast<int>(pixels.columns.size())) {
        row_candidates.push_back(static_cast<int>(i));
      }
    }
    for (int u = 0; u < intrinsics.width; ++u) {
      candidates.clear();
      for (const int i : row_candidates) {
        if (view[static_cast<size_t>(i)].pixels.Contains(u, v)) candidates.push_back(i);
      }
      const int surface = geometry.surface(v, u);
      bool edge = false;
      for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int nu = u + du, nv = v + dv;
        if (nu >= 0 && nv >= 0 && nu < intrinsics.width && nv < intrinsics.height &&
            geometry.surface(nv, nu) != surface) {
          edge = true;
        }
      }
      const bool board = surface >= 0 &&
                         scene.rectangles[static_cast<size_t>(surface)].kind == SurfaceKind::kBoard;
      const int n = board  ? options.board_samples_per_axis
                    : edge ? options.edge_samples_per_axis
                           : 1;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      if (n <= 1) {
        sum = surface < 0 ? kVoid : sample(u, v);
      } else {
        // Stratified samples over the pixel footprint [u-0.5, u+0.5] x [v-0.5, v+0.5].
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            sum += sample(u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n);
          }
        }
        sum /= static_cast<float>(n * n);
      }
      radiance(v, u) = cv::Vec3f(sum.x(), sum.y(), sum.z());
    }
  }
  return radiance;
}

}  // namespace rgbdcal::sim
