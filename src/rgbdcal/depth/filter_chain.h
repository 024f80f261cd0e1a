// The RealSense SDK's recommended depth post-processing chain as one configurable object
// (realsense.md G), in the SDK's order:
//   decimation -> threshold -> depth-to-disparity -> spatial -> temporal -> hole filling
//   -> disparity-to-depth
// Every stage can be switched on or off and has its own options. With disparity_domain (the SDK's
// choice) the spatial, temporal and hole-filling stages run on disparity (realsense.md E), so
// their deltas are in 1/32 px and "farthest" hole filling picks the nearest surface; without it
// they run on Z16 (their integer paths).
//
// Named presets:
//  - "none":   every stage off (output = input).
//  - "paper":  the paper's program (paper §2.4): temporal (alpha 0.1, delta 20, persistence 3) and
//              spatial (alpha 0.4, delta 4, magnitude 3, holes fill 1), in the disparity domain
//              as the SDK runs them; no decimation, threshold or hole-filling block. (The paper
//              applies its 0.4-1.5 m z range when building clouds, see point_cloud.h.)
//  - "viewer": realsense-viewer's defaults: decimation 2, threshold 0.1-4 m, spatial (0.5, 20, 2,
//              0), temporal (0.4, 20, 3), in disparity; hole filling off.
//
// The object carries the temporal state: feed it the frames of one stream in order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/depth/decimation_filter.h"
#include "rgbdcal/depth/disparity.h"
#include "rgbdcal/depth/hole_filling_filter.h"
#include "rgbdcal/depth/spatial_filter.h"
#include "rgbdcal/depth/temporal_filter.h"
#include "rgbdcal/depth/threshold_filter.h"
#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

struct DepthFilterChainOptions {
  bool decimation = false;
  DecimationOptions decimation_options;
  bool threshold = false;
  ThresholdOptions threshold_options;
  // Run spatial, temporal and hole filling on disparity (needs the stereo baseline).
  bool disparity_domain = true;
  bool spatial = false;
  SpatialFilterOptions spatial_options;
  bool temporal = false;
  TemporalFilterOptions temporal_options;
  bool hole_filling = false;
  HoleFillingOptions hole_filling_options;

  static DepthFilterChainOptions None();
  static DepthFilterChainOptions Paper();
  static DepthFilterChainOptions Viewer();
  // The preset called `name` ("none", "paper", "viewer"); nullopt for any other name.
  static std::optional<DepthFilterChainOptions> Preset(std::string_view name);
  static std::vector<std::string> PresetNames();

  // Checks the options of every enabled stage.
  bool Check(std::string* why = nullptr) const;
  // The enabled stages in order, e.g. "disparity spatial(alpha=0.4 ...) temporal(...) depth".
  std::string ToString() const;
  // True if a disparity conversion happens (disparity_domain and a filter that uses it).
  bool UsesDisparity() const;
};

struct DepthFilterChainSummary {
  int64_t input_valid_pixels = 0;
  int64_t output_valid_pixels = 0;
  int width = 0;  // output size (differs from the input after decimation)
  int height = 0;
  // Wall time per stage and in total, milliseconds (0 for stages that are off).
  double decimation_ms = 0;
  double threshold_ms = 0;
  double to_disparity_ms = 0;
  double spatial_ms = 0;
  double temporal_ms = 0;
  double hole_filling_ms = 0;
  double to_depth_ms = 0;
  double total_ms = 0;

  std::string ToString() const;
};

class DepthFilterChain {
 public:
  // Throws std::logic_error if the options fail Check().
  explicit DepthFilterChain(const DepthFilterChainOptions& options = {});

  const DepthFilterChainOptions& options() const { return options_; }
  // New options; resets the temporal state (as setting an SDK option does).
  void SetOptions(const DepthFilterChainOptions& options);
  // Forgets the previous frames.
  void Reset();

  // Filters the next frame. `intrinsics` describe `depth` (their fx converts to disparity, and
  // decimation rescales them into `filtered_intrinsics`); `baseline_m` is the stereo baseline in
  // metres (RealSense Stereo_Baseline / 1000), used only if options().UsesDisparity().
  // `filtered` may be `depth` itself, or nullptr: the frame then only advances the temporal state
  // (the frames before the one a caller uses), and hole filling and the conversion back to depth
  // are skipped; the next output is the same as if every frame had been output. Throws
  // std::logic_error on violated preconditions (depth not CV_16UC1 of the intrinsics' size,
  // baseline not positive when needed).
  void Process(const DepthImage& depth, const Intrinsics& intrinsics, double baseline_m,
               DepthImage* filtered, Intrinsics* filtered_intrinsics = nullptr,
               DepthFilterChainSummary* summary = nullptr);

 private:
  DepthFilterChainOptions options_;
  TemporalFilter temporal_;
  // Working buffers reused from frame to frame.
  DepthImage work_;
  DisparityImage disparity_;
};

}  // namespace rgbdcal
