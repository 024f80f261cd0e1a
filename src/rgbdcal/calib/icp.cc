#include "rgbdcal/calib/icp.h"

// Open3D: the specific headers only (open3d/Open3D.h costs seconds per translation unit).
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/ColoredICP.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/GlobalOptimizationConvergenceCriteria.h>
#include <open3d/pipelines/registration/GlobalOptimizationMethod.h>
#include <open3d/pipelines/registration/PoseGraph.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>

#include <omp.h>

#include <chrono>
#include <memory>
#include <stdexcept>

namespace rgbdcal {
namespace {

namespace o3d = open3d::geometry;
namespace reg = open3d::pipelines::registration;

std::shared_ptr<o3d::PointCloud> ToCloud(const IcpView& view, const IcpOptions& options) {
  auto cloud = std::make_shared<o3d::PointCloud>();
  cloud->points_.reserve(view.points_in_cam.size());
  for (const Eigen::Vector3f& p : view.points_in_cam) cloud->points_.push_back(p.cast<double>());
  if (view.colors_rgb.size() == view.points_in_cam.size()) {
    cloud->colors_.reserve(view.colors_rgb.size());
    for (const auto& c : view.colors_rgb) {
      cloud->colors_.emplace_back(c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    }
  }
  if (options.voxel_m > 0) cloud = cloud->VoxelDownSample(options.voxel_m);
  return cloud;
}

void AddNormals(o3d::PointCloud& cloud, const IcpOptions& options) {
  cloud.EstimateNormals(
      o3d::KDTreeSearchParamHybrid(options.normal_radius_m, options.normal_max_neighbours));
}

Rigid3d ToRigid(const Eigen::Matrix4d& m) {
  Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  // Re-orthonormalise the solver's matrix (it accumulates small products).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  r = svd.matrixU() * svd.matrixV().transpose();
  return Rigid3d(Eigen::Quaterniond(r).normalized(), m.topRightCorner<3, 1>());
}

// Coarse-to-fine ICP of `source` onto `target` from `init` (target_from_source).
reg::RegistrationResult Register(const o3d::PointCloud& source, const o3d::PointCloud& target,
                                 const Eigen::Matrix4d& init, bool colored,
                                 const IcpOptions& options) {
  reg::RegistrationResult result(init);
  const reg::ICPConvergenceCriteria criteria(options.relative_change, options.relative_change,
                                             options.max_iterations);
  for (double distance : options.max_correspondence_m) {
    if (colored) {
      result = reg::RegistrationColoredICP(
          source, target, distance, result.transformation_,
          reg::TransformationEstimationForColoredICP(options.colored_lambda_geometric), criteria);
    } else {
      result = reg::RegistrationICP(source, target, distance, result.transformation_,
                                    reg::TransformationEstimationPointToPlane(), criteria);
    }
  }
  return result;
}

}  // namespace

const char* IcpMethodName(IcpMethod method) {
  switch (method) {
    case IcpMethod::kPointToPlane:
      return "p2plane";
    case IcpMethod::kColored:
      return "colored";
    case IcpMethod::kMultiway:
      return "multiway";
  }
  return "?";
}

void IcpOptions::Check() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("IcpOptions: ") + what);
  };
  require(voxel_m >= 0, "voxel_m must be >= 0");
  require(normal_radius_m > 0 && normal_max_neighbours >= 3, "normal search must be positive");
  require(!max_correspondence_m.empty(), "max_correspondence_m must not be empty");
  for (double d : max_correspondence_m) require(d > 0, "correspondence distances must be > 0");
  require(max_iterations > 0, "max_iterations must be > 0");
  require(relative_change >= 0, "relative_change must be >= 0");
  require(colored_lambda_geometric >= 0 && colored_lambda_geometric <= 1,
          "colored_lambda_geometric must be in [0, 1]");
  require(min_fitness >= 0 && min_fitness <= 1, "min_fitness must be in [0, 1]");
  require(min_edge_fitness >= 0 && min_edge_fitness <= 1, "min_edge_fitness must be in [0, 1]");
  require(threads >= 1, "threads must be >= 1");
}

