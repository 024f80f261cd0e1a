#include "rgbdcal/io/k4a_recording.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// --- Matroska (EBML) element IDs, as the Matroska specification numbers them -------------------
constexpr uint32_t kEbml = 0x1A45DFA3, kDocType = 0x4282, kDocTypeVersion = 0x4287,
                   kDocTypeReadVersion = 0x4285;
constexpr uint32_t kSegment = 0x18538067, kInfo = 0x1549A966, kTimestampScale = 0x2AD7B1,
                   kTitle = 0x7BA9, kMuxingApp = 0x4D80, kWritingApp = 0x5741;
constexpr uint32_t kTracks = 0x1654AE6B, kTrackEntry = 0xAE, kTrackNumber = 0xD7,
                   kTrackUid = 0x73C5, kTrackType = 0x83, kCodecId = 0x86, kCodecPrivate = 0x63A2,
                   kName = 0x536E, kDefaultDuration = 0x23E383, kVideo = 0xE0, kPixelWidth = 0xB0,
                   kPixelHeight = 0xBA;
constexpr uint32_t kAttachments = 0x1941A469, kAttachedFile = 0x61A7, kFileName = 0x466E,
                   kFileMimeType = 0x4660, kFileData = 0x465C, kFileUid = 0x46AE;
constexpr uint32_t kTags = 0x1254C367, kTag = 0x7373, kTargets = 0x63C0, kTargetType = 0x63CA,
                   kTagTrackUid = 0x63C5, kTagAttachmentUid = 0x63C6, kSimpleTag = 0x67C8,
                   kTagName = 0x45A3, kTagString = 0x4487;
constexpr uint32_t kCluster = 0x1F43B675, kTimestamp = 0xE7, kSimpleBlock = 0xA3,
                   kBlockGroup = 0xA0, kBlock = 0xA1;
constexpr uint32_t kCues = 0x1C53BB6B, kSeekHead = 0x114D9B74, kChapters = 0x1043A770;

// The Segment's own children: where an unknown-size cluster (a recorder that died) ends.
bool IsTopLevel(uint32_t id) {
  return id == kCluster || id == kCues || id == kTags || id == kSeekHead || id == kChapters ||
         id == kAttachments || id == kTracks || id == kInfo;
}

// The fourccs of the BITMAPINFOHEADER's biCompression (little-endian "b16g", "MJPG", ...).
constexpr uint32_t Fourcc(const char (&name)[5]) {
  return uint32_t(uint8_t(name[0])) | uint32_t(uint8_t(name[1])) << 8 |
         uint32_t(uint8_t(name[2])) << 16 | uint32_t(uint8_t(name[3])) << 24;
}
constexpr uint32_t kB16g = Fourcc("b16g"), kMjpg = Fourcc("MJPG"), kNv12 = Fourcc("NV12"),
                   kYuy2 = Fourcc("YUY2"), kBgra = Fourcc("BGRA");
std::string FourccName(uint32_t fourcc) {
  std::string name(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xFF);
    name[i] = std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  }
  return name;
}

// Header sections are read whole; none of a recorder's is near this (calibration.json is ~10 kB).
constexpr uint64_t kLargestHeaderElement = 64ull << 20;
// A frame larger than the largest image a device writes (4096x3072 BGRA) is damage.
constexpr uint64_t kLargestFrame = 4096ull * 3072 * 4;

// A variable-length integer at `data` (at most `available` bytes): its length, and its value with
// the length marker kept (an element ID) or removed (a size; all ones: unknown). 0 if invalid.
int ReadVint(const uint8_t* data, size_t available, bool keep_marker, uint64_t* value,
             bool* all_ones = nullptr) {
  if (available == 0 || data[0] == 0) return 0;
  int length = 1;
  while (!(data[0] & (0x80 >> (length - 1)))) ++length;
  if (static_cast<size_t>(length) > available) return 0;
  uint64_t v = keep_marker ? data[0] : data[0] & (0xFF >> length);
  bool ones = (data[0] & (0xFF >> length)) == (0xFF >> length);
  for (int i = 1; i < length; ++i) {
    v = (v << 8) | data[i];
    ones &= data[i] == 0xFF;
  }
  *value = v;
  if (all_ones) *all_ones = ones;
  return length;
}

struct Element {
  uint32_t id = 0;
  uint64_t offset = 0;       // of the header
  uint64_t data_offset = 0;  // of the payload
  uint64_t size = 0;         // payload bytes (unknown: to the end of the parent)
  bool unknown_size = false;
};

// Parses an element header from `data`; false if it is not one.
bool ParseHeader(const uint8_t* data, size_t available, uint64_t offset, Element* element) {
  uint64_t id = 0, size = 0;
  bool unknown = false;
  const int id_length = ReadVint(data, available, true, &id);
  if (id_length == 0 || id_length > 4) return false;
  const int size_length = ReadVint(data + id_length, available - id_length, false, &size, &unknown);
  if (size_length == 0) return false;
  element->id = static_cast<uint32_t>(id);
  element->offset = offset;
  element->data_offset = offset + id_length + size_length;
  element->size = size;
  element->unknown_size = unknown;
  return true;
}

// The children of an element held in memory; throws std::runtime_error("...") for damage.
template <typename Visit>
void ForEachChild(const uint8_t* data, size_t size, const Visit& visit) {
  size_t at = 0;
  while (at < size) {
    Element child;
    if (!ParseHeader(data + at, size - at, at, &child) || child.unknown_size ||
        child.data_offset > size || child.size > size - child.data_offset) {
      throw std::runtime_error("a damaged element inside a header section");
    }
    visit(child.id, data + child.data_offset, static_cast<size_t>(child.size));
    at = static_cast<size_t>(child.data_offset + child.size);
  }
}

uint64_t UnsignedOf(const uint8_t* data, size_t size) {
  if (size > 8) throw std::runtime_error("an integer element of more than 8 bytes");
  uint64_t value = 0;
  for (size_t i = 0; i < size; ++i) value = (value << 8) | data[i];
  return value;
}
std::string StringOf(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  while (!text.empty() && text.back() == '\0') text.pop_back();
  return text;
}

struct Track {
  uint64_t number = 0;
  uint64_t uid = 0;
  std::string name;
  std::string codec_id;
  std::vector<uint8_t> codec_private;
  uint64_t default_duration_ns = 0;
  int width = 0, height = 0;
  uint32_t fourcc = 0;  // BITMAPINFOHEADER.biCompression
};

struct Tag {
  uint64_t track_uid = 0, attachment_uid = 0;
  std::string name, value;
};

struct Attachment {
  uint64_t uid = 0;
  std::string name;
  std::string data;
};

// One video frame's block: where its payload is and when (ticks of TimestampScale from the start).
struct BlockRef {
  uint64_t offset = 0;
  uint64_t size = 0;
  int64_t ticks = 0;
};

