// The bad-input catalogue: the real CLI on recordings, robot pose files, rigs, intrinsics, pairs
// files and dataset folders that are broken the ways field data is (cut off, random, mislabelled,
// hand-edited), and on outputs that cannot be written. Every case must exit 2 with one message
// naming the file and the problem, and leave no output behind (DESIGN.md, "Errors"). The good
// inputs come from the simulator at a small frame size; each case damages a copy.
//
// Then batch resilience: a dataset with two corrupt sets is evaluated on the others, and both are
// listed with their reasons in results.json and on stderr.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <set>

#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "tests/e2e/cli_runner.h"

namespace rgbdcal::testing {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::string RandomBytes(size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::string bytes(count, '\0');
  for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
  return bytes;
}

// A copy of a dataset folder (recordings hard-linked: cases replace files, never edit them).
fs::path CopyFolder(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::create_directories(to);
  for (const fs::directory_entry& entry : fs::directory_iterator(from)) {
    if (entry.path().extension() == ".bag") {
      fs::create_hard_link(entry.path(), to / entry.path().filename());
    } else {
      fs::copy(entry.path(), to / entry.path().filename(), fs::copy_options::recursive);
    }
  }
  return to;
}

// Every regular file under `dir` (none if it does not exist).
std::vector<std::string> FilesUnder(const fs::path& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return files;
  if (!fs::is_directory(dir, ec)) return {dir.string()};
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_directory()) files.push_back(entry.path().string());
  }
  return files;
}

struct BadInput {
  std::string name;               // what is wrong
  std::vector<std::string> args;  // the command line
  fs::path file;                  // the file (or folder) the message must name
  std::string problem;            // what the message must say about it
  fs::path output;                // where the command would have written: must stay empty
};

class BadInputCatalogue : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("rgbdcal_bad_input_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    simulate_ = new CliResult(RunCli({"--quiet", "simulate", "--scenario", "paper-cuboid", "--out",
                                      (*root_ / "cuboid").string(), "--sets", "2", "--frames", "1",
                                      "--size", "320x180", "--noise", "none"}));
    simulate_handeye_ = new CliResult(RunCli(
        {"--quiet", "simulate", "--scenario", "handeye", "--out", (*root_ / "handeye").string(),
         "--poses", "4", "--frames", "1", "--size", "320x180", "--noise", "none"}));
    export_ =
        new CliResult(RunCli({"--quiet", "export", (*root_ / "cuboid/cuboid_0_1.bag").string(),
                              "--out", (*root_ / "folder").string()}));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
    delete simulate_;
    delete simulate_handeye_;
    delete export_;
  }
  void SetUp() override {
    ASSERT_EQ(simulate_->exit_code, 0) << simulate_->err;
    ASSERT_EQ(simulate_handeye_->exit_code, 0) << simulate_handeye_->err;
    ASSERT_EQ(export_->exit_code, 0) << export_->err;
  }

  static fs::path Path(const std::string& name) { return *root_ / name; }
  static fs::path GoodBag() { return *root_ / "cuboid/cuboid_0_1.bag"; }
  // A fresh output location for case `name` (not created).
  static fs::path Out(const std::string& name) { return *root_ / "out" / name; }

  static fs::path* root_;
  static CliResult* simulate_;
  static CliResult* simulate_handeye_;
  static CliResult* export_;
};
fs::path* BadInputCatalogue::root_ = nullptr;
CliResult* BadInputCatalogue::simulate_ = nullptr;
CliResult* BadInputCatalogue::simulate_handeye_ = nullptr;
CliResult* BadInputCatalogue::export_ = nullptr;

