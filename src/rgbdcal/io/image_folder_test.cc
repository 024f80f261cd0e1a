#include "rgbdcal/io/image_folder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/io/bag_test_util.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::SameBits;
using testing::TempDir;

ImageFolderMetadata Metadata() {
  ImageFolderMetadata metadata;
  metadata.geometry = testing::D415Geometry(40, 30);
  metadata.geometry.color_intrinsics.coeffs = {0.01, -0.02, 0.001, 0.0005, 0.003};
  metadata.depth_units_m = 0.00025;
  metadata.filters = {"spatial", "temporal"};
  return metadata;
}

TEST(ImageFolder, WriteThenReadIsExact) {
  TempDir dir("folder_roundtrip");
  const ImageFolderMetadata metadata = Metadata();
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(metadata.geometry, 3, 11);
  WriteImageFolder(dir / "view", metadata, frames);
  EXPECT_TRUE(fs::exists(dir / "view" / "depth_0002.png"));
  EXPECT_TRUE(fs::exists(dir / "view" / "color_0000.png"));

  const std::unique_ptr<RgbdSource> source = OpenRgbdSource(dir / "view");
  ASSERT_EQ(source->NumFrames(), 3u);
  EXPECT_EQ(source->geometry().depth_intrinsics, metadata.geometry.depth_intrinsics);
  EXPECT_EQ(source->geometry().color_intrinsics, metadata.geometry.color_intrinsics);
  EXPECT_THAT(source->geometry().color_from_depth,
              Rigid3dNear(metadata.geometry.color_from_depth, 1e-15, 0));
  EXPECT_EQ(source->applied_filters(), metadata.filters);
  for (size_t k = 0; k < 3; ++k) {
    const RgbdFrame frame = source->ReadFrame(k);
    EXPECT_TRUE(SameBits(frame.depth.data, frames[k].depth.data)) << k;
    EXPECT_TRUE(SameBits(frame.color.data, frames[k].color.data)) << k;  // RGB order preserved
    EXPECT_EQ(frame.depth.depth_units_m, 0.00025);
    const DepthImage depth = source->ReadDepth(k);
    EXPECT_TRUE(SameBits(depth.data, frames[k].depth.data)) << k;
    EXPECT_EQ(depth.depth_units_m, 0.00025);
    EXPECT_EQ(depth.stamp.frame_number, k);
  }
  EXPECT_THROW(source->ReadFrame(3), std::out_of_range);
  EXPECT_THROW(source->ReadDepth(3), std::out_of_range);
  // Nothing but the frames and intrinsics.json is left (no staging folder).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "view"), {}), 7);
}

TEST(ImageFolder, RewritingAFolderLeavesNoStaleFrames) {
  TempDir dir("folder_rewrite");
  const ImageFolderMetadata metadata = Metadata();
  WriteImageFolder(dir / "view", metadata, testing::RandomRgbdFrames(metadata.geometry, 4, 1));
  WriteImageFolder(dir / "view", metadata, testing::RandomRgbdFrames(metadata.geometry, 2, 2));
  EXPECT_EQ(ImageFolderSource(dir / "view").NumFrames(), 2u);
  EXPECT_FALSE(fs::exists(dir / "view" / "depth_0002.png"));
  EXPECT_FALSE(fs::exists(dir / "view" / "color_0003.png"));
}

