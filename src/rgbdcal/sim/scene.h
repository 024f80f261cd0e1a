// The simulated work cell: textured rectangles in the robot base frame, and exact ray casting.
//
// Every surface is a rectangle. Its frame `base_from_surface` puts the rectangle at
// { (s, t, 0) : 0 <= s <= width_m, 0 <= t <= height_m }, with the visible side facing +z. Boxes are
// six outward-facing rectangles. Colour comes from a texture (a board print, through an affine map
// from (s, t) to texels) or from a procedural pattern, times a Lambertian light.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal::sim {

// An image mapped onto a rectangle: texel (column, row) = texel_from_st * (s, t, 1), with texel
// (c, r) covering [c, c + 1) x [r, r + 1) (nearest-texel lookup; the renderer's supersampling does
// the filtering).
struct Texture {
  cv::Mat image;  // CV_8UC3 (RGB) or CV_8UC1 (grey: a board print)
  Eigen::Matrix<double, 2, 3> texel_from_st = Eigen::Matrix<double, 2, 3>::Identity();
  // Reflectance of texel values 0 and 255: a print is neither perfectly black nor white.
  float black_reflectance = 0.04f;
  float white_reflectance = 0.88f;
  // Colour outside the image.
  Eigen::Vector3f border_rgb = Eigen::Vector3f(0.88f, 0.88f, 0.88f);
};

enum class SurfaceKind { kBackground, kBoard, kRigBody };

struct Rectangle {
  std::string name;
  Rigid3d base_from_surface;
  double width_m = 1;
  double height_m = 1;
  SurfaceKind kind = SurfaceKind::kBackground;
  // A texture, or (when null) a procedural pattern of `pattern_scale_m` around `albedo_rgb`.
  std::shared_ptr<const Texture> texture;
  Eigen::Vector3f albedo_rgb = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  double pattern_scale_m = 0.05;
  uint32_t pattern_seed = 1;
  bool two_sided = false;  // seen (and hit) from both sides
};

struct Scene {
  std::vector<Rectangle> rectangles;
  Eigen::Vector3d light_direction_in_base = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  float ambient = 0.45f;
  float diffuse = 0.55f;

  // Adds a box of `size_m` (x, y, z extents) whose corner is at base_from_box * (0, 0, 0) and which
  // extends along +x, +y, +z of the box frame; faces point outwards.
  void AddBox(const std::string& name, const Rigid3d& base_from_box, const Eigen::Vector3d& size_m,
              const Eigen::Vector3f& albedo_rgb, SurfaceKind kind, uint32_t pattern_seed);
};

// The nearest intersection of a ray with the scene.
struct Hit {
  int surface = -1;     // index into Scene::rectangles; -1 if nothing is hit
  double distance = 0;  // along the ray, in units of the direction's length
  Eigen::Vector2d surface_st = Eigen::Vector2d::Zero();  // (s, t), metres
};

// Nearest hit of origin + distance * direction (distance > min_distance), base frame.
Hit CastRay(const Scene& scene, const Eigen::Vector3d& origin_in_base,
            const Eigen::Vector3d& direction_in_base, double min_distance = 1e-9);

// Whether anything lies on the open segment from `from` to `to` (shadow rays).
bool SegmentBlocked(const Scene& scene, const Eigen::Vector3d& from_in_base,
                    const Eigen::Vector3d& to_in_base, int ignore_surface = -1);

// Linear RGB radiance (0..1) of `surface` at (s, t): Albedo * Irradiance.
Eigen::Vector3f Shade(const Scene& scene, int surface, const Eigen::Vector2d& surface_st);
// The surface's reflectance (linear RGB, 0..1) at (s, t): its texture or procedural pattern.
Eigen::Vector3f Albedo(const Scene& scene, int surface, const Eigen::Vector2d& surface_st);
// The light the surface receives: ambient plus diffuse by its normal (lit from both sides).
float Irradiance(const Scene& scene, int surface);

// The rectangle's unit normal (its +z axis) in the base frame.
Eigen::Vector3d NormalInBase(const Rectangle& rectangle);

}  // namespace rgbdcal::sim
