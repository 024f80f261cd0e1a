#include "rgbdcal/depth/disparity.h"

#include <cmath>
#include <cstdint>

#include "rgbdcal/util/error.h"

namespace rgbdcal {

DisparityImage DisparityImage::Clone() const {
  DisparityImage copy = *this;
  copy.data = data.clone();
  return copy;
}

float DisparityFactor(double baseline_m, double fx_px, double depth_units_m) {
  THROW_CHECK(std::isfinite(baseline_m) && baseline_m > 0) << "baseline " << baseline_m << " m";
  THROW_CHECK(std::isfinite(fx_px) && fx_px > 0) << "fx " << fx_px << " px";
  THROW_CHECK(std::isfinite(depth_units_m) && depth_units_m > 0)
      << "depth units " << depth_units_m << " m";
  // Single precision, in the SDK's order: (baseline * fx * 2^5) / units.
  return static_cast<float>(baseline_m) * static_cast<float>(fx_px) * 32.0f /
         static_cast<float>(depth_units_m);
}

void DepthToDisparity(const DepthImage& depth, float depth_to_disparity,
                      DisparityImage* disparity) {
  THROW_CHECK(disparity != nullptr);
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  THROW_CHECK(depth_to_disparity > 0 && std::isfinite(depth_to_disparity)) << depth_to_disparity;
  disparity->data.create(depth.height(), depth.width(), CV_32FC1);
  disparity->depth_to_disparity = depth_to_disparity;
  disparity->depth_units_m = depth.depth_units_m;
  disparity->stamp = depth.stamp;
  for (int v = 0; v < depth.height(); ++v) {
    const uint16_t* in = depth.data.ptr<uint16_t>(v);
    float* out = disparity->data.ptr<float>(v);
    for (int u = 0; u < depth.width(); ++u) {
      // Every non-zero Z16 converts to a normal float, so "isnormal" is "non-zero" here. The
      // division by 0 is computed and discarded, which keeps the loop branch-free (vectorised).
      const float z = static_cast<float>(in[u]);
      const float d = depth_to_disparity / z;
      out[u] = in[u] != 0 ? d : 0.0f;
    }
  }
}

DisparityImage DepthToDisparity(const DepthImage& depth, double baseline_m, double fx_px) {
  DisparityImage disparity;
  DepthToDisparity(depth, DisparityFactor(baseline_m, fx_px, depth.depth_units_m), &disparity);
  return disparity;
}

void DisparityToDepth(const DisparityImage& disparity, DepthImage* depth) {
  THROW_CHECK(depth != nullptr);
  THROW_CHECK(disparity.data.type() == CV_32FC1) << "disparity must be CV_32FC1";
  THROW_CHECK(disparity.depth_to_disparity > 0) << "disparity image without a d2d factor";
  depth->data.create(disparity.height(), disparity.width(), CV_16UC1);
  depth->depth_units_m = disparity.depth_units_m;
  depth->stamp = disparity.stamp;
  const float d2d = disparity.depth_to_disparity;
  // FLT_MIN is the smallest normal float: "normal and positive" is d >= FLT_MIN and finite.
  constexpr float kMinNormal = 1.17549435e-38f;
  for (int v = 0; v < disparity.height(); ++v) {
    const float* in = disparity.data.ptr<float>(v);
    uint16_t* out = depth->data.ptr<uint16_t>(v);
    for (int u = 0; u < disparity.width(); ++u) {
      const float d = in[u];
      const float z = d2d / d + 0.5f;
      // Written as one select so the loop vectorises; NaN and inf fail the comparisons.
      const bool ok = d >= kMinNormal && d <= 3.4028234e38f && z < 65536.0f;
      out[u] = ok ? static_cast<uint16_t>(static_cast<int32_t>(z)) : 0;
    }
  }
}

DepthImage DisparityToDepth(const DisparityImage& disparity) {
  DepthImage depth;
  DisparityToDepth(disparity, &depth);
  return depth;
}

}  // namespace rgbdcal