TEST(ImageFolder, IntrinsicsJsonHasTheDocumentedKeys) {
  const nlohmann::json json = nlohmann::json::parse(IntrinsicsJsonText(Metadata()));
  for (const char* key :
       {"depth", "color", "depth_units", "color_from_depth", "aligned_to_color", "filters"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_EQ(json["color"]["model"], "inverse_brown_conrady");
  EXPECT_EQ(json["color"]["coeffs"].size(), 5u);
  EXPECT_EQ(json["color_from_depth"]["rotation_xyzw"].size(), 4u);
}

// A rational lens (Azure Kinect, Orbbec Femto) has eight coefficients in the file; every other
// model keeps five, so files written before it read as they did.
TEST(ImageFolder, RationalLensRoundTripsWithEightCoefficients) {
  ImageFolderMetadata metadata = Metadata();
  Intrinsics& color = metadata.geometry.color_intrinsics;
  color.width = 1280;
  color.height = 720;
  color.fx = 605.2;
  color.fy = 604.9;
  color.cx = 638.1;
  color.cy = 366.4;
  color.model = DistortionModel::kRationalPolynomial;
  color.coeffs = {0.5157, -2.6167, 0.0007, -0.0002, 1.5485, 0.3964, -2.4426, 1.4748};
  const nlohmann::json json = nlohmann::json::parse(IntrinsicsJsonText(metadata));
  EXPECT_EQ(json["color"]["model"], "rational_polynomial");
  EXPECT_EQ(json["color"]["coeffs"].size(), 8u);
  EXPECT_EQ(json["depth"]["coeffs"].size(), 5u);
  EXPECT_EQ(ParseIntrinsicsJson(json.dump(), "intrinsics.json").geometry.color_intrinsics, color);
  EXPECT_EQ(ParseColorIntrinsicsJson(IntrinsicsToJson(color).dump(), "color.json"), color);
  // Five numbers for the rational model, eight for another: the count names the model's.
  nlohmann::json short_lens = json;
  short_lens["color"]["coeffs"] = {0.5, -2.6, 0, 0, 1.5};
  EXPECT_THAT([&] { ParseIntrinsicsJson(short_lens.dump(), "intrinsics.json"); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("'color.coeffs' must be an array of 8 numbers")));
  nlohmann::json long_lens = json;
  long_lens["color"]["model"] = "brown_conrady";
  EXPECT_THAT([&] { ParseIntrinsicsJson(long_lens.dump(), "intrinsics.json"); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("'color.coeffs' must be an array of 5 numbers")));
  // A lens that folds the image over (x / (1 + 9 r2) never reaches its corners) is refused with
  // the reason.
  nlohmann::json folded = json;
  folded["color"]["coeffs"] = {0, 0, 0, 0, 0, 9, 0, 0};
  EXPECT_THAT([&] { ParseIntrinsicsJson(folded.dump(), "intrinsics.json"); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("the rational_polynomial lens is not invertible over the image")));
}

class ImageFolderBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteImageFolder(dir_.path(), Metadata(), testing::RandomRgbdFrames(Metadata().geometry, 2, 3));
  }
  void WriteJson(const std::string& text) { std::ofstream(dir_ / "intrinsics.json") << text; }
  void ExpectError(const std::string& reason, bool at_read = false) {
    try {
      const ImageFolderSource source(dir_.path());
      if (at_read) {
        for (size_t k = 0; k < source.NumFrames(); ++k) source.ReadFrame(k);
      }
      ADD_FAILURE() << "no error; expected '" << reason << "'";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(reason));
      EXPECT_THAT(e.file().string(), HasSubstr(dir_.path().string()));
    }
  }
  std::string JsonWith(const std::string& from, const std::string& to) {
    std::string text = IntrinsicsJsonText(Metadata());
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  }
  TempDir dir_{"folder_bad"};
};

TEST_F(ImageFolderBadInput, MissingOrMalformedIntrinsics) {
  fs::remove(dir_ / "intrinsics.json");
  ExpectError("no intrinsics.json");
  WriteJson("{ not json");
  ExpectError("not valid JSON");
  WriteJson(JsonWith("\"filters\"", "\"filterz\""));
  ExpectError("unknown key 'filterz'");
  WriteJson(JsonWith("\"inverse_brown_conrady\"", "\"fisheye\""));
  ExpectError("'color.model' is 'fisheye'");
  WriteJson(JsonWith("\"depth_units\": 0.00025", "\"depth_units\": -1"));
  ExpectError("'depth_units' must be positive");
  WriteJson(JsonWith("\"depth_units\": 0.00025", "\"depth_units\": 1e308"));
  ExpectError("'depth_units' must be at most 1");
  WriteJson(JsonWith("\"width\": 40", "\"width\": \"forty\""));
  ExpectError("must be a number");
}

TEST_F(ImageFolderBadInput, UnpairedGappedAndBadImages) {
  fs::remove(dir_ / "color_0001.png");
  ExpectError("has no matching color_0001.png");
  fs::rename(dir_ / "depth_0001.png", dir_ / "depth_0002.png");
  fs::copy_file(dir_ / "color_0000.png", dir_ / "color_0002.png");
  ExpectError(
      "has no depth_0001.png: frames are numbered from 0000 without gaps (found 2, the "
      "last depth_0002.png)");
  fs::remove(dir_ / "depth_0002.png");
  fs::remove(dir_ / "color_0002.png");
  // An 8-bit depth image.
  cv::imwrite((dir_ / "depth_0000.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(7)));
  ExpectError("16-bit single-channel", true);
  // The right depth type at the wrong size.
  cv::imwrite((dir_ / "depth_0000.png").string(), cv::Mat(31, 40, CV_16UC1, cv::Scalar(7)));
  ExpectError("is 40x31 but intrinsics.json says 40x30", true);
  // Not an image at all.
  std::ofstream(dir_ / "depth_0000.png") << "garbage";
  ExpectError("cannot read as an image", true);
  // A damaged colour image fails the frameset, not its depth alone.
  cv::imwrite((dir_ / "depth_0000.png").string(), cv::Mat(30, 40, CV_16UC1, cv::Scalar(7)));
  std::ofstream(dir_ / "color_0000.png") << "garbage";
  ExpectError("color_0000.png", true);
  EXPECT_EQ(OpenRgbdSource(dir_.path())->ReadDepth(0).at(3, 2), 7);
}

// Fuzzing regression (image_folder_fuzz, a damaged PNG header): a depth PNG declaring 30000x30000
// pixels was decoded before its size was compared, allocating and reading for tens of seconds; the
// size in the header is checked first.
TEST_F(ImageFolderBadInput, PngHeaderOfTheWrongSizeFailsBeforeDecoding) {
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\0\0\0\x0dIHDR", 8);
  png += std::string("\0\0\x75\x30\0\0\x75\x30\x10\0\0\0\0", 13);  // 30000 x 30000, 16 bit
  png += std::string(4, '\0');                                     // CRC (not checked)
  std::ofstream(dir_ / "depth_0001.png", std::ios::binary) << png;
  try {
    ImageFolderSource(dir_.path()).ReadFrame(1);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir_ / "depth_0001.png");
    EXPECT_THAT(e.reason(), HasSubstr("is 30000x30000 but intrinsics.json says 40x30"));
  }
}

// Review regression: a frame number beyond size_t (std::stoul threw std::out_of_range, an
// internal error in the CLI) is not a frame of ours.
TEST_F(ImageFolderBadInput, HugeFrameNumbersAreNotFrames) {
  std::ofstream(dir_ / "depth_99999999999999999999999.png") << "x";
  std::ofstream(dir_ / "color_99999999999999999999999.png") << "x";
  EXPECT_EQ(ImageFolderSource(dir_.path()).NumFrames(), 2u);
}

// Review regression: a number JSON cannot hold as a double (1e400) made nlohmann throw
// out_of_range, which only parse_error was caught for: an internal error instead of exit 2.
TEST_F(ImageFolderBadInput, NumbersOutOfRangeAreInputErrors) {
  WriteJson(JsonWith("\"depth_units\": 0.00025", "\"depth_units\": 1e400"));
  ExpectError("not valid JSON");
  EXPECT_THROW(ParseIntrinsicsJson("{\"depth\": 1e400}", "x.json"), InputError);
  EXPECT_THROW(ParseColorIntrinsicsJson("{\"fx\": -1e999}", "x.json"), InputError);
}

TEST(ColorIntrinsicsJson, ReadsAnIntrinsicsJsonOrOneCamera) {
  ImageFolderMetadata metadata;
  metadata.geometry = testing::D415Geometry(40, 30);
  const Intrinsics& color = metadata.geometry.color_intrinsics;
  EXPECT_EQ(ParseColorIntrinsicsJson(IntrinsicsJsonText(metadata), "intrinsics.json"), color);
  EXPECT_EQ(ParseColorIntrinsicsJson(IntrinsicsToJson(color).dump(), "color.json"), color);
  try {
    ParseColorIntrinsicsJson(R"({"width": 40})", "color.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "color.json");
    EXPECT_THAT(e.reason(), HasSubstr("missing key 'intrinsics.height'"));
  }
  TempDir dir("color_intrinsics");
  EXPECT_THROW(ReadColorIntrinsicsJson(dir / "missing.json"), InputError);
  EXPECT_THROW(ReadColorIntrinsicsJson(dir.path()), InputError);  // a folder
}

}  // namespace
}  // namespace rgbdcal