// The depth modes: the output size, the binned sensor size and the crop (Wb, Hb, ox, oy), as the
// SDK derives a mode's camera from the 1024x1024 sensor's.
struct DepthMode {
  const char* name;
  int width, height, binned_width, binned_height, crop_x, crop_y;
};
constexpr DepthMode kDepthModes[] = {
    {"NFOV_2X2BINNED", 320, 288, 512, 512, 96, 90},
    {"NFOV_UNBINNED", 640, 576, 1024, 1024, 192, 180},
    {"WFOV_2X2BINNED", 512, 512, 512, 512, 0, 0},
    {"WFOV_UNBINNED", 1024, 1024, 1024, 1024, 0, 0},
};
const DepthMode* FindDepthMode(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(), ::toupper);  // legacy "2x2"
  for (const DepthMode& mode : kDepthModes) {
    if (upper == mode.name) return &mode;
  }
  return nullptr;
}
const DepthMode* DepthModeOfSize(int width, int height) {
  for (const DepthMode& mode : kDepthModes) {
    if (mode.width == width && mode.height == height) return &mode;
  }
  return nullptr;
}

// The colour resolutions: output size, the 4:3 sensor scaled to (Wb, Hb) and the crop oy.
struct ColorMode {
  int width, height, binned_width, binned_height, crop_y;
};
constexpr ColorMode kColorModes[] = {
    {1280, 720, 1280, 960, 120}, {1920, 1080, 1920, 1440, 180}, {2560, 1440, 2560, 1920, 240},
    {2048, 1536, 2048, 1536, 0}, {3840, 2160, 3840, 2880, 360}, {4096, 3072, 4096, 3072, 0},
};
const ColorMode* FindColorMode(int width, int height) {
  for (const ColorMode& mode : kColorModes) {
    if (mode.width == width && mode.height == height) return &mode;
  }
  return nullptr;
}

[[noreturn]] void Fail(const fs::path& file, const std::string& reason) {
  throw InputError(file, reason);
}

}  // namespace

bool IsK4aRecordingPath(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
  return extension == ".mkv";
}

std::string K4aDepthModeOfSize(int width, int height) {
  const DepthMode* mode = DepthModeOfSize(width, height);
  return mode ? mode->name : "";
}

bool IsK4aColorSize(int width, int height) { return FindColorMode(width, height) != nullptr; }

// --- Calibration -----------------------------------------------------------------------------

