#include "rgbdcal/calib/bundle.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <stdexcept>

namespace rgbdcal {
namespace {

// A pose's two parameter blocks (quaternion x, y, z, w; translation), in ParameterStorage.
struct PoseBlock {
  void Set(const Rigid3d& t) {
    Eigen::Map<Eigen::Vector4d>{q} = t.rotation.normalized().coeffs();
    Eigen::Map<Eigen::Vector3d>{p} = t.translation;
  }
  Rigid3d Get() const {
    return Rigid3d(Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized(),
                   Eigen::Vector3d(p[0], p[1], p[2]));
  }
  double* q = nullptr;
  double* p = nullptr;
};

// Every parameter block of a problem in one array, handed out in a fixed order. Ceres orders the
// covariance's columns by the blocks' addresses: blocks in separate allocations (whose order
// depends on the heap) made the reported standard deviations differ in their last digits from
// run to run.
class ParameterStorage {
 public:
  explicit ParameterStorage(size_t num_doubles) : values_(num_doubles, 0.0) {}
  PoseBlock Pose(const Rigid3d& initial) {
    PoseBlock block{Take(4), Take(3)};
    block.Set(initial);
    return block;
  }
  double* Take(size_t n) {
    if (used_ + n > values_.size()) throw std::logic_error("ParameterStorage: out of space");
    double* block = values_.data() + used_;
    used_ += n;
    return block;
  }

