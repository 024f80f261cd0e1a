#include "rgbdcal/pipeline/view_processing.h"

#include <xxhash.h>
#include <algorithm>
#include <cstdio>
#include <fstream>

#include "rgbdcal/depth/align.h"
#include "rgbdcal/depth/filter_chain.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/labelled_corners.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::internal {
namespace fs = std::filesystem;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// FNV-1a over the whole file: identifies the exact input in results.json.
std::string HashFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  XXH64_state_t* state = XXH64_createState();
  THROW_CHECK(state != nullptr);
  XXH64_reset(state, 0);
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    XXH64_update(state, buffer.data(), static_cast<size_t>(in.gcount()));
  }
  const XXH64_hash_t hash = XXH64_digest(state);
  XXH64_freeState(state);
  char text[32];
  std::snprintf(text, sizeof(text), "xxh64:%016llx", static_cast<unsigned long long>(hash));
  return text;
}

ViewData ProcessView(const DatasetView& view, const DatasetConfig& config,
                     const BoardDetector& detector, const ViewProcessing& processing) {
  const EvaluateOptions& options = *processing.options;
  const std::vector<std::string>& variants = processing.variants;
  ViewData data;
  data.take = view.take;
  data.camera = view.camera;
  data.file = view.recording;
  try {
    auto start = Clock::now();
    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(view.recording);
    const RgbdGeometry& geometry = source->geometry();
    const size_t count = source->NumFrames();
    if (count == 0) throw InputError(view.recording, "recording has no frames");
    const size_t chosen = options.frame < 0 ? count - 1 : static_cast<size_t>(options.frame);
    if (chosen >= count) {
      throw InputError(view.recording, "has " + std::to_string(count) + " frames; --frame " +
                                           std::to_string(options.frame) + " does not exist");
    }
    // Raw frames up to the chosen one: the temporal filter runs over all of them.
    std::map<std::string, DepthImage> depth;
    ColorImage color;
    DepthFilterChain chain(options.filter_chain);
    const bool filtered = std::count(variants.begin(), variants.end(), "on") > 0;
    double read_ms = 0, filter_ms = 0;
    for (size_t k = 0; k <= chosen; ++k) {
      auto read_start = Clock::now();
      RgbdFrame frame = source->ReadFrame(k);
      read_ms += MsSince(read_start);
      if (filtered) {
        if (!(geometry.stereo_baseline_m > 0)) {
          throw InputError(view.recording, "no stereo baseline: the filters need it");
        }
        auto filter_start = Clock::now();
        DepthImage out;
        chain.Process(frame.depth, geometry.depth_intrinsics, geometry.stereo_baseline_m, &out);
        filter_ms += MsSince(filter_start);
        if (k == chosen) depth["on"] = out;
      }
      if (k == chosen) {
        depth["off"] = frame.depth;
        color = frame.color;
      }
    }
    data.timings_ms["read"] = read_ms;
    data.timings_ms["filter"] = filter_ms;

    start = Clock::now();
    std::map<std::string, DepthImage> aligned;
    // The colour camera's Z: exact to deproject with the colour intrinsics (the SDK writes the
    // depth camera's Z, up to a millimetre off at the D415's inter-camera rotation).
    AlignOptions align_options;
    align_options.value = AlignedDepthValue::kTargetZ;
    DepthAligner aligner(align_options);
    for (const std::string& variant : variants) {
      if (geometry.depth_aligned_to_color) {
        aligned[variant] = depth[variant];
      } else {
        aligner.AlignDepthToColor(depth[variant], geometry, &aligned[variant]);
      }
    }
    data.timings_ms["align"] = MsSince(start);

    start = Clock::now();
    const Detection detection = detector.Detect(color, view.camera);
    std::optional<int> board = config.rig.BoardForView(view.camera);
    if (!board) {
      int best = -1, most = 0;
      for (size_t b = 0; b < detection.summary.boards.size(); ++b) {
        if (detection.summary.boards[b].markers_found > most) {
          most = detection.summary.boards[b].markers_found;
          best = static_cast<int>(b);
        }
      }
      if (best >= 0) board = best;
    }
    data.timings_ms["detect"] = MsSince(start);
    start = Clock::now();
    if (board) {
      data.board = *board;
      data.markers_found = detection.summary.boards[static_cast<size_t>(*board)].markers_found;
      const BoardPose pose =
          EstimateBoardPosePnp(detection, *board, config.rig.boards[static_cast<size_t>(*board)],
                               geometry.color_intrinsics);
      if (pose.summary.success) {
        data.cam_from_board = pose.cam_from_board;
        data.pnp_rms_px = pose.summary.reprojection_rms_px;
      }
      std::vector<LabelledCorner> corners;
      for (const LabelledCorner& corner : LabelCorners(detection)) {
        if (corner.board == *board) corners.push_back(corner);
      }
      CornerDepthOptions depth_options;
      depth_options.mode = options.labels;
      depth_options.min_depth_m = options.min_z_m;
      depth_options.max_depth_m = options.max_z_m;
      for (const std::string& variant : variants) {
        const CornerPoints lifted =
            LiftCorners(corners, aligned[variant], geometry.color_intrinsics, depth_options);
        LiftedPoints& points = data.variants[variant];
        for (const LabelledCorner& corner : lifted.corners) {
          if (corner.has_point) points.points[corner.label] = corner.point_in_cam;
        }
        points.no_depth = lifted.summary.num_no_depth;
      }
    }
    if (!view.robot_pose.empty()) data.base_from_tcp = ReadRobTargetFile(view.robot_pose);
    data.timings_ms["estimate"] = MsSince(start);
    if (processing.keep_images) {
      data.aligned_depth = std::move(aligned);
      data.color = color;
      data.color_intrinsics = geometry.color_intrinsics;
    }
    std::error_code ec;
    data.bytes = fs::file_size(view.recording, ec);
    if (processing.hash_inputs) {
      start = Clock::now();
      data.hash = HashFile(view.recording);
      data.timings_ms["hash"] = MsSince(start);
    }
    data.ok = true;
  } catch (const InputError& e) {
    data.error = e.what();
  } catch (const std::logic_error&) {
    throw;  // a bug, not bad input
  } catch (const std::exception& e) {
    // Decoders (OpenCV, the bag library) report corrupt content with their own exceptions.
    data.error = view.recording.string() + ": " + e.what();
  }
  return data;
}

