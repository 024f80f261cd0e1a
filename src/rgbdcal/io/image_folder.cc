#include "rgbdcal/io/image_folder.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void Fail(const fs::path& file, const std::string& reason) {
  throw InputError(file, reason);
}

const json& Require(const json& object, const char* key, const fs::path& file,
                    const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    Fail(file, "missing key '" + where + (where.empty() ? "" : ".") + key + "'");
  }
  return object.at(key);
}

double RequireNumber(const json& object, const char* key, const fs::path& file,
                     const std::string& where) {
  const json& value = Require(object, key, file, where);
  if (!value.is_number()) Fail(file, "'" + where + "." + key + "' must be a number");
  const double number = value.get<double>();
  if (!std::isfinite(number)) Fail(file, "'" + where + "." + key + "' must be finite");
  return number;
}

std::vector<double> RequireNumbers(const json& object, const char* key, size_t count,
                                   const fs::path& file, const std::string& where) {
  const json& value = Require(object, key, file, where);
  if (!value.is_array() || value.size() != count) {
    Fail(file,
         "'" + where + "." + key + "' must be an array of " + std::to_string(count) + " numbers");
  }
  std::vector<double> numbers;
  for (const json& item : value) {
    if (!item.is_number() || !std::isfinite(item.get<double>())) {
      Fail(file, "'" + where + "." + key + "' must hold finite numbers");
    }
    numbers.push_back(item.get<double>());
  }
  return numbers;
}

// Width and height from a PNG's IHDR chunk (the first 24 bytes), or nullopt if the file does not
// start like a PNG. Lets a frame of the wrong size fail before decoding: a damaged header can
// declare 30000x30000 pixels, which the decoder would allocate and read for many seconds.
std::optional<std::pair<int64_t, int64_t>> PngSize(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char header[24] = {};
  if (!in.read(reinterpret_cast<char*>(header), sizeof(header))) return std::nullopt;
  static const unsigned char kSignature[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(std::begin(kSignature), std::end(kSignature), header) ||
      std::string(reinterpret_cast<const char*>(header + 12), 4) != "IHDR") {
    return std::nullopt;
  }
  auto big_endian = [&](int at) {
    return (int64_t{header[at]} << 24) | (int64_t{header[at + 1]} << 16) |
           (int64_t{header[at + 2]} << 8) | int64_t{header[at + 3]};
  };
  return std::make_pair(big_endian(16), big_endian(20));
}

// Throws the same error as a decoded image of the wrong size would.
void CheckPngSize(const fs::path& file, const Intrinsics& intrinsics) {
  const auto size = PngSize(file);
  if (size && (size->first != intrinsics.width || size->second != intrinsics.height)) {
    Fail(file, "is " + std::to_string(size->first) + "x" + std::to_string(size->second) +
                   " but intrinsics.json says " + std::to_string(intrinsics.width) + "x" +
                   std::to_string(intrinsics.height));
  }
}

}  // namespace

json IntrinsicsToJson(const Intrinsics& intrinsics) {
  // Five coefficients unless the model has eight, so that files stay what they were.
  const std::vector<double> coeffs(
      intrinsics.coeffs.begin(),
      intrinsics.coeffs.begin() + LensCoefficientCount(intrinsics.model));
  return {{"width", intrinsics.width},
          {"height", intrinsics.height},
          {"fx", intrinsics.fx},
          {"fy", intrinsics.fy},
          {"cx", intrinsics.cx},
          {"cy", intrinsics.cy},
          {"model", std::string(DistortionModelName(intrinsics.model))},
          {"coeffs", coeffs}};
}

