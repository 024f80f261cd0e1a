// Synthetic D415-like scenes with exact geometry, for the depth/ unit tests and benchmarks only
// (not part of the library). Everything is expressed in the depth camera frame (x right, y down,
// z forward, metres); cameras are ray-cast exactly.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal::depth_test {

constexpr double kD415BaselineM = 0.055;

// Typical D415 streams at 1280x720 (realsense.md F.2): rectified depth, colour with ~2 % lower
// focal length, shifted ~15 mm along x and rotated by about half a degree.
inline Intrinsics D415DepthIntrinsics() {
  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = intrinsics.fy = 942.8;
  intrinsics.cx = 640.3;
  intrinsics.cy = 359.6;
  intrinsics.model = DistortionModel::kBrownConrady;
  return intrinsics;
}

inline Intrinsics D415ColorIntrinsics() {
  Intrinsics intrinsics;
  intrinsics.width = 1280;
  intrinsics.height = 720;
  intrinsics.fx = 921.4;
  intrinsics.fy = 919.8;
  intrinsics.cx = 638.2;
  intrinsics.cy = 361.7;
  intrinsics.model = DistortionModel::kInverseBrownConrady;
  return intrinsics;
}

// The sample D435's depth-to-colour rotation (realsense.md A.9, ~0.47 deg) with a D415-like shift.
inline Rigid3d D415ColorFromDepth() {
  return Rigid3d::FromQuaternionXyzw(-5.3e-5, 0.00346, 0.00215, 0.99999,
                                     Eigen::Vector3d(0.0147, 0.0002, 0.0003));
}

inline RgbdGeometry D415Geometry() {
  RgbdGeometry geometry;
  geometry.depth_intrinsics = D415DepthIntrinsics();
  geometry.color_intrinsics = D415ColorIntrinsics();
  geometry.color_from_depth = D415ColorFromDepth();
  return geometry;
}

struct Hit {
  double t = 0;     // ray parameter: origin + t * direction
  int object = -1;  // index of the object hit
};

// Planes and oriented boxes; Cast() returns the nearest hit.
class Scene {
 public:
  // The plane normal . x = offset (normal need not be unit length).
  int AddPlane(const Eigen::Vector3d& normal, double offset) {
    const double norm = normal.norm();
    objects_.push_back(
        {true, normal / norm, offset / norm, Rigid3d(), Eigen::Vector3d::Zero(), {}, 0});
    return static_cast<int>(objects_.size()) - 1;
  }
  // A box of half extents `half_m` centred at depth_from_box's origin.
  int AddBox(const Rigid3d& depth_from_box, const Eigen::Vector3d& half_m) {
    objects_.push_back({false, Eigen::Vector3d::Zero(), 0, depth_from_box.Inverse(), half_m,
                        depth_from_box.translation, half_m.squaredNorm() * (1 + 1e-9)});
    return static_cast<int>(objects_.size()) - 1;
  }

  std::optional<Hit> Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
    Hit best;
    best.t = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < objects_.size(); ++i) {
      const double t = objects_[i].Intersect(origin, direction);
      if (t < best.t) {
        best.t = t;
        best.object = static_cast<int>(i);
      }
    }
    if (best.object < 0) return std::nullopt;
    return best;
  }

 private:
  struct Object {
    bool is_plane;
    Eigen::Vector3d normal;
    double offset;
    Rigid3d box_from_depth;
    Eigen::Vector3d half;
    Eigen::Vector3d centre;  // the box's centre, depth frame
    double radius_squared;   // of the sphere around the box

    double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      constexpr double kMinT = 1e-9;
      if (is_plane) {
        const double denom = normal.dot(direction);
        if (std::abs(denom) < 1e-15) return kInf;
        const double t = (offset - normal.dot(origin)) / denom;
        return t > kMinT ? t : kInf;
      }
      // A ray that misses the box's bounding sphere misses the box: most rays, cheaply.
      const Eigen::Vector3d to_centre = centre - origin;
      const double along = to_centre.dot(direction);
      if (to_centre.squaredNorm() - along * along / direction.squaredNorm() > radius_squared) {
        return kInf;
      }
      // Slabs in the box frame.
      const Eigen::Vector3d o = box_from_depth * origin;
      const Eigen::Vector3d d = box_from_depth.rotation * direction;
      double t_near = -kInf, t_far = kInf;
      for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-15) {
          if (std::abs(o[a]) > half[a]) return kInf;
          continue;
        }
        double t0 = (-half[a] - o[a]) / d[a], t1 = (half[a] - o[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        t_near = std::max(t_near, t0);
        t_far = std::min(t_far, t1);
      }
      if (t_near > t_far || t_far < kMinT) return kInf;
      return t_near > kMinT ? t_near : kInf;
    }
  };
  std::vector<Object> objects_;
};

