// The report's own scripts and styles (files beside this one: report.css, errors.js, charts.js,
// viewer.js, report.js), compiled into the library so an installed binary needs no data files.
#pragma once

#include <string_view>

namespace rgbdcal {

// The file's contents; std::logic_error for a name that is not compiled in.
std::string_view ReportAsset(std::string_view name);

}  // namespace rgbdcal
