// Reading RealSense recordings (issue: RealSense recordings).
//
// BM_BagReadAllFrames reads every frame of a 30-frame 1280x720 depth + colour LZ4 recording,
// opening included; BM_BagLz4DecompressOnly decompresses the same file's LZ4 chunk payloads,
// already in memory, with liblz4's frame decoder: the floor any reader of this file pays. Both
// report bytes_per_second of pixel data (30 x (1280 x 720 x 2 + 1280 x 720 x 3) bytes), so their
// ratio is the reader's overhead. BM_BagIterate300Frames streams a 300-frame recording frame by
// frame and reports the process's peak resident memory (run it alone for a meaningful figure:
// --benchmark_filter=BM_BagIterate300Frames). BM_RosBagReadAllFrames reads the same 30 frames
// recorded as a ROS camera driver records them (ros_camera_bag.h), opening included: its ratio to
// BM_BagReadAllFrames is what that layout costs. BM_Ros2Mcap*ReadAllFrames do the same for ROS 2
// recordings, raw and through image_transport's compressions; BM_DecompressFrame times each codec
// on one frame.
#include <benchmark/benchmark.h>
#include <lz4frame.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "rgbdcal/io/bag_container.h"
#include "rgbdcal/io/k4a_recording.h"
#include "rgbdcal/io/realsense_bag.h"
#include "rgbdcal/io/ros_camera_bag.h"
#include "rgbdcal/io/ros_compressed_image.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 1280, kHeight = 720;

// D415-like content, so LZ4 compresses it as it would a real recording: a tilted plane at ~1 m with
// per-pixel noise for depth, a textured gradient with sensor noise for colour.
RgbdFrame SyntheticFrame(int k, std::mt19937& rng) {
  std::normal_distribution<double> depth_noise(0, 1.5);
  std::normal_distribution<double> color_noise(0, 3);
  RgbdFrame frame;
  frame.depth = DepthImage(kWidth, kHeight, 0.001);
  frame.color = ColorImage(kWidth, kHeight);
  for (int v = 0; v < kHeight; ++v) {
    auto* depth = frame.depth.data.ptr<uint16_t>(v);
    auto* color = frame.color.data.ptr<cv::Vec3b>(v);
    for (int u = 0; u < kWidth; ++u) {
      depth[u] = u < 52 ? 0 : static_cast<uint16_t>(900 + 0.2 * u + 0.1 * v + depth_noise(rng));
      const int checker = ((u / 40 + v / 40 + k) % 2) * 120;
      for (int c = 0; c < 3; ++c) {
        color[u][c] = cv::saturate_cast<uint8_t>(60 + checker + 20 * c + color_noise(rng));
      }
    }
  }
  frame.depth.stamp = {static_cast<uint64_t>(k), 33.3 * k};
  frame.color.stamp = {static_cast<uint64_t>(k), 33.3 * k + 1};
  return frame;
}

RgbdGeometry BenchGeometry() {
  RgbdGeometry geometry;
  geometry.depth_intrinsics = {
      kWidth, kHeight, 942.8, 942.8, 640, 360, DistortionModel::kBrownConrady, {}};
  geometry.color_intrinsics = {
      kWidth, kHeight, 921, 920, 641, 359, DistortionModel::kInverseBrownConrady, {}};
  geometry.color_from_depth.translation = Eigen::Vector3d(0.015, 0, 0);
  return geometry;
}

// Eight distinct frames: the content statistics matter, not uniqueness, and generating 300 noisy
// frames would dominate the set-up.
std::vector<RgbdFrame> DistinctFrames(int frames) {
  std::mt19937 rng(415);
  std::vector<RgbdFrame> distinct;
  for (int k = 0; k < std::min(frames, 8); ++k) distinct.push_back(SyntheticFrame(k, rng));
  return distinct;
}

