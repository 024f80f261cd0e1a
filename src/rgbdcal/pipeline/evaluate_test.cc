#include "rgbdcal/pipeline/evaluate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/io/robtarget.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/pipeline/fuse.h"
#include "rgbdcal/pipeline/view_processing.h"
#include "rgbdcal/sim/dataset_writer.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using rgbdcal::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

std::string FileText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The simulated paper cuboid without progress output: `sets` sets of `frames` frames per view,
// recorded as `format`, the robot poses in pose files or only in the recordings' tf.
sim::SimulateOptions QuietCuboid(int sets, int frames,
                                 sim::RecordingFormat format = sim::RecordingFormat::kRealSense,
                                 bool robot_poses_from_tf = false) {
  sim::SimulateOptions options;
  options.scenario.sets = sets;
  options.frames = frames;
  options.progress.enabled = false;
  options.recording = format;
  options.robot_poses_from_tf = robot_poses_from_tf;
  return options;
}

class EvaluateSimulated : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("evaluate_sim");
    sim::SimulateDataset(QuietCuboid(3, 1), dir_->path());
  }
  static void TearDownTestSuite() { delete dir_; }

  static EvaluateOptions Options(int threads, const std::string& filters) {
    EvaluateOptions options;
    options.threads = threads;
    options.filters = filters;
    options.progress.enabled = false;
    return options;
  }
  // A copy of the dataset (recordings hard-linked) that a test may break.
  static fs::path Copy(const std::string& name) {
    const fs::path to = dir_->path().parent_path() / (dir_->path().filename().string() + name);
    fs::remove_all(to);
    fs::create_directories(to);
    for (const fs::directory_entry& entry : fs::directory_iterator(dir_->path())) {
      if (entry.path().extension() == ".bag") {
        fs::create_hard_link(entry.path(), to / entry.path().filename());
      } else {
        fs::copy_file(entry.path(), to / entry.path().filename());
      }
    }
    return to;
  }
  static TempDir* dir_;
};
TempDir* EvaluateSimulated::dir_ = nullptr;

// The default method lists follow the rig and leave out the slow ICP baselines unless asked.
TEST(Methods, ApplicableOnesFollowTheRig) {
  RigSpec cuboid, double_sided;
  cuboid.boards.resize(3);
  double_sided.boards.resize(2);
  using V = std::vector<std::string>;
  EXPECT_EQ(internal::ApplicableMethods(cuboid, true, false),
            (V{"tcp", "cuboid", "bundle", "bundle-depth", "truth"}));
  EXPECT_EQ(internal::ApplicableMethods(double_sided, false, false),
            (V{"tcp", "double-sided", "bundle", "bundle-depth"}));
  EXPECT_EQ(internal::ApplicableMethods(cuboid, true, true),
            (V{"tcp", "cuboid", "bundle", "bundle-depth", "icp-p2plane", "icp-colored",
               "icp-p2plane-rough", "icp-colored-rough", "icp-multiway", "truth"}));
  // Without a robot: none that needs one, and the bundle over the sets of fixed cameras.
  EXPECT_EQ(internal::ApplicableMethods(cuboid, true, false, false),
            (V{"cuboid", "bundle", "bundle-depth", "bundle-sets", "bundle-sets-depth",
               "bundle-sets-intrinsics", "truth"}));
  EXPECT_EQ(internal::ApplicableMethods(cuboid, true, true, false),
            (V{"cuboid", "bundle", "bundle-depth", "bundle-sets", "bundle-sets-depth",
               "bundle-sets-intrinsics", "icp-p2plane", "icp-colored", "icp-p2plane-rough",
               "icp-colored-rough", "icp-multiway", "truth"}));
  // Every known method but the other rig's chain, once.
  V all = internal::ApplicableMethods(double_sided, true, true);
  all.push_back("cuboid");
  all.push_back("bundle-sets");
  all.push_back("bundle-sets-depth");
  all.push_back("bundle-sets-intrinsics");
  std::sort(all.begin(), all.end());
  V known = internal::KnownMethods();
  std::sort(known.begin(), known.end());
  EXPECT_EQ(all, known);
}

