#include "rgbdcal/report/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "rgbdcal/io/ply.h"
#include "rgbdcal/report/assets.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

json Row(const std::string& dataset, const std::string& method, const std::string& reference,
         const std::string& filters, const std::string& aggregation, double rmse) {
  return {{"dataset", dataset},         {"method", method},
          {"reference", reference},     {"filters", filters},
          {"aggregation", aggregation}, {"mae_mm", rmse * 0.8},
          {"mse_mm2", rmse * rmse},     {"rmse_mm", rmse},
          {"median_mm", rmse * 0.7},    {"p95_mm", rmse * 1.9},
          {"max_mm", rmse * 4},         {"pairs", 1234}};
}

// A results.json as evaluate writes it, for two sets of the cuboid, with a method the paper does
// not have ("icp-point-to-plane"): the report must not need to know method names.
json SmallResults() {
  json summary = json::array(), statistics = json::array(), poses = json::array();
  const std::vector<std::string> methods = {"tcp", "cuboid", "icp-point-to-plane", "truth"};
  for (size_t m = 0; m < methods.size(); ++m) {
    for (const char* reference : {"paper", "truth"}) {
      for (const char* filters : {"off", "on"}) {
        const double base = 1.0 + 0.25 * static_cast<double>(m);
        summary.push_back(Row("paper-cuboid", methods[m], reference, filters, "pooled", base));
        summary.push_back(
            Row("paper-cuboid", methods[m], reference, filters, "mean_of_sets", base + 0.01));
        for (int set : {1, 2}) {
          json row = Row("", methods[m], reference, filters, "", base + 0.1 * set);
          row.erase("dataset");
          row.erase("aggregation");
          row["set"] = set;
          statistics.push_back(row);
        }
        for (int camera : {0, 1}) {
          json row = Row("", methods[m], reference, filters, "pooled", base + 0.2 * camera);
          row.erase("dataset");
          row["camera"] = camera;
          statistics.push_back(row);
        }
      }
    }
    for (int set : {1, 2}) {
      for (int camera : {0, 1}) {
        poses.push_back({{"dataset", "paper-cuboid"},
                         {"set", set},
                         {"camera", camera},
                         {"method", methods[m]},
                         {"translation_m", {0.1 * camera, 0.5, 1.0 + 0.001 * m}},
                         {"rotation_xyzw", {0, 0, 0, 1}}});
      }
    }
  }
  json views = json::array();
  for (int set : {1, 2}) {
    for (int camera : {0, 1}) {
      views.push_back({{"take", set},
                       {"camera", camera},
                       {"file", "cuboid_" + std::to_string(camera) + "_" + std::to_string(set)},
                       {"board", "front"},
                       {"markers_found", 60},
                       {"pnp_found", true},
                       {"corners_with_depth_filters_off", 230},
                       {"corners_without_depth_filters_off", 17 + camera},
                       {"corners_with_depth_filters_on", 240},
                       {"corners_without_depth_filters_on", 7 + camera}});
    }
  }
  json dataset = {{"dataset", "paper-cuboid"},
                  {"rig_method", "cuboid"},
                  {"sets", {1, 2}},
                  {"timings_ms", {{"read", 1500.0}, {"detect", 800.0}, {"wall", 1900.0}}},
                  {"views", views},
                  {"statistics", statistics},
                  {"boards",
                   {{{"name", "front"},
                     {"width_mm", 280.0},
                     {"height_mm", 180.0},
                     {"squares", {14, 9}},
                     {"square_mm", 20.0},
                     {"labels", {0, 1, 2, 3}},
                     {"x_mm", {22, 38, 38, 22}},
                     {"y_mm", {2, 2, 18, 18}}}}},
                  {"corner_errors",
                   {{{"method", "tcp"},
                     {"reference", "truth"},
                     {"filters", "on"},
                     {"board", "front"},
                     {"labels", {0, 1, 3}},
                     {"pairs", {4, 4, 2}},
                     {"mean_mm", {1.0, 2.0, 3.0}},
                     {"rmse_mm", {1.1, 2.1, 3.1}}}}},
                  {"distributions",
                   {{{"method", "tcp"},
                     {"reference", "truth"},
                     {"filters", "on"},
                     {"quantiles_mm", {0.1, 0.5, 2.0}},
                     {"histogram", {{"bin_mm", 0.25}, {"counts", {1, 5, 2}}, {"overflow", 0}}}}}},
                  {"inputs", {{{"file", "x.bag"}, {"bytes", 10}, {"hash", "xxh64:0"}}}}};
  return {
      {"tool", {{"name", "rgbdcal"}, {"version", "0.1.0"}}},
      {"summary", summary},
      {"pose_errors",
       {{{"dataset", "paper-cuboid"},
         {"set", 1},
         {"camera", 1},
         {"method", "tcp"},
         {"filters", "off"},
         {"rotation_deg", 0.0123},
         {"translation_mm", 0.456}}}},
      {"poses", poses},
      {"skipped", {{{"dataset", "paper-cuboid"}, {"input", "set 3"}, {"reason", "incomplete"}}}},
      {"datasets", {dataset}}};
}

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rgbdcal_report_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(Report, TablesHoldEveryMethodAndThePapersValues) {
  const std::string html = RenderReportHtml(SmallResults());
  for (const char* method : {"tcp", "cuboid", "icp-point-to-plane", "truth"}) {
    EXPECT_THAT(html, HasSubstr("<td class=m>" + std::string(method) + "</td>")) << method;
  }
  // The paper's Tables 1-3 for the cuboid rig, as published (mm).
  for (const char* value : {"7.5812", "6.8093", "3.7121", "1.1081", "2.6417", "1.9651", "2.9837",
                            "1.7432", "0.0086994", "0.0031597"}) {
    EXPECT_THAT(html, HasSubstr(value)) << value;
  }
  EXPECT_THAT(html, HasSubstr("ours, mean of 2 sets"));
  EXPECT_THAT(html, HasSubstr("ours, pooled over 2 sets"));
  EXPECT_THAT(html, HasSubstr("not published"));  // icp, truth
  // The double-sided row of Table 1 belongs to the double-sided rig, not this dataset.
  EXPECT_THAT(html, Not(HasSubstr("10.7500")));
  // Per-view corners without depth, totals per camera: cam 0 17+17 / 7+7, cam 1 18+18 / 8+8.
  EXPECT_THAT(html, HasSubstr("<td>34 / 14</td><td>36 / 16</td>"));
  EXPECT_THAT(html, HasSubstr("<td>0.456</td>"));  // pose error table, mm
  EXPECT_THAT(html, HasSubstr("incomplete"));
}

// report.md holds the same figures as the page, as Markdown table rows.
TEST(Report, MarkdownHoldsEverySummaryRowPoseErrorsAndThePaper) {
  json results = SmallResults();
  results["datasets"][0]["warnings"] = {"camera 5 (the rig's view of back) has no recording"};
  results["datasets"][0]["pose_failures"] = {{{"set", 2},
                                              {"camera", 1},
                                              {"method", "tcp"},
                                              {"file", "cuboid_1_2.bag"},
                                              {"reason", "no robot pose"}}};
  results["datasets"][0]["rig_as_built"] = {{"method", "bundle"},
                                            {"sets", 2},
                                            {"file", "rigs/paper-cuboid.yaml"},
                                            {"boards",
                                             {{{"board", "front"},
                                               {"moved_mm", 0.0},
                                               {"moved_deg", 0.0},
                                               {"spread_mm", 0.0},
                                               {"spread_deg", 0.0}},
                                              {{"board", "top"},
                                               {"moved_mm", 0.25},
                                               {"moved_deg", 0.125},
                                               {"spread_mm", 0.5},
                                               {"spread_deg", 0.0625},
                                               {"error_mm", 0.75},
                                               {"error_deg", 0.03125},
                                               {"nominal_error_mm", 1.5},
                                               {"nominal_error_deg", 0.25}}}}};
  const std::string md = RenderReportMarkdown(results);
  EXPECT_THAT(md, HasSubstr("### The rig as built (`bundle`, 2 sets; `rigs/paper-cuboid.yaml`)"));
  EXPECT_THAT(md, HasSubstr("| front | 0.000 | 0.0000 | 0.000 | 0.0000 | - | - | - | - |\n"));
  EXPECT_THAT(md, HasSubstr("| top | 0.250 | 0.1250 | 0.500 | 0.0625 | 0.750 | 0.0312 | 1.500 | "
                            "0.2500 |\n"));
  const std::string html = RenderReportHtml(results);
  EXPECT_THAT(html, HasSubstr("<section id=rig-as-built>"));
  EXPECT_THAT(html, HasSubstr("<td class=m>top</td><td>0.250</td><td>0.1250</td>"));
  EXPECT_THAT(RenderReportHtml(SmallResults()), Not(HasSubstr("<section id=rig-as-built>")));
  // Each camera's colour intrinsics, as bundle-sets-intrinsics estimated them; a malformed entry
  // is shown as unknown, not a crash.
  const json pinhole = {{"fx", 921.25}, {"fy", 920.5}, {"cx", 642.75}, {"cy", 360.5}};
  results["datasets"][0]["color_intrinsics"] = {
      {{"method", "bundle-sets-intrinsics"},
       {"camera", 3},
       {"estimated", pinhole},
       {"recorded", {{"fx", 924.25}, {"fy", 920.75}, {"cx", 642.0}, {"cy", 360.5}}},
       {"std_px", {{"fx", 0.25}, {"fy", 0.25}, {"cx", 0.125}, {"cy", 0.375}}},
       {"mahalanobis", 80.5},
       {"p_value", 0.0},
       {"truth_error_px", {{"fx", 0.5}, {"fy", -0.25}, {"cx", 0}, {"cy", 0}}},
       {"recorded_truth_error_px", {{"fx", 2.92}, {"fy", 0.5}, {"cx", -0.65}, {"cy", 0}}}},
      {{"method", "bundle-sets-intrinsics"}, {"camera", "four"}, {"mahalanobis", nullptr}}};
  const std::string with_intrinsics = RenderReportHtml(results);
  EXPECT_THAT(with_intrinsics, HasSubstr("<section id=color-intrinsics>"));
  EXPECT_THAT(with_intrinsics,
              HasSubstr("<td class=m>3</td><td>921.25 &plusmn; 0.25</td><td>920.50 &plusmn; "
                        "0.25</td><td>642.75 &plusmn; 0.12</td><td>360.50 &plusmn; 0.38</td>"
                        "<td>924.25, 920.75, 642.00, 360.50</td><td>80.5</td><td>0</td><td>up "
                        "to 0.50</td><td>up to 2.92</td>"));
  EXPECT_THAT(RenderReportMarkdown(results),
              HasSubstr("| 3 | 921.25 +- 0.25 | 920.50 +- 0.25 | 642.75 +- 0.12 | 360.50 +- 0.38 "
                        "| 924.25, 920.75, 642.00, 360.50 | 80.5 | 0 |\n"));
  EXPECT_THAT(RenderReportMarkdown(results), HasSubstr("| -1 | &mdash; +- &mdash;"));
  // Which method to trust: the expected errors, and the actual ones when there is truth.
  results["datasets"][0]["accuracy"] = {{{"method", "bundle"},
                                         {"views", 12},
                                         {"predicted_board_rms_mm", 0.25},
                                         {"actual_board_rms_mm", 0.5}},
                                        {{"method", "tcp"},
                                         {"views", 12},
                                         {"predicted_board_rms_mm", 0.75},
                                         {"actual_board_rms_mm", 0.625}}};
  const std::string trust_md = RenderReportMarkdown(results);
  EXPECT_THAT(trust_md, HasSubstr("### Which method to trust"));
  EXPECT_THAT(trust_md,
              HasSubstr("| bundle | 12 | 0.250 | 0.500 |\n| tcp | 12 | 0.750 | 0.625 |\n"));
  EXPECT_THAT(RenderReportHtml(results),
              HasSubstr("<td class=m>bundle</td><td>12</td><td>0.250</td><td>0.500</td>"));
  EXPECT_THAT(RenderReportHtml(SmallResults()), Not(HasSubstr("<section id=trust>")));
  EXPECT_EQ(md.rfind("# rgbdcal results\n", 0), 0u);
  EXPECT_THAT(md, HasSubstr("\n## paper-cuboid\n\n2 sets, rig method `cuboid`."));
  // cuboid (the second method: base 1.25) against the truth, filters on, pooled.
  EXPECT_THAT(md, HasSubstr("| cuboid | truth | pooled | 1.000 | 1.562 | **1.250** | 0.875 | "
                            "2.375 | 1234 |\n"));
  EXPECT_THAT(md, HasSubstr("| icp-point-to-plane | paper | mean_of_sets | "));
  EXPECT_THAT(md, HasSubstr("| tcp | 1 | 0.0123 | 0.456 | 0.000 |\n"));
  // Table 2 (unfiltered) tcp: 0.8734 / 1.9651 / 23117 published; ours mean of sets 1.01.
  EXPECT_THAT(md, HasSubstr("| 2 | tcp | 0.8734 | 1.9651 | 23117 | 0.808 | 1.010 | 1234 |\n"));
  EXPECT_THAT(md, HasSubstr("- skipped `set 3`: incomplete\n"));
  EXPECT_THAT(md, HasSubstr("- warning: camera 5 (the rig's view of back) has no recording\n"));
  EXPECT_THAT(md, HasSubstr("- `tcp` placed no pose for `cuboid_1_2.bag`: no robot pose\n"));
}

TEST(Report, PageIsOneDocumentWithTheDataEmbeddedAndNoNetwork) {
  const std::string html = RenderReportHtml(SmallResults());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_THAT(html, HasSubstr("id=rgbdcal-data>"));
  EXPECT_THAT(html, HasSubstr(std::string(ReportAsset("charts.js")).substr(0, 200)));
  EXPECT_EQ(html.find("xxh64:0"), std::string::npos);  // the input hashes are not on the page
  // Nothing to fetch: no URL but the SVG namespace (a name, never loaded).
  const std::string without_namespace =
      std::regex_replace(html, std::regex("http://www\\.w3\\.org/2000/svg"), "");
  EXPECT_EQ(without_namespace.find("http://"), std::string::npos);
  EXPECT_EQ(without_namespace.find("https://"), std::string::npos);
  EXPECT_EQ(without_namespace.find("src="), std::string::npos);
  EXPECT_NE(html.find("3-D viewer unavailable"), std::string::npos);
}

TEST(Report, DataCannotCloseItsScriptElement) {
  json results = SmallResults();
  results["skipped"][0]["reason"] = "</script><script>alert(1)</script>";
  const std::string html = RenderReportHtml(results);
  EXPECT_THAT(html, Not(HasSubstr("</script><script>alert")));
  EXPECT_THAT(html, HasSubstr("&lt;/script&gt;"));  // the table cell
  EXPECT_THAT(html, HasSubstr("<\\/script>"));      // the JSON
}