fs::path WriteRecording(int frames) {
  const fs::path path = fs::temp_directory_path() / ("rgbdcal_bench_" + std::to_string(frames) +
                                                     "_" + std::to_string(::getpid()) + ".bag");
  if (fs::exists(path)) return path;
  const RgbdGeometry geometry = BenchGeometry();
  RealSenseBagWriter writer(path);
  const int depth = writer.AddStream(StreamType::kDepth, 0, PixelFormat::kZ16,
                                     geometry.depth_intrinsics, Rigid3d::Identity());
  const int color = writer.AddStream(StreamType::kColor, 0, PixelFormat::kRgb8,
                                     geometry.color_intrinsics, geometry.color_from_depth);
  const std::vector<RgbdFrame> distinct = DistinctFrames(frames);
  for (int k = 0; k < frames; ++k) {
    const RgbdFrame& frame = distinct[static_cast<size_t>(k) % distinct.size()];
    const uint64_t t = 1000 + static_cast<uint64_t>(k) * 33333333;
    writer.WriteFrame(depth, frame.depth.data, {static_cast<uint64_t>(k), t * 1e-6}, t);
    writer.WriteFrame(color, frame.color.data, {static_cast<uint64_t>(k), t * 1e-6 + 1},
                      t + 1000000);
  }
  writer.Close();
  return path;
}

// The same frames as realsense-ros records them: raw depth, colour and /tf_static; in a ROS 1 bag
// ("rosbag") or a rosbag2 folder ("mcap" with zstd chunks, rosbag2's default, or "sqlite3").
// `color_transport` and `depth_transport` as RosCameraBagOptions's (image_transport's plugins).
fs::path WriteRosRecording(int frames, const std::string& storage = "rosbag",
                           const std::string& color_transport = "raw",
                           const std::string& depth_transport = "raw") {
  const fs::path path = fs::temp_directory_path() /
                        ("rgbdcal_bench_ros_" + storage + "_" + color_transport + "_" +
                         depth_transport + "_" + std::to_string(frames) + "_" +
                         std::to_string(::getpid()) + (storage == "rosbag" ? ".bag" : ""));
  if (fs::exists(path)) return path;
  RosCameraBagOptions options;
  options.storage = storage;
  options.color_transport = color_transport;
  options.depth_transport = depth_transport;
  RosCameraBagWriter writer(path, BenchGeometry(), options);
  const std::vector<RgbdFrame> distinct = DistinctFrames(frames);
  for (int k = 0; k < frames; ++k) {
    RgbdFrame frame = distinct[static_cast<size_t>(k) % distinct.size()];
    const uint64_t t = 1000 + static_cast<uint64_t>(k) * 33333333;
    frame.depth.stamp = {static_cast<uint64_t>(k), t * 1e-6};
    frame.color.stamp = {static_cast<uint64_t>(k), t * 1e-6 + 1};
    writer.WriteDepth(frame.depth, t);
    writer.WriteColor(frame.color, t + 1000000);
  }
  writer.Close();
  return path;
}

// Written once per process and removed at exit.
struct TemporaryRecording {
  explicit TemporaryRecording(fs::path written) : path(std::move(written)) {}
  ~TemporaryRecording() {
    std::error_code ec;
    fs::remove_all(path, ec);  // a file, or a rosbag2 folder
  }
  fs::path path;
};

const fs::path& Recording30() {
  static const TemporaryRecording recording(WriteRecording(30));
  return recording.path;
}

const fs::path& RosRecording30() {
  static const TemporaryRecording recording(WriteRosRecording(30));
  return recording.path;
}

const fs::path& Ros2McapRecording30() {
  static const TemporaryRecording recording(WriteRosRecording(30, "mcap"));
  return recording.path;
}

const fs::path& Ros2SqliteRecording30() {
  static const TemporaryRecording recording(WriteRosRecording(30, "sqlite3"));
  return recording.path;
}

// realsense-ros through image_transport: colour PNG or JPEG (quality 95), depth PNG or RVL.
const fs::path& Ros2McapPngRvlRecording30() {
  static const TemporaryRecording recording(WriteRosRecording(30, "mcap", "png", "rvl"));
  return recording.path;
}
const fs::path& Ros2McapJpegPngRecording30() {
  static const TemporaryRecording recording(WriteRosRecording(30, "mcap", "jpeg", "png"));
  return recording.path;
}