// Views are processed in parallel; each writes only its own slot, so the thread count changes
// nothing in the result (the ThreadSanitizer build runs this with 1 and 3 threads).
TEST_F(EvaluateSimulated, ThreadCountDoesNotChangeTheResult) {
  const EvaluationResult one = EvaluateDataset(dir_->path(), Options(1, "both"));
  const EvaluationResult three = EvaluateDataset(dir_->path(), Options(3, "both"));
  EXPECT_EQ(one.takes, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(three.takes, one.takes);
  EXPECT_TRUE(one.skipped.empty());
  ASSERT_EQ(three.stats.size(), one.stats.size());
  ASSERT_FALSE(one.stats.empty());
  for (size_t i = 0; i < one.stats.size(); ++i) {
    SCOPED_TRACE(one.stats[i].method + " " + one.stats[i].reference + " " + one.stats[i].filters);
    EXPECT_EQ(three.stats[i].method, one.stats[i].method);
    EXPECT_GT(one.stats[i].pooled.pairs, 0u);
    EXPECT_EQ(three.stats[i].pooled.pairs, one.stats[i].pooled.pairs);
    EXPECT_EQ(three.stats[i].pooled.rmse_mm, one.stats[i].pooled.rmse_mm);
    EXPECT_EQ(three.stats[i].pooled.max_mm, one.stats[i].pooled.max_mm);
  }
  EXPECT_EQ(three.views, one.views);
  EXPECT_EQ(three.inputs, one.inputs);
  EXPECT_EQ(three.predictions, one.predictions);  // Monte Carlo seeded by the set
}

// Which method to trust, without the truth: every view gets an expected error at its board's
// corners from tcp, the cuboid chain and the bundle methods; they rank bundle < tcp < cuboid, as
// the errors against the truth do here, and each is within a factor 2.5 of the actual. (One
// dataset is one draw of what its sets share, the hand-eye's and the taught poses' errors, so the
// band is wide; over 40 cells calib/pose_uncertainty_test finds actual over expected 0.97-1.01.)
TEST_F(EvaluateSimulated, ExpectedAccuracyRanksTheMethodsAsTheTruthDoes) {
  const EvaluationResult result = EvaluateDataset(dir_->path(), Options(2, "off"));
  std::map<std::string, int> views;
  for (const json& prediction : result.predictions) {
    ++views[prediction["method"].get<std::string>()];
    EXPECT_GT(prediction["board_rms_mm"].get<double>(), 0.05) << prediction.dump();
    EXPECT_LT(prediction["board_rms_mm"].get<double>(), 10) << prediction.dump();
  }
  EXPECT_EQ(views, (std::map<std::string, int>{
                       {"bundle", 18}, {"bundle-depth", 18}, {"cuboid", 18}, {"tcp", 18}}));
  std::map<std::string, std::pair<double, double>> accuracy;  // expected, actual
  std::vector<std::string> order;
  for (const json& entry : result.accuracy) {
    order.push_back(entry["method"]);
    accuracy[entry["method"]] = {entry["predicted_board_rms_mm"], entry["actual_board_rms_mm"]};
    std::printf("  %-13s expected %.3f mm, actual %.3f mm at the corners\n", order.back().c_str(),
                accuracy[order.back()].first, accuracy[order.back()].second);
  }
  ASSERT_EQ(order.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(order.begin() + 2, order.end()),
            (std::vector<std::string>{"tcp", "cuboid"}));
  for (const auto& [method, values] : accuracy) {
    EXPECT_GT(values.second / values.first, 1 / 2.5) << method;
    EXPECT_LT(values.second / values.first, 2.5) << method;
  }
  EXPECT_LT(accuracy["bundle"].second, accuracy["tcp"].second);
  EXPECT_LT(accuracy["tcp"].second, accuracy["cuboid"].second);
}

// The rig as the bundle measured it (3 sets): its faces nearer the truth in rotation than the rig
// file's, and a dataset whose rgbdcal.yaml names it places the cuboid chain's cameras better. (In
// sample here; measured out of sample, 10 sets against the other 10, in the README.)
TEST_F(EvaluateSimulated, RigAsBuiltIsNearerTheTruthAndPlacesTheCuboidBetter) {
  EvaluateOptions options = Options(2, "on");
  options.methods = {"cuboid", "bundle"};
  const EvaluationResult result = EvaluateDataset(dir_->path(), options);
  ASSERT_TRUE(result.rig_as_built.has_value());
  const json& rig = result.rig_as_built_json;
  EXPECT_EQ(rig["method"], "bundle");
  EXPECT_EQ(rig["sets"], 3);
  EXPECT_EQ(rig["file"], "rigs/" + result.dataset + ".yaml");
  ASSERT_EQ(rig["boards"].size(), 3u);
  // The first board is the rig's frame: it stays.
  EXPECT_EQ(rig["boards"][0]["moved_mm"], 0.0);
  for (size_t b = 1; b < 3; ++b) {
    const json& board = rig["boards"][b];
    SCOPED_TRACE(board["board"].get<std::string>());
    EXPECT_GT(board["moved_deg"].get<double>(), 0.0);
    EXPECT_GT(board["spread_deg"].get<double>(), 0.0);
    // The build error is 0.12 deg per axis; the bundle measures it to a few hundredths.
    EXPECT_LT(board["error_deg"].get<double>(), 0.5 * board["nominal_error_deg"].get<double>());
  }
  // The same recordings, the rig file replaced by the one measured.
  const fs::path copy = Copy("_rig_as_built");
  std::ofstream(copy / "rig_as_built.yaml") << RigToYaml(*result.rig_as_built);
  std::ifstream in(copy / "rgbdcal.yaml");
  std::string line, config;
  bool in_rig = false;
  while (std::getline(in, line)) {
    if (line.rfind("rig:", 0) == 0) {
      config += "rig: rig_as_built.yaml\n";
      in_rig = true;
    } else if (!in_rig || (!line.empty() && line[0] != ' ')) {
      in_rig = false;
      config += line + "\n";
    }
  }
  in.close();
  std::ofstream(copy / "rgbdcal.yaml") << config;
  options.methods = {"cuboid"};
  const EvaluationResult again = EvaluateDataset(copy, options);
  auto mean_rotation_deg = [](const EvaluationResult& r) {
    double sum = 0;
    int n = 0;
    for (const PoseError& e : r.pose_errors) {
      if (e.method != "cuboid") continue;
      sum += e.rotation_deg;
      ++n;
    }
    return sum / n;
  };
  EXPECT_LT(mean_rotation_deg(again), 0.8 * mean_rotation_deg(result));
  fs::remove_all(copy);
}

// icp-multiway records every pairwise registration of every set, as results.json lists them.
TEST_F(EvaluateSimulated, MultiwayListsEveryPairOfEverySet) {
  EvaluateOptions options = Options(2, "on");
  options.methods = {"tcp", "icp-multiway"};
  const EvaluationResult result = EvaluateDataset(dir_->path(), options);
  ASSERT_EQ(result.takes.size(), 3u);
  ASSERT_EQ(result.icp_pairs.size(), 3u * 15);  // six views: 15 pairs per set
  std::set<std::tuple<int, int, int>> seen;
  for (const nlohmann::json& pair : result.icp_pairs) {
    SCOPED_TRACE(pair.dump());
    EXPECT_EQ(pair["method"], "icp-multiway");
    const int a = pair["cameras"][0], b = pair["cameras"][1];
    EXPECT_LT(a, b);
    seen.insert({pair["set"].get<int>(), a, b});
    for (const char* fitness : {"start_fitness", "fitness"}) {
      EXPECT_GE(pair[fitness].get<double>(), 0);
      EXPECT_LE(pair[fitness].get<double>(), 1);
    }
    EXPECT_GE(pair["moved_mm"].get<double>(), 0);
    EXPECT_EQ(pair["edge"].get<bool>(), pair["fitness"].get<double>() >= 0.3);
    EXPECT_TRUE(!pair["kept"].get<bool>() || pair["edge"].get<bool>());
  }
  EXPECT_EQ(seen.size(), result.icp_pairs.size());
}

// Batch resilience: two sets with corrupt recordings (one cut off, one random bytes) are listed
// with the reason; the third is evaluated.
TEST_F(EvaluateSimulated, CorruptSetsAreListedAndTheOthersEvaluated) {
  const fs::path data = Copy("_corrupt");
  const fs::path cut = data / "cuboid_3_1.bag";
  const std::string bytes = FileText(cut);
  fs::remove(cut);  // a hard link: replace, do not edit
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  const fs::path random = data / "cuboid_0_3.bag";
  fs::remove(random);
  {
    std::mt19937 rng(11);
    std::ofstream out(random, std::ios::binary);
    for (int i = 0; i < 40000; ++i) out.put(static_cast<char>(rng() & 0xff));
  }
  const EvaluationResult result = EvaluateDataset(data, Options(2, "off"));
  EXPECT_EQ(result.takes, (std::vector<int>{2}));
  std::map<std::string, std::string> skipped(result.skipped.begin(), result.skipped.end());
  EXPECT_EQ(skipped.size(), 4u);
  EXPECT_THAT(skipped["cuboid_3_1.bag"], HasSubstr(cut.string() + ": "));
  EXPECT_THAT(skipped["cuboid_3_1.bag"], HasSubstr("truncated"));
  EXPECT_THAT(skipped["cuboid_0_3.bag"], HasSubstr(random.string() + ": "));
  EXPECT_THAT(skipped["cuboid_0_3.bag"], HasSubstr("not a ROS bag"));
  EXPECT_EQ(skipped["set 1"], "incomplete: camera 3 missing");
  EXPECT_EQ(skipped["set 3"], "incomplete: camera 0 missing");
  for (const MethodReferenceStats& stats : result.stats) {
    EXPECT_EQ(stats.per_set.size(), 1u);
    EXPECT_GT(stats.pooled.pairs, 0u) << stats.method << " " << stats.reference;
  }
  // The results file lists them too.
  const nlohmann::json json = ResultsJson({result});
  EXPECT_EQ(json["skipped"].size(), 4u);
  fs::remove_all(data);
}

// A view whose robot pose file is missing cannot be placed by the TCP chain (nor anchor the rig
// chain, when it is camera 0): the results and the tables say which view, by which method and why,
// and that method's statistics leave its corners out rather than silently shrinking.
TEST_F(EvaluateSimulated, ViewsAMethodCannotPlaceAreListed) {
  const fs::path data = Copy("_no_pose");
  ASSERT_TRUE(fs::remove(data / "cuboid_4_2.txt"));
  const EvaluationResult result = EvaluateDataset(data, Options(2, "off"));
  const EvaluationResult whole = EvaluateDataset(dir_->path(), Options(2, "off"));
  EXPECT_EQ(result.takes, (std::vector<int>{1, 2, 3}));
  std::set<std::string> failures;
  for (const nlohmann::json& failure : result.pose_failures) {
    failures.insert(
        failure["method"].get<std::string>() + " " + std::to_string(failure["set"].get<int>()) +
        " " + std::to_string(failure["camera"].get<int>()) + " " +
        failure["file"].get<std::string>() + " " + failure["reason"].get<std::string>());
  }
  EXPECT_TRUE(failures.count("tcp 2 4 cuboid_4_2.bag no robot pose")) << result.pose_failures;
  EXPECT_TRUE(whole.pose_failures.empty()) << whole.pose_failures;
  // The tcp rows lose that view's corners; the cuboid chain, anchored at camera 0, keeps them.
  auto pairs = [](const EvaluationResult& r, const std::string& method) {
    for (const MethodReferenceStats& stats : r.stats) {
      if (stats.method == method && stats.reference == "truth") return stats.pooled.pairs;
    }
    return size_t{0};
  };
  EXPECT_LT(pairs(result, "tcp"), pairs(whole, "tcp"));
  EXPECT_GT(pairs(result, "tcp"), 0u);
  EXPECT_EQ(pairs(result, "cuboid"), pairs(whole, "cuboid"));
  EXPECT_THAT(FormatTables({result}),
              HasSubstr("tcp placed no pose for 1 view(s) (no robot pose): cuboid_4_2.bag\n"));
  EXPECT_THAT(FormatTables({whole}), ::testing::Not(HasSubstr("placed no pose")));
  EXPECT_EQ(ResultsJson({result})["datasets"][0]["pose_failures"], result.pose_failures);
  fs::remove_all(data);
}

// Without camera 0's robot poses the rig chain has no anchor: it places nothing, and its rows
// have no statistics (null in results.json, "-" in the tables), not a perfect 0.
TEST_F(EvaluateSimulated, AMethodThatPlacedNothingHasNoStatistics) {
  const fs::path data = Copy("_no_anchor");
  for (int take : {1, 2, 3})
    ASSERT_TRUE(fs::remove(data / ("cuboid_0_" + std::to_string(take) + ".txt")));
  EvaluateOptions options = Options(2, "off");
  options.methods = {"tcp", "cuboid"};
  options.references = {"truth"};
  const EvaluationResult result = EvaluateDataset(data, options);
  const json results = ResultsJson({result});
  int cuboid_rows = 0;
  for (const json& row : results["summary"]) {
    if (row["method"] == "cuboid") {
      ++cuboid_rows;
      EXPECT_EQ(row["pairs"], 0) << row;
      EXPECT_TRUE(row["rmse_mm"].is_null()) << row;
      EXPECT_TRUE(row["mae_mm"].is_null()) << row;
    } else {
      EXPECT_GT(row["rmse_mm"].get<double>(), 0) << row;
    }
  }
  EXPECT_EQ(cuboid_rows, 2);
  const std::string tables = FormatTables({result});
  EXPECT_THAT(tables, HasSubstr("cuboid placed no pose for 18 view(s) (anchor camera has no robot "
                                "pose)"));
  EXPECT_THAT(tables, HasSubstr("    cuboid                 truth  pooled                -         "
                                "-         -         -        0\n"));
  fs::remove_all(data);
}

// The bundle over every set is for fixed cameras: a robot's cell visits its positions anew in
// each set.
TEST_F(EvaluateSimulated, TheBundleOverTheSetsNeedsFixedCameras) {
  EvaluateOptions options = Options(2, "off");
  for (const char* method : {"bundle-sets", "bundle-sets-depth", "bundle-sets-intrinsics"}) {
    options.methods = {method};
    try {
      EvaluateDataset(dir_->path(), options);
      ADD_FAILURE() << method << " evaluated in a robot's cell";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("' is for a cell of fixed cameras (world_camera: N)"));
    }
  }
}

// What is evaluated but looks wrong is said: a camera the rig names that no set recorded, and a
// view whose recording is a copy of another's.
TEST_F(EvaluateSimulated, MissingCamerasAndCopiedRecordingsAreWarnedAbout) {
  const fs::path data = Copy("_warnings");
  for (int take = 1; take <= 3; ++take) {
    ASSERT_TRUE(fs::remove(data / ("cuboid_5_" + std::to_string(take) + ".bag")));
    ASSERT_TRUE(fs::remove(data / ("cuboid_5_" + std::to_string(take) + ".txt")));
  }
  ASSERT_TRUE(fs::remove(data / "cuboid_3_2.bag"));
  fs::copy_file(data / "cuboid_2_2.bag", data / "cuboid_3_2.bag");
  EvaluateOptions options = Options(2, "off");
  options.methods = {"tcp", "truth"};
  const EvaluationResult result = EvaluateDataset(data, options);
  EXPECT_EQ(result.takes, (std::vector<int>{1, 2, 3}));
  EXPECT_THAT(result.warnings,
              ::testing::UnorderedElementsAre(
                  "camera 5 (the rig's view of back) has no recording in any set; evaluated "
                  "without it",
                  "cuboid_3_2.bag has the same contents as cuboid_2_2.bag (a copied file?)"));
  EXPECT_THAT(FormatTables({result}), HasSubstr("  warning: camera 5 (the rig's view of back)"));
  EXPECT_EQ(ResultsJson({result})["datasets"][0]["warnings"].size(), 2u);
  EXPECT_THAT(EvaluateDataset(dir_->path(), options).warnings, ::testing::IsEmpty());
  fs::remove_all(data);
}

