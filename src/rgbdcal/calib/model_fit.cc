#include "rgbdcal/calib/model_fit.h"

#include <cmath>
#include <limits>

#include "rgbdcal/target/board_pose.h"

namespace rgbdcal {

double ChiSquareUpperTail(double chi2, int dof) {
  if (dof <= 0 || !(chi2 >= 0)) return std::isnan(chi2) ? chi2 : 1.0;
  if (std::isinf(chi2)) return 0;
  // The regularised upper incomplete gamma function Q(a, x), a = dof / 2, x = chi2 / 2: by its
  // power series below x = a + 1, by its continued fraction (modified Lentz) above.
  const double a = 0.5 * dof, x = 0.5 * chi2;
  if (x == 0) return 1;
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  constexpr double kEpsilon = 1e-15;
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < kEpsilon * std::abs(sum)) break;
    }
    return std::max(0.0, 1 - std::exp(log_prefix) * sum);
  }
  constexpr double kTiny = std::numeric_limits<double>::min() / kEpsilon;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int n = 1; n < 10000; ++n) {
    const double an = -n * (n - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kEpsilon) break;
  }
  return std::exp(log_prefix) * h;
}

double OwnFitRmsPx(const std::vector<Eigen::Vector2d>& pixels,
                   const std::vector<Eigen::Vector3d>& points_in_board,
                   const Intrinsics& intrinsics) {
  PnpPoseOptions any_fit;
  any_fit.min_points = 4;
  any_fit.max_reprojection_rms_px = std::numeric_limits<double>::infinity();
  const BoardPose pose = EstimatePosePnp(pixels, points_in_board, intrinsics, any_fit);
  return pose.summary.success ? pose.summary.reprojection_rms_px : 0.0;
}

ModelFit TestModelFit(const ModelFitInputs& inputs) {
  ModelFit fit;
  int prior_components = 0;
  double prior_chi2 = 0;
  for (const auto& [name, prior] : inputs.priors) {
    if (prior.components == 0) continue;
    fit.priors[name] = prior;
    prior_components += prior.components;
    prior_chi2 += prior.chi2;
  }
  fit.views = inputs.views;
  fit.corners = inputs.corners;
  const int own_dof = 2 * fit.corners - 6 * fit.views;
  fit.dof = 6 * fit.views + prior_components - inputs.free_parameters;
  if (fit.views == 0 || own_dof <= 0 || !(inputs.own_ss_px2 > 0)) {
    fit.untested_why = "no view has a board pose of its own";
    return fit;
  }
  if (fit.dof <= 0) {
    fit.untested_why = "nothing constrains the views beyond their own fits";
    return fit;
  }
  fit.tested = true;
  fit.reprojection_rms_px = std::sqrt(inputs.fitted_ss_px2 / fit.corners);
  fit.views_rms_px = std::sqrt(inputs.own_ss_px2 / fit.corners);
  const double sigma2 = inputs.own_ss_px2 / own_dof;
  fit.chi2 = std::max(0.0, inputs.fitted_ss_px2 - inputs.own_ss_px2) / sigma2 + prior_chi2;
  fit.p_value = ChiSquareUpperTail(fit.chi2, fit.dof);
  fit.misfit = fit.reprojection_rms_px >= kMisfitRatio * fit.views_rms_px;
  for (const auto& [name, prior] : fit.priors) {
    if (prior.chi2 >= kPulledPriorRms * kPulledPriorRms * prior.components) {
      fit.pulled.push_back(name);
    }
  }
  fit.refuted = fit.p_value < kUnlikelyFit && (fit.misfit || !fit.pulled.empty());
  return fit;
}

ModelFit FitOfBundle(const BundleResult& bundle, const std::vector<double>& own_rms_px,
                     const std::optional<Rigid3d>& stated_tcp_from_cam) {
  const BundleSummary& summary = bundle.summary;
  if (!summary.success) {
    ModelFit fit;
    fit.untested_why = "the bundle failed";
    return fit;
  }
  ModelFitInputs inputs;
  inputs.priors = {{"robot", summary.robot_prior},
                   {"hand_eye", summary.hand_eye_prior},
                   {"rig", summary.rig_prior},
                   {"intrinsics", summary.intrinsics_prior}};
  inputs.free_parameters = summary.free_parameters;
  for (size_t i = 0; i < bundle.view_fits.size(); ++i) {
    const BundleViewFit& view = bundle.view_fits[i];
    if (view.corners == 0) continue;
    const double own = i < own_rms_px.size() ? own_rms_px[i] : 0;
    if (!(own > 0)) {
      // Its corners constrain the bundle, but no fit of its own says what they allow.
      ModelFit fit;
      fit.untested_why = "a view whose corners the bundle used has no board pose of its own";
      return fit;
    }
    ++inputs.views;
    inputs.corners += view.corners;
    inputs.fitted_ss_px2 += view.ss_px2;
    inputs.own_ss_px2 += own * own * view.corners;
  }
  ModelFit fit = TestModelFit(inputs);
  if (stated_tcp_from_cam && summary.hand_eye_prior.components > 0) {
    fit.hand_eye_moved_mm = 1e3 * TranslationDistance(bundle.tcp_from_cam, *stated_tcp_from_cam);
    fit.hand_eye_moved_deg =
        RadToDeg(RotationDistanceRad(bundle.tcp_from_cam, *stated_tcp_from_cam));
  }
  return fit;
}

}  // namespace rgbdcal
