#include "rgbdcal/io/robtarget.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <random>
#include <tuple>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
using ::testing::HasSubstr;

TEST(RobTarget, ParsesMillimetresAndWxyzQuaternions) {
  // 90 deg about z: (w, x, y, z) = (s, 0, 0, s).
  const Rigid3d pose = ParseRobTarget(
      "[[1200.5,-300,850.25],[0.707106781,0,0,0.707106781],[0,-1,0,1],[9E+09,9E+09,9E+09,9E+09,"
      "9E+09,9E+09]]",
      "cam_0_1.txt");
  EXPECT_TRUE(pose.translation.isApprox(Eigen::Vector3d(1.2005, -0.3, 0.85025), 1e-12));
  EXPECT_TRUE((pose.rotation * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-9));
}

TEST(RobTarget, AcceptsRapidDeclarationsWhitespaceAndExtraGroups) {
  const Rigid3d pose = ParseRobTarget(
      "! taught 2021-05-03\nCONST robtarget p10 := [ [ 1, 2, 3 ] ,\n [1, 0, 0, 0], [0,0,0,0],"
      "[9E9,9E9,9E9,9E9,9E9,9E9] ];\n",
      "p10.txt");
  EXPECT_TRUE(pose.translation.isApprox(Eigen::Vector3d(0.001, 0.002, 0.003), 1e-15));
  EXPECT_NEAR(pose.RotationAngleRad(), 0, 1e-15);
  // Only the first two groups are required.
  EXPECT_NO_THROW(ParseRobTarget("[[1,2,3],[1,0,0,0]]", "short.txt"));
}

// Other controllers' poses, by the conventions a dataset names: a Universal Robots script pose
// (metres, rotation vector in radians) and a flat x,y,z + x,y,z,w quaternion (ROS order); the same
// pose as the robtarget above in every form.
TEST(RobTarget, OtherConventionsGiveTheSamePose) {
  const Rigid3d abb = ParseRobTarget("[[1200.5,-300,850.25],[0.707106781,0,0,0.707106781]]", "a");
  RobTargetOptions ur;
  ur.position_unit_m = 1;
  ur.rotation = RobotRotation::kRotationVector;
  EXPECT_THAT(ParseRobTarget("p[1.2005, -0.3, 0.85025, 0, 0, 1.5707963267948966]\n", "ur.txt", ur),
              Rigid3dNear(abb, 1e-8, 1e-12));
  EXPECT_THAT(ParseRobTarget("p[1.2005,-0.3,0.85025,0,0,0]", "ur.txt", ur).RotationAngleRad(),
              ::testing::DoubleEq(0));
  RobTargetOptions ros;
  ros.position_unit_m = 1;
  ros.rotation = RobotRotation::kQuaternionXyzw;
  EXPECT_THAT(ParseRobTarget("[1.2005, -0.3, 0.85025, 0, 0, 0.707106781, 0.707106781]", "r", ros),
              Rigid3dNear(abb, 1e-8, 1e-12));
  // The default reads the flat form too (millimetres, w,x,y,z).
  EXPECT_THAT(ParseRobTarget("[1200.5,-300,850.25,0.707106781,0,0,0.707106781]", "f"),
              Rigid3dNear(abb, 1e-12, 1e-12));
  const std::vector<std::tuple<std::string, RobTargetOptions, std::string>> bad = {
      {"p[1, 2, 3, 0, 0]", ur, "a flat pose must have 6 numbers [x,y,z,rx,ry,rz (rad)], found 5"},
      {"p[1, 2, 3, 0, 0, 90]", ur, "turns 90 rad, more than a full turn (radians expected"},
      {"p[1001, 2, 3, 0, 0, 0]", ur, "position 1001 m is beyond 1 km"},
      {"[1, 2, 3, 0, 0, 0, 2]", ros, "has norm 2.000000, not 1 (order x,y,z,w)"},
      {"[[1, 2, 3], [0, 0, 1]]", ros, "orientation must have 4 numbers (x,y,z,w), found 3"},
  };
  for (const auto& [text, options, reason] : bad) {
    try {
      ParseRobTarget(text, "pose.txt", options);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(reason)) << text;
    }
  }
  EXPECT_EQ(ParseRobotRotation("rotation_vector"), RobotRotation::kRotationVector);
  EXPECT_EQ(ParseRobotRotation("quaternion_wxyz"), RobotRotation::kQuaternionWxyz);
  EXPECT_EQ(ParseRobotRotation("euler"), std::nullopt);
  EXPECT_EQ(ParsePositionUnit("m"), 1.0);
  EXPECT_EQ(ParsePositionUnit("inch"), std::nullopt);
}

