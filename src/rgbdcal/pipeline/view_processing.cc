#include "rgbdcal/pipeline/view_processing.h"

#include <xxhash.h>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/calib/icp.h"
#include "rgbdcal/calib/pose_uncertainty.h"
#include "rgbdcal/depth/align.h"
#include "rgbdcal/depth/filter_chain.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/target/board_pose.h"
#include "rgbdcal/target/labelled_corners.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/parallel.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal::internal {
namespace fs = std::filesystem;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// XXH64 over the whole file: identifies the exact input in results.json.
namespace {

void HashInto(XXH64_state_t* state, const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    XXH64_update(state, buffer.data(), static_cast<size_t>(in.gcount()));
  }
}

// The regular files of a folder, by name.
std::vector<fs::path> FilesOf(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::string HashFile(const fs::path& path) {
  XXH64_state_t* state = XXH64_createState();
  THROW_CHECK(state != nullptr);
  XXH64_reset(state, 0);
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const fs::path& file : FilesOf(path)) {
      const std::string name = file.filename().string() + '\0';
      XXH64_update(state, name.data(), name.size());
      HashInto(state, file);
    }
  } else {
    HashInto(state, path);
  }
  const XXH64_hash_t hash = XXH64_digest(state);
  XXH64_freeState(state);
  char text[32];
  std::snprintf(text, sizeof(text), "xxh64:%016llx", static_cast<unsigned long long>(hash));
  return text;
}