 private:
  std::vector<double> values_;
  size_t used_ = 0;
};

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// x_in_base of a board point: base_from_rig * rig_from_board * x.
template <typename T>
Vec3<T> BoardToBase(const T* qr, const T* tr, const T* qb, const T* tb, const Vec3<T>& x) {
  const Eigen::Map<const Eigen::Quaternion<T>> rig_q(qr), board_q(qb);
  const Eigen::Map<const Vec3<T>> rig_t(tr), board_t(tb);
  return rig_q * (board_q * x + board_t) + rig_t;
}

struct ReprojectionCost {
  template <typename T>
  bool operator()(const T* qc, const T* tc, const T* qr, const T* tr, const T* qb, const T* tb,
                  T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> cam_q(qc);
    const Eigen::Map<const Vec3<T>> cam_t(tc);
    const Vec3<T> in_base = BoardToBase(qr, tr, qb, tb, point.cast<T>().eval());
    const Vec3<T> p = cam_q.conjugate() * (in_base - cam_t);
    if (p.z() <= T(1e-6)) return false;
    const T scale = T(*inverse_sigma);
    residual[0] = scale * T(fx) * (p.x() / p.z() - T(normalized.x()));
    residual[1] = scale * T(fy) * (p.y() / p.z() - T(normalized.y()));
    return true;
  }
  Eigen::Vector3d point;       // in the board
  Eigen::Vector2d normalized;  // undistorted x/z, y/z of the observed pixel
  double fx, fy;
  const double* inverse_sigma;  // 1 / pixel sigma, px^-1 (changes between passes)
};

// A corner through an estimated pinhole k = (fx, fy, cx, cy) and the recorded lens, in pixels.
struct IntrinsicReprojectionCost {
  template <typename T>
  bool operator()(const T* qc, const T* tc, const T* qr, const T* tr, const T* qb, const T* tb,
                  const T* k, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> cam_q(qc);
    const Eigen::Map<const Vec3<T>> cam_t(tc);
    const Vec3<T> in_base = BoardToBase(qr, tr, qb, tb, point.cast<T>().eval());
    const Vec3<T> p = cam_q.conjugate() * (in_base - cam_t);
    if (p.z() <= T(1e-6)) return false;
    T coeffs[kLensCoefficients];
    for (int j = 0; j < kLensCoefficients; ++j) coeffs[j] = T(lens->coeffs[static_cast<size_t>(j)]);
    const Eigen::Matrix<T, 2, 1> d =
        DistortNormalized(lens->model, coeffs, T(p.x() / p.z()), T(p.y() / p.z()));
    const T scale = T(*inverse_sigma);
    residual[0] = scale * (k[0] * d.x() + k[2] - T(pixel.x()));
    residual[1] = scale * (k[1] * d.y() + k[3] - T(pixel.y()));
    return true;
  }
  Eigen::Vector3d point;  // in the board
  Eigen::Vector2d pixel;  // observed
  const Intrinsics* lens;
  const double* inverse_sigma;
};

// The estimated pinhole within the factory calibration's sigmas of the recorded one.
struct IntrinsicsPriorCost {
  template <typename T>
  bool operator()(const T* k, T* residual) const {
    for (int j = 0; j < 4; ++j) residual[j] = (k[j] - T(recorded[j])) * T(inverse_sigma[j]);
    return true;
  }
  Eigen::Vector4d recorded, inverse_sigma;
};

// A lifted corner against its board's plane z = 0, after the depth correction (scale, offset).
struct DepthCost {
  template <typename T>
  bool operator()(const T* qc, const T* tc, const T* qr, const T* tr, const T* qb, const T* tb,
                  const T* depth, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> cam_q(qc), rig_q(qr), board_q(qb);
    const Eigen::Map<const Vec3<T>> cam_t(tc), rig_t(tr), board_t(tb);
    const T factor = depth[0] + depth[1] / T(point.z());
    const Vec3<T> in_base = cam_q * (point.cast<T>() * factor) + cam_t;
    const Vec3<T> in_board =
        board_q.conjugate() * (rig_q.conjugate() * (in_base - rig_t) - board_t);
    residual[0] = in_board.z() * T(*inverse_sigma_1m / (point.z() * point.z()));
    return true;
  }
  Eigen::Vector3d point;  // colour camera frame, as measured
  const double* inverse_sigma_1m;
};

template <typename T>
void RotationResidual(const Eigen::Quaternion<T>& rotation, double inverse_sigma, T* residual) {
  const T wxyz[4] = {rotation.w(), rotation.x(), rotation.y(), rotation.z()};
  ceres::QuaternionToAngleAxis(wxyz, residual);
  for (int k = 0; k < 3; ++k) residual[k] *= T(inverse_sigma);
}

// E = base_from_tcp^-1 * base_from_cam * tcp_from_cam^-1: the robot's pose error, N(0, sigma).
struct TcpPriorCost {
  template <typename T>
  bool operator()(const T* qc, const T* tc, const T* qx, const T* tx, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> cam_q(qc), x_q(qx);
    const Eigen::Map<const Vec3<T>> cam_t(tc), x_t(tx);
    const Eigen::Quaternion<T> tcp_inv = base_from_tcp.rotation.conjugate().cast<T>();
    const Eigen::Quaternion<T> cam_x_inv = cam_q * x_q.conjugate();
    RotationResidual<T>(tcp_inv * cam_x_inv, inverse_rotation_sigma, residual);
    const Vec3<T> t = tcp_inv * (cam_t - cam_x_inv * x_t - base_from_tcp.translation.cast<T>());
    for (int k = 0; k < 3; ++k) residual[3 + k] = t[k] * T(inverse_translation_sigma);
    return true;
  }
  Rigid3d base_from_tcp;
  double inverse_rotation_sigma, inverse_translation_sigma;
};

// G = nominal^-1 * pose, N(0, sigma).
struct PosePriorCost {
  template <typename T>
  bool operator()(const T* q, const T* t, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> pose_q(q);
    const Eigen::Map<const Vec3<T>> pose_t(t);
    const Eigen::Quaternion<T> nominal_inv = nominal.rotation.conjugate().cast<T>();
    RotationResidual<T>(nominal_inv * pose_q, inverse_rotation_sigma, residual);
    const Vec3<T> d = nominal_inv * (pose_t - nominal.translation.cast<T>());
    for (int k = 0; k < 3; ++k) residual[3 + k] = d[k] * T(inverse_translation_sigma);
    return true;
  }
  Rigid3d nominal;
  double inverse_rotation_sigma, inverse_translation_sigma;
};

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

// 1.4826 x the median absolute value: the sigma of the inliers of normal residuals.
double RobustSigma(std::vector<double> values) {
  if (values.empty()) return 0;
  for (double& v : values) v = std::abs(v);
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return 1.4826 * *middle;
}

double Rms(const std::vector<double>& values, size_t group) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size() / group));
}

std::vector<double> Residuals(ceres::Problem& problem,
                              const std::vector<ceres::ResidualBlockId>& blocks) {
  std::vector<double> residuals;
  if (blocks.empty()) return residuals;
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.residual_blocks = blocks;
  evaluate.apply_loss_function = false;
  problem.Evaluate(evaluate, nullptr, &residuals, nullptr, nullptr);
  return residuals;
}

}  // namespace

