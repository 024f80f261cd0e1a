// A structural check of a ROS bag v2.0 container (realsense.md A.1), independent of ROS.
//
// The ROS bag library trusts the offsets and sizes a file declares; a cut-off or corrupted
// recording would make it read past buffers or allocate gigabytes. Every .bag is therefore scanned
// here first: the magic, every record's lengths against the file size, the bag header's index
// position and counts, each chunk's declared compression and uncompressed size, each index
// entry's offset against its chunk, and every record inside every chunk (each chunk is
// decompressed once: the library parses the records' headers without checking their lengths
// against the chunk, so a corrupt one made it read past its buffer).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace rgbdcal {

struct BagChunk {
  uint64_t data_offset = 0;  // where the (compressed) payload starts in the file
  uint32_t data_bytes = 0;   // stored payload size
  uint32_t uncompressed_bytes = 0;
  std::string compression;  // "none", "lz4", "bz2"
};

struct BagContainerInfo {
  uint64_t file_size = 0;
  uint64_t index_pos = 0;  // offset of the connection and chunk-info records
  uint32_t connection_count = 0;
  uint32_t chunk_count = 0;
  // Chunks per compression ("none", "lz4", "bz2").
  std::map<std::string, uint32_t> chunks_by_compression;
  uint64_t message_count = 0;        // index entries over all chunks
  uint64_t largest_chunk_bytes = 0;  // uncompressed
  std::vector<BagChunk> chunks;      // in the order of the chunk-info records
};

// Limits on what one chunk may declare. RealSense chunks hold about one image (768 KiB threshold),
// so 512 MiB is far beyond any real file while keeping a corrupt size from exhausting memory.
inline constexpr uint64_t kMaxChunkBytes = 512ull << 20;

// Throws InputError naming `path`, the byte offset and the problem: not a ROS bag v2.0 (a ROS 2
// recording's MCAP or SQLite file misnamed .bag is named as such), truncated, missing index (a
// recording that was not closed), inconsistent counts or offsets, unknown compression.
BagContainerInfo ScanBagContainer(const std::filesystem::path& path);

}  // namespace rgbdcal