namespace internal {
namespace {

struct RawCamera {
  int sensor_width = 0, sensor_height = 0;
  std::string model;
  std::vector<double> parameters;  // cx cy fx fy k1..k6 codx cody p2 p1 [metric radius]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
};

// Whether a calibration.json camera entry is the one at `location` (a Location that is not a
// string is no location).
bool IsCameraAt(const json& camera, const std::string& location) {
  if (!camera.is_object()) return false;
  const auto found = camera.find("Location");
  return found != camera.end() && found->is_string() && found->get<std::string>() == location;
}

RawCamera FindCamera(const json& root, const std::string& location, const fs::path& file) {
  const auto fail = [&](const std::string& what) { Fail(file, "calibration.json: " + what); };
  const json* cameras = nullptr;
  if (root.is_object() && root.contains("CalibrationInformation") &&
      root["CalibrationInformation"].is_object() &&
      root["CalibrationInformation"].contains("Cameras")) {
    cameras = &root["CalibrationInformation"]["Cameras"];
  }
  if (!cameras || !cameras->is_array()) fail("no CalibrationInformation.Cameras");
  for (const json& camera : *cameras) {
    if (!IsCameraAt(camera, location)) continue;
    RawCamera raw;
    // A whole number in range (a float or a huge value cast to int would be undefined).
    const auto integer = [&](const json& value, const char* key) {
      if (!value.is_number_integer() || value.get<int64_t>() < 0 || value.get<int64_t>() > 100000) {
        fail(location + ": " + key + " must be a whole number from 0 to 100000");
      }
      return static_cast<int>(value.get<int64_t>());
    };
    try {
      raw.sensor_width = integer(camera.at("SensorWidth"), "SensorWidth");
      raw.sensor_height = integer(camera.at("SensorHeight"), "SensorHeight");
      const json& intrinsics = camera.at("Intrinsics");
      raw.model = intrinsics.at("ModelType").get<std::string>();
      const int count = intrinsics.contains("ModelParameterCount")
                            ? integer(intrinsics["ModelParameterCount"], "ModelParameterCount")
                            : 0;
      raw.parameters = intrinsics.at("ModelParameters").get<std::vector<double>>();
      if (count < 14 || raw.parameters.size() < 14 ||
          static_cast<size_t>(count) > raw.parameters.size()) {
        fail(location + " has " + std::to_string(raw.parameters.size()) +
             " lens parameters (ModelParameterCount " + std::to_string(count) + "); need 14");
      }
      const std::vector<double> r = camera.at("Rt").at("Rotation").get<std::vector<double>>();
      const std::vector<double> t = camera.at("Rt").at("Translation").get<std::vector<double>>();
      if (r.size() != 9 || t.size() != 3) fail(location + ": Rt must hold 9 and 3 numbers");
      raw.rotation << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];  // row-major
      raw.translation_m = Eigen::Vector3d(t[0], t[1], t[2]);
    } catch (const json::exception& e) {
      fail(location + ": " + e.what());
    }
    for (double p : raw.parameters) {
      if (!std::isfinite(p)) fail(location + ": lens parameters must be finite");
    }
    if (!raw.rotation.allFinite() || !raw.translation_m.allFinite() ||
        (raw.rotation * raw.rotation.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
        raw.rotation.determinant() < 0) {
      fail(location + ": Rt.Rotation is not a rotation");
    }
    return raw;
  }
  Fail(file, "calibration.json: no camera at " + location);
}

// A mode's camera from the sensor's normalised one: cx = cxn Wb - ox - 0.5 (pixel centres at
// integers), fx = fxn Wb.
Intrinsics ModeIntrinsics(const RawCamera& raw, double cxn, double cyn, double fxn, double fyn,
                          int binned_width, int binned_height, int crop_x, int crop_y, int width,
                          int height, const std::string& location, const fs::path& file) {
  const std::vector<double>& p = raw.parameters;
  Intrinsics intrinsics;
  intrinsics.width = width;
  intrinsics.height = height;
  intrinsics.cx = cxn * binned_width - crop_x - 0.5;
  intrinsics.cy = cyn * binned_height - crop_y - 0.5;
  intrinsics.fx = fxn * binned_width;
  intrinsics.fy = fyn * binned_height;
  const double codx = p[10], cody = p[11];
  if (codx != 0 || cody != 0) {
    Fail(file, "calibration.json: " + location +
                   "'s centre of distortion is off the principal point (codx, cody), which no "
                   "lens model here has");
  }
  // k1 k2 p1 p2 k3 k4 k5 k6 from cx cy fx fy k1 k2 k3 k4 k5 k6 codx cody p2 p1.
  intrinsics.coeffs = {p[4], p[5], p[13], p[12], p[6], p[7], p[8], p[9]};
  const bool tangential = p[12] != 0 || p[13] != 0;
  if (raw.model == "CALIBRATION_LensDistortionModelBrownConrady" ||
      (raw.model == "CALIBRATION_LensDistortionModelRational6KT" && !tangential)) {
    intrinsics.model = DistortionModel::kRationalPolynomial;
  } else {
    Fail(file, "calibration.json: " + location + "'s lens model " + raw.model +
                   (raw.model == "CALIBRATION_LensDistortionModelRational6KT"
                        ? " with tangential terms (early devices': its cross terms differ from "
                          "OpenCV's)"
                        : "") +
                   " is not supported (CALIBRATION_LensDistortionModelBrownConrady is)");
  }
  if (std::all_of(intrinsics.coeffs.begin(), intrinsics.coeffs.end(),
                  [](double c) { return c == 0; })) {
    intrinsics.model = DistortionModel::kNone;
  }
  std::string why;
  if (!intrinsics.IsValid(&why)) Fail(file, "calibration.json: " + location + ": " + why);
  return intrinsics;
}

}  // namespace

RgbdGeometry K4aGeometryFromCalibration(const std::string& calibration_json,
                                        const std::string& depth_mode_name, int color_width,
                                        int color_height, const fs::path& file) {
  json root;
  try {
    root = json::parse(calibration_json);
  } catch (const json::exception& e) {
    Fail(file, std::string("calibration.json is not valid JSON: ") + e.what());
  }
  const RawCamera depth = FindCamera(root, "CALIBRATION_CameraLocationD0", file);
  const RawCamera color = FindCamera(root, "CALIBRATION_CameraLocationPV0", file);
  const DepthMode* mode = FindDepthMode(depth_mode_name);
  if (!mode) Fail(file, "depth mode '" + depth_mode_name + "' is not supported");
  if (depth.sensor_width != 1024 || depth.sensor_height != 1024) {
    Fail(file, "calibration.json: the depth sensor is " + std::to_string(depth.sensor_width) + "x" +
                   std::to_string(depth.sensor_height) + ", not 1024x1024");
  }
  RgbdGeometry geometry;
  const std::vector<double>& d = depth.parameters;
  geometry.depth_intrinsics = ModeIntrinsics(depth, d[0], d[1], d[2], d[3], mode->binned_width,
                                             mode->binned_height, mode->crop_x, mode->crop_y,
                                             mode->width, mode->height, "the depth camera", file);
  const ColorMode* color_mode = FindColorMode(color_width, color_height);
  if (!color_mode) {
    Fail(file, "colour " + std::to_string(color_width) + "x" + std::to_string(color_height) +
                   " is not an Azure Kinect colour resolution");
  }
  // The sensor's calibration made 4:3 first: a legacy 16:9 one is padded to 4096x3072.
  const std::vector<double>& c = color.parameters;
  double cxn = c[0], cyn = c[1], fxn = c[2], fyn = c[3];
  const int w = color.sensor_width, h = color.sensor_height;
  if (w * 9 / 16 == h) {
    cyn = (cyn * 2304 + 384) / 3072;
    fyn *= 0.75;
  } else if (w * 3 / 4 != h) {
    Fail(file, "calibration.json: the colour sensor is " + std::to_string(w) + "x" +
                   std::to_string(h) + ", neither 4:3 nor 16:9");
  }
  geometry.color_intrinsics =
      ModeIntrinsics(color, cxn, cyn, fxn, fyn, color_mode->binned_width, color_mode->binned_height,
                     0, color_mode->crop_y, color_width, color_height, "the colour camera", file);
  // Each Rt is world -> camera: color_from_depth = Rt_color * Rt_depth^-1.
  const Rigid3d color_from_world(Eigen::Quaterniond(color.rotation).normalized(),
                                 color.translation_m);
  const Rigid3d depth_from_world(Eigen::Quaterniond(depth.rotation).normalized(),
                                 depth.translation_m);
  geometry.color_from_depth = color_from_world * depth_from_world.Inverse();
  return geometry;
}

std::string K4aCalibrationJson(const RgbdGeometry& geometry, const std::string& depth_mode_name) {
  const DepthMode* mode = FindDepthMode(depth_mode_name);
  if (!mode) throw std::invalid_argument("unknown depth mode " + depth_mode_name);
  const Intrinsics& d = geometry.depth_intrinsics;
  const Intrinsics& c = geometry.color_intrinsics;
  const ColorMode* color_mode = FindColorMode(c.width, c.height);
  if (d.width != mode->width || d.height != mode->height || !color_mode) {
    throw std::invalid_argument("image sizes the device has not");
  }
  const auto camera = [](const Intrinsics& k, int binned_width, int binned_height, int crop_x,
                         int crop_y, int sensor_width, int sensor_height, const char* location,
                         const Rigid3d& from_world) {
    if (k.HasDistortion() && k.model != DistortionModel::kRationalPolynomial &&
        !(k.model == DistortionModel::kBrownConrady && k.coeffs[5] == 0 && k.coeffs[6] == 0 &&
          k.coeffs[7] == 0)) {
      throw std::invalid_argument("the device's lens model is OpenCV's rational one");
    }
    const std::array<double, kLensCoefficients>& q = k.coeffs;  // k1 k2 p1 p2 k3 k4 k5 k6
    const std::vector<double> parameters = {(k.cx + 0.5 + crop_x) / binned_width,
                                            (k.cy + 0.5 + crop_y) / binned_height,
                                            k.fx / binned_width,
                                            k.fy / binned_height,
                                            q[0],
                                            q[1],
                                            q[4],
                                            q[5],
                                            q[6],
                                            q[7],
                                            0,
                                            0,
                                            q[3],
                                            q[2],
                                            0};
    const Eigen::Matrix3d r = from_world.RotationMatrix();
    const Eigen::Vector3d& t = from_world.translation;
    return json{
        {"Location", location},
        {"SensorWidth", sensor_width},
        {"SensorHeight", sensor_height},
        {"MetricRadius", 1.7},
        {"Intrinsics",
         {{"ModelType", "CALIBRATION_LensDistortionModelBrownConrady"},
          {"ModelParameterCount", 14},
          {"ModelParameters", parameters}}},
        {"Rt",
         {{"Rotation",
           {r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)}},
          {"Translation", {t.x(), t.y(), t.z()}}}}};
  };
  const json root = {
      {"CalibrationInformation",
       {{"Cameras",
         {camera(d, mode->binned_width, mode->binned_height, mode->crop_x, mode->crop_y, 1024, 1024,
                 "CALIBRATION_CameraLocationD0", Rigid3d::Identity()),
          camera(c, color_mode->binned_width, color_mode->binned_height, 0, color_mode->crop_y,
                 4096, 3072, "CALIBRATION_CameraLocationPV0", geometry.color_from_depth)}},
        {"Metadata", {{"Notes", "written by rgbdcal"}}}}}};
  return root.dump(1, '\t');
}

}  // namespace internal

// --- Reader ------------------------------------------------------------------------------------

struct K4aRecordingSource::Impl {
  fs::path path;
  RgbdGeometry geometry;
  K4aRecordingInfo info;
  uint64_t timestamp_scale_ns = 1000000;  // Matroska's default; k4arecorder writes 1000
  Track color, depth;
  bool depth_little_endian = false;  // early recordings' depth track says YUY2 and is not swapped
  std::vector<std::pair<BlockRef, BlockRef>> framesets;  // (depth, colour)
  mutable std::ifstream in;
  mutable std::mutex mutex;

  std::vector<uint8_t> ReadBytes(uint64_t offset, uint64_t size) const {
    std::vector<uint8_t> bytes(static_cast<size_t>(size));
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    if (static_cast<uint64_t>(in.gcount()) != size) {
      Fail(path, "cut short: " + std::to_string(size) + " bytes at offset " +
                     std::to_string(offset) + " are past its end");
    }
    return bytes;
  }