// A dataset whose robot poses are Universal Robots script poses (metres, rotation vector), with
// rgbdcal.yaml naming those conventions, places every view where the robtargets placed it.
TEST_F(EvaluateSimulated, RobotPosesInOtherConventionsGiveTheSamePoses) {
  const fs::path data = Copy("_ur");
  for (const fs::directory_entry& entry : fs::directory_iterator(data)) {
    if (entry.path().extension() != ".txt") continue;
    const Rigid3d pose = ReadRobTargetFile(entry.path());
    const Eigen::AngleAxisd rotation(pose.rotation);
    const Eigen::Vector3d r = rotation.angle() * rotation.axis();
    char text[256];
    std::snprintf(text, sizeof(text), "p[%.17g, %.17g, %.17g, %.17g, %.17g, %.17g]\n",
                  pose.translation.x(), pose.translation.y(), pose.translation.z(), r.x(), r.y(),
                  r.z());
    fs::remove(entry.path());
    std::ofstream(entry.path()) << text;
  }
  std::string yaml = FileText(data / "rgbdcal.yaml");
  const std::string abb_conventions =
      "conventions: {robot_position_unit: mm, robot_rotation: quaternion_wxyz}";
  ASSERT_NE(yaml.find(abb_conventions), std::string::npos);
  yaml.replace(yaml.find(abb_conventions), abb_conventions.size(),
               "conventions: {robot_position_unit: m, robot_rotation: rotation_vector}");
  fs::remove(data / "rgbdcal.yaml");
  std::ofstream(data / "rgbdcal.yaml") << yaml;
  EvaluateOptions options = Options(2, "off");
  options.methods = {"tcp", "cuboid"};
  const EvaluationResult ur = EvaluateDataset(data, options);
  const EvaluationResult abb = EvaluateDataset(dir_->path(), options);
  ASSERT_EQ(ur.poses.size(), abb.poses.size());
  ASSERT_EQ(ur.poses.size(), 3u * 6u * 2u);
  for (size_t i = 0; i < ur.poses.size(); ++i) {
    EXPECT_EQ(ur.poses[i].method, abb.poses[i].method);
    EXPECT_THAT(ur.poses[i].base_from_cam, Rigid3dNear(abb.poses[i].base_from_cam, 1e-12, 1e-12))
        << ur.poses[i].method << " set " << ur.poses[i].take << " camera " << ur.poses[i].camera;
  }
  // Read with the default (ABB) conventions the same files are refused, naming one.
  fs::remove(data / "rgbdcal.yaml");
  fs::copy_file(dir_->path() / "rgbdcal.yaml", data / "rgbdcal.yaml");
  const EvaluationResult wrong = EvaluateDataset(data, options);
  EXPECT_TRUE(wrong.takes.empty());
  ASSERT_FALSE(wrong.skipped.empty());
  EXPECT_THAT(wrong.skipped.front().second, HasSubstr("a flat pose must have 7 numbers"));
  fs::remove_all(data);
}

// The same simulated cell recorded as realsense-ros publishes it (rosbag record of the colour, the
// raw depth and /tf_static; or ros2 bag record, in MCAP or SQLite; or through image_transport's
// lossless compressions; or with depth in metres) evaluates as the SDK's recording does: the same
// poses, and the same
// errors but for the SDK's depth units, a float32 (0.001f is 4.7e-8 m off a millimetre), measured
// at most 1e-4 mm apart. With the depth the driver aligned to colour the poses stay the same (the
// colour is), and the errors grow: the driver keeps the depth camera's Z, and the filters then run
// on re-projected depth (+0.16 mm unfiltered and +0.69 mm filtered for every method on 2 sets).
TEST_F(EvaluateSimulated, ARosCameraDriversRecordingEvaluatesAsTheSdksDoes) {
  EvaluateOptions options = Options(2, "both");
  options.methods = {"tcp", "cuboid", "truth"};
  const EvaluationResult sdk = EvaluateDataset(dir_->path(), options);
  // The last two: MCAP with image_transport's lossless compressions (PNG colour, RVL depth), and
  // a ROS 1 bag with depth in metres (32FC1).
  const std::vector<sim::RecordingFormat> formats = {
      sim::RecordingFormat::kRos,  sim::RecordingFormat::kRosAligned,
      sim::RecordingFormat::kRos2, sim::RecordingFormat::kRos2Sqlite,
      sim::RecordingFormat::kRos2, sim::RecordingFormat::kRos};
  for (size_t f = 0; f < formats.size(); ++f) {
    const sim::RecordingFormat format = formats[f];
    const bool aligned = format == sim::RecordingFormat::kRosAligned;
    const bool compressed = f == formats.size() - 2;
    const bool metres = f == formats.size() - 1;
    SCOPED_TRACE("recording " + std::to_string(f) + (compressed ? " (compressed)" : "") +
                 (metres ? " (32FC1)" : ""));
    TempDir dir("evaluate_ros_" + std::to_string(f));
    sim::SimulateOptions simulate = QuietCuboid(3, 1, format);
    if (compressed) {
      simulate.color_transport = "png";
      simulate.depth_transport = "rvl";
    }
    if (metres) simulate.depth_encoding = "32FC1";
    sim::SimulateDataset(simulate, dir.path());
    const EvaluationResult ros = EvaluateDataset(dir.path(), options);
    EXPECT_TRUE(ros.skipped.empty());
    // A ROS 2 recording is a folder: its size and hash are its files' (no two views alike).
    EXPECT_THAT(ros.warnings, ::testing::IsEmpty());
    std::set<std::string> hashes;
    for (const nlohmann::json& input : ros.inputs) {
      hashes.insert(input["hash"].get<std::string>());
      uint64_t bytes = 0;
      const fs::path path = dir.path() / input["file"].get<std::string>();
      if (fs::is_directory(path)) {
        for (const fs::directory_entry& entry : fs::directory_iterator(path)) {
          bytes += fs::file_size(entry.path());
        }
      } else {
        bytes = fs::file_size(path);
      }
      EXPECT_EQ(input["bytes"].get<uint64_t>(), bytes) << input.dump();
    }
    EXPECT_EQ(hashes.size(), ros.inputs.size());
    ASSERT_EQ(ros.poses.size(), sdk.poses.size());
    for (size_t i = 0; i < ros.poses.size(); ++i) {
      EXPECT_EQ(ros.poses[i].method, sdk.poses[i].method);
      EXPECT_THAT(ros.poses[i].base_from_cam, Rigid3dNear(sdk.poses[i].base_from_cam, 1e-12, 1e-12))
          << ros.poses[i].method << " set " << ros.poses[i].take << " camera "
          << ros.poses[i].camera;
    }
    ASSERT_EQ(ros.stats.size(), sdk.stats.size());
    for (size_t i = 0; i < ros.stats.size(); ++i) {
      const MethodReferenceStats& a = ros.stats[i];
      const MethodReferenceStats& b = sdk.stats[i];
      ASSERT_EQ(a.method + a.reference + a.filters, b.method + b.reference + b.filters);
      const std::string what = a.method + " vs " + a.reference + " filters " + a.filters;
      EXPECT_GT(b.pooled.pairs, 1000u) << what;
      if (!aligned) {
        EXPECT_EQ(a.pooled.pairs, b.pooled.pairs) << what;
        EXPECT_NEAR(a.pooled.rmse_mm, b.pooled.rmse_mm, 1e-3) << what;
      } else if (a.reference == "truth") {
        // Within what the driver's depth-camera Z (up to 1 mm at the D415's inter-camera
        // rotation) and filtering after alignment explain, and never better.
        EXPECT_NEAR(a.pooled.pairs, b.pooled.pairs, 0.02 * b.pooled.pairs) << what;
        EXPECT_GT(a.pooled.rmse_mm, b.pooled.rmse_mm) << what;
        EXPECT_LT(a.pooled.rmse_mm, b.pooled.rmse_mm + 1.0) << what;
      }
    }
  }
}

// A strong rational lens (coefficients of the size an Azure Kinect's colour calibration states: up
// to 29 px at this camera's corners) that a ROS 2 recording states is undone: the camera-pose
// methods place the views as well as on the lens-free cell. The same lens unstated (a recording
// saying "no lens") misplaces them: the test that the stated lens is what does the work.
TEST_F(EvaluateSimulated, ARationalLensTheRecordingStatesIsUndone) {
  EvaluateOptions options = Options(2, "off");
  options.methods = {"cuboid", "bundle", "truth"};
  // Mean translation error per method over every view, mm.
  const auto mean_error_mm = [](const EvaluationResult& result) {
    std::map<std::string, std::pair<double, int>> sums;
    for (const PoseError& error : result.pose_errors) {
      sums[error.method].first += error.translation_mm;
      ++sums[error.method].second;
    }
    std::map<std::string, double> mean;
    for (const auto& [method, sum] : sums) mean[method] = sum.first / sum.second;
    return mean;
  };
  const std::map<std::string, double> plain = mean_error_mm(EvaluateDataset(dir_->path(), options));
  std::map<std::string, double> stated, unstated;
  for (const bool recorded : {true, false}) {
    TempDir dir(std::string("evaluate_rational_") + (recorded ? "stated" : "unstated"));
    sim::SimulateOptions simulate = QuietCuboid(3, 1, sim::RecordingFormat::kRos2);
    simulate.scenario.color_lens.model = DistortionModel::kRationalPolynomial;
    simulate.scenario.color_lens.coeffs = {0.5157, -2.6167, 0.0007,  -0.0002,
                                           1.5485, 0.3964,  -2.4426, 1.4748};
    simulate.scenario.color_lens.recorded = recorded;
    sim::SimulateDataset(simulate, dir.path());
    const EvaluationResult result = EvaluateDataset(dir.path(), options);
    EXPECT_TRUE(result.skipped.empty());
    EXPECT_THAT(result.warnings, ::testing::IsEmpty());
    (recorded ? stated : unstated) = mean_error_mm(result);
  }
  for (const char* method : {"cuboid", "bundle"}) {
    SCOPED_TRACE(method);
    ASSERT_GT(plain.at(method), 0);
    // Stated: as good as without a lens, within what re-rendering the images moves (measured,
    // bundle: 0.51 mm without a lens, 0.48 mm with it stated).
    EXPECT_LT(stated.at(method), 1.25 * plain.at(method) + 0.1);
    EXPECT_LT(stated.at(method), unstated.at(method));
  }
  // Unstated, the bundle's error more than doubles (measured 0.48 -> 1.06 mm); asserted at 1.6x.
  EXPECT_GT(unstated.at("bundle"), 1.6 * stated.at("bundle"));
  RecordProperty("bundle_stated_mm", std::to_string(stated.at("bundle")));
  RecordProperty("bundle_unstated_mm", std::to_string(unstated.at("bundle")));
  RecordProperty("bundle_plain_mm", std::to_string(plain.at("bundle")));
}

