// FuseDataset: the views of one set placed in the robot base frame by one pose method and merged
// into one coloured cloud (what the paper's Figs. 9-10 show), optionally voxel-downsampled.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "rgbdcal/io/ply.h"
#include "rgbdcal/pipeline/evaluate.h"

namespace rgbdcal {

struct FuseOptions {
  std::string method;          // tcp, cuboid | double-sided, truth
  int set = -1;                // take number; -1: the first set
  std::string filters = "on";  // on | off: the depth filter chain before aligning
  DepthFilterChainOptions filter_chain = DepthFilterChainOptions::Paper();
  int frame = -1;        // frame of each recording; -1 = the last
  double min_z_m = 0.4;  // the paper's pass-through on z
  double max_z_m = 1.5;
  double voxel_m = 0;  // > 0: one point per occupied voxel of this edge length
  int threads = 0;
  ProgressOptions progress;

  void Check() const;  // throws InputError
};

struct FuseResult {
  std::string dataset;
  std::string method;
  int set = 0;
  ViewCloud cloud;                      // base frame, metres
  std::vector<size_t> points_per_view;  // before downsampling; index as cloud.view_names
  std::vector<std::pair<std::string, std::string>> skipped;  // (view, reason)
  std::vector<std::string> warnings;  // as evaluate's: e.g. a hand-eye's intrinsics left unused
  // The method's pose error expected at the boards' corners, RMS over the fused views, mm (from
  // the error budget, calib/pose_uncertainty.h); 0 when the method cannot say (truth, the ICP
  // baselines).
  double expected_board_rms_mm = 0;
};

// Throws InputError for a missing dataset, an unknown or inapplicable method, a set that does not
// exist, or when no view of the set gets a pose. A view without a pose is skipped and listed.
FuseResult FuseDataset(const std::filesystem::path& dataset_dir, const FuseOptions& options);
// The same for several methods, reading the views once; options.method is ignored.
std::vector<FuseResult> FuseDataset(const std::filesystem::path& dataset_dir,
                                    const FuseOptions& options,
                                    const std::vector<std::string>& methods);

// One point per occupied voxel (edge voxel_m, grid anchored at the origin): the mean position
// and mean colour of the voxel's points, and the view that contributed most of them (ties: the
// lower index). Output in the order voxels are first hit. voxel_m must be > 0.
ViewCloud VoxelDownsample(const ViewCloud& cloud, double voxel_m);

}  // namespace rgbdcal
