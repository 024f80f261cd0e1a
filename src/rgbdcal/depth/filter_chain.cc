#include "rgbdcal/depth/filter_chain.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

int64_t CountValid(const cv::Mat& depth) {
  int64_t count = 0;
  for (int v = 0; v < depth.rows; ++v) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; ++u) count += row[u] != 0;
  }
  return count;
}

}  // namespace

DepthFilterChainOptions DepthFilterChainOptions::None() { return DepthFilterChainOptions(); }

DepthFilterChainOptions DepthFilterChainOptions::Paper() {
  DepthFilterChainOptions options;
  options.disparity_domain = true;
  options.temporal = true;
  options.temporal_options.alpha = 0.1f;
  options.temporal_options.delta = 20;
  options.temporal_options.persistence = 3;
  options.spatial = true;
  options.spatial_options.alpha = 0.4f;
  options.spatial_options.delta = 4;
  options.spatial_options.magnitude = 3;
  options.spatial_options.holes_fill = 1;
  return options;
}

DepthFilterChainOptions DepthFilterChainOptions::Viewer() {
  DepthFilterChainOptions options;
  options.decimation = true;
  options.decimation_options.factor = 2;
  options.threshold = true;
  options.threshold_options.min_m = 0.1;
  options.threshold_options.max_m = 4.0;
  options.disparity_domain = true;
  options.spatial = true;
  options.spatial_options = SpatialFilterOptions();  // 0.5, 20, 2, 0
  options.temporal = true;
  options.temporal_options = TemporalFilterOptions();  // 0.4, 20, 3
  options.hole_filling = false;
  return options;
}

std::optional<DepthFilterChainOptions> DepthFilterChainOptions::Preset(std::string_view name) {
  if (name == "none") return None();
  if (name == "paper") return Paper();
  if (name == "viewer") return Viewer();
  return std::nullopt;
}

std::vector<std::string> DepthFilterChainOptions::PresetNames() {
  return {"none", "paper", "viewer"};
}

bool DepthFilterChainOptions::Check(std::string* why) const {
  std::string reason;
  auto fail = [&](const char* stage) {
    if (why) *why = std::string(stage) + ": " + reason;
    return false;
  };
  if (decimation && !decimation_options.Check(&reason)) return fail("decimation");
  if (threshold && !threshold_options.Check(&reason)) return fail("threshold");
  if (spatial && !spatial_options.Check(&reason)) return fail("spatial");
  if (temporal && !temporal_options.Check(&reason)) return fail("temporal");
  if (hole_filling && !hole_filling_options.Check(&reason)) return fail("hole_filling");
  return true;
}

bool DepthFilterChainOptions::UsesDisparity() const {
  return disparity_domain && (spatial || temporal || hole_filling);
}

std::string DepthFilterChainOptions::ToString() const {
  std::ostringstream out;
  const char* separator = "";
  auto stage = [&](const std::string& text) {
    out << separator << text;
    separator = " ";
  };
  if (decimation) stage("decimation(" + decimation_options.ToString() + ")");
  if (threshold) stage("threshold(" + threshold_options.ToString() + ")");
  if (UsesDisparity()) stage("to_disparity");
  if (spatial) stage("spatial(" + spatial_options.ToString() + ")");
  if (temporal) stage("temporal(" + temporal_options.ToString() + ")");
  if (hole_filling) stage("hole_filling(" + hole_filling_options.ToString() + ")");
  if (UsesDisparity()) stage("to_depth");
  if (*separator == '\0') out << "none";
  return out.str();
}

std::string DepthFilterChainSummary::ToString() const {
  std::ostringstream out;
  out << width << "x" << height << ", valid pixels " << input_valid_pixels << " -> "
      << output_valid_pixels << ", " << total_ms << " ms (decimation " << decimation_ms
      << ", threshold " << threshold_ms << ", to_disparity " << to_disparity_ms << ", spatial "
      << spatial_ms << ", temporal " << temporal_ms << ", hole_filling " << hole_filling_ms
      << ", to_depth " << to_depth_ms << ")";
  return out.str();
}

DepthFilterChain::DepthFilterChain(const DepthFilterChainOptions& options) { SetOptions(options); }

void DepthFilterChain::SetOptions(const DepthFilterChainOptions& options) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "DepthFilterChainOptions: " << why;
  options_ = options;
  temporal_.SetOptions(options.temporal_options);
}