// An output named like an input is refused before anything is written: fuse writes PLY only, so
// `--out` naming a recording is a slip that would have replaced it.
TEST_F(BadInputCatalogue, FuseDoesNotReplaceARecording) {
  const std::string before = ReadBytes(GoodBag());
  const CliResult result = RunCli(
      {"fuse", GoodBag().parent_path().string(), "--method", "tcp", "--out", GoodBag().string()});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_THAT(result.err, HasSubstr(GoodBag().string() + ": --out must name a .ply file"));
  EXPECT_EQ(ReadBytes(GoodBag()), before);
}

TEST_F(BadInputCatalogue, EveryCaseExitsTwoNamesFileAndProblemAndWritesNothing) {
  std::vector<BadInput> cases;
  const std::string bag = ReadBytes(GoodBag());
  ASSERT_GT(bag.size(), 1000u);
  const fs::path bags = Path("bags");
  fs::create_directories(bags);
  auto inspect = [&](const std::string& name, const fs::path& file, const std::string& problem) {
    cases.push_back({name, {"inspect", file.string()}, file, problem, {}});
  };
  auto export_bag = [&](const std::string& name, const fs::path& file, const std::string& problem) {
    const fs::path out = Out(file.stem().string());
    cases.push_back({name, {"export", file.string(), "--out", out.string()}, file, problem, out});
  };

  // --- Recordings ---------------------------------------------------------------------------
  for (const size_t cut :
       {size_t{13}, size_t{4096}, bag.size() / 3, bag.size() * 9 / 10, bag.size() - 1}) {
    const fs::path file = bags / ("cut_" + std::to_string(cut) + ".bag");
    WriteBytes(file, bag.substr(0, cut));
    inspect("bag cut at byte " + std::to_string(cut), file, "truncated");
  }
  WriteBytes(bags / "random.bag", RandomBytes(20000, 1));
  inspect("random bytes", bags / "random.bag", "not a ROS bag");
  WriteBytes(bags / "magic.bag", "#ROSBAG V1.2\n" + bag.substr(13));
  inspect("wrong magic (ROS bag 1.2)", bags / "magic.bag", "unsupported ROS bag version 'V1.2'");
  WriteBytes(bags / "empty.bag", "");
  inspect("empty file", bags / "empty.bag", "file is empty");
  inspect("missing file", bags / "missing.bag", "does not exist");
  BrokenBagSpec spec;
  spec.depth_camera_info = false;
  WriteHandBuiltBag(bags / "no_camera_info.bag", spec);
  inspect("no camera_info", bags / "no_camera_info.bag", "camera_info");
  spec = {};
  spec.depth_stream = false;
  WriteHandBuiltBag(bags / "no_depth.bag", spec);
  export_bag("no depth stream", bags / "no_depth.bag", "depth");
  spec = {};
  spec.color_stream = false;
  WriteHandBuiltBag(bags / "no_color.bag", spec);
  export_bag("no colour stream", bags / "no_color.bag", "colour");
  spec = {};
  spec.depth_image_width_delta = 4;
  WriteHandBuiltBag(bags / "size_mismatch.bag", spec);
  export_bag("depth image size differs from camera_info", bags / "size_mismatch.bag", "36");
  spec = {};
  spec.color_encoding = "hsv9";
  WriteHandBuiltBag(bags / "encoding.bag", spec);
  export_bag("unknown colour encoding", bags / "encoding.bag", "hsv9");
  spec = {};
  spec.depth_data_bytes_delta = -10;
  WriteHandBuiltBag(bags / "short_data.bag", spec);
  export_bag("depth image data shorter than its size", bags / "short_data.bag", "bytes");
  WriteBytes(bags / "cut_export.bag", bag.substr(0, bag.size() / 2));
  export_bag("export of a cut recording", bags / "cut_export.bag", "truncated");

  // --- ROS 2 recordings (rosbag2 folders, .mcap, .db3) --------------------------------------
  {
    const RgbdGeometry geometry = D415Geometry(32, 24);
    RosCameraBagOptions options;
    options.storage = "mcap";
    WriteRosCameraBag(bags / "ros2", geometry, RandomRgbdFrames(geometry, 2, 3), options);
    options.storage = "sqlite3";
    WriteRosCameraBag(bags / "ros2_sqlite", geometry, RandomRgbdFrames(geometry, 1, 3), options);
  }
  const std::string mcap = ReadBytes(bags / "ros2" / "ros2_0.mcap");
  WriteBytes(bags / "cut.mcap", mcap.substr(0, 12));
  inspect("MCAP cut inside its header", bags / "cut.mcap", "no whole Header record");
  WriteBytes(bags / "random.mcap", RandomBytes(20000, 2));
  inspect("random bytes as .mcap", bags / "random.mcap", "not an MCAP file");
  WriteBytes(bags / "bag.mcap", bag);
  inspect("a ROS 1 bag named .mcap", bags / "bag.mcap", "not an MCAP file");
  WriteBytes(bags / "mcap.bag", mcap);
  inspect("an MCAP file named .bag", bags / "mcap.bag", "an MCAP file, as a ROS 2 recording");
  fs::copy_file(bags / "ros2_sqlite" / "ros2_sqlite_0.db3", bags / "db3.bag");
  inspect("a .db3 file named .bag", bags / "db3.bag", "an SQLite database, as a ROS 2 recording");
  WriteBytes(bags / "text.db3", "not a database\n");
  inspect("text as .db3", bags / "text.db3", "not a rosbag2 SQLite file");
  WriteBytes(bags / "empty.db3", "");
  inspect("empty .db3", bags / "empty.db3", "not a rosbag2 SQLite file: file is empty");
  {
    const fs::path dir = CopyFolder(bags / "ros2", bags / "ros2_missing_file");
    fs::remove(dir / "ros2_0.mcap");
    inspect("rosbag2 folder without its storage file", dir,
            "listed in metadata.yaml but does not exist");
    const fs::path compressed = CopyFolder(bags / "ros2", bags / "ros2_compressed");
    std::string metadata = ReadBytes(compressed / "metadata.yaml");
    const std::string none = "compression_format: \"\"";
    ASSERT_NE(metadata.find(none), std::string::npos);
    metadata.replace(metadata.find(none), none.size(), "compression_format: zstd");
    WriteBytes(compressed / "metadata.yaml", metadata);
    export_bag("rosbag2 file compression", compressed, "the recording is compressed (zstd");
  }

  // --- Compressed image topics (image_transport) --------------------------------------------
  {
    const RgbdGeometry geometry = D415Geometry(32, 24);
    RosCameraBagOptions options;
    options.lz4 = false;  // so that the frames' bytes can be found and damaged
    options.color_transport = "png";
    options.depth_transport = "png";
    WriteRosCameraBag(bags / "compressed.bag", geometry, RandomRgbdFrames(geometry, 2, 5), options);
    std::string bytes = ReadBytes(bags / "compressed.bag");
    // The second depth frame's PNG: after the second "compressedDepth png" format string.
    const std::string format = "16UC1; compressedDepth png";
    const size_t first = bytes.find(format);
    const size_t second = bytes.find(format, first + 1);
    ASSERT_NE(second, std::string::npos);
    const size_t png = bytes.find("IDAT", second);
    ASSERT_NE(png, std::string::npos);
    for (size_t i = png + 8; i < png + 24; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    WriteBytes(bags / "compressed_damaged.bag", bytes);
    export_bag("a compressed depth frame damaged", bags / "compressed_damaged.bag",
               "/camera/depth/image_rect_raw/compressedDepth frame 1: sensor_msgs/CompressedImage: "
               "PNG: the CRC of chunk 'IDAT'");
  }

  // --- Image folders (views from other cameras) ----------------------------------------------
  const fs::path folder = Path("folder");
  const std::string intrinsics = ReadBytes(folder / "intrinsics.json");
  auto damaged_folder = [&](const std::string& name) {
    return CopyFolder(folder, Path("folders") / name);
  };
  {
    const fs::path dir = damaged_folder("unknown_key");
    json root = json::parse(intrinsics);
    root["depth_scale"] = 0.001;
    WriteBytes(dir / "intrinsics.json", root.dump());
    export_bag("intrinsics.json with an unknown key", dir, "unknown key 'depth_scale'");
    cases.back().file = dir / "intrinsics.json";
  }
  {
    const fs::path dir = damaged_folder("overflow");
    std::string dumped = json::parse(intrinsics).dump();
    const size_t at = dumped.find("\"fx\":") + 5;
    ASSERT_NE(at, std::string::npos + 5);
    dumped.replace(at, dumped.find(',', at) - at, "1e400");
    WriteBytes(dir / "intrinsics.json", dumped);
    export_bag("intrinsics.json with a number out of range", dir, "not valid JSON");
    cases.back().file = dir / "intrinsics.json";
  }
  {
    const fs::path dir = damaged_folder("wrong_type");
    json root = json::parse(intrinsics);
    root["color"]["width"] = "320";
    WriteBytes(dir / "intrinsics.json", root.dump());
    export_bag("intrinsics.json with a string for a number", dir, "'color.width' must be a number");
    cases.back().file = dir / "intrinsics.json";
  }
  {
    const fs::path dir = damaged_folder("depth_size");
    cv::imwrite((dir / "depth_0000.png").string(), cv::Mat(90, 160, CV_16UC1, cv::Scalar(1000)));
    export_bag("depth image of another size", dir, "is 160x90 but intrinsics.json says 320x180");
    cases.back().file = dir / "depth_0000.png";
  }
  {
    const fs::path dir = damaged_folder("depth_8bit");
    cv::imwrite((dir / "depth_0000.png").string(), cv::Mat(180, 320, CV_8UC1, cv::Scalar(10)));
    export_bag("8-bit depth image", dir, "16-bit single-channel");
    cases.back().file = dir / "depth_0000.png";
  }
  {
    const fs::path dir = damaged_folder("corrupt_png");
    WriteBytes(dir / "color_0000.png", RandomBytes(3000, 2));
    export_bag("colour image of random bytes", dir, "cannot read as an image");
    cases.back().file = dir / "color_0000.png";
  }
  {
    const fs::path dir = damaged_folder("unpaired");
    fs::copy_file(dir / "depth_0000.png", dir / "depth_0001.png");
    export_bag("depth frame without its colour frame", dir, "has no matching color_0001.png");
    cases.back().file = dir / "depth_0001.png";
  }
  {
    const fs::path dir = damaged_folder("gap");
    fs::rename(dir / "depth_0000.png", dir / "depth_0002.png");
    fs::rename(dir / "color_0000.png", dir / "color_0002.png");
    export_bag("frames not numbered from 0000", dir, "without gaps");
  }
  {
    const fs::path dir = Path("folders/no_frames");
    fs::create_directories(dir);
    WriteBytes(dir / "intrinsics.json", intrinsics);
    export_bag("image folder without frames (an empty view)", dir, "no depth_NNNN.png");
  }

  // --- Outputs that cannot be written ---------------------------------------------------------
  WriteBytes(Path("a_file"), "a file where a folder should be\n");
  cases.push_back({"export into a path below a file",
                   {"export", GoodBag().string(), "--out", (Path("a_file") / "out").string()},
                   Path("a_file") / "out",
                   "",
                   {}});

  {
    // A folder where the report goes: refused before the evaluation, so no results.json is left
    // without its report.
    const fs::path out = Path("report_blocked");
    fs::create_directories(out / "report.html");
    cases.push_back({"evaluate into a folder whose report.html is a folder",
                     {"evaluate", Path("cuboid").string(), "--out", out.string()},
                     out / "report.html",
                     "cannot write: it is a folder",
                     out});
  }

  // --- Rigs and intrinsics for detect ----------------------------------------------------------
  const fs::path rigs = Path("rigs");
  fs::create_directories(rigs);
  const std::string board =
      "boards:\n  - name: front\n    squares_x: 14\n    squares_y: 9\n    square_length: 0.02\n"
      "    marker_length: 0.01556\n    dictionary: DICT_5X5_250\n";
  auto detect = [&](const std::string& name, const fs::path& rig, const fs::path& file,
                    const std::string& problem, std::vector<std::string> extra = {}) {
    const fs::path out = Out("detect_" + std::to_string(cases.size()) + ".png");
    std::vector<std::string> args = {"detect",     GoodBag().string(), "--rig",
                                     rig.string(), "--annotate",       out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    cases.push_back({name, args, file, problem, out});
  };
  WriteBytes(rigs / "unknown_key.yaml", board + "    colour: white\n");
  detect("rig with an unknown key", rigs / "unknown_key.yaml", rigs / "unknown_key.yaml",
         "boards[0].colour: unknown key");
  WriteBytes(rigs / "wrong_type.yaml", std::string(board).replace(board.find("14"), 2, "fourteen"));
  detect("rig with a word for a number", rigs / "wrong_type.yaml", rigs / "wrong_type.yaml",
         "boards[0].squares_x: expected an integer, got 'fourteen'");
  WriteBytes(rigs / "quaternion.yaml",
             board + "    rig_from_board: {translation: [0, 0, 0], rotation_xyzw: [0, 0, 0, 2]}\n");
  detect("rig with a non-unit quaternion", rigs / "quaternion.yaml", rigs / "quaternion.yaml",
         "not a unit quaternion");
  WriteBytes(rigs / "invalid.yaml", "boards: [\n");
  detect("rig that is not YAML", rigs / "invalid.yaml", rigs / "invalid.yaml", "not valid YAML");
  fs::create_directories(rigs / "folder.yaml");
  detect("rig path that is a folder without rgbdcal.yaml", rigs / "folder.yaml",
         rigs / "folder.yaml", "has no rgbdcal.yaml");
  WriteBytes(rigs / "good.yaml", board);
  if (::geteuid() != 0) {  // root reads files whatever their permissions
    WriteBytes(rigs / "unreadable.yaml", board);
    fs::permissions(rigs / "unreadable.yaml", fs::perms::none);
    detect("rig file without read permission", rigs / "unreadable.yaml", rigs / "unreadable.yaml",
           "cannot be opened");
    WriteBytes(rigs / "unreadable.json", "{}");
    fs::permissions(rigs / "unreadable.json", fs::perms::none);
    detect("intrinsics file without read permission", rigs / "good.yaml", rigs / "unreadable.json",
           "cannot open for reading", {"--intrinsics", (rigs / "unreadable.json").string()});
  }
  WriteBytes(rigs / "fx.json",
             R"({"width": 320, "height": 180, "fx": -230, "fy": 230, "cx": 160, "cy": 90,)"
             R"( "model": "none", "coeffs": [0, 0, 0, 0, 0]})");
  detect("intrinsics with a negative focal length", rigs / "good.yaml", rigs / "fx.json",
         "focal lengths must be positive", {"--intrinsics", (rigs / "fx.json").string()});
  WriteBytes(rigs / "broken.json", R"({"width": 320, "height": )");
  detect("intrinsics that are not JSON", rigs / "good.yaml", rigs / "broken.json", "not valid JSON",
         {"--intrinsics", (rigs / "broken.json").string()});
  WriteBytes(rigs / "image.png", RandomBytes(5000, 3));
  cases.push_back({"image of random bytes",
                   {"detect", (rigs / "image.png").string(), "--rig", (rigs / "good.yaml").string(),
                    "--annotate", Out("detect_image.png").string()},
                   rigs / "image.png",
                   "cannot be read as an image",
                   Out("detect_image.png")});

  // --- Hand-eye: pairs files and datasets -------------------------------------------------------
  const fs::path pairs = Path("pairs");
  fs::create_directories(pairs);
  const json identity = json::array({{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}});
  auto pairs_file = [&](const std::string& name, const json& list, const std::string& problem) {
    const fs::path file = pairs / (name + ".json");
    WriteBytes(file, json{{"configuration", "eye_in_hand"}, {"pairs", list}}.dump());
    const fs::path out = Out("handeye_" + name + ".yaml");
    cases.push_back({"pairs file: " + name,
                     {"handeye", "--pairs", file.string(), "--out", out.string()},
                     file,
                     problem,
                     out});
  };
  json nan_pair = {{"base_from_tcp", identity}, {"cam_from_target", identity}};
  nan_pair["cam_from_target"][0][3] = "NaN";
  pairs_file("NaN", {nan_pair, nan_pair, nan_pair},
             "pairs[0].cam_from_target: element (0,3) is not a number");
  json sheared = {{"base_from_tcp", identity}, {"cam_from_target", identity}};
  sheared["base_from_tcp"][0][1] = 0.5;
  pairs_file("not rigid", {sheared, sheared, sheared}, "not a rigid transform");
  const json pair = {{"base_from_tcp", identity}, {"cam_from_target", identity}};
  pairs_file("two pairs", {pair, pair}, "at least 3 poses, got 2");
  json missing = pair;
  missing.erase("cam_from_target");
  pairs_file("missing matrix", {pair, missing, pair}, "pairs[1]: needs");

  const fs::path handeye = Path("handeye");
  auto handeye_dir = [&](const std::string& name,
                         const std::function<void(const fs::path&)>& damage,
                         const std::string& file, const std::string& problem) {
    const fs::path dir = CopyFolder(handeye, Path("handeye_" + name));
    damage(dir);
    const fs::path out = Out("handeye_" + name + ".yaml");
    cases.push_back({"hand-eye dataset: " + name,
                     {"handeye", dir.string(), "--out", out.string()},
                     dir / file,
                     problem,
                     out});
  };
  const std::string prefix_robtarget = "handeye_0_2.txt";
  ASSERT_TRUE(fs::exists(handeye / prefix_robtarget)) << "simulated hand-eye names changed";
  handeye_dir(
      "Inf in a robtarget",
      [&](const fs::path& dir) {
        WriteBytes(dir / prefix_robtarget, "[[812.5,inf,1102.0],[1,0,0,0],[0,0,0,0]]\n");
      },
      prefix_robtarget, "'inf' is not a finite number");
  handeye_dir(
      "robtarget without its quaternion",
      [&](const fs::path& dir) { WriteBytes(dir / prefix_robtarget, "[[812.5,-20.1,1102.0]]\n"); },
      prefix_robtarget, "expected ','");
  handeye_dir(
      "recording without its robtarget",
      [&](const fs::path& dir) { fs::remove(dir / prefix_robtarget); }, "handeye_0_2.bag",
      "recording without its robtarget");

  // --- Evaluation datasets ------------------------------------------------------------------
  const fs::path cuboid = Path("cuboid");
  const std::string config = ReadBytes(cuboid / "rgbdcal.yaml");
  auto dataset = [&](const std::string& command, const std::string& name,
                     const std::function<void(const fs::path&)>& damage, const std::string& file,
                     const std::string& problem) {
    const fs::path dir = CopyFolder(cuboid, Path(command + "_" + std::to_string(cases.size())));
    damage(dir);
    const fs::path out =
        Out(command + "_" + std::to_string(cases.size()) + (command == "fuse" ? ".ply" : ""));
    std::vector<std::string> args = {command, dir.string(), "--out", out.string()};
    if (command == "fuse") args.insert(args.end(), {"--method", "tcp", "--filters", "off"});
    cases.push_back({command + ": " + name, args, file.empty() ? dir : dir / file, problem, out});
  };
  dataset(
      "evaluate", "rgbdcal.yaml with an unknown key",
      [&](const fs::path& dir) { WriteBytes(dir / "rgbdcal.yaml", config + "units: mm\n"); },
      "rgbdcal.yaml", "unknown key 'units'");
  dataset(
      "evaluate", "rig of the wrong type",
      [&](const fs::path& dir) {
        WriteBytes(dir / "rgbdcal.yaml", "prefix: cuboid\nrig: [1, 2]\n");
      },
      "rgbdcal.yaml", "'rig' must be");
  dataset(
      "evaluate", "no recordings (empty views)",
      [&](const fs::path& dir) {
        for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
          if (entry.path().extension() == ".bag") fs::remove(entry.path());
        }
      },
      "", "no <prefix>_<cam>_<take>.bag recordings");
  dataset(
      "evaluate", "two recordings of one view",
      [&](const fs::path& dir) { fs::copy_file(dir / "cuboid_0_1.bag", dir / "cuboid_00_1.bag"); },
      "", "cuboid_00_1.bag and cuboid_0_1.bag are both camera 0 of take 1");
  dataset(
      "evaluate", "every robtarget with NaN",
      [&](const fs::path& dir) {
        for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
          if (entry.path().extension() == ".txt") {
            WriteBytes(entry.path(), "[[nan,0,600],[1,0,0,0]]\n");
          }
        }
      },
      "", "no complete set");
  dataset(
      "evaluate", "malformed truth.json",
      [&](const fs::path& dir) {
        json truth = json::parse(ReadBytes(dir / "truth.json"));
        truth["views"][0]["take"] = "one";
        WriteBytes(dir / "truth.json", truth.dump());
      },
      "truth.json", "'views[].take' must be a non-negative integer");
  {
    const fs::path occupied = Path("occupied");
    WriteBytes(occupied, "a file where the output folder should go\n");
    cases.push_back({"evaluate into a file",
                     {"evaluate", cuboid.string(), "--out", occupied.string()},
                     occupied,
                     "",
                     {}});
  }
  dataset(
      "fuse", "a set that does not exist", [&](const fs::path&) {}, "", "set 7");
  cases.back().args.insert(cases.back().args.end(), {"--set", "7"});
  dataset(
      "fuse", "every view of the set unreadable",
      [&](const fs::path& dir) {
        for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
          if (entry.path().filename().string().find("_1.bag") != std::string::npos) {
            fs::remove(entry.path());
            WriteBytes(entry.path(), RandomBytes(100, 4));
          }
        }
      },
      "", "no view");
  dataset(
      "fuse", "a robtarget with a non-unit quaternion",
      [&](const fs::path& dir) {
        for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
          if (entry.path().extension() == ".txt") {
            WriteBytes(entry.path(), "[[400,0,600],[0.5,0.5,0.5,0.4]]\n");
          }
        }
      },
      "cuboid_0_1.txt", "has norm 0.953939");

  // --- Run them ---------------------------------------------------------------------------------
  // The outputs' folder exists (fuse checks its output before the work); nothing may land in it.
  fs::create_directories(Path("out"));
  std::set<std::string> names;
  for (const BadInput& bad : cases) {
    SCOPED_TRACE(bad.name);
    EXPECT_TRUE(names.insert(bad.name).second) << "duplicate case";
    const CliResult result = RunCli(bad.args);
    EXPECT_EQ(result.exit_code, 2) << result.err;
    // One error line (evaluate and fuse may list skipped inputs before it).
    size_t errors = 0;
    for (size_t at = result.err.find("rgbdcal: error: "); at != std::string::npos;
         at = result.err.find("rgbdcal: error: ", at + 1)) {
      ++errors;
    }
    EXPECT_EQ(errors, 1u) << result.err;
    EXPECT_EQ(result.err.find("internal error"), std::string::npos) << result.err;
    EXPECT_THAT(result.err, HasSubstr(bad.file.string()));
    EXPECT_THAT(result.err, HasSubstr(bad.problem));
    if (!bad.output.empty()) {
      EXPECT_THAT(FilesUnder(bad.output), ::testing::IsEmpty());
    }
    EXPECT_THAT(FilesUnder(Path("out")), ::testing::IsEmpty());
    if (bad.args[0] == "evaluate" && bad.output.parent_path() == Path("out")) {
      EXPECT_FALSE(fs::exists(bad.output)) << "an empty output folder was left";
    }
  }
  EXPECT_GE(cases.size(), 30u);
  std::printf("bad-input catalogue: %zu cases\n", cases.size());
}