  // The element header at `offset` (within [offset, end)), or nullopt at damage.
  std::optional<Element> HeaderAt(uint64_t offset, uint64_t end) const {
    uint8_t bytes[12] = {};
    const uint64_t available = std::min<uint64_t>(sizeof(bytes), end - offset);
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(bytes), static_cast<std::streamsize>(available));
    Element element;
    if (static_cast<uint64_t>(in.gcount()) != available ||
        !ParseHeader(bytes, static_cast<size_t>(available), offset, &element)) {
      return std::nullopt;
    }
    return element;
  }

  void Open();
  void ParseSection(const Element& element, std::vector<Track>* tracks, std::vector<Tag>* tags,
                    std::vector<Attachment>* attachments);
  // Indexes a cluster's video blocks; false if it was cut short (the file ends inside it).
  bool IndexCluster(const Element& cluster, uint64_t segment_end,
                    std::map<uint64_t, std::vector<BlockRef>>* blocks);
  cv::Mat Payload(const BlockRef& block, const Track& track) const;
  DepthImage Depth(size_t k) const;
  ColorImage Color(size_t k) const;
};

void K4aRecordingSource::Impl::ParseSection(const Element& element, std::vector<Track>* tracks,
                                            std::vector<Tag>* tags,
                                            std::vector<Attachment>* attachments) {
  if (element.size > kLargestHeaderElement) {
    Fail(path, "a header section of " + std::to_string(element.size) + " bytes");
  }
  const std::vector<uint8_t> bytes = ReadBytes(element.data_offset, element.size);
  try {
    if (element.id == kInfo) {
      ForEachChild(bytes.data(), bytes.size(), [&](uint32_t id, const uint8_t* d, size_t n) {
        if (id == kTimestampScale) timestamp_scale_ns = UnsignedOf(d, n);
      });
      if (timestamp_scale_ns == 0 || timestamp_scale_ns > 1000000000) {
        Fail(path, "TimestampScale " + std::to_string(timestamp_scale_ns) + " ns");
      }
    } else if (element.id == kTracks) {
      ForEachChild(bytes.data(), bytes.size(), [&](uint32_t id, const uint8_t* d, size_t n) {
        if (id != kTrackEntry) return;
        Track track;
        ForEachChild(d, n, [&](uint32_t field, const uint8_t* v, size_t m) {
          switch (field) {
            case kTrackNumber:
              track.number = UnsignedOf(v, m);
              break;
            case kTrackUid:
              track.uid = UnsignedOf(v, m);
              break;
            case kName:
              track.name = StringOf(v, m);
              break;
            case kCodecId:
              track.codec_id = StringOf(v, m);
              break;
            case kCodecPrivate:
              track.codec_private.assign(v, v + m);
              break;
            case kDefaultDuration:
              track.default_duration_ns = UnsignedOf(v, m);
              break;
            case kVideo:
              ForEachChild(v, m, [&](uint32_t video, const uint8_t* x, size_t k) {
                if (video == kPixelWidth) track.width = static_cast<int>(UnsignedOf(x, k));
                if (video == kPixelHeight) track.height = static_cast<int>(UnsignedOf(x, k));
              });
              break;
            default:
              break;
          }
        });
        // V_MS/VFW/FOURCC: a 40-byte BITMAPINFOHEADER, biCompression at byte 16.
        if (track.codec_private.size() >= 40) {
          const uint8_t* b = track.codec_private.data() + 16;
          track.fourcc =
              uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
        }
        tracks->push_back(std::move(track));
      });
    } else if (element.id == kTags) {
      ForEachChild(bytes.data(), bytes.size(), [&](uint32_t id, const uint8_t* d, size_t n) {
        if (id != kTag) return;
        uint64_t track_uid = 0, attachment_uid = 0;
        std::vector<std::pair<std::string, std::string>> simple;
        ForEachChild(d, n, [&](uint32_t field, const uint8_t* v, size_t m) {
          if (field == kTargets) {
            ForEachChild(v, m, [&](uint32_t target, const uint8_t* x, size_t k) {
              if (target == kTagTrackUid) track_uid = UnsignedOf(x, k);
              if (target == kTagAttachmentUid) attachment_uid = UnsignedOf(x, k);
            });
          } else if (field == kSimpleTag) {
            std::string name, value;
            ForEachChild(v, m, [&](uint32_t tag, const uint8_t* x, size_t k) {
              if (tag == kTagName) name = StringOf(x, k);
              if (tag == kTagString) value = StringOf(x, k);
            });
            simple.emplace_back(name, value);
          }
        });
        for (auto& [name, value] : simple) {
          tags->push_back(Tag{track_uid, attachment_uid, std::move(name), std::move(value)});
        }
      });
    } else if (element.id == kAttachments) {
      ForEachChild(bytes.data(), bytes.size(), [&](uint32_t id, const uint8_t* d, size_t n) {
        if (id != kAttachedFile) return;
        Attachment attachment;
        ForEachChild(d, n, [&](uint32_t field, const uint8_t* v, size_t m) {
          if (field == kFileUid) attachment.uid = UnsignedOf(v, m);
          if (field == kFileName) attachment.name = StringOf(v, m);
          if (field == kFileData) attachment.data = StringOf(v, m);
        });
        attachments->push_back(std::move(attachment));
      });
    }
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    Fail(path, std::string(e.what()) + " at offset " + std::to_string(element.offset));
  }
}

bool K4aRecordingSource::Impl::IndexCluster(const Element& cluster, uint64_t segment_end,
                                            std::map<uint64_t, std::vector<BlockRef>>* blocks) {
  // A cluster the file ends inside (the recorder died): its whole blocks are indexed.
  const uint64_t end = cluster.unknown_size ? segment_end : cluster.data_offset + cluster.size;
  const uint64_t limit = std::min(end, info.file_size_bytes);
  std::optional<int64_t> cluster_ticks;
  uint64_t at = cluster.data_offset;
  while (at < limit) {
    const std::optional<Element> child = HeaderAt(at, limit);
    if (!child) return false;
    if (cluster.unknown_size && IsTopLevel(child->id)) {
      return true;  // an unknown-size cluster ends where the next top-level element starts
    }
    if (child->unknown_size || child->data_offset + child->size > limit) return false;
    if (child->id == kTimestamp) {
      if (child->size > 8) {
        Fail(path, "a cluster Timestamp of " + std::to_string(child->size) + " bytes at offset " +
                       std::to_string(child->offset));
      }
      const std::vector<uint8_t> value = ReadBytes(child->data_offset, child->size);
      cluster_ticks = static_cast<int64_t>(UnsignedOf(value.data(), value.size()));
    } else if (child->id == kSimpleBlock || child->id == kBlockGroup) {
      Element block = *child;
      if (child->id == kBlockGroup) {
        // Its Block child (a BlockGroup's other children are durations and references).
        bool found = false;
        for (uint64_t b = child->data_offset; b < child->data_offset + child->size;) {
          const std::optional<Element> part = HeaderAt(b, child->data_offset + child->size);
          if (!part || part->unknown_size ||
              part->data_offset + part->size > child->data_offset + child->size) {
            Fail(path, "a damaged BlockGroup at offset " + std::to_string(child->offset));
          }
          if (part->id == kBlock) {
            block = *part;
            found = true;
            break;
          }
          b = part->data_offset + part->size;
        }
        if (!found) {
          at = child->data_offset + child->size;
          continue;
        }
      }
      // Block header: track number (vint, at most 8 bytes), int16 relative time, flags.
      const std::vector<uint8_t> head =
          ReadBytes(block.data_offset, std::min<uint64_t>(11, block.size));
      uint64_t track = 0;
      const int length = ReadVint(head.data(), head.size(), false, &track);
      if (length == 0 || static_cast<uint64_t>(length) + 3 > block.size) {
        Fail(path, "a damaged block at offset " + std::to_string(block.offset));
      }
      if (track == color.number || track == depth.number) {
        if (!cluster_ticks) {
          Fail(path,
               "a block before its cluster's Timestamp at offset " + std::to_string(block.offset));
        }
        const int16_t relative =
            static_cast<int16_t>(uint16_t(head[length]) << 8 | uint16_t(head[length + 1]));
        const uint8_t flags = head[length + 2];
        if (flags & 0x06) {
          Fail(path, "a laced video block at offset " + std::to_string(block.offset) +
                         " (a recorder writes one frame per block)");
        }
        const uint64_t header_bytes = static_cast<uint64_t>(length) + 3;
        (*blocks)[track].push_back(BlockRef{block.data_offset + header_bytes,
                                            block.size - header_bytes, *cluster_ticks + relative});
      }
    }
    at = child->data_offset + child->size;
  }
  return end <= info.file_size_bytes;
}