Intrinsics IntrinsicsFromJson(const json& object, const fs::path& file, const std::string& key) {
  if (!object.is_object()) Fail(file, "'" + key + "' must be an object");
  for (const auto& [name, unused] : object.items()) {
    static const std::set<std::string> kKeys = {"width", "height", "fx",    "fy",
                                                "cx",    "cy",     "model", "coeffs"};
    if (!kKeys.count(name)) Fail(file, "unknown key '" + key + "." + name + "'");
  }
  Intrinsics intrinsics;
  const double width = RequireNumber(object, "width", file, key);
  const double height = RequireNumber(object, "height", file, key);
  if (width != std::floor(width) || height != std::floor(height) || width < 1 || height < 1 ||
      width > 100000 || height > 100000) {
    Fail(file, "'" + key + "' width and height must be positive integers");
  }
  intrinsics.width = static_cast<int>(width);
  intrinsics.height = static_cast<int>(height);
  intrinsics.fx = RequireNumber(object, "fx", file, key);
  intrinsics.fy = RequireNumber(object, "fy", file, key);
  intrinsics.cx = RequireNumber(object, "cx", file, key);
  intrinsics.cy = RequireNumber(object, "cy", file, key);
  const json& model = Require(object, "model", file, key);
  if (!model.is_string()) Fail(file, "'" + key + ".model' must be a string");
  const std::optional<DistortionModel> parsed = ParseDistortionModel(model.get<std::string>());
  if (!parsed) {
    Fail(file, "'" + key + ".model' is '" + model.get<std::string>() +
                   "'; expected none, brown_conrady, modified_brown_conrady, "
                   "inverse_brown_conrady or rational_polynomial");
  }
  intrinsics.model = *parsed;
  // k1 k2 p1 p2 k3, and k4 k5 k6 for the rational model.
  const std::vector<double> coeffs =
      RequireNumbers(object, "coeffs", LensCoefficientCount(intrinsics.model), file, key);
  std::copy(coeffs.begin(), coeffs.end(), intrinsics.coeffs.begin());
  std::string why;
  if (!intrinsics.IsValid(&why)) Fail(file, "'" + key + "': " + why);
  return intrinsics;
}

json RigidToJson(const Rigid3d& transform) {
  const Eigen::Quaterniond& q = transform.rotation;
  return {{"translation_m",
           {transform.translation.x(), transform.translation.y(), transform.translation.z()}},
          {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

Rigid3d RigidFromJson(const json& object, const fs::path& file, const std::string& key) {
  if (!object.is_object()) Fail(file, "'" + key + "' must be an object");
  const std::vector<double> t = RequireNumbers(object, "translation_m", 3, file, key);
  const std::vector<double> q = RequireNumbers(object, "rotation_xyzw", 4, file, key);
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1.0) > 1e-3) {
    Fail(file, "'" + key + ".rotation_xyzw' is not a unit quaternion (norm " +
                   std::to_string(norm) + ")");
  }
  return Rigid3d::FromQuaternionXyzw(q[0], q[1], q[2], q[3], Eigen::Vector3d(t[0], t[1], t[2]));
}

namespace {

std::string ReadJsonText(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) Fail(file, "does not exist");
  if (fs::is_directory(file, ec)) Fail(file, "is a folder, expected a JSON file");
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail(file, "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) Fail(file, "cannot be read");
  return text.str();
}

json ParseJson(std::string_view text, const fs::path& file) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    Fail(file, std::string("not valid JSON: ") + e.what());
  }
}

ImageFolderMetadata MetadataFromJson(const json& root, const fs::path& file) {
  if (!root.is_object()) Fail(file, "must hold a JSON object");
  static const std::set<std::string> kKeys = {"depth",
                                              "color",
                                              "depth_units",
                                              "color_from_depth",
                                              "aligned_to_color",
                                              "filters",
                                              "stereo_baseline_m"};
  for (const auto& [name, unused] : root.items()) {
    if (!kKeys.count(name)) Fail(file, "unknown key '" + name + "'");
  }
  ImageFolderMetadata metadata;
  metadata.geometry.depth_intrinsics =
      IntrinsicsFromJson(Require(root, "depth", file, ""), file, "depth");
  metadata.geometry.color_intrinsics =
      IntrinsicsFromJson(Require(root, "color", file, ""), file, "color");
  metadata.depth_units_m = RequireNumber(root, "depth_units", file, "");
  if (!(metadata.depth_units_m > 0)) Fail(file, "'depth_units' must be positive");
  // A 16-bit depth unit of more than a metre would put every pixel beyond any depth camera.
  if (metadata.depth_units_m > 1) Fail(file, "'depth_units' must be at most 1 (metres per unit)");
  metadata.geometry.color_from_depth =
      RigidFromJson(Require(root, "color_from_depth", file, ""), file, "color_from_depth");
  if (root.contains("aligned_to_color")) {
    if (!root["aligned_to_color"].is_boolean())
      Fail(file, "'aligned_to_color' must be true or false");
    metadata.geometry.depth_aligned_to_color = root["aligned_to_color"].get<bool>();
  }
  if (root.contains("stereo_baseline_m")) {
    metadata.geometry.stereo_baseline_m = RequireNumber(root, "stereo_baseline_m", file, "");
    if (metadata.geometry.stereo_baseline_m < 0) Fail(file, "'stereo_baseline_m' must be >= 0");
  }
  if (root.contains("filters")) {
    const json& filters = root["filters"];
    if (!filters.is_array()) Fail(file, "'filters' must be an array of strings");
    for (const json& filter : filters) {
      if (!filter.is_string()) Fail(file, "'filters' must be an array of strings");
      metadata.filters.push_back(filter.get<std::string>());
    }
  }
  if (metadata.geometry.depth_aligned_to_color &&
      metadata.geometry.depth_intrinsics != metadata.geometry.color_intrinsics) {
    Fail(file, "'aligned_to_color' is true, but depth and colour intrinsics differ");
  }
  return metadata;
}

}  // namespace