// Two sets with corrupt recordings (cut off; random bytes): the others are evaluated, and both are
// listed with their reasons.
TEST(BatchResilience, TwoCorruptSetsAreListedAndTheOthersEvaluated) {
  TempDir dir("e2e_batch");
  const fs::path data = dir / "data";
  const CliResult simulate = RunCli({"--quiet", "simulate", "--scenario", "paper-cuboid", "--out",
                                     data.string(), "--sets", "3", "--frames", "1"});
  ASSERT_EQ(simulate.exit_code, 0) << simulate.err;
  const std::string bag = ReadBytes(data / "cuboid_2_1.bag");
  fs::remove(data / "cuboid_2_1.bag");
  WriteBytes(data / "cuboid_2_1.bag", bag.substr(0, bag.size() / 2));
  fs::remove(data / "cuboid_5_3.bag");
  WriteBytes(data / "cuboid_5_3.bag", RandomBytes(50000, 5));

  const fs::path out = dir / "out";
  const CliResult result =
      RunCli({"--quiet", "evaluate", data.string(), "--out", out.string(), "--filters", "off"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const std::string cut = (data / "cuboid_2_1.bag").string();
  const std::string random = (data / "cuboid_5_3.bag").string();
  EXPECT_THAT(result.err, HasSubstr("skipped cuboid_2_1.bag: " + cut));
  EXPECT_THAT(result.err, HasSubstr("truncated"));
  EXPECT_THAT(result.err, HasSubstr("skipped cuboid_5_3.bag: " + random));
  EXPECT_THAT(result.err, HasSubstr("not a ROS bag"));
  EXPECT_THAT(result.err, HasSubstr("skipped set 1: incomplete: camera 2 missing"));
  EXPECT_THAT(result.err, HasSubstr("skipped set 3: incomplete: camera 5 missing"));

  const json results = json::parse(ReadBytes(out / "results.json"));
  std::map<std::string, std::string> skipped;
  for (const json& entry : results["skipped"]) skipped[entry["input"]] = entry["reason"];
  EXPECT_EQ(skipped.size(), 4u) << results["skipped"].dump();
  EXPECT_THAT(skipped["cuboid_2_1.bag"], HasSubstr("truncated"));
  EXPECT_THAT(skipped["cuboid_5_3.bag"], HasSubstr("not a ROS bag"));
  EXPECT_THAT(skipped["set 1"], HasSubstr("camera 2 missing"));
  EXPECT_THAT(skipped["set 3"], HasSubstr("camera 5 missing"));
  EXPECT_EQ(results["datasets"][0]["sets"], json::array({2}));
  // The good set is measured: every method has pairs.
  size_t rows = 0;
  for (const json& row : results["summary"]) {
    if (row["aggregation"] != "pooled") continue;
    ++rows;
    EXPECT_GT(row["pairs"].get<int>(), 100) << row.dump();
  }
  EXPECT_GT(rows, 0u);
  for (const json& row : results["datasets"][0]["statistics"]) {
    if (row.contains("set")) {
      EXPECT_EQ(row["set"], 2) << row.dump();
    }
  }
}

}  // namespace
}  // namespace rgbdcal::testing