void K4aRecordingSource::Impl::Open() {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) Fail(path, "is not a file");
  info.file_size_bytes = fs::file_size(path, ec);
  if (ec || info.file_size_bytes == 0) Fail(path, "is empty");
  in.open(path, std::ios::binary);
  if (!in) Fail(path, "cannot be read");
  // EBML header: a Matroska document.
  const std::optional<Element> ebml = HeaderAt(0, info.file_size_bytes);
  if (!ebml || ebml->id != kEbml || ebml->unknown_size ||
      ebml->data_offset + ebml->size > info.file_size_bytes || ebml->size > 4096) {
    Fail(path, "is not a Matroska (.mkv) file");
  }
  {
    const std::vector<uint8_t> header = ReadBytes(ebml->data_offset, ebml->size);
    std::string doc_type;
    uint64_t read_version = 1;
    try {
      ForEachChild(header.data(), header.size(), [&](uint32_t id, const uint8_t* d, size_t n) {
        if (id == kDocType) doc_type = StringOf(d, n);
        if (id == kDocTypeReadVersion) read_version = UnsignedOf(d, n);
      });
    } catch (const std::runtime_error&) {
      Fail(path, "has a damaged EBML header");
    }
    if (doc_type != "matroska") Fail(path, "is a '" + doc_type + "' document, not Matroska");
    if (read_version > 4) {
      Fail(path, "needs Matroska reader version " + std::to_string(read_version));
    }
  }
  const std::optional<Element> segment =
      HeaderAt(ebml->data_offset + ebml->size, info.file_size_bytes);
  if (!segment || segment->id != kSegment) Fail(path, "has no Matroska Segment");
  const uint64_t declared_end =
      segment->unknown_size ? info.file_size_bytes : segment->data_offset + segment->size;
  const uint64_t segment_end = std::min(declared_end, info.file_size_bytes);
  bool cut = declared_end > info.file_size_bytes;

  // Header sections first (they may sit before or after the clusters), then the clusters.
  std::vector<Track> tracks;
  std::vector<Tag> tags;
  std::vector<Attachment> attachments;
  std::vector<Element> clusters;
  for (uint64_t at = segment->data_offset; at < segment_end;) {
    const std::optional<Element> element = HeaderAt(at, segment_end);
    if (!element) {
      cut = true;  // a partly written element at the end
      break;
    }
    if (element->id == kCluster) {
      clusters.push_back(*element);
      if (element->unknown_size) {
        // Its end is where the next top-level element starts: found by indexing it below; skip
        // child by child here.
        uint64_t child = element->data_offset;
        while (child < segment_end) {
          const std::optional<Element> part = HeaderAt(child, segment_end);
          if (!part || IsTopLevel(part->id) || part->unknown_size) {
            break;
          }
          child = part->data_offset + part->size;
        }
        at = child;
        continue;
      }
    } else if (element->id == kInfo || element->id == kTracks || element->id == kTags ||
               element->id == kAttachments) {
      if (element->unknown_size || element->data_offset + element->size > segment_end) {
        Fail(path,
             "is cut short inside its headers (offset " + std::to_string(element->offset) + ")");
      }
      ParseSection(*element, &tracks, &tags, &attachments);
    }
    if (element->unknown_size) break;
    at = element->data_offset + element->size;
    if (at > segment_end) cut = true;
  }

  // The COLOR and DEPTH tracks (by the K4A_*_TRACK tags' UIDs, else by name).
  const auto find_track = [&](const std::string& name) -> std::optional<Track> {
    for (const Tag& tag : tags) {
      if (tag.name != "K4A_" + name + "_TRACK") continue;
      for (const Track& track : tracks) {
        if (std::to_string(track.uid) == tag.value) return track;
      }
    }
    for (const Track& track : tracks) {
      if (track.name == name) return track;
    }
    return std::nullopt;
  };
  const std::optional<Track> color_track = find_track("COLOR");
  const std::optional<Track> depth_track = find_track("DEPTH");
  if (!depth_track) Fail(path, "has no DEPTH track (a PASSIVE_IR or colour-only recording)");
  if (!color_track) Fail(path, "has no COLOR track (a depth-only recording)");
  color = *color_track;
  depth = *depth_track;
  for (const Track* track : {&color, &depth}) {
    if (track->codec_id != "V_MS/VFW/FOURCC" || track->fourcc == 0) {
      Fail(path, track->name + " track: codec '" + track->codec_id +
                     "' is not supported (V_MS/VFW/FOURCC with a BITMAPINFOHEADER is)");
    }
    if (track->width <= 0 || track->height <= 0 || track->width > 8192 || track->height > 8192) {
      Fail(path, track->name + " track: image size " + std::to_string(track->width) + "x" +
                     std::to_string(track->height));
    }
  }
  if (depth.fourcc == kYuy2) {
    depth_little_endian = true;
  } else if (depth.fourcc != kB16g) {
    Fail(path, "DEPTH track: fourcc '" + FourccName(depth.fourcc) + "' is not supported (b16g is)");
  }
  if (color.fourcc != kMjpg && color.fourcc != kNv12 && color.fourcc != kYuy2 &&
      color.fourcc != kBgra) {
    Fail(path, "COLOR track: fourcc '" + FourccName(color.fourcc) +
                   "' is not supported (MJPG, NV12, YUY2 or BGRA are)");
  }
  if ((color.fourcc == kNv12 || color.fourcc == kYuy2) && (color.width % 2 || color.height % 2)) {
    Fail(path, "COLOR track: " + FourccName(color.fourcc) + " needs an even image size");
  }
  info.color_format = FourccName(color.fourcc);

  const auto tag_value = [&](const std::string& name) -> std::optional<std::string> {
    for (const Tag& tag : tags) {
      if (tag.name == name) return tag.value;
    }
    return std::nullopt;
  };
  const auto integer_tag = [&](const std::string& name) -> int64_t {
    const std::optional<std::string> text = tag_value(name);
    if (!text) return 0;
    try {
      size_t used = 0;
      const long long value = std::stoll(*text, &used);
      if (used != text->size()) throw std::invalid_argument(name);
      return value;
    } catch (const std::exception&) {
      Fail(path, name + " is '" + *text + "', not an integer");
    }
  };
  info.device_serial = tag_value("K4A_DEVICE_SERIAL_NUMBER").value_or("");
  info.color_mode = tag_value("K4A_COLOR_MODE").value_or("");
  info.start_offset_ns = integer_tag("K4A_START_OFFSET_NS");
  info.depth_delay_ns = integer_tag("K4A_DEPTH_DELAY_NS");
  if (std::abs(info.depth_delay_ns) > 1000000000) {
    Fail(path, "K4A_DEPTH_DELAY_NS " + std::to_string(info.depth_delay_ns) + " is over a second");
  }
  if (const std::optional<std::string> mode = tag_value("K4A_DEPTH_MODE")) {
    info.depth_mode = *mode;
  } else if (const DepthMode* by_size = DepthModeOfSize(depth.width, depth.height)) {
    info.depth_mode = by_size->name;
    info.warnings.push_back("no K4A_DEPTH_MODE tag: " + info.depth_mode +
                            ", by the depth track's size");
  } else {
    Fail(path, "has no K4A_DEPTH_MODE tag");
  }
  const DepthMode* mode = FindDepthMode(info.depth_mode);
  if (!mode) Fail(path, "depth mode '" + info.depth_mode + "' is not supported");
  if (mode->width != depth.width || mode->height != depth.height) {
    Fail(path, "DEPTH track is " + std::to_string(depth.width) + "x" +
                   std::to_string(depth.height) + " but " + info.depth_mode + " is " +
                   std::to_string(mode->width) + "x" + std::to_string(mode->height));
  }

  // calibration.json (by the K4A_CALIBRATION_FILE tag's attachment, else by name).
  const Attachment* calibration = nullptr;
  for (const Tag& tag : tags) {
    if (tag.name != "K4A_CALIBRATION_FILE") continue;
    for (const Attachment& a : attachments) {
      if (a.uid == tag.attachment_uid && tag.attachment_uid != 0) calibration = &a;
    }
  }
  for (const Attachment& a : attachments) {
    if (!calibration && a.name == "calibration.json") calibration = &a;
  }
  if (!calibration) Fail(path, "has no calibration.json attachment");
  geometry = internal::K4aGeometryFromCalibration(calibration->data, info.depth_mode, color.width,
                                                  color.height, path);
  {
    // (K4aGeometryFromCalibration has read the colour camera's entry: it is there.)
    const json root = json::parse(calibration->data);
    for (const json& camera : root.at("CalibrationInformation").at("Cameras")) {
      if (internal::IsCameraAt(camera, "CALIBRATION_CameraLocationPV0")) {
        info.lens_model = camera.at("Intrinsics").at("ModelType").get<std::string>();
        break;
      }
    }
  }

  // Index the blocks, then pair them into captures as the SDK's playback does.
  std::map<uint64_t, std::vector<BlockRef>> blocks;
  for (const Element& cluster : clusters) {
    if (!IndexCluster(cluster, segment_end, &blocks)) {
      cut = true;
      break;
    }
  }
  if (cut) {
    info.warnings.push_back(
        "the recording is cut short (the recorder did not finish it): read "
        "up to its last whole frame");
  }
  std::vector<BlockRef>& color_blocks = blocks[color.number];
  std::vector<BlockRef>& depth_blocks = blocks[depth.number];
  info.color_blocks = color_blocks.size();
  info.depth_blocks = depth_blocks.size();
  const auto by_time = [](const BlockRef& a, const BlockRef& b) { return a.ticks < b.ticks; };
  std::stable_sort(color_blocks.begin(), color_blocks.end(), by_time);
  std::stable_sort(depth_blocks.begin(), depth_blocks.end(), by_time);
  const uint64_t period_ns = depth.default_duration_ns > 0   ? depth.default_duration_ns
                             : color.default_duration_ns > 0 ? color.default_duration_ns
                                                             : 33333333;
  info.fps = 1e9 / static_cast<double>(period_ns);
  const auto sync_ns = [&](const BlockRef& block, bool is_color) {
    int64_t t = block.ticks * static_cast<int64_t>(timestamp_scale_ns);
    if (is_color && info.depth_delay_ns > 0) t += info.depth_delay_ns;
    if (!is_color && info.depth_delay_ns < 0) t -= info.depth_delay_ns;
    return t;
  };
  const int64_t half_period = static_cast<int64_t>(period_ns / 2);
  size_t i = 0, j = 0, unpaired = 0;
  while (i < color_blocks.size() && j < depth_blocks.size()) {
    const int64_t c = sync_ns(color_blocks[i], true), d = sync_ns(depth_blocks[j], false);
    const int64_t t0 = std::min(c, d);
    const bool color_in = c - t0 < half_period, depth_in = d - t0 < half_period;
    if (color_in && depth_in) {
      framesets.emplace_back(depth_blocks[j++], color_blocks[i++]);
    } else {
      ++unpaired;
      (color_in ? i : j)++;
    }
  }
  unpaired += (color_blocks.size() - i) + (depth_blocks.size() - j);
  if (framesets.empty()) {
    Fail(path, "has no capture with both a colour and a depth image (" +
                   std::to_string(color_blocks.size()) + " colour, " +
                   std::to_string(depth_blocks.size()) + " depth frames)");
  }
  if (unpaired > 0) {
    info.warnings.push_back(std::to_string(unpaired) +
                            " frames without a partner in their capture are not read");
  }
  info.duration_s = (framesets.back().first.ticks - framesets.front().first.ticks) *
                    static_cast<double>(timestamp_scale_ns) * 1e-9;
}