// A time-of-flight camera's depth is not rectified: its driver states the depth camera's rational
// lens (here of the size an Azure Kinect's depth camera states: up to 116 px at the corners of
// this 1280x720 stream). Stated in a ROS 2 recording, it is undone wherever depth is deprojected
// and aligned: the truth poses' corner RMSE against the truth (the depth-noise floor) and the
// bundle's pose errors are those of the lens-free cell. (Unstated, the corner statistics hardly
// move, 4.84 against 4.84 mm, though the aligned depth images differ: within 200 px of the
// centre, where the boards are, this lens moves a pixel by under 3 px, and a corner's depth is
// read off its own board. The aligner's and the deprojection's use of a lens are asserted in
// depth/align_test and depth/point_cloud_test.)
TEST_F(EvaluateSimulated, ADepthLensTheRecordingStatesIsUndone) {
  EvaluateOptions options = Options(2, "off");
  options.methods = {"cuboid", "bundle", "truth"};
  const auto truth_rmse_mm = [](const EvaluationResult& result) {
    for (const MethodReferenceStats& stats : result.stats) {
      if (stats.method == "truth" && stats.reference == "truth") return stats.pooled;
    }
    ADD_FAILURE() << "no truth-vs-truth row";
    return ErrorStats{};
  };
  const auto mean_bundle_error_mm = [](const EvaluationResult& result) {
    double sum = 0;
    int n = 0;
    for (const PoseError& error : result.pose_errors) {
      if (error.method != "bundle") continue;
      sum += error.translation_mm;
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  };
  const EvaluationResult plain = EvaluateDataset(dir_->path(), options);
  TempDir dir("evaluate_depth_lens");
  sim::SimulateOptions simulate = QuietCuboid(3, 1, sim::RecordingFormat::kRos2);
  simulate.scenario.depth_lens.model = DistortionModel::kRationalPolynomial;
  simulate.scenario.depth_lens.coeffs = {5.2, 3.4, 0.00002, -0.00005, 0.17, 5.5, 5.2, 0.9};
  simulate.scenario.depth_lens.recorded = true;
  sim::SimulateDataset(simulate, dir.path());
  const Intrinsics recorded = OpenRgbdSource(dir / "cuboid_0_1")->geometry().depth_intrinsics;
  EXPECT_EQ(recorded.model, DistortionModel::kRationalPolynomial);
  EXPECT_EQ(recorded.coeffs, simulate.scenario.depth_lens.coeffs);
  const EvaluationResult stated = EvaluateDataset(dir.path(), options);
  EXPECT_TRUE(stated.skipped.empty());
  EXPECT_THAT(stated.warnings, ::testing::IsEmpty());
  const ErrorStats floor = truth_rmse_mm(stated), plain_floor = truth_rmse_mm(plain);
  EXPECT_NEAR(floor.rmse_mm, plain_floor.rmse_mm, 0.1 * plain_floor.rmse_mm);
  EXPECT_NEAR(floor.pairs, plain_floor.pairs, 0.02 * plain_floor.pairs);
  EXPECT_LT(mean_bundle_error_mm(stated), 1.25 * mean_bundle_error_mm(plain) + 0.1);
  RecordProperty("truth_rmse_plain_mm", std::to_string(plain_floor.rmse_mm));
  RecordProperty("truth_rmse_stated_mm", std::to_string(floor.rmse_mm));
  RecordProperty("bundle_plain_mm", std::to_string(mean_bundle_error_mm(plain)));
  RecordProperty("bundle_stated_mm", std::to_string(mean_bundle_error_mm(stated)));
}

// The same cell recorded as an Azure Kinect's k4arecorder writes it (.mkv, MJPG colour, the
// calibration as calibration.json) evaluates as its SDK recording at the same depth size: depth is
// stored losslessly, so only the colour's JPEG (quality 95) moves the corners. Filtered, the
// filters run on depth (a time-of-flight camera has no stereo baseline), with a warning.
TEST_F(EvaluateSimulated, AnAzureKinectRecordingEvaluatesAsTheSdksDoes) {
  EvaluateOptions options = Options(2, "off");
  options.methods = {"tcp", "cuboid", "truth"};
  std::map<sim::RecordingFormat, EvaluationResult> results;
  for (const sim::RecordingFormat format :
       {sim::RecordingFormat::kRealSense, sim::RecordingFormat::kK4a}) {
    TempDir dir(format == sim::RecordingFormat::kK4a ? "evaluate_k4a" : "evaluate_k4a_sdk");
    sim::SimulateOptions simulate = QuietCuboid(3, 1, format);
    simulate.scenario.depth_width = 640;  // NFOV_UNBINNED
    simulate.scenario.depth_height = 576;
    sim::SimulateDataset(simulate, dir.path());
    results[format] = EvaluateDataset(dir.path(), options);
    if (format == sim::RecordingFormat::kK4a) {
      EXPECT_TRUE(fs::exists(dir / "cuboid_0_1.mkv"));
      options.filters = "on";
      const EvaluationResult filtered = EvaluateDataset(dir.path(), options);
      EXPECT_TRUE(filtered.skipped.empty());
      ASSERT_EQ(filtered.warnings.size(), 1u);
      EXPECT_THAT(filtered.warnings[0],
                  HasSubstr("no stereo baseline (a time-of-flight camera has none): the depth "
                            "filters run on depth"));
      options.filters = "off";
    }
  }
  const EvaluationResult& sdk = results[sim::RecordingFormat::kRealSense];
  const EvaluationResult& k4a = results[sim::RecordingFormat::kK4a];
  EXPECT_TRUE(k4a.skipped.empty());
  EXPECT_THAT(k4a.warnings, ::testing::IsEmpty());
  ASSERT_EQ(k4a.stats.size(), sdk.stats.size());
  for (size_t i = 0; i < k4a.stats.size(); ++i) {
    const MethodReferenceStats& a = k4a.stats[i];
    const MethodReferenceStats& b = sdk.stats[i];
    const std::string what = a.method + " vs " + a.reference;
    EXPECT_GT(b.pooled.pairs, 1000u) << what;
    EXPECT_NEAR(a.pooled.pairs, b.pooled.pairs, 0.01 * b.pooled.pairs) << what;
    EXPECT_NEAR(a.pooled.rmse_mm, b.pooled.rmse_mm, 0.05) << what;
  }
  ASSERT_EQ(k4a.pose_errors.size(), sdk.pose_errors.size());
  for (size_t i = 0; i < k4a.pose_errors.size(); ++i) {
    EXPECT_NEAR(k4a.pose_errors[i].translation_mm, sdk.pose_errors[i].translation_mm, 0.3)
        << k4a.pose_errors[i].method << " camera " << k4a.pose_errors[i].camera;
  }
}

// The robot poses read from each recording's /tf (`robot_poses_from_tf`, no robot pose files) place
// the views where the robtargets do: within their rounding (0.1 um, 1e-9 in the quaternion).
// A frame the tf does not hold is each view's listed error.
TEST_F(EvaluateSimulated, RobotPosesFromTheRecordingsTfGiveTheSamePoses) {
  EvaluateOptions options = Options(2, "off");
  options.methods = {"tcp", "cuboid"};
  const EvaluationResult files = EvaluateDataset(dir_->path(), options);
  TempDir dir("evaluate_ros_tf");
  sim::SimulateDataset(QuietCuboid(3, 1, sim::RecordingFormat::kRos, true), dir.path());
  for (const fs::directory_entry& entry : fs::directory_iterator(dir.path())) {
    EXPECT_NE(entry.path().extension(), ".txt") << entry.path();
  }
  const EvaluationResult tf = EvaluateDataset(dir.path(), options);
  EXPECT_TRUE(tf.skipped.empty());
  ASSERT_EQ(tf.poses.size(), files.poses.size());
  ASSERT_EQ(tf.poses.size(), 3u * 6u * 2u);
  for (size_t i = 0; i < tf.poses.size(); ++i) {
    EXPECT_THAT(tf.poses[i].base_from_cam, Rigid3dNear(files.poses[i].base_from_cam, 1e-8, 1e-6))
        << tf.poses[i].method << " set " << tf.poses[i].take << " camera " << tf.poses[i].camera;
  }

  std::string yaml = FileText(dir.path() / "rgbdcal.yaml");
  const std::string frames = "robot_poses_from_tf: {base_frame: base_link, tcp_frame: tool0}";
  ASSERT_NE(yaml.find(frames), std::string::npos);
  yaml.replace(yaml.find(frames), frames.size(),
               "robot_poses_from_tf: {base_frame: base_link, tcp_frame: flange}");
  fs::remove(dir.path() / "rgbdcal.yaml");
  std::ofstream(dir.path() / "rgbdcal.yaml") << yaml;
  const EvaluationResult wrong = EvaluateDataset(dir.path(), options);
  EXPECT_TRUE(wrong.takes.empty());
  ASSERT_FALSE(wrong.skipped.empty());
  EXPECT_THAT(wrong.skipped.front().second, HasSubstr("no frame 'flange' in the recording's tf"));
}

// What a recording's reader warns of reaches the results, each text once with the views it
// concerns: here colour recorded as JPEG, in every view of a set.
// Mean pose error (mm) and RMS error at the board's corners (mm) per method, and the RMS expected
// at the corners without the truth.
struct MethodErrors {
  double translation_mm = 0, board_rms_mm = 0, expected_board_rms_mm = 0;
  int views = 0;
};
std::map<std::string, MethodErrors> ErrorsByMethod(const EvaluationResult& result) {
  std::map<std::string, MethodErrors> errors;
  for (const PoseError& error : result.pose_errors) {
    MethodErrors& e = errors[error.method];
    e.translation_mm += error.translation_mm;
    e.board_rms_mm += error.board_rms_mm * error.board_rms_mm;
    ++e.views;
  }
  for (auto& [method, e] : errors) {
    e.translation_mm /= e.views;
    e.board_rms_mm = std::sqrt(e.board_rms_mm / e.views);
  }
  for (const json& accuracy : result.accuracy) {
    errors[accuracy["method"]].expected_board_rms_mm = accuracy["predicted_board_rms_mm"];
  }
  return errors;
}

// A cell of fixed cameras without a robot (simulate --fixed-cameras; rgbdcal.yaml world_camera:
// 0): no robot pose files, the methods that need a robot do not apply, and every pose is in camera
// 0's colour frame, the truth's too.
TEST(EvaluateFixedCameras, PosesAreInTheWorldCamerasFrame) {
  TempDir dir("evaluate_fixed");
  sim::SimulateOptions simulate = QuietCuboid(5, 1);
  simulate.scenario.fixed_cameras = true;
  sim::SimulateDataset(simulate, dir.path());
  for (const fs::directory_entry& entry : fs::directory_iterator(dir.path())) {
    EXPECT_NE(entry.path().extension(), ".txt") << entry.path();
  }
  EvaluateOptions options;
  options.filters = "on";
  options.progress.enabled = false;
  const EvaluationResult result = EvaluateDataset(dir.path(), options);
  EXPECT_EQ(result.config["methods"],
            (std::vector<std::string>{"cuboid", "bundle", "bundle-depth", "bundle-sets",
                                      "bundle-sets-depth", "bundle-sets-intrinsics", "truth"}));
  EXPECT_EQ(result.config["world_camera"], 0);
  EXPECT_EQ(result.takes, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_TRUE(result.pose_failures.empty()) << result.pose_failures;
  // Camera 0 is the world's origin, exactly, whatever the method.
  for (const SetPose& pose : result.poses) {
    if (pose.camera != 0) continue;
    EXPECT_EQ(pose.base_from_cam.translation, Eigen::Vector3d::Zero()) << pose.method;
    EXPECT_EQ(pose.base_from_cam.RotationAngleRad(), 0) << pose.method;
  }
  // The others against the truth moved into camera 0's frame: as far off as the robot cell's rig
  // chain (its anchor by the robot, 1.3-1.7 mm), not metres (the simulator's base frame).
  std::map<std::string, double> sum_mm, sum_deg;
  std::map<std::string, int> count;
  for (const PoseError& error : result.pose_errors) {
    // Camera 0 is the origin by definition: its zero error is not one.
    EXPECT_NE(error.camera, 0) << error.method;
    sum_mm[error.method] += error.translation_mm;
    sum_deg[error.method] += error.rotation_deg;
    ++count[error.method];
  }
  for (const char* method :
       {"cuboid", "bundle", "bundle-depth", "bundle-sets", "bundle-sets-depth"}) {
    ASSERT_EQ(count[method], 25) << method;  // 5 sets, 5 cameras
    EXPECT_LT(sum_mm[method] / count[method], 3.0) << method;
    EXPECT_LT(sum_deg[method] / count[method], 0.4) << method;
    std::printf("fixed cameras, %-17s mean pose error %.3f mm, %.4f deg\n", method,
                sum_mm[method] / count[method], sum_deg[method] / count[method]);
  }
  EXPECT_EQ(sum_mm["truth"], 0);
  for (const json& prediction : result.predictions)
    EXPECT_NE(prediction["camera"], 0) << prediction;
  // One bundle over the sets, with the rig moved between them, sees the faces as built: its
  // cameras are several times nearer the truth than one set's rig chain, and the same in every
  // set.
  EXPECT_LT(sum_mm["bundle-sets"], 0.5 * sum_mm["cuboid"]);
  EXPECT_LT(sum_deg["bundle-sets"], 0.3 * sum_deg["cuboid"]);
  std::map<int, Rigid3d> joint;
  for (const SetPose& pose : result.poses) {
    if (pose.method != "bundle-sets") continue;
    const auto [first, inserted] = joint.emplace(pose.camera, pose.base_from_cam);
    if (!inserted) {
      EXPECT_THAT(pose.base_from_cam, Rigid3dNear(first->second, 0, 0));
    }
  }
  EXPECT_EQ(joint.size(), 6u);
  ASSERT_EQ(result.rig_as_built_json["method"], "bundle-sets");
  for (const json& board : result.rig_as_built_json["boards"]) {
    if (board["board"] == "front") continue;  // it defines the rig frame
    EXPECT_LT(board["error_deg"].get<double>(), 0.5 * board["nominal_error_deg"].get<double>())
        << board;
  }
  // The truth reference in camera 0's frame too: the rig chain's corners are as near it as the
  // depth noise lets the truth poses' be.
  auto pooled = [&](const std::string& method) {
    for (const MethodReferenceStats& stats : result.stats) {
      if (stats.method == method && stats.reference == "truth" && stats.filters == "on") {
        return stats.pooled;
      }
    }
    return ErrorStats();
  };
  EXPECT_GT(pooled("truth").pairs, 3000u);
  EXPECT_LT(pooled("cuboid").rmse_mm, 1.2 * pooled("truth").rmse_mm);
  // Each fixed camera is its own unit with its own depth-scale bias, and the -depth bundles
  // estimate each one's in every set.
  const json biases =
      json::parse(FileText(dir.path() / "truth.json"))["depth_scale_bias_per_camera"];
  ASSERT_EQ(biases.size(), 6u);
  std::set<std::pair<std::string, int>> scaled;
  for (const json& estimate : result.estimates) {
    if (!estimate.contains("depth_scale")) continue;
    const int camera = estimate["camera"];
    scaled.insert({estimate["method"], camera});
    const double true_scale = 1 / (1 + biases[std::to_string(camera)].get<double>());
    // The scale reads 0.03-0.06 % high, as in the robot's cell (bundle-depth's note there); the
    // cameras' own are 0.2 % apart and more.
    EXPECT_NEAR(estimate["depth_scale"].get<double>(), true_scale, 8e-4) << estimate;
  }
  EXPECT_EQ(scaled.size(), 12u);  // bundle-depth and bundle-sets-depth, six cameras each
  EXPECT_THAT(FormatTables({result}),
              HasSubstr("depth scale estimated by bundle-sets-depth      camera 0 "));
  EXPECT_THAT(FormatTables({result}), HasSubstr(" camera 5 "));
  EXPECT_LT(pooled("bundle-depth").rmse_mm, pooled("cuboid").rmse_mm);
  // Exact colour intrinsics: bundle-sets-intrinsics estimates each camera's, and finds no reason
  // to say the recorded ones are off.
  EXPECT_EQ(result.color_intrinsics.size(), 6u);
  for (const std::string& warning : result.warnings) {
    EXPECT_THAT(warning, Not(HasSubstr("colour intrinsics are not"))) << warning;
  }
  // So every method's expectation takes part in the ranking.
  ASSERT_EQ(result.accuracy.size(), 6u) << result.accuracy;
  for (const json& entry : result.accuracy) {
    EXPECT_TRUE(entry["ranked"].get<bool>()) << entry;
    EXPECT_FALSE(entry.contains("recorded_intrinsics_off_cameras")) << entry;
  }

  // The ICP baselines start from the rig chain, and keep the world camera at the origin.
  options.methods = {"cuboid", "icp-p2plane", "icp-multiway", "truth"};
  const EvaluationResult icp = EvaluateDataset(dir.path(), options);
  std::map<std::string, MethodErrors> icp_errors = ErrorsByMethod(icp);
  for (const char* method : {"icp-p2plane", "icp-multiway"}) {
    std::printf(
        "fixed cameras, %-12s mean pose error %.3f mm, at the corners %.3f mm (cuboid "
        "%.3f, %.3f)\n",
        method, icp_errors[method].translation_mm, icp_errors[method].board_rms_mm,
        icp_errors["cuboid"].translation_mm, icp_errors["cuboid"].board_rms_mm);
    EXPECT_EQ(icp_errors[method].views, 25) << method;
  }
  // As in the robot's cell (the README's ICP section): point-to-plane ICP on these mostly planar
  // views slides them off a good start by millimetres, and the pose graph by more.
  EXPECT_LT(icp_errors["icp-p2plane"].translation_mm, 15.0);
  EXPECT_GT(icp_errors["icp-p2plane"].board_rms_mm, icp_errors["cuboid"].board_rms_mm);
  for (const SetPose& pose : icp.poses) {
    if (pose.camera != 0) continue;
    EXPECT_EQ(pose.base_from_cam.translation, Eigen::Vector3d::Zero()) << pose.method;
    EXPECT_EQ(pose.base_from_cam.RotationAngleRad(), 0) << pose.method;
  }
  EXPECT_TRUE(icp.pose_failures.empty()) << icp.pose_failures;

  // tcp needs a robot.
  options.methods = {"tcp"};
  try {
    EvaluateDataset(dir.path(), options);
    ADD_FAILURE() << "tcp evaluated without a robot";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("method 'tcp' needs a robot, and world_camera says"));
  }
  // A world camera no set recorded.
  const std::string yaml = FileText(dir.path() / "rgbdcal.yaml");
  std::ofstream(dir.path() / "rgbdcal.yaml")
      << std::regex_replace(yaml, std::regex("world_camera: 0"), "world_camera: 7");
  options.methods = {};
  try {
    EvaluateDataset(dir.path(), options);
    ADD_FAILURE() << "a world camera without recordings";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("world_camera 7 has no recording in any set"));
  }
}

