#include "rgbdcal/depth/point_cloud.h"

#include <cmath>
#include <sstream>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// Normalised rays (x/z, y/z) of every pixel centre: separable (one per column, one per row)
// without distortion, a full grid otherwise. The grid needs one Newton solve per pixel, so the
// last one is kept per thread.
struct PixelRays {
  Intrinsics intrinsics;
  bool separable = true;
  std::vector<float> col, row;        // separable: x of column u, y of row v
  std::vector<float> grid_x, grid_y;  // grid: per pixel, row-major
};

const PixelRays& RaysFor(const Intrinsics& intrinsics) {
  thread_local PixelRays rays;
  thread_local bool has_grid = false;
  if (!intrinsics.HasDistortion()) {
    // W + H divisions: cheap enough to redo for every call.
    thread_local PixelRays separable;
    separable.intrinsics = intrinsics;
    separable.separable = true;
    separable.col.resize(intrinsics.width);
    separable.row.resize(intrinsics.height);
    for (int u = 0; u < intrinsics.width; ++u) {
      separable.col[u] = static_cast<float>((u - intrinsics.cx) / intrinsics.fx);
    }
    for (int v = 0; v < intrinsics.height; ++v) {
      separable.row[v] = static_cast<float>((v - intrinsics.cy) / intrinsics.fy);
    }
    return separable;
  }
  if (!has_grid || rays.intrinsics != intrinsics) {
    rays.intrinsics = intrinsics;
    rays.separable = false;
    const size_t n = static_cast<size_t>(intrinsics.width) * intrinsics.height;
    rays.grid_x.resize(n);
    rays.grid_y.resize(n);
    for (int v = 0; v < intrinsics.height; ++v) {
      for (int u = 0; u < intrinsics.width; ++u) {
        const Eigen::Vector3d ray = intrinsics.Deproject(Eigen::Vector2d(u, v), 1.0);
        rays.grid_x[static_cast<size_t>(v) * intrinsics.width + u] = static_cast<float>(ray.x());
        rays.grid_y[static_cast<size_t>(v) * intrinsics.width + u] = static_cast<float>(ray.y());
      }
    }
    has_grid = true;
  }
  return rays;
}

// The Z16 values with min_z < value * units < max_z form one integer range [lo, hi] (the product
// is monotonic): found once, so the pixel loop compares integers. Empty if lo > hi.
void Z16Range(double units, double min_z, double max_z, int* lo, int* hi) {
  // First value with value * units > min_z.
  int a = 1, b = 65536;
  while (a < b) {
    const int m = a + (b - a) / 2;
    if (m * units > min_z) {
      b = m;
    } else {
      a = m + 1;
    }
  }
  *lo = a;
  // Last value with value * units < max_z.
  a = 0;
  b = 65535;
  while (a < b) {
    const int m = a + (b - a + 1) / 2;
    if (m * units < max_z) {
      a = m;
    } else {
      b = m - 1;
    }
  }
  *hi = a;
}

void CheckInputs(const DepthImage& depth, const Intrinsics& intrinsics,
                 const DeprojectOptions& options) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "DeprojectOptions: " << why;
  THROW_CHECK(intrinsics.IsValid(&why)) << "intrinsics: " << why;
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  THROW_CHECK(depth.width() == intrinsics.width && depth.height() == intrinsics.height)
      << "depth image " << depth.width() << "x" << depth.height() << " vs intrinsics "
      << intrinsics.width << "x" << intrinsics.height;
  THROW_CHECK(depth.depth_units_m > 0) << depth.depth_units_m;
}

// Deprojects every pixel in range into cloud->points_m (and pixels); returns the count. The
// arrays are sized for the worst case first so the loop can store unconditionally and advance
// by 0 or 1, without a data-dependent branch.
size_t DeprojectInto(const DepthImage& depth, const Intrinsics& intrinsics,
                     const DeprojectOptions& options, PointCloud* cloud) {
  int lo = 0, hi = -1;
  Z16Range(depth.depth_units_m, options.min_z_m, options.max_z_m, &lo, &hi);
  const int width = depth.width(), height = depth.height();
  const size_t capacity = static_cast<size_t>(width) * height + 1;
  cloud->points_m.resize(capacity);
  if (options.keep_pixels) cloud->pixels.resize(capacity);
  if (lo > hi) return 0;
  const PixelRays& rays = RaysFor(intrinsics);
  const float units = static_cast<float>(depth.depth_units_m);
  Eigen::Vector3f* __restrict points = cloud->points_m.data();
  size_t n = 0;
  for (int v = 0; v < height; ++v) {
    const uint16_t* row = depth.data.ptr<uint16_t>(v);
    const float* ray_x = rays.separable ? rays.col.data() : rays.grid_x.data() + v * width;
    const float* ray_y = rays.separable ? nullptr : rays.grid_y.data() + v * width;
    const float row_y = rays.separable ? rays.row[v] : 0.0f;
    for (int u = 0; u < width; ++u) {
      const int value = row[u];
      const float z = static_cast<float>(value) * units;
      const float y = rays.separable ? row_y : ray_y[u];
      points[n] = Eigen::Vector3f(ray_x[u] * z, y * z, z);
      if (options.keep_pixels) cloud->pixels[n] = Eigen::Vector2i(u, v);
      n += static_cast<size_t>((value >= lo) & (value <= hi));
    }
  }
  return n;
}

}  // namespace