cv::Mat K4aRecordingSource::Impl::Payload(const BlockRef& block, const Track& track) const {
  if (block.size > kLargestFrame) {
    Fail(path, track.name + " frame of " + std::to_string(block.size) + " bytes");
  }
  std::vector<uint8_t> bytes;
  {
    std::lock_guard<std::mutex> lock(mutex);
    bytes = ReadBytes(block.offset, block.size);
  }
  cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1);
  std::memcpy(raw.data, bytes.data(), bytes.size());
  return raw;
}

DepthImage K4aRecordingSource::Impl::Depth(size_t k) const {
  const BlockRef& block = framesets.at(k).first;
  const cv::Mat raw = Payload(block, depth);
  const size_t expected = static_cast<size_t>(depth.width) * depth.height * 2;
  if (raw.total() != expected) {
    Fail(path, "DEPTH frame " + std::to_string(k) + " holds " + std::to_string(raw.total()) +
                   " bytes, not " + std::to_string(expected) + " (" + std::to_string(depth.width) +
                   "x" + std::to_string(depth.height) + " 16-bit)");
  }
  DepthImage image(depth.width, depth.height, 0.001);
  const uint8_t* in_bytes = raw.ptr<uint8_t>();
  for (int v = 0; v < depth.height; ++v) {
    uint16_t* row = image.data.ptr<uint16_t>(v);
    for (int u = 0; u < depth.width; ++u, in_bytes += 2) {
      // b16g is big-endian; the early files' YUY2-labelled depth is not swapped.
      row[u] = depth_little_endian ? static_cast<uint16_t>(in_bytes[0] | in_bytes[1] << 8)
                                   : static_cast<uint16_t>(in_bytes[0] << 8 | in_bytes[1]);
    }
  }
  image.stamp.frame_number = k;
  image.stamp.timestamp_ms =
      (block.ticks * static_cast<double>(timestamp_scale_ns) + info.start_offset_ns) * 1e-6;
  return image;
}

