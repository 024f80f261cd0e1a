#include "rgbdcal/depth/align.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// The target camera in single precision, as the SDK projects.
struct TargetCamera {
  int width = 0;
  int height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  DistortionModel model = DistortionModel::kNone;
  float k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  bool distorted = false;

  explicit TargetCamera(const Intrinsics& intrinsics)
      : width(intrinsics.width),
        height(intrinsics.height),
        fx(static_cast<float>(intrinsics.fx)),
        fy(static_cast<float>(intrinsics.fy)),
        cx(static_cast<float>(intrinsics.cx)),
        cy(static_cast<float>(intrinsics.cy)),
        model(intrinsics.model),
        k1(static_cast<float>(intrinsics.coeffs[0])),
        k2(static_cast<float>(intrinsics.coeffs[1])),
        p1(static_cast<float>(intrinsics.coeffs[2])),
        p2(static_cast<float>(intrinsics.coeffs[3])),
        k3(static_cast<float>(intrinsics.coeffs[4])),
        k4(static_cast<float>(intrinsics.coeffs[5])),
        k5(static_cast<float>(intrinsics.coeffs[6])),
        k6(static_cast<float>(intrinsics.coeffs[7])),
        distorted(intrinsics.HasDistortion()) {}

  // The lens model of Intrinsics::Distort (realsense.md B, "Project"), in float.
  void Distort(float& x, float& y) const {
    const float r2 = x * x + y * y;
    float f = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    if (model == DistortionModel::kRationalPolynomial) f /= 1 + r2 * (k4 + r2 * (k5 + r2 * k6));
    if (model == DistortionModel::kBrownConrady || model == DistortionModel::kRationalPolynomial) {
      const float xd = x * f + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
      const float yd = y * f + 2 * p2 * x * y + p1 * (r2 + 2 * y * y);
      x = xd;
      y = yd;
    } else {
      const float xs = x * f, ys = y * f;
      x = xs + 2 * p1 * xs * ys + p2 * (r2 + 2 * xs * xs);
      y = ys + 2 * p2 * xs * ys + p1 * (r2 + 2 * ys * ys);
    }
  }
};

void CheckGeometry(const DepthImage& depth, const RgbdGeometry& geometry) {
  THROW_CHECK(!geometry.depth_aligned_to_color) << "depth is already aligned to colour";
  std::string why;
  THROW_CHECK(geometry.depth_intrinsics.IsValid(&why)) << "depth intrinsics: " << why;
  THROW_CHECK(geometry.color_intrinsics.IsValid(&why)) << "colour intrinsics: " << why;
  THROW_CHECK(depth.data.type() == CV_16UC1) << "depth must be CV_16UC1";
  THROW_CHECK(depth.width() == geometry.depth_intrinsics.width &&
              depth.height() == geometry.depth_intrinsics.height)
      << "depth image " << depth.width() << "x" << depth.height() << " vs intrinsics "
      << geometry.depth_intrinsics.width << "x" << geometry.depth_intrinsics.height;
  THROW_CHECK(depth.depth_units_m > 0) << depth.depth_units_m;
}

// The footprint of one depth pixel in the target: the rounded corner coordinates plus 0.5
// (a = p + 0.5, so x0 = int(a0)) and the target Z of the pixel centre (-1 if a corner is behind
// the target camera).
struct FootprintRow {
  std::vector<float> a0, b0, a1, b1, z;
  void Resize(int width) {
    a0.resize(width);
    b0.resize(width);
    a1.resize(width);
    b1.resize(width);
    z.resize(width);
  }
};

// The integer rectangle of one footprint, if the pixel is splatted at all (realsense.md B, 3).
struct Rect {
  int x0, y0, x1, y1;
};
inline bool FootprintRect(const FootprintRow& row, int x, const TargetCamera& target, Rect* rect) {
  const float a0 = row.a0[x], b0 = row.b0[x], a1 = row.a1[x], b1 = row.b1[x];
  const float w = static_cast<float>(target.width), h = static_cast<float>(target.height);
  // int(a) < 0 <=> a <= -1 and int(a) >= W <=> a >= W, for truncation toward zero. Testing all
  // four values on both sides also keeps the casts below defined; NaN fails every comparison.
  if (!(row.z[x] > 0 && a0 > -1.0f && b0 > -1.0f && a1 < w && b1 < h && a0 < w && b0 < h &&
        a1 > -1.0f && b1 > -1.0f)) {
    return false;
  }
  rect->x0 = static_cast<int>(a0);
  rect->y0 = static_cast<int>(b0);
  rect->x1 = static_cast<int>(a1);
  rect->y1 = static_cast<int>(b1);
  return rect->x0 <= rect->x1 && rect->y0 <= rect->y1;
}

