#include "rgbdcal/sim/camera_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace rgbdcal::sim {
namespace {

void FillNormal(cv::Mat1f& field, FastRandom& random) {
  for (int v = 0; v < field.rows; ++v) {
    float* row = field[v];
    for (int u = 0; u < field.cols; ++u) row[u] = random.Normal();
  }
}

// sRGB encoding of a linear signal in digital numbers (0..255), tabulated at 1/16 DN: finer than
// the noise by two orders of magnitude, and it replaces a pow() per channel and pixel.
class SrgbTable {
 public:
  static constexpr int kStepsPerDn = 16;
  SrgbTable() {
    for (int i = 0; i < static_cast<int>(table_.size()); ++i) {
      const double linear = std::min(1.0, i / (255.0 * kStepsPerDn));
      const double encoded =
          linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
      table_[static_cast<size_t>(i)] = static_cast<uint8_t>(std::lround(encoded * 255));
    }
  }
  uint8_t Encode(double signal_dn) const {
    const double index = std::clamp(signal_dn * kStepsPerDn + 0.5, 0.0, table_.size() - 1.0);
    return table_[static_cast<size_t>(index)];
  }

 private:
  std::array<uint8_t, 255 * kStepsPerDn + 1> table_{};
};

}  // namespace

cv::Mat3f BlurRadiance(const cv::Mat3f& radiance, const ColorCameraOptions& options) {
  cv::Mat3f blurred;
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(radiance, blurred, cv::Size(0, 0), options.blur_sigma_px,
                     options.blur_sigma_px, cv::BORDER_REPLICATE);
  } else {
    blurred = radiance.clone();
  }
  return blurred;
}

cv::Mat ExposeColor(const cv::Mat3f& blurred, const ColorCameraOptions& options,
                    FastRandom& random) {
  cv::Mat image(blurred.rows, blurred.cols, CV_8UC3);
  static const SrgbTable srgb;
  // sRGB encoding is applied to the noisy linear signal, as a camera's ISP does after the sensor.
  for (int v = 0; v < blurred.rows; ++v) {
    const cv::Vec3f* in = blurred[v];
    cv::Vec3b* out = image.ptr<cv::Vec3b>(v);
    for (int u = 0; u < blurred.cols; ++u) {
      for (int c = 0; c < 3; ++c) {
        const double signal_dn = 255.0 * options.exposure_gain * in[u][c];
        const double sigma = std::sqrt(options.shot_noise_dn * std::max(0.0, signal_dn) +
                                       options.read_noise_dn * options.read_noise_dn);
        out[u][c] = srgb.Encode(signal_dn + sigma * random.Normal());
      }
    }
  }
  return image;
}

double D415DepthRms(double z_m, double fx_px, const D415DepthOptions& options) {
  return z_m * z_m * options.subpixel_rms_px / (fx_px * options.baseline_m);
}

cv::Mat1b RightImagerSees(const GeometryBuffer& left, const GeometryBuffer& right,
                          const Intrinsics& intrinsics, double baseline_m) {
  cv::Mat1b sees(left.z_m.rows, left.z_m.cols, uint8_t{0});
  for (int v = 0; v < left.z_m.rows; ++v) {
    for (int u = 0; u < left.z_m.cols; ++u) {
      const float z = left.z_m(v, u);
      if (z <= 0) continue;
      const Eigen::Vector3d point_in_left = intrinsics.Deproject(Eigen::Vector2d(u, v), z);
      // Rectified pair: same orientation, the right imager's centre at (+B, 0, 0).
      const Eigen::Vector3d point_in_right = point_in_left - Eigen::Vector3d(baseline_m, 0, 0);
      const Eigen::Vector2d pixel = intrinsics.Project(point_in_right);
      const int ru = static_cast<int>(std::lround(pixel.x()));
      const int rv = static_cast<int>(std::lround(pixel.y()));
      if (ru < 0 || rv < 0 || ru >= intrinsics.width || rv >= intrinsics.height) continue;
      // Visible if the right imager's nearest surface there is this point (a shadow map test).
      const float right_z = right.z_m(rv, ru);
      const float tolerance = std::max(0.004f, 0.01f * z);
      if (right_z > 0 && std::abs(right_z - static_cast<float>(point_in_right.z())) < tolerance) {
        sees(v, u) = 255;
      }
    }
  }
  return sees;
}