TEST(RobTarget, FormatThenParseRoundTripsToPrintedPrecision) {
  std::mt19937 rng(4600);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 200; ++i) {
    const Rigid3d pose(
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized(),
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    const Rigid3d parsed = ParseRobTarget(FormatRobTarget(pose), "x.txt");
    // 4 decimals of mm = 0.1 um; 9 decimals of the quaternion ~ 2e-9 rad.
    EXPECT_THAT(parsed, Rigid3dNear(pose, 1e-8, 1e-7));
  }
}

TEST(RobTarget, BadInputNamesFileLineAndProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no robtarget"},
      {"hello", "no robtarget"},
      {"[[1,2],[1,0,0,0]]", "position must have 3 numbers"},
      {"[[1,2,3],[1,0,0]]", "orientation must have 4 numbers"},
      {"[[1,2,3],[1,0,0,0,5]]", "orientation must have 4 numbers"},
      {"[[1,nan,3],[1,0,0,0]]", "not a finite number"},
      {"[[1,2,inf],[1,0,0,0]]", "not a finite number"},
      {"[[1e308,2,3],[1,0,0,0]]", "position 1e+308 mm is beyond 1 km of the robot base"},
      {"[[1,-1000001,3],[1,0,0,0]]", "beyond 1 km"},
      {"[[1,2,3],[0.5,0,0,0]]", "norm 0.500000, not 1"},
      {"[[1,2,3],[0,0,0,0]]", "norm 0.000000"},
      {"[[1,2,3],[1,0,0,0],[0,0", "cut off"},
      {"[[1,2,3]\n\n[1,0,0,0]]", "line 3: expected ','"},
      // Cut short at the end of line 2: reported there, not on the empty line after it.
      {"[[1,2,3],\n[1,0,0\n\n", "line 2: ends early"},
      {"[[1,2,x3],[1,0,0,0]]", "'x3' is not a number"},
      {"[[1;2;3],[1,0,0,0]]", "expected ',' or ']'"},
  };
  for (const auto& [text, reason] : cases) {
    try {
      ParseRobTarget(text, "cam_3_7.txt");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "cam_3_7.txt");
      EXPECT_THAT(e.what(), HasSubstr(reason)) << text;
      EXPECT_THAT(e.what(), HasSubstr("line ")) << text;
    }
  }
  // Slightly unnormalised quaternions, as RAPID prints them, are accepted and normalised.
  EXPECT_NO_THROW(ParseRobTarget("[[1,2,3],[0.7071,0,0,0.7071]]", "ok.txt"));
  EXPECT_THROW(ReadRobTargetFile("/nonexistent/cam.txt"), InputError);
}

// Fuzz finding (robtarget_fuzz's round-trip property, input [[1e300,0,0],[1,0,0,0]]):
// FormatRobTarget printed into 256 bytes, cutting a large position off into text that did not
// parse. It prints any finite pose whole; the parser then names such a position as beyond the
// 1 km it accepts (finite but absurd values overflowed into NaN statistics), and reads back the
// largest it accepts.
TEST(RobTarget, FormatPrintsLargePositionsWhole) {
  const Rigid3d huge(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1e297, -2e197, 3e-3));
  const std::string text = FormatRobTarget(huge);
  EXPECT_GT(text.size(), 500u);
  try {
    ParseRobTarget(text, "formatted.txt");
    ADD_FAILURE() << "accepted " << text;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("mm is beyond 1 km of the robot base"));
  }
  const Rigid3d pose = ParseRobTarget("[[999999.5,-2e5,3],[1,0,0,0]]", "big.txt");
  const Rigid3d again = ParseRobTarget(FormatRobTarget(pose), "formatted.txt");
  EXPECT_TRUE(again.translation.isApprox(pose.translation, 1e-12));
}

// Bad-input catalogue regression: a folder where the pose file should be opened and read as empty
// text ("ends early: no robtarget"); it is named as a folder.
TEST(RobTarget, AFolderIsNotAPoseFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("rgbdcal_robtarget_dir_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  try {
    ReadRobTargetFile(dir);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir);
    EXPECT_THAT(e.reason(), HasSubstr("is a folder"));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal
