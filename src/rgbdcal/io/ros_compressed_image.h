// sensor_msgs/CompressedImage as ROS's image_transport plugins write it, for recordings of a camera
// driver whose images were recorded compressed (to save the disk: raw 1280x720 colour and depth
// at 30 fps is 138 MB/s):
//
//   <image topic>/compressed       compressed_image_transport: the colour image as JPEG (lossy) or
//                                  PNG; format "rgb8; jpeg compressed bgr8" (older drivers write
//                                  just "jpeg" or "png", the pixels then being BGR).
//   <image topic>/compressedDepth  compressed_depth_image_transport: 16-bit depth, lossless;
//                                  format "16UC1; compressedDepth png" or "... rvl" (older: just
//                                  "16UC1; compressedDepth", PNG). The data begins with a 12-byte
//                                  configuration {int32 format, float32 quantisation[2]}, which
//                                  carries nothing for 16-bit depth; then the PNG, or for RVL the
//                                  width and height (uint32 each) and the RVL stream.
//
// The RVL codec (A. D. Wilson, "Fast lossless depth image compression", ISS 2017) is written here:
// Debian packages no library for it. Each value is a variable-length code of 3-bit groups (least
// significant first) in nibbles whose high bit says another follows; the nibbles fill 32-bit
// little-endian words from their most significant end. The stream alternates a run of zeros and
// a run of non-zeros, each run's length a code, each non-zero the zigzag code of its difference to
// the previous non-zero.
//
// RsCompressedImage (realsense_msgs.h) is the message, ROS 1 and ROS 2 (ros2_cdr.h). Every decoder
// here checks what it reads against the bytes it has and the image size it expects
// before it allocates, so a corrupt message costs an error, not memory. Internal to io/.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rgbdcal/io/realsense_msgs.h"

namespace rgbdcal::internal {

enum class ImageCodec { kJpeg, kPng, kRvl };
const char* ImageCodecName(ImageCodec codec);  // "jpeg", "png", "rvl"

// What a CompressedImage's format string says.
struct CompressedFormat {
  ImageCodec codec = ImageCodec::kPng;
  // The image's encoding before compression ("rgb8", "16UC1"); for an old colour format that
  // names only the codec, "bgr8" (or "mono8" when the picture decodes to one channel).
  std::string encoding;
  bool depth_transport = false;  // compressedDepth: the 12-byte configuration comes first
  // Colour: the decoded picture's channels are in B, G, R order (the compressor was given BGR).
  bool decoded_bgr = true;
  bool lossless() const { return codec != ImageCodec::kJpeg; }
  std::string Describe() const;  // "jpeg (lossy) of rgb8", "png of 16UC1"
};

// Parses `format`: compressedDepth's when it names "compressedDepth", else compressed's. Throws
// MessageFormatError naming what is not read (another codec, a 32FC1 inverse-depth image, ...).
CompressedFormat ParseCompressedFormat(const std::string& format);

// The width and height a PNG's or JPEG's header states, without decoding it; throws
// MessageFormatError when the bytes are neither or the header is cut.
void CompressedImageSize(const uint8_t* data, size_t size, ImageCodec codec, uint32_t* width,
                         uint32_t* height);

// Decodes the message into an RsImage with its stamp and frame id, its encoding and pixels as an
// uncompressed message would have them: colour as rgb8 or bgr8 (CV_8UC3, the channel order the
// encoding names), rgba8 or bgra8 (CV_8UC4); depth 16UC1 or mono16 (CV_16UC1). A picture larger
// than max_width x max_height is refused before it is decoded. Throws MessageFormatError.
RsImage DecompressImage(const RsCompressedImage& message, uint32_t max_width = 4096,
                        uint32_t max_height = 4096);

// The reverse, as the plugins publish: colour (rgb8 CV_8UC3) as "rgb8; jpeg compressed bgr8" or
// "rgb8; png compressed bgr8" on .../compressed; depth (16UC1 CV_16UC1) as "16UC1; compressedDepth
// png" or "... rvl" on .../compressedDepth. `jpeg_quality` 1..100.
RsCompressedImage CompressImage(const RsImage& image, ImageCodec codec, int jpeg_quality = 95);

// RVL of `count` 16-bit values.
std::vector<uint8_t> EncodeRvl(const uint16_t* values, size_t count);
// Decodes exactly `count` values into `out`; throws MessageFormatError when the stream ends early
// or a run would overrun the image.
void DecodeRvl(const uint8_t* data, size_t size, uint16_t* out, size_t count);

// The image topic a compressed topic carries: its name without a trailing "/compressed" or
// "/compressedDepth" ("/camera/color/image_raw/compressed" -> "/camera/color/image_raw").
std::string UncompressedTopicOf(const std::string& topic);

}  // namespace rgbdcal::internal
