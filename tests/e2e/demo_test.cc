// `rgbdcal demo --quick` through the real CLI, then `fuse` and `evaluate` on what it simulated,
// including the bad inputs a user meets: a malformed robtarget, a quaternion far from unit norm,
// an unknown method, a missing camera.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/ply.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

class DemoQuick : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("rgbdcal_demo_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    // What an earlier, larger demo with the ICP baselines leaves in the folder (see
    // AnEarlierDemosLeftoversAreReplaced).
    for (const char* file :
         {"paper-cuboid/truth.json", "paper-cuboid/cuboid_0_9.bag", "paper-cuboid/cuboid_0_9.txt",
          "clouds/paper-cuboid_icp-multiway.ply", "rigs/an-old-rig.yaml",
          "extrinsics/paper-cuboid_icp-multiway.json", "report.md"}) {
      fs::create_directories((*dir_ / file).parent_path());
      std::ofstream(*dir_ / file) << "an earlier demo's\n";
    }
    run_ = new CliResult(RunCli({"--quiet", "demo", "--quick", "--out", dir_->string()}));
    results_ = new json;
    std::ifstream in(*dir_ / "results.json");
    if (in) *results_ = json::parse(in);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete run_;
    delete results_;
  }
  void SetUp() override {
    ASSERT_EQ(run_->exit_code, 0) << run_->err;
    ASSERT_TRUE(results_->contains("summary"));
  }
  // Pooled RMSE of (dataset, method, reference, filters).
  static double Rmse(const std::string& dataset, const std::string& method,
                     const std::string& reference, const std::string& filters) {
    for (const json& row : (*results_)["summary"]) {
      if (row["dataset"] == dataset && row["method"] == method && row["reference"] == reference &&
          row["filters"] == filters && row["aggregation"] == "pooled") {
        return row["rmse_mm"];
      }
    }
    ADD_FAILURE() << "no row " << dataset << " " << method << " " << reference << " " << filters;
    return -1;
  }
  static fs::path* dir_;
  static CliResult* run_;
  static json* results_;
};
fs::path* DemoQuick::dir_ = nullptr;
CliResult* DemoQuick::run_ = nullptr;
json* DemoQuick::results_ = nullptr;

// Into the folder of an earlier demo: its views, clouds, rigs, exports and report are gone, not
// evaluated or shown beside this run's.
TEST_F(DemoQuick, AnEarlierDemosLeftoversAreReplaced) {
  for (const char* file : {"paper-cuboid/cuboid_0_9.bag", "paper-cuboid/cuboid_0_9.txt",
                           "clouds/paper-cuboid_icp-multiway.ply", "rigs/an-old-rig.yaml",
                           "extrinsics/paper-cuboid_icp-multiway.json"}) {
    EXPECT_FALSE(fs::exists(*dir_ / file)) << file;
  }
  std::ifstream report(*dir_ / "report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), {});
  EXPECT_THAT(text, HasSubstr("paper-cuboid"));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("an earlier demo's")));
  EXPECT_THAT(run_->out, HasSubstr("paper-cuboid: 3 sets, 0 inputs skipped"));
}

// Which method to trust, without the truth: on both datasets the expected error at the boards'
// corners ranks the bundle methods first and the rig chain last, as the actual errors there do,
// and each is within a factor 2 of the actual (measured: expected over actual 0.95-1.59).
TEST_F(DemoQuick, ExpectedAccuracyRanksTheMethodsAsTheirErrorsDo) {
  for (const json& dataset : (*results_)["datasets"]) {
    const std::string rig_method = dataset["rig_method"];
    const json& accuracy = dataset["accuracy"];
    ASSERT_EQ(accuracy.size(), 4u) << dataset["dataset"];
    std::vector<std::string> order;
    for (const json& entry : accuracy) {
      order.push_back(entry["method"]);
      const double ratio = entry["actual_board_rms_mm"].get<double>() /
                           entry["predicted_board_rms_mm"].get<double>();
      EXPECT_GT(ratio, 0.5) << entry.dump();
      EXPECT_LT(ratio, 2.0) << entry.dump();
    }
    EXPECT_EQ(order[3], rig_method);
    EXPECT_EQ(order[2], "tcp");
    EXPECT_LT(accuracy[2]["actual_board_rms_mm"].get<double>(),
              accuracy[3]["actual_board_rms_mm"].get<double>());
    for (int i = 0; i < 2; ++i) {
      EXPECT_LT(accuracy[i]["actual_board_rms_mm"].get<double>(),
                accuracy[2]["actual_board_rms_mm"].get<double>());
    }
  }
  EXPECT_THAT(run_->out, HasSubstr("-> trust bundle"));
  // bundle and bundle-depth expect within 10 % of each other: both are named.
  EXPECT_THAT(run_->out, HasSubstr(" (within 10 %)"));
}

TEST_F(DemoQuick, PrintsThePaperComparison) {
  EXPECT_THAT(run_->out, HasSubstr("paper-cuboid: 3 sets"));
  EXPECT_THAT(run_->out, HasSubstr("paper-double-sided: 3 sets"));
  EXPECT_THAT(run_->out, HasSubstr("Table 2 (20 sets, unfiltered)"));
  EXPECT_TRUE(run_->err.empty()) << run_->err;  // --quiet
}

TEST_F(DemoQuick, StatisticsAreConsistentEverywhere) {
  const json& summary = (*results_)["summary"];
  // 2 datasets x 5 methods (tcp, the rig chain, bundle, bundle-depth, truth) x 3 references x 2
  // filter settings x 2 aggregations.
  EXPECT_EQ(summary.size(), 120u);
  for (const json& row : summary) {
    const double mae = row["mae_mm"], rmse = row["rmse_mm"], mse = row["mse_mm2"];
    EXPECT_GT(row["pairs"].get<int>(), 1000) << row.dump();
    EXPECT_GE(rmse, mae) << row.dump();
    EXPECT_LE(row["p95_mm"].get<double>(), row["max_mm"].get<double>()) << row.dump();
    if (row["aggregation"] == "pooled") {
      EXPECT_NEAR(mse, rmse * rmse, 1e-9 * mse) << row.dump();
    }
  }
  for (const json& error : (*results_)["pose_errors"]) {
    if (error["method"] == "truth") {
      EXPECT_EQ(error["translation_mm"].get<double>(), 0.0);
      EXPECT_EQ(error["rotation_deg"].get<double>(), 0.0);
    }
  }
  EXPECT_TRUE((*results_)["skipped"].empty()) << (*results_)["skipped"].dump();
  for (const json& dataset : (*results_)["datasets"]) {
    for (const char* stage :
         {"read", "filter", "align", "detect", "estimate", "evaluate", "wall"}) {
      EXPECT_GT(dataset["timings_ms"].value(stage, 0.0), 0.0) << stage;
    }
    EXPECT_EQ(dataset["inputs"].size(), 18u);
    for (const json& input : dataset["inputs"]) {
      const std::string hash = input["hash"];
      EXPECT_EQ(hash.size(), 6u + 16u) << hash;
      EXPECT_EQ(hash.rfind("xxh64:", 0), 0u) << hash;
    }
  }
  EXPECT_TRUE((*results_)["tool"]["libraries"].contains("opencv"));
}

// The true poses leave only the depth error. With a systematic depth error (the simulated unit has
// a depth-scale bias, as a real D415) a slightly wrong pose can shift a view's points towards the
// truth by chance, so the truth poses are a floor only up to how far a method's pose error moves
// a point: per point |e_method| >= |e_truth| - |displacement|, so pooled RMSE_method >=
// RMSE_truth - max displacement (Minkowski), with displacement <= |dt| + |x_cam| * angle and every
// corner within 1.5 m of its camera. Methods that correct the depth (bundle-depth) are exempt.
TEST_F(DemoQuick, TruePosesAreTheFloor) {
  std::map<std::pair<std::string, std::string>, double> displacement_mm;
  for (const json& error : (*results_)["pose_errors"]) {
    double& d = displacement_mm[{error["dataset"], error["method"]}];
    d = std::max(d, error["translation_mm"].get<double>() +
                        1500.0 * error["rotation_deg"].get<double>() * M_PI / 180.0);
  }
  const std::pair<const char*, const char*> kMethods[] = {{"paper-cuboid", "tcp"},
                                                          {"paper-cuboid", "cuboid"},
                                                          {"paper-double-sided", "tcp"},
                                                          {"paper-double-sided", "double-sided"}};
  for (const char* filters : {"off", "on"}) {
    for (const auto& [dataset, method] : kMethods) {
      const double floor = Rmse(dataset, "truth", "truth", filters);
      const double bound = displacement_mm[{dataset, method}];
      ASSERT_GT(bound, 0) << dataset << " " << method;
      EXPECT_GE(Rmse(dataset, method, "truth", filters), floor - bound)
          << dataset << " " << method << " " << filters;
      std::printf("  %s %-12s filters %-3s: RMSE %.3f mm, truth poses %.3f mm, bound %.2f mm\n",
                  dataset, method, filters, Rmse(dataset, method, "truth", filters), floor, bound);
    }
  }
}

// The paper's reference is camera 0's measured corners replicated through the nominal rig: it
// differs from the truth by camera 0's depth error (plus the rig's build error and camera 0's robot
// pose error, about a millimetre). By Minkowski's inequality no method's RMSE can move by more than
// that between the two references.
TEST_F(DemoQuick, PaperAndTruthReferencesAgreeWithinCameraZerosError) {
  for (const json& dataset : (*results_)["datasets"]) {
    const std::string name = dataset["dataset"];
    for (const char* filters : {"off", "on"}) {
      double camera0_rmse = -1;
      for (const json& row : dataset["statistics"]) {
        if (row.contains("camera") && row["camera"] == 0 && row["method"] == "truth" &&
            row["reference"] == "truth" && row["filters"] == filters) {
          camera0_rmse = row["rmse_mm"];
        }
      }
      ASSERT_GT(camera0_rmse, 0) << name;
      for (const char* method :
           {"tcp", "truth", name == "paper-cuboid" ? "cuboid" : "double-sided"}) {
        const double paper = Rmse(name, method, "paper", filters);
        const double truth = Rmse(name, method, "truth", filters);
        EXPECT_LE(std::abs(paper - truth), camera0_rmse + 1.0)
            << name << " " << method << " filters " << filters;
      }
    }
  }
}

// The demo calibrates the hand-eye sequence first (15 poses in --quick) and the paper datasets'
// TCP method uses that result: the refined tcp_from_cam within 0.5 mm and 0.05 deg of the truth
// (the library's test asks 0.3 mm / 0.03 deg of 30 poses).
TEST_F(DemoQuick, TcpUsesTheCalibratedHandEye) {
  std::ifstream config(*dir_ / "paper-cuboid" / "rgbdcal.yaml");
  const std::string text((std::istreambuf_iterator<char>(config)),
                         std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("tcp_from_cam: ../handeye/handeye.yaml"));
  std::ifstream hand_eye_in(*dir_ / "handeye" / "handeye.json");
  ASSERT_TRUE(hand_eye_in);
  const json hand_eye = json::parse(hand_eye_in);
  EXPECT_EQ(hand_eye["poses"].get<int>(), 15);
  const json& refined = hand_eye["methods"]["refined"];
  ASSERT_TRUE(refined["success"].get<bool>()) << refined.dump();
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = refined["tcp_from_cam"][r][c].get<double>();
  }
  std::ifstream truth_in(*dir_ / "handeye" / "truth.json");
  const json truth = json::parse(truth_in);
  const Rigid3d tcp_from_cam = RigidFromJson(truth["tcp_from_cam"], "truth.json", "tcp_from_cam");
  const Rigid3d estimate = Rigid3d::FromMatrix(m, 1e-6);
  EXPECT_LT(TranslationDistance(estimate, tcp_from_cam) * 1e3, 0.5);
  EXPECT_LT(RadToDeg(RotationDistanceRad(estimate, tcp_from_cam)), 0.05);
}

// The paper's finding, in pose space: the robot and hand-eye place the cameras better than either
// rig chain (mean translation error over the views, against the simulator's truth).
TEST_F(DemoQuick, TcpPosesBeatTheRigChains) {
  std::map<std::pair<std::string, std::string>, std::pair<double, int>> sums;
  for (const json& error : (*results_)["pose_errors"]) {
    if (error["filters"] != "off") continue;
    auto& [sum, count] = sums[{error["dataset"], error["method"]}];
    sum += error["translation_mm"].get<double>();
    ++count;
  }
  auto mean = [&](const char* dataset, const char* method) {
    const auto& [sum, count] = sums[{dataset, method}];
    EXPECT_EQ(count, 18) << dataset << " " << method;
    return sum / std::max(count, 1);
  };
  EXPECT_LT(mean("paper-cuboid", "tcp"), mean("paper-cuboid", "cuboid"));
  EXPECT_LT(mean("paper-double-sided", "tcp"), mean("paper-double-sided", "double-sided"));
}

// The same where the pose error matters, at the corners of the board each view sees (the error a
// pose alone adds to the view's points). The errors against the truth reference do not order the
// methods on one simulated unit: its depth-scale bias (-0.35 % at the demo's seed) moves every
// point ~4 mm along its ray, and a method's error of under a millimetre adds to or takes from that
// by the sign of their dot product, which is chance (README, "Reading the errors against the
// truth": over 8 seeds TCP is better at the corners in 8 of 8 cuboid and 7 of 8 double-sided
// datasets, in RMSE against the truth in 7 and 6). So this is the ordering asserted here.
TEST_F(DemoQuick, TcpPosesBeatTheRigChainsAtTheCorners) {
  std::map<std::pair<std::string, std::string>, std::pair<double, int>> sums;
  for (const json& error : (*results_)["pose_errors"]) {
    if (error["filters"] != "off") continue;
    auto& [sum_sq, count] = sums[{error["dataset"], error["method"]}];
    sum_sq += std::pow(error["board_rms_mm"].get<double>(), 2);
    ++count;
  }
  auto rms = [&](const char* dataset, const char* method) {
    const auto& [sum_sq, count] = sums[{dataset, method}];
    EXPECT_EQ(count, 18) << dataset << " " << method;
    const double value = std::sqrt(sum_sq / std::max(count, 1));
    std::printf("  %s %-12s pose error at the board's corners: %.3f mm RMS\n", dataset, method,
                value);
    return value;
  };
  EXPECT_LT(rms("paper-cuboid", "truth"), 1e-6);
  const double tcp_cuboid = rms("paper-cuboid", "tcp");
  EXPECT_GT(tcp_cuboid, 0.0);
  EXPECT_LT(tcp_cuboid, rms("paper-cuboid", "cuboid"));
  EXPECT_LT(rms("paper-double-sided", "tcp"), rms("paper-double-sided", "double-sided"));
}

TEST_F(DemoQuick, WritesOneFusedCloudPerMethod) {
  for (const char* name :
       {"paper-cuboid_tcp", "paper-cuboid_cuboid", "paper-cuboid_truth", "paper-double-sided_tcp",
        "paper-double-sided_double-sided", "paper-double-sided_truth"}) {
    const ViewCloud cloud = ReadPly(*dir_ / "clouds" / (std::string(name) + ".ply"));
    EXPECT_EQ(cloud.view_names.size(), 6u) << name;
    EXPECT_GT(cloud.size(), 50000u) << name;
  }
}

// The rig as the bundle measured it: a rig file per dataset that `detect` reads, and its faces
// nearer the truth in rotation than the rig file's (the build error is 0.12 deg per axis).
TEST_F(DemoQuick, WritesTheRigAsBuilt) {
  for (const json& dataset : (*results_)["datasets"]) {
    const std::string name = dataset["dataset"];
    const json& rig = dataset["rig_as_built"];
    ASSERT_TRUE(rig.is_object()) << name;
    EXPECT_EQ(rig["method"], "bundle");
    EXPECT_EQ(rig["sets"], 3);
    double error_deg = 0, nominal_deg = 0;
    for (const json& board : rig["boards"]) {
      error_deg += board["error_deg"].get<double>();
      nominal_deg += board["nominal_error_deg"].get<double>();
    }
    EXPECT_GT(nominal_deg, 0.05) << name;
    EXPECT_LT(error_deg, 0.5 * nominal_deg) << name;
    const fs::path file = *dir_ / rig["file"].get<std::string>();
    EXPECT_EQ(file, *dir_ / "rigs" / (name + ".yaml"));
    ASSERT_TRUE(fs::exists(file)) << file;
    const CliResult detect = RunCli(
        {"detect",
         (*dir_ / name / (name == "paper-cuboid" ? "cuboid_2_1.bag" : "double_2_1.bag")).string(),
         "--rig", file.string(), "--json"});
    EXPECT_EQ(detect.exit_code, 0) << detect.err;
  }
  EXPECT_THAT(run_->out, HasSubstr("rig as built (bundle, 3 sets)"));
}

// Evaluated again into the same folder without the bundle, the dataset has no rig as built: the
// earlier run's rig file goes with it, and so do its exports of the bundle.
TEST_F(DemoQuick, EvaluateAgainWithoutTheBundleLeavesNoEarlierRigFile) {
  const fs::path out = *dir_ / "evaluated-twice";
  const std::string dataset = (*dir_ / "paper-cuboid").string();
  const CliResult first = RunCli({"--quiet", "evaluate", dataset, "--methods", "bundle",
                                  "--filters", "off", "--out", out.string()});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  ASSERT_TRUE(fs::exists(out / "rigs" / "paper-cuboid.yaml"));
  ASSERT_TRUE(fs::exists(out / "extrinsics" / "paper-cuboid_bundle.yaml"));
  const CliResult second = RunCli({"--quiet", "evaluate", dataset, "--methods", "tcp", "--filters",
                                   "off", "--out", out.string()});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_FALSE(fs::exists(out / "rigs" / "paper-cuboid.yaml"));
  EXPECT_FALSE(fs::exists(out / "extrinsics" / "paper-cuboid_bundle.yaml"));
  EXPECT_TRUE(fs::exists(out / "extrinsics" / "paper-cuboid_tcp.yaml"));
}

TEST_F(DemoQuick, FuseWritesTheRequestedSet) {
  const fs::path out = *dir_ / "fused.ply";
  const CliResult fuse = RunCli({"--quiet", "fuse", (*dir_ / "paper-cuboid").string(), "--method",
                                 "cuboid", "--set", "2", "--voxel", "5", "--out", out.string()});
  ASSERT_EQ(fuse.exit_code, 0) << fuse.err;
  const ViewCloud cloud = ReadPly(out);
  ASSERT_EQ(cloud.view_names.size(), 6u);
  EXPECT_EQ(cloud.view_names[0], "cuboid_0_2");
  EXPECT_GT(cloud.size(), 5000u);

  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--method", "icp"},
                                              {"--method", "tcp", "--set", "9"},
                                              {"--method", "double-sided"},
                                              {"--method", "tcp", "--voxel", "-1"}}) {
    std::vector<std::string> args = {"fuse", (*dir_ / "paper-cuboid").string(), "--out",
                                     (*dir_ / "bad.ply").string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const CliResult result = RunCli(args);
    EXPECT_EQ(result.exit_code, 2) << bad[1] << ": " << result.err;
    EXPECT_THAT(result.err, HasSubstr("error:")) << result.err;
    EXPECT_FALSE(fs::exists(*dir_ / "bad.ply"));
  }
}

// A copy of the simulated cuboid dataset (recordings hard-linked) that the test may break.
fs::path CopyDataset(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::create_directories(to);
  for (const fs::directory_entry& entry : fs::directory_iterator(from)) {
    if (entry.path().extension() == ".bag") {
      fs::create_hard_link(entry.path(), to / entry.path().filename());
    } else {
      fs::copy_file(entry.path(), to / entry.path().filename());
    }
  }
  return to;
}

TEST_F(DemoQuick, EvaluateSkipsAndListsBadViews) {
  const fs::path data = CopyDataset(*dir_ / "paper-cuboid", *dir_ / "broken");
  // Set 1: a robtarget whose second bracket group is cut short. Set 3: camera 4 missing.
  std::ofstream(data / "cuboid_1_1.txt") << "[[400.0,0.0,600.0],[1,0,0\n";
  fs::remove(data / "cuboid_4_3.bag");
  fs::remove(data / "cuboid_4_3.txt");
  const fs::path out = *dir_ / "broken_out";
  CliResult result = RunCli({"--quiet", "evaluate", data.string(), "--out", out.string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.err, HasSubstr("cuboid_1_1.txt: line 1:"));
  EXPECT_THAT(result.err, HasSubstr("set 3: incomplete: camera 4 missing"));
  std::ifstream in(out / "results.json");
  const json results = json::parse(in);
  std::map<std::string, std::string> skipped;
  for (const json& entry : results["skipped"]) skipped[entry["input"]] = entry["reason"];
  EXPECT_THAT(skipped["cuboid_1_1.bag"], HasSubstr("cuboid_1_1.txt: line 1:"));
  EXPECT_THAT(skipped["set 1"], HasSubstr("incomplete: camera 1 missing"));
  EXPECT_THAT(skipped["set 3"], HasSubstr("incomplete: camera 4 missing"));
  EXPECT_EQ(results["datasets"][0]["sets"], json::array({2}));
  EXPECT_GT(results["summary"].size(), 0u);

  // Set 2 too (a quaternion of norm 2): nothing is left to evaluate. One clear error, the
  // reasons on stderr, and no results.json.
  std::ofstream(data / "cuboid_2_2.txt") << "[[400.0,0.0,600.0],[2,0,0,0]]\n";
  const fs::path none = *dir_ / "nothing_out";
  result = RunCli({"--quiet", "evaluate", data.string(), "--out", none.string()});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_THAT(result.err, HasSubstr("cuboid_2_2.txt"));
  EXPECT_THAT(result.err, HasSubstr("norm 2.0"));
  EXPECT_THAT(result.err, HasSubstr("no complete set"));
  EXPECT_FALSE(fs::exists(none / "results.json"));
}

TEST_F(DemoQuick, EvaluateRejectsBadRequestsBeforeWritingAnything) {
  const fs::path data = *dir_ / "paper-cuboid";
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--methods", "tcp,icp"},
                                              {"--reference", "cad"},
                                              {"--filters", "maybe"},
                                              {"--labels", "nearest"},
                                              {"--methods", "double-sided"}}) {
    const fs::path out = *dir_ / "rejected";
    std::vector<std::string> args = {"evaluate", data.string(), "--out", out.string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const CliResult result = RunCli(args);
    EXPECT_EQ(result.exit_code, 2) << bad[1] << ": " << result.err;
    EXPECT_THAT(result.err, HasSubstr(bad[1].substr(bad[1].find(',') + 1)));
    EXPECT_FALSE(fs::exists(out / "results.json")) << bad[1];
  }
  const CliResult missing =
      RunCli({"evaluate", (*dir_ / "nowhere").string(), "--out", (*dir_ / "r").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("nowhere"));
}

}  // namespace
}  // namespace rgbdcal::testing
