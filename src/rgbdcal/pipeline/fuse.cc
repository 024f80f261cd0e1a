#include "rgbdcal/pipeline/fuse.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "rgbdcal/depth/point_cloud.h"
#include "rgbdcal/pipeline/view_processing.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;

void FuseOptions::Check() const {
  if (method.empty())
    throw InputError("--method is required (" + internal::KnownMethodList() + ")");
  if (filters != "on" && filters != "off") {
    throw InputError("--filters must be on or off, not '" + filters + "'");
  }
  std::string why;
  if (!filter_chain.Check(&why)) throw InputError("filter settings: " + why);
  if (!(min_z_m >= 0 && max_z_m > min_z_m)) throw InputError("z range must satisfy 0 <= min < max");
  if (!(voxel_m >= 0) || !std::isfinite(voxel_m)) throw InputError("--voxel must be >= 0");
  if (threads < 0) throw InputError("--threads must be >= 0");
}

ViewCloud VoxelDownsample(const ViewCloud& cloud, double voxel_m) {
  THROW_CHECK(voxel_m > 0);
  struct Key {
    int64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      // Large odd multipliers spread neighbouring voxels over the buckets.
      return static_cast<size_t>(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
    }
  };
  struct Voxel {
    Eigen::Vector3d sum_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d color_sum = Eigen::Vector3d::Zero();
    size_t count = 0;
    std::vector<std::pair<int32_t, size_t>> views;  // (view, points): a voxel sees few views
  };
  std::unordered_map<Key, size_t, KeyHash> index;
  std::vector<Voxel> voxels;
  index.reserve(cloud.size() / 4 + 1);
  const double inverse = 1.0 / voxel_m;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points_m[i].cast<double>();
    const Key key{static_cast<int64_t>(std::floor(p.x() * inverse)),
                  static_cast<int64_t>(std::floor(p.y() * inverse)),
                  static_cast<int64_t>(std::floor(p.z() * inverse))};
    const auto [it, inserted] = index.try_emplace(key, voxels.size());
    if (inserted) voxels.emplace_back();
    Voxel& voxel = voxels[it->second];
    voxel.sum_m += p;
    voxel.color_sum +=
        Eigen::Vector3d(cloud.colors_rgb[i][0], cloud.colors_rgb[i][1], cloud.colors_rgb[i][2]);
    ++voxel.count;
    auto view = std::find_if(voxel.views.begin(), voxel.views.end(),
                             [&](const auto& entry) { return entry.first == cloud.view[i]; });
    if (view == voxel.views.end()) {
      voxel.views.push_back({cloud.view[i], 1});
    } else {
      ++view->second;
    }
  }
  ViewCloud out;
  out.view_names = cloud.view_names;
  out.points_m.reserve(voxels.size());
  out.colors_rgb.reserve(voxels.size());
  out.view.reserve(voxels.size());
  for (const Voxel& voxel : voxels) {
    const double n = static_cast<double>(voxel.count);
    out.points_m.push_back((voxel.sum_m / n).cast<float>());
    const Eigen::Vector3d color = voxel.color_sum / n;
    out.colors_rgb.push_back({static_cast<uint8_t>(std::lround(color.x())),
                              static_cast<uint8_t>(std::lround(color.y())),
                              static_cast<uint8_t>(std::lround(color.z()))});
    std::pair<int32_t, size_t> best = voxel.views.front();
    for (const auto& entry : voxel.views) {
      if (entry.second > best.second || (entry.second == best.second && entry.first < best.first)) {
        best = entry;
      }
    }
    out.view.push_back(best.first);
  }
  return out;
}

FuseResult FuseDataset(const fs::path& dir, const FuseOptions& options) {
  options.Check();
  return FuseDataset(dir, options, std::vector<std::string>{options.method}).front();
}