ColorImage K4aRecordingSource::Impl::Color(size_t k) const {
  const BlockRef& block = framesets.at(k).second;
  const cv::Mat raw = Payload(block, color);
  const int w = color.width, h = color.height;
  const auto expect_bytes = [&](size_t expected) {
    if (raw.total() != expected) {
      Fail(path, "COLOR frame " + std::to_string(k) + " holds " + std::to_string(raw.total()) +
                     " bytes, not the " + std::to_string(expected) + " of " + std::to_string(w) +
                     "x" + std::to_string(h) + " " + info.color_format);
    }
  };
  ColorImage image;
  if (color.fourcc == kMjpg) {
    // A cut JPEG decodes with grey filled in and only a warning: require its end marker.
    const uint8_t* b = raw.ptr<uint8_t>();
    if (raw.total() < 4 || b[0] != 0xFF || b[1] != 0xD8 || b[raw.total() - 2] != 0xFF ||
        b[raw.total() - 1] != 0xD9) {
      Fail(path, "COLOR frame " + std::to_string(k) + " is not a whole JPEG");
    }
    const cv::Mat bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != w || bgr.rows != h) {
      Fail(path, "COLOR frame " + std::to_string(k) + " is not a " + std::to_string(w) + "x" +
                     std::to_string(h) + " JPEG");
    }
    cv::cvtColor(bgr, image.data, cv::COLOR_BGR2RGB);
  } else if (color.fourcc == kNv12) {
    expect_bytes(static_cast<size_t>(w) * h * 3 / 2);
    cv::cvtColor(cv::Mat(h * 3 / 2, w, CV_8UC1, raw.data), image.data, cv::COLOR_YUV2RGB_NV12);
  } else if (color.fourcc == kYuy2) {
    expect_bytes(static_cast<size_t>(w) * h * 2);
    cv::cvtColor(cv::Mat(h, w, CV_8UC2, raw.data), image.data, cv::COLOR_YUV2RGB_YUY2);
  } else {
    expect_bytes(static_cast<size_t>(w) * h * 4);
    cv::cvtColor(cv::Mat(h, w, CV_8UC4, raw.data), image.data, cv::COLOR_BGRA2RGB);
  }
  image.stamp.frame_number = k;
  image.stamp.timestamp_ms =
      (block.ticks * static_cast<double>(timestamp_scale_ns) + info.start_offset_ns) * 1e-6;
  return image;
}

K4aRecordingSource::K4aRecordingSource(const fs::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->Open();
}
K4aRecordingSource::~K4aRecordingSource() = default;
const fs::path& K4aRecordingSource::path() const { return impl_->path; }
const RgbdGeometry& K4aRecordingSource::geometry() const { return impl_->geometry; }
size_t K4aRecordingSource::NumFrames() const { return impl_->framesets.size(); }
RgbdFrame K4aRecordingSource::ReadFrame(size_t k) const {
  if (k >= NumFrames()) throw std::out_of_range("frameset " + std::to_string(k));
  return RgbdFrame{impl_->Depth(k), impl_->Color(k)};
}
DepthImage K4aRecordingSource::ReadDepth(size_t k) const {
  if (k >= NumFrames()) throw std::out_of_range("frameset " + std::to_string(k));
  return impl_->Depth(k);
}
std::vector<std::string> K4aRecordingSource::warnings() const { return impl_->info.warnings; }
const K4aRecordingInfo& K4aRecordingSource::info() const { return impl_->info; }

// --- Writer ------------------------------------------------------------------------------------