// Fixed cameras whose colour factory calibrations are each off: bundle-sets-intrinsics finds each
// camera's fx, fy, cx, cy from its corners over the moved rig, nearer the truth than the recorded
// ones; its cameras are nearer the truth than bundle-sets', and its expected error says what it
// has, where bundle-sets' does not. The estimates, named in rgbdcal.yaml, then place the rig chain
// better too.
TEST(EvaluateFixedCameras, EachCamerasColourIntrinsicsFromTheMovedRig) {
  TempDir dir("evaluate_fixed_intrinsics");
  sim::SimulateOptions simulate = QuietCuboid(6, 1);
  simulate.scenario.fixed_cameras = true;
  simulate.scenario.rig_move_deg = 20;
  simulate.scenario.rig_move_m = 0.06;
  simulate.scenario.calibration_focal_sigma = 0.003;
  simulate.scenario.calibration_center_sigma_px = 1.5;
  simulate.scenario.calibration_streams = "color";
  sim::SimulateDataset(simulate, dir.path());
  const json truth = json::parse(FileText(dir.path() / "truth.json"));
  const json& exact = truth["intrinsics"]["color"];
  EvaluateOptions options;
  options.filters = "on";
  options.references = {"truth"};
  options.progress.enabled = false;
  options.methods = {"cuboid", "bundle-sets", "bundle-sets-intrinsics", "truth"};
  const EvaluationResult result = EvaluateDataset(dir.path(), options);
  ASSERT_EQ(result.color_intrinsics.size(), 6u) << result.color_intrinsics;
  // Each camera its own error (the simulator's truth.json); the estimates nearer the truth.
  double recorded_off_px = 0, estimated_off_px = 0;
  int warned = 0;
  for (const json& estimate : result.color_intrinsics) {
    const int camera = estimate["camera"];
    EXPECT_EQ(estimate["method"], "bundle-sets-intrinsics");
    EXPECT_EQ(estimate["recorded"],
              truth["recorded_color_intrinsics_per_camera"][std::to_string(camera)]);
    for (const char* key : {"fx", "fy", "cx", "cy"}) {
      const double recorded_px = estimate["recorded"][key].get<double>() - exact[key].get<double>();
      const double estimated_px =
          estimate["estimated"][key].get<double>() - exact[key].get<double>();
      EXPECT_NEAR(estimate["truth_error_px"][key].get<double>(), estimated_px, 1e-9);
      recorded_off_px += recorded_px * recorded_px;
      estimated_off_px += estimated_px * estimated_px;
      // Within 4 of its standard deviations, or a pixel (the estimate's own bias, measured on
      // 20-set cells: up to 0.6 px at 4 deviations).
      EXPECT_LT(std::abs(estimated_px), std::max(1.0, 4 * estimate["std_px"][key].get<double>()))
          << camera << " " << key;
    }
    EXPECT_EQ(estimate["estimated"]["coeffs"], estimate["recorded"]["coeffs"]);
    for (const std::string& warning : result.warnings) {
      if (warning.rfind("camera " + std::to_string(camera) + "'s colour intrinsics are not", 0) ==
          0) {
        ++warned;
        EXPECT_THAT(warning, HasSubstr(estimate["file"].get<std::string>()));
        EXPECT_LT(estimate["p_value"].get<double>(), 1e-6);
      }
    }
  }
  EXPECT_LT(std::sqrt(estimated_off_px), 0.3 * std::sqrt(recorded_off_px));
  std::printf("off intrinsics: %d of 6 cameras warned of\n", warned);
  EXPECT_GE(warned, 5) << ::testing::PrintToString(result.warnings);
  EXPECT_THAT(FormatTables({result}),
              HasSubstr("colour intrinsics estimated by bundle-sets-intrinsics"));

  std::map<std::string, MethodErrors> errors = ErrorsByMethod(result);
  for (const auto& [method, e] : errors) {
    std::printf(
        "off intrinsics, %-22s mean pose error %.3f mm, at the corners %.3f mm (expected "
        "%.3f)\n",
        method.c_str(), e.translation_mm, e.board_rms_mm, e.expected_board_rms_mm);
  }
  EXPECT_LT(errors["bundle-sets-intrinsics"].translation_mm,
            0.5 * errors["bundle-sets"].translation_mm);
  EXPECT_LT(errors["bundle-sets-intrinsics"].board_rms_mm,
            0.5 * errors["bundle-sets"].board_rms_mm);
  // Honest within a factor of two, where holding the recorded intrinsics expects a tenth of what
  // it has.
  EXPECT_GT(errors["bundle-sets-intrinsics"].expected_board_rms_mm,
            0.5 * errors["bundle-sets-intrinsics"].board_rms_mm);
  EXPECT_LT(errors["bundle-sets-intrinsics"].expected_board_rms_mm,
            2 * errors["bundle-sets-intrinsics"].board_rms_mm);
  EXPECT_LT(errors["bundle-sets"].expected_board_rms_mm, 0.1 * errors["bundle-sets"].board_rms_mm);
  // So which to trust is not ranked among the methods that hold the refuted intrinsics: the one
  // that estimated them comes first, alone ranked, and it is the one nearest the truth.
  std::vector<int> warned_cameras;
  for (const json& estimate : result.color_intrinsics) {
    if (estimate["recorded_off"].get<bool>()) warned_cameras.push_back(estimate["camera"]);
  }
  ASSERT_EQ(result.accuracy.size(), 3u) << result.accuracy;
  EXPECT_EQ(result.accuracy[0]["method"], "bundle-sets-intrinsics");
  EXPECT_TRUE(result.accuracy[0]["ranked"].get<bool>());
  for (size_t i = 1; i < result.accuracy.size(); ++i) {
    const json& entry = result.accuracy[i];
    EXPECT_FALSE(entry["ranked"].get<bool>()) << entry;
    EXPECT_EQ(entry["recorded_intrinsics_off_cameras"], warned_cameras) << entry;
    EXPECT_LT(result.accuracy[0]["actual_board_rms_mm"].get<double>(),
              entry["actual_board_rms_mm"].get<double>())
        << entry;
  }
  // The corners show it: bundle-sets' do not fit its model (the views' own fits through the
  // recorded intrinsics), bundle-sets-intrinsics' fit theirs (through its estimates).
  std::map<std::string, json> fits;
  for (const json& fit : result.model_fits) fits[fit["method"]] = fit;
  ASSERT_TRUE(fits.count("bundle-sets") && fits.count("bundle-sets-intrinsics"));
  EXPECT_TRUE(fits["bundle-sets"]["refuted"].get<bool>()) << fits["bundle-sets"];
  EXPECT_TRUE(fits["bundle-sets"]["misfit"].get<bool>());
  EXPECT_FALSE(fits["bundle-sets-intrinsics"]["refuted"].get<bool>())
      << fits["bundle-sets-intrinsics"];
  EXPECT_LT(fits["bundle-sets-intrinsics"]["reprojection_rms_px"].get<double>(),
            1.05 * fits["bundle-sets-intrinsics"]["views_rms_px"].get<double>());
  // Unranked, bundle-sets' expectation would have come first.
  EXPECT_LT(errors["bundle-sets"].expected_board_rms_mm,
            errors["bundle-sets-intrinsics"].expected_board_rms_mm);

  // Named per camera, the estimates lift and place every method's corners.
  std::ofstream yaml(dir.path() / "rgbdcal.yaml", std::ios::app);
  yaml << "color_intrinsics_per_camera:\n";
  for (const json& estimate : result.color_intrinsics) {
    const std::string file = "camera" + std::to_string(estimate["camera"].get<int>()) + ".json";
    std::ofstream(dir.path() / file) << estimate["estimated"].dump();
    yaml << "  " << estimate["camera"] << ": " << file << "\n";
  }
  yaml.close();
  options.methods = {"cuboid", "truth"};
  const EvaluationResult named = EvaluateDataset(dir.path(), options);
  std::map<std::string, MethodErrors> named_errors = ErrorsByMethod(named);
  std::printf("named intrinsics, cuboid mean pose error %.3f mm, at the corners %.3f mm\n",
              named_errors["cuboid"].translation_mm, named_errors["cuboid"].board_rms_mm);
  EXPECT_LT(named_errors["cuboid"].translation_mm, 0.5 * errors["cuboid"].translation_mm);
  EXPECT_LT(named_errors["cuboid"].board_rms_mm, 0.7 * errors["cuboid"].board_rms_mm);
  // No estimate to refute the named ones: cuboid is ranked again.
  ASSERT_EQ(named.accuracy.size(), 1u) << named.accuracy;
  EXPECT_TRUE(named.accuracy[0]["ranked"].get<bool>());
}