void BundleOptions::Check() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("BundleOptions: ") + what);
  };
  require(loss_scale > 0, "loss_scale must be > 0");
  require(pixel_sigma_px > 0, "pixel_sigma_px must be > 0");
  require(min_corners >= 4, "min_corners must be >= 4");
  require(depth_sigma_1m_m > 0, "depth_sigma_1m_m must be > 0");
  require(use_depth || (!estimate_depth_scale && !estimate_depth_offset),
          "a depth correction needs use_depth");
  require(robot_translation_sigma_m > 0 && robot_rotation_sigma_deg > 0,
          "robot sigmas must be > 0");
  require(handeye_translation_sigma_m > 0 && handeye_rotation_sigma_deg > 0,
          "hand-eye sigmas must be > 0");
  require(rig_translation_sigma_m > 0 && rig_rotation_sigma_deg > 0, "rig sigmas must be > 0");
  require(intrinsics_focal_sigma > 0 && intrinsics_center_sigma_px > 0,
          "intrinsics sigmas must be > 0");
  require(max_iterations > 0, "max_iterations must be > 0");
}

BundleResult BundleAdjustSet(const std::vector<BundleView>& views, const RigSpec& rig,
                             const std::optional<Rigid3d>& tcp_from_cam,
                             const std::optional<Rigid3d>& initial_base_from_rig,
                             const BundleOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  BundleResult result;
  BundleSummary& summary = result.summary;
  for (const BoardSpec& board : rig.boards) result.rig_from_board.push_back(board.rig_from_board);
  if (tcp_from_cam) result.tcp_from_cam = *tcp_from_cam;
  auto fail = [&](const std::string& why) {
    summary.message = why;
    for (const BundleView& view : views) result.failures[view.camera] = why;
    return result;
  };
  for (const BundleView& view : views) {
    if (view.pixels.size() != view.points_in_board.size()) {
      throw std::invalid_argument("BundleAdjustSet: pixels and points differ in number");
    }
    if (view.board >= static_cast<int>(rig.boards.size())) {
      throw std::invalid_argument("BundleAdjustSet: board index out of range");
    }
  }
  if (options.use_tcp_priors && !tcp_from_cam) return fail("TCP priors need tcp_from_cam");

  // Cameras (views of one camera share its pose) and placements (each its own base_from_rig), in
  // the order the views first name them.
  std::vector<int> cameras, placements;
  std::vector<size_t> camera_of(views.size()), placement_of(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const auto add = [](std::vector<int>& list, int value) {
      const auto found = std::find(list.begin(), list.end(), value);
      if (found != list.end()) return static_cast<size_t>(found - list.begin());
      list.push_back(value);
      return list.size() - 1;
    };
    camera_of[i] = add(cameras, views[i].camera);
    placement_of[i] = add(placements, views[i].placement);
  }
  const bool any_fixed = std::any_of(views.begin(), views.end(), [](const BundleView& view) {
    return view.fixed_base_from_cam.has_value();
  });

  // The start of each placement's base_from_rig: the caller's (one placement), else from its first
  // view with a known or robot pose and a board pose.
  std::vector<std::optional<Rigid3d>> base_from_rig(placements.size());
  if (placements.size() == 1) base_from_rig[0] = initial_base_from_rig;
  for (size_t i = 0; i < views.size(); ++i) {
    const BundleView& view = views[i];
    std::optional<Rigid3d>& start_rig = base_from_rig[placement_of[i]];
    if (start_rig || !view.cam_from_board || view.board < 0) continue;
    const Rigid3d board_from_rig =
        rig.boards[static_cast<size_t>(view.board)].rig_from_board.Inverse();
    if (view.fixed_base_from_cam) {
      start_rig = *view.fixed_base_from_cam * *view.cam_from_board * board_from_rig;
    } else if (view.base_from_tcp && tcp_from_cam) {
      start_rig = *view.base_from_tcp * *tcp_from_cam * *view.cam_from_board * board_from_rig;
    }
  }
  if (std::none_of(base_from_rig.begin(), base_from_rig.end(),
                   [](const std::optional<Rigid3d>& pose) { return pose.has_value(); })) {
    return fail("no view has both a robot (or known) pose and a board pose");
  }

  std::set<int> units;
  for (const BundleView& view : views) units.insert(view.unit);
  ParameterStorage storage(7 * (1 + placements.size() + rig.boards.size() + cameras.size()) +
                           6 * units.size());
  std::vector<PoseBlock> rig_blocks;
  for (const std::optional<Rigid3d>& pose : base_from_rig) {
    rig_blocks.push_back(storage.Pose(pose.value_or(Rigid3d())));
  }
  const PoseBlock x_block = storage.Pose(tcp_from_cam.value_or(Rigid3d()));
  std::vector<PoseBlock> board_blocks;
  for (const BoardSpec& board : rig.boards)
    board_blocks.push_back(storage.Pose(board.rig_from_board));
  std::vector<PoseBlock> cam_blocks;
  for (size_t c = 0; c < cameras.size(); ++c) cam_blocks.push_back(storage.Pose(Rigid3d()));
  // Per camera unit (z_true = scale * z_measured + offset), added to the problem when used.
  std::map<int, double*> depth_blocks, unit_depth;
  for (int unit : units) {
    double* depth = storage.Take(2);
    depth[0] = 1.0;
    unit_depth[unit] = depth;
  }
  // Per unit (fx, fy, cx, cy), from its views' recorded intrinsics, when estimated.
  std::map<int, double*> intrinsics_blocks;
  std::map<int, const Intrinsics*> recorded_intrinsics;
  if (options.estimate_intrinsics) {
    for (const BundleView& view : views) {
      const auto [found, added] = recorded_intrinsics.try_emplace(view.unit, &view.intrinsics);
      if (!added && *found->second != view.intrinsics) {
        return fail("the views of camera unit " + std::to_string(view.unit) +
                    " state different colour intrinsics; one estimate cannot serve them");
      }
    }
    for (const auto& [unit, recorded] : recorded_intrinsics) {
      double* k = storage.Take(4);
      k[0] = recorded->fx, k[1] = recorded->fy, k[2] = recorded->cx, k[3] = recorded->cy;
      intrinsics_blocks[unit] = k;
    }
  }

  // Each camera's start: known, else from its first view with corners on a started placement, else
  // its robot pose; and a placement no known or robot pose started, from a started camera's view
  // of it. Started cameras start placements and placements cameras, until neither starts more.
  const auto has_corners = [&](const BundleView& view) {
    return view.board >= 0 && static_cast<int>(view.pixels.size()) >= options.min_corners;
  };
  const bool with_tcp = options.use_tcp_priors;
  std::vector<bool> started(cameras.size(), false);
  const auto propagate = [&] {
    for (bool progress = true; progress;) {
      progress = false;
      for (size_t i = 0; i < views.size(); ++i) {
        const BundleView& view = views[i];
        const size_t c = camera_of[i];
        std::optional<Rigid3d>& rig_start = base_from_rig[placement_of[i]];
        const bool seen = has_corners(view) && view.cam_from_board.has_value();
        const Rigid3d* rig_from_board =
            view.board >= 0 ? &rig.boards[static_cast<size_t>(view.board)].rig_from_board : nullptr;
        if (!started[c] && view.fixed_base_from_cam) {
          cam_blocks[c].Set(*view.fixed_base_from_cam);
        } else if (!started[c] && seen && rig_start) {
          cam_blocks[c].Set(*rig_start * *rig_from_board * view.cam_from_board->Inverse());
        } else if (started[c] && seen && !rig_start) {
          rig_start = cam_blocks[c].Get() * *view.cam_from_board * rig_from_board->Inverse();
          rig_blocks[placement_of[i]].Set(*rig_start);
          progress = true;
          continue;
        } else {
          continue;
        }
        started[c] = true;
        progress = true;
      }
    }
  };
  propagate();
  for (size_t i = 0; i < views.size(); ++i) {
    const size_t c = camera_of[i];
    if (started[c] || !views[i].base_from_tcp || !tcp_from_cam) continue;
    cam_blocks[c].Set(*views[i].base_from_tcp * *tcp_from_cam);
    started[c] = true;
  }
  propagate();

  std::vector<bool> placed(cameras.size(), false);
  std::vector<int> corners_used(cameras.size(), 0), depth_used(cameras.size(), 0);
  double inverse_pixel_sigma = 1 / options.pixel_sigma_px;
  double inverse_depth_sigma = 1 / options.depth_sigma_1m_m;
  ceres::Problem problem;
  // The problem owns a loss once a residual block uses it; until then (and if none does) these do.
  std::unique_ptr<ceres::LossFunction> loss_owner(MakeLoss(options.loss, options.loss_scale));
  std::unique_ptr<ceres::LossFunction> depth_loss_owner(MakeLoss(options.loss, options.loss_scale));
  ceres::LossFunction* loss = loss_owner.get();
  ceres::LossFunction* depth_loss = depth_loss_owner.get();
  std::vector<ceres::ResidualBlockId> pixel_ids, depth_ids;
  // The priors' residuals, in their stated sigmas: how far the data pulled each from its value.
  std::vector<ceres::ResidualBlockId> robot_prior_ids, hand_eye_prior_ids, rig_prior_ids,
      intrinsics_prior_ids;
  std::vector<size_t> pixel_view;      // per reprojection residual, the view (for its fit)
  std::vector<int> depth_units;        // per depth residual, the unit (for the counts)
  std::vector<double> depth_point_z;   // ... and the measured z (for the plane distances)
  std::map<int, std::string> why_not;  // camera -> why a view of it adds nothing
  for (size_t i = 0; i < views.size(); ++i) {
    const BundleView& view = views[i];
    const size_t c = camera_of[i];
    PoseBlock& cam = cam_blocks[c];
    PoseBlock& rig_block = rig_blocks[placement_of[i]];
    const bool corners = has_corners(view) && base_from_rig[placement_of[i]].has_value();
    const bool has_tcp = with_tcp && view.base_from_tcp.has_value();
    if (!started[c]) {
      why_not[view.camera] = "no board pose and no robot pose to start from";
      continue;
    }
    if (!corners && !has_tcp && !view.fixed_base_from_cam) {
      why_not[view.camera] = view.board < 0 || view.pixels.empty()
                                 ? "no corners and no robot prior"
                                 : "too few corners and no robot prior";
      continue;
    }
    placed[c] = true;
    if (corners) {
      PoseBlock& board = board_blocks[static_cast<size_t>(view.board)];
      double* const k_block =
          options.estimate_intrinsics ? intrinsics_blocks.at(view.unit) : nullptr;
      for (size_t k = 0; k < view.pixels.size(); ++k) {
        if (k_block) {
          pixel_ids.push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<IntrinsicReprojectionCost, 2, 4, 3, 4, 3, 4, 3, 4>(
                  new IntrinsicReprojectionCost{view.points_in_board[k], view.pixels[k],
                                                &view.intrinsics, &inverse_pixel_sigma}),
              loss, cam.q, cam.p, rig_block.q, rig_block.p, board.q, board.p, k_block));
          pixel_view.push_back(i);
          continue;
        }
        const Eigen::Vector3d ray = view.intrinsics.Deproject(view.pixels[k], 1.0);
        pixel_ids.push_back(problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3, 4, 3, 4, 3>(
                new ReprojectionCost{view.points_in_board[k], ray.head<2>(), view.intrinsics.fx,
                                     view.intrinsics.fy, &inverse_pixel_sigma}),
            loss, cam.q, cam.p, rig_block.q, rig_block.p, board.q, board.p));
        pixel_view.push_back(i);
      }
      corners_used[c] += static_cast<int>(view.pixels.size());
      if (options.use_depth) {
        double* depth = depth_blocks.try_emplace(view.unit, unit_depth.at(view.unit)).first->second;
        for (const Eigen::Vector3d& point : view.depth_points) {
          if (!(point.z() > 0)) continue;
          depth_ids.push_back(problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<DepthCost, 1, 4, 3, 4, 3, 4, 3, 2>(
                  new DepthCost{point, &inverse_depth_sigma}),
              depth_loss, cam.q, cam.p, rig_block.q, rig_block.p, board.q, board.p, depth));
          depth_units.push_back(view.unit);
          depth_point_z.push_back(point.z());
          ++depth_used[c];
        }
      }
    }
    if (has_tcp) {
      robot_prior_ids.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<TcpPriorCost, 6, 4, 3, 4, 3>(
              new TcpPriorCost{*view.base_from_tcp, 1 / DegToRad(options.robot_rotation_sigma_deg),
                               1 / options.robot_translation_sigma_m}),
          nullptr, cam.q, cam.p, x_block.q, x_block.p));
    }
  }
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!placed[c]) {
      const auto why = why_not.find(cameras[c]);
      result.failures[cameras[c]] = why != why_not.end() ? why->second : "not placed";
    }
  }
  // A known pose is what it is: held (and without corners not in the problem at all).
  for (size_t i = 0; i < views.size(); ++i) {
    const PoseBlock& cam = cam_blocks[camera_of[i]];
    if (!problem.HasParameterBlock(cam.q) || problem.HasManifold(cam.q)) continue;
    problem.SetManifold(cam.q, new ceres::EigenQuaternionManifold);
    if (views[i].fixed_base_from_cam) {
      problem.SetParameterBlockConstant(cam.q);
      problem.SetParameterBlockConstant(cam.p);
    }
  }
  if (!pixel_ids.empty()) static_cast<void>(loss_owner.release());
  if (!depth_ids.empty()) static_cast<void>(depth_loss_owner.release());
  summary.views = static_cast<int>(std::count(placed.begin(), placed.end(), true));
  if (summary.views == 0) return fail("no view has corners or a robot prior");
  if (pixel_ids.empty() && !with_tcp) return fail("no view has enough corners");

  // Fixed and free blocks. Without the TCP chain or a known pose nothing ties a placement to the
  // base frame: its rig is held where it started.
  for (PoseBlock& rig_block : rig_blocks) {
    if (!problem.HasParameterBlock(rig_block.q)) continue;
    problem.SetManifold(rig_block.q, new ceres::EigenQuaternionManifold);
    if (!with_tcp && !any_fixed) {
      problem.SetParameterBlockConstant(rig_block.q);
      problem.SetParameterBlockConstant(rig_block.p);
    }
  }
  if (problem.HasParameterBlock(x_block.q)) {
    problem.SetManifold(x_block.q, new ceres::EigenQuaternionManifold);
    if (options.estimate_tcp_from_cam) {
      hand_eye_prior_ids.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PosePriorCost, 6, 4, 3>(
              new PosePriorCost{*tcp_from_cam, 1 / DegToRad(options.handeye_rotation_sigma_deg),
                                1 / options.handeye_translation_sigma_m}),
          nullptr, x_block.q, x_block.p));
    } else {
      problem.SetParameterBlockConstant(x_block.q);
      problem.SetParameterBlockConstant(x_block.p);
    }
  }
  for (size_t b = 0; b < board_blocks.size(); ++b) {
    PoseBlock& board = board_blocks[b];
    if (!problem.HasParameterBlock(board.q)) continue;
    problem.SetManifold(board.q, new ceres::EigenQuaternionManifold);
    if (options.refine_rig && b > 0) {
      rig_prior_ids.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PosePriorCost, 6, 4, 3>(new PosePriorCost{
              rig.boards[b].rig_from_board, 1 / DegToRad(options.rig_rotation_sigma_deg),
              1 / options.rig_translation_sigma_m}),
          nullptr, board.q, board.p));
    } else {
      problem.SetParameterBlockConstant(board.q);
      problem.SetParameterBlockConstant(board.p);
    }
  }
  for (const auto& [unit, k] : intrinsics_blocks) {
    if (!problem.HasParameterBlock(k)) continue;
    const Intrinsics& recorded = *recorded_intrinsics.at(unit);
    const double center_sigma_px = options.intrinsics_center_sigma_px * recorded.width / 1280.0;
    intrinsics_prior_ids.push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<IntrinsicsPriorCost, 4, 4>(new IntrinsicsPriorCost{
            Eigen::Vector4d(recorded.fx, recorded.fy, recorded.cx, recorded.cy),
            Eigen::Vector4d(1 / (options.intrinsics_focal_sigma * recorded.fx),
                            1 / (options.intrinsics_focal_sigma * recorded.fy), 1 / center_sigma_px,
                            1 / center_sigma_px)}),
        nullptr, k));
  }
  for (auto& [unit, depth] : depth_blocks) {
    if (options.estimate_depth_scale && options.estimate_depth_offset) continue;
    if (options.estimate_depth_scale) {
      problem.SetManifold(depth, new ceres::SubsetManifold(2, {1}));
    } else if (options.estimate_depth_offset) {
      problem.SetManifold(depth, new ceres::SubsetManifold(2, {0}));
    } else {
      problem.SetParameterBlockConstant(depth);
    }
  }

  // Solve; re-solve with the noise levels the residuals show until they settle.
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary solver_summary;
  for (int pass = 0; pass < 5; ++pass) {
    ceres::Solve(solver_options, &problem, &solver_summary);
    ++summary.passes;
    summary.iterations += static_cast<int>(solver_summary.iterations.size());
    if (pass == 0) summary.initial_cost = solver_summary.initial_cost;
    if (!solver_summary.IsSolutionUsable()) return fail("Ceres: " + solver_summary.message);
    if (!options.estimate_noise) break;
    bool settled = true;
    const double pixel_factor = RobustSigma(Residuals(problem, pixel_ids));
    if (pixel_factor > 0) {
      const double sigma = std::max(1e-4, pixel_factor / inverse_pixel_sigma);
      settled = settled && std::abs(sigma * inverse_pixel_sigma - 1) < 0.05;
      inverse_pixel_sigma = 1 / sigma;
    }
    const double depth_factor = RobustSigma(Residuals(problem, depth_ids));
    if (depth_factor > 0) {
      const double sigma = std::max(1e-6, depth_factor / inverse_depth_sigma);
      settled = settled && std::abs(sigma * inverse_depth_sigma - 1) < 0.05;
      inverse_depth_sigma = 1 / sigma;
    }
    if (settled) break;
  }
  summary.final_cost = solver_summary.final_cost;
  summary.residuals = problem.NumResiduals();
  summary.pixel_sigma_px = 1 / inverse_pixel_sigma;
  summary.depth_sigma_1m_m = options.use_depth ? 1 / inverse_depth_sigma : 0;
  const std::vector<double> pixel = Residuals(problem, pixel_ids);
  summary.reprojection_rms_px = Rms(pixel, 2) / inverse_pixel_sigma;
  const auto prior_fit = [&](const std::vector<ceres::ResidualBlockId>& ids) {
    BundlePriorFit fit;
    for (double r : Residuals(problem, ids)) {
      fit.chi2 += r * r;
      ++fit.components;
    }
    return fit;
  };
  {
    // Each view's squared reprojection residuals in px^2 (the residuals are in sigma units), and
    // the free parameters that move corners or priors (the depth corrections move neither).
    result.view_fits.assign(views.size(), BundleViewFit());
    for (size_t r = 0; r < pixel.size(); ++r) {
      BundleViewFit& fit = result.view_fits[pixel_view[r / 2]];
      fit.ss_px2 += std::pow(pixel[r] / inverse_pixel_sigma, 2);
      if (r % 2 == 0) ++fit.corners;
    }
    std::set<const double*> depth_parameters;
    for (const auto& [unit, depth] : depth_blocks) depth_parameters.insert(depth);
    std::vector<double*> parameters;
    problem.GetParameterBlocks(&parameters);
    for (double* block : parameters) {
      if (problem.IsParameterBlockConstant(block) || depth_parameters.count(block)) continue;
      summary.free_parameters += problem.ParameterBlockTangentSize(block);
    }
  }
  summary.robot_prior = prior_fit(robot_prior_ids);
  summary.hand_eye_prior = prior_fit(hand_eye_prior_ids);
  summary.rig_prior = prior_fit(rig_prior_ids);
  summary.intrinsics_prior = prior_fit(intrinsics_prior_ids);
  {
    // Plane distances in metres (the residuals are in sigma(z) units).
    std::vector<double> distances = Residuals(problem, depth_ids);
    for (size_t k = 0; k < distances.size(); ++k) {
      distances[k] *= depth_point_z[k] * depth_point_z[k] / inverse_depth_sigma;
    }
    summary.depth_rms_m = Rms(distances, 1);
  }

  result.base_from_rig = rig_blocks.front().Get();
  for (size_t p = 0; p < placements.size(); ++p) {
    if (base_from_rig[p]) result.placements[placements[p]] = rig_blocks[p].Get();
  }
  result.tcp_from_cam = x_block.Get();
  for (size_t b = 0; b < board_blocks.size(); ++b) result.rig_from_board[b] = board_blocks[b].Get();
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!placed[c]) continue;
    BundleCameraPose& pose = result.cameras[cameras[c]];
    pose.base_from_cam = cam_blocks[c].Get();
    pose.corners = corners_used[c];
    pose.depth_points = depth_used[c];
  }
  for (const auto& [unit, k] : intrinsics_blocks) {
    if (!problem.HasParameterBlock(k)) continue;
    BundleIntrinsics& estimate = result.intrinsics[unit];
    estimate.intrinsics = *recorded_intrinsics.at(unit);
    estimate.intrinsics.fx = k[0], estimate.intrinsics.fy = k[1];
    estimate.intrinsics.cx = k[2], estimate.intrinsics.cy = k[3];
  }
  for (size_t i = 0; i < views.size(); ++i) {
    const auto found = result.intrinsics.find(views[i].unit);
    if (found != result.intrinsics.end() && placed[camera_of[i]] && has_corners(views[i]) &&
        base_from_rig[placement_of[i]]) {
      found->second.corners += static_cast<int>(views[i].pixels.size());
    }
  }
  for (const auto& [unit, depth] : depth_blocks) {
    BundleDepthCorrection& correction = result.depth_corrections[unit];
    correction.scale = depth[0];
    correction.offset_m = depth[1];
    correction.points = static_cast<int>(std::count(depth_units.begin(), depth_units.end(), unit));
  }

  if (options.compute_covariance) {
    ceres::Covariance::Options covariance_options;
    // Sparse QR: the problem is of full rank with the priors, and it is ~3x faster than the dense
    // SVD here. Eigen's, not SuiteSparse's: as fast on these problems, and its result does not
    // vary from run to run (SuiteSparse's still varied in its last digits).
    covariance_options.algorithm_type = ceres::SPARSE_QR;
    covariance_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    covariance_options.num_threads = 1;
    ceres::Covariance covariance(covariance_options);
    // A held pose has no covariance (it stays zero).
    std::vector<bool> estimated(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c) {
      estimated[c] = placed[c] && problem.HasParameterBlock(cam_blocks[c].q) &&
                     !problem.IsParameterBlockConstant(cam_blocks[c].q);
    }
    std::vector<std::pair<const double*, const double*>> blocks;
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (!estimated[c]) continue;
      blocks.push_back({cam_blocks[c].q, cam_blocks[c].q});
      blocks.push_back({cam_blocks[c].p, cam_blocks[c].p});
      blocks.push_back({cam_blocks[c].q, cam_blocks[c].p});
    }
    const bool depth_free = options.estimate_depth_scale || options.estimate_depth_offset;
    for (const auto& [unit, depth] : depth_blocks) {
      if (depth_free) blocks.push_back({depth, depth});
    }
    for (const auto& [unit, k] : intrinsics_blocks) {
      if (problem.HasParameterBlock(k)) blocks.push_back({k, k});
    }
    if (covariance.Compute(blocks, &problem)) {
      summary.covariance_ok = true;
      for (size_t c = 0; c < cameras.size(); ++c) {
        if (!estimated[c]) continue;
        // Ceres returns row-major blocks.
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rotation, translation, cross;
        covariance.GetCovarianceBlockInTangentSpace(cam_blocks[c].q, cam_blocks[c].q,
                                                    rotation.data());
        covariance.GetCovarianceBlockInTangentSpace(cam_blocks[c].p, cam_blocks[c].p,
                                                    translation.data());
        covariance.GetCovarianceBlockInTangentSpace(cam_blocks[c].q, cam_blocks[c].p, cross.data());
        BundleCameraPose& pose = result.cameras[cameras[c]];
        // EigenQuaternionManifold's Plus(q, d) = [cos|d|, sin|d| d/|d|] * q turns by 2|d| about
        // d, in the base frame: the rotation vector is 2 d, and the angle's std 2 std(d).
        pose.rotation_std_deg = 2 * rotation.diagonal().cwiseMax(0).cwiseSqrt() * (180.0 / kPi);
        pose.translation_std_mm = translation.diagonal().cwiseMax(0).cwiseSqrt() * 1e3;
        pose.covariance.topLeftCorner<3, 3>() = 4 * rotation;
        pose.covariance.topRightCorner<3, 3>() = 2 * cross;
        pose.covariance.bottomLeftCorner<3, 3>() = 2 * cross.transpose();
        pose.covariance.bottomRightCorner<3, 3>() = translation;
      }
      for (const auto& [unit, k] : intrinsics_blocks) {
        if (!problem.HasParameterBlock(k)) continue;
        Eigen::Matrix4d c;
        covariance.GetCovarianceBlock(k, k, c.data());
        result.intrinsics.at(unit).covariance = c;
        result.intrinsics.at(unit).std_px = c.diagonal().cwiseMax(0).cwiseSqrt();
      }
      for (auto& [unit, depth] : depth_blocks) {
        if (!depth_free) continue;
        BundleDepthCorrection& correction = result.depth_corrections[unit];
        if (options.estimate_depth_scale && options.estimate_depth_offset) {
          Eigen::Matrix2d c;
          covariance.GetCovarianceBlock(depth, depth, c.data());
          correction.scale_std = std::sqrt(std::max(0.0, c(0, 0)));
          correction.offset_std_m = std::sqrt(std::max(0.0, c(1, 1)));
        } else {
          double c = 0;
          covariance.GetCovarianceBlockInTangentSpace(depth, depth, &c);
          (options.estimate_depth_scale ? correction.scale_std : correction.offset_std_m) =
              std::sqrt(std::max(0.0, c));
        }
      }
    }
  }
  summary.success = true;
  summary.message = solver_summary.BriefReport();
  summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rgbdcal
