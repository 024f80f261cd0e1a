// The imaging models of a D415-like camera: colour exposure and the D415's stereo depth errors.
//
// Colour: linear radiance -> Gaussian optical blur -> exposure gain -> shot noise (Poisson, by its
// Gaussian approximation, variance proportional to the signal) + read noise -> sRGB encoding ->
// 8-bit quantisation.
//
// Depth (realsense.md F.3, F.4; Intel's "Tuning depth cameras for best performance"): the D415
// measures disparity d = fx * B / Z between its left imager (the depth origin) and its right imager
// at +B along x. We simulate
//  - disparity noise of `subpixel_rms_px` (~0.08 px) per pixel, spatially correlated over
//    `correlation_sigma_px` (a Gaussian-blurred white field rescaled to the same per-pixel RMS), so
//    that Z's RMS is Z^2 * subpixel / (fx * B): 1.5 mm at 1 m for fx 943 and B 55 mm;
//  - quantisation of d to 1/32 px (the D4's 5 sub-pixel bits) and of Z to depth units;
//  - a per-camera depth-scale bias (Z_measured = Z * (1 + bias); a few 0.1 % on real units,
//    up to 2 % per the datasheet);
//  - no data where the right imager does not see the point: outside its field of view (the invalid
//    band at the left edge, ~fx*B/Z px wide) and in occlusion shadows left of foreground edges;
//  - no data beyond MinZ (disparity search range 126 px) and at grazing angles (the match fails as
//    the surface foreshortens: dropout rises from `grazing_start_deg` to `grazing_end_deg`);
//  - flying pixels at depth edges (a mix of foreground and background depth);
//  - matching errors on the boards' repetitive pattern (the paper's Fig. 5): small blobs of wrong
//    disparity (a whole-pixel mismatch) or holes;
//  - rare random dropouts.
// Every parameter is an option; `enabled = false` gives exact depth (only quantised to depth
// units).
#pragma once

#include <opencv2/core/mat.hpp>

#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/sim/fast_random.h"
#include "rgbdcal/sim/renderer.h"

namespace rgbdcal::sim {

struct ColorCameraOptions {
  double blur_sigma_px = 0.6;   // optics + demosaicing
  double exposure_gain = 0.95;  // radiance 1.0 -> this fraction of full scale
  double shot_noise_dn = 0.35;  // noise sigma = sqrt(shot_noise_dn * signal_dn)
  double read_noise_dn = 1.2;   // sigma in 8-bit digital numbers
};

// Blurred linear radiance; computed once per view (the scene is static across its frames).
cv::Mat3f BlurRadiance(const cv::Mat3f& radiance, const ColorCameraOptions& options);
// One exposure of `blurred` radiance with fresh noise: 8-bit sRGB, RGB order.
cv::Mat ExposeColor(const cv::Mat3f& blurred, const ColorCameraOptions& options,
                    FastRandom& random);

struct D415DepthOptions {
  bool enabled = true;  // false: exact depth (quantised to depth units only)
  double subpixel_rms_px = 0.08;
  double correlation_sigma_px = 1.0;
  double baseline_m = 0.055;
  double depth_scale_bias = 0.0;  // per camera; the scenario draws it
  double depth_units_m = 0.001;
  double disparity_search_px = 126;  // sets MinZ = fx * B / 126
  double max_range_m = 6.0;
  double grazing_start_deg = 72;   // incidence angle where dropout starts ...
  double grazing_end_deg = 84;     // ... and where every pixel is lost
  double edge_threshold_m = 0.02;  // depth step that makes an edge
  double flying_pixel_probability = 0.35;
  double board_blob_density = 3e-4;  // matching-error blobs per board pixel and frame
  double board_blob_radius_px = 2.5;
  double board_blob_hole_fraction = 0.5;  // the rest get a +-1 px disparity error
  double dropout_probability = 3e-4;
};

// Per-pixel: whether the right imager (at +baseline_m along x of the depth camera) sees the point
// the left imager sees at that pixel; `right` is the geometry rendered from the right imager.
cv::Mat1b RightImagerSees(const GeometryBuffer& left, const GeometryBuffer& right,
                          const Intrinsics& depth_intrinsics, double baseline_m);

// One depth frame (Z16 in options.depth_units_m) from the true geometry of the depth camera.
// `board_mask` marks pixels on a board; `right_sees` comes from RightImagerSees.
DepthImage SimulateDepth(const GeometryBuffer& truth, const cv::Mat1b& right_sees,
                         const cv::Mat1b& board_mask, const Intrinsics& depth_intrinsics,
                         const D415DepthOptions& options, FastRandom& random);

// The model's Z noise RMS at depth z_m: z^2 * subpixel / (fx * B).
double D415DepthRms(double z_m, double fx_px, const D415DepthOptions& options);

}  // namespace rgbdcal::sim