TEST(RecordingWarnings, EachTextIsSaidOnceWithItsViews) {
  EXPECT_EQ(
      internal::GroupRecordingWarnings({{"a.bag", {"cut", "jpeg"}},
                                        {"b.bag", {"jpeg"}},
                                        {"c.bag", {}},
                                        {"d.bag", {"jpeg", "jpeg"}},
                                        {"e.bag", {"jpeg"}},
                                        {"f.bag", {"jpeg"}}}),
      (std::vector<std::string>{"a.bag: cut", "jpeg (5 views: a.bag, b.bag, d.bag and 2 more)"}));
  EXPECT_THAT(internal::GroupRecordingWarnings(
                  std::vector<std::pair<std::string, std::vector<std::string>>>{}),
              ::testing::IsEmpty());

  TempDir dir("evaluate_jpeg");
  sim::SimulateOptions simulate = QuietCuboid(1, 1, sim::RecordingFormat::kRos);
  simulate.color_transport = "jpeg";
  sim::SimulateDataset(simulate, dir.path());
  EvaluateOptions options;
  options.methods = {"tcp"};
  options.filters = "off";
  options.progress.enabled = false;
  const EvaluationResult result = EvaluateDataset(dir.path(), options);
  ASSERT_EQ(result.warnings.size(), 1u) << ::testing::PrintToString(result.warnings);
  EXPECT_THAT(result.warnings[0],
              HasSubstr("/camera/color/image_raw/compressed: the colour was recorded as jpeg "
                        "(lossy) of rgb8"));
  EXPECT_THAT(result.warnings[0],
              HasSubstr("(6 views: cuboid_0_1.bag, cuboid_1_1.bag, cuboid_2_1.bag and 3 more)"));
}

// An arm that moves while a view is recorded (its /tf says so) is named: the temporal filter mixes
// the depth of those poses. One view is rewritten with its TCP moving 1 mm per frame.
TEST(EvaluateRobotTf, AnArmMovingDuringAViewIsNamed) {
  TempDir dir("evaluate_ros_moving");
  sim::SimulateDataset(QuietCuboid(1, 3, sim::RecordingFormat::kRos, true), dir.path());
  const fs::path moved = dir.path() / "cuboid_2_1.bag";
  const fs::path copy = dir.path() / "original.bag.keep";
  fs::rename(moved, copy);
  {
    const RealSenseBagReader reader(copy);
    RosCameraBagWriter writer(moved, reader.Geometry());
    const Rigid3d base_from_tool0 = reader.RecordedTransform(
        "base_link", "tool0", reader.ReadFrameSet(0).frame.color.stamp.timestamp_ms);
    for (size_t k = 0; k < reader.FrameSetCount(); ++k) {
      const RgbdFrame frame = reader.ReadFrameSet(k).frame;
      const Rigid3d moving(base_from_tool0.rotation,
                           base_from_tool0.translation + Eigen::Vector3d(1e-3 * k, 0, 0));
      const uint64_t t = 1000 + k * 33333333;
      writer.WriteTransform("base_link", "tool0", moving, frame.depth.stamp.timestamp_ms - 1, t);
      writer.WriteDepth(frame.depth, t + 1);
      writer.WriteColor(frame.color, t + 2);
      writer.WriteTransform("base_link", "tool0", moving, frame.color.stamp.timestamp_ms + 1,
                            t + 3);
    }
    writer.Close();
  }
  fs::remove(copy);
  EvaluateOptions options;
  options.filters = "on";
  options.methods = {"tcp"};
  options.progress.enabled = false;
  const EvaluationResult result = EvaluateDataset(dir.path(), options);
  ASSERT_TRUE(result.skipped.empty());
  std::vector<std::string> moving;
  for (const std::string& warning : result.warnings) {
    if (warning.find("the robot moved") != std::string::npos) moving.push_back(warning);
  }
  ASSERT_EQ(moving.size(), 1u) << ::testing::PrintToString(result.warnings);
  EXPECT_THAT(moving[0], HasSubstr("cuboid_2_1.bag: the robot moved 2.00 mm, 0.000 deg"));
  for (const json& view : result.views) {
    const double expected_mm = view["file"] == "cuboid_2_1.bag" ? 2.0 : 0.0;
    EXPECT_NEAR(view["robot_moved_mm"].get<double>(), expected_mm, 1e-9) << view["file"];
  }
}

