#include "rgbdcal/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace rgbdcal::sim {
namespace {

// A rectangle in the camera frame, ready for per-pixel intersection: for a ray (x, y, 1) the
// surface-frame direction is R * ray, linear in x and y, so each pixel costs a few multiply-adds.
struct CameraRectangle {
  Eigen::Matrix3d R;  // surface_from_cam rotation
  Eigen::Vector3d o;  // camera centre in the surface frame
  double width = 0, height = 0;
  bool two_sided = false;
  cv::Rect bounds;  // pixels the rectangle can cover

  // Z (== distance along a ray of unit camera z) of the hit of ray (x, y, 1), or -1; sets (s, t).
  double Intersect(double x, double y, Eigen::Vector2d* st) const {
    const double dz = R(2, 0) * x + R(2, 1) * y + R(2, 2);
    if (dz == 0 || (!two_sided && dz >= 0)) return -1;
    const double z = -o.z() / dz;
    if (z <= 0) return -1;
    const double s = o.x() + z * (R(0, 0) * x + R(0, 1) * y + R(0, 2));
    const double t = o.y() + z * (R(1, 0) * x + R(1, 1) * y + R(1, 2));
    if (s < 0 || s > width || t < 0 || t > height) return -1;
    *st = Eigen::Vector2d(s, t);
    return z;
  }
};

// The pixel box the rectangle can cover: its projected corners' bounding box when all four lie in
// front of a distortion-free camera, else the whole image.
cv::Rect PixelBounds(const Rectangle& rectangle, const Rigid3d& cam_from_base,
                     const Intrinsics& intrinsics) {
  const cv::Rect whole(0, 0, intrinsics.width, intrinsics.height);
  if (intrinsics.HasDistortion()) return whole;
  double u_min = INFINITY, u_max = -INFINITY, v_min = INFINITY, v_max = -INFINITY;
  for (double s : {0.0, rectangle.width_m}) {
    for (double t : {0.0, rectangle.height_m}) {
      const Eigen::Vector3d corner =
          cam_from_base * (rectangle.base_from_surface * Eigen::Vector3d(s, t, 0));
      if (corner.z() < 1e-3) return whole;
      const Eigen::Vector2d pixel = intrinsics.Project(corner);
      u_min = std::min(u_min, pixel.x());
      u_max = std::max(u_max, pixel.x());
      v_min = std::min(v_min, pixel.y());
      v_max = std::max(v_max, pixel.y());
    }
  }
  const int u0 = std::max(0, static_cast<int>(std::floor(u_min)) - 1);
  const int v0 = std::max(0, static_cast<int>(std::floor(v_min)) - 1);
  const int u1 = std::min(intrinsics.width, static_cast<int>(std::ceil(u_max)) + 2);
  const int v1 = std::min(intrinsics.height, static_cast<int>(std::ceil(v_max)) + 2);
  if (u1 <= u0 || v1 <= v0) return cv::Rect();
  return cv::Rect(u0, v0, u1 - u0, v1 - v0);
}

// Every rectangle the camera can see, in the camera frame.
std::vector<CameraRectangle> PrepareView(const Scene& scene, const Intrinsics& intrinsics,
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
    r.bounds = (r.two_sided || r.o.z() > 0) ? PixelBounds(rectangle, cam_from_base, intrinsics)
                                            : cv::Rect();
  }
  return view;
}

// Normalised ray (x, y) of every pixel centre.
std::vector<Eigen::Vector2d> PixelRays(const Intrinsics& intrinsics) {
  std::vector<Eigen::Vector2d> rays(static_cast<size_t>(intrinsics.width) * intrinsics.height);
  for (int v = 0; v < intrinsics.height; ++v) {
    for (int u = 0; u < intrinsics.width; ++u) {
      const Eigen::Vector3d ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0);
      rays[static_cast<size_t>(v) * intrinsics.width + u] = ray.head<2>();
    }
  }
  return rays;
}

}  // namespace

GeometryBuffer RenderGeometry(const Scene& scene, const Intrinsics& intrinsics,
                              const Rigid3d& base_from_cam) {
  GeometryBuffer buffer;
  buffer.z_m = cv::Mat1f(intrinsics.height, intrinsics.width, 0.0f);
  buffer.surface = cv::Mat1i(intrinsics.height, intrinsics.width, -1);
  buffer.cos_incidence = cv::Mat1f(intrinsics.height, intrinsics.width, 0.0f);
  const std::vector<Eigen::Vector2d> rays = PixelRays(intrinsics);
  const std::vector<CameraRectangle> view = PrepareView(scene, intrinsics, base_from_cam);
  // Rasterise rectangle by rectangle over its pixel bounds, keeping the nearest hit (a z-buffer).
  for (size_t i = 0; i < view.size(); ++i) {
    const CameraRectangle& r = view[i];
    for (int v = r.bounds.y; v < r.bounds.y + r.bounds.height; ++v) {
      float* z_row = buffer.z_m[v];
      int* surface_row = buffer.surface[v];
      float* cos_row = buffer.cos_incidence[v];
      for (int u = r.bounds.x; u < r.bounds.x + r.bounds.width; ++u) {
        const Eigen::Vector2d& ray = rays[static_cast<size_t>(v) * intrinsics.width + u];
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
  const Eigen::Vector3f kVoid(0.05f, 0.05f, 0.06f);  // nothing hit: dark, far away
  cv::Mat3f radiance(intrinsics.height, intrinsics.width, cv::Vec3f(0, 0, 0));
  const std::vector<CameraRectangle> view = PrepareView(scene, intrinsics, base_from_cam);
  const bool pinhole = !intrinsics.HasDistortion();
  // Radiance along the ray through (u, v) of pixel (pu, pv): only rectangles whose bounds hold the
  // pixel can be hit.
  auto sample = [&](double u, double v, int pu, int pv) -> Eigen::Vector3f {
    Eigen::Vector2d ray((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy);
    if (!pinhole) ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0).head<2>();
    int best = -1;
    double best_z = INFINITY;
    Eigen::Vector2d best_st;
    for (size_t i = 0; i < view.size(); ++i) {
      if (!view[i].bounds.contains(cv::Point(pu, pv))) continue;
      Eigen::Vector2d st;
      const double z = view[i].Intersect(ray.x(), ray.y(), &st);
      if (z > 0 && z < best_z) {
        best = static_cast<int>(i);
        best_z = z;
        best_st = st;
      }
    }
    return best < 0 ? kVoid : Shade(scene, best, best_st);
  };
  for (int v = 0; v < intrinsics.height; ++v) {
    for (int u = 0; u < intrinsics.width; ++u) {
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
        sum = surface < 0 ? kVoid : sample(u, v, u, v);
      } else {
        // Stratified samples over the pixel footprint [u-0.5, u+0.5] x [v-0.5, v+0.5].
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            sum += sample(u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n, u, v);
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