constexpr int64_t kPixelBytesPerFrame = int64_t{kWidth} * kHeight * (2 + 3);

void ReadAllFrames(benchmark::State& state, const fs::path& path) {
  size_t frames = 0;
  uint64_t file_bytes = 0;
  for (auto _ : state) {
    const RealSenseBagReader reader(path);
    file_bytes = reader.info().file_size_bytes;
    frames = 0;
    for (const BagStreamInfo& stream : reader.info().streams) {
      for (size_t k = 0; k < stream.frame_count; ++k) {
        benchmark::DoNotOptimize(reader.ReadFrame(stream, k).data.data);
        ++frames;
      }
    }
  }
  state.SetBytesProcessed(state.iterations() * 30 * kPixelBytesPerFrame);
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["file_mb"] = static_cast<double>(file_bytes) / 1e6;
}

void BM_BagReadAllFrames(benchmark::State& state) { ReadAllFrames(state, Recording30()); }
BENCHMARK(BM_BagReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RosBagReadAllFrames(benchmark::State& state) { ReadAllFrames(state, RosRecording30()); }
BENCHMARK(BM_RosBagReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Ros2McapReadAllFrames(benchmark::State& state) {
  ReadAllFrames(state, Ros2McapRecording30());
}
BENCHMARK(BM_Ros2McapReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Ros2SqliteReadAllFrames(benchmark::State& state) {
  ReadAllFrames(state, Ros2SqliteRecording30());
}
BENCHMARK(BM_Ros2SqliteReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Ros2McapCompressedPngRvlReadAllFrames(benchmark::State& state) {
  ReadAllFrames(state, Ros2McapPngRvlRecording30());
}
BENCHMARK(BM_Ros2McapCompressedPngRvlReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Ros2McapCompressedJpegPngReadAllFrames(benchmark::State& state) {
  ReadAllFrames(state, Ros2McapJpegPngRecording30());
}
BENCHMARK(BM_Ros2McapCompressedJpegPngReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same 30 colour frames as an Azure Kinect records them (k4arecorder's .mkv: MJPG colour at
// quality 95, 640x576 NFOV_UNBINNED depth cut from the synthetic depth, big-endian), opened and
// every frameset read and decoded. Its depth has 0.4x the pixels of the 1280x720 recordings'.
void BM_K4aReadAllFrames(benchmark::State& state) {
  static const TemporaryRecording recording([] {
    const fs::path path =
        fs::temp_directory_path() / ("rgbdcal_bench_k4a_" + std::to_string(::getpid()) + ".mkv");
    RgbdGeometry geometry = BenchGeometry();
    geometry.depth_intrinsics.width = 640;
    geometry.depth_intrinsics.height = 576;
    geometry.depth_intrinsics.cx = 320;
    geometry.depth_intrinsics.cy = 288;
    geometry.depth_intrinsics.model = DistortionModel::kNone;
    std::vector<RgbdFrame> frames;
    const std::vector<RgbdFrame> distinct = DistinctFrames(30);
    for (int k = 0; k < 30; ++k) {
      RgbdFrame frame = distinct[static_cast<size_t>(k) % distinct.size()];
      frame.depth.data = frame.depth.data(cv::Rect(320, 72, 640, 576)).clone();
      frames.push_back(std::move(frame));
    }
    WriteK4aRecording(path, geometry, frames);
    return path;
  }());
  size_t frames = 0;
  for (auto _ : state) {
    const K4aRecordingSource source(recording.path);
    frames = source.NumFrames();
    for (size_t k = 0; k < frames; ++k) {
      benchmark::DoNotOptimize(source.ReadFrame(k).color.data.data);
    }
  }
  state.counters["frames"] = static_cast<double>(frames * 2);
  state.counters["file_mb"] = static_cast<double>(fs::file_size(recording.path)) / 1e6;
}
BENCHMARK(BM_K4aReadAllFrames)->Unit(benchmark::kMillisecond)->UseRealTime();

// One 1280x720 frame of the synthetic content through image_transport's codecs (decoding only):
// 0 depth PNG, 1 depth RVL, 2 colour PNG, 3 colour JPEG (quality 95). compressed_ratio is the raw
// pixels' bytes over the message's.
void BM_DecompressFrame(benchmark::State& state) {
  std::mt19937 rng(415);
  const RgbdFrame frame = SyntheticFrame(0, rng);
  const int variant = static_cast<int>(state.range(0));
  internal::RsImage image;
  image.encoding = variant < 2 ? "16UC1" : "rgb8";
  image.pixels = variant < 2 ? frame.depth.data : frame.color.data;
  const internal::ImageCodec codec = variant == 1   ? internal::ImageCodec::kRvl
                                     : variant == 3 ? internal::ImageCodec::kJpeg
                                                    : internal::ImageCodec::kPng;
  const internal::RsCompressedImage message = internal::CompressImage(image, codec, 95);
  for (auto _ : state) {
    benchmark::DoNotOptimize(internal::DecompressImage(message).pixels.data);
  }
  const double raw_bytes = static_cast<double>(image.pixels.total() * image.pixels.elemSize());
  state.SetLabel(std::string(variant < 2 ? "depth " : "colour ") + internal::ImageCodecName(codec));
  state.counters["compressed_ratio"] = raw_bytes / static_cast<double>(message.data.size());
}
BENCHMARK(BM_DecompressFrame)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BagLz4DecompressOnly(benchmark::State& state) {
  const fs::path& path = Recording30();
  const BagContainerInfo container = ScanBagContainer(path);
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<char>> payloads;
  size_t largest = 0;
  for (const BagChunk& chunk : container.chunks) {
    if (chunk.compression != "lz4") continue;
    std::vector<char> bytes(chunk.data_bytes);
    in.seekg(static_cast<std::streamoff>(chunk.data_offset));
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    payloads.push_back(std::move(bytes));
    largest = std::max<size_t>(largest, chunk.uncompressed_bytes);
  }
  std::vector<char> output(largest);
  LZ4F_dctx* context = nullptr;
  LZ4F_createDecompressionContext(&context, LZ4F_VERSION);
  for (auto _ : state) {
    for (const std::vector<char>& payload : payloads) {
      LZ4F_resetDecompressionContext(context);
      size_t out_size = output.size(), in_size = payload.size();
      const size_t status =
          LZ4F_decompress(context, output.data(), &out_size, payload.data(), &in_size, nullptr);
      if (LZ4F_isError(status)) state.SkipWithError(LZ4F_getErrorName(status));
      benchmark::DoNotOptimize(output.data());
    }
  }
  LZ4F_freeDecompressionContext(context);
  state.SetBytesProcessed(state.iterations() * 30 * kPixelBytesPerFrame);
  state.counters["chunks"] = static_cast<double>(payloads.size());
}
BENCHMARK(BM_BagLz4DecompressOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // kilobytes on Linux
}

void BM_BagIterate300Frames(benchmark::State& state) {
  const fs::path path = WriteRecording(300);
  const double before_mb = PeakRssMb();
  for (auto _ : state) {
    const RealSenseBagReader reader(path);
    for (size_t k = 0; k < reader.FrameSetCount(); ++k) {
      benchmark::DoNotOptimize(reader.ReadFrameSet(k).frame.depth.data.data);
    }
  }
  state.counters["peak_rss_mb"] = PeakRssMb();
  state.counters["peak_rss_before_mb"] = before_mb;
  state.counters["file_mb"] = static_cast<double>(fs::file_size(path)) / 1e6;
  state.SetBytesProcessed(state.iterations() * 300 * kPixelBytesPerFrame);
  fs::remove(path);
}
BENCHMARK(BM_BagIterate300Frames)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace rgbdcal