uint64_t RecordingBytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return fs::file_size(path, ec);
  uint64_t bytes = 0;
  for (const fs::path& file : FilesOf(path)) bytes += fs::file_size(file, ec);
  return bytes;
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
    data.recording_warnings = source->warnings();
    RgbdGeometry geometry = source->geometry();
    // rgbdcal.yaml's colour intrinsics replace the recording's everywhere: alignment, PnP, lifting.
    geometry.color_intrinsics =
        ColorIntrinsicsFor(config, geometry.color_intrinsics, view.recording, view.camera);
    const size_t count = source->NumFrames();
    if (count == 0) throw InputError(view.recording, "recording has no frames");
    const size_t chosen = options.frame < 0 ? count - 1 : static_cast<size_t>(options.frame);
    if (chosen >= count) {
      throw InputError(view.recording, "has " + std::to_string(count) + " frames; --frame " +
                                           std::to_string(options.frame) + " does not exist");
    }
    // Raw frames up to the chosen one: the temporal filter runs over all of them (unfiltered, only
    // the chosen one is read).
    std::map<std::string, DepthImage> depth;
    ColorImage color;
    const bool filtered = std::count(variants.begin(), variants.end(), "on") > 0;
    DepthFilterChainOptions chain_options = options.filter_chain;
    if (filtered && chain_options.disparity_domain && !(geometry.stereo_baseline_m > 0)) {
      // A time-of-flight camera has no stereo pair, so no disparity: the filters run on depth
      // (their thresholds then in depth units), as the SDK runs them without its disparity
      // transform.
      chain_options.disparity_domain = false;
      data.recording_warnings.push_back(
          "no stereo baseline (a time-of-flight camera has none): the depth filters run on depth, "
          "not disparity");
    }
    DepthFilterChain chain(chain_options);
    double read_ms = 0, filter_ms = 0;
    const size_t first = filtered ? 0 : chosen;
    double first_stamp_ms = 0;
    for (size_t k = first; k <= chosen; ++k) {
      auto read_start = Clock::now();
      RgbdFrame frame;
      // Only the chosen frame's colour is used: the earlier frames are read as depth alone.
      if (k == chosen) {
        frame = source->ReadFrame(k);
      } else {
        frame.depth = source->ReadDepth(k);
      }
      read_ms += MsSince(read_start);
      if (k == first) first_stamp_ms = frame.depth.stamp.timestamp_ms;
      if (filtered) {
        auto filter_start = Clock::now();
        DepthImage out;
        // The earlier frames only feed the temporal filter's state.
        chain.Process(frame.depth, geometry.depth_intrinsics, geometry.stereo_baseline_m,
                      k == chosen ? &out : nullptr);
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
      data.markers_inconsistent =
          detection.summary.boards[static_cast<size_t>(*board)].markers_inconsistent;
      const BoardPose pose =
          EstimateBoardPosePnp(detection, *board, config.rig.boards[static_cast<size_t>(*board)],
                               geometry.color_intrinsics);
      if (pose.summary.success) {
        data.cam_from_board = pose.cam_from_board;
        data.pnp_rms_px = pose.summary.reprojection_rms_px;
      }
      const BoardSpec& spec = config.rig.boards[static_cast<size_t>(*board)];
      for (const CharucoCornerDetection* corner : detection.CharucoCornersOf(*board)) {
        data.charuco_pixels.push_back(corner->pixel);
        data.charuco_points_in_board.push_back(CharucoCornerInBoard(spec, corner->id));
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
    // Where the arm stood when the colour frame used was exposed (without a robot: the world
    // camera's stand-in, WorldCameraPose).
    data.base_from_tcp = config.world_camera
                             ? WorldCameraPose(config, view.camera)
                             : ReadRobotPose(view, config, *source, color.stamp.timestamp_ms);
    // From the tf, the earlier frames' poses too: an arm still settling mixes them in the
    // temporal filter.
    if (config.robot_poses_from_tf && first < chosen) {
      try {
        const Rigid3d at_first = *ReadRobotPose(view, config, *source, first_stamp_ms);
        data.robot_moved_mm = 1e3 * TranslationDistance(at_first, *data.base_from_tcp);
        data.robot_moved_deg = RadToDeg(RotationDistanceRad(at_first, *data.base_from_tcp));
      } catch (const InputError&) {
        // The tf begins after the first frame: nothing to compare with.
      }
    }
    data.timings_ms["estimate"] = MsSince(start);
    data.color_intrinsics = geometry.color_intrinsics;
    if (processing.icp_voxel_m > 0) {
      start = Clock::now();
      const std::string variant = aligned.count("on") ? "on" : variants.front();
      DeprojectOptions deproject;
      deproject.min_z_m = options.min_z_m;
      deproject.max_z_m = options.max_z_m;
      deproject.keep_pixels = true;
      PointCloud points;
      DeprojectDepth(aligned[variant], geometry.color_intrinsics, deproject, &points);
      ViewCloud cloud;
      cloud.points_m = std::move(points.points_m);
      for (const Eigen::Vector2i& pixel : points.pixels) {
        const cv::Vec3b rgb = color.data.at<cv::Vec3b>(pixel.y(), pixel.x());
        cloud.colors_rgb.push_back({rgb[0], rgb[1], rgb[2]});
      }
      cloud.view.assign(cloud.points_m.size(), 0);
      cloud = VoxelDownsample(cloud, processing.icp_voxel_m);
      data.icp_cloud.points_m = std::move(cloud.points_m);
      data.icp_cloud.colors_rgb = std::move(cloud.colors_rgb);
      data.timings_ms["icp_cloud"] = MsSince(start);
    }
    if (processing.keep_images) {
      data.aligned_depth = std::move(aligned);
      data.color = color;
    }
    data.bytes = RecordingBytes(view.recording);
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

std::vector<ViewData> ProcessViews(const std::vector<const DatasetView*>& views,
                                   const DatasetConfig& config, const BoardDetector& detector,
                                   const ViewProcessing& processing, const std::string& what,
                                   int threads, const ProgressOptions& progress_options) {
  std::vector<ViewData> data(views.size());
  Progress progress(what, views.size(), progress_options);
  ParallelOptions parallel;
  parallel.num_threads = threads;
  ParallelFor(
      views.size(),
      [&](size_t i) {
        data[i] = ProcessView(*views[i], config, detector, processing);
        progress.Advance();
      },
      parallel);
  return data;
}

const std::vector<std::string>& KnownMethods() {
  static const std::vector<std::string> kMethods = {"tcp",
                                                    "cuboid",
                                                    "double-sided",
                                                    "truth",
                                                    "bundle",
                                                    "bundle-depth",
                                                    "bundle-sets",
                                                    "bundle-sets-depth",
                                                    "bundle-sets-intrinsics",
                                                    "icp-p2plane",
                                                    "icp-colored",
                                                    "icp-p2plane-rough",
                                                    "icp-colored-rough",
                                                    "icp-multiway"};
  return kMethods;
}

bool IsKnownMethod(const std::string& name) {
  const std::vector<std::string>& known = KnownMethods();
  return std::find(known.begin(), known.end(), name) != known.end();
}

bool IsIcpMethod(const std::string& name) { return name.rfind("icp-", 0) == 0; }

std::string UnusedHandEyeIntrinsicsWarning(const DatasetConfig& config,
                                           const std::vector<ViewData>& views) {
  // A hand-eye estimated with its own colour intrinsics fits them, not the recordings': when
  // those differ materially, tcp_from_cam places the views by the wrong camera. (The recordings
  // are one camera's: the first readable view of the estimate's size speaks for them.)
  if (!config.tcp_from_cam_color_intrinsics || config.color_intrinsics) return "";
  const Intrinsics& estimated = *config.tcp_from_cam_color_intrinsics;
  for (const ViewData& view : views) {
    if (!view.ok || view.color_intrinsics.width != estimated.width ||
        view.color_intrinsics.height != estimated.height) {
      continue;
    }
    const std::string differences = MaterialIntrinsicsDifferences(
        estimated, view.color_intrinsics, config.tcp_from_cam_color_intrinsics_std,
        config.tcp_from_cam_color_distortion_std);
    if (differences.empty()) return "";
    const std::string name = config.tcp_from_cam_file.filename().string();
    return "tcp_from_cam comes from " + name +
           ", whose hand-eye estimated the colour intrinsics too, and the recordings' differ from "
           "them (" +
           differences + "): add `color_intrinsics: " + name +
           "` to rgbdcal.yaml to use the intrinsics the hand-eye was estimated with";
  }
  return "";
}

std::string KnownMethodList() {
  std::string list;
  for (const std::string& name : KnownMethods()) list += (list.empty() ? "" : ", ") + name;
  return list;
}

std::string RigMethodName(const RigSpec& rig) {
  return rig.boards.size() >= 3 ? "cuboid" : "double-sided";
}

bool NeedsRobot(const std::string& method) { return method == "tcp"; }
bool NeedsFixedCameras(const std::string& method) { return method.rfind("bundle-sets", 0) == 0; }

std::optional<Rigid3d> WorldCameraPose(const DatasetConfig& config, int camera) {
  if (!config.world_camera || camera != *config.world_camera) return std::nullopt;
  return Rigid3d();
}

Rigid3d ChainTcpFromCam(const DatasetConfig& config) {
  return config.world_camera ? Rigid3d() : config.tcp_from_cam.value();
}

std::optional<DatasetTruth> TruthInWorld(const std::optional<DatasetTruth>& truth,
                                         const DatasetConfig& config, int take) {
  if (!truth || !config.world_camera) return truth;
  const auto world = truth->base_from_cam.find({take, *config.world_camera});
  if (world == truth->base_from_cam.end()) return std::nullopt;
  const Rigid3d world_from_base = world->second.Inverse();
  DatasetTruth in_world = *truth;
  in_world.base_from_cam.clear();
  for (const auto& [key, pose] : truth->base_from_cam) {
    if (key.first == take) in_world.base_from_cam[key] = world_from_base * pose;
  }
  in_world.base_from_rig = world_from_base * truth->base_from_rig;
  for (auto& [board, corners] : in_world.corners_in_base) {
    for (auto& [label, point] : corners) point = world_from_base * point;
  }
  return in_world;
}

std::vector<std::string> ApplicableMethods(const RigSpec& rig, bool has_truth, bool with_icp,
                                           bool with_robot) {
  const std::string rig_method = RigMethodName(rig);
  std::vector<std::string> methods;
  for (const std::string& name : KnownMethods()) {
    if (name == "truth" || (IsIcpMethod(name) && !with_icp)) continue;
    if (NeedsRobot(name) && !with_robot) continue;
    if (NeedsFixedCameras(name) && with_robot) continue;
    if ((name == "cuboid" || name == "double-sided") && name != rig_method) continue;
    methods.push_back(name);
  }
  if (has_truth) methods.push_back("truth");
  return methods;
}

std::vector<std::string> ResolveMethods(const fs::path& dir,
                                        const std::vector<std::string>& requested,
                                        const DatasetConfig& config, bool has_truth,
                                        bool with_icp) {
  const std::string rig_method = RigMethodName(config.rig);
  std::vector<std::string> methods = requested;
  if (methods.empty()) {
    methods = ApplicableMethods(config.rig, has_truth, with_icp, !config.world_camera);
  }
  for (const std::string& method : methods) {
    if (!IsKnownMethod(method)) {
      throw InputError("unknown method '" + method + "' (" + KnownMethodList() + ")");
    }
    if (config.world_camera && NeedsRobot(method)) {
      throw InputError(dir / "rgbdcal.yaml",
                       "method '" + method +
                           "' needs a robot, and world_camera says this cell has none (the rig "
                           "chain, the bundles, ICP from the rig chain and truth apply)");
    }
    if (!config.world_camera && NeedsFixedCameras(method)) {
      throw InputError(dir / "rgbdcal.yaml",
                       "method '" + method +
                           "' is for a cell of fixed cameras (world_camera: N), where every set "
                           "sees the same cameras");
    }
    if (method == "truth" && !has_truth) throw InputError(dir, "method 'truth' needs truth.json");
    if ((method == "cuboid" || method == "double-sided") && method != rig_method) {
      throw InputError(dir, "method '" + method + "' does not fit this dataset's rig (" +
                                std::to_string(config.rig.boards.size()) +
                                " boards: " + rig_method + ")");
    }
    if (method != "truth" && !config.tcp_from_cam && !config.world_camera) {
      throw InputError(dir / "rgbdcal.yaml",
                       "no tcp_from_cam: the tcp and rig methods need it (a cell of fixed "
                       "cameras without a robot says world_camera: N instead)");
    }
  }
  return methods;
}

void ApplyErrorBudget(const DatasetConfig& config, BundleOptions* options) {
  const ErrorBudget& budget = config.uncertainty;
  options->robot_translation_sigma_m =
      budget.robot_accuracy_m.value_or(options->robot_translation_sigma_m);
  options->robot_rotation_sigma_deg =
      budget.robot_accuracy_deg.value_or(options->robot_rotation_sigma_deg);
  options->rig_translation_sigma_m = budget.rig_build_m.value_or(options->rig_translation_sigma_m);
  options->rig_rotation_sigma_deg = budget.rig_build_deg.value_or(options->rig_rotation_sigma_deg);
  options->handeye_translation_sigma_m =
      budget.handeye_m.value_or(options->handeye_translation_sigma_m);
  options->handeye_rotation_sigma_deg =
      budget.handeye_deg.value_or(options->handeye_rotation_sigma_deg);
}

namespace {

// The marker corners of the board a view sees, placed in the base frame by `base_from_cam` and
// the view's board pose; empty without one.
std::vector<Eigen::Vector3d> BoardCornersInBase(const ViewData& view, const RigSpec& rig,
                                                const Rigid3d& base_from_cam) {
  std::vector<Eigen::Vector3d> corners;
  if (view.board < 0 || !view.cam_from_board) return corners;
  const BoardSpec& board = rig.boards[static_cast<size_t>(view.board)];
  const Rigid3d base_from_board = base_from_cam * *view.cam_from_board;
  for (int label = board.first_marker_id * 4; label < board.EndMarkerId() * 4; ++label) {
    corners.push_back(base_from_board * MarkerCornerInBoard(board, label));
  }
  return corners;
}

PoseErrorBudget BudgetOf(const DatasetConfig& config) {
  BundleOptions options;
  ApplyErrorBudget(config, &options);
  PoseErrorBudget budget = BudgetOf(options);
  if (config.world_camera) {
    // The world camera is the origin by definition: no robot, no hand-eye, no error.
    budget.robot_translation_m = budget.robot_rotation_deg = 0;
    budget.handeye_translation_m = budget.handeye_rotation_deg = 0;
  }
  return budget;
}

// tcp's and the rig chain's predicted accuracy (Monte Carlo over the budget and the board poses'
// covariances, seeded by the set so that it does not depend on the thread count).
void PredictChainAccuracy(ChainMethod method, const std::map<int, const ViewData*>& set_views,
                          const DatasetConfig& config, int take, int anchor,
                          PoseMethodResult* result) {
  std::vector<UncertainView> views;
  for (const auto& [camera, view] : set_views) {
    UncertainView& entry = views.emplace_back();
    entry.observation = {camera, view->board, view->base_from_tcp, view->cam_from_board};
    if (view->cam_from_board) {
      entry.cam_from_board_covariance =
          PnpPoseCovariance(view->charuco_pixels, view->charuco_points_in_board,
                            view->color_intrinsics, *view->cam_from_board);
    }
  }
  const std::map<int, Matrix6d> covariance =
      PredictPoseCovariance(method, views, config.rig, ChainTcpFromCam(config), BudgetOf(config),
                            anchor, 256, static_cast<uint64_t>(take));
  for (const auto& [camera, c] : covariance) {
    const auto pose = result->base_from_cam.find(camera);
    if (pose == result->base_from_cam.end()) continue;
    const std::vector<Eigen::Vector3d> corners =
        BoardCornersInBase(*set_views.at(camera), config.rig, pose->second);
    if (corners.empty()) continue;
    result->predicted_board_rms_m[camera] =
        PredictedRmsDisplacement(c, pose->second.translation, corners);
  }
}

// The depth correction's unit: one camera carried to every position, or (a cell without a robot)
// one at each.
int DepthUnitOf(const DatasetConfig& config, int camera) {
  return config.world_camera ? camera : 0;
}

// A view as the bundle sees it: its corners, its board pose, its robot pose or (without a robot)
// the world camera's known one, and with `with_depth` its lifted corners.
BundleView BundleViewOf(const ViewData& view, int camera, const DatasetConfig& config,
                        bool with_depth) {
  BundleView entry;
  entry.camera = camera;
  entry.board = view.board;
  entry.unit = DepthUnitOf(config, camera);
  entry.intrinsics = view.color_intrinsics;
  entry.pixels = view.charuco_pixels;
  entry.points_in_board = view.charuco_points_in_board;
  entry.cam_from_board = view.cam_from_board;
  if (config.world_camera) {
    entry.fixed_base_from_cam = WorldCameraPose(config, camera);
  } else {
    entry.base_from_tcp = view.base_from_tcp;
  }
  if (with_depth && !view.variants.empty()) {
    // The filtered depth when it was processed: its scale is the raw depth's, and with less
    // noise less of it is read short where alignment keeps the nearest of overlapping depth
    // pixels (on the simulated cuboid the scale came out 0.089 % high from the raw depth,
    // 0.032 % from the filtered).
    const auto filtered = view.variants.find("on");
    const LiftedPoints& points =
        filtered != view.variants.end() ? filtered->second : view.variants.begin()->second;
    for (const auto& [label, point] : points.points) entry.depth_points.push_back(point);
  }
  return entry;
}

BundleOptions BundleOptionsFor(const DatasetConfig& config, bool with_depth) {
  BundleOptions options;
  options.refine_rig = true;
  options.use_depth = with_depth;
  options.estimate_depth_scale = with_depth;
  ApplyErrorBudget(config, &options);
  if (config.world_camera) {
    // No robot: the world camera, held, anchors the sets.
    options.use_tcp_priors = false;
    options.estimate_tcp_from_cam = false;
  }
  return options;
}

// The bundle's pose of `camera` (its view `view`) into `result`: pose, deviations, the pose error
// expected at its board's corners, and its unit's depth correction.
void AddBundlePose(const BundleResult& bundle, int camera, const ViewData& view,
                   const DatasetConfig& config, PoseMethodResult* result) {
  const auto found = bundle.cameras.find(camera);
  if (found == bundle.cameras.end()) {
    const auto why = bundle.failures.find(camera);
    result->failures[camera] = why != bundle.failures.end() ? why->second : "not placed";
    return;
  }
  const BundleCameraPose& pose = found->second;
  result->base_from_cam[camera] = pose.base_from_cam;
  result->pose_std[camera] = {pose.rotation_std_deg, pose.translation_std_mm};
  if (bundle.summary.covariance_ok) {
    const std::vector<Eigen::Vector3d> corners =
        BoardCornersInBase(view, config.rig, pose.base_from_cam);
    if (!corners.empty()) {
      result->predicted_board_rms_m[camera] =
          PredictedRmsDisplacement(pose.covariance, pose.base_from_cam.translation, corners);
    }
  }
  // (The bundle corrects depth only when it uses it.)
  const auto depth = bundle.depth_corrections.find(DepthUnitOf(config, camera));
  if (depth != bundle.depth_corrections.end()) {
    result->depth_correction[camera] = {depth->second.scale, depth->second.offset_m,
                                        depth->second.scale_std, depth->second.offset_std_m};
  }
}

PoseMethodResult EstimateBundlePoses(bool with_depth,
                                     const std::map<int, const ViewData*>& set_views,
                                     const DatasetConfig& config, int anchor) {
  std::vector<BundleView> views;
  std::vector<double> own_rms_px;  // each view's own fit: its PnP board pose's
  for (const auto& [camera, view] : set_views) {
    views.push_back(BundleViewOf(*view, camera, config, with_depth));
    own_rms_px.push_back(view->cam_from_board ? view->pnp_rms_px : 0.0);
  }
  // The start: the rig chain's placement by the anchor (the cuboid method's).
  std::optional<Rigid3d> start;
  const auto anchor_view = set_views.find(anchor);
  if (anchor_view != set_views.end() && anchor_view->second->base_from_tcp &&
      anchor_view->second->cam_from_board && anchor_view->second->board >= 0) {
    const ViewData& view = *anchor_view->second;
    start = *view.base_from_tcp * ChainTcpFromCam(config) * *view.cam_from_board *
            config.rig.boards[static_cast<size_t>(view.board)].rig_from_board.Inverse();
  }
  const BundleResult bundle = BundleAdjustSet(views, config.rig, config.tcp_from_cam, start,
                                              BundleOptionsFor(config, with_depth));
  PoseMethodResult result;
  result.message = bundle.summary.message;
  if (bundle.summary.success) result.rig_from_board = bundle.rig_from_board;
  result.model_fit = FitOfBundle(bundle, own_rms_px, config.tcp_from_cam);
  for (const auto& [camera, view] : set_views) {
    AddBundlePose(bundle, camera, *view, config, &result);
  }
  return result;
}

// The ICP baselines from the TCP poses, or without a robot from the rig chain's (rough: off by a
// fixed pseudo-random error per view, ~1 cm and ~1 deg per axis, the same on every run; never the
// world camera, which is known).
PoseMethodResult EstimateIcpPoses(const std::string& method,
                                  const std::map<int, const ViewData*>& set_views,
                                  const std::vector<PoseObservation>& observations,
                                  const DatasetConfig& config, int take, int anchor) {
  PoseMethodResult result;
  std::vector<IcpView> views;
  const bool rough = method.size() > 6 && method.compare(method.size() - 6, 6, "-rough") == 0;
  std::map<int, Rigid3d> start;
  if (config.world_camera) {
    start = EstimateRigChainPoses(observations, config.rig, ChainTcpFromCam(config), anchor)
                .base_from_cam;
  }
  for (const auto& [camera, view] : set_views) {
    const bool world = config.world_camera && camera == *config.world_camera;
    if (config.world_camera && !start.count(camera)) {
      result.failures[camera] = "the rig chain placed no pose to start from";
      continue;
    }
    if (!config.world_camera && !view->base_from_tcp) {
      result.failures[camera] = "no robot pose to start from";
      continue;
    }
    IcpView& entry = views.emplace_back();
    entry.camera = camera;
    entry.points_in_cam = view->icp_cloud.points_m;
    entry.colors_rgb = view->icp_cloud.colors_rgb;
    entry.initial_base_from_cam =
        config.world_camera ? start.at(camera) : *view->base_from_tcp * *config.tcp_from_cam;
    if (rough && !world) {
      std::mt19937_64 rng(static_cast<uint64_t>(take) * 1000 + static_cast<uint64_t>(camera));
      std::normal_distribution<double> normal(0, 1);
      // One draw per statement, z to x (a constructor's arguments are evaluated in an unspecified
      // order; this is the one GCC used, so the rough starts are the same whatever the compiler).
      Eigen::Vector3d t, r;
      for (int k = 2; k >= 0; --k) t(k) = normal(rng);
      for (int k = 2; k >= 0; --k) r(k) = normal(rng);
      const Rigid3d error(QuaternionFromRotationVector(DegToRad(1.0) * r), 0.01 * t);
      entry.initial_base_from_cam = entry.initial_base_from_cam * error;
    }
  }
  IcpOptions options;
  options.voxel_m = 0;  // the clouds are voxelised already (kIcpVoxelM)
  options.method = method == "icp-multiway"              ? IcpMethod::kMultiway
                   : method.rfind("icp-colored", 0) == 0 ? IcpMethod::kColored
                                                         : IcpMethod::kPointToPlane;
  options.reference_camera = anchor;
  const IcpResult icp = RegisterViewsIcp(views, options);
  for (const auto& [camera, why] : icp.failures) result.failures[camera] = why;
  for (const auto& [camera, pose] : icp.cameras) {
    // The world camera is the origin by definition; the others were registered onto the rest
    // placed in its frame.
    if (config.world_camera && camera == *config.world_camera) {
      result.base_from_cam[camera] = *WorldCameraPose(config, camera);
      continue;
    }
    if (!pose.registered) {
      result.failures[camera] = "too little overlap (fitness " + std::to_string(pose.fitness) + ")";
      continue;
    }
    result.base_from_cam[camera] = pose.base_from_cam;
  }
  result.icp_pairs = icp.pairs;
  result.message = icp.summary.message;
  return result;
}

}  // namespace

std::map<std::string, PoseMethodResult> EstimateSetPoses(
    const std::vector<std::string>& methods, const std::map<int, const ViewData*>& set_views,
    const DatasetConfig& config, const std::optional<DatasetTruth>& truth, int take, int anchor) {
  std::vector<PoseObservation> observations;
  for (const auto& [camera, view] : set_views) {
    observations.push_back({camera, view->board, view->base_from_tcp, view->cam_from_board});
  }
  std::map<std::string, PoseMethodResult> poses;
  for (const std::string& method : methods) {
    if (NeedsFixedCameras(method)) continue;  // over every set: EstimateFixedCameraPoses
    const auto start = Clock::now();
    if (method == "bundle" || method == "bundle-depth") {
      poses[method] = EstimateBundlePoses(method == "bundle-depth", set_views, config, anchor);
    } else if (IsIcpMethod(method)) {
      poses[method] = EstimateIcpPoses(method, set_views, observations, config, take, anchor);
    } else if (method == "tcp") {
      poses[method] = EstimateTcpPoses(observations, *config.tcp_from_cam);
      PredictChainAccuracy(ChainMethod::kTcp, set_views, config, take, anchor, &poses[method]);
    } else if (method == "truth") {
      PoseMethodResult exact;
      for (const auto& [camera, view] : set_views) {
        // No truth at all: without a robot, truth.json has no pose of this set's world camera.
        if (!truth || !truth->base_from_cam.count({take, camera})) {
          exact.failures[camera] = "truth.json has no pose for this view";
          continue;
        }
        exact.base_from_cam[camera] = truth->base_from_cam.at({take, camera});
      }
      poses[method] = exact;
    } else {
      poses[method] =
          EstimateRigChainPoses(observations, config.rig, ChainTcpFromCam(config), anchor);
      PredictChainAccuracy(ChainMethod::kRigChain, set_views, config, take, anchor, &poses[method]);
    }
    poses[method].time_ms = MsSince(start);
  }
  return poses;
}

namespace {

// The views' own fits (PnP RMS) through the intrinsics the bundle used: where it estimated a
// unit's, through the estimate (the recorded ones would make the views' own fits look worse than
// they are); 0 where a view has no pose through them.
std::vector<double> OwnFitsThrough(const BundleResult& bundle, const std::vector<BundleView>& views,
                                   std::vector<double> own_rms_px) {
  for (size_t i = 0; i < views.size(); ++i) {
    const auto estimate = bundle.intrinsics.find(views[i].unit);
    if (estimate == bundle.intrinsics.end() || !(own_rms_px[i] > 0)) continue;
    own_rms_px[i] =
        OwnFitRmsPx(views[i].pixels, views[i].points_in_board, estimate->second.intrinsics);
  }
  return own_rms_px;
}

}  // namespace

std::vector<PoseMethodResult> EstimateFixedCameraPoses(
    const std::string& method, const std::vector<const std::map<int, const ViewData*>*>& sets,
    const DatasetConfig& config) {
  const auto start = Clock::now();
  const bool with_depth = method == "bundle-sets-depth";
  std::vector<BundleView> views;
  std::vector<double> own_rms_px;  // each view's own fit: its PnP board pose's
  for (size_t k = 0; k < sets.size(); ++k) {
    for (const auto& [camera, view] : *sets[k]) {
      views.push_back(BundleViewOf(*view, camera, config, with_depth));
      views.back().placement = static_cast<int>(k);
      own_rms_px.push_back(view->cam_from_board ? view->pnp_rms_px : 0.0);
    }
  }
  BundleOptions options = BundleOptionsFor(config, with_depth);
  if (method == "bundle-sets-intrinsics") {
    options.estimate_intrinsics = true;
    options.intrinsics_focal_sigma =
        config.uncertainty.color_focal.value_or(options.intrinsics_focal_sigma);
    options.intrinsics_center_sigma_px =
        config.uncertainty.color_center_px.value_or(options.intrinsics_center_sigma_px);
  }
  const BundleResult bundle =
      BundleAdjustSet(views, config.rig, std::nullopt, std::nullopt, options);
  std::map<int, EstimatedColorIntrinsics> intrinsics;
  for (const auto& [unit, estimate] : bundle.intrinsics) {
    // In a cell of fixed cameras each camera is its own unit (DepthUnitOf).
    for (const BundleView& view : views) {
      if (view.unit != unit) continue;
      intrinsics[view.camera] = {estimate.intrinsics, view.intrinsics, estimate.std_px,
                                 estimate.covariance};
    }
  }
  std::vector<PoseMethodResult> results(sets.size());
  const double ms_per_set = MsSince(start) / static_cast<double>(std::max<size_t>(1, sets.size()));
  for (size_t k = 0; k < sets.size(); ++k) {
    PoseMethodResult& result = results[k];
    result.message = bundle.summary.message;
    result.time_ms = ms_per_set;
    if (bundle.summary.success) result.rig_from_board = bundle.rig_from_board;
    result.color_intrinsics = intrinsics;
    // One fit for all the sets: the first set's result carries it.
    if (k == 0) result.model_fit = FitOfBundle(bundle, OwnFitsThrough(bundle, views, own_rms_px));
    for (const auto& [camera, view] : *sets[k]) {
      AddBundlePose(bundle, camera, *view, config, &result);
    }
  }
  return results;
}

nlohmann::json ModelFitToJson(const ModelFit& fit) {
  nlohmann::json entry = {{"tested", fit.tested}};
  if (!fit.tested) {
    entry["untested_why"] = fit.untested_why;
    return entry;
  }
  nlohmann::json priors = nlohmann::json::object();
  for (const auto& [kind, prior] : fit.priors) {
    priors[kind] = {{"chi2", prior.chi2}, {"components", prior.components}};
  }
  entry.update({{"views", fit.views},
                {"corners", fit.corners},
                {"reprojection_rms_px", fit.reprojection_rms_px},
                {"views_rms_px", fit.views_rms_px},
                {"chi2", fit.chi2},
                {"dof", fit.dof},
                {"p_value", fit.p_value},
                {"priors", priors},
                {"misfit", fit.misfit},
                {"pulled", fit.pulled},
                {"refuted", fit.refuted}});
  if (fit.hand_eye_moved_mm) {
    entry["hand_eye_moved_mm"] = *fit.hand_eye_moved_mm;
    entry["hand_eye_moved_deg"] = *fit.hand_eye_moved_deg;
  }
  return entry;
}

std::vector<std::string> GroupRecordingWarnings(
    const std::vector<std::pair<std::string, std::vector<std::string>>>& views) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<std::string>> files_of;
  for (const auto& [file, warnings] : views) {
    for (const std::string& warning : warnings) {
      std::vector<std::string>& files = files_of[warning];
      if (files.empty()) order.push_back(warning);
      if (files.empty() || files.back() != file) files.push_back(file);
    }
  }
  std::vector<std::string> said;
  for (const std::string& warning : order) {
    const std::vector<std::string>& files = files_of[warning];
    if (files.size() == 1) {
      said.push_back(files.front() + ": " + warning);
      continue;
    }
    constexpr size_t kNamed = 3;
    std::string list;
    for (size_t i = 0; i < std::min(kNamed, files.size()); ++i) {
      list += (i == 0 ? "" : ", ") + files[i];
    }
    if (files.size() > kNamed) list += " and " + std::to_string(files.size() - kNamed) + " more";
    said.push_back(warning + " (" + std::to_string(files.size()) + " views: " + list + ")");
  }
  return said;
}

std::vector<std::string> GroupRecordingWarnings(const std::vector<ViewData>& views) {
  std::vector<std::pair<std::string, std::vector<std::string>>> per_view;
  for (const ViewData& view : views) {
    per_view.emplace_back(view.file.filename().string(), view.recording_warnings);
  }
  return GroupRecordingWarnings(per_view);
}

}  // namespace rgbdcal::internal
