#include "rgbdcal/io/ply.h"

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

// Bytes per vertex: 3 floats, 3 uchars, 1 int.
constexpr size_t kVertexBytes = 3 * 4 + 3 + 4;
constexpr const char* kProperties[] = {"float x",     "float y",    "float z", "uchar red",
                                       "uchar green", "uchar blue", "int view"};

}  // namespace

void WritePly(const std::filesystem::path& path, const ViewCloud& cloud) {
  if (cloud.colors_rgb.size() != cloud.size() || cloud.view.size() != cloud.size()) {
    throw std::logic_error("WritePly: points, colours and view indices differ in length");
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by rgbdcal\n";
  for (size_t v = 0; v < cloud.view_names.size(); ++v) {
    std::string name = cloud.view_names[v];
    for (char& c : name) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    header << "comment view " << v << " " << name << "\n";
  }
  header << "element vertex " << cloud.size() << "\n";
  for (const char* property : kProperties) header << "property " << property << "\n";
  header << "end_header\n";
  std::string data = header.str();
  const size_t offset = data.size();
  data.resize(offset + cloud.size() * kVertexBytes);
  char* out = data.data() + offset;
  // x86-64 and ARM64 are little-endian, as the format says; memcpy keeps it free of alignment UB.
  static_assert(sizeof(float) == 4 && sizeof(int32_t) == 4);
  for (size_t i = 0; i < cloud.size(); ++i) {
    std::memcpy(out, cloud.points_m[i].data(), 12);
    std::memcpy(out + 12, cloud.colors_rgb[i].data(), 3);
    std::memcpy(out + 15, &cloud.view[i], 4);
    out += kVertexBytes;
  }
  WriteFileAtomically(path, data);
}

ViewCloud ReadPly(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open");
  std::string line;
  if (!std::getline(in, line) || line != "ply") throw InputError(path, "not a PLY file");
  ViewCloud cloud;
  long long vertices = -1;
  size_t property = 0;
  bool format_ok = false;
  while (std::getline(in, line)) {
    if (line == "end_header") break;
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "format") {
      std::string format;
      words >> format;
      if (format != "binary_little_endian") {
        throw InputError(path, "format '" + format + "': only binary_little_endian is read");
      }
      format_ok = true;
    } else if (keyword == "comment") {
      std::string view;
      size_t index = 0;
      if (words >> view >> index && view == "view") {
        std::string name;
        std::getline(words >> std::ws, name);
        if (cloud.view_names.size() <= index) cloud.view_names.resize(index + 1);
        cloud.view_names[index] = name;
      }
    } else if (keyword == "element") {
      std::string element;
      words >> element;
      if (element != "vertex" || vertices >= 0 || !(words >> vertices) || vertices < 0) {
        throw InputError(path, "unexpected element line '" + line + "'");
      }
    } else if (keyword == "property") {
      std::string rest;  // what follows the keyword; a bare "property" leaves it empty
      std::getline(words >> std::ws, rest);
      if (property >= std::size(kProperties) || rest != kProperties[property]) {
        throw InputError(path, "unexpected property '" + rest + "' (x y z red green blue view)");
      }
      ++property;
    } else {
      throw InputError(path, "unexpected header line '" + line + "'");
    }
  }
  if (line != "end_header") throw InputError(path, "header has no end_header");
  if (!format_ok || vertices < 0 || property != std::size(kProperties)) {
    throw InputError(path, "header lacks the format, the vertex element or a property");
  }
  const std::streampos start = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff available = in.tellg() - start;
  const auto vertex_bytes = static_cast<std::streamoff>(kVertexBytes);
  if (available % vertex_bytes != 0 || available / vertex_bytes != vertices) {
    const double needed_bytes = static_cast<double>(vertices) * kVertexBytes;
    throw InputError(path, "has " + std::to_string(available) +
                               " bytes of vertex data, the header says " +
                               std::to_string(static_cast<long long>(needed_bytes)));
  }
  const std::streamoff needed = available;
  in.seekg(start);
  std::string data(static_cast<size_t>(needed), '\0');
  in.read(data.data(), needed);
  if (in.gcount() != needed) throw InputError(path, "truncated vertex data");
  const size_t n = static_cast<size_t>(vertices);
  cloud.points_m.resize(n);
  cloud.colors_rgb.resize(n);
  cloud.view.resize(n);
  const char* p = data.data();
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(cloud.points_m[i].data(), p, 12);
    std::memcpy(cloud.colors_rgb[i].data(), p + 12, 3);
    std::memcpy(&cloud.view[i], p + 15, 4);
    p += kVertexBytes;
  }
  return cloud;
}

}  // namespace rgbdcal
