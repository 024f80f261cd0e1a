// Whether a bundle's solution fits its model and the errors it was told to expect (beyond the
// paper, whose methods cannot say).
//
// The bundle's expected errors (its covariance) hold only if its model is right: the colour
// intrinsics, the rig's build within its stated tolerance, the robot's and the hand-eye's errors
// within their stated sigmas. Where one is wrong the data show it in one of two ways:
//  - the corners reproject worse than each view alone fits them (its own board pose, PnP): the
//    model cannot place the views as they were seen;
//  - the priors are pulled far beyond their sigmas: the views fit, but only by moving a robot
//    pose, the hand-eye or a face further than the budget allows.
// Which one depends on the weights as well as on the error: a hand-eye off by more than its
// stated accuracy pulls the hand-eye; colour intrinsics off pulled the hand-eye on exact-noise
// test cells (model_fit_test) and showed in the corners on simulated recordings, whose corner
// noise the bundle estimates from its residuals (pipeline/evaluate_test).
// One test covers both: the bundle is the views' own fits constrained, so with the model right
// and Gaussian errors
//   T = (SS_bundle - SS_views) / sigma^2 + sum of the priors' squared residuals (in their sigmas)
// follows a chi-square distribution with d = 6 V + k - p degrees of freedom: V views with a board
// pose of their own (6 parameters each), k prior components, p free bundle parameters. sigma^2,
// the corner noise per coordinate, is the views' own: SS_views / (2 N - 6 V) over N corners.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rgbdcal/calib/bundle.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/sensor/intrinsics.h"

namespace rgbdcal {

struct ModelFit {
  bool tested = false;  // false: no view had a fit of its own, or nothing constrains them
  std::string untested_why;
  int views = 0, corners = 0;
  double reprojection_rms_px = 0;  // the bundle's, 2-D RMS over the views' corners
  double views_rms_px = 0;         // each view's own fit, over the same corners
  double chi2 = 0;                 // T
  int dof = 0;                     // d
  double p_value = 1;              // the chance of a T as large or larger, were the model right
  // Per kind of prior in the problem ("robot", "hand_eye", "rig", "intrinsics").
  std::map<std::string, BundlePriorFit> priors;
  // How far the bundle moved the hand-eye from the stated one (when it estimated it).
  std::optional<double> hand_eye_moved_mm, hand_eye_moved_deg;

  // The verdict. `refuted`: the chance is below kUnlikelyFit and the disagreement is material:
  // the corners reproject at least kMisfitRatio times worse than the views' own fits
  // (`misfit`), or a kind of prior is pulled by at least kPulledPriorRms of its sigmas, RMS over
  // its components (`pulled`).
  bool misfit = false;
  std::vector<std::string> pulled;
  bool refuted = false;
};

constexpr double kUnlikelyFit = 1e-6;
constexpr double kMisfitRatio = 1.2;
constexpr double kPulledPriorRms = 2.0;

// What the test weighs, from any fit of a model to several views' corners with priors.
struct ModelFitInputs {
  int views = 0;             // views with corners, each with a fit of its own (6 parameters)
  int corners = 0;           // their corners
  double fitted_ss_px2 = 0;  // the model's squared reprojection residuals over them, px^2
  double own_ss_px2 = 0;     // the views' own fits', over the same corners
  std::map<std::string, BundlePriorFit> priors;  // by kind; components 0 left out
  int free_parameters = 0;  // the model's, but those that move neither corners nor priors
};
ModelFit TestModelFit(const ModelFitInputs& inputs);

// `own_rms_px[i]`: view i's own fit (2-D RMS px over the same corners: its PnP board pose), for
// the views given to BundleAdjustSet; 0 or NaN where it has none. `stated_tcp_from_cam`: the
// hand-eye the bundle started from, for how far it moved it.
ModelFit FitOfBundle(const BundleResult& bundle, const std::vector<double>& own_rms_px,
                     const std::optional<Rigid3d>& stated_tcp_from_cam = std::nullopt);

// A view's own fit: the 2-D RMS (px) of its corners about their PnP board pose through
// `intrinsics`, however large; 0 when PnP finds no pose.
double OwnFitRmsPx(const std::vector<Eigen::Vector2d>& pixels,
                   const std::vector<Eigen::Vector3d>& points_in_board,
                   const Intrinsics& intrinsics);

// The chi-square distribution's upper tail: P(X >= chi2) for `dof` degrees of freedom.
double ChiSquareUpperTail(double chi2, int dof);

}  // namespace rgbdcal
