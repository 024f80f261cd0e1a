#include "rgbdcal/io/dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

std::string RigBlock() {
  std::string rig = RigToYaml(HandEyeBoardRig()), indented;
  for (size_t start = 0; start < rig.size();) {
    const size_t end = rig.find('\n', start);
    indented += "  " + rig.substr(start, end - start + 1);
    start = end == std::string::npos ? rig.size() : end + 1;
  }
  return "rig:\n" + indented;
}

// The message of the InputError that parsing `yaml` throws ("" if it does not throw).
std::string ConfigError(const std::string& yaml) {
  try {
    ParseDatasetConfig(yaml, "data/rgbdcal.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DatasetConfig, ParsesPrefixRigAndTcpFromCam) {
  const DatasetConfig config = ParseDatasetConfig(
      "prefix: cuboid\n" + RigBlock() +
          "tcp_from_cam: {translation: [0.01, 0.02, 0.1], rotation_xyzw: [0, 0, 0, 1]}\n",
      "data/rgbdcal.yaml");
  EXPECT_EQ(config.prefix, "cuboid");
  ASSERT_EQ(config.rig.boards.size(), 1u);
  ASSERT_TRUE(config.tcp_from_cam.has_value());
  EXPECT_TRUE(config.tcp_from_cam->translation.isApprox(Eigen::Vector3d(0.01, 0.02, 0.1)));
}

TEST(DatasetConfig, ConventionsNameTheRobotPoseFormat) {
  const DatasetConfig abb = ParseDatasetConfig(RigBlock(), "data/rgbdcal.yaml");
  EXPECT_EQ(abb.robot_pose.position_unit_m, 1e-3);
  EXPECT_EQ(abb.robot_pose.rotation, RobotRotation::kQuaternionWxyz);
  const DatasetConfig ur = ParseDatasetConfig(
      RigBlock() + "conventions: {robot_position_unit: m, robot_rotation: rotation_vector}\n",
      "data/rgbdcal.yaml");
  EXPECT_EQ(ur.robot_pose.position_unit_m, 1.0);
  EXPECT_EQ(ur.robot_pose.rotation, RobotRotation::kRotationVector);
}

TEST(DatasetConfig, RobotPosesFromTfNameTheirFrames) {
  EXPECT_FALSE(ParseDatasetConfig(RigBlock(), "data/rgbdcal.yaml").robot_poses_from_tf);
  const DatasetConfig tf = ParseDatasetConfig(
      RigBlock() + "robot_poses_from_tf: {base_frame: base_link, tcp_frame: tool0}\n",
      "data/rgbdcal.yaml");
  ASSERT_TRUE(tf.robot_poses_from_tf);
  EXPECT_EQ(tf.robot_poses_from_tf->base_frame, "base_link");
  EXPECT_EQ(tf.robot_poses_from_tf->tcp_frame, "tool0");
  EXPECT_THAT(ConfigError(RigBlock() + "robot_poses_from_tf: tool0\n"),
              HasSubstr("'robot_poses_from_tf' must be {base_frame: NAME, tcp_frame: NAME}"));
  EXPECT_THAT(ConfigError(RigBlock() + "robot_poses_from_tf: {base_frame: base_link}\n"),
              HasSubstr("'robot_poses_from_tf' must be {base_frame: NAME, tcp_frame: NAME}"));
  EXPECT_THAT(ConfigError(RigBlock() + "robot_poses_from_tf: {base: a, tcp_frame: b}\n"),
              HasSubstr("unknown key 'robot_poses_from_tf.base' (base_frame, tcp_frame)"));
}

TEST(DatasetConfig, UncertaintyStatesTheErrorBudgetKeyByKey) {
  const DatasetConfig none = ParseDatasetConfig(RigBlock(), "data/rgbdcal.yaml");
  EXPECT_FALSE(none.uncertainty.robot_accuracy_m || none.uncertainty.robot_accuracy_deg ||
               none.uncertainty.rig_build_m || none.uncertainty.rig_build_deg ||
               none.uncertainty.handeye_m || none.uncertainty.handeye_deg);
  const DatasetConfig some = ParseDatasetConfig(
      RigBlock() +
          "uncertainty: {robot_accuracy_mm: 1.5, robot_accuracy_deg: 0.1, rig_build_mm: "
          "0.25, handeye_deg: 0.05}\n",
      "data/rgbdcal.yaml");
  EXPECT_DOUBLE_EQ(*some.uncertainty.robot_accuracy_m, 0.0015);
  EXPECT_DOUBLE_EQ(*some.uncertainty.robot_accuracy_deg, 0.1);
  EXPECT_DOUBLE_EQ(*some.uncertainty.rig_build_m, 0.00025);
  EXPECT_FALSE(some.uncertainty.rig_build_deg);
  EXPECT_FALSE(some.uncertainty.handeye_m);
  EXPECT_DOUBLE_EQ(*some.uncertainty.handeye_deg, 0.05);

  EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: 0.1\n"),
              HasSubstr("'uncertainty' must be a mapping (robot_accuracy_mm"));
  EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: {robot_mm: 1}\n"),
              HasSubstr("unknown key 'uncertainty.robot_mm'"));
  // Zero (a prior cannot be exact), negative, NaN, infinite, absurd, or not a number.
  for (const char* value : {"0", "-0.1", ".nan", ".inf", "101", "one", "[1, 2]"}) {
    EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: {rig_build_mm: " + value + "}\n"),
                HasSubstr("'uncertainty.rig_build_mm' must be a number above 0 and at most 100 "
                          "(mm)"))
        << value;
  }
  EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: {handeye_deg: 11}\n"),
              HasSubstr("'uncertainty.handeye_deg' must be a number above 0 and at most 10 (deg)"));
  EXPECT_THAT(
      ConfigError(RigBlock() + "uncertainty: {color_focal_pct: 12}\n"),
      HasSubstr("'uncertainty.color_focal_pct' must be a number above 0 and at most 10 (%)"));
  EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: {color_center_px: 0}\n"),
              HasSubstr("'uncertainty.color_center_px' must be a number above 0 and at most 100 "
                        "(px)"));
  EXPECT_THAT(ConfigError(RigBlock() + "uncertainty: {robot_accuracy_deg: 0.1}\n"),
              ::testing::IsEmpty());
}