std::vector<FuseResult> FuseDataset(const fs::path& dir, const FuseOptions& options,
                                    const std::vector<std::string>& requested) {
  FuseOptions checked = options;
  if (checked.method.empty() && !requested.empty()) checked.method = requested.front();
  checked.Check();
  if (requested.empty()) throw InputError("no method to fuse by");
  const DatasetIndex index = IndexDataset(dir);
  const DatasetConfig& config = index.config;
  const std::optional<DatasetTruth> truth = ReadDatasetTruth(dir);
  const std::vector<std::string> methods =
      internal::ResolveMethods(dir, requested, config, truth.has_value());

  const DatasetSet* set = nullptr;
  std::string takes;
  for (const DatasetSet& candidate : index.sets) {
    if (options.set < 0 || candidate.take == options.set) {
      set = &candidate;
      break;
    }
    takes += (takes.empty() ? "" : ", ") + std::to_string(candidate.take);
  }
  if (!set)
    throw InputError(dir, "has no set " + std::to_string(options.set) + " (sets: " + takes + ")");

  const std::string dataset_name =
      dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
  std::vector<std::pair<std::string, std::string>> skipped;

  EvaluateOptions evaluate;
  evaluate.filter_chain = options.filter_chain;
  evaluate.frame = options.frame;
  evaluate.min_z_m = options.min_z_m;
  evaluate.max_z_m = options.max_z_m;
  internal::ViewProcessing processing;
  processing.options = &evaluate;
  processing.variants = {options.filters};
  processing.keep_images = true;
  processing.hash_inputs = false;
  for (const std::string& method : methods) {
    if (internal::IsIcpMethod(method)) processing.icp_voxel_m = internal::kIcpVoxelM;
  }

  std::vector<const DatasetView*> views;
  for (const auto& [camera, view] : set->views) views.push_back(&view);
  const BoardDetector detector(config.rig);
  const std::vector<internal::ViewData> data =
      internal::ProcessViews(views, config, detector, processing,
                             "fuse " + dataset_name + " set " + std::to_string(set->take),
                             options.threads, options.progress);
  const std::string intrinsics_warning = internal::UnusedHandEyeIntrinsicsWarning(config, data);
  std::map<int, const internal::ViewData*> set_views;
  for (const internal::ViewData& view : data) {
    if (view.ok) {
      set_views[view.camera] = &view;
    } else {
      skipped.push_back({view.file.filename().string(), view.error});
    }
  }
  if (set_views.empty()) {
    // The one line the CLI prints: say why, not only that.
    std::string why = "no view of set " + std::to_string(set->take) + " could be read";
    if (!skipped.empty()) {
      why += "; " + skipped.front().second;
      if (skipped.size() > 1) why += " (and " + std::to_string(skipped.size() - 1) + " more)";
    }
    throw InputError(dir, why);
  }
  // Camera 0 in the paper's layout; without a robot, the world camera.
  const int anchor = config.world_camera.value_or(set->views.begin()->first);
  std::map<std::string, PoseMethodResult> all_poses = internal::EstimateSetPoses(
      methods, set_views, config, internal::TruthInWorld(truth, config, set->take), set->take,
      anchor);
  // bundle-sets places the cameras from every set: the other sets' views are read for it too
  // (only to place the cameras; the cloud is this set's).
  std::vector<internal::ViewData> other_data;
  for (const std::string& method : methods) {
    if (!internal::NeedsFixedCameras(method)) continue;
    if (other_data.empty()) {
      std::vector<const DatasetView*> others;
      for (const DatasetSet& other : index.sets) {
        if (other.take == set->take) continue;
        for (const auto& [camera, view] : other.views) others.push_back(&view);
      }
      internal::ViewProcessing light = processing;
      light.keep_images = false;
      light.icp_voxel_m = 0;
      other_data =
          internal::ProcessViews(others, config, detector, light,
                                 "fuse " + dataset_name + ": the other sets, for " + method,
                                 options.threads, options.progress);
    }
    std::map<int, std::map<int, const internal::ViewData*>> by_set;
    by_set[set->take] = set_views;
    for (const internal::ViewData& view : other_data) {
      if (view.ok) by_set[view.take][view.camera] = &view;
    }
    std::vector<const std::map<int, const internal::ViewData*>*> sets;
    size_t chosen = 0;
    for (const auto& [take, views_of_set] : by_set) {
      if (take == set->take) chosen = sets.size();
      sets.push_back(&views_of_set);
    }
    all_poses[method] = internal::EstimateFixedCameraPoses(method, sets, config)[chosen];
  }

  std::vector<FuseResult> results;
  for (const std::string& method : methods) {
    const PoseMethodResult& poses = all_poses.at(method);
    FuseResult& result = results.emplace_back();
    result.dataset = dataset_name;
    result.method = method;
    result.set = set->take;
    result.skipped = skipped;
    result.warnings = internal::GroupRecordingWarnings(data);
    if (!intrinsics_warning.empty()) result.warnings.push_back(intrinsics_warning);
    ViewCloud& cloud = result.cloud;
    double expected_sq = 0;
    int expected_views = 0;
    for (const auto& [camera, rms_m] : poses.predicted_board_rms_m) {
      expected_sq += rms_m * rms_m;
      ++expected_views;
    }
    if (expected_views > 0)
      result.expected_board_rms_mm = 1e3 * std::sqrt(expected_sq / expected_views);
    DeprojectOptions deproject;
    deproject.min_z_m = options.min_z_m;
    deproject.max_z_m = options.max_z_m;
    deproject.keep_pixels = true;
    PointCloud points;
    for (const auto& [camera, view] : set_views) {
      const auto pose = poses.base_from_cam.find(camera);
      if (pose == poses.base_from_cam.end()) {
        const auto why = poses.failures.find(camera);
        result.skipped.push_back(
            {view->file.filename().string(),
             "no " + method + " pose: " + (why != poses.failures.end() ? why->second : "unknown")});
        continue;
      }
      const auto index_of_view = static_cast<int32_t>(cloud.view_names.size());
      cloud.view_names.push_back(view->file.stem().string());
      DeprojectDepth(view->aligned_depth.at(options.filters), view->color_intrinsics, deproject,
                     &points);
      const Eigen::Matrix3f rotation = pose->second.rotation.toRotationMatrix().cast<float>();
      const Eigen::Vector3f translation = pose->second.translation.cast<float>();
      const auto correction = poses.depth_correction.find(camera);
      const DepthCorrection depth =
          correction != poses.depth_correction.end() ? correction->second : DepthCorrection();
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3f point = depth.Apply(points.points_m[i].cast<double>()).cast<float>();
        cloud.points_m.push_back(rotation * point + translation);
        const cv::Vec3b rgb =
            view->color.data.at<cv::Vec3b>(points.pixels[i].y(), points.pixels[i].x());
        cloud.colors_rgb.push_back({rgb[0], rgb[1], rgb[2]});
        cloud.view.push_back(index_of_view);
      }
      result.points_per_view.push_back(points.size());
    }
    if (cloud.view_names.empty()) {
      throw InputError(
          dir, "no view of set " + std::to_string(set->take) + " has a " + method + " pose");
    }
    if (options.voxel_m > 0) cloud = VoxelDownsample(cloud, options.voxel_m);
  }
  return results;
}

}  // namespace rgbdcal