// A cluttered table-top at 0.6-1.5 m: a tilted back wall, three boxes (one rotated about two axes)
// and a thin board.
inline Scene BoxesScene() {
  Scene scene;
  scene.AddPlane(Eigen::Vector3d(0.08, -0.15, 1.0), 1.45);
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(-0.22, 0.08, 0.72), 0, 25, 0),
               Eigen::Vector3d(0.12, 0.10, 0.08));
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.25, -0.06, 1.05), 12, -30, 5),
               Eigen::Vector3d(0.15, 0.12, 0.10));
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.02, 0.22, 0.95), 0, 0, 0),
               Eigen::Vector3d(0.10, 0.05, 0.10));
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(-0.05, -0.2, 1.2), 10, -15, 0),
               Eigen::Vector3d(0.15, 0.10, 0.001));
  return scene;
}

// Boards (1 mm thick) facing the camera within 20 degrees in front of a wall tilted by ~9 degrees:
// surfaces whose depth changes by well under 1 mm per pixel.
inline Scene BoardsScene() {
  Scene scene;
  scene.AddPlane(Eigen::Vector3d(0.08, -0.12, 1.0), 1.45);
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(-0.25, 0.1, 0.65), 0, 15, 0),
               Eigen::Vector3d(0.15, 0.10, 0.0005));
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.25, -0.1, 0.95), -10, -20, 0),
               Eigen::Vector3d(0.15, 0.10, 0.0005));
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.0, 0.2, 1.2), 10, 0, 0),
               Eigen::Vector3d(0.2, 0.08, 0.0005));
  return scene;
}

// The ray of pixel (u, v) of a camera at scene_from_camera: origin and direction in the scene,
// scaled so that t is the camera's Z.
inline void PixelRay(const Intrinsics& intrinsics, const Rigid3d& scene_from_camera, double u,
                     double v, Eigen::Vector3d* origin, Eigen::Vector3d* direction) {
  *origin = scene_from_camera.translation;
  *direction = scene_from_camera.rotation * intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0);
}

struct RenderOptions {
  double depth_units_m = 0.001;
  // D415 noise model (realsense.md F.3): disparity noise of this many pixels (0 = exact depth),
  // quantised to 1/32 px; needs the focal length and the baseline.
  double subpixel_noise_px = 0;
  double baseline_m = kD415BaselineM;
  uint32_t seed = 1;
  double max_z_m = 10;
};

// Depth of the camera at scene_from_camera; `object_ids`, if given, receives the object seen at
// each pixel (-1 for none).
inline DepthImage RenderDepth(const Scene& scene, const Intrinsics& intrinsics,
                              const Rigid3d& scene_from_camera, const RenderOptions& options,
                              std::vector<int>* object_ids = nullptr) {
  DepthImage depth(intrinsics.width, intrinsics.height, options.depth_units_m);
  if (object_ids) object_ids->assign(static_cast<size_t>(intrinsics.width) * intrinsics.height, -1);
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double fb = intrinsics.fx * options.baseline_m;
  for (int v = 0; v < intrinsics.height; ++v) {
    for (int u = 0; u < intrinsics.width; ++u) {
      Eigen::Vector3d origin, direction;
      PixelRay(intrinsics, scene_from_camera, u, v, &origin, &direction);
      const std::optional<Hit> hit = scene.Cast(origin, direction);
      if (!hit || hit->t > options.max_z_m) continue;
      double z = hit->t;
      if (options.subpixel_noise_px > 0) {
        double disparity = fb / z + options.subpixel_noise_px * noise(rng);
        disparity = std::round(disparity * 32) / 32;
        if (disparity <= 0) continue;
        z = fb / disparity;
      }
      const double units = std::round(z / options.depth_units_m);
      if (units < 1 || units > 65535) continue;
      depth.data.at<uint16_t>(v, u) = static_cast<uint16_t>(units);
      if (object_ids) (*object_ids)[static_cast<size_t>(v) * intrinsics.width + u] = hit->object;
    }
  }
  return depth;
}

// A colour image with a smooth pattern (so colour lookups can be checked by position).
inline ColorImage PatternColor(int width, int height) {
  ColorImage color(width, height);
  for (int v = 0; v < height; ++v) {
    uint8_t* row = color.data.ptr<uint8_t>(v);
    for (int u = 0; u < width; ++u) {
      row[3 * u] = static_cast<uint8_t>(u % 256);
      row[3 * u + 1] = static_cast<uint8_t>(v % 256);
      row[3 * u + 2] = static_cast<uint8_t>((u / 256) * 16 + (v / 256));
    }
  }
  return color;
}

}  // namespace rgbdcal::depth_test