namespace {

// EBML encoding of elements into a byte string.
void PutId(std::string* out, uint32_t id) {
  int bytes = id > 0xFFFFFF ? 4 : id > 0xFFFF ? 3 : id > 0xFF ? 2 : 1;
  for (int i = bytes - 1; i >= 0; --i) out->push_back(static_cast<char>((id >> (8 * i)) & 0xFF));
}
void PutSize(std::string* out, uint64_t size) {  // always 8 bytes: simple and valid
  out->push_back(static_cast<char>(0x01));
  for (int i = 6; i >= 0; --i) out->push_back(static_cast<char>((size >> (8 * i)) & 0xFF));
}
std::string Bytes(uint32_t id, const std::string& payload) {
  std::string out;
  PutId(&out, id);
  PutSize(&out, payload.size());
  return out + payload;
}
std::string Unsigned(uint32_t id, uint64_t value) {
  std::string payload;
  for (int i = 7; i >= 0; --i) payload.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
  return Bytes(id, payload);
}
std::string TrackTag(uint64_t track_uid, const std::string& name, const std::string& value) {
  const std::string targets =
      Bytes(kTargets, Bytes(kTargetType, "TRACK") + Unsigned(kTagTrackUid, track_uid));
  return Bytes(kTag, targets + Bytes(kSimpleTag, Bytes(kTagName, name) + Bytes(kTagString, value)));
}
std::string BitmapInfoHeader(int width, int height, uint32_t fourcc, int bit_count,
                             uint32_t image_bytes) {
  std::string header(40, '\0');
  const auto put32 = [&](int at, uint32_t v) {
    for (int i = 0; i < 4; ++i) header[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
  };
  put32(0, 40);
  put32(4, static_cast<uint32_t>(width));
  put32(8, static_cast<uint32_t>(height));
  header[12] = 1;  // biPlanes
  header[14] = static_cast<char>(bit_count);
  put32(16, fourcc);
  put32(20, image_bytes);
  return header;
}

}  // namespace

void WriteK4aRecording(const fs::path& path, const RgbdGeometry& geometry,
                       const std::vector<RgbdFrame>& frames, const K4aWriterOptions& options) {
  const DepthMode* mode = FindDepthMode(options.depth_mode);
  if (!mode) throw std::invalid_argument("unknown depth mode " + options.depth_mode);
  if (frames.empty()) throw std::invalid_argument("no frames");
  if (options.fps != 5 && options.fps != 15 && options.fps != 30) {
    throw std::invalid_argument("fps must be 5, 15 or 30");
  }
  const int cw = geometry.color_intrinsics.width, ch = geometry.color_intrinsics.height;
  const std::string calibration = internal::K4aCalibrationJson(geometry, options.depth_mode);
  uint32_t color_fourcc = 0;
  int bit_count = 0;
  uint32_t image_bytes = 0;
  if (options.color_format == "MJPG") {
    color_fourcc = kMjpg, bit_count = 24;
  } else if (options.color_format == "NV12") {
    color_fourcc = kNv12, bit_count = 12, image_bytes = static_cast<uint32_t>(cw * ch * 3 / 2);
  } else if (options.color_format == "BGRA") {
    color_fourcc = kBgra, bit_count = 32, image_bytes = static_cast<uint32_t>(cw * ch * 4);
  } else {
    throw std::invalid_argument("colour format " + options.color_format);
  }
  const uint64_t period_ns = 1000000000ull / static_cast<uint64_t>(options.fps);
  constexpr uint64_t kColorUid = 810226436614735475ull, kDepthUid = 714354825252198240ull,
                     kCalibrationUid = 1234567890123ull;
  const auto video_track = [&](uint64_t number, uint64_t uid, const char* name, int w, int h,
                               const std::string& bitmap) {
    return Bytes(kTrackEntry,
                 Unsigned(kTrackNumber, number) + Unsigned(kTrackUid, uid) +
                     Unsigned(kTrackType, 1) + Bytes(kName, name) +
                     Bytes(kCodecId, "V_MS/VFW/FOURCC") + Unsigned(kDefaultDuration, period_ns) +
                     Bytes(kCodecPrivate, bitmap) +
                     Bytes(kVideo, Unsigned(kPixelWidth, static_cast<uint64_t>(w)) +
                                       Unsigned(kPixelHeight, static_cast<uint64_t>(h))));
  };
  const std::string tracks = Bytes(
      kTracks,
      video_track(1, kColorUid, "COLOR", cw, ch,
                  BitmapInfoHeader(cw, ch, color_fourcc, bit_count, image_bytes)) +
          video_track(2, kDepthUid, "DEPTH", mode->width, mode->height,
                      BitmapInfoHeader(mode->width, mode->height, kB16g, 16,
                                       static_cast<uint32_t>(mode->width * mode->height * 2))));
  const std::string attachments = Bytes(
      kAttachments, Bytes(kAttachedFile, Bytes(kFileName, "calibration.json") +
                                             Bytes(kFileMimeType, "application/octet-stream") +
                                             Bytes(kFileData, calibration) +
                                             Unsigned(kFileUid, kCalibrationUid)));
  // Device times: colour at frame k's period, depth delayed by depth_delay_ns; the start offset
  // is the earliest (as the recorder's first cluster sets it).
  const int64_t first_ns = 1000000000;  // one second of device uptime
  const int64_t start_ns = first_ns + std::min<int64_t>(0, options.depth_delay_ns);
  std::string height_name = std::to_string(ch) + "P";
  const std::string tags = Bytes(
      kTags, TrackTag(kColorUid, "K4A_COLOR_TRACK", std::to_string(kColorUid)) +
                 TrackTag(kColorUid, "K4A_COLOR_MODE", options.color_format + "_" + height_name) +
                 TrackTag(kDepthUid, "K4A_DEPTH_TRACK", std::to_string(kDepthUid)) +
                 TrackTag(kDepthUid, "K4A_DEPTH_MODE", options.depth_mode) +
                 TrackTag(0, "K4A_DEPTH_DELAY_NS", std::to_string(options.depth_delay_ns)) +
                 TrackTag(0, "K4A_DEVICE_SERIAL_NUMBER", options.device_serial) +
                 TrackTag(0, "K4A_START_OFFSET_NS", std::to_string(start_ns)) +
                 Bytes(kTag, Bytes(kTargets, Bytes(kTargetType, "ATTACHMENT") +
                                                 Unsigned(kTagAttachmentUid, kCalibrationUid)) +
                                 Bytes(kSimpleTag, Bytes(kTagName, "K4A_CALIBRATION_FILE") +
                                                       Bytes(kTagString, "calibration.json"))));
  const std::string info =
      Bytes(kInfo, Unsigned(kTimestampScale, 1000) + Bytes(kTitle, "Azure Kinect") +
                       Bytes(kMuxingApp, "rgbdcal") + Bytes(kWritingApp, "rgbdcal"));

  std::string clusters;
  for (size_t k = 0; k < frames.size(); ++k) {
    const RgbdFrame& frame = frames[k];
    if (frame.depth.width() != mode->width || frame.depth.height() != mode->height ||
        frame.depth.data.type() != CV_16UC1 || frame.color.width() != cw ||
        frame.color.height() != ch || frame.color.data.type() != CV_8UC3) {
      throw std::invalid_argument("frame " + std::to_string(k) + " does not match the geometry");
    }
    if (std::abs(frame.depth.depth_units_m - 0.001) > 1e-12) {
      throw std::invalid_argument("the device's depth is in millimetres");
    }
    std::string depth_bytes(static_cast<size_t>(mode->width) * mode->height * 2, '\0');
    for (int v = 0, at = 0; v < mode->height; ++v) {
      const uint16_t* row = frame.depth.data.ptr<uint16_t>(v);
      for (int u = 0; u < mode->width; ++u) {
        depth_bytes[at++] = static_cast<char>(row[u] >> 8);  // b16g: big-endian
        depth_bytes[at++] = static_cast<char>(row[u] & 0xFF);
      }
    }
    std::string color_bytes;
    if (color_fourcc == kMjpg) {
      cv::Mat bgr;
      cv::cvtColor(frame.color.data, bgr, cv::COLOR_RGB2BGR);
      std::vector<uint8_t> jpeg;
      cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality});
      color_bytes.assign(jpeg.begin(), jpeg.end());
    } else if (color_fourcc == kBgra) {
      cv::Mat bgra;
      cv::cvtColor(frame.color.data, bgra, cv::COLOR_RGB2BGRA);
      color_bytes.assign(reinterpret_cast<const char*>(bgra.data), bgra.total() * 4);
    } else {
      // NV12: the Y plane, then U and V interleaved (OpenCV writes I420: planar U, then V).
      cv::Mat i420;
      cv::cvtColor(frame.color.data, i420, cv::COLOR_RGB2YUV_I420);
      const size_t y = static_cast<size_t>(cw) * ch, quarter = y / 4;
      color_bytes.assign(reinterpret_cast<const char*>(i420.data), y);
      for (size_t i = 0; i < quarter; ++i) {
        color_bytes.push_back(static_cast<char>(i420.data[y + i]));
        color_bytes.push_back(static_cast<char>(i420.data[y + quarter + i]));
      }
    }
    const int64_t color_ns = first_ns + static_cast<int64_t>(k * period_ns);
    const int64_t depth_ns = color_ns + options.depth_delay_ns;
    const int64_t cluster_us = (std::min(color_ns, depth_ns) - start_ns) / 1000;
    const auto block = [&](uint64_t track, int64_t device_ns, const std::string& payload) {
      const int64_t relative = (device_ns - start_ns) / 1000 - cluster_us;
      if (relative < INT16_MIN || relative > INT16_MAX) {
        throw std::invalid_argument("depth delay too large for one cluster");
      }
      std::string header;
      header.push_back(static_cast<char>(0x80 | track));
      header.push_back(static_cast<char>((relative >> 8) & 0xFF));
      header.push_back(static_cast<char>(relative & 0xFF));
      header.push_back(static_cast<char>(0x80));  // keyframe, no lacing
      return Bytes(kSimpleBlock, header + payload);
    };
    clusters +=
        Bytes(kCluster, Unsigned(kTimestamp, static_cast<uint64_t>(cluster_us)) +
                            block(1, color_ns, color_bytes) + block(2, depth_ns, depth_bytes));
  }
  const std::string ebml =
      Bytes(kEbml, Unsigned(0x4286, 1) + Unsigned(0x42F7, 1) + Unsigned(0x42F2, 4) +
                       Unsigned(0x42F3, 8) + Bytes(kDocType, "matroska") +
                       Unsigned(kDocTypeVersion, 2) + Unsigned(kDocTypeReadVersion, 2));
  WriteFileAtomically(path, ebml + Bytes(kSegment, info + tracks + attachments + tags + clusters));
}

}  // namespace rgbdcal
