#include "rgbdcal/depth/filter_chain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "rgbdcal/depth/test_scene.h"

namespace rgbdcal {
namespace {

using depth_test::kD415BaselineM;

// A noisy D415 view of a slanted wall with a box in front (realsense.md F.3 noise), frame `seed`.
DepthImage NoisyFrame(uint32_t seed, double noise_px = 0.08) {
  depth_test::Scene scene;
  scene.AddPlane(Eigen::Vector3d(0.1, -0.1, 1.0), 1.2);
  scene.AddBox(Rigid3d::FromTranslationEulerXyzDeg(Eigen::Vector3d(0.1, 0.05, 0.8), 0, 20, 0),
               Eigen::Vector3d(0.15, 0.1, 0.1));
  depth_test::RenderOptions render;
  render.subpixel_noise_px = noise_px;
  render.seed = seed;
  DepthImage depth =
      depth_test::RenderDepth(scene, depth_test::D415DepthIntrinsics(), Rigid3d(), render);
  depth.stamp.frame_number = seed;
  return depth;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(DepthFilterChainOptions, PresetsHoldThePapersAndTheViewersSettings) {
  const DepthFilterChainOptions paper = DepthFilterChainOptions::Paper();
  EXPECT_TRUE(paper.disparity_domain);
  EXPECT_TRUE(paper.temporal);
  EXPECT_EQ(paper.temporal_options.alpha, 0.1f);
  EXPECT_EQ(paper.temporal_options.delta, 20);
  EXPECT_EQ(paper.temporal_options.persistence, 3);
  EXPECT_TRUE(paper.spatial);
  EXPECT_EQ(paper.spatial_options.alpha, 0.4f);
  EXPECT_EQ(paper.spatial_options.delta, 4);
  EXPECT_EQ(paper.spatial_options.magnitude, 3);
  EXPECT_EQ(paper.spatial_options.holes_fill, 1);
  EXPECT_FALSE(paper.decimation || paper.threshold || paper.hole_filling);

  const DepthFilterChainOptions viewer = DepthFilterChainOptions::Viewer();
  EXPECT_TRUE(viewer.decimation);
  EXPECT_EQ(viewer.decimation_options.factor, 2);
  EXPECT_TRUE(viewer.threshold);
  EXPECT_EQ(viewer.threshold_options.min_m, 0.1);
  EXPECT_EQ(viewer.threshold_options.max_m, 4.0);
  EXPECT_TRUE(viewer.disparity_domain && viewer.spatial && viewer.temporal);
  EXPECT_EQ(viewer.spatial_options.alpha, 0.5f);
  EXPECT_EQ(viewer.spatial_options.delta, 20);
  EXPECT_EQ(viewer.spatial_options.magnitude, 2);
  EXPECT_EQ(viewer.spatial_options.holes_fill, 0);
  EXPECT_EQ(viewer.temporal_options.alpha, 0.4f);
  EXPECT_EQ(viewer.temporal_options.persistence, 3);
  EXPECT_FALSE(viewer.hole_filling);

  for (const std::string& name : DepthFilterChainOptions::PresetNames()) {
    EXPECT_TRUE(DepthFilterChainOptions::Preset(name).has_value()) << name;
  }
  EXPECT_FALSE(DepthFilterChainOptions::Preset("Paper").has_value());
  EXPECT_EQ(DepthFilterChainOptions::None().ToString(), "none");
  EXPECT_EQ(paper.ToString(),
            "to_disparity spatial(alpha=0.4 delta=4 magnitude=3 holes_fill=1) temporal(alpha=0.1 "
            "delta=20 persistence=3) to_depth");
}

TEST(DepthFilterChain, NoneIsTheIdentity) {
  DepthFilterChain chain(DepthFilterChainOptions::None());
  const DepthImage depth = NoisyFrame(1);
  DepthImage out;
  Intrinsics out_intrinsics;
  chain.Process(depth, depth_test::D415DepthIntrinsics(), 0.0, &out, &out_intrinsics);
  EXPECT_TRUE(SameImage(out.data, depth.data));
  EXPECT_EQ(out_intrinsics, depth_test::D415DepthIntrinsics());
}

// The chain is the documented composition of its (separately tested) stages, frame after frame.
TEST(DepthFilterChain, PaperPresetIsDisparitySpatialTemporalBackToDepth) {
  const DepthFilterChainOptions options = DepthFilterChainOptions::Paper();
  DepthFilterChain chain(options);
  TemporalFilter temporal(options.temporal_options);
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  for (uint32_t frame = 1; frame <= 5; ++frame) {
    const DepthImage depth = NoisyFrame(frame);
    DepthImage out;
    DepthFilterChainSummary summary;
    chain.Process(depth, intrinsics, kD415BaselineM, &out, nullptr, &summary);

    DisparityImage disparity = DepthToDisparity(depth, kD415BaselineM, intrinsics.fx);
    SpatialFilter(options.spatial_options, &disparity);
    temporal.Apply(&disparity);
    const DepthImage expected = DisparityToDepth(disparity);
    ASSERT_TRUE(SameImage(out.data, expected.data)) << "frame " << frame;
    EXPECT_EQ(out.stamp.frame_number, frame);
    EXPECT_EQ(summary.input_valid_pixels, cv::countNonZero(depth.data));
    EXPECT_EQ(summary.output_valid_pixels, cv::countNonZero(out.data));
    EXPECT_GT(summary.spatial_ms, 0);
    EXPECT_GE(summary.total_ms, summary.spatial_ms + summary.temporal_ms);
  }
}

TEST(DepthFilterChain, ViewerPresetDecimatesThresholdsAndFilters) {
  const DepthFilterChainOptions options = DepthFilterChainOptions::Viewer();
  DepthFilterChain chain(options);
  TemporalFilter temporal(options.temporal_options);
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  for (uint32_t frame = 1; frame <= 3; ++frame) {
    const DepthImage depth = NoisyFrame(frame);
    DepthImage out;
    Intrinsics out_intrinsics;
    chain.Process(depth, intrinsics, kD415BaselineM, &out, &out_intrinsics);
    ASSERT_EQ(out.width(), 640);
    ASSERT_EQ(out.height(), 360);
    EXPECT_EQ(out_intrinsics, DecimatedIntrinsics(intrinsics, 2));

    DepthImage expected;
    DecimationFilter(options.decimation_options, depth, &expected);
    ThresholdFilter(options.threshold_options, &expected);
    // Disparity uses the decimated focal length (realsense.md E).
    DisparityImage disparity = DepthToDisparity(expected, kD415BaselineM, intrinsics.fx / 2);
    SpatialFilter(options.spatial_options, &disparity);
    temporal.Apply(&disparity);
    expected = DisparityToDepth(disparity);
    ASSERT_TRUE(SameImage(out.data, expected.data)) << "frame " << frame;
  }
}

TEST(DepthFilterChain, DepthDomainRunsTheZ16PathsWithHoleFilling) {
  DepthFilterChainOptions options = DepthFilterChainOptions::Paper();
  options.disparity_domain = false;
  options.hole_filling = true;
  DepthFilterChain chain(options);
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  DepthImage depth = NoisyFrame(4);
  const DepthImage original = depth.Clone();
  // No baseline needed in the depth domain; the output may replace the input.
  chain.Process(depth, intrinsics, 0.0, &depth);
  DepthImage expected = original.Clone();
  SpatialFilter(options.spatial_options, &expected);
  TemporalFilter temporal(options.temporal_options);
  temporal.Apply(&expected);
  HoleFillingFilter(options.hole_filling_options, &expected);
  EXPECT_TRUE(SameImage(depth.data, expected.data));
}

// Frames fed without an output (the ones before the frame a caller uses) advance the temporal
// state exactly as output frames do, in every domain and with every stage.
TEST(DepthFilterChain, FramesWithoutOutputLeaveTheSameState) {
  DepthFilterChainOptions depth_domain = DepthFilterChainOptions::Paper();
  depth_domain.disparity_domain = false;
  depth_domain.hole_filling = true;
  DepthFilterChainOptions with_hole_filling = DepthFilterChainOptions::Paper();
  with_hole_filling.hole_filling = true;
  DepthFilterChainOptions spatial_only = DepthFilterChainOptions::Paper();
  spatial_only.temporal = false;
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  for (const DepthFilterChainOptions& options :
       {DepthFilterChainOptions::Paper(), DepthFilterChainOptions::Viewer(), depth_domain,
        with_hole_filling, spatial_only}) {
    DepthFilterChain every(options), last(options);
    DepthImage from_every, from_last;
    Intrinsics every_intrinsics, last_intrinsics;
    for (uint32_t frame = 1; frame <= 4; ++frame) {
      const DepthImage depth = NoisyFrame(frame);
      every.Process(depth, intrinsics, kD415BaselineM, &from_every, &every_intrinsics);
      last.Process(depth, intrinsics, kD415BaselineM, frame < 4 ? nullptr : &from_last,
                   &last_intrinsics);
    }
    EXPECT_TRUE(SameImage(from_every.data, from_last.data));
    EXPECT_EQ(every_intrinsics, last_intrinsics);
    EXPECT_EQ(from_last.stamp.frame_number, 4u);
    EXPECT_EQ(from_last.depth_units_m, from_every.depth_units_m);
    // The temporal filter did smooth over the frames: the last frame alone differs (without it,
    // the earlier frames change nothing).
    DepthFilterChain single(options);
    DepthImage alone;
    single.Process(NoisyFrame(4), intrinsics, kD415BaselineM, &alone);
    EXPECT_EQ(SameImage(alone.data, from_last.data), !options.temporal);
  }
}

TEST(DepthFilterChain, PaperPresetReducesDepthNoiseOverASequence) {
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  const DepthImage truth = NoisyFrame(1, 0.0);
  DepthFilterChain chain(DepthFilterChainOptions::Paper());
  double raw2 = 0, filtered2 = 0;
  int64_t count = 0;
  for (uint32_t frame = 1; frame <= 20; ++frame) {
    const DepthImage depth = NoisyFrame(100 + frame);
    DepthImage out;
    chain.Process(depth, intrinsics, kD415BaselineM, &out);
    if (frame < 20) continue;
    // Interior of the wall's left part, away from the box and the image border.
    for (int v = 100; v < 620; v += 2) {
      for (int u = 100; u < 400; u += 2) {
        const int t = truth.at(u, v), d = depth.at(u, v), f = out.at(u, v);
        if (t == 0 || d == 0 || f == 0) continue;
        raw2 += (d - t) * (d - t);
        filtered2 += (f - t) * (f - t);
        ++count;
      }
    }
  }
  ASSERT_GT(count, 30000);
  const double ratio = std::sqrt(filtered2 / raw2);
  EXPECT_LT(ratio, 0.5);
  RecordProperty("rms_ratio", std::to_string(ratio));
}

TEST(DepthFilterChain, SetOptionsResetsTheTemporalStateAndChecksInputs) {
  DepthFilterChainOptions options = DepthFilterChainOptions::None();
  options.temporal = true;
  options.temporal_options.persistence = 8;
  DepthFilterChain chain(options);
  const Intrinsics intrinsics = depth_test::D415DepthIntrinsics();
  DepthImage valid(1280, 720, 0.001);
  valid.data.setTo(1000);
  DepthImage hole(1280, 720, 0.001), out;
  chain.Process(valid, intrinsics, kD415BaselineM, &out);
  chain.Process(hole, intrinsics, kD415BaselineM, &out);
  EXPECT_EQ(out.at(5, 5), 1000);  // persisted
  chain.SetOptions(options);
  chain.Process(hole, intrinsics, kD415BaselineM, &out);
  EXPECT_EQ(out.at(5, 5), 0);
  EXPECT_THROW(chain.Process(valid, intrinsics, 0.0, &out), std::logic_error);  // needs baseline
  Intrinsics wrong = intrinsics;
  wrong.width = 640;
  EXPECT_THROW(chain.Process(valid, wrong, kD415BaselineM, &out), std::logic_error);
  options.spatial = true;
  options.spatial_options.magnitude = 0;
  EXPECT_THROW(chain.SetOptions(options), std::logic_error);
}

}  // namespace
}  // namespace rgbdcal
