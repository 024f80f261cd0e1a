#include "rgbdcal/io/ros_compressed_image.h"

#include <zlib.h>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "rgbdcal/util/error.h"

namespace rgbdcal::internal {
namespace {

// compressed_depth_image_transport's ConfigHeader: int32 format, float32 depthParam[2].
constexpr size_t kDepthConfigBytes = 12;
constexpr char kCompressed[] = "/compressed";
constexpr char kCompressedDepth[] = "/compressedDepth";

[[noreturn]] void Fail(const std::string& what) {
  throw MessageFormatError("sensor_msgs/CompressedImage: " + what);
}

std::string Trim(const std::string& text) {
  const size_t first = text.find_first_not_of(' ');
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(' ') - first + 1);
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

uint32_t BigEndian32(const uint8_t* at) {
  return static_cast<uint32_t>(at[0]) << 24 | static_cast<uint32_t>(at[1]) << 16 |
         static_cast<uint32_t>(at[2]) << 8 | at[3];
}
uint32_t LittleEndian32(const uint8_t* at) {
  return static_cast<uint32_t>(at[3]) << 24 | static_cast<uint32_t>(at[2]) << 16 |
         static_cast<uint32_t>(at[1]) << 8 | at[0];
}
void PutLittleEndian32(uint32_t value, std::vector<uint8_t>* out) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(value >> (8 * i)));
}

std::optional<ImageCodec> CodecNamed(const std::string& name) {
  if (name == "jpeg" || name == "jpg") return ImageCodec::kJpeg;
  if (name == "png") return ImageCodec::kPng;
  if (name == "rvl") return ImageCodec::kRvl;
  return std::nullopt;
}

// Reads RVL's nibbles from the most significant end of little-endian 32-bit words.
class NibbleReader {
 public:
  NibbleReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  // One variable-length code: 3-bit groups, least significant first, while the nibble's high bit
  // is set. At most 11 nibbles (33 bits), more than any run or difference of a 16-bit image.
  uint64_t Value() {
    uint64_t value = 0;
    for (int shift = 0;; shift += 3) {
      if (shift > 30) Fail("RVL: a code longer than 11 nibbles (corrupt data)");
      const uint32_t nibble = Nibble();
      value |= static_cast<uint64_t>(nibble & 0x7) << shift;
      if (!(nibble & 0x8)) return value;
    }
  }

 private:
  uint32_t Nibble() {
    if (left_ == 0) {
      if (size_ - pos_ < 4) {
        Fail("RVL: the stream ends (" + std::to_string(size_) + " bytes) before the image does");
      }
      word_ = LittleEndian32(data_ + pos_);
      pos_ += 4;
      left_ = 8;
    }
    const uint32_t nibble = word_ >> 28;
    word_ <<= 4;
    --left_;
    return nibble;
  }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  uint32_t word_ = 0;
  int left_ = 0;
};

class NibbleWriter {
 public:
  void Value(uint64_t value) {
    do {
      uint32_t nibble = value & 0x7;
      value >>= 3;
      if (value) nibble |= 0x8;
      word_ = word_ << 4 | nibble;
      if (++count_ == 8) Flush();
    } while (value);
  }
  std::vector<uint8_t> Finish() {
    if (count_ > 0) {
      word_ <<= 4 * (8 - count_);
      Flush();
    }
    return std::move(bytes_);
  }

 private:
  void Flush() {
    PutLittleEndian32(word_, &bytes_);
    word_ = 0;
    count_ = 0;
  }
  std::vector<uint8_t> bytes_;
  uint32_t word_ = 0;
  int count_ = 0;
};

// The size a JPEG's first frame header (SOF0..SOF15 but DHT, JPG and DAC) states.
void JpegSize(const uint8_t* data, size_t size, uint32_t* width, uint32_t* height) {
  if (size < 4 || data[0] != 0xFF || data[1] != 0xD8) Fail("not a JPEG (no start-of-image)");
  size_t pos = 2;
  while (pos + 4 <= size) {
    if (data[pos] != 0xFF) Fail("JPEG: no marker at byte " + std::to_string(pos));
    const uint8_t marker = data[pos + 1];
    if (marker == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length
      pos += 2;
      continue;
    }
    const size_t length = static_cast<size_t>(data[pos + 2]) << 8 | data[pos + 3];
    if (length < 2) Fail("JPEG: a segment of length " + std::to_string(length));
    const bool frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame) {
      if (length < 8 || pos + 2 + length > size) break;
      *height = static_cast<uint32_t>(data[pos + 5]) << 8 | data[pos + 6];
      *width = static_cast<uint32_t>(data[pos + 7]) << 8 | data[pos + 8];
      return;
    }
    if (marker == 0xDA || marker == 0xD9) Fail("JPEG: image data before any frame header");
    pos += 2 + length;
  }
  Fail("JPEG: cut before its frame header");
}

