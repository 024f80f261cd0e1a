// Image-folder views: the export layout of `rgbdcal export` and the input format for cameras other
// than RealSense.
//
//   DIR/intrinsics.json   {"depth": {width, height, fx, fy, cx, cy, model, coeffs},
//                          "color": {...}, "depth_units": 0.001,
//                          "color_from_depth": {"translation_m": [x, y, z], "rotation_xyzw":
//                          [...]}, "aligned_to_color": false, "filters": []}
//   DIR/color_NNNN.png    8-bit colour (3 channels), N = 0000, 0001, ...
//   DIR/depth_NNNN.png    16-bit single channel, value * depth_units = metres along Z; 0 = no data
//
// `model` is none | brown_conrady | modified_brown_conrady | inverse_brown_conrady |
// rational_polynomial (the RealSense spellings are accepted too), `coeffs` k1 k2 p1 p2 k3, and
// k4 k5 k6 after them for rational_polynomial (8 numbers). When aligned_to_color is true, depth has
// the colour intrinsics and color_from_depth is the identity. The keys are those of `inspect
// --json`.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/sensor/image.h"

namespace rgbdcal {

// JSON of one camera's intrinsics: {width, height, fx, fy, cx, cy, model, coeffs}.
nlohmann::json IntrinsicsToJson(const Intrinsics& intrinsics);
// Throws InputError naming `file` and the key for missing keys, wrong types, unknown models or
// invalid values.
Intrinsics IntrinsicsFromJson(const nlohmann::json& json, const std::filesystem::path& file,
                              const std::string& key);

// {"translation_m": [...], "rotation_xyzw": [...]}.
nlohmann::json RigidToJson(const Rigid3d& transform);
Rigid3d RigidFromJson(const nlohmann::json& json, const std::filesystem::path& file,
                      const std::string& key);

struct ImageFolderMetadata {
  RgbdGeometry geometry;
  double depth_units_m = 0.001;
  std::vector<std::string> filters;  // depth filters applied before export, in order
};

// Reads and validates DIR/intrinsics.json. Unknown top-level keys are an error (they are usually
// typos), as are missing ones.
ImageFolderMetadata ReadIntrinsicsJson(const std::filesystem::path& file);
// The same from text; `file` names the source in errors.
ImageFolderMetadata ParseIntrinsicsJson(std::string_view text, const std::filesystem::path& file);

// Colour intrinsics as `detect --intrinsics` takes them: an intrinsics.json of the layout above
// (its "color" entry) or one camera's {width, height, fx, fy, cx, cy, model, coeffs}. Throws
// InputError naming `file` as IntrinsicsFromJson and ReadIntrinsicsJson do.
Intrinsics ReadColorIntrinsicsJson(const std::filesystem::path& file);
Intrinsics ParseColorIntrinsicsJson(std::string_view text, const std::filesystem::path& file);
std::string IntrinsicsJsonText(const ImageFolderMetadata& metadata);

class ImageFolderSource : public RgbdSource {
 public:
  // Indexes the folder: intrinsics.json plus matching color_/depth_ pairs numbered 0000.. without
  // gaps. Throws InputError naming the folder or file for: no intrinsics.json, no frames, a depth
  // image without its colour image (or the reverse), a gap in the numbering.
  explicit ImageFolderSource(const std::filesystem::path& dir);

  const std::filesystem::path& path() const override { return dir_; }
  const RgbdGeometry& geometry() const override { return metadata_.geometry; }
  size_t NumFrames() const override { return count_; }
  // Throws InputError naming the image for unreadable files, wrong bit depth or channel count, and
  // a size that differs from intrinsics.json.
  RgbdFrame ReadFrame(size_t k) const override;
  DepthImage ReadDepth(size_t k) const override;
  std::vector<std::string> applied_filters() const override { return metadata_.filters; }

 private:
  std::filesystem::path dir_;
  ImageFolderMetadata metadata_;
  size_t count_ = 0;
};

// Writes frames in the layout above into `dir` (created if needed). All files are staged in a
// hidden folder inside `dir` and moved in only when every one is written, so a failure leaves no
// frames.
void WriteImageFolder(const std::filesystem::path& dir, const ImageFolderMetadata& metadata,
                      const std::vector<RgbdFrame>& frames);

// For long recordings: the same layout, one frame at a time, committed by Finish().
class ImageFolderWriter {
 public:
  ImageFolderWriter(std::filesystem::path dir, ImageFolderMetadata metadata);
  ~ImageFolderWriter();
  ImageFolderWriter(const ImageFolderWriter&) = delete;
  ImageFolderWriter& operator=(const ImageFolderWriter&) = delete;

  void Add(const RgbdFrame& frame);
  // Writes intrinsics.json and moves everything into place. Returns the number of frames.
  size_t Finish();

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  ImageFolderMetadata metadata_;
  size_t count_ = 0;
  bool finished_ = false;
};

// "color_0007.png" / "depth_0007.png".
std::string FrameFileName(const char* kind, size_t k);

}  // namespace rgbdcal