std::string RigMethodName(const RigSpec& rig) {
  return rig.boards.size() >= 3 ? "cuboid" : "double-sided";
}

std::vector<std::string> ResolveMethods(const fs::path& dir,
                                        const std::vector<std::string>& requested,
                                        const DatasetConfig& config, bool has_truth) {
  const std::string rig_method = RigMethodName(config.rig);
  std::vector<std::string> methods = requested;
  if (methods.empty()) {
    methods = {"tcp", rig_method};
    if (has_truth) methods.push_back("truth");
  }
  for (const std::string& method : methods) {
    if (method != "tcp" && method != "cuboid" && method != "double-sided" && method != "truth") {
      throw InputError("unknown method '" + method + "' (tcp, cuboid, double-sided, truth)");
    }
    if (method == "truth" && !has_truth) throw InputError(dir, "method 'truth' needs truth.json");
    if ((method == "cuboid" || method == "double-sided") && method != rig_method) {
      throw InputError(dir, "method '" + method + "' does not fit this dataset's rig (" +
                                std::to_string(config.rig.boards.size()) +
                                " boards: " + rig_method + ")");
    }
    if (method != "truth" && !config.tcp_from_cam) {
      throw InputError(dir / "rgbdcal.yaml", "no tcp_from_cam: the tcp and rig methods need it");
    }
  }
  return methods;
}

std::map<std::string, PoseMethodResult> EstimateSetPoses(
    const std::vector<std::string>& methods, const std::map<int, const ViewData*>& set_views,
    const DatasetConfig& config, const std::optional<DatasetTruth>& truth, int take, int anchor) {
  std::vector<PoseObservation> observations;
  for (const auto& [camera, view] : set_views) {
    observations.push_back({camera, view->board, view->base_from_tcp, view->cam_from_board});
  }
  std::map<std::string, PoseMethodResult> poses;
  for (const std::string& method : methods) {
    if (method == "tcp") {
      poses[method] = EstimateTcpPoses(observations, *config.tcp_from_cam);
    } else if (method == "truth") {
      PoseMethodResult exact;
      for (const auto& [camera, view] : set_views) {
        const auto pose = truth->base_from_cam.find({take, camera});
        if (pose != truth->base_from_cam.end()) {
          exact.base_from_cam[camera] = pose->second;
        } else {
          exact.failures[camera] = "truth.json has no pose for this view";
        }
      }
      poses[method] = exact;
    } else {
      poses[method] = EstimateRigChainPoses(observations, config.rig, *config.tcp_from_cam, anchor);
    }
  }
  return poses;
}

}  // namespace rgbdcal::internal