// Nearest wins, and a zero target takes the new value: min over (value - 1) with 0 wrapping to
// 65535. `value` is never 0.
int64_t CountNonZero(const cv::Mat& image) {
  int64_t count = 0;
  for (int v = 0; v < image.rows; ++v) {
    const uint16_t* row = image.ptr<uint16_t>(v);
    for (int u = 0; u < image.cols; ++u) count += row[u] != 0;
  }
  return count;
}

inline void MergeMin(uint16_t* target, uint16_t value) {
  const uint16_t old_minus_one = static_cast<uint16_t>(*target - 1);
  const uint16_t new_minus_one = static_cast<uint16_t>(value - 1);
  *target = static_cast<uint16_t>(std::min(old_minus_one, new_minus_one) + 1);
}

// The rotated corner rays of one depth row; see DepthAligner::Cache::ComputeRow.
struct RowRays {
  const float *top_x, *top_y, *top_z, *bottom_x, *bottom_y, *bottom_z;
  Eigen::Vector3f top_add, bottom_add;
};

// Both footprint corners of every pixel of a depth row, moved into the target and projected
// there. Branch-free over x so that it vectorises; pixels without data are computed and ignored
// later.
template <bool kDistorted>
void ProjectFootprints(const uint16_t* __restrict depth_row, int width, float units,
                       const RowRays& rays, const Eigen::Vector3f& t, const TargetCamera& target,
                       float* __restrict a0, float* __restrict b0, float* __restrict a1,
                       float* __restrict b1, float* __restrict zc) {
  const float* __restrict top_x = rays.top_x;
  const float* __restrict top_y = rays.top_y;
  const float* __restrict top_z = rays.top_z;
  const float* __restrict bottom_x = rays.bottom_x;
  const float* __restrict bottom_y = rays.bottom_y;
  const float* __restrict bottom_z = rays.bottom_z;
  const float ax0 = rays.top_add.x(), ay0 = rays.top_add.y(), az0 = rays.top_add.z();
  const float ax1 = rays.bottom_add.x(), ay1 = rays.bottom_add.y(), az1 = rays.bottom_add.z();
  const float tx = t.x(), ty = t.y(), tz = t.z();
  // a = p + 0.5, so that the SDK's int(p + 0.5) is int(a).
  const float fx = target.fx, fy = target.fy, cx = target.cx + 0.5f, cy = target.cy + 0.5f;
  const TargetCamera lens = target;
  for (int x = 0; x < width; ++x) {
    const float z = static_cast<float>(depth_row[x]) * units;
    const float px0 = z * (top_x[x] + ax0) + tx;
    const float py0 = z * (top_y[x] + ay0) + ty;
    const float pz0 = z * (top_z[x] + az0) + tz;
    const float px1 = z * (bottom_x[x + 1] + ax1) + tx;
    const float py1 = z * (bottom_y[x + 1] + ay1) + ty;
    const float pz1 = z * (bottom_z[x + 1] + az1) + tz;
    float u0 = px0 / pz0, v0 = py0 / pz0, u1 = px1 / pz1, v1 = py1 / pz1;
    if (kDistorted) {
      lens.Distort(u0, v0);
      lens.Distort(u1, v1);
    }
    a0[x] = u0 * fx + cx;
    b0[x] = v0 * fy + cy;
    a1[x] = u1 * fx + cx;
    b1[x] = v1 * fy + cy;
    // For an undistorted source the centre ray is the mean of the corner rays, and the target Z
    // is linear in the ray, so this is the centre's target Z exactly.
    zc[x] = ((pz0 > 0) & (pz1 > 0)) ? 0.5f * (pz0 + pz1) : -1.0f;
  }
}

}  // namespace

// Corner rays of the source camera, rotated into the target: q = R * (x, y, 1) for every corner
// (i - 0.5, j - 0.5), i in [0, W], j in [0, H], with (x, y) the undistorted normalised
// coordinates. A target-frame corner point at source depth z is then z * q + t. Without source
// distortion q separates into a column term plus a row term, (W + 1) + (H + 1) vectors instead of
// (W + 1)(H + 1).
struct DepthAligner::Cache {
  Intrinsics source;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Zero();
  bool separable = false;
  std::vector<float> col_x, col_y, col_z, row_x, row_y, row_z;
  std::vector<float> grid_x, grid_y, grid_z;
  FootprintRow footprints;

  bool Matches(const Intrinsics& intrinsics, const Eigen::Matrix3d& r) const {
    return source == intrinsics && rotation == r;
  }

  void Build(const Intrinsics& intrinsics, const Eigen::Matrix3d& r) {
    source = intrinsics;
    rotation = r;
    separable = !intrinsics.HasDistortion();
    const int cols = intrinsics.width + 1, rows = intrinsics.height + 1;
    col_x.clear(), col_y.clear(), col_z.clear(), row_x.clear(), row_y.clear(), row_z.clear();
    grid_x.clear(), grid_y.clear(), grid_z.clear();
    if (separable) {
      col_x.resize(cols), col_y.resize(cols), col_z.resize(cols);
      row_x.resize(rows), row_y.resize(rows), row_z.resize(rows);
      for (int i = 0; i < cols; ++i) {
        const double x = (i - 0.5 - intrinsics.cx) / intrinsics.fx;
        const Eigen::Vector3d q = x * r.col(0);
        col_x[i] = static_cast<float>(q.x());
        col_y[i] = static_cast<float>(q.y());
        col_z[i] = static_cast<float>(q.z());
      }
      for (int j = 0; j < rows; ++j) {
        const double y = (j - 0.5 - intrinsics.cy) / intrinsics.fy;
        const Eigen::Vector3d q = y * r.col(1) + r.col(2);
        row_x[j] = static_cast<float>(q.x());
        row_y[j] = static_cast<float>(q.y());
        row_z[j] = static_cast<float>(q.z());
      }
    } else {
      const size_t n = static_cast<size_t>(cols) * rows;
      grid_x.resize(n), grid_y.resize(n), grid_z.resize(n);
      for (int j = 0; j < rows; ++j) {
        for (int i = 0; i < cols; ++i) {
          const Eigen::Vector3d q =
              r * intrinsics.Deproject(Eigen::Vector2d(i - 0.5, j - 0.5), 1.0);
          const size_t k = static_cast<size_t>(j) * cols + i;
          grid_x[k] = static_cast<float>(q.x());
          grid_y[k] = static_cast<float>(q.y());
          grid_z[k] = static_cast<float>(q.z());
        }
      }
    }
  }

  // Footprints of depth row y into `footprints` (realsense.md B, steps 1-2). Corner (x, y) of
  // the row is top[x] + top_add, corner (x + 1, y + 1) is bottom[x + 1] + bottom_add: the column
  // and row terms when separable, grid rows (and zero) otherwise.
  void ComputeRow(const uint16_t* depth_row, int y, float units, const Eigen::Vector3f& t,
                  const TargetCamera& target) {
    const int cols = source.width + 1;
    RowRays rays;
    if (separable) {
      rays.top_x = rays.bottom_x = col_x.data();
      rays.top_y = rays.bottom_y = col_y.data();
      rays.top_z = rays.bottom_z = col_z.data();
      rays.top_add = Eigen::Vector3f(row_x[y], row_y[y], row_z[y]);
      rays.bottom_add = Eigen::Vector3f(row_x[y + 1], row_y[y + 1], row_z[y + 1]);
    } else {
      const size_t top = static_cast<size_t>(y) * cols, bottom = top + cols;
      rays.top_x = grid_x.data() + top, rays.bottom_x = grid_x.data() + bottom;
      rays.top_y = grid_y.data() + top, rays.bottom_y = grid_y.data() + bottom;
      rays.top_z = grid_z.data() + top, rays.bottom_z = grid_z.data() + bottom;
      rays.top_add = rays.bottom_add = Eigen::Vector3f::Zero();
    }
    FootprintRow& f = footprints;
    if (target.distorted) {
      ProjectFootprints<true>(depth_row, source.width, units, rays, t, target, f.a0.data(),
                              f.b0.data(), f.a1.data(), f.b1.data(), f.z.data());
    } else {
      ProjectFootprints<false>(depth_row, source.width, units, rays, t, target, f.a0.data(),
                               f.b0.data(), f.a1.data(), f.b1.data(), f.z.data());
    }
  }

