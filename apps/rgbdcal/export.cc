// rgbdcal export FILE.bag --out DIR: colour PNGs, 16-bit depth PNGs and intrinsics.json.
#include <cstdio>

#include "commands.h"
#include "rgbdcal/io/image_folder.h"
#include "rgbdcal/io/rgbd_source.h"
#include "rgbdcal/util/progress.h"

namespace rgbdcal::cli {

CommandAction SetupExport(CLI::App& app, const GlobalOptions& globals) {
  struct State {
    std::string input;
    std::string out;
  };
  auto state = std::make_shared<State>();
  app.add_option("FILE", state->input, "RealSense recording (.bag) or image folder")->required();
  app.add_option("-o,--out", state->out, "Output folder (created if needed)")->required();
  return [state, &globals] {
    const std::unique_ptr<RgbdSource> source = OpenRgbdSource(state->input);
    ImageFolderMetadata metadata;
    metadata.geometry = source->geometry();
    metadata.filters = source->applied_filters();
    const size_t count = source->NumFrames();
    ProgressOptions progress_options;
    progress_options.enabled = !globals.quiet;
    std::unique_ptr<ImageFolderWriter> writer;
    {
      Progress progress("export", count, progress_options);
      for (size_t k = 0; k < count; ++k) {
        const RgbdFrame frame = source->ReadFrame(k);
        if (!writer) {
          metadata.depth_units_m = frame.depth.depth_units_m;
          writer = std::make_unique<ImageFolderWriter>(state->out, metadata);
        }
        writer->Add(frame);
        progress.Advance();
      }
    }
    const size_t written = writer->Finish();
    if (!globals.quiet) {
      std::fprintf(stderr, "export: %zu frames of %s -> %s\n", written, state->input.c_str(),
                   state->out.c_str());
    }
    return 0;
  };
}

}  // namespace rgbdcal::cli
