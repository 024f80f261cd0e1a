#include "rgbdcal/report/exports.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <set>
#include <sstream>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

Rigid3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3d(q.normalized(), Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

json PoseJson(const std::string& method, int set, int camera, const Rigid3d& pose) {
  const Eigen::Quaterniond& q = pose.rotation;
  return {{"dataset", "paper-cuboid"},
          {"set", set},
          {"camera", camera},
          {"method", method},
          {"translation_m", {pose.translation.x(), pose.translation.y(), pose.translation.z()}},
          {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

TEST(Exports, MeanOverSetsWithSpread) {
  // Camera 3 seen in two sets, 2 mm apart along x and rotated +-0.1 deg about z.
  const Rigid3d a(Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(0.1), Eigen::Vector3d::UnitZ())),
                  Eigen::Vector3d(1.001, 0, 0.5));
  const Rigid3d b(Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(-0.1), Eigen::Vector3d::UnitZ())),
                  Eigen::Vector3d(0.999, 0, 0.5));
  const json results = {{"poses", {PoseJson("tcp", 1, 3, a), PoseJson("tcp", 2, 3, b)}}};
  const auto exports = ExtrinsicsFromResults(results);
  ASSERT_EQ(exports.size(), 1u);
  EXPECT_EQ(exports[0].dataset, "paper-cuboid");
  EXPECT_EQ(exports[0].method, "tcp");
  ASSERT_EQ(exports[0].cameras.size(), 1u);
  const CameraExtrinsics& camera = exports[0].cameras[0];
  EXPECT_EQ(camera.camera, 3);
  EXPECT_EQ(camera.sets, 2);
  EXPECT_NEAR(camera.base_from_cam.translation.x(), 1.0, 1e-12);
  EXPECT_NEAR(camera.base_from_cam.RotationAngleRad(), 0, 1e-12);
  EXPECT_NEAR(camera.spread_mm, 1.0, 1e-9);
  EXPECT_NEAR(camera.spread_deg, 0.1, 1e-9);
  EXPECT_TRUE(ExtrinsicsFromResults(json::object()).empty());
  EXPECT_THROW(ExtrinsicsFromResults({{"poses", {{{"dataset", "d"}, {"method", "m"}}}}}),
               InputError);
}

TEST(Exports, OpenCvYamlReadsBackThroughFileStorage) {
  std::mt19937 rng(5);
  ExtrinsicsExport extrinsics{"paper-cuboid", "cuboid", {}};
  for (int camera : {0, 1, 5}) extrinsics.cameras.push_back({camera, RandomPose(rng), 20, 0, 0});
  const std::string yaml = ExtrinsicsOpenCvYaml(extrinsics);
  cv::FileStorage fs(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<std::string>(fs["method"]), "cuboid");
  EXPECT_EQ(static_cast<std::string>(fs["dataset"]), "paper-cuboid");
  std::vector<int> cameras;
  fs["cameras"] >> cameras;
  EXPECT_EQ(cameras, (std::vector<int>{0, 1, 5}));
  for (const CameraExtrinsics& camera : extrinsics.cameras) {
    cv::Mat m;
    fs["base_from_cam_" + std::to_string(camera.camera)] >> m;
    ASSERT_EQ(m.rows, 4);
    ASSERT_EQ(m.cols, 4);
    ASSERT_EQ(m.type(), CV_64F);
    const Eigen::Matrix4d expected = camera.base_from_cam.ToMatrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_EQ(m.at<double>(r, c), expected(r, c)) << r << c;
    }
    EXPECT_EQ(static_cast<int>(fs["sets_" + std::to_string(camera.camera)]), 20);
  }
}