IcpResult RegisterViewsIcp(const std::vector<IcpView>& views, const IcpOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  omp_set_num_threads(options.threads);
  IcpResult result;
  const bool colored = options.method == IcpMethod::kColored;
  std::vector<std::shared_ptr<o3d::PointCloud>> clouds;  // camera frame, downsampled
  std::vector<size_t> usable;
  for (size_t i = 0; i < views.size(); ++i) {
    const IcpView& view = views[i];
    if (colored && view.colors_rgb.size() != view.points_in_cam.size()) {
      throw std::invalid_argument("RegisterViewsIcp: coloured ICP needs one colour per point");
    }
    clouds.push_back(ToCloud(view, options));
    if (clouds.back()->points_.size() < 3) {
      result.failures[view.camera] = "no points";
    } else {
      usable.push_back(i);
    }
  }
  if (usable.size() < 2) {
    result.summary.message = "needs at least two views with points";
    for (const IcpView& view : views) result.failures[view.camera] = result.summary.message;
    return result;
  }
  const double final_distance = options.max_correspondence_m.back();

  if (options.method != IcpMethod::kMultiway) {
    for (size_t i : usable) {
      // The rest, placed by the initial poses, in the base frame.
      o3d::PointCloud rest;
      for (size_t j : usable) {
        if (j == i) continue;
        o3d::PointCloud placed = *clouds[j];
        placed.Transform(views[j].initial_base_from_cam.ToMatrix());
        rest += placed;
      }
      std::shared_ptr<o3d::PointCloud> target = options.voxel_m > 0
                                                    ? rest.VoxelDownSample(options.voxel_m)
                                                    : std::make_shared<o3d::PointCloud>(rest);
      AddNormals(*target, options);
      if (colored) AddNormals(*clouds[i], options);
      const reg::RegistrationResult registration = Register(
          *clouds[i], *target, views[i].initial_base_from_cam.ToMatrix(), colored, options);
      IcpViewResult& out = result.cameras[views[i].camera];
      out.points = clouds[i]->points_.size();
      out.fitness = registration.fitness_;
      out.inlier_rmse_m = registration.inlier_rmse_;
      out.registered = registration.fitness_ >= options.min_fitness;
      out.base_from_cam =
          out.registered ? ToRigid(registration.transformation_) : views[i].initial_base_from_cam;
    }
  } else {
    size_t reference = usable.front();
    for (size_t i : usable) {
      if (views[i].camera == options.reference_camera) reference = i;
    }
    for (size_t i : usable) AddNormals(*clouds[i], options);
    reg::PoseGraph graph;
    std::map<size_t, int> node_of;
    for (size_t i : usable) {
      node_of[i] = static_cast<int>(graph.nodes_.size());
      graph.nodes_.emplace_back(views[i].initial_base_from_cam.ToMatrix());
    }
    std::map<size_t, double> best_fitness;
    for (size_t a = 0; a < usable.size(); ++a) {
      for (size_t b = a + 1; b < usable.size(); ++b) {
        const size_t i = usable[a], j = usable[b];
        // cam_j_from_cam_i, from the initial poses.
        const Rigid3d start =
            views[j].initial_base_from_cam.Inverse() * views[i].initial_base_from_cam;
        const Eigen::Matrix4d init = start.ToMatrix();
        const reg::RegistrationResult registration =
            Register(*clouds[i], *clouds[j], init, false, options);
        IcpPair& pair = result.pairs.emplace_back();
        pair.camera_a = views[i].camera;
        pair.camera_b = views[j].camera;
        pair.start_fitness =
            reg::EvaluateRegistration(*clouds[i], *clouds[j], final_distance, init).fitness_;
        pair.fitness = registration.fitness_;
        pair.inlier_rmse_m = registration.inlier_rmse_;
        const Rigid3d moved = ToRigid(registration.transformation_) * start.Inverse();
        pair.moved_m = moved.translation.norm();
        pair.moved_deg = RadToDeg(RotationDistanceRad(moved, Rigid3d::Identity()));
        if (registration.fitness_ < options.min_edge_fitness) continue;
        pair.edge = true;
        best_fitness[i] = std::max(best_fitness[i], registration.fitness_);
        best_fitness[j] = std::max(best_fitness[j], registration.fitness_);
        const Eigen::Matrix6d information = reg::GetInformationMatrixFromPointClouds(
            *clouds[i], *clouds[j], final_distance, registration.transformation_);
        graph.edges_.emplace_back(node_of[i], node_of[j], registration.transformation_, information,
                                  /*uncertain=*/true);
      }
    }
    result.summary.edges = static_cast<int>(graph.edges_.size());
    if (!graph.edges_.empty()) {
      const reg::GlobalOptimizationOption option(final_distance, 0.25, 1.0, node_of[reference]);
      reg::GlobalOptimization(graph, reg::GlobalOptimizationLevenbergMarquardt(),
                              reg::GlobalOptimizationConvergenceCriteria(), option);
    }
    // The optimisation returns the graph without the edges it pruned.
    std::map<int, int> camera_of_node;
    for (const auto& [i, node] : node_of) camera_of_node[node] = views[i].camera;
    for (const reg::PoseGraphEdge& edge : graph.edges_) {
      for (IcpPair& pair : result.pairs) {
        if (pair.camera_a == camera_of_node[edge.source_node_id_] &&
            pair.camera_b == camera_of_node[edge.target_node_id_]) {
          pair.kept = true;
        }
      }
    }
    for (size_t i : usable) {
      IcpViewResult& out = result.cameras[views[i].camera];
      out.points = clouds[i]->points_.size();
      out.fitness = best_fitness.count(i) ? best_fitness[i] : 0;
      out.registered = best_fitness.count(i) > 0;
      out.base_from_cam = ToRigid(graph.nodes_[static_cast<size_t>(node_of[i])].pose_);
    }
  }
  result.summary.success = true;
  result.summary.message = std::string(IcpMethodName(options.method)) + ": " +
                           std::to_string(result.cameras.size()) + " views";
  result.summary.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rgbdcal