void PointCloud::clear() {
  points_m.clear();
  colors_rgb.clear();
  pixels.clear();
}

DeprojectOptions DeprojectOptions::Paper() {
  DeprojectOptions options;
  options.min_z_m = 0.4;
  options.max_z_m = 1.5;
  return options;
}

bool DeprojectOptions::Check(std::string* why) const {
  if (!(min_z_m >= 0 && max_z_m > min_z_m)) {
    if (why) {
      std::ostringstream out;
      out << "need 0 <= min_z_m < max_z_m, got min_z_m=" << min_z_m << " max_z_m=" << max_z_m;
      *why = out.str();
    }
    return false;
  }
  return true;
}

void DeprojectDepth(const DepthImage& depth, const Intrinsics& intrinsics,
                    const DeprojectOptions& options, PointCloud* cloud) {
  THROW_CHECK(cloud != nullptr);
  CheckInputs(depth, intrinsics, options);
  cloud->colors_rgb.clear();
  if (!options.keep_pixels) cloud->pixels.clear();
  const size_t n = DeprojectInto(depth, intrinsics, options, cloud);
  cloud->points_m.resize(n);
  if (options.keep_pixels) cloud->pixels.resize(n);
}

PointCloud DeprojectDepth(const DepthImage& depth, const Intrinsics& intrinsics,
                          const DeprojectOptions& options) {
  PointCloud cloud;
  DeprojectDepth(depth, intrinsics, options, &cloud);
  return cloud;
}

void DeprojectRgbd(const DepthImage& depth, const ColorImage& color, const RgbdGeometry& geometry,
                   const DeprojectOptions& options, PointCloud* cloud) {
  THROW_CHECK(cloud != nullptr);
  const Intrinsics& intrinsics = geometry.depth_intrinsics;
  CheckInputs(depth, intrinsics, options);
  std::string why;
  THROW_CHECK(geometry.color_intrinsics.IsValid(&why)) << "colour intrinsics: " << why;
  THROW_CHECK(color.data.type() == CV_8UC3) << "colour must be CV_8UC3";
  THROW_CHECK(color.width() == geometry.color_intrinsics.width &&
              color.height() == geometry.color_intrinsics.height)
      << "colour image " << color.width() << "x" << color.height() << " vs intrinsics "
      << geometry.color_intrinsics.width << "x" << geometry.color_intrinsics.height;
  if (geometry.depth_aligned_to_color) {
    THROW_CHECK(depth.width() == color.width() && depth.height() == color.height())
        << "aligned depth and colour differ in size";
  }
  // Pixels are needed to look the colours up; dropped again below if not asked for.
  DeprojectOptions with_pixels = options;
  with_pixels.keep_pixels = true;
  const size_t n = DeprojectInto(depth, intrinsics, with_pixels, cloud);
  cloud->points_m.resize(n);
  cloud->pixels.resize(n);
  cloud->colors_rgb.resize(n);
  if (geometry.depth_aligned_to_color) {
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2i& pixel = cloud->pixels[i];
      const uint8_t* rgb = color.data.ptr<uint8_t>(pixel.y()) + 3 * pixel.x();
      cloud->colors_rgb[i] = {rgb[0], rgb[1], rgb[2]};
    }
  } else {
    const Intrinsics& color_intrinsics = geometry.color_intrinsics;
    const Eigen::Matrix3f rotation = geometry.color_from_depth.RotationMatrix().cast<float>();
    const Eigen::Vector3f translation = geometry.color_from_depth.translation.cast<float>();
    size_t kept = 0;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f in_color = rotation * cloud->points_m[i] + translation;
      std::array<uint8_t, 3> rgb = {0, 0, 0};
      bool inside = false;
      if (in_color.z() > 0) {
        const Eigen::Vector2d pixel = color_intrinsics.Project(in_color.cast<double>());
        const double cu = std::floor(pixel.x() + 0.5), cv = std::floor(pixel.y() + 0.5);
        if (cu >= 0 && cv >= 0 && cu < color_intrinsics.width && cv < color_intrinsics.height) {
          const uint8_t* p =
              color.data.ptr<uint8_t>(static_cast<int>(cv)) + 3 * static_cast<int>(cu);
          rgb = {p[0], p[1], p[2]};
          inside = true;
        }
      }
      if (!inside && options.drop_uncolored) continue;
      cloud->points_m[kept] = cloud->points_m[i];
      cloud->pixels[kept] = cloud->pixels[i];
      cloud->colors_rgb[kept] = rgb;
      ++kept;
    }
    cloud->points_m.resize(kept);
    cloud->pixels.resize(kept);
    cloud->colors_rgb.resize(kept);
  }
  if (!options.keep_pixels) cloud->pixels.clear();
}

PointCloud DeprojectRgbd(const DepthImage& depth, const ColorImage& color,
                         const RgbdGeometry& geometry, const DeprojectOptions& options) {
  PointCloud cloud;
  DeprojectRgbd(depth, color, geometry, options, &cloud);
  return cloud;
}

std::optional<Eigen::Vector3d> DeprojectPixel(const DepthImage& depth, const Intrinsics& intrinsics,
                                              int u, int v) {
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  if (u < 0 || v < 0 || u >= depth.width() || v >= depth.height()) return std::nullopt;
  const uint16_t value = depth.at(u, v);
  if (value == 0) return std::nullopt;
  return intrinsics.Deproject(Eigen::Vector2d(u, v), value * depth.depth_units_m);
}

}  // namespace rgbdcal
