// rgbdcal detect IMAGE|FILE.bag|FOLDER --rig FILE: find a rig's ChArUco boards in one view and
// say, for each board, whether and where it is, and if not, why not.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <regex>

#include "commands.h"
#include "rgbdcal/io/dataset.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/target/annotate.h"
#include "rgbdcal/target/rig_io.h"
#include "rgbdcal/target/view.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// What one input gives: a colour image, maybe intrinsics, maybe depth aligned to colour.
struct ViewInput {
  ColorImage color;
  std::optional<Intrinsics> intrinsics;
  std::optional<DepthImage> depth_in_color;
  std::optional<size_t> frame;
  std::string depth_note;             // why depth is not used, if it is not
  std::vector<std::string> warnings;  // the recording's reader's
};

bool IsRgbdSource(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return true;
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".bag" || extension == ".mcap" || extension == ".db3" || extension == ".mkv";
}

ViewInput ReadInput(const fs::path& path, size_t frame) {
  ViewInput input;
  if (IsRgbdSource(path)) {
    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(path);
    if (frame >= source->NumFrames()) {
      throw InputError(path, "has " + std::to_string(source->NumFrames()) + " framesets; --frame " +
                                 std::to_string(frame) + " is out of range");
    }
    RgbdFrame rgbd = source->ReadFrame(frame);
    input.warnings = source->warnings();
    input.frame = frame;
    input.color = rgbd.color;
    input.intrinsics = source->geometry().color_intrinsics;
    if (source->geometry().depth_aligned_to_color) {
      input.depth_in_color = rgbd.depth;
    } else {
      input.depth_note =
          "depth is not aligned to colour (export with --align for 3-D corners and RGB-D poses)";
    }
    return input;
  }
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "does not exist");
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw InputError(path, "cannot be read as an image (PNG, JPEG, ...)");
  cv::cvtColor(bgr, input.color.data, cv::COLOR_BGR2RGB);
  return input;
}

// The <cam> of a dataset's <prefix>_<cam>_<take>.bag (or ROS 2 recording: folder, .mcap, .db3; or
// an Azure Kinect's .mkv).
std::optional<int> ViewFromFileName(const fs::path& path) {
  static const std::regex pattern(R"(^.+_(\d{1,3})_\d+(\.bag|\.mcap|\.db3|\.mkv)?$)");
  std::smatch match;
  const std::string name = path.filename().string();
  if (std::regex_match(name, match, pattern)) return std::stoi(match[1].str());
  return std::nullopt;
}

json Matrix(const Rigid3d& transform) {
  const Eigen::Matrix4d m = transform.ToMatrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

json ViewJson(const ViewResult& view, const RigSpec& rig, const ViewInput& input,
              const std::string& path, std::optional<int> camera, const std::string& view_source) {
  json markers = json::array();
  for (const MarkerDetection& m : view.detection.markers) {
    json corners = json::array();
    for (const Eigen::Vector2d& c : m.corners) corners.push_back(Point(c));
    markers.push_back({{"id", m.id},
                       {"board", m.board >= 0 ? json(rig.boards[m.board].name) : json(nullptr)},
                       {"corners", corners}});
  }
  json inconsistent = json::array();
  for (const MarkerDetection& m : view.detection.inconsistent_markers) {
    json corners = json::array();
    for (const Eigen::Vector2d& c : m.corners) corners.push_back(Point(c));
    inconsistent.push_back(
        {{"id", m.id}, {"board", rig.boards[m.board].name}, {"corners", corners}});
  }
  json charuco = json::array();
  for (const CharucoCornerDetection& c : view.detection.charuco_corners) {
    charuco.push_back({{"id", c.id}, {"board", rig.boards[c.board].name}, {"uv", Point(c.pixel)}});
  }
  json boards = json::array();
  for (const BoardViewResult& b : view.boards) {
    const BoardDetectionStats& stats = view.detection.summary.boards[b.board];
    const bool pose = b.has_pnp && b.pnp.summary.success;
    json diagnostics = {{"considered", b.considered},
                        {"markers_found", b.markers_found},
                        {"markers_expected", b.markers_expected},
                        {"markers_recovered", stats.markers_recovered},
                        {"markers_sharpened", stats.markers_sharpened},
                        {"markers_inconsistent", stats.markers_inconsistent},
                        {"charuco_corners", b.charuco_corners},
                        {"charuco_expected", b.charuco_expected},
                        {"charuco_rejected", stats.charuco_rejected},
                        {"ambiguous_ids", b.ambiguous_ids},
                        {"pose_ambiguity_ratio", b.pnp.summary.ambiguity_ratio}};
    if (b.has_rgbd) {
      diagnostics["corners_with_depth"] = b.corners_with_depth;
      diagnostics["corners_without_depth"] = b.corners_without_depth;
      const BoardPoseSummary& r = b.rgbd.summary;
      diagnostics["rgbd"] = {
          {"found", r.success},
          {"cam_from_board", r.success ? Matrix(b.rgbd.cam_from_board) : json(nullptr)},
          {"rms_residual_mm", r.success ? json(1e3 * r.rms_residual_m) : json(nullptr)},
          {"corners_used", r.points_used},
          {"reason", r.reason}};
    }
    boards.push_back(
        {{"name", b.name},
         {"found", b.found},
         {"cam_from_board", pose ? Matrix(b.pnp.cam_from_board) : json(nullptr)},
         {"reprojection_rms_px", pose ? json(b.pnp.summary.reprojection_rms_px) : json(nullptr)},
         {"corners_used", b.has_pnp ? b.pnp.summary.points_used : 0},
         {"reason", b.reason},
         {"diagnostics", diagnostics}});
  }
  json result = {
      {"input", path},
      {"frame", input.frame ? json(*input.frame) : json(nullptr)},
      {"view", camera ? json(*camera) : json(nullptr)},
      {"view_source", view_source},
      {"image", {{"width", input.color.width()}, {"height", input.color.height()}}},
      {"intrinsics", input.intrinsics ? IntrinsicsToJson(*input.intrinsics) : json(nullptr)},
      {"markers", markers},
      {"inconsistent_markers", inconsistent},
      {"charuco_corners", charuco},
      {"boards", boards},
      {"summary",
       {{"found", view.summary.success},
        {"message", view.summary.message},
        {"sharpened", view.detection.summary.sharpened},
        {"time_ms", view.summary.time_ms}}}};
  if (view.depth_summary) {
    json corners = json::array();
    for (const LabelledCorner& c : view.corners) {
      corners.push_back({{"label", c.label},
                         {"board", rig.boards[c.board].name},
                         {"uv", Point(c.pixel)},
                         {"point_m", c.has_point ? json({c.point_in_cam.x(), c.point_in_cam.y(),
                                                         c.point_in_cam.z()})
                                                 : json(nullptr)}});
    }
    result["labelled_corners"] = corners;
    result["depth"] = {{"mode", CornerDepthModeName(view.depth_summary->mode)},
                       {"corners_with_point", view.depth_summary->num_with_point},
                       {"corners_without_depth", view.depth_summary->num_no_depth}};
  } else if (!input.depth_note.empty()) {
    result["depth"] = {{"note", input.depth_note}};
  }
  result["warnings"] = input.warnings;
  return result;
}

void PrintText(const ViewResult& view, const ViewInput& input, const std::string& path,
               std::optional<int> camera) {
  std::printf("%s", path.c_str());
  if (input.frame) std::printf(", frame %zu", *input.frame);
  if (camera) std::printf(", view %d", *camera);
  std::printf(": %s (%.1f ms)\n", view.summary.message.c_str(), view.summary.time_ms);
  for (const BoardViewResult& b : view.boards) {
    std::printf("  %-10s %s  markers %d/%d, ChArUco corners %d/%d", b.name.c_str(),
                b.found ? "found    " : "not found", b.markers_found, b.markers_expected,
                b.charuco_corners, b.charuco_expected);
    if (b.has_pnp && b.pnp.summary.success) {
      const Eigen::Vector3d t = 1e3 * b.pnp.cam_from_board.translation;
      std::printf(", t = [%.1f %.1f %.1f] mm, RMS %.3f px", t.x(), t.y(), t.z(),
                  b.pnp.summary.reprojection_rms_px);
    }
    std::printf("\n");
    if (b.has_rgbd && b.rgbd.summary.success) {
      const Eigen::Vector3d t = 1e3 * b.rgbd.cam_from_board.translation;
      std::printf("             RGB-D pose t = [%.1f %.1f %.1f] mm, %d corners, residual %.2f mm\n",
                  t.x(), t.y(), t.z(), b.rgbd.summary.points_used,
                  1e3 * b.rgbd.summary.rms_residual_m);
    }
    if (!b.reason.empty()) std::printf("             %s\n", b.reason.c_str());
  }
  if (!input.depth_note.empty()) std::printf("  note: %s\n", input.depth_note.c_str());
  for (const std::string& warning : input.warnings) std::printf("  warning: %s\n", warning.c_str());
}

}  // namespace

CommandAction SetupDetect(CLI::App& app, const GlobalOptions&) {
  struct State {
    std::string input;
    std::string rig;
    std::string intrinsics;
    int view = -1;
    size_t frame = 0;
    bool json = false;
    std::string annotate;
    std::string labels = "robust";
  };
  auto state = std::make_shared<State>();
  app.add_option("INPUT", state->input,
                 "A colour image (PNG, JPEG, ...), a recording (.bag; ROS 2: its folder, .mcap or "
                 ".db3; Azure Kinect: .mkv) or an image folder "
                 "(intrinsics.json + color_NNNN.png + depth_NNNN.png)")
      ->required();
  app.add_option("--rig", state->rig,
                 "Rig file (YAML; data/rigs/ has the paper's rigs), or a dataset's rgbdcal.yaml "
                 "or folder")
      ->required();
  app.add_option(
      "--intrinsics", state->intrinsics,
      "Colour intrinsics: JSON (an export's intrinsics.json, or {width, height, fx, fy, cx, cy, "
      "model, coeffs}) or a hand-eye result with them (handeye --refine --intrinsics --out "
      "FILE.yaml); needed for poses from a plain image, and in place of a recording's");
  app.add_option("--view", state->view,
                 "Camera position, for the rig's views (default: from <prefix>_<cam>_<take>.bag, "
                 "else every board is considered)")
      ->check(NonNegative());
  app.add_option("--frame", state->frame, "Frameset of a recording or folder (default 0)")
      ->check(NonNegative());
  app.add_option("--labels", state->labels,
                 "3-D corners from aligned depth: paper (depth at the rounded pixel) or robust "
                 "(local plane at the sub-pixel corner)")
      ->check(CLI::IsMember({"paper", "robust"}));
  app.add_flag("--json", state->json, "Print one JSON object on stdout");
  app.add_option("--annotate", state->annotate,
                 "Write the image with markers, ids, ChArUco corners and board axes (PNG)");
  return [state] {
    const RigSpec rig = ReadRigArgument(state->rig);
    const fs::path input_path(state->input);
    ViewInput input = ReadInput(input_path, state->frame);
    if (!state->intrinsics.empty()) input.intrinsics = ReadColorIntrinsicsFile(state->intrinsics);
    std::optional<int> camera;
    std::string view_source = "none";
    if (state->view >= 0) {
      if (!rig.views.empty() && !rig.views.count(state->view)) {
        // Silently considering every board instead would hide the slip.
        std::string views;
        for (const auto& [v, board] : rig.views)
          views += (views.empty() ? "" : ", ") + std::to_string(v);
        throw InputError(state->rig, "--view " + std::to_string(state->view) +
                                         " is not one of the rig's views (" + views +
                                         "); leave --view out to consider every board");
      }
      camera = state->view;
      view_source = "option";
    } else if ((camera = ViewFromFileName(input_path))) {
      view_source = "file name";
    }
    ViewOptions options;
    options.depth.mode = *ParseCornerDepthMode(state->labels);
    const BoardDetector detector(rig);
    ViewResult view;
    try {
      view =
          AnalyzeView(detector, input.color.data, input.intrinsics ? &*input.intrinsics : nullptr,
                      input.depth_in_color ? &*input.depth_in_color : nullptr, camera, options);
    } catch (const InputError& e) {
      throw e.WithFile(state->intrinsics.empty() ? input_path : fs::path(state->intrinsics));
    }
    if (!state->annotate.empty()) {
      cv::Mat canvas = input.color.data.clone();
      DrawView(view, rig, input.intrinsics ? &*input.intrinsics : nullptr, &canvas);
      cv::Mat bgr;
      cv::cvtColor(canvas, bgr, cv::COLOR_RGB2BGR);
      const fs::path out(state->annotate);
      WriteFileAtomically(out, [&](const fs::path& temp) {
        bool written = false;
        try {
          written = cv::imwrite(temp.string(), bgr);
        } catch (const cv::Exception& e) {
          throw InputError(out, std::string("cannot write the image: ") + e.what());
        }
        if (!written) throw InputError(out, "cannot write the image (use .png or .jpg)");
      });
    }
    if (state->json) {
      std::cout << ViewJson(view, rig, input, state->input, camera, view_source).dump(2) << "\n";
    } else {
      PrintText(view, input, state->input, camera);
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
