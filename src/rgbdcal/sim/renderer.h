// Exact ray casting of the cell into a camera: the geometry pass (which surface, at which depth)
// for depth and masks, and supersampled radiance for colour.
//
// Rays leave the camera centre through pixel positions as Intrinsics::Deproject defines them (pixel
// centre (u, v) is (u, v)). Depth is Z along the optical axis, as RealSense Z16 stores it.
#pragma once

#include <opencv2/core/mat.hpp>
#include <utility>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/sim/scene.h"

namespace rgbdcal::sim {

struct GeometryBuffer {
  cv::Mat1f z_m;            // Z of the nearest surface at each pixel centre; 0 where nothing is hit
  cv::Mat1i surface;        // its index into Scene::rectangles, or -1
  cv::Mat1f cos_incidence;  // |cos| of the angle between the viewing ray and the surface normal
};

// The viewing ray (x, y, 1) of every pixel centre of one camera (through its lens model), and
// what the renderer needs to find the pixels a surface can cover: computed once per camera and
// shared by all the views it renders.
class PixelRays {
 public:
  explicit PixelRays(const Intrinsics& intrinsics);

  const Intrinsics& intrinsics() const { return intrinsics_; }
  // Normalised ray (x, y) of pixel centre (u, v).
  const Eigen::Vector2d& at(int u, int v) const {
    return rays_[static_cast<size_t>(v) * intrinsics_.width + u];
  }
  // Pixels (u, v) whose footprint's rays (x, y) can lie in [x_min, x_max] x [y_min, y_max]: row
  // v's columns [first, last) in columns[v - rows_begin]. Conservative: a lens model whose rays
  // are not ordered along a row gives that row whole.
  struct Span {
    int rows_begin = 0;
    std::vector<std::pair<int, int>> columns;
    bool Contains(int u, int v) const {
      const int i = v - rows_begin;
      return i >= 0 && i < static_cast<int>(columns.size()) && u >= columns[i].first &&
             u < columns[i].second;
    }
  };
  Span PixelsOf(double x_min, double x_max, double y_min, double y_max) const;

 private:
  Intrinsics intrinsics_;
  std::vector<Eigen::Vector2d> rays_;
  std::vector<double> row_y_min_, row_y_max_;
  std::vector<char> row_x_increasing_;
  // How far a ray within a pixel's footprint can be from its centre's, in x and in y (the largest
  // step between neighbouring pixel centres along the row plus that along the column).
  double footprint_x_ = 0, footprint_y_ = 0;
};

// One ray per pixel centre. Surfaces nearer than 1 mm to the camera (Z) are clipped.
GeometryBuffer RenderGeometry(const Scene& scene, const Intrinsics& intrinsics,
                              const Rigid3d& base_from_cam);
GeometryBuffer RenderGeometry(const Scene& scene, const PixelRays& rays,
                              const Rigid3d& base_from_cam);

struct RadianceOptions {
  // Samples per pixel along each axis on board pixels and at surface edges (4 -> 16 samples); other
  // pixels take one sample at their centre.
  int board_samples_per_axis = 4;
  int edge_samples_per_axis = 2;
};

// Linear RGB radiance (CV_32FC3, 0..1) as seen by the camera: the pixel's average over its
// footprint.
cv::Mat3f RenderRadiance(const Scene& scene, const Intrinsics& intrinsics,
                         const Rigid3d& base_from_cam, const GeometryBuffer& geometry,
                         const RadianceOptions& options = {});
cv::Mat3f RenderRadiance(const Scene& scene, const PixelRays& rays, const Rigid3d& base_from_cam,
                         const GeometryBuffer& geometry, const RadianceOptions& options = {});

}  // namespace rgbdcal::sim