TEST(Exports, JsonStaticTransformsAndUrdfAgree) {
  std::mt19937 rng(8);
  ExtrinsicsExport extrinsics{"paper-double-sided", "tcp", {}};
  for (int camera = 0; camera < 4; ++camera) {
    extrinsics.cameras.push_back({camera, RandomPose(rng), 3, 0.1, 0.01});
  }
  const json j = json::parse(ExtrinsicsJson(extrinsics));
  EXPECT_EQ(j["parent_frame"], "base");
  ASSERT_EQ(j["cameras"].size(), 4u);
  std::istringstream args(StaticTransformArgs(extrinsics));
  std::string line;
  int camera = 0;
  while (std::getline(args, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double x, y, z, qx, qy, qz, qw;
    std::string parent, child;
    ASSERT_TRUE(fields >> x >> y >> z >> qx >> qy >> qz >> qw >> parent >> child) << line;
    const Rigid3d& expected = extrinsics.cameras[static_cast<size_t>(camera)].base_from_cam;
    EXPECT_EQ(parent, "base");
    EXPECT_EQ(child, "cam_" + std::to_string(camera));
    EXPECT_NEAR(x, expected.translation.x(), 1e-9);
    EXPECT_NEAR(z, expected.translation.z(), 1e-9);
    const Rigid3d parsed = Rigid3d::FromQuaternionXyzw(qx, qy, qz, qw);
    EXPECT_LT(RotationDistanceRad(parsed, expected), 1e-10);
    const json& from_json = j["cameras"][static_cast<size_t>(camera)];
    EXPECT_EQ(from_json["frame"], child);
    EXPECT_EQ(from_json["base_from_cam"]["translation_m"][1].get<double>(),
              expected.translation.y());
    ++camera;
  }
  EXPECT_EQ(camera, 4);
  const std::string urdf = UrdfSnippet(extrinsics);
  EXPECT_THAT(urdf, HasSubstr("<joint name=\"base_to_cam_3\" type=\"fixed\">"));
  EXPECT_THAT(urdf, HasSubstr("<child link=\"cam_0\"/>"));
}

// A cell without a robot: its poses are in its world camera's frame, and every export says so.
TEST(Exports, ACellWithoutARobotIsInItsWorldFrame) {
  std::mt19937 rng(9);
  const Rigid3d pose = RandomPose(rng);
  const json results = {
      {"poses", {PoseJson("cuboid", 1, 0, Rigid3d()), PoseJson("cuboid", 1, 2, pose)}},
      {"datasets", {{{"dataset", "paper-cuboid"}, {"config", {{"world_camera", 0}}}}}}};
  const auto exports = ExtrinsicsFromResults(results);
  ASSERT_EQ(exports.size(), 1u);
  EXPECT_EQ(exports[0].parent_frame, "world");
  const json j = json::parse(ExtrinsicsJson(exports[0]));
  EXPECT_EQ(j["parent_frame"], "world");
  EXPECT_THAT(j["convention"].get<std::string>(),
              HasSubstr("world is camera 0's colour optical frame (no robot)"));
  EXPECT_EQ(j["cameras"][1]["world_from_cam"]["translation_m"][0].get<double>(),
            pose.translation.x());
  EXPECT_FALSE(j["cameras"][1].contains("base_from_cam"));
  cv::FileStorage fs(ExtrinsicsOpenCvYaml(exports[0]),
                     cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Mat m;
  fs["world_from_cam_2"] >> m;
  ASSERT_EQ(m.rows, 4);
  EXPECT_EQ(m.at<double>(0, 3), pose.translation.x());
  EXPECT_THAT(StaticTransformArgs(exports[0]), HasSubstr(" world cam_2\n"));
  const std::string urdf = UrdfSnippet(exports[0]);
  EXPECT_THAT(urdf, HasSubstr("<link name=\"world\"/>"));
  EXPECT_THAT(urdf, HasSubstr("<joint name=\"world_to_cam_2\" type=\"fixed\">"));
  EXPECT_THAT(urdf, Not(HasSubstr("\"base")));
  // With a robot (world_camera null, as evaluate writes it), the base.
  const json with_robot = {
      {"poses", {PoseJson("cuboid", 1, 0, pose)}},
      {"datasets", {{{"dataset", "paper-cuboid"}, {"config", {{"world_camera", nullptr}}}}}}};
  EXPECT_EQ(ExtrinsicsFromResults(with_robot)[0].parent_frame, "base");
}

TEST(Exports, RollPitchYawRebuildsTheRotation) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200; ++i) {
    Eigen::Matrix3d r = RandomPose(rng).RotationMatrix();
    if (i == 0) {  // gimbal lock: pitch +90 deg
      r = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()))
              .toRotationMatrix();
    }
    const Eigen::Vector3d rpy = RollPitchYaw(r);
    const Eigen::Matrix3d rebuilt = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                        .toRotationMatrix();
    EXPECT_LT((rebuilt - r).norm(), 1e-9) << i;
  }
}

// Four files per method, and only the current results' (an earlier run's extra ones are removed).
TEST(Exports, WritesFourFilesPerMethod) {
  const fs::path dir =
      fs::temp_directory_path() / ("rgbdcal_exports_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const json results = {
      {"poses", {PoseJson("tcp", 1, 0, Rigid3d()), PoseJson("bundle/x", 1, 0, Rigid3d())}}};
  const auto files = WriteExports(results, dir);
  ASSERT_EQ(files.size(), 8u);
  EXPECT_TRUE(fs::exists(dir / "extrinsics" / "paper-cuboid_tcp.yaml"));
  EXPECT_TRUE(fs::exists(dir / "extrinsics" / "paper-cuboid_bundle_x.urdf"));  // '/' replaced
  EXPECT_TRUE(WriteExports(json::object(), dir / "none").empty());
  EXPECT_FALSE(fs::exists(dir / "none"));
  // Results with one method fewer: its four exports go, the user's own files stay.
  std::ofstream(dir / "extrinsics" / "notes.txt") << "mine";
  fs::create_directories(dir / "extrinsics" / "old");
  const auto again = WriteExports({{"poses", {PoseJson("tcp", 1, 0, Rigid3d())}}}, dir);
  ASSERT_EQ(again.size(), 4u);
  std::set<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir / "extrinsics")) {
    names.insert(entry.path().filename().string());
  }
  EXPECT_EQ(names, (std::set<std::string>{
                       "paper-cuboid_tcp.json", "paper-cuboid_tcp.yaml", "paper-cuboid_tcp.urdf",
                       "paper-cuboid_tcp_static_transforms.txt", "notes.txt", "old"}));
  // No poses at all: no exports are left.
  EXPECT_TRUE(WriteExports(json::object(), dir).empty());
  EXPECT_FALSE(fs::exists(dir / "extrinsics" / "paper-cuboid_tcp.yaml"));
  EXPECT_TRUE(fs::exists(dir / "extrinsics" / "notes.txt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal
