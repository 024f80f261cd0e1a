// The demo's report.html opened by headless Chromium from disk (CTest label "browser"): no script
// or console errors, every method and the paper's values in the tables, the charts and the 3-D
// canvas drawn on a screenshot. Then the demo's exports read back by other tools' readers: the
// fused clouds through Open3D's PLY reader, the extrinsics YAML through cv::FileStorage.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "open3d/geometry/PointCloud.h"
#include "open3d/io/PointCloudIO.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/ply.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

std::string Chromium() {
  const char* override_path = std::getenv("RGBDCAL_CHROMIUM");
  return override_path ? override_path : "chromium";
}

// Headless Chromium on a file: URL with a fresh profile; no network of any kind.
CliResult RunChromium(const fs::path& profile, const std::vector<std::string>& extra,
                      const fs::path& page, const std::string& fragment = "") {
  fs::remove_all(profile);
  std::vector<std::string> args = {"120",
                                   Chromium(),
                                   "--headless",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--enable-unsafe-swiftshader",
                                   "--disable-quic",
                                   "--no-first-run",
                                   "--disable-background-networking",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--force-device-scale-factor=1",
                                   "--hide-scrollbars",
                                   "--user-data-dir=" + profile.string(),
                                   "--enable-logging=stderr",
                                   "--v=0"};
  args.insert(args.end(), extra.begin(), extra.end());
  args.push_back("file://" + fs::absolute(page).string() + fragment);
  return RunProgram("timeout", args);
}

std::string Attribute(const std::string& tag, const std::string& name) {
  const std::regex pattern(name + "=\"([^\"]*)\"");
  std::smatch match;
  return std::regex_search(tag, match, pattern) ? match[1].str() : "";
}

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
};

Rect ParseRect(const std::string& text) {
  Rect r;
  char comma;
  std::istringstream in(text);
  in >> r.x >> comma >> r.y >> comma >> r.width >> comma >> r.height;
  return r;
}

// Share of pixels in `rect` that differ from `background` by more than 24 (sum of |BGR|), and
// how many distinct (quantised) colours there are.
std::pair<double, size_t> Coverage(const cv::Mat& image, const Rect& rect, cv::Vec3b background) {
  const cv::Rect r =
      cv::Rect(rect.x, rect.y, rect.width, rect.height) & cv::Rect(0, 0, image.cols, image.rows);
  size_t different = 0;
  std::set<int> colours;
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      const int d = std::abs(p[0] - background[0]) + std::abs(p[1] - background[1]) +
                    std::abs(p[2] - background[2]);
      if (d > 24) ++different;
      colours.insert((p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3));
    }
  }
  const double area = static_cast<double>(std::max(1, r.width * r.height));
  return {static_cast<double>(different) / area, colours.size()};
}

class DemoReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("rgbdcal_report_e2e_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    demo_ = new CliResult(
        RunCli({"--quiet", "demo", "--quick", "--sets", "2", "--out", dir_->string()}));
    results_ = new json;
    std::ifstream in(*dir_ / "results.json");
    if (in) *results_ = json::parse(in);
    dom_ = new CliResult;
    shot_ = new CliResult;
    if (demo_->exit_code != 0) return;
    const fs::path page = *dir_ / "report.html";
    // Lay the page out in a window taller than the page (once more if it is not), so that the
    // screenshot holds the whole page at the rectangles the DOM reports. The DOM is taken with
    // the viewer coloured by error (the per-point path), the screenshot with the image colours.
    height_ = 9000;
    for (int attempt = 0; attempt < 2; ++attempt) {
      *dom_ = RunChromium(*dir_ / "profile",
                          {"--window-size=1400," + std::to_string(height_), "--dump-dom"}, page,
                          "#colour=error");
      const int page_height = std::atoi(Attribute(BodyTag(), "data-page-height").c_str());
      if (page_height <= height_) break;
      height_ = page_height;
    }
    *shot_ = RunChromium(*dir_ / "profile",
                         {"--window-size=1400," + std::to_string(height_),
                          "--screenshot=" + (*dir_ / "report.png").string()},
                         page);
    if (const char* keep = std::getenv("RGBDCAL_KEEP_SCREENSHOT")) {
      fs::copy_file(*dir_ / "report.png", keep, fs::copy_options::overwrite_existing);
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete demo_;
    delete results_;
    delete dom_;
    delete shot_;
  }
  void SetUp() override {
    ASSERT_EQ(demo_->exit_code, 0) << demo_->err;
    ASSERT_TRUE(results_->contains("summary"));
  }
  static std::string BodyTag() {
    const size_t body = dom_->out.find("<body");
    if (body == std::string::npos) return "";
    return dom_->out.substr(body, dom_->out.find('>', body) - body);
  }
  static std::vector<std::pair<std::string, Rect>> ChartRects() {
    std::vector<std::pair<std::string, Rect>> charts;
    const std::regex chart(
        "<div class=\"chart\" data-chart=\"([^\"]+)\"[^>]*data-rect=\"([^\"]+)\"");
    for (auto it = std::sregex_iterator(dom_->out.begin(), dom_->out.end(), chart);
         it != std::sregex_iterator(); ++it) {
      charts.push_back({(*it)[1].str(), ParseRect((*it)[2].str())});
    }
    return charts;
  }
  static fs::path* dir_;
  static CliResult* demo_;
  static json* results_;
  static CliResult* dom_;
  static CliResult* shot_;
  static int height_;
};
fs::path* DemoReport::dir_ = nullptr;
CliResult* DemoReport::demo_ = nullptr;
json* DemoReport::results_ = nullptr;
CliResult* DemoReport::dom_ = nullptr;
CliResult* DemoReport::shot_ = nullptr;
int DemoReport::height_ = 0;

TEST_F(DemoReport, DemoSaysWhereTheReportIsAndItStaysSmall) {
  EXPECT_THAT(demo_->out, HasSubstr("report: " + (*dir_ / "report.html").string()));
  EXPECT_THAT(demo_->out, HasSubstr("summary (pooled RMSE in mm"));
  EXPECT_LT(fs::file_size(*dir_ / "report.html"), 50u << 20);
}

TEST_F(DemoReport, PageRunsWithoutScriptOrConsoleErrors) {
  ASSERT_EQ(dom_->exit_code, 0) << dom_->err;
  const std::string body = BodyTag();
  EXPECT_EQ(Attribute(body, "data-status"), "ready") << body;
  EXPECT_EQ(Attribute(body, "data-errors"), "0") << body;
  EXPECT_EQ(Attribute(body, "data-viewer"), "drawn") << body;
  EXPECT_EQ(Attribute(body, "data-viewer-colour"), "error") << body;  // the demo has the truth
  // Every console message the page logs in either run, except the GPU emulation's notes.
  for (const CliResult* run : {dom_, shot_}) {
    std::istringstream log(run->err);
    std::string line;
    while (std::getline(log, line)) {
      if (line.find(":CONSOLE") == std::string::npos) continue;
      if (line.find("GL Driver Message") != std::string::npos) continue;
      ADD_FAILURE() << line;
    }
  }
}

TEST_F(DemoReport, TablesHoldEveryMethodAndThePapersValues) {
  const std::string& dom = dom_->out;
  std::set<std::string> methods;
  for (const json& row : (*results_)["summary"]) methods.insert(row["method"]);
  EXPECT_GE(methods.size(), 4u);  // tcp, cuboid, double-sided, truth at least
  for (const std::string& method : methods) {
    EXPECT_THAT(dom, HasSubstr("<td class=\"m\">" + method + "</td>")) << method;
  }
  for (const char* value : {"7.5812", "6.8093", "3.7121", "10.7500", "2.6417", "1.9651", "2.9837",
                            "1.7432", "23117", "23603"}) {
    EXPECT_THAT(dom, HasSubstr(value)) << value;
  }
  EXPECT_THAT(dom, HasSubstr("ours, mean of 2 sets"));
  EXPECT_THAT(dom, HasSubstr("ours, pooled over 2 sets"));
}

TEST_F(DemoReport, ScreenshotShowsTheChartsAndThe3dCanvasDrawn) {
  ASSERT_EQ(shot_->exit_code, 0) << shot_->err;
  const cv::Mat image = cv::imread((*dir_ / "report.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 1400);
  EXPECT_EQ(image.rows, height_);
  const std::string body = BodyTag();
  EXPECT_GE(std::atoi(Attribute(body, "data-charts").c_str()), 6) << body;
  EXPECT_EQ(std::atoi(Attribute(body, "data-corner-maps").c_str()), 3) << body;  // cuboid faces

  const auto charts = ChartRects();
  ASSERT_GE(charts.size(), 9u);
  for (const auto& [name, rect] : charts) {
    EXPECT_GT(rect.width, 100) << name;
    EXPECT_LE(rect.y + rect.height, image.rows) << name;
    const auto [covered, colours] = Coverage(image, rect, cv::Vec3b(255, 255, 255));
    EXPECT_GT(covered, 0.03) << name << " looks blank";
    EXPECT_GT(colours, 8u) << name;
  }
  const std::regex canvas("<canvas[^>]*data-rect=\"([^\"]+)\"");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(dom_->out, match, canvas));
  const Rect rect = ParseRect(match[1].str());
  EXPECT_GT(rect.width, 600);
  EXPECT_GT(rect.height, 400);
  // The viewer frames the cloud in the middle of the canvas; the overlays (the info line, the
  // camera ids) are small and mostly elsewhere.
  const Rect middle{rect.x + rect.width / 4, rect.y + rect.height / 4, rect.width / 2,
                    rect.height / 2};
  const auto [covered, colours] = Coverage(image, middle, cv::Vec3b(0x1b, 0x14, 0x10));  // BGR
  EXPECT_GT(covered, 0.10) << "the 3-D canvas looks blank";
  EXPECT_GT(colours, 200u) << "the 3-D canvas shows too few colours for a coloured cloud";
}

TEST_F(DemoReport, FusedCloudsReadBackThroughOpen3d) {
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(*dir_ / "clouds")) {
    if (entry.path().extension() != ".ply") continue;
    ++files;
    const ViewCloud ours = ReadPly(entry.path());
    open3d::geometry::PointCloud cloud;
    ASSERT_TRUE(open3d::io::ReadPointCloud(entry.path().string(), cloud)) << entry.path();
    EXPECT_GT(ours.size(), 10000u) << entry.path();
    EXPECT_EQ(cloud.points_.size(), ours.size()) << entry.path();
    ASSERT_EQ(cloud.colors_.size(), ours.size()) << entry.path();
    const size_t mid = ours.size() / 2;
    EXPECT_NEAR(cloud.points_[mid].x(), ours.points_m[mid].x(), 1e-6);
    EXPECT_NEAR(cloud.colors_[mid].y() * 255, ours.colors_rgb[mid][1], 1e-3);
  }
  size_t methods = 0;  // the demo fuses the first set by every method it evaluated
  for (const json& dataset : (*results_)["datasets"])
    methods += dataset["config"]["methods"].size();
  EXPECT_GE(methods, 6u);
  EXPECT_EQ(files, methods);
}

TEST_F(DemoReport, ExtrinsicsYamlReadsBackThroughFileStorage) {
  // Every method's camera poses of every set, from results.json.
  std::map<std::tuple<std::string, std::string, int>, std::vector<Rigid3d>> poses;
  for (const json& p : (*results_)["poses"]) {
    const auto t = p["translation_m"].get<std::vector<double>>();
    const auto q = p["rotation_xyzw"].get<std::vector<double>>();
    poses[{p["dataset"], p["method"], p["camera"]}].push_back(
        Rigid3d::FromQuaternionXyzw(q[0], q[1], q[2], q[3], Eigen::Vector3d(t[0], t[1], t[2])));
  }
  ASSERT_FALSE(poses.empty());
  size_t checked = 0;
  for (const auto& [key, sets] : poses) {
    const auto& [dataset, method, camera] = key;
    const fs::path file = *dir_ / "extrinsics" / (dataset + "_" + method + ".yaml");
    cv::FileStorage storage(file.string(), cv::FileStorage::READ);
    ASSERT_TRUE(storage.isOpened()) << file;
    cv::Mat m;
    storage["base_from_cam_" + std::to_string(camera)] >> m;
    ASSERT_EQ(m.rows, 4) << file;
    ASSERT_EQ(m.type(), CV_64F);
    Eigen::Matrix4d matrix;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) matrix(r, c) = m.at<double>(r, c);
    }
    const Rigid3d mean = Rigid3d::FromMatrix(matrix, 1e-9);
    // The mean of two sets lies between them: within each set's distance of the other.
    const double apart = TranslationDistance(sets.front(), sets.back());
    for (const Rigid3d& pose : sets) {
      EXPECT_LE(TranslationDistance(mean, pose), apart / 2 + 1e-9) << file << " cam " << camera;
      EXPECT_LT(RotationDistanceRad(mean, pose), DegToRad(0.5)) << file << " cam " << camera;
    }
    EXPECT_EQ(static_cast<int>(storage["sets_" + std::to_string(camera)]),
              static_cast<int>(sets.size()));
    ++checked;
  }
  EXPECT_GE(checked, 2u * 4u * 6u);  // two datasets, tcp, the rig, truth and more, six cameras
}

}  // namespace
}  // namespace rgbdcal::testing
