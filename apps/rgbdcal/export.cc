// rgbdcal export FILE.bag --out DIR [--align] [--filter none|spatial|temporal|both] [--preset P]:
// colour PNGs, 16-bit depth PNGs and intrinsics.json, with the depth optionally filtered (as the
// SDK does, on raw depth in the depth camera) and then aligned to the colour camera.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "rgbdcal/depth/align.h"
#include "rgbdcal/depth/filter_chain.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal::cli {
namespace {

// --filter picks the stages, --preset their settings (default: the SDK's defaults for each stage).
DepthFilterChainOptions FilterOptions(const std::string& filter, const std::string& preset) {
  DepthFilterChainOptions settings;  // SDK defaults for every stage
  if (!preset.empty()) {
    const std::optional<DepthFilterChainOptions> named = DepthFilterChainOptions::Preset(preset);
    if (!named) throw InputError("unknown --preset '" + preset + "' (none, paper, viewer)");
    settings = *named;
    if (filter.empty()) return settings;  // the preset's own stages
  }
  DepthFilterChainOptions options = settings;
  options.decimation = options.threshold = options.hole_filling = false;
  if (filter.empty() || filter == "none") {
    options.spatial = options.temporal = false;
  } else if (filter == "spatial" || filter == "temporal" || filter == "both") {
    options.spatial = filter != "temporal";
    options.temporal = filter != "spatial";
  } else {
    throw InputError("--filter must be none, spatial, temporal or both, not '" + filter + "'");
  }
  return options;
}

}  // namespace

CommandAction SetupExport(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string input;
    std::string out;
    bool align = false;
    std::string filter;
    std::string preset;
    std::string align_z = "color";
  };
  auto state = std::make_shared<State>();
  app.add_option("FILE", state->input,
                 "Recording (.bag; ROS 2: the rosbag2 folder, .mcap or .db3; Azure Kinect: .mkv) "
                 "or image folder")
      ->required();
  app.add_option("-o,--out", state->out, "Output folder (created if needed)")->required();
  app.add_flag("--align", state->align,
               "Align depth to the colour camera (RealSense rs2::align semantics)");
  app.add_option(
      "--align-z", state->align_z,
      "Aligned depth values: color (the colour camera's Z, exact to deproject with the "
      "colour intrinsics; default) or depth (the depth camera's Z, as rs2::align writes)");
  app.add_option("--filter", state->filter,
                 "Depth filters before alignment: none (default), spatial, temporal or both");
  app.add_option("--preset", state->preset,
                 "Filter settings: paper (temporal 0.1/20/3, spatial 0.4/4/3/1) or viewer; without "
                 "--filter, the preset's own stages");
  return [state, &globals] {
    const DepthFilterChainOptions filter_options = FilterOptions(state->filter, state->preset);
    std::error_code ec;
    if (std::filesystem::equivalent(state->input, state->out, ec)) {
      // Frames are read as they are written: the folder would be rewritten while read.
      throw InputError(state->out, "--out is the recording being exported; name another folder");
    }
    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(state->input);
    const RgbdGeometry& geometry = source->geometry();
    const bool filtering = filter_options.spatial || filter_options.temporal ||
                           filter_options.decimation || filter_options.threshold ||
                           filter_options.hole_filling;
    if (filtering && geometry.depth_aligned_to_color) {
      throw InputError(source->path(),
                       "depth is already aligned to colour; filters run on raw depth");
    }
    if (filtering && filter_options.decimation) {
      throw InputError("decimation changes the depth size; export supports spatial and temporal");
    }
    if (filtering && filter_options.UsesDisparity() && !(geometry.stereo_baseline_m > 0)) {
      throw InputError(source->path(),
                       "the recording has no stereo baseline; disparity-domain filters need it");
    }
    if (state->align && geometry.depth_aligned_to_color) {
      throw InputError(source->path(), "depth is already aligned to colour");
    }
    ImageFolderMetadata metadata;
    metadata.geometry = state->align ? AlignedToColorGeometry(geometry) : geometry;
    metadata.filters = source->applied_filters();
    if (filtering) metadata.filters.push_back(filter_options.ToString());

    if (state->align_z != "color" && state->align_z != "depth") {
      throw InputError("--align-z must be color or depth, not '" + state->align_z + "'");
    }
    AlignOptions align_options;
    align_options.value =
        state->align_z == "color" ? AlignedDepthValue::kTargetZ : AlignedDepthValue::kSourceZ;
    DepthFilterChain chain(filter_options);
    DepthAligner aligner(align_options);
    const size_t count = source->NumFrames();
    ProgressOptions progress_options;
    progress_options.enabled = !globals.quiet;
    std::unique_ptr<ImageFolderWriter> writer;
    {
      Progress progress("export", count, progress_options);
      for (size_t k = 0; k < count; ++k) {
        RgbdFrame frame = source->ReadFrame(k);
        if (filtering) {
          chain.Process(frame.depth, geometry.depth_intrinsics, geometry.stereo_baseline_m,
                        &frame.depth);
        }
        if (state->align) {
          DepthImage aligned;
          aligner.AlignDepthToColor(frame.depth, geometry, &aligned);
          frame.depth = aligned;
        }
        if (!writer) {
          metadata.depth_units_m = frame.depth.depth_units_m;
          writer = std::make_unique<ImageFolderWriter>(state->out, metadata);
        }
        writer->Add(frame);
        progress.Advance();
      }
    }
    if (!writer) throw InputError(source->path(), "recording has no frames");
    const size_t written = writer->Finish();
    for (const std::string& warning : source->warnings()) {
      std::fprintf(stderr, "warning: %s\n", warning.c_str());
    }
    if (!globals.quiet) {
      std::fprintf(stderr, "export: %zu frames of %s -> %s%s%s\n", written, state->input.c_str(),
                   state->out.c_str(), state->align ? ", aligned to colour" : "",
                   filtering ? (", filtered: " + filter_options.ToString()).c_str() : "");
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