  // Splats depth into `out` (realsense.md B, steps 3-5), zero-initialised by the caller.
  template <AlignedDepthValue kValue>
  void SplatDepth(const DepthImage& depth, const RgbdGeometry& geometry, cv::Mat& out,
                  AlignSummary* summary) {
    const TargetCamera camera(geometry.color_intrinsics);
    const Eigen::Vector3f t = geometry.color_from_depth.translation.cast<float>();
    const float units = static_cast<float>(depth.depth_units_m);
    const float inv_units = static_cast<float>(1.0 / depth.depth_units_m);
    const FootprintRow& row = footprints;
    int64_t valid = 0, splatted = 0;
    for (int y = 0; y < depth.height(); ++y) {
      const uint16_t* depth_row = depth.data.ptr<uint16_t>(y);
      ComputeRow(depth_row, y, units, t, camera);
      for (int x = 0; x < depth.width(); ++x) {
        uint16_t value = depth_row[x];
        if (value == 0) continue;
        ++valid;
        Rect rect;
        if (!FootprintRect(row, x, camera, &rect)) continue;
        if (kValue == AlignedDepthValue::kTargetZ) {
          const float units_z = row.z[x] * inv_units + 0.5f;
          if (!(units_z >= 1.0f && units_z < 65535.5f)) continue;
          value = static_cast<uint16_t>(units_z);
        }
        ++splatted;
        if (rect.x1 - rect.x0 <= 1 && rect.y1 - rect.y0 <= 1) {
          // The common case (colour about as dense as depth): at most 2 x 2 pixels. Writing the
          // corners unconditionally is branch-free; a repeated pixel is harmless as min is
          // idempotent.
          uint16_t* top = out.ptr<uint16_t>(rect.y0);
          uint16_t* bottom = out.ptr<uint16_t>(rect.y1);
          MergeMin(top + rect.x0, value);
          MergeMin(top + rect.x1, value);
          MergeMin(bottom + rect.x0, value);
          MergeMin(bottom + rect.x1, value);
        } else {
          for (int v = rect.y0; v <= rect.y1; ++v) {
            uint16_t* target = out.ptr<uint16_t>(v);
            for (int u = rect.x0; u <= rect.x1; ++u) MergeMin(target + u, value);
          }
        }
      }
    }
    if (summary) {
      summary->source_valid_pixels = valid;
      summary->source_splatted_pixels = splatted;
    }
  }

  void Prepare(const RgbdGeometry& geometry) {
    const Eigen::Matrix3d r = geometry.color_from_depth.RotationMatrix();
    if (!Matches(geometry.depth_intrinsics, r)) Build(geometry.depth_intrinsics, r);
    footprints.Resize(geometry.depth_intrinsics.width);
  }
};

bool AlignOptions::Check(std::string* why) const {
  if (value != AlignedDepthValue::kSourceZ && value != AlignedDepthValue::kTargetZ) {
    if (why) *why = "unknown aligned depth value";
    return false;
  }
  return true;
}

std::string AlignSummary::ToString() const {
  std::ostringstream out;
  out << "splatted " << source_splatted_pixels << "/" << source_valid_pixels << " depth pixels, "
      << target_valid_pixels << " target pixels with depth";
  return out.str();
}

RgbdGeometry AlignedToColorGeometry(const RgbdGeometry& geometry) {
  RgbdGeometry aligned = geometry;
  aligned.depth_intrinsics = geometry.color_intrinsics;
  aligned.color_from_depth = Rigid3d::Identity();
  aligned.depth_aligned_to_color = true;
  return aligned;
}

DepthAligner::DepthAligner(const AlignOptions& options) : cache_(std::make_unique<Cache>()) {
  set_options(options);
}
DepthAligner::~DepthAligner() = default;
DepthAligner::DepthAligner(DepthAligner&&) noexcept = default;
DepthAligner& DepthAligner::operator=(DepthAligner&&) noexcept = default;

void DepthAligner::set_options(const AlignOptions& options) {
  std::string why;
  THROW_CHECK(options.Check(&why)) << "AlignOptions: " << why;
  options_ = options;
}