ImageFolderMetadata ParseIntrinsicsJson(std::string_view text, const fs::path& file) {
  return MetadataFromJson(ParseJson(text, file), file);
}

ImageFolderMetadata ReadIntrinsicsJson(const fs::path& file) {
  return ParseIntrinsicsJson(ReadJsonText(file), file);
}

Intrinsics ParseColorIntrinsicsJson(std::string_view text, const fs::path& file) {
  const json root = ParseJson(text, file);
  if (root.is_object() && root.contains("color")) {
    return MetadataFromJson(root, file).geometry.color_intrinsics;
  }
  return IntrinsicsFromJson(root, file, "intrinsics");
}

Intrinsics ReadColorIntrinsicsJson(const fs::path& file) {
  return ParseColorIntrinsicsJson(ReadJsonText(file), file);
}

std::string IntrinsicsJsonText(const ImageFolderMetadata& metadata) {
  const json root = {{"depth", IntrinsicsToJson(metadata.geometry.depth_intrinsics)},
                     {"color", IntrinsicsToJson(metadata.geometry.color_intrinsics)},
                     {"depth_units", metadata.depth_units_m},
                     {"color_from_depth", RigidToJson(metadata.geometry.color_from_depth)},
                     {"aligned_to_color", metadata.geometry.depth_aligned_to_color},
                     {"filters", metadata.filters},
                     {"stereo_baseline_m", metadata.geometry.stereo_baseline_m}};
  return root.dump(2) + "\n";
}

std::string FrameFileName(const char* kind, size_t k) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s_%04zu.png", kind, k);
  return name;
}

ImageFolderSource::ImageFolderSource(const fs::path& dir) : dir_(dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) Fail(dir, "is not a folder");
  const fs::path json_file = dir / "intrinsics.json";
  if (!fs::exists(json_file, ec)) Fail(dir, "image folder has no intrinsics.json");
  metadata_ = ReadIntrinsicsJson(json_file);

  static const std::regex kFrame(R"((color|depth)_(\d{4,})\.png)");
  std::set<size_t> colors, depths;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (!std::regex_match(name, match, kFrame)) continue;
    // Numbers too large for size_t are not frames of ours, as are extra leading zeros.
    size_t k = 0;
    const std::string digits = match[2].str();
    const auto parsed = std::from_chars(digits.data(), digits.data() + digits.size(), k);
    if (parsed.ec != std::errc() || parsed.ptr != digits.data() + digits.size()) continue;
    if (FrameFileName(match[1].str().c_str(), k) != name) continue;
    (match[1] == "color" ? colors : depths).insert(k);
  }
  if (ec) Fail(dir, "cannot list folder: " + ec.message());
  if (depths.empty()) Fail(dir, "image folder has no depth_NNNN.png frames");
  for (size_t k : depths) {
    if (!colors.count(k))
      Fail(dir / FrameFileName("depth", k), "has no matching " + FrameFileName("color", k));
  }
  for (size_t k : colors) {
    if (!depths.count(k))
      Fail(dir / FrameFileName("color", k), "has no matching " + FrameFileName("depth", k));
  }
  if (*depths.begin() != 0 || *depths.rbegin() != depths.size() - 1) {
    size_t missing = 0;
    while (depths.count(missing)) ++missing;
    Fail(dir, "has no " + FrameFileName("depth", missing) + ": frames are numbered from 0000 " +
                  "without gaps (found " + std::to_string(depths.size()) + ", the last " +
                  FrameFileName("depth", *depths.rbegin()) + ")");
  }
  count_ = depths.size();
}

DepthImage ImageFolderSource::ReadDepth(size_t k) const {
  if (k >= count_) {
    throw std::out_of_range(dir_.string() + " has " + std::to_string(count_) + " frames");
  }
  const fs::path depth_file = dir_ / FrameFileName("depth", k);
  CheckPngSize(depth_file, metadata_.geometry.depth_intrinsics);
  const cv::Mat depth = cv::imread(depth_file.string(), cv::IMREAD_UNCHANGED);
  if (depth.empty()) Fail(depth_file, "cannot read as an image");
  if (depth.type() != CV_16UC1) {
    Fail(depth_file, "depth must be a 16-bit single-channel PNG, found " +
                         std::to_string(depth.channels()) + " channel(s) of " +
                         std::to_string(8 * static_cast<int>(depth.elemSize1())) + " bits");
  }
  const Intrinsics& depth_intrinsics = metadata_.geometry.depth_intrinsics;
  if (depth.cols != depth_intrinsics.width || depth.rows != depth_intrinsics.height) {
    Fail(depth_file, "is " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                         " but intrinsics.json says " + std::to_string(depth_intrinsics.width) +
                         "x" + std::to_string(depth_intrinsics.height));
  }
  DepthImage image;
  image.data = depth;
  image.depth_units_m = metadata_.depth_units_m;
  image.stamp.frame_number = k;
  return image;
}

