// The per-view and per-set steps EvaluateDataset and FuseDataset share (internal to pipeline/).
//
// ProcessView: read a recording, run the filter chain over its frames up to the chosen one, align
// depth to colour, detect the rig's boards, estimate the board's pose by PnP, lift the labelled
// corners to 3-D, read the robot pose. EstimateSetPoses: every method's base_from_cam for the
// views of one set.
#pragma once

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/calib/pose_methods.h"
#include "rgbdcal/depth/point_cloud.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/pipeline/evaluate.h"
#include "rgbdcal/sensor/image.h"
#include "rgbdcal/sensor/intrinsics.h"
#include "rgbdcal/target/detect.h"

namespace rgbdcal::internal {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point start);

// XXH64 (seed 0) of the whole file, as `xxhsum -H64` prints it: identifies the exact input in
// results.json. Of a folder (a ROS 2 recording): of its files in name order, each one's name (with
// a NUL) and then its bytes.
std::string HashFile(const std::filesystem::path& path);
// The bytes of a recording: the file's size, or the sum of a folder's files.
uint64_t RecordingBytes(const std::filesystem::path& path);

// Labelled points of one view for one depth variant: label -> point in the colour camera.
struct LiftedPoints {
  std::map<int, Eigen::Vector3d> points;
  int no_depth = 0;
};

struct ViewData {
  int take = 0, camera = 0;
  std::filesystem::path file;
  bool ok = false;
  std::string error;
  std::optional<Rigid3d> base_from_tcp;
  // Robot poses from the recording's tf: how far the TCP moved from the first frame used (the
  // temporal filter's first) to the one evaluated; absent with robot pose files or one frame.
  std::optional<double> robot_moved_mm, robot_moved_deg;
  int board = -1;
  std::optional<Rigid3d> cam_from_board;
  double pnp_rms_px = 0;
  int markers_found = 0;
  int markers_inconsistent = 0;  // dropped: the board's layout puts them elsewhere (detect.h)
  std::map<std::string, LiftedPoints> variants;  // "off" / "on"
  // The ChArUco corners found on the view's board: pixels and their positions on the board (the
  // bundle method's observations), and the colour intrinsics they were seen with.
  std::vector<Eigen::Vector2d> charuco_pixels;
  std::vector<Eigen::Vector3d> charuco_points_in_board;
  std::map<std::string, double> timings_ms;
  std::string hash;
  uint64_t bytes = 0;
  // What the recording's reader warned of (RgbdSource::warnings: a recording read up to where it
  // was cut, lossy JPEG colour, no stereo baseline, ...).
  std::vector<std::string> recording_warnings;
  Intrinsics color_intrinsics;  // aligned depth deprojects with them
  // Only with ViewProcessing::icp_voxel_m > 0: the view's cloud for the ICP methods (colour camera
  // frame, the filtered depth when processed, else the raw; voxel-downsampled, coloured).
  PointCloud icp_cloud;
  // Only with ViewProcessing::keep_images: depth aligned to colour per variant and the colour
  // image.
  std::map<std::string, DepthImage> aligned_depth;
  ColorImage color;
};

struct ViewProcessing {
  const EvaluateOptions* options = nullptr;
  std::vector<std::string> variants;  // "off" and/or "on"
  bool keep_images = false;
  bool hash_inputs = true;
  double icp_voxel_m = 0;  // > 0: build ViewData::icp_cloud with this voxel edge
};

// Never throws InputError: a view that cannot be processed comes back with ok = false and the
// reason in `error`.
ViewData ProcessView(const DatasetView& view, const DatasetConfig& config,
                     const BoardDetector& detector, const ViewProcessing& processing);

// ProcessView over `views` on `threads` threads (0: all cores), with a progress bar titled `what`.
std::vector<ViewData> ProcessViews(const std::vector<const DatasetView*>& views,
                                   const DatasetConfig& config, const BoardDetector& detector,
                                   const ViewProcessing& processing, const std::string& what,
                                   int threads, const ProgressOptions& progress);

// The views' recording warnings, each text said once: "cuboid_0_1.bag: W" for one view, "W (12
// views: cuboid_0_1.bag, cuboid_1_1.bag, cuboid_2_1.bag and 9 more)" for several. In the order
// first seen; `views` is (file name, its warnings).
std::vector<std::string> GroupRecordingWarnings(
    const std::vector<std::pair<std::string, std::vector<std::string>>>& views);
std::vector<std::string> GroupRecordingWarnings(const std::vector<ViewData>& views);

// A model fit (calib/model_fit.h) as JSON: {tested (else untested_why), views, corners,
// reprojection_rms_px, views_rms_px, chi2, dof, p_value, priors {kind: {chi2, components}},
// misfit, pulled, refuted, and hand_eye_moved_mm / _deg when known}.
nlohmann::json ModelFitToJson(const ModelFit& fit);

// When rgbdcal.yaml takes a hand-eye result's tcp_from_cam but not the colour intrinsics it was
// estimated with (`handeye --intrinsics`), and those differ materially and measurably from the
// recordings' (sensor/intrinsics.h MaterialIntrinsicsDifferences): the warning that says so and
// which line to add. "" otherwise.
std::string UnusedHandEyeIntrinsicsWarning(const DatasetConfig& config,
                                           const std::vector<ViewData>& views);

// Every pose method's name: tcp, cuboid, double-sided, truth, bundle, bundle-depth, bundle-sets and
// bundle-sets-depth (a cell of fixed cameras: one bundle over every set), and the ICP
// baselines icp-p2plane, icp-colored (each view onto the rest, from the TCP poses),
// icp-p2plane-rough, icp-colored-rough (from the TCP poses off by ~1 cm and ~1 deg per axis, a
// rough guess), icp-multiway (Open3D's pose graph, from the TCP poses, the anchor held).
const std::vector<std::string>& KnownMethods();
bool IsKnownMethod(const std::string& name);
bool IsIcpMethod(const std::string& name);
// The voxel edge of the ICP methods' clouds.
constexpr double kIcpVoxelM = 0.008;
// "tcp, cuboid, ..." for messages.
std::string KnownMethodList();

std::string RigMethodName(const RigSpec& rig);
// The methods that apply to a rig, in KnownMethods' order with truth last: tcp, the rig chain's
// name, bundle, bundle-depth, the ICP baselines if `with_icp`, truth if `has_truth`; without a
// robot (`with_robot` false) not those that need one (NeedsRobot).
std::vector<std::string> ApplicableMethods(const RigSpec& rig, bool has_truth, bool with_icp,
                                           bool with_robot = true);
// tcp. (The ICP baselines start from the TCP poses with a robot, from the rig chain's without.)
bool NeedsRobot(const std::string& method);
// bundle-sets, bundle-sets-depth and bundle-sets-intrinsics: one problem over every set, for a
// cell whose cameras stay
// where they are (world_camera); EstimateFixedCameraPoses, not EstimateSetPoses, places their
// views.
bool NeedsFixedCameras(const std::string& method);

// A cell without a robot (DatasetConfig::world_camera): its world frame is the world camera's
// colour frame. The rig chain and the references place the views through the anchor's
// base_from_tcp * tcp_from_cam; here the world camera is given a stand-in for them that is exact,
// the identity for both (WorldCameraPose: the identity for the world camera, nullopt for the
// others and in a cell with a robot; ChainTcpFromCam: the identity, or the cell's tcp_from_cam).
std::optional<Rigid3d> WorldCameraPose(const DatasetConfig& config, int camera);
Rigid3d ChainTcpFromCam(const DatasetConfig& config);
// The truth of set `take` in the dataset's world frame: as it is with a robot (its base frame);
// without one, its poses and corners moved into the world camera's frame of that set (nullopt if
// truth.json has no pose for it).
std::optional<DatasetTruth> TruthInWorld(const std::optional<DatasetTruth>& truth,
                                         const DatasetConfig& config, int take);
// The method names to run on a dataset: `requested` after checking it against the dataset (throws
// InputError naming `dataset_dir`), or when empty the applicable ones (the slow ICP baselines only
// `with_icp`).
std::vector<std::string> ResolveMethods(const std::filesystem::path& dataset_dir,
                                        const std::vector<std::string>& requested,
                                        const DatasetConfig& config, bool has_truth,
                                        bool with_icp = false);

// The bundle's prior sigmas for a dataset: rgbdcal.yaml's `uncertainty:` (with the hand-eye
// result's own deviations when it names one, DatasetConfig), key by key, else the defaults.
void ApplyErrorBudget(const DatasetConfig& config, BundleOptions* options);

// Every method's poses for one complete set; `set_views` maps camera -> processed view. bundle:
// every view's ChArUco corners, the robot poses with the arm's and the hand-eye's stated accuracy
// (ApplyErrorBudget), the rig refined within its build tolerance; bundle-depth: the same with the
// lifted corners against their board planes and one depth scale for the set's camera (the paper's
// cell carries one camera), from the filtered depth ("on") when it was processed, else the raw.
std::map<std::string, PoseMethodResult> EstimateSetPoses(
    const std::vector<std::string>& methods, const std::map<int, const ViewData*>& set_views,
    const DatasetConfig& config, const std::optional<DatasetTruth>& truth, int take, int anchor);

// bundle-sets, for a cell of fixed cameras (world_camera): one bundle over the complete `sets`,
// each camera's pose once (the world camera held at the origin), the rig's pose per set (it may be
// moved between sets), the rig's faces refined within their build tolerance once for all: moved
// rigs show the faces' build errors, which one set cannot. Per set, the same camera poses.
// `method` bundle-sets-depth: with the lifted corners against their board planes and each
// camera's depth scale, as bundle-depth; bundle-sets-intrinsics: with each camera's colour fx, fy,
// cx, cy estimated from its corners, within `uncertainty:`'s color_focal_pct and color_center_px
// of the recorded (or stated) ones (each PoseMethodResult's color_intrinsics).
std::vector<PoseMethodResult> EstimateFixedCameraPoses(
    const std::string& method, const std::vector<const std::map<int, const ViewData*>*>& sets,
    const DatasetConfig& config);

}  // namespace rgbdcal::internal
