// ICP baselines for one set's camera poses (beyond the paper, which argues ICP needs overlap the
// views do not have): the adapter to Open3D 0.16's registration (the only user of Open3D in the
// library; no Open3D type crosses this header).
//
//  - kPointToPlane / kColored: each view registered onto the fused rest, i.e. the other views'
//    clouds placed by their initial poses and merged, by point-to-plane ICP or Park et al.'s
//    coloured ICP (Open3D's RegistrationColoredICP), coarse to fine over the correspondence
//    distances of IcpOptions. Every view against the initial rest (not the refined one): the
//    result does not depend on the order of the views.
//  - kMultiway: Open3D's multiway registration: a pose graph over the views (one node per view,
//    an edge per pair whose point-to-plane ICP overlaps enough, with its information matrix, each
//    a loop closure the line process may prune),
//    optimised by Open3D's GlobalOptimization (Choi et al. 2015's line process prunes bad edges),
//    the reference view held at its initial pose.
//
// Frames: points in each view's camera frame (m); poses base_from_cam.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "rgbdcal/geometry/rigid3.h"

namespace rgbdcal {

struct IcpView {
  int camera = 0;
  std::vector<Eigen::Vector3f> points_in_cam;      // m
  std::vector<std::array<uint8_t, 3>> colors_rgb;  // one per point (kColored needs them)
  Rigid3d initial_base_from_cam;
};

enum class IcpMethod { kPointToPlane, kColored, kMultiway };
const char* IcpMethodName(IcpMethod method);  // "p2plane", "colored", "multiway"

struct IcpOptions {
  IcpMethod method = IcpMethod::kPointToPlane;
  double voxel_m = 0.008;  // voxel downsampling of every cloud first (0: none)
  double normal_radius_m = 0.03;
  int normal_max_neighbours = 30;
  // Coarse to fine: one ICP per distance, each from the previous result.
  std::vector<double> max_correspondence_m = {0.04, 0.02, 0.01};
  int max_iterations = 30;                  // per distance
  double relative_change = 1e-6;            // ICP stops when fitness and RMSE change less than this
  double colored_lambda_geometric = 0.968;  // Open3D's default weight of geometry vs colour
  // A registration whose fitness (share of source points with a correspondence within the final
  // distance) is below this keeps its initial pose (onto-rest) or adds no edge (multiway).
  double min_fitness = 0.05;
  // Multiway: a pair's registration becomes an edge only with at least this fitness. Every edge is
  // a loop closure (Open3D's uncertain edge): the views are not a sequence, and the line process
  // may then prune the edges that disagree with the rest.
  double min_edge_fitness = 0.3;
  int reference_camera = -1;  // multiway: the view held fixed (-1: the first)
  // Open3D's OpenMP threads (set for the calling thread's parallel regions). 1 by default: the
  // pipelines run their own work in parallel, and OpenMP's spinning threads slow down badly on
  // shared cores.
  int threads = 1;

  // Throws std::invalid_argument naming the bad value.
  void Check() const;
};

struct IcpViewResult {
  Rigid3d base_from_cam;
  double fitness = 0;  // onto-rest: the final pass's fitness (multiway: best edge's)
  double inlier_rmse_m = 0;
  size_t points = 0;        // after downsampling
  bool registered = false;  // false: kept the initial pose (too little overlap)
};

struct IcpSummary {
  bool success = false;
  std::string message;
  int edges = 0;  // multiway: pose-graph edges added
  double time_ms = 0;
};

// Multiway: one pair's registration (view a's cloud onto view b's) and what became of it. The
// record says why a pose graph fails: pairs that share too little, and pairs whose ICP slid away
// from a good start (on mostly planar overlap point-to-plane ICP is free to slide and turn).
struct IcpPair {
  int camera_a = 0, camera_b = 0;
  // Share of a's points with a correspondence in b within the final distance: at the initial
  // poses, and after the pair's ICP.
  double start_fitness = 0, fitness = 0;
  double inlier_rmse_m = 0;
  // How far the pair's ICP moved cam_b_from_cam_a from its initial value (translation, rotation).
  double moved_m = 0, moved_deg = 0;
  bool edge = false;  // fitness >= min_edge_fitness: added to the pose graph
  bool kept = false;  // an edge the line process kept
};

struct IcpResult {
  std::map<int, IcpViewResult> cameras;
  std::map<int, std::string> failures;
  std::vector<IcpPair> pairs;  // multiway: every pair of usable views, a < b in view order
  IcpSummary summary;
};

// Needs at least two views with points. Views without points fail individually.
IcpResult RegisterViewsIcp(const std::vector<IcpView>& views, const IcpOptions& options = {});

}  // namespace rgbdcal