DepthImage SimulateDepth(const GeometryBuffer& truth, const cv::Mat1b& right_sees,
                         const cv::Mat1b& board_mask, const Intrinsics& intrinsics,
                         const D415DepthOptions& options, FastRandom& random) {
  const int width = truth.z_m.cols, height = truth.z_m.rows;
  DepthImage depth(width, height, options.depth_units_m);
  const double max_units = 65535.0;
  if (!options.enabled) {
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const double units = std::round(truth.z_m(v, u) / options.depth_units_m);
        depth.data.at<uint16_t>(v, u) = static_cast<uint16_t>(std::clamp(units, 0.0, max_units));
      }
    }
    return depth;
  }

  const double fb = intrinsics.fx * options.baseline_m;  // disparity (px) * Z (m)
  const double min_z = fb / options.disparity_search_px;

  // Correlated unit-variance noise: blur white noise, rescale by the kernel's energy.
  cv::Mat1f noise(height, width);
  FillNormal(noise, random);
  if (options.correlation_sigma_px > 0) {
    cv::Mat1f blurred;
    cv::GaussianBlur(noise, blurred, cv::Size(0, 0), options.correlation_sigma_px);
    const cv::Mat kernel =
        cv::getGaussianKernel(2 * static_cast<int>(std::ceil(4 * options.correlation_sigma_px)) + 1,
                              options.correlation_sigma_px, CV_64F);
    double energy_1d = 0;
    for (int i = 0; i < kernel.rows; ++i) energy_1d += kernel.at<double>(i) * kernel.at<double>(i);
    noise = blurred / static_cast<float>(energy_1d);  // 2-D energy = energy_1d^2; std = sqrt of it
  }

  // Matching-error blobs on the boards: centres drawn per frame.
  cv::Mat1f blob_error(height, width, 0.0f);  // disparity error in px; NaN = hole
  {
    const double r = options.board_blob_radius_px;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        if (!board_mask(v, u) || random.Uniform() >= options.board_blob_density) continue;
        const bool hole = random.Uniform() < options.board_blob_hole_fraction;
        const float error = hole ? NAN : (random.Uniform() < 0.5 ? -1.0f : 1.0f);
        cv::circle(blob_error, cv::Point(u, v), static_cast<int>(std::round(r)), cv::Scalar(error),
                   cv::FILLED);
      }
    }
  }

  const double cos_start = std::cos(options.grazing_start_deg * kPi / 180);
  const double cos_end = std::cos(options.grazing_end_deg * kPi / 180);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const float z_true = truth.z_m(v, u);
      if (z_true <= 0 || !right_sees(v, u)) continue;
      const double z = z_true * (1 + options.depth_scale_bias);
      if (z < min_z || z > options.max_range_m) continue;
      const double c = truth.cos_incidence(v, u);
      if (c < cos_start && random.Uniform() < (cos_start - c) / (cos_start - cos_end)) continue;
      if (random.Uniform() < options.dropout_probability) continue;
      double disparity = fb / z + options.subpixel_rms_px * noise(v, u);
      const float blob = blob_error(v, u);
      if (std::isnan(blob)) continue;
      disparity += blob;
      disparity = std::round(disparity * 32) / 32;  // 5 sub-pixel bits
      if (disparity <= 0) continue;
      const double units = std::round(fb / disparity / options.depth_units_m);
      depth.data.at<uint16_t>(v, u) = static_cast<uint16_t>(std::clamp(units, 0.0, max_units));
    }
  }

  // Flying pixels: at a depth step the matcher's window straddles both surfaces and returns a depth
  // in between; each edge pixel on the far side is replaced with some probability.
  cv::Mat1w data = depth.data;  // shares the pixels
  const cv::Mat1w measured = data.clone();
  const double step_units = options.edge_threshold_m / options.depth_units_m;
  for (int v = 1; v + 1 < height; ++v) {
    for (int u = 1; u + 1 < width; ++u) {
      const uint16_t here = measured(v, u);
      if (here == 0) continue;
      for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const uint16_t there = measured(v + dv, u + du);
        if (there == 0 || here - static_cast<double>(there) < step_units) continue;
        if (random.Uniform() < options.flying_pixel_probability) {
          const double mix = random.Uniform();
          data(v, u) = static_cast<uint16_t>(std::lround(there + mix * (here - there)));
        }
        break;
      }
    }
  }
  return depth;
}

}  // namespace rgbdcal::sim