// Walks a PNG's chunks to its IEND, checking each one's length and CRC: a cut or damaged PNG is
// then refused here, in one message, rather than by libpng, which prints its error on stderr.
void CheckPngChunks(const uint8_t* data, size_t size) {
  size_t pos = 8;  // after the signature CompressedImageSize checked
  while (true) {
    if (size - pos < 12) Fail("PNG of " + std::to_string(size) + " bytes is cut (no IEND chunk)");
    const uint32_t length = BigEndian32(data + pos);
    if (length > size - pos - 12) {
      Fail("PNG: a chunk of " + std::to_string(length) + " bytes at byte " + std::to_string(pos) +
           " runs past the end (" + std::to_string(size) + " bytes): cut or damaged");
    }
    const uint8_t* type = data + pos + 4;
    const uint32_t crc = static_cast<uint32_t>(::crc32(0L, type, 4 + length));
    if (crc != BigEndian32(type + 4 + length)) {
      Fail("PNG: the CRC of chunk '" + std::string(reinterpret_cast<const char*>(type), 4) +
           "' at byte " + std::to_string(pos) + " does not match: damaged data");
    }
    if (std::memcmp(type, "IEND", 4) == 0) return;
    pos += 12 + length;
  }
}

}  // namespace

const char* ImageCodecName(ImageCodec codec) {
  switch (codec) {
    case ImageCodec::kJpeg:
      return "jpeg";
    case ImageCodec::kPng:
      return "png";
    case ImageCodec::kRvl:
      return "rvl";
  }
  return "?";
}

std::string CompressedFormat::Describe() const {
  return std::string(ImageCodecName(codec)) + (lossless() ? "" : " (lossy)") + " of " + encoding;
}

CompressedFormat ParseCompressedFormat(const std::string& format) {
  CompressedFormat parsed;
  const size_t semicolon = format.find(';');
  if (format.find("compressedDepth") != std::string::npos) {
    // "16UC1; compressedDepth", "16UC1; compressedDepth png", "16UC1; compressedDepth rvl".
    parsed.depth_transport = true;
    parsed.encoding = Trim(format.substr(0, semicolon));
    const std::string rest =
        semicolon == std::string::npos ? "" : Trim(format.substr(semicolon + 1));
    if (rest.rfind("compressedDepth", 0) != 0) Fail("unknown format '" + format + "'");
    const std::string codec = Trim(rest.substr(std::string("compressedDepth").size()));
    const std::optional<ImageCodec> named = codec.empty() ? ImageCodec::kPng : CodecNamed(codec);
    if (!named || *named == ImageCodec::kJpeg) {
      Fail("compressedDepth in '" + codec + "' is not read (png and rvl are)");
    }
    parsed.codec = *named;
    if (parsed.encoding == "32FC1") {
      Fail(
          "32FC1 depth, which compressedDepth quantises as inverse depth (lossy), is not read: "
          "record the driver's 16UC1 depth");
    }
    if (parsed.encoding != "16UC1" && parsed.encoding != "mono16") {
      Fail("compressedDepth of '" + parsed.encoding + "' is not read (16UC1 and mono16 are)");
    }
    return parsed;
  }
  if (semicolon == std::string::npos) {
    // An old compressed_image_transport: the codec alone, the picture in BGR.
    const std::optional<ImageCodec> named = CodecNamed(Trim(format));
    if (!named || *named == ImageCodec::kRvl) {
      Fail("format '" + format + "' is not read (jpeg and png are)");
    }
    parsed.codec = *named;
    parsed.encoding = "bgr8";
    return parsed;
  }
  // "rgb8; jpeg compressed bgr8": encoding; codec "compressed" the channel order given to it.
  parsed.encoding = Trim(format.substr(0, semicolon));
  const std::string rest = Trim(format.substr(semicolon + 1));
  const size_t space = rest.find(' ');
  const std::string codec = rest.substr(0, space);
  const std::optional<ImageCodec> named = CodecNamed(codec);
  if (!named || *named == ImageCodec::kRvl) {
    Fail("compressed images in '" + codec + "' are not read (jpeg and png are): format '" + format +
         "'");
  }
  parsed.codec = *named;
  parsed.decoded_bgr = rest.find("compressed bgr") != std::string::npos;
  return parsed;
}

void CompressedImageSize(const uint8_t* data, size_t size, ImageCodec codec, uint32_t* width,
                         uint32_t* height) {
  if (codec == ImageCodec::kJpeg) {
    JpegSize(data, size, width, height);
    return;
  }
  THROW_CHECK(codec == ImageCodec::kPng) << "RVL states its size before its stream";
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (size < 8 || std::memcmp(data, kSignature, 8) != 0) Fail("not a PNG (no PNG signature)");
  if (size < 24 || std::memcmp(data + 12, "IHDR", 4) != 0) Fail("PNG: cut before its header");
  *width = BigEndian32(data + 16);
  *height = BigEndian32(data + 20);
}

RsImage DecompressImage(const RsCompressedImage& message, uint32_t max_width, uint32_t max_height) {
  const CompressedFormat format = ParseCompressedFormat(message.format);
  RsImage image;
  image.seq = message.seq;
  image.stamp_sec = message.stamp_sec;
  image.stamp_nsec = message.stamp_nsec;
  image.frame_id = message.frame_id;
  const uint8_t* data = message.data.data();
  size_t size = message.data.size();
  if (format.depth_transport) {
    if (size < kDepthConfigBytes) {
      Fail("compressedDepth data of " + std::to_string(size) +
           " bytes is shorter than its 12-byte configuration");
    }
    data += kDepthConfigBytes;
    size -= kDepthConfigBytes;
  }
  uint32_t width = 0, height = 0;
  if (format.codec == ImageCodec::kRvl) {
    if (size < 8) Fail("RVL data of " + std::to_string(size) + " bytes, without its size");
    width = LittleEndian32(data);
    height = LittleEndian32(data + 4);
  } else {
    CompressedImageSize(data, size, format.codec, &width, &height);
  }
  if (width == 0 || height == 0 || width > max_width || height > max_height) {
    Fail(std::string(ImageCodecName(format.codec)) + " image of " + std::to_string(width) + "x" +
         std::to_string(height) + " pixels (at most " + std::to_string(max_width) + "x" +
         std::to_string(max_height) + " is read)");
  }

  cv::Mat decoded;
  if (format.codec == ImageCodec::kRvl) {
    decoded.create(static_cast<int>(height), static_cast<int>(width), CV_16UC1);
    DecodeRvl(data + 8, size - 8, decoded.ptr<uint16_t>(), decoded.total());
  } else {
    if (format.codec == ImageCodec::kPng) CheckPngChunks(data, size);
    if (format.codec == ImageCodec::kJpeg) {
      // libjpeg fills a cut picture with grey and only warns: a whole JPEG ends with its
      // end-of-image marker (some writers pad it with zeros).
      size_t end = size;
      while (end > 2 && data[end - 1] == 0) --end;
      if (end < 4 || data[end - 2] != 0xFF || data[end - 1] != 0xD9) {
        Fail("JPEG of " + std::to_string(size) + " bytes is cut (no end-of-image marker)");
      }
    }
    try {
      decoded =
          cv::imdecode(cv::Mat(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data)),
                       cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      Fail(std::string(ImageCodecName(format.codec)) + " data does not decode: " + e.msg);
    }
    if (decoded.empty()) {
      Fail(std::string(ImageCodecName(format.codec)) + " data of " + std::to_string(size) +
           " bytes does not decode");
    }
    if (decoded.cols != static_cast<int>(width) || decoded.rows != static_cast<int>(height)) {
      Fail("decoded to " + std::to_string(decoded.cols) + "x" + std::to_string(decoded.rows) +
           " pixels, its header said " + std::to_string(width) + "x" + std::to_string(height));
    }
  }

  const bool depth = format.encoding == "16UC1" || format.encoding == "mono16";
  if (depth) {
    if (decoded.type() != CV_16UC1) {
      Fail(format.encoding + " compressed as " + ImageCodecName(format.codec) +
           " decodes to a picture of " + std::to_string(decoded.channels()) + " channel(s) of " +
           (decoded.depth() == CV_16U ? "16" : "8") + " bits, not one of 16 bits");
    }
    image.encoding = format.encoding;
  } else if (decoded.type() == CV_8UC3 || decoded.type() == CV_8UC4) {
    // The channels as decoded; the encoding names their order (downstream converts as for a
    // raw image of that encoding).
    const bool four = decoded.channels() == 4;
    image.encoding = format.decoded_bgr ? (four ? "bgra8" : "bgr8") : (four ? "rgba8" : "rgb8");
  } else if (decoded.type() == CV_8UC1) {
    image.encoding = "mono8";
  } else {
    Fail(format.encoding + " compressed as " + ImageCodecName(format.codec) +
         " decodes to an unsupported picture (" + std::to_string(decoded.channels()) +
         " channels of " + (decoded.depth() == CV_16U ? "16" : "8") + " bits)");
  }
  image.width = width;
  image.height = height;
  image.step = static_cast<uint32_t>(decoded.cols * decoded.elemSize());
  image.pixels = decoded;
  return image;
}

RsCompressedImage CompressImage(const RsImage& image, ImageCodec codec, int jpeg_quality) {
  THROW_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100) << "JPEG quality " << jpeg_quality;
  RsCompressedImage message;
  message.seq = image.seq;
  message.stamp_sec = image.stamp_sec;
  message.stamp_nsec = image.stamp_nsec;
  message.frame_id = image.frame_id;
  std::vector<uint8_t>& out = message.data;
  if (image.encoding == "16UC1") {
    THROW_CHECK(image.pixels.type() == CV_16UC1) << "16UC1 depth must be CV_16UC1";
    THROW_CHECK(codec != ImageCodec::kJpeg) << "compressedDepth is png or rvl";
    message.format = std::string("16UC1; compressedDepth ") + ImageCodecName(codec);
    out.assign(kDepthConfigBytes, 0);  // format INV_DEPTH (0), no quantisation for 16 bits
    if (codec == ImageCodec::kRvl) {
      PutLittleEndian32(static_cast<uint32_t>(image.pixels.cols), &out);
      PutLittleEndian32(static_cast<uint32_t>(image.pixels.rows), &out);
      const cv::Mat packed = image.pixels.isContinuous() ? image.pixels : image.pixels.clone();
      const std::vector<uint8_t> rvl = EncodeRvl(packed.ptr<uint16_t>(), packed.total());
      out.insert(out.end(), rvl.begin(), rvl.end());
    } else {
      std::vector<uint8_t> png;
      THROW_CHECK(cv::imencode(".png", image.pixels, png, {cv::IMWRITE_PNG_COMPRESSION, 3}))
          << "PNG encoding failed";
      out.insert(out.end(), png.begin(), png.end());
    }
    return message;
  }
  THROW_CHECK(image.encoding == "rgb8" && image.pixels.type() == CV_8UC3)
      << "compressed colour is rgb8 CV_8UC3, not " << image.encoding;
  THROW_CHECK(codec != ImageCodec::kRvl) << "colour is jpeg or png";
  // As the plugin: the picture is given to the codec in BGR.
  message.format = std::string("rgb8; ") + ImageCodecName(codec) + " compressed bgr8";
  cv::Mat bgr;
  cv::cvtColor(image.pixels, bgr, cv::COLOR_RGB2BGR);
  const bool ok = codec == ImageCodec::kJpeg
                      ? cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality})
                      : cv::imencode(".png", bgr, out, {cv::IMWRITE_PNG_COMPRESSION, 3});
  THROW_CHECK(ok) << ImageCodecName(codec) << " encoding failed";
  return message;
}

std::vector<uint8_t> EncodeRvl(const uint16_t* values, size_t count) {
  NibbleWriter out;
  const uint16_t* const end = values + count;
  uint16_t previous = 0;
  while (values != end) {
    const uint16_t* run = values;
    while (values != end && *values == 0) ++values;
    out.Value(static_cast<uint64_t>(values - run));  // zeros
    run = values;
    while (run != end && *run != 0) ++run;
    out.Value(static_cast<uint64_t>(run - values));  // non-zeros
    for (; values != run; ++values) {
      const int32_t delta = static_cast<int32_t>(*values) - previous;
      // Zigzag: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...
      out.Value(static_cast<uint32_t>(delta) << 1 ^ static_cast<uint32_t>(delta >> 31));
      previous = *values;
    }
  }
  return out.Finish();
}

void DecodeRvl(const uint8_t* data, size_t size, uint16_t* out, size_t count) {
  NibbleReader in(data, size);
  size_t left = count;
  int32_t previous = 0;
  while (left > 0) {
    const uint64_t zeros = in.Value();
    if (zeros > left) {
      Fail("RVL: a run of " + std::to_string(zeros) + " zeros where " + std::to_string(left) +
           " pixels are left");
    }
    std::memset(out, 0, zeros * sizeof(uint16_t));
    out += zeros;
    left -= zeros;
    const uint64_t nonzeros = in.Value();
    if (nonzeros > left) {
      Fail("RVL: a run of " + std::to_string(nonzeros) + " values where " + std::to_string(left) +
           " pixels are left");
    }
    for (uint64_t i = 0; i < nonzeros; ++i) {
      const uint64_t code = in.Value();
      const int64_t delta = static_cast<int64_t>(code >> 1) ^ -static_cast<int64_t>(code & 1);
      const int64_t value = previous + delta;
      if (value < 1 || value > std::numeric_limits<uint16_t>::max()) {
        Fail("RVL: a value of " + std::to_string(value) + " in a run of non-zero depths");
      }
      *out++ = static_cast<uint16_t>(value);
      previous = static_cast<int32_t>(value);
    }
    left -= nonzeros;
  }
}

std::string UncompressedTopicOf(const std::string& topic) {
  for (const char* suffix : {kCompressed, kCompressedDepth}) {
    if (EndsWith(topic, suffix)) return topic.substr(0, topic.size() - std::strlen(suffix));
  }
  return topic;
}

}  // namespace rgbdcal::internal