// The bundle weighs each robot pose by the arm's stated accuracy. On an arm five times less
// accurate than the default assumes (1 mm, 0.1 deg per axis, a cobot's class), the budget the
// dataset states (the simulator writes what it drew from) keeps the bundle's standard deviations
// honest and its cameras on their boards; the default budget trusts the robot too much. Measured
// on seeds 1-3 (corner RMS, stated against default): 1.29/2.39, 1.54/2.38, 1.32/2.12 mm; the
// errors over the reported sigmas (RMS) 0.9-1.6 against 3.2-6.8.
TEST(EvaluateErrorBudget, TheStatedRobotAccuracyKeepsTheBundleHonest) {
  TempDir stated("evaluate_budget");
  sim::SimulateOptions simulate = QuietCuboid(2, 1);
  simulate.scenario.robot.accuracy_sigma_m = 0.001;
  simulate.scenario.robot.accuracy_sigma_deg = 0.1;
  sim::SimulateDataset(simulate, stated.path());
  // The same recordings, with rgbdcal.yaml's uncertainty line left out.
  TempDir unstated("evaluate_budget_default");
  std::string yaml;
  for (const fs::directory_entry& entry : fs::directory_iterator(stated.path())) {
    if (entry.path().filename() != "rgbdcal.yaml") {
      fs::create_hard_link(entry.path(), unstated.path() / entry.path().filename());
      continue;
    }
    std::ifstream in(entry.path());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("uncertainty:", 0) == 0) {
        EXPECT_THAT(line, HasSubstr("robot_accuracy_mm: 1, robot_accuracy_deg: 0.1"));
        continue;
      }
      yaml += line + "\n";
    }
  }
  std::ofstream(unstated.path() / "rgbdcal.yaml") << yaml;

  EvaluateOptions options;
  options.methods = {"tcp", "bundle"};
  options.filters = "off";
  options.progress.enabled = false;
  struct Outcome {
    double corner_rms_mm = 0, z_rms = 0;
  };
  const auto evaluate = [&](const fs::path& dir, double expected_robot_mm) {
    const EvaluationResult result = EvaluateDataset(dir, options);
    EXPECT_DOUBLE_EQ(result.config["bundle_priors"]["robot_accuracy_mm"].get<double>(),
                     expected_robot_mm);
    std::map<std::pair<int, int>, double> error_mm;
    double corner_sq = 0;
    int corners = 0;
    for (const PoseError& error : result.pose_errors) {
      if (error.method != "bundle") continue;
      error_mm[{error.take, error.camera}] = error.translation_mm;
      corner_sq += error.board_rms_mm * error.board_rms_mm;
      ++corners;
    }
    // The translation error against its reported standard deviation (norm over norm).
    double z_sq = 0;
    int z_count = 0;
    for (const json& estimate : result.estimates) {
      if (estimate["method"] != "bundle") continue;
      const auto std_mm = estimate["translation_std_mm"].get<std::vector<double>>();
      const double sigma_mm = std::hypot(std_mm[0], std_mm[1], std_mm[2]);
      const double error = error_mm.at({estimate["set"].get<int>(), estimate["camera"].get<int>()});
      z_sq += std::pow(error / sigma_mm, 2);
      ++z_count;
    }
    EXPECT_EQ(corners, 12);
    EXPECT_EQ(z_count, 12);
    return Outcome{std::sqrt(corner_sq / std::max(corners, 1)),
                   std::sqrt(z_sq / std::max(z_count, 1))};
  };
  const Outcome with = evaluate(stated.path(), 1.0);
  const Outcome without = evaluate(unstated.path(), 0.15);
  std::printf(
      "corner RMS %.2f mm (stated budget) against %.2f (default); error / sigma %.2f "
      "against %.2f\n",
      with.corner_rms_mm, without.corner_rms_mm, with.z_rms, without.z_rms);
  EXPECT_LT(with.corner_rms_mm, 0.8 * without.corner_rms_mm);
  EXPECT_LT(with.z_rms, 2.0);
  EXPECT_GT(without.z_rms, 2.5);
}

// `sets` sets of seed 3's paper-cuboid, whose recorded colour intrinsics carry the simulator's
// factory-calibration error of these sigmas (zero: exact).
void SimulateColourCalibrationError(const fs::path& dir, int sets, double focal_sigma,
                                    double center_sigma_px) {
  sim::SimulateOptions options;
  options.scenario.sets = sets;
  options.scenario.seed = 3;
  options.scenario.calibration_focal_sigma = focal_sigma;
  options.scenario.calibration_center_sigma_px = center_sigma_px;
  options.scenario.calibration_streams = "color";
  options.frames = 1;
  options.progress.enabled = false;
  sim::SimulateDataset(options, dir);
}

// A unit whose recorded colour intrinsics are off (the simulator's factory-calibration error, 0.5 %
// focal and 2 px principal point sigmas, colour only): every lifted corner looks along the wrong
// ray and PnP places the boards wrong. With the camera's intrinsics stated in rgbdcal.yaml (here
// the true ones; `handeye --refine --intrinsics` estimates them, pipeline/hand_eye_dataset_test)
// the truth poses' RMSE against the truth falls back to the depth noise's, and the rig chain,
// which rests on PnP, is placed as well as on a unit without the error.
TEST(EvaluateColourIntrinsics, StatedIntrinsicsReplaceAnOffFactoryCalibration) {
  const auto simulate = [](const fs::path& dir, double focal_sigma, double center_sigma_px) {
    SimulateColourCalibrationError(dir, 2, focal_sigma, center_sigma_px);
  };
  TempDir off("evaluate_intrinsics_off"), exact("evaluate_intrinsics_exact");
  simulate(off.path(), 0.005, 2);
  simulate(exact.path(), 0, 0);
  // The off unit's folder again, with its true colour intrinsics stated (JSON is YAML).
  TempDir stated("evaluate_intrinsics_stated");
  for (const fs::directory_entry& entry : fs::directory_iterator(off.path())) {
    fs::create_hard_link(entry.path(), stated.path() / entry.path().filename());
  }
  std::ifstream truth_in(off.path() / "truth.json");
  const json truth = json::parse(truth_in);
  fs::remove(stated.path() / "rgbdcal.yaml");
  fs::copy_file(off.path() / "rgbdcal.yaml", stated.path() / "rgbdcal.yaml");
  std::ofstream(stated.path() / "rgbdcal.yaml", std::ios::app)
      << "color_intrinsics: " << truth["intrinsics"]["color"].dump() << "\n";

  EvaluateOptions options;
  options.methods = {"truth", "cuboid"};
  options.references = {"truth"};
  options.filters = "off";
  options.progress.enabled = false;
  struct Outcome {
    double truth_rmse_mm = 0, cuboid_corners_mm = 0;
  };
  const auto evaluate = [&](const fs::path& dir) {
    const EvaluationResult result = EvaluateDataset(dir, options);
    Outcome outcome;
    for (const MethodReferenceStats& stats : result.stats) {
      if (stats.method == "truth") outcome.truth_rmse_mm = stats.pooled.rmse_mm;
    }
    double sq = 0;
    int n = 0;
    for (const PoseError& error : result.pose_errors) {
      if (error.method != "cuboid") continue;
      sq += error.board_rms_mm * error.board_rms_mm;
      ++n;
    }
    EXPECT_EQ(n, 12);
    outcome.cuboid_corners_mm = std::sqrt(sq / std::max(n, 1));
    return outcome;
  };
  const Outcome with_off = evaluate(off.path());
  const Outcome with_stated = evaluate(stated.path());
  const Outcome with_exact = evaluate(exact.path());
  std::printf(
      "truth poses' RMSE vs truth: recorded intrinsics %.2f mm, stated %.2f, exact unit %.2f; "
      "cuboid at the corners %.2f, %.2f, %.2f mm\n",
      with_off.truth_rmse_mm, with_stated.truth_rmse_mm, with_exact.truth_rmse_mm,
      with_off.cuboid_corners_mm, with_stated.cuboid_corners_mm, with_exact.cuboid_corners_mm);
  EXPECT_GT(with_off.truth_rmse_mm, 1.5 * with_exact.truth_rmse_mm);
  EXPECT_LT(with_stated.truth_rmse_mm, 1.05 * with_exact.truth_rmse_mm);
  EXPECT_GT(with_off.cuboid_corners_mm, 2 * with_exact.cuboid_corners_mm);
  EXPECT_LT(with_stated.cuboid_corners_mm, 1.2 * with_exact.cuboid_corners_mm);

  // Intrinsics for another image size: each view is skipped with the reason.
  json other = truth["intrinsics"]["color"];
  other["width"] = 848;
  fs::remove(stated.path() / "rgbdcal.yaml");
  fs::copy_file(off.path() / "rgbdcal.yaml", stated.path() / "rgbdcal.yaml");
  std::ofstream(stated.path() / "rgbdcal.yaml", std::ios::app)
      << "color_intrinsics: " << other.dump() << "\n";
  const EvaluationResult result = EvaluateDataset(stated.path(), options);
  ASSERT_FALSE(result.skipped.empty());
  EXPECT_THAT(result.skipped.front().first, HasSubstr("cuboid_0_1.bag"));
  EXPECT_THAT(result.skipped.front().second,
              HasSubstr("colour stream is 1280x720, but the color_intrinsics of"));
  EXPECT_THAT(result.skipped.front().second, HasSubstr("are for 848x720"));
}

// A hand-eye result that estimated the colour intrinsics too (`handeye --refine --intrinsics`)
// fits them, not the recordings'. When rgbdcal.yaml takes its tcp_from_cam but not its intrinsics,
// and the recordings' differ materially, evaluate says so and how to use them; once rgbdcal.yaml
// names them too, or when they agree with the recordings', it does not.
// Whether each bundle's model fits (calib/model_fit.h), on seed 3's 2-set cuboid: a unit whose
// colour intrinsics are off, and a hand-eye off by more than rgbdcal.yaml says. Each is refuted,
// warned of and not ranked, and the expectations that rest on what it refutes are not either;
// stated as they are, nothing is refuted and the bundle is ranked first, as its pose is the best.
struct FitOutcome {
  int fits = 0, refuted = 0;
  std::set<std::string> pulled;
  double hand_eye_moved_mm = 0;
  std::map<std::string, json> accuracy;  // method -> its entry
  std::vector<std::string> warnings;
};
FitOutcome EvaluateFit(const fs::path& dir) {
  EvaluateOptions options;
  options.methods = {"tcp", "cuboid", "bundle", "truth"};
  options.references = {"truth"};
  options.filters = "on";
  options.progress.enabled = false;
  const EvaluationResult result = EvaluateDataset(dir, options);
  FitOutcome outcome;
  for (const json& fit : result.model_fits) {
    EXPECT_EQ(fit["method"], "bundle");
    EXPECT_TRUE(fit["tested"].get<bool>()) << fit;
    // 6 views' own poses, 54 prior components (robot, hand-eye, rig), 60 free parameters.
    EXPECT_EQ(fit["dof"], 30) << fit;
    ++outcome.fits;
    if (!fit["refuted"].get<bool>()) continue;
    ++outcome.refuted;
    for (const json& kind : fit["pulled"]) outcome.pulled.insert(kind);
    if (fit.contains("hand_eye_moved_mm")) {
      outcome.hand_eye_moved_mm =
          std::max(outcome.hand_eye_moved_mm, fit["hand_eye_moved_mm"].get<double>());
    }
  }
  for (const json& entry : result.accuracy) outcome.accuracy[entry["method"]] = entry;
  outcome.warnings = result.warnings;
  return outcome;
}

