#include "rgbdcal/sim/scene.h"

#include <algorithm>
#include <cmath>

namespace rgbdcal::sim {
namespace {

// A smooth pseudo-random value in [0, 1] of a 2-D lattice point: textures for the background that
// carry structure at every scale without repeating (ICP and coloured ICP need it; a uniform colour
// gives them nothing to lock on).
float Hash(int32_t x, int32_t y, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u +
               seed * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  h ^= h >> 16;
  return static_cast<float>(h & 0xffffff) / static_cast<float>(0xffffff);
}

float ValueNoise(double s, double t, uint32_t seed) {
  const double fs = std::floor(s), ft = std::floor(t);
  const int32_t x = static_cast<int32_t>(fs), y = static_cast<int32_t>(ft);
  const float a = static_cast<float>(s - fs), b = static_cast<float>(t - ft);
  const float sa = a * a * (3 - 2 * a), sb = b * b * (3 - 2 * b);
  const float top = Hash(x, y, seed) * (1 - sa) + Hash(x + 1, y, seed) * sa;
  const float bottom = Hash(x, y + 1, seed) * (1 - sa) + Hash(x + 1, y + 1, seed) * sa;
  return top * (1 - sb) + bottom * sb;
}

}  // namespace

void Scene::AddBox(const std::string& name, const Rigid3d& base_from_box,
                   const Eigen::Vector3d& size_m, const Eigen::Vector3f& albedo_rgb,
                   SurfaceKind kind, uint32_t pattern_seed) {
  const double sx = size_m.x(), sy = size_m.y(), sz = size_m.z();
  // Each face: box_from_face with its +z outward and (s, t) spanning the face.
  struct Face {
    const char* suffix;
    Eigen::Matrix3d rotation;  // columns: s axis, t axis, normal, in box coordinates
    Eigen::Vector3d origin;
    double width, height;
  };
  auto columns = [](const Eigen::Vector3d& s, const Eigen::Vector3d& t) {
    Eigen::Matrix3d r;
    r << s, t, s.cross(t);
    return r;
  };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  const Face faces[] = {
      {"+z", columns(X, Y), Eigen::Vector3d(0, 0, sz), sx, sy},
      {"-z", columns(Y, X), Eigen::Vector3d(0, 0, 0), sy, sx},
      {"+x", columns(Y, Z), Eigen::Vector3d(sx, 0, 0), sy, sz},
      {"-x", columns(Z, Y), Eigen::Vector3d(0, 0, 0), sz, sy},
      {"+y", columns(Z, X), Eigen::Vector3d(0, sy, 0), sz, sx},
      {"-y", columns(X, Z), Eigen::Vector3d(0, 0, 0), sx, sz},
  };
  uint32_t seed = pattern_seed;
  for (const Face& face : faces) {
    Rectangle rectangle;
    rectangle.name = name + face.suffix;
    rectangle.base_from_surface = base_from_box * Rigid3d(face.rotation, face.origin);
    rectangle.width_m = face.width;
    rectangle.height_m = face.height;
    rectangle.kind = kind;
    rectangle.albedo_rgb = albedo_rgb;
    rectangle.pattern_seed = seed++;
    rectangles.push_back(rectangle);
  }
}

Eigen::Vector3d NormalInBase(const Rectangle& rectangle) {
  return rectangle.base_from_surface.rotation * Eigen::Vector3d::UnitZ();
}

namespace {

// Ray-rectangle intersection in the rectangle's frame; distance or -1.
double Intersect(const Rectangle& rectangle, const Eigen::Vector3d& origin_in_base,
                 const Eigen::Vector3d& direction_in_base, Eigen::Vector2d* st) {
  const Eigen::Quaterniond surface_from_base = rectangle.base_from_surface.rotation.conjugate();
  const Eigen::Vector3d o =
      surface_from_base * (origin_in_base - rectangle.base_from_surface.translation);
  const Eigen::Vector3d d = surface_from_base * direction_in_base;
  // One-sided surfaces are hit only from their front (+z) side.
  if (d.z() == 0 || (!rectangle.two_sided && !(d.z() < 0 && o.z() > 0))) return -1;
  const double distance = -o.z() / d.z();
  if (distance <= 0) return -1;
  const double s = o.x() + distance * d.x(), t = o.y() + distance * d.y();
  if (s < 0 || s > rectangle.width_m || t < 0 || t > rectangle.height_m) return -1;
  *st = Eigen::Vector2d(s, t);
  return distance;
}

}  // namespace

Hit CastRay(const Scene& scene, const Eigen::Vector3d& origin_in_base,
            const Eigen::Vector3d& direction_in_base, double min_distance) {
  Hit best;
  best.distance = INFINITY;
  for (size_t i = 0; i < scene.rectangles.size(); ++i) {
    Eigen::Vector2d st;
    const double distance = Intersect(scene.rectangles[i], origin_in_base, direction_in_base, &st);
    if (distance > min_distance && distance < best.distance) {
      best.surface = static_cast<int>(i);
      best.distance = distance;
      best.surface_st = st;
    }
  }
  if (best.surface < 0) best.distance = 0;
  return best;
}

bool SegmentBlocked(const Scene& scene, const Eigen::Vector3d& from_in_base,
                    const Eigen::Vector3d& to_in_base, int ignore_surface) {
  const Eigen::Vector3d direction = to_in_base - from_in_base;
  for (size_t i = 0; i < scene.rectangles.size(); ++i) {
    if (static_cast<int>(i) == ignore_surface) continue;
    Rectangle rectangle = scene.rectangles[i];
    rectangle.two_sided = true;  // anything in the way blocks, whichever side faces us
    Eigen::Vector2d st;
    const double distance = Intersect(rectangle, from_in_base, direction, &st);
    if (distance > 1e-6 && distance < 1 - 1e-6) return true;
  }
  return false;
}

Eigen::Vector3f Albedo(const Scene& scene, int surface, const Eigen::Vector2d& st) {
  const Rectangle& rectangle = scene.rectangles[static_cast<size_t>(surface)];
  Eigen::Vector3f albedo;
  if (rectangle.texture) {
    const Texture& texture = *rectangle.texture;
    const Eigen::Vector2d texel = texture.texel_from_st * Eigen::Vector3d(st.x(), st.y(), 1.0);
    if (texel.x() >= 0 && texel.y() >= 0 && texel.x() < texture.image.cols &&
        texel.y() < texture.image.rows) {
      const int c = static_cast<int>(texel.x()), r = static_cast<int>(texel.y());
      const float range = texture.white_reflectance - texture.black_reflectance;
      if (texture.image.type() == CV_8UC1) {
        albedo.setConstant(texture.black_reflectance +
                           range * texture.image.at<uint8_t>(r, c) / 255.0f);
      } else {
        const cv::Vec3b& rgb = texture.image.at<cv::Vec3b>(r, c);
        albedo = Eigen::Vector3f::Constant(texture.black_reflectance) +
                 range * Eigen::Vector3f(rgb[0], rgb[1], rgb[2]) / 255.0f;
      }
    } else {
      albedo = texture.border_rgb;
    }
  } else {
    const double scale = rectangle.pattern_scale_m;
    // Two octaves of value noise modulate the albedo by +-25 %.
    const float noise = 0.65f * ValueNoise(st.x() / scale, st.y() / scale, rectangle.pattern_seed) +
                        0.35f * ValueNoise(st.x() / (0.23 * scale), st.y() / (0.23 * scale),
                                           rectangle.pattern_seed + 7);
    albedo = rectangle.albedo_rgb * (0.75f + 0.5f * noise);
  }
  return albedo;
}

float Irradiance(const Scene& scene, int surface) {
  const Rectangle& rectangle = scene.rectangles[static_cast<size_t>(surface)];
  const double lambert =
      std::abs(NormalInBase(rectangle).dot(scene.light_direction_in_base));  // two-sided light
  return scene.ambient + scene.diffuse * static_cast<float>(lambert);
}

Eigen::Vector3f Shade(const Scene& scene, int surface, const Eigen::Vector2d& st) {
  return Albedo(scene, surface, st) * Irradiance(scene, surface);
}

}  // namespace rgbdcal::sim
