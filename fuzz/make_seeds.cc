// Writes the seed corpora of the fuzz targets (small, valid and nearly valid inputs) into the
// folder given on the command line: <dir>/bag_reader_fuzz/*.bag.
#include <cstdio>
#include <filesystem>

#include "rgbdcal/io/bag_test_util.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  namespace fs = std::filesystem;
  using namespace rgbdcal;
  const fs::path bags = fs::path(argv[1]) / "bag_reader_fuzz";
  fs::create_directories(bags);
  const RgbdGeometry geometry = testing::D415Geometry(8, 6);
  const std::vector<RgbdFrame> frames = testing::RandomRgbdFrames(geometry, 2, 1);
  WriteRgbdBag(bags / "lz4.bag", geometry, frames);
  BagWriterOptions uncompressed;
  uncompressed.lz4 = false;
  WriteRgbdBag(bags / "none.bag", geometry, frames, uncompressed);
  testing::WriteHandBuiltBag(bags / "hand_built.bag", {});
  testing::BrokenBagSpec no_version;
  no_version.file_version = false;
  testing::WriteHandBuiltBag(bags / "no_version.bag", no_version);
  std::printf("seeds written to %s\n", bags.c_str());
  return 0;
}
