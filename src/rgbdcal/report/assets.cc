#include "rgbdcal/report/assets.h"

#include <cstddef>
#include <stdexcept>
#include <string>

namespace rgbdcal {
namespace report_assets {
// Defined in the sources embed_asset.cmake generates.
extern const char report_css[];
extern const std::size_t report_css_size;
extern const char errors_js[];
extern const std::size_t errors_js_size;
extern const char charts_js[];
extern const std::size_t charts_js_size;
extern const char viewer_js[];
extern const std::size_t viewer_js_size;
extern const char report_js[];
extern const std::size_t report_js_size;
}  // namespace report_assets

std::string_view ReportAsset(std::string_view name) {
  using namespace report_assets;
  if (name == "report.css") return {report_css, report_css_size};
  if (name == "errors.js") return {errors_js, errors_js_size};
  if (name == "charts.js") return {charts_js, charts_js_size};
  if (name == "viewer.js") return {viewer_js, viewer_js_size};
  if (name == "report.js") return {report_js, report_js_size};
  throw std::logic_error("no report asset '" + std::string(name) + "'");
}

}  // namespace rgbdcal