void DepthFilterChain::Reset() { temporal_.Reset(); }

void DepthFilterChain::Process(const DepthImage& depth, const Intrinsics& intrinsics,
                               double baseline_m, DepthImage* filtered,
                               Intrinsics* filtered_intrinsics, DepthFilterChainSummary* summary) {
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  THROW_CHECK(depth.width() == intrinsics.width && depth.height() == intrinsics.height)
      << "depth image " << depth.width() << "x" << depth.height() << " vs intrinsics "
      << intrinsics.width << "x" << intrinsics.height;
  if (options_.UsesDisparity()) {
    THROW_CHECK(baseline_m > 0 && std::isfinite(baseline_m))
        << "the disparity domain needs the stereo baseline, got " << baseline_m << " m";
  }
  const Clock::time_point start = Clock::now();
  DepthFilterChainSummary local;
  DepthFilterChainSummary& s = summary ? *summary : local;
  s = DepthFilterChainSummary();
  if (filtered == nullptr && !options_.temporal) return;  // no state to advance
  if (summary) s.input_valid_pixels = CountValid(depth.data);

  Intrinsics current = intrinsics;
  Clock::time_point t = Clock::now();
  if (options_.decimation) {
    DecimationFilter(options_.decimation_options, depth, &work_);
    current = DecimatedIntrinsics(intrinsics, options_.decimation_options.factor);
    s.decimation_ms = MsSince(t);
  } else if (options_.threshold || !options_.UsesDisparity()) {
    depth.data.copyTo(work_.data);  // the filters below work in place
    work_.depth_units_m = depth.depth_units_m;
    work_.stamp = depth.stamp;
  }
  // Without decimation or threshold the disparity conversion reads the input itself.
  const bool read_input = !options_.decimation && !options_.threshold && options_.UsesDisparity();
  const DepthImage& to_convert = read_input ? depth : work_;
  if (options_.threshold) {
    t = Clock::now();
    ThresholdFilter(options_.threshold_options, &work_);
    s.threshold_ms = MsSince(t);
  }
  if (options_.UsesDisparity()) {
    t = Clock::now();
    DepthToDisparity(to_convert, DisparityFactor(baseline_m, current.fx, to_convert.depth_units_m),
                     &disparity_);
    s.to_disparity_ms = MsSince(t);
    if (options_.spatial) {
      t = Clock::now();
      SpatialFilter(options_.spatial_options, &disparity_);
      s.spatial_ms = MsSince(t);
    }
    if (options_.temporal) {
      t = Clock::now();
      temporal_.Apply(&disparity_);
      s.temporal_ms = MsSince(t);
    }
    if (filtered == nullptr) {  // the frame only advances the temporal state
      s.total_ms = MsSince(start);
      return;
    }
    if (options_.hole_filling) {
      t = Clock::now();
      HoleFillingFilter(options_.hole_filling_options, &disparity_);
      s.hole_filling_ms = MsSince(t);
    }
    t = Clock::now();
    DisparityToDepth(disparity_, &work_);
    s.to_depth_ms = MsSince(t);
  } else {
    if (options_.spatial) {
      t = Clock::now();
      SpatialFilter(options_.spatial_options, &work_);
      s.spatial_ms = MsSince(t);
    }
    if (options_.temporal) {
      t = Clock::now();
      temporal_.Apply(&work_);
      s.temporal_ms = MsSince(t);
    }
    if (filtered == nullptr) {
      s.total_ms = MsSince(start);
      return;
    }
    if (options_.hole_filling) {
      t = Clock::now();
      HoleFillingFilter(options_.hole_filling_options, &work_);
      s.hole_filling_ms = MsSince(t);
    }
  }
  // Hand the result over; the caller's previous buffer becomes the next frame's work buffer,
  // unless other Mats still share it (then writing into it would change their pixels).
  std::swap(filtered->data, work_.data);
  if (work_.data.u != nullptr && work_.data.u->refcount != 1) work_.data.release();
  filtered->depth_units_m = work_.depth_units_m;
  filtered->stamp = depth.stamp;
  if (filtered_intrinsics) *filtered_intrinsics = current;
  s.width = filtered->width();
  s.height = filtered->height();
  if (summary) s.output_valid_pixels = CountValid(filtered->data);
  s.total_ms = MsSince(start);
}

}  // namespace rgbdcal
