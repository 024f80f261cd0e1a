// rgbdcal inspect FILE.bag [--json]: what a recording holds.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <tuple>

#include "commands.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/io/realsense_bag.h"

namespace rgbdcal::cli {
namespace {

std::string Lower(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower;
}

// "fx ... cy ..., model [k1 k2 p1 p2 k3]" (and a rational lens's k4 k5 k6), indented under a
// stream's line.
void PrintIntrinsics(const Intrinsics& k) {
  std::string lens;
  for (int i = 0; i < LensCoefficientCount(k.model); ++i) {
    char number[32];
    std::snprintf(number, sizeof(number), "%s%g", i > 0 ? " " : "", k.coeffs[i]);
    lens += number;
  }
  std::printf("              fx %.3f fy %.3f cx %.3f cy %.3f, %s [%s]\n", k.fx, k.fy, k.cx, k.cy,
              std::string(DistortionModelName(k.model)).c_str(), lens.c_str());
}

nlohmann::json InspectJson(const RealSenseBagReader& reader) {
  const BagInfo& info = reader.info();
  nlohmann::json streams = nlohmann::json::array();
  for (const BagStreamInfo& stream : info.streams) {
    streams.push_back({{"type", Lower(StreamTypeName(stream.type))},
                       {"name", stream.Name()},
                       {"sensor", stream.sensor_index},
                       {"width", stream.intrinsics.width},
                       {"height", stream.intrinsics.height},
                       {"format", std::string(PixelFormatName(stream.format))},
                       {"fps", stream.fps},
                       {"frames", stream.frame_count},
                       {"intrinsics", IntrinsicsToJson(stream.intrinsics)},
                       {"stream_from_reference", RigidToJson(stream.stream_from_reference)},
                       {"topic", stream.data_topic},
                       {"camera_info_topic", stream.camera_info_topic},
                       {"compression", stream.compression}});
  }
  nlohmann::json options = nlohmann::json::object();
  for (const auto& [sensor, values] : info.options) {
    for (const auto& [name, value] : values) options[std::to_string(sensor)][name] = value;
  }
  nlohmann::json result = {{"file", reader.path().string()},
                           {"layout", info.layout},
                           {"storage", info.storage},
                           {"size_bytes", info.file_size_bytes},
                           {"file_version", info.file_version},
                           {"compression", info.compression},
                           {"chunks", info.chunk_count},
                           {"device",
                            {{"name", info.device.name},
                             {"serial_number", info.device.serial_number},
                             {"product_id", info.device.product_id},
                             {"firmware_version", info.device.firmware_version}}},
                           {"sensors", info.sensor_names},
                           {"streams", streams},
                           {"depth_units", info.depth_units_m},
                           {"depth_units_source", info.depth_units_source},
                           {"duration_s", info.duration_s},
                           {"options", options},
                           {"post_processing", info.post_processing},
                           {"warnings", info.warnings}};
  if (info.layout == "ros" || info.layout == "ros2") {
    result["depth_aligned_to_color"] = info.depth_aligned_to_color;
    result["extrinsics_source"] = info.extrinsics_source;
    result["stereo_baseline_m"] = reader.Geometry().stereo_baseline_m;
    result["baseline_source"] = info.baseline_source;
    nlohmann::json topics = nlohmann::json::array();
    for (const BagImageTopic& topic : info.image_topics) {
      const RosImageTopic& image = topic.image;
      topics.push_back({{"topic", image.topic},
                        {"encoding", image.encoding},
                        {"compression", image.compression},
                        {"width", image.width},
                        {"height", image.height},
                        {"frames", image.frames},
                        {"read_as", topic.read_as},
                        {"not_read_because", topic.not_read_because}});
    }
    result["image_topics"] = topics;
  }
  if (reader.FindStream(StreamType::kDepth) && reader.FindStream(StreamType::kColor)) {
    result["color_from_depth"] = RigidToJson(reader.Geometry().color_from_depth);
  }
  return result;
}

void PrintText(const RealSenseBagReader& reader) {
  const BagInfo& info = reader.info();
  std::printf("file         %s\n", reader.path().string().c_str());
  const bool ros = info.layout == "ros" || info.layout == "ros2";
  if (info.layout == "ros") {
    std::printf("             %.2f MB, a ROS camera driver's topics (rosbag), %u chunks (%s)\n",
                info.file_size_bytes / 1e6, info.chunk_count, info.compression.c_str());
  } else if (info.layout == "ros2") {
    std::printf("             %.2f MB, a ROS 2 camera driver's topics (rosbag2, %s, %s)\n",
                info.file_size_bytes / 1e6, info.storage.c_str(), info.compression.c_str());
  } else {
    std::printf("             %.2f MB, RealSense file version %u, %u chunks (%s)\n",
                info.file_size_bytes / 1e6, info.file_version, info.chunk_count,
                info.compression.c_str());
    std::printf("device       %s, serial %s, product id %s, firmware %s\n",
                info.device.name.c_str(), info.device.serial_number.c_str(),
                info.device.product_id.c_str(), info.device.firmware_version.c_str());
  }
  std::printf("duration     %.3f s\n", info.duration_s);
  std::printf("depth units  %g m (from the %s)\n", info.depth_units_m,
              info.depth_units_source == "trailer"  ? "image trailer"
              : info.depth_units_source == "option" ? "Depth Units option"
              : info.depth_units_source == "rep118" ? "16UC1 encoding: millimetres, REP 118"
              : info.depth_units_source == "rep118_metres"
                  ? "32FC1 encoding: metres (REP 118), read in millimetre steps"
                  : "default: none recorded");
  std::printf("streams\n");
  for (const BagStreamInfo& stream : info.streams) {
    const Intrinsics& k = stream.intrinsics;
    std::printf("  %-11s %dx%d %-5s %3d fps %5zu frames  sensor %d\n", stream.Name().c_str(),
                k.width, k.height, std::string(PixelFormatName(stream.format)).c_str(), stream.fps,
                stream.frame_count, stream.sensor_index);
    if (ros) {
      std::printf("              %s%s%s\n", stream.data_topic.c_str(),
                  stream.compression.empty() ? "" : ", compressed: ", stream.compression.c_str());
    }
    PrintIntrinsics(k);
  }
  if (reader.FindStream(StreamType::kDepth) && reader.FindStream(StreamType::kColor)) {
    const Rigid3d color_from_depth = reader.Geometry().color_from_depth;
    const Eigen::AngleAxisd rotation(color_from_depth.rotation);
    const Eigen::Vector3d t_mm = color_from_depth.translation * 1e3;
    std::printf(
        "color_from_depth  t = [%.3f %.3f %.3f] mm, rotation %.4f deg about [%.3f %.3f %.3f]\n",
        t_mm.x(), t_mm.y(), t_mm.z(), RadToDeg(rotation.angle()), rotation.axis().x(),
        rotation.axis().y(), rotation.axis().z());
  }
  if (ros) {
    // Every image topic, and what became of it: why a topic was not chosen is what a user asks.
    std::printf("image topics\n");
    for (const BagImageTopic& topic : info.image_topics) {
      const RosImageTopic& image = topic.image;
      if (image.encoding.empty()) {
        std::printf("  %s\n", image.topic.c_str());
      } else {
        std::printf("  %s  %s %dx%d, %zu frames%s%s\n", image.topic.c_str(), image.encoding.c_str(),
                    image.width, image.height, image.frames, image.compression.empty() ? "" : ", ",
                    image.compression.c_str());
      }
      if (!topic.read_as.empty()) {
        std::printf("              read as the %s\n", topic.read_as.c_str());
      } else {
        std::printf("              not read: %s\n", topic.not_read_because.c_str());
      }
    }
    std::printf("extrinsics   %s\n", info.extrinsics_source.c_str());
    const double baseline_m = reader.Geometry().stereo_baseline_m;
    if (baseline_m > 0) {
      std::printf("baseline     %.3f mm (%s)\n", baseline_m * 1e3, info.baseline_source.c_str());
    }
  }
  for (const std::string& warning : info.warnings)
    std::printf("warning      %s\n", warning.c_str());
}

// An Azure Kinect recording: the keys of a bag's where they apply (layout "k4a").
nlohmann::json InspectK4aJson(const K4aRecordingSource& source) {
  const K4aRecordingInfo& info = source.info();
  const RgbdGeometry& geometry = source.geometry();
  nlohmann::json streams = nlohmann::json::array();
  for (const auto& [type, intrinsics, format, frames] :
       {std::tuple{"depth", geometry.depth_intrinsics, std::string("Z16"), info.depth_blocks},
        std::tuple{"color", geometry.color_intrinsics, info.color_format, info.color_blocks}}) {
    streams.push_back({{"type", type},
                       {"width", intrinsics.width},
                       {"height", intrinsics.height},
                       {"format", format},
                       {"fps", info.fps},
                       {"frames", frames},
                       {"intrinsics", IntrinsicsToJson(intrinsics)}});
  }
  return {{"file", source.path().string()},
          {"layout", "k4a"},
          {"file_size_bytes", info.file_size_bytes},
          {"duration_s", info.duration_s},
          {"device", {{"serial_number", info.device_serial}}},
          {"depth_mode", info.depth_mode},
          {"color_mode", info.color_mode},
          {"lens_model", info.lens_model},
          {"depth_delay_ns", info.depth_delay_ns},
          {"framesets", source.NumFrames()},
          {"depth_units_m", 0.001},
          {"depth_units_source", "k4a"},
          {"streams", streams},
          {"color_from_depth", RigidToJson(geometry.color_from_depth)},
          {"extrinsics_source", "calibration.json"},
          {"warnings", info.warnings}};
}

void PrintK4aText(const K4aRecordingSource& source) {
  const K4aRecordingInfo& info = source.info();
  const RgbdGeometry& geometry = source.geometry();
  std::printf("file         %s\n", source.path().string().c_str());
  std::printf("             %.2f MB, an Azure Kinect recording (k4arecorder's Matroska)%s%s\n",
              info.file_size_bytes / 1e6, info.device_serial.empty() ? "" : ", serial ",
              info.device_serial.c_str());
  std::printf("duration     %.3f s, %zu framesets at %.2f fps (depth delay %lld ns)\n",
              info.duration_s, source.NumFrames(), info.fps,
              static_cast<long long>(info.depth_delay_ns));
  std::printf("modes        depth %s, colour %s\n", info.depth_mode.c_str(),
              info.color_mode.empty() ? info.color_format.c_str() : info.color_mode.c_str());
  std::printf("depth units  0.001 m (the device's millimetres)\n");
  std::printf("streams\n");
  for (const auto& [name, k, format, frames] :
       {std::tuple{"Depth", geometry.depth_intrinsics, std::string("Z16"), info.depth_blocks},
        std::tuple{"Color", geometry.color_intrinsics, info.color_format, info.color_blocks}}) {
    std::printf("  %-11s %dx%d %-5s %5zu frames\n", name, k.width, k.height, format.c_str(),
                frames);
    PrintIntrinsics(k);
  }
  const Eigen::AngleAxisd rotation(geometry.color_from_depth.rotation);
  const Eigen::Vector3d t_mm = geometry.color_from_depth.translation * 1e3;
  std::printf(
      "color_from_depth  t = [%.3f %.3f %.3f] mm, rotation %.4f deg (calibration.json, "
      "%s)\n",
      t_mm.x(), t_mm.y(), t_mm.z(), RadToDeg(rotation.angle()), info.lens_model.c_str());
  for (const std::string& warning : info.warnings)
    std::printf("warning      %s\n", warning.c_str());
}

}  // namespace

CommandAction SetupInspect(CLI::App& app, const GlobalOptions&) {
  struct State {
    std::string file;
    bool json = false;
    bool verify = false;
  };
  auto state = std::make_shared<State>();
  app.add_option("FILE", state->file,
                 "RealSense recording (.bag), a ROS camera driver's (rosbag record of "
                 "realsense-ros's topics; ROS 2: the rosbag2 folder, or its .mcap or .db3 file), "
                 "or an Azure Kinect's (.mkv)")
      ->required();
  app.add_flag("--json", state->json, "Print one JSON object on stdout (keys: see README)");
  app.add_flag("--verify", state->verify,
               "Also read and decode every frame (inspect alone reads the index, so damage inside "
               "the compressed frames shows only here)");
  return [state] {
    if (IsK4aRecordingPath(state->file)) {
      const K4aRecordingSource source(state->file);
      size_t verified = 0;
      for (size_t k = 0; state->verify && k < source.NumFrames(); ++k, verified += 2) {
        source.ReadFrame(k);  // throws InputError naming the file and the frame
      }
      if (state->json) {
        nlohmann::json json = InspectK4aJson(source);
        if (state->verify) json["verified_frames"] = verified;
        std::cout << json.dump(2) << "\n";
      } else {
        PrintK4aText(source);
        if (state->verify)
          std::printf("verified     every frame read and decoded (%zu)\n", verified);
      }
      return 0;
    }
    const RealSenseBagReader reader(state->file);
    size_t verified = 0;
    if (state->verify) {
      // Throws InputError naming the file and the frame that cannot be read.
      for (const BagStreamInfo& stream : reader.info().streams) {
        for (size_t k = 0; k < stream.frame_count; ++k, ++verified) reader.ReadFrame(stream, k);
      }
    }
    if (state->json) {
      nlohmann::json json = InspectJson(reader);
      if (state->verify) json["verified_frames"] = verified;
      std::cout << json.dump(2) << "\n";
    } else {
      PrintText(reader);
      if (state->verify) std::printf("verified     every frame read and decoded (%zu)\n", verified);
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
