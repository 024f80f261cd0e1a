// libFuzzer target: a sensor_msgs/CompressedImage's format and data, as image_transport's plugins
// write them, through the decoder the recordings' readers use. The input is the format string, a
// newline, then the data. Every input must either decode to an image of at most 64x64 pixels whose
// fields agree with its pixels, or be refused with MessageFormatError; anything else (a crash, a
// hang, another exception, an allocation beyond the stated size) is a finding.
#include <opencv2/core.hpp>

#include "fuzz_util.h"
#include "rgbdcal/io/ros_compressed_image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rgbdcal::internal;
  const std::string_view text = rgbdcal::fuzz::AsText(data, size);
  const size_t newline = text.find('\n');
  if (newline == std::string_view::npos) return 0;
  RsCompressedImage message;
  message.format = std::string(text.substr(0, newline));
  message.data.assign(data + newline + 1, data + size);
  RsImage image;
  try {
    image = DecompressImage(message, 64, 64);
  } catch (const MessageFormatError&) {
    return 0;
  }
  FUZZ_CHECK(image.width >= 1 && image.width <= 64 && image.height >= 1 && image.height <= 64);
  FUZZ_CHECK(image.pixels.cols == static_cast<int>(image.width));
  FUZZ_CHECK(image.pixels.rows == static_cast<int>(image.height));
  int bytes_per_pixel = 0, cv_type = 0;
  FUZZ_CHECK(EncodingLayout(image.encoding, &bytes_per_pixel, &cv_type));
  FUZZ_CHECK(image.pixels.type() == cv_type);
  FUZZ_CHECK(image.step == image.width * static_cast<uint32_t>(bytes_per_pixel));
  // What RVL decodes, RVL encodes and decodes back unchanged (the codec is lossless).
  if (ParseCompressedFormat(message.format).codec == ImageCodec::kRvl) {
    const cv::Mat depth = image.pixels.clone();
    const std::vector<uint8_t> again = EncodeRvl(depth.ptr<uint16_t>(), depth.total());
    cv::Mat decoded(depth.size(), CV_16UC1);
    DecodeRvl(again.data(), again.size(), decoded.ptr<uint16_t>(), decoded.total());
    FUZZ_CHECK(cv::countNonZero(decoded != depth) == 0);
  }
  return 0;
}
