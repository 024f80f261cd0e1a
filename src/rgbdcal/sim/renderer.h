// Exact ray casting of the cell into a camera: the geometry pass (which surface, at which depth)
// for depth and masks, and supersampled radiance for colour.
//
// Rays leave the camera centre through pixel positions as Intrinsics::Deproject defines them (pixel
// centre (u, v) is (u, v)). Depth is Z along the optical axis, as RealSense Z16 stores it.
#pragma once

#include <opencv2/core/mat.hpp>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/sim/scene.h"

namespace rgbdcal::sim {

struct GeometryBuffer {
  cv::Mat1f z_m;            // Z of the nearest surface at each pixel centre; 0 where nothing is hit
  cv::Mat1i surface;        // its index into Scene::rectangles, or -1
  cv::Mat1f cos_incidence;  // |cos| of the angle between the viewing ray and the surface normal
};

// One ray per pixel centre.
GeometryBuffer RenderGeometry(const Scene& scene, const Intrinsics& intrinsics,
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

}  // namespace rgbdcal::sim