TEST(Report, Base64MatchesRfc4648Vectors) {
  const auto encode = [](const std::string& text) {
    return Base64Encode(std::vector<uint8_t>(text.begin(), text.end()));
  };
  EXPECT_EQ(encode(""), "");
  EXPECT_EQ(encode("f"), "Zg==");
  EXPECT_EQ(encode("fo"), "Zm8=");
  EXPECT_EQ(encode("foo"), "Zm9v");
  EXPECT_EQ(encode("foob"), "Zm9vYg==");
  EXPECT_EQ(encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64Encode({0xff, 0xfe, 0x00}), "//4A");
}

TEST(Report, WritesThePageWithDecimatedCloudsExportsAndHandEye) {
  const fs::path dir = TempDir("write");
  json results = SmallResults();
  { std::ofstream(dir / "results.json") << results.dump(); }
  // A 5000-point cloud of set 1 placed by tcp; the truth's poses differ by 1 mm in z.
  ViewCloud cloud;
  cloud.view_names = {"cuboid_0_1", "cuboid_1_1"};
  for (int i = 0; i < 5000; ++i) {
    cloud.points_m.push_back(Eigen::Vector3f(0.001f * (i % 100), 0.001f * (i / 100), 1.0f));
    cloud.colors_rgb.push_back({10, 20, 30});
    cloud.view.push_back(i % 2);
  }
  fs::create_directories(dir / "clouds");
  WritePly(dir / "clouds" / "paper-cuboid_tcp.ply", cloud);
  WritePly(dir / "clouds" / "other-dataset_tcp.ply", cloud);  // not in the results: ignored
  std::ofstream(dir / "handeye.json") << json{
      {"configuration", "eye-in-hand"},
      {"poses", 30},
      {"methods",
       {{"horaud",
         {{"success", true},
          {"time_ms", 0.5},
          {"tcp_from_cam", {{1, 0, 0, 0.01}, {0, 1, 0, 0.02}, {0, 0, 1, 0.03}, {0, 0, 0, 1}}},
          {"residuals", {{"translation_rms_mm", 0.25}, {"rotation_rms_deg", 0.01}}}}},
        {"tsai", {{"success", false}, {"message", "degenerate"}, {"time_ms", 0.1}}},
        {"refined",
         {{"success", true},
          {"translation_std_mm", {0.063, 0.091, 0.063}},
          {"rotation_std_deg", {0.0054, 0.0066, 0.0056}},
          {"color_intrinsics",
           {{"fx", 921.43},
            {"fy", 920.24},
            {"cx", 642.7},
            {"cy", 360.71},
            {"model", "inverse_brown_conrady"},
            {"coeffs", {0.0505, -0.1063, 0.00001, 0.00002, 0}}}},
          {"color_distortion_std",
           {{"k1", 0.00056}, {"k2", 0.0073}, {"p1", 0.00004}, {"p2", 0.00005}, {"k3", 0}}},
          {"lens_difference_px", 9.5},
          {"color_intrinsics_std_px", {{"fx", 0.07}, {"fy", 0.07}, {"cx", 0.03}, {"cy", 0.04}}},
          {"recorded_color_intrinsics",
           {{"fx", 915.99}, {"fy", 925.54}, {"cx", 640.15}, {"cy", 361.66}}}}}}},
      {"spread", {{"rotation_deg", 0.002}, {"translation_mm", 0.3}}},
      {"warnings", {"few poses"}}}.dump();

  // A stand-in for Debian's three.js so the viewer is embedded (the page is not run here).
  const fs::path js = dir / "js";
  fs::create_directories(js / "three" / "examples" / "js" / "controls");
  std::ofstream(js / "three" / "three.min.js") << "var THREE = {}; // a </script> in a comment";
  std::ofstream(js / "three" / "examples" / "js" / "controls" / "OrbitControls.js") << "// orbit";

  ReportOptions options;
  options.javascript_dir = js;
  options.max_points_per_cloud = 1000;
  options.progress.enabled = false;
  const ReportSummary summary = WriteReport(dir, options);
  EXPECT_TRUE(summary.viewer);
  EXPECT_TRUE(summary.handeye);
  ASSERT_EQ(summary.clouds.size(), 1u);
  EXPECT_EQ(summary.clouds[0].points_in_file, 5000u);
  EXPECT_EQ(summary.clouds[0].points_embedded, 1000u);
  EXPECT_TRUE(summary.clouds[0].has_error);
  EXPECT_EQ(summary.html, dir / "report.html");
  EXPECT_EQ(summary.markdown, dir / "report.md");
  {
    std::ifstream md(dir / "report.md");
    EXPECT_THAT(std::string(std::istreambuf_iterator<char>(md), {}),
                HasSubstr("# rgbdcal results"));
  }

  std::ifstream in(dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(summary.bytes, html.size());
  EXPECT_THAT(html, HasSubstr("a <\\/script> in a comment"));
  EXPECT_THAT(html, Not(HasSubstr("3-D viewer unavailable")));
  // 1000 points * 12 bytes = 12000 bytes = 16000 base64 characters.
  // (Found by hand, not by std::regex: libstdc++'s matcher recurses once per character of a
  // repeated group and overflows the stack on a blob this long under AddressSanitizer.)
  const std::string open = "id=cloud-0>";
  const size_t begin = html.find(open);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = html.find("</script>", begin);
  ASSERT_NE(end, std::string::npos);
  const std::string blob = html.substr(begin + open.size(), end - begin - open.size());
  EXPECT_EQ(blob.size(), 16000u);
  EXPECT_EQ(
      blob.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="),
      std::string::npos);
  EXPECT_THAT(html, HasSubstr("\"has_error\":true"));
  // The truth's placement is 0.003 mm higher in z for the tcp poses of SmallResults (1 mm * m).
  EXPECT_THAT(html, HasSubstr("horaud"));
  EXPECT_THAT(html, HasSubstr("failed: degenerate"));
  EXPECT_THAT(html, HasSubstr("<td>[10.000 20.000 30.000]</td><td>0.0000</td>"));  // horaud
  EXPECT_THAT(html, HasSubstr("<td>0.063 0.091 0.063</td><td>0.0054 0.0066 0.0056</td>"));
  EXPECT_THAT(html, HasSubstr("<p>Lens (inverse_brown_conrady): k1 0.05050 &plusmn; 0.00056, k2 "
                              "-0.10630 &plusmn; 0.00730, p1 0.00001 &plusmn; 0.00004, p2 0.00002 "
                              "&plusmn; 0.00005, k3 0.00000 (held); up to 9.50 px from the "
                              "recordings' lens.</p>"));
  EXPECT_THAT(html, HasSubstr("estimated them (px): fx 921.43 &plusmn; 0.07 (recorded 915.99), fy "
                              "920.24 &plusmn; 0.07 (recorded 925.54), cx 642.70"));
  EXPECT_THAT(html, HasSubstr("cy 360.71 &plusmn; 0.04 (recorded 361.66).</p>"));
  EXPECT_THAT(html, HasSubstr("warning: few poses"));
  EXPECT_THAT(html, HasSubstr("extrinsics/paper-cuboid_tcp.yaml"));
  EXPECT_TRUE(fs::exists(dir / "extrinsics" / "paper-cuboid_truth.urdf"));
  EXPECT_EQ(summary.exports.size(), 16u);  // 4 methods x 4 files

  const std::string text = FormatRunSummary(results, summary);
  EXPECT_THAT(text, HasSubstr("paper-cuboid: 2 sets, 1 inputs skipped, depth filtered"));
  EXPECT_THAT(text, HasSubstr("vs truth  tcp 1.00 | cuboid 1.25 | icp-point-to-plane 1.50 | "
                              "truth 1.75"));
  EXPECT_THAT(text, HasSubstr("pose    tcp 0.46 mm 0.012 deg"));
  fs::remove_all(dir);
}

// A method that placed no view has no statistics (null, pairs 0): it is shown without numbers
// and not ranked, where a 0 would have ranked it first.
TEST(Report, AMethodWithoutPairsIsNotRanked) {
  const fs::path dir = TempDir("nopairs");
  json results = SmallResults();
  for (json& row : results["summary"]) {
    if (row["method"] != "cuboid") continue;
    for (const char* key : {"mae_mm", "mse_mm2", "rmse_mm", "median_mm", "p95_mm", "max_mm"}) {
      row[key] = nullptr;
    }
    row["pairs"] = 0;
  }
  std::ofstream(dir / "results.json") << results.dump();
  ReportOptions options;
  options.progress.enabled = false;
  const ReportSummary summary = WriteReport(dir, options);
  const std::string text = FormatRunSummary(results, summary);
  EXPECT_THAT(text, HasSubstr("vs truth  tcp 1.00 | icp-point-to-plane 1.50 | truth 1.75\n"));
  EXPECT_THAT(text, Not(HasSubstr("cuboid 0.00")));
  std::ifstream in(summary.html);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(html, HasSubstr("<span class=m>tcp</span> 1.00 mm &middot; <span "
                              "class=m>icp-point-to-plane</span>"));
  fs::remove_all(dir);
}

// An expectation the data refute (evaluate's why_not_ranked) is shown but not ranked, nor named
// to trust, grouped by why; results.json from before `ranked` rank every entry.
TEST(Report, AnExpectationTheDataRefuteIsNotTrusted) {
  const fs::path dir = TempDir("refuted");
  json results = SmallResults();
  const std::string intrinsics =
      "they hold the recorded colour intrinsics of cameras 0, 2, which their corners refute";
  results["datasets"][0]["accuracy"] = {
      {{"method", "bundle-sets-intrinsics"},
       {"views", 30},
       {"predicted_board_rms_mm", 1.5},
       {"ranked", true},
       {"actual_board_rms_mm", 0.75}},
      {{"method", "bundle-sets"},
       {"views", 30},
       {"predicted_board_rms_mm", 0.25},
       {"ranked", false},
       {"why_not_ranked", intrinsics + "; their model does not fit the data"},
       {"actual_board_rms_mm", 2.75}},
      {{"method", "cuboid"},
       {"views", 30},
       {"predicted_board_rms_mm", 1.0},
       {"ranked", false},
       {"why_not_ranked", intrinsics},
       {"actual_board_rms_mm", 3.0}},
      {{"method", "bundle"},
       {"views", 30},
       {"predicted_board_rms_mm", 1.25},
       {"ranked", false},
       {"why_not_ranked", intrinsics},
       {"actual_board_rms_mm", 3.0}}};
  std::ofstream(dir / "results.json") << results.dump();
  ReportOptions options;
  options.progress.enabled = false;
  const ReportSummary summary = WriteReport(dir, options);
  const std::string text = FormatRunSummary(results, summary);
  EXPECT_THAT(text, HasSubstr("no truth needed) bundle-sets-intrinsics 1.50\n      -> trust "
                              "bundle-sets-intrinsics\n      not ranked (" +
                              intrinsics +
                              "; their model does not fit the data): bundle-sets 0.25\n      not "
                              "ranked (" +
                              intrinsics + "): cuboid 1.00 | bundle 1.25\n"));
  const std::string md = RenderReportMarkdown(results);
  EXPECT_THAT(md, HasSubstr("| bundle-sets-intrinsics | 30 | 1.500 | 0.750 |\n| bundle-sets (not "
                            "ranked) | 30 | 0.250 | 2.750 |\n"));
  EXPECT_THAT(md, HasSubstr("\nNot ranked: cuboid and bundle, as " + intrinsics + ".\n"));
  const std::string html = RenderReportHtml(results);
  EXPECT_THAT(html, HasSubstr("<td class=m>bundle-sets (not ranked)</td><td>30</td><td>0.250"));
  EXPECT_THAT(html, HasSubstr("<p class=note>Not ranked: bundle-sets, as " + intrinsics +
                              "; their model does not fit the data.</p>"));
  // Nothing ranked: nothing to trust by its expectation.
  results["datasets"][0]["accuracy"][0]["ranked"] = false;
  EXPECT_THAT(FormatRunSummary(results, summary),
              HasSubstr("no truth needed)\n      -> trust none by the expected errors: the data "
                        "refute them all"));
  // An entry from before `ranked` (or a malformed one) is ranked; one without a reason says so.
  results["datasets"][0]["accuracy"][0]["ranked"] = "yes";
  results["datasets"][0]["accuracy"][2].erase("ranked");
  results["datasets"][0]["accuracy"][3].erase("why_not_ranked");
  EXPECT_THAT(FormatRunSummary(results, summary),
              HasSubstr("no truth needed) cuboid 1.00 | bundle-sets-intrinsics 1.50\n      -> "
                        "trust cuboid\n"));
  EXPECT_THAT(FormatRunSummary(results, summary),
              HasSubstr("not ranked (its expected error leaves out an error the data show): "
                        "bundle 1.25\n"));
  fs::remove_all(dir);
}

// Each bundle's model fits, one row per method; an untested or malformed fit is left out.
TEST(Report, ModelFitsOneRowPerMethod) {
  json results = SmallResults();
  const auto fit = [](int set, double chi2, double p, bool refuted, json pulled) {
    return json{{"set", set},
                {"method", "bundle"},
                {"tested", true},
                {"chi2", chi2},
                {"dof", 30},
                {"p_value", p},
                {"reprojection_rms_px", refuted ? 0.5 : 0.125},
                {"views_rms_px", 0.125},
                {"refuted", refuted},
                {"pulled", pulled}};
  };
  results["datasets"][0]["model_fits"] = {
      fit(1, 30, 0.5, false, json::array()), fit(2, 450, 1e-9, true, {"hand_eye", "<robot>"}),
      fit(3, 60, 0.001, false, json::array()),
      json{{"set", 1}, {"method", "bundle-depth"}, {"tested", false}},
      json{{"method", 7}, {"tested", "yes"}}};
  const std::string md = RenderReportMarkdown(results);
  EXPECT_THAT(md, HasSubstr("### Whether the bundles' models fit"));
  EXPECT_THAT(md, HasSubstr("| bundle | 3 | 1 | 1.00-15.00 | 1e-09 | 0.125 / 0.125 | <robot>, "
                            "hand_eye |\n"));
  EXPECT_THAT(md, Not(HasSubstr("| bundle-depth |")));
  const std::string html = RenderReportHtml(results);
  EXPECT_THAT(html, HasSubstr("<section id=model-fit>"));
  EXPECT_THAT(html, HasSubstr("<td class=m>bundle</td><td>3</td><td>1</td><td>1.00-15.00</td>"
                              "<td>1e-09</td><td>0.125 / 0.125</td><td>&lt;robot&gt;, "
                              "hand_eye</td>"));
  EXPECT_THAT(RenderReportHtml(SmallResults()), Not(HasSubstr("<section id=model-fit>")));
}

TEST(Report, WithoutThreeJsThePageSaysWhatIsMissing) {
  const fs::path dir = TempDir("nothree");
  std::ofstream(dir / "results.json") << SmallResults().dump();
  ReportOptions options;
  options.javascript_dir = dir / "nowhere";
  options.progress.enabled = false;
  const ReportSummary summary = WriteReport(dir, options);
  EXPECT_FALSE(summary.viewer);
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_THAT(summary.warnings[0], HasSubstr("libjs-three"));
  fs::remove_all(dir);
}

TEST(Report, BadResultsAreInputErrorsNamingTheFile) {
  const fs::path dir = TempDir("bad");
  ReportOptions options;
  options.progress.enabled = false;
  EXPECT_THROW(WriteReport(dir, options), InputError);  // no results.json
  std::ofstream(dir / "results.json") << "{\"summary\": [";
  try {
    WriteReport(dir, options);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("results.json"));
  }
  std::ofstream(dir / "results.json") << "{\"other\": 1}";
  EXPECT_THROW(WriteReport(dir, options), InputError);
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "report.md"));
  // A folder where the file belongs: named as such, not a stream error.
  fs::remove(dir / "results.json");
  fs::create_directory(dir / "results.json");
  try {
    WriteReport(dir, options);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("results.json: is a folder"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal
