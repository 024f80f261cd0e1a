// Synthetic views of boards with exact ground truth, for tests, benchmarks and end-to-end tests
// (test-only library rgbdcal_target_test_util; the simulator in sim/ has its own renderer).
//
// Colour: each pixel averages supersampling^2 point samples of the boards' reflectance
// (BoardPattern::ReflectanceAt, exact, no texture), found by intersecting the sample's ray
// (Intrinsics::Deproject, so lens models are honoured) with each board's plate; the nearest plate
// wins. Depth: the exact Z of the nearest plate at each pixel centre, 0 elsewhere.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/board_pattern.h"

namespace rgbdcal::testing {

struct PlacedBoard {
  const BoardPattern* pattern = nullptr;
  Rigid3d cam_from_board;
};

struct RenderOptions {
  int supersampling = 4;
  double black = 30;         // grey level of reflectance 0
  double white = 220;        // grey level of reflectance 1
  double background = 110;   // where no plate is hit
  double blur_sigma_px = 0;  // Gaussian optical blur after sampling
  double noise_sigma = 0;    // additive Gaussian noise, grey levels
  uint64_t seed = 1;
};

// An 8-bit grey image of the boards.
cv::Mat RenderGray(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                   const RenderOptions& options = {});
// The same as an RGB ColorImage (grey in every channel).
ColorImage RenderColor(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                       const RenderOptions& options = {});

// Exact depth (Z, metres) of the nearest plate at each pixel centre, quantised to `depth_units_m`.
DepthImage RenderDepth(const std::vector<PlacedBoard>& boards, const Intrinsics& intrinsics,
                       double depth_units_m = 0.001);

// A crude D415-like corruption of an exact depth image, for comparing 3-D corner methods:
// Gaussian noise with sigma = sigma_at_1m * z^2, then per-pixel dropouts (value 0) with
// probability `dropout`, and "flying pixels": with probability `flying` a pixel takes a depth
// pulled towards the background by 5-50 % (as at depth edges and on dark ink in real sensors).
struct DepthNoise {
  double sigma_at_1m = 0.0015;  // metres at 1 m
  double dropout = 0.02;
  double flying = 0.01;
  uint64_t seed = 1;
};
DepthImage AddDepthNoise(const DepthImage& depth, const DepthNoise& noise);

// D415 colour intrinsics at 1280x720 (69.4 deg horizontal field of view, no distortion).
Intrinsics D415ColorIntrinsics();

// A pose of the board seen from a camera: the board centre at `distance_m` along the optical
// axis (offset by `offset_m` sideways), board tilted by `yaw_deg` about its y axis and `pitch_deg`
// about its x axis, and `roll_deg` about the optical axis.
Rigid3d LookAtBoard(const BoardSpec& board, double distance_m, double yaw_deg, double pitch_deg,
                    double roll_deg, const Eigen::Vector2d& offset_m = Eigen::Vector2d::Zero());

}  // namespace rgbdcal::testing