// Fuzzing regressions: yaml-cpp's own exceptions (a key or a prefix that is not a plain scalar)
// escaped as internal errors; now every one is an InputError naming the file.
constexpr const char* kIntrinsics =
    "{width: 848, height: 480, fx: 610.5, fy: 610.25, cx: 424.5, cy: 239.75, model: none, "
    "coeffs: [0, 0, 0, 0, 0]}";

TEST(DatasetConfig, ColourIntrinsicsAreStatedInlineOrByAFile) {
  const DatasetConfig none = ParseDatasetConfig(RigBlock(), "data/rgbdcal.yaml");
  EXPECT_FALSE(none.color_intrinsics.has_value());
  const DatasetConfig inline_config = ParseDatasetConfig(
      RigBlock() + "color_intrinsics: " + kIntrinsics + "\n", "data/rgbdcal.yaml");
  ASSERT_TRUE(inline_config.color_intrinsics.has_value());
  EXPECT_EQ(inline_config.color_intrinsics->width, 848);
  EXPECT_EQ(inline_config.color_intrinsics->height, 480);
  EXPECT_DOUBLE_EQ(inline_config.color_intrinsics->fy, 610.25);
  EXPECT_DOUBLE_EQ(inline_config.color_intrinsics->cy, 239.75);
  EXPECT_EQ(inline_config.color_intrinsics_file, fs::path("data/rgbdcal.yaml"));

  TempDir dir("dataset_intrinsics");
  // A hand-eye result's top-level color_intrinsics, and a JSON camera as `detect` reads.
  std::ofstream(dir / "handeye.yaml")
      << "configuration: eye_in_hand\ncolor_intrinsics: " << kIntrinsics << "\nresult: {}\n";
  std::ofstream(dir / "camera.json")
      << R"({"width": 848, "height": 480, "fx": 611, "fy": 612, "cx": 420, "cy": 240,)"
      << R"( "model": "none", "coeffs": [0, 0, 0, 0, 0]})";
  const DatasetConfig from_yaml =
      ParseDatasetConfig(RigBlock() + "color_intrinsics: handeye.yaml\n", dir / "rgbdcal.yaml");
  ASSERT_TRUE(from_yaml.color_intrinsics.has_value());
  EXPECT_DOUBLE_EQ(from_yaml.color_intrinsics->fx, 610.5);
  EXPECT_EQ(from_yaml.color_intrinsics_file, dir / "handeye.yaml");
  const DatasetConfig from_json =
      ParseDatasetConfig(RigBlock() + "color_intrinsics: camera.json\n", dir / "rgbdcal.yaml");
  ASSERT_TRUE(from_json.color_intrinsics.has_value());
  EXPECT_DOUBLE_EQ(from_json.color_intrinsics->fy, 612);

  // Used in place of a recording's of the same size; another size is an error naming both.
  Intrinsics recorded = *from_json.color_intrinsics;
  recorded.fx = 600;
  EXPECT_DOUBLE_EQ(ColorIntrinsicsFor(from_json, recorded, "v_0_1.bag", 0).fx, 611);
  EXPECT_DOUBLE_EQ(ColorIntrinsicsFor(none, recorded, "v_0_1.bag", 0).fx, 600);

  // Per camera position (a cell of fixed cameras): before color_intrinsics, for that camera only.
  const DatasetConfig per_camera = ParseDatasetConfig(
      RigBlock() +
          "color_intrinsics: camera.json\ncolor_intrinsics_per_camera: {2: handeye.yaml, "
          "4: " +
          kIntrinsics + "}\n",
      dir / "rgbdcal.yaml");
  EXPECT_DOUBLE_EQ(ColorIntrinsicsFor(per_camera, recorded, "v_2_1.bag", 2).fx, 610.5);
  EXPECT_DOUBLE_EQ(ColorIntrinsicsFor(per_camera, recorded, "v_4_1.bag", 4).fy, 610.25);
  EXPECT_DOUBLE_EQ(ColorIntrinsicsFor(per_camera, recorded, "v_1_1.bag", 1).fx, 611);
  EXPECT_EQ(per_camera.color_intrinsics_per_camera.at(2).file, dir / "handeye.yaml");
  for (const char* bad : {"color_intrinsics_per_camera: camera.json\n",
                          "color_intrinsics_per_camera: {first: camera.json}\n",
                          "color_intrinsics_per_camera: {-1: camera.json}\n"}) {
    EXPECT_THAT(ConfigError(RigBlock() + bad),
                HasSubstr("'color_intrinsics_per_camera' must map camera positions"))
        << bad;
  }
  EXPECT_THROW(ParseDatasetConfig(RigBlock() + "color_intrinsics_per_camera: {1: nowhere.json}\n",
                                  dir / "rgbdcal.yaml"),
               InputError);

  recorded.width = 1280;
  recorded.height = 720;
  EXPECT_THAT([&] { ColorIntrinsicsFor(from_json, recorded, "v_0_1.bag", 0); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("v_0_1.bag: colour stream is 1280x720, but the color_intrinsics of " +
                            (dir / "camera.json").string() + " are for 848x480")));
  EXPECT_THAT([&] { ColorIntrinsicsFor(per_camera, recorded, "v_2_1.bag", 2); },
              ::testing::ThrowsMessage<InputError>(HasSubstr(
                  "v_2_1.bag: colour stream is 1280x720, but the color_intrinsics_per_camera of " +
                  (dir / "handeye.yaml").string() + " are for 848x480")));

  // Errors name the file and the key.
  const auto error_in = [&](const std::string& value) {
    try {
      ParseDatasetConfig(RigBlock() + "color_intrinsics: " + value + "\n", dir / "rgbdcal.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error_in("missing.yaml"), HasSubstr("which is not a file"));
  EXPECT_THAT(error_in("[1, 2]"), HasSubstr("'color_intrinsics' must be intrinsics or the name"));
  EXPECT_THAT(error_in("{width: 848, height: 480, fx: -1, fy: 1, cx: 0, cy: 0, model: none, "
                       "coeffs: [0, 0, 0, 0, 0]}"),
              HasSubstr("rgbdcal.yaml: 'color_intrinsics'"));
  EXPECT_THAT(error_in("{width: 848, height: 480, fx: 1, fy: 1, cx: 0, cy: 0, model: none, "
                       "coeffs: [0, 0, 0, 0, 0], skew: 0}"),
              HasSubstr("unknown key 'color_intrinsics.skew'"));
  EXPECT_THAT(error_in("{width: 848, height: 480, fx: .nan, fy: 1, cx: 0, cy: 0, model: none, "
                       "coeffs: [0, 0, 0, 0, 0]}"),
              HasSubstr("'color_intrinsics"));
  std::ofstream(dir / "other.yaml") << "configuration: eye_in_hand\n";
  EXPECT_THAT(error_in("other.yaml"), HasSubstr("other.yaml: has no top-level color_intrinsics"));
  std::ofstream(dir / "broken.json") << "{";
  EXPECT_THAT(error_in("broken.json"), HasSubstr("broken.json"));

  // A hand-eye result named as tcp_from_cam keeps the intrinsics it estimated beside it, but they
  // are not used unless color_intrinsics names them too.
  std::ofstream(dir / "result.yaml")
      << "tcp_from_cam: {translation: [0, 0, 0.1], rotation_xyzw: [0, 0, 0, 1]}\n"
      << "color_intrinsics: " << kIntrinsics << "\n";
  const DatasetConfig hand_eye =
      ParseDatasetConfig(RigBlock() + "tcp_from_cam: result.yaml\n", dir / "rgbdcal.yaml");
  ASSERT_TRUE(hand_eye.tcp_from_cam_color_intrinsics.has_value());
  EXPECT_DOUBLE_EQ(hand_eye.tcp_from_cam_color_intrinsics->fy, 610.25);
  EXPECT_FALSE(hand_eye.color_intrinsics.has_value());
  EXPECT_EQ(hand_eye.tcp_from_cam_color_intrinsics_std, Eigen::Vector4d::Zero());
  // With the deviations the result states (anything but a positive number is none).
  std::ofstream(dir / "result.yaml")
      << "tcp_from_cam: {translation: [0, 0, 0.1], rotation_xyzw: [0, 0, 0, 1]}\n"
      << "color_intrinsics: " << kIntrinsics << "\n"
      << "result: {methods: {refined: {color_intrinsics_std_px: {fx: 0.25, fy: 0.5, cx: -1, "
         "cy: .nan}, color_distortion_std: {k1: 0.002, k2: 0.01, p1: 0, p2: x, k3: 0}}}}\n";
  const DatasetConfig with_sigmas =
      ParseDatasetConfig(RigBlock() + "tcp_from_cam: result.yaml\n", dir / "rgbdcal.yaml");
  EXPECT_EQ(with_sigmas.tcp_from_cam_color_intrinsics_std, Eigen::Vector4d(0.25, 0.5, 0, 0));
  EXPECT_EQ(with_sigmas.tcp_from_cam_color_distortion_std,
            (std::array<double, 5>{0.002, 0.01, 0, 0, 0}));
  std::ofstream(dir / "result.yaml")
      << "tcp_from_cam: {translation: [0, 0, 0.1], rotation_xyzw: [0, 0, 0, 1]}\n"
      << "color_intrinsics: [1, 2]\n";
  EXPECT_THAT(
      [&] { ParseDatasetConfig(RigBlock() + "tcp_from_cam: result.yaml\n", dir / "rgbdcal.yaml"); },
      ::testing::ThrowsMessage<InputError>(
          HasSubstr("result.yaml: 'color_intrinsics' must be intrinsics")));
}

TEST(DatasetConfig, NonScalarKeysAndValuesAreInputErrors) {
  EXPECT_THAT(ConfigError("? [a, b]\n: 1\n" + RigBlock()),
              HasSubstr("data/rgbdcal.yaml: keys must be plain names"));
  EXPECT_THAT(ConfigError("prefix: [a, b]\n" + RigBlock()), HasSubstr("'prefix' must be a name"));
  EXPECT_THAT(ConfigError("prefix: {a: b}\n" + RigBlock()), HasSubstr("'prefix' must be a name"));
  EXPECT_THAT(ConfigError("rig: [1, 2]\n"), HasSubstr("'rig' must be a rig"));
  EXPECT_THAT(ConfigError("rig: no_such_rig.yaml\n"),
              HasSubstr("data/no_such_rig.yaml: does not exist"));
  EXPECT_THAT(ConfigError(RigBlock() + "tcp_from_cam: {translation: [0, 0, [1]], "
                                       "rotation_xyzw: [0, 0, 0, 1]}\n"),
              HasSubstr("'tcp_from_cam.translation' must hold numbers"));
  EXPECT_THAT(ConfigError(RigBlock() + "tcp_from_cam: {translation: [0, 1e308, 0], "
                                       "rotation_xyzw: [0, 0, 0, 1]}\n"),
              HasSubstr("'tcp_from_cam.translation' is beyond 1 km (translations are metres)"));
  EXPECT_THAT(ConfigError("{"), HasSubstr("data/rgbdcal.yaml: invalid YAML"));
  EXPECT_THAT(ConfigError(RigBlock() + "conventions: mm\n"),
              HasSubstr("'conventions' must be a mapping"));
  EXPECT_THAT(ConfigError(RigBlock() + "conventions: {robot_position_unit: inch}\n"),
              HasSubstr("'conventions.robot_position_unit' must be mm or m"));
  EXPECT_THAT(ConfigError(RigBlock() + "conventions: {robot_rotation: euler_zyx}\n"),
              HasSubstr("'conventions.robot_rotation' must be quaternion_wxyz"));
  EXPECT_THAT(ConfigError(RigBlock() + "conventions: {quaternion: wxyz}\n"),
              HasSubstr("unknown key 'conventions.quaternion'"));
}

// A cell without a robot names its world camera, and then none of the robot's keys.
TEST(DatasetConfig, AWorldCameraCellHasNoRobot) {
  const DatasetConfig config = ParseDatasetConfig(
      RigBlock() + "world_camera: 2\nuncertainty: {rig_build_mm: 0.5}\n", "data/rgbdcal.yaml");
  EXPECT_EQ(config.world_camera, 2);
  EXPECT_FALSE(config.tcp_from_cam.has_value());
  EXPECT_EQ(config.uncertainty.rig_build_m, 0.0005);
  EXPECT_FALSE(ParseDatasetConfig(RigBlock(), "data/rgbdcal.yaml").world_camera.has_value());
  for (const char* bad : {"world_camera: -1\n", "world_camera: 1.5\n", "world_camera: [0]\n",
                          "world_camera: first\n", "world_camera: 1000\n"}) {
    EXPECT_THAT(ConfigError(RigBlock() + bad),
                HasSubstr("'world_camera' must be a camera position"))
        << bad;
  }
  EXPECT_THAT(ConfigError(RigBlock() + "world_camera: 0\ntcp_from_cam: {translation: [0, 0, 0.1], "
                                       "rotation_xyzw: [0, 0, 0, 1]}\n"),
              HasSubstr("'world_camera' (a cell without a robot) and 'tcp_from_cam' exclude"));
  EXPECT_THAT(ConfigError(RigBlock() + "world_camera: 0\n"
                                       "robot_poses_from_tf: {base_frame: a, tcp_frame: b}\n"),
              HasSubstr("and 'robot_poses_from_tf' exclude each other"));
  EXPECT_THAT(ConfigError(RigBlock() + "world_camera: 0\nconventions: {robot_position_unit: m}\n"),
              HasSubstr("and 'conventions' exclude each other"));
  EXPECT_THAT(ConfigError(RigBlock() + "world_camera: 0\nuncertainty: {robot_accuracy_mm: 1}\n"),
              HasSubstr("leaves only the rig's and the colour cameras' uncertainty"));
  const DatasetConfig colour = ParseDatasetConfig(
      RigBlock() + "world_camera: 0\nuncertainty: {color_focal_pct: 0.2, color_center_px: 1.5}\n",
      "data/rgbdcal.yaml");
  EXPECT_DOUBLE_EQ(*colour.uncertainty.color_focal, 0.002);
  EXPECT_DOUBLE_EQ(*colour.uncertainty.color_center_px, 1.5);
}

// The message of the InputError that parsing `json` as truth.json throws ("" if none).
std::string TruthError(const std::string& json) {
  try {
    ParseDatasetTruth(json, "data/truth.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string Truth(const std::string& take, const std::string& label) {
  const std::string rigid = R"({"translation_m": [0, 0, 0], "rotation_xyzw": [0, 0, 0, 1]})";
  return R"({"tcp_from_cam": )" + rigid + R"(, "base_from_rig": )" + rigid +
         R"(, "views": [{"take": )" + take + R"(, "camera": 0, "base_from_cam": )" + rigid +
         R"(}], "boards": {"front": {"corners_in_base": {")" + label + R"(": [1, 2, 3]}}}})";
}

TEST(DatasetTruth, ParsesViewsAndCorners) {
  const DatasetTruth truth = ParseDatasetTruth(Truth("2", "17"), "truth.json");
  EXPECT_EQ(truth.base_from_cam.count({2, 0}), 1u);
  EXPECT_TRUE(truth.corners_in_base.at("front").at(17).isApprox(Eigen::Vector3d(1, 2, 3)));
}

// The faces as built, when truth.json states them (the simulator does): checked like any pose.
TEST(DatasetTruth, ParsesTheFacesAsBuilt) {
  std::string text = Truth("1", "0");
  const std::string face =
      R"("rig_from_board": {"translation_m": [0.28, 0, 0.2], "rotation_xyzw": [0, 1, 0, 0]}, )";
  text.insert(text.find(R"("corners_in_base")"), face);
  const DatasetTruth truth = ParseDatasetTruth(text, "truth.json");
  ASSERT_EQ(truth.rig_from_board.count("front"), 1u);
  EXPECT_TRUE(truth.rig_from_board.at("front").translation.isApprox(Eigen::Vector3d(0.28, 0, 0.2)));
  EXPECT_TRUE(ParseDatasetTruth(Truth("1", "0"), "truth.json").rig_from_board.empty());
  std::string bad = Truth("1", "0");
  bad.insert(bad.find(R"("corners_in_base")"), R"("rig_from_board": {"translation_m": [0, 0]}, )");
  EXPECT_THAT(TruthError(bad), HasSubstr("boards.front.rig_from_board"));
}

// Fuzzing regressions: a label that is not a number (std::stoi threw std::invalid_argument, a
// logic_error, so the CLI reported an internal error) and a take that does not fit an int (a
// double converted to int: undefined behaviour).
TEST(DatasetTruth, BadLabelsAndIndicesAreInputErrors) {
  EXPECT_THAT(TruthError(Truth("1", "x")), HasSubstr("label 'x' is not a non-negative integer"));
  EXPECT_THAT(TruthError(Truth("1", "99999999999")), HasSubstr("label '99999999999'"));
  EXPECT_THAT(TruthError(Truth("1", "")), HasSubstr("label ''"));
  EXPECT_THAT(TruthError(Truth("1e300", "1")), HasSubstr("'views[].take' must be a non-negative"));
  EXPECT_THAT(TruthError(Truth("1.5", "1")), HasSubstr("'views[].take'"));
  EXPECT_THAT(TruthError(Truth("-1", "1")), HasSubstr("'views[].take'"));
  EXPECT_THAT(TruthError(Truth("\"one\"", "1")), HasSubstr("'views[].take'"));
  EXPECT_THAT(TruthError("[1, 2"), HasSubstr("data/truth.json: malformed truth"));
}

class DatasetIndexTest : public ::testing::Test {
 protected:
  void SetUp() override { std::ofstream(dir_ / "rgbdcal.yaml") << "prefix: cam\n" << RigBlock(); }
  void Touch(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  TempDir dir_{"dataset_index"};
};

TEST_F(DatasetIndexTest, ListsViewsBySetAndCamera) {
  Touch("cam_0_1.bag");
  Touch("cam_0_1.txt");
  Touch("cam_1_1.bag");
  Touch("cam_0_2.bag");
  const DatasetIndex index = IndexDataset(dir_.path());
  ASSERT_EQ(index.sets.size(), 2u);
  EXPECT_EQ(index.sets[0].views.size(), 2u);
  EXPECT_EQ(index.sets[0].views.at(0).robot_pose, dir_ / "cam_0_1.txt");
  EXPECT_TRUE(index.sets[1].views.at(0).robot_pose.empty());
}

// Review regression: a camera or take number beyond int threw std::out_of_range (a logic_error:
// an internal error in the CLI); it is listed as ignored.
TEST_F(DatasetIndexTest, NumbersBeyondIntAreIgnoredAndListed) {
  Touch("cam_0_1.bag");
  Touch("cam_99999999999_1.bag");
  const DatasetIndex index = IndexDataset(dir_.path());
  ASSERT_EQ(index.sets.size(), 1u);
  ASSERT_EQ(index.ignored.size(), 1u);
  EXPECT_THAT(index.ignored[0], HasSubstr("cam_99999999999_1.bag: camera or take number"));
}

// An exported image folder named like a view is listed as ignored, not passed over in silence.
TEST_F(DatasetIndexTest, ImageFoldersNamedLikeViewsAreListed) {
  Touch("cam_0_1.bag");
  fs::create_directories(dir_ / "cam_0_1");
  const DatasetIndex index = IndexDataset(dir_.path());
  ASSERT_EQ(index.sets.size(), 1u);
  EXPECT_THAT(
      index.ignored,
      ::testing::ElementsAre("cam_0_1/: an image folder; a dataset's views are recordings (.bag, "
                             "or a ROS 2 recording's folder)"));
}

// ROS 2 recordings are views too: rosbag2's folder (metadata.yaml inside), or its one storage file,
// with the robot pose file beside it. A plain file without an extension is not a view.
TEST_F(DatasetIndexTest, Ros2RecordingsAreViews) {
  fs::create_directories(dir_ / "cam_0_1");
  Touch("cam_0_1/metadata.yaml");
  Touch("cam_0_1.txt");
  Touch("cam_1_1.mcap");
  Touch("cam_2_1.db3");
  Touch("cam_3_1");
  const DatasetIndex index = IndexDataset(dir_.path());
  ASSERT_EQ(index.sets.size(), 1u);
  const DatasetSet& set = index.sets[0];
  ASSERT_EQ(set.views.size(), 3u);
  EXPECT_EQ(set.views.at(0).recording, dir_ / "cam_0_1");
  EXPECT_EQ(set.views.at(0).robot_pose, dir_ / "cam_0_1.txt");
  EXPECT_EQ(set.views.at(1).recording, dir_ / "cam_1_1.mcap");
  EXPECT_EQ(set.views.at(2).recording, dir_ / "cam_2_1.db3");
  EXPECT_TRUE(index.ignored.empty());
  Touch("cam_0_1.bag");  // the same view twice, in two formats
  EXPECT_THROW(IndexDataset(dir_.path()), InputError);
}

// Review regression: cam_00_1.bag silently replaced cam_0_1.bag (or the reverse, by the folder's
// order); two recordings of one view are an error naming both.
TEST_F(DatasetIndexTest, TwoRecordingsOfOneViewAreAnError) {
  Touch("cam_0_1.bag");
  Touch("cam_00_1.bag");
  try {
    IndexDataset(dir_.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir_.path());
    EXPECT_THAT(e.reason(), HasSubstr("cam_00_1.bag and cam_0_1.bag are both camera 0 of take 1"));
  }
}

TEST_F(DatasetIndexTest, ARecordingGivenForTheFolderIsNamedAsAFile) {
  Touch("cam_0_1.bag");
  try {
    IndexDataset(dir_ / "cam_0_1.bag");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.reason(), HasSubstr("is a file; a dataset is a folder"));
  }
}

}  // namespace
}  // namespace rgbdcal