bool Warned(const FitOutcome& outcome, const std::string& text) {
  return std::any_of(outcome.warnings.begin(), outcome.warnings.end(),
                     [&](const std::string& w) { return w.find(text) != std::string::npos; });
}

TEST(EvaluateModelFit, OffIntrinsicsAndAnUnderstatedHandEyeAreRefuted) {
  TempDir off("fit_off_intrinsics");
  SimulateColourCalibrationError(off.path(), 2, 0.005, 2);

  // Off intrinsics: the corners cannot all fit (2.9x the views' own RMS on 3 sets).
  const FitOutcome intrinsics = EvaluateFit(off.path());
  EXPECT_EQ(intrinsics.refuted, 2);
  EXPECT_TRUE(Warned(intrinsics, "bundle: its model does not fit the data in 2 of 2 sets"));
  EXPECT_TRUE(Warned(intrinsics, "its corners reproject "));
  EXPECT_TRUE(Warned(intrinsics, "rgbdcal handeye --refine --intrinsics measures"));
  const json& bundle = intrinsics.accuracy.at("bundle");
  EXPECT_FALSE(bundle["ranked"].get<bool>());
  EXPECT_THAT(bundle["why_not_ranked"].get<std::string>(),
              HasSubstr("their model does not fit the data"));
  // Rightly: it expected a fifth of what it has.
  EXPECT_GT(bundle["actual_board_rms_mm"].get<double>(),
            3 * bundle["predicted_board_rms_mm"].get<double>());

  // A hand-eye off by 3 mm and 0.3 deg per axis, stated at 0.4 mm and 0.03 deg.
  TempDir hand_eye("fit_hand_eye");
  sim::SimulateOptions simulate = QuietCuboid(2, 1);
  simulate.scenario.seed = 3;
  simulate.scenario.handeye_error_sigma_m = 0.003;
  simulate.scenario.handeye_error_sigma_deg = 0.3;
  sim::SimulateDataset(simulate, hand_eye.path());
  const fs::path yaml = hand_eye.path() / "rgbdcal.yaml";
  const std::string stated = FileText(yaml);
  ASSERT_THAT(stated, HasSubstr("handeye_mm: 3, handeye_deg: 0.3}"));
  // Stated as it is, the model is right: nothing is refuted, nothing warned of, every method
  // ranked, the bundle first.
  const FitOutcome honest = EvaluateFit(hand_eye.path());
  EXPECT_EQ(honest.fits, 2);
  EXPECT_EQ(honest.refuted, 0);
  EXPECT_FALSE(Warned(honest, "its model does not fit"));
  for (const auto& [method, entry] : honest.accuracy) {
    EXPECT_TRUE(entry["ranked"].get<bool>()) << entry;
  }
  EXPECT_LT(honest.accuracy.at("bundle")["predicted_board_rms_mm"].get<double>(),
            honest.accuracy.at("tcp")["predicted_board_rms_mm"].get<double>());
  std::ofstream(yaml) << std::regex_replace(stated, std::regex("handeye_mm: 3, handeye_deg: 0.3"),
                                            "handeye_mm: 0.4, handeye_deg: 0.03");
  const FitOutcome understated = EvaluateFit(hand_eye.path());
  std::printf("understated hand-eye: %d of %d fits refuted, the hand-eye moved %.2f mm\n",
              understated.refuted, understated.fits, understated.hand_eye_moved_mm);
  EXPECT_EQ(understated.refuted, 2);
  EXPECT_EQ(understated.pulled, std::set<std::string>{"hand_eye"});
  EXPECT_GT(understated.hand_eye_moved_mm, 2.0);
  EXPECT_TRUE(Warned(understated, "it pulled the hand-eye "));
  EXPECT_TRUE(Warned(understated, " beyond the hand-eye's stated accuracy (0.4 mm, 0.03 deg)"));
  // tcp and the rig chain rest on that accuracy too, and are far worse than they expect.
  for (const char* method : {"tcp", "cuboid"}) {
    const json& entry = understated.accuracy.at(method);
    EXPECT_FALSE(entry["ranked"].get<bool>()) << entry;
    EXPECT_EQ(entry["why_not_ranked"],
              "they rest on the hand-eye's stated accuracy, which the bundle's fit refutes");
    EXPECT_GT(entry["actual_board_rms_mm"].get<double>(),
              3 * entry["predicted_board_rms_mm"].get<double>());
  }
  EXPECT_FALSE(understated.accuracy.at("bundle")["ranked"].get<bool>());
}

TEST(EvaluateColourIntrinsics, AHandEyeResultsOwnIntrinsicsAreNotSilentlyDropped) {
  const auto simulate = [](const fs::path& dir, double focal_sigma, double center_sigma_px) {
    SimulateColourCalibrationError(dir, 1, focal_sigma, center_sigma_px);
  };
  // rgbdcal.yaml's tcp_from_cam moved into a hand-eye result holding the true colour intrinsics.
  const auto name_a_hand_eye_result = [](const fs::path& dir, const std::string& extra_line) {
    std::ifstream truth_in(dir / "truth.json");
    const json truth = json::parse(truth_in);
    std::ifstream in(dir / "rgbdcal.yaml");
    std::ostringstream yaml;
    std::string line, tcp_line;
    while (std::getline(in, line)) {
      if (line.rfind("tcp_from_cam:", 0) == 0) {
        tcp_line = line;
        yaml << "tcp_from_cam: handeye.yaml\n";
      } else {
        yaml << line << "\n";
      }
    }
    in.close();
    ASSERT_FALSE(tcp_line.empty());
    std::ofstream(dir / "handeye.yaml")
        << tcp_line << "\ncolor_intrinsics: " << truth["intrinsics"]["color"].dump() << "\n";
    std::ofstream(dir / "rgbdcal.yaml") << yaml.str() << extra_line;
  };
  TempDir off("evaluate_handeye_intrinsics_off"), exact("evaluate_handeye_intrinsics_exact");
  simulate(off.path(), 0.005, 2);
  simulate(exact.path(), 0, 0);
  name_a_hand_eye_result(off.path(), "");
  name_a_hand_eye_result(exact.path(), "");

  EvaluateOptions options;
  options.methods = {"tcp"};
  options.references = {"truth"};
  options.filters = "off";
  options.progress.enabled = false;
  const auto intrinsics_warnings = [&](const fs::path& dir) {
    std::vector<std::string> found;
    for (const std::string& warning : EvaluateDataset(dir, options).warnings) {
      if (warning.find("colour intrinsics") != std::string::npos) found.push_back(warning);
    }
    return found;
  };
  const std::vector<std::string> off_warnings = intrinsics_warnings(off.path());
  ASSERT_EQ(off_warnings.size(), 1u);
  EXPECT_THAT(off_warnings[0], HasSubstr("tcp_from_cam comes from handeye.yaml"));
  EXPECT_THAT(off_warnings[0], HasSubstr("fx by "));
  EXPECT_THAT(off_warnings[0], HasSubstr("add `color_intrinsics: handeye.yaml` to rgbdcal.yaml"));
  // fuse, which makes the cloud the user keeps, says the same.
  FuseOptions fuse;
  fuse.method = "tcp";
  fuse.filters = "off";
  fuse.progress.enabled = false;
  EXPECT_THAT(FuseDataset(off.path(), fuse).warnings, ::testing::ElementsAre(off_warnings[0]));
  EXPECT_THAT(FuseDataset(exact.path(), fuse).warnings, ::testing::IsEmpty());
  EXPECT_TRUE(intrinsics_warnings(exact.path()).empty());
  // A hand-eye that found a lens the recordings do not state (`handeye --distortion`): named too,
  // unless its standard deviations say the difference is noise.
  std::ifstream exact_truth_in(exact.path() / "truth.json");
  json lens = json::parse(exact_truth_in)["intrinsics"]["color"];
  lens["coeffs"] = {0.01, 0, 0, 0,
                    0};  // 4.6 px at the corners of 1280x720 (sensor/intrinsics_test)
  std::string tcp_line;
  {
    std::ifstream hand_eye(exact.path() / "handeye.yaml");
    std::getline(hand_eye, tcp_line);
  }
  const auto write_hand_eye = [&](double k1_sigma) {
    std::ofstream(exact.path() / "handeye.yaml")
        << tcp_line << "\ncolor_intrinsics: " << lens.dump()
        << "\nresult: {methods: {refined: {color_distortion_std: {k1: " << k1_sigma
        << ", k2: 0, p1: 0, p2: 0, k3: 0}}}}\n";
  };
  write_hand_eye(0.001);
  const std::vector<std::string> lens_warnings = intrinsics_warnings(exact.path());
  ASSERT_EQ(lens_warnings.size(), 1u);
  EXPECT_THAT(lens_warnings[0], HasSubstr("(the lens by up to 4."));
  write_hand_eye(0.005);  // within 4 sigma: not measurably different
  EXPECT_TRUE(intrinsics_warnings(exact.path()).empty());

  // Taking the advice silences it.
  std::ofstream(off.path() / "rgbdcal.yaml", std::ios::app) << "color_intrinsics: handeye.yaml\n";
  EXPECT_TRUE(intrinsics_warnings(off.path()).empty());
}

// The tables name the views whose markers the detector dropped for contradicting their board.
TEST(Tables, NameTheViewsWithDroppedMarkers) {
  EvaluationResult result;
  result.dataset = "cell";
  result.takes = {1};
  result.views = nlohmann::json::array({{{"file", "cuboid_0_1.bag"}, {"markers_inconsistent", 0}},
                                        {{"file", "cuboid_2_1.bag"}, {"markers_inconsistent", 2}},
                                        {{"file", "cuboid_4_1.bag"}, {"markers_inconsistent", 1}}});
  EXPECT_THAT(FormatTables({result}),
              HasSubstr("3 marker(s) dropped, their board's layout puts them elsewhere (a wrong id "
                        "or corner order): cuboid_2_1.bag, cuboid_4_1.bag\n"));
  result.views[1]["markers_inconsistent"] = 0;
  result.views[2]["markers_inconsistent"] = 0;
  EXPECT_THAT(FormatTables({result}), ::testing::Not(HasSubstr("dropped")));
}

}  // namespace
}  // namespace rgbdcal