RgbdFrame ImageFolderSource::ReadFrame(size_t k) const {
  RgbdFrame frame;
  frame.depth = ReadDepth(k);
  const fs::path color_file = dir_ / FrameFileName("color", k);
  CheckPngSize(color_file, metadata_.geometry.color_intrinsics);
  const cv::Mat color = cv::imread(color_file.string(), cv::IMREAD_UNCHANGED);
  if (color.empty()) Fail(color_file, "cannot read as an image");
  if (color.depth() != CV_8U || (color.channels() != 3 && color.channels() != 4)) {
    Fail(color_file, "colour must be an 8-bit RGB or RGBA PNG");
  }
  const Intrinsics& color_intrinsics = metadata_.geometry.color_intrinsics;
  if (color.cols != color_intrinsics.width || color.rows != color_intrinsics.height) {
    Fail(color_file, "is " + std::to_string(color.cols) + "x" + std::to_string(color.rows) +
                         " but intrinsics.json says " + std::to_string(color_intrinsics.width) +
                         "x" + std::to_string(color_intrinsics.height));
  }
  // OpenCV decodes to BGR(A); our colour images are RGB.
  cv::cvtColor(color, frame.color.data,
               color.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  frame.color.stamp.frame_number = k;
  return frame;
}

// --- Writing -------------------------------------------------------------------------------------

ImageFolderWriter::ImageFolderWriter(fs::path dir, ImageFolderMetadata metadata)
    : dir_(std::move(dir)), metadata_(std::move(metadata)) {
  EnsureWritableDirectory(dir_);
  // Staged beside the destination (same file system, so the final moves are renames).
  staging_ = dir_ / (".staging-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) Fail(staging_, "cannot create folder: " + ec.message());
}

ImageFolderWriter::~ImageFolderWriter() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void ImageFolderWriter::Add(const RgbdFrame& frame) {
  THROW_CHECK(!finished_);
  THROW_CHECK(frame.depth.data.type() == CV_16UC1 && frame.color.data.type() == CV_8UC3);
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 1};
  const fs::path depth_file = staging_ / FrameFileName("depth", count_);
  if (!cv::imwrite(depth_file.string(), frame.depth.data, png)) {
    Fail(dir_ / depth_file.filename(), "cannot write PNG");
  }
  cv::Mat bgr;
  cv::cvtColor(frame.color.data, bgr, cv::COLOR_RGB2BGR);
  const fs::path color_file = staging_ / FrameFileName("color", count_);
  if (!cv::imwrite(color_file.string(), bgr, png))
    Fail(dir_ / color_file.filename(), "cannot write PNG");
  ++count_;
}

size_t ImageFolderWriter::Finish() {
  THROW_CHECK(!finished_);
  WriteFileAtomically(staging_ / "intrinsics.json", IntrinsicsJsonText(metadata_));
  // Images first, intrinsics.json last: a folder with intrinsics.json is a complete one.
  std::vector<fs::path> files;
  for (size_t k = 0; k < count_; ++k) {
    files.push_back(FrameFileName("depth", k));
    files.push_back(FrameFileName("color", k));
  }
  files.push_back("intrinsics.json");
  for (const fs::path& name : files) {
    std::error_code ec;
    fs::rename(staging_ / name, dir_ / name, ec);
    if (ec) Fail(dir_ / name, "cannot write: " + ec.message());
  }
  // Frames of an earlier, longer export into the same folder would otherwise be read as ours.
  for (size_t k = count_;; ++k) {
    std::error_code ec;
    const bool depth = fs::remove(dir_ / FrameFileName("depth", k), ec);
    const bool color = fs::remove(dir_ / FrameFileName("color", k), ec);
    if (!depth && !color) break;
  }
  finished_ = true;
  return count_;
}

void WriteImageFolder(const fs::path& dir, const ImageFolderMetadata& metadata,
                      const std::vector<RgbdFrame>& frames) {
  ImageFolderWriter writer(dir, metadata);
  for (const RgbdFrame& frame : frames) writer.Add(frame);
  writer.Finish();
}

}  // namespace rgbdcal