void DepthAligner::AlignDepthToColor(const DepthImage& depth, const RgbdGeometry& geometry,
                                     DepthImage* aligned, AlignSummary* summary) {
  THROW_CHECK(aligned != nullptr && aligned != &depth);
  CheckGeometry(depth, geometry);
  THROW_CHECK(aligned->data.data == nullptr || aligned->data.data != depth.data.data)
      << "aligned must not share pixels with depth";
  if (!cache_) cache_ = std::make_unique<Cache>();
  cache_->Prepare(geometry);
  const Intrinsics& target = geometry.color_intrinsics;
  aligned->data.create(target.height, target.width, CV_16UC1);
  aligned->data.setTo(0);
  aligned->depth_units_m = depth.depth_units_m;
  aligned->stamp = depth.stamp;
  if (options_.value == AlignedDepthValue::kSourceZ) {
    cache_->SplatDepth<AlignedDepthValue::kSourceZ>(depth, geometry, aligned->data, summary);
  } else {
    cache_->SplatDepth<AlignedDepthValue::kTargetZ>(depth, geometry, aligned->data, summary);
  }
  if (summary) summary->target_valid_pixels = CountNonZero(aligned->data);
}

void DepthAligner::AlignColorToDepth(const ColorImage& color, const DepthImage& depth,
                                     const RgbdGeometry& geometry, ColorImage* aligned,
                                     AlignSummary* summary) {
  THROW_CHECK(aligned != nullptr && aligned != &color);
  CheckGeometry(depth, geometry);
  const Intrinsics& target = geometry.color_intrinsics;
  THROW_CHECK(color.data.type() == CV_8UC3) << "colour must be CV_8UC3";
  THROW_CHECK(color.width() == target.width && color.height() == target.height)
      << "colour image " << color.width() << "x" << color.height() << " vs intrinsics "
      << target.width << "x" << target.height;
  THROW_CHECK(aligned->data.data == nullptr || aligned->data.data != color.data.data)
      << "aligned must not share pixels with colour";
  if (!cache_) cache_ = std::make_unique<Cache>();
  cache_->Prepare(geometry);
  aligned->data.create(depth.height(), depth.width(), CV_8UC3);
  aligned->data.setTo(cv::Scalar(0, 0, 0));
  aligned->stamp = color.stamp;
  const TargetCamera camera(target);
  const Eigen::Vector3f t = geometry.color_from_depth.translation.cast<float>();
  const float units = static_cast<float>(depth.depth_units_m);
  int64_t valid = 0, splatted = 0;
  for (int y = 0; y < depth.height(); ++y) {
    const uint16_t* depth_row = depth.data.ptr<uint16_t>(y);
    cache_->ComputeRow(depth_row, y, units, t, camera);
    uint8_t* out = aligned->data.ptr<uint8_t>(y);
    for (int x = 0; x < depth.width(); ++x) {
      if (depth_row[x] == 0) continue;
      ++valid;
      Rect rect;
      if (!FootprintRect(cache_->footprints, x, camera, &rect)) continue;
      ++splatted;
      // The SDK copies every rectangle pixel in raster order; the last one, (x1, y1), remains.
      const uint8_t* src = color.data.ptr<uint8_t>(rect.y1) + 3 * rect.x1;
      out[3 * x] = src[0];
      out[3 * x + 1] = src[1];
      out[3 * x + 2] = src[2];
    }
  }
  if (summary) {
    summary->source_valid_pixels = valid;
    summary->source_splatted_pixels = splatted;
    summary->target_valid_pixels = splatted;
  }
}

DepthImage AlignDepthToColor(const DepthImage& depth, const RgbdGeometry& geometry,
                             const AlignOptions& options, AlignSummary* summary) {
  thread_local DepthAligner aligner;
  aligner.set_options(options);
  DepthImage aligned;
  aligner.AlignDepthToColor(depth, geometry, &aligned, summary);
  return aligned;
}

ColorImage AlignColorToDepth(const ColorImage& color, const DepthImage& depth,
                             const RgbdGeometry& geometry, AlignSummary* summary) {
  thread_local DepthAligner aligner;
  ColorImage aligned;
  aligner.AlignColorToDepth(color, depth, geometry, &aligned, summary);
  return aligned;
}

}  // namespace rgbdcal
