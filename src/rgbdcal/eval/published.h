// The published results of Esper et al. 2022 (Tables 1-3, mm), for comparison in printed tables
// and reports. The paper's MSE column matches neither mm^2 nor m^2 of its RMSE column; it is kept
// as printed (`mse_as_printed`). Its values are means of per-set values against its own reference
// (camera 0's points replicated through the rig: our reference "paper").
#pragma once

#include <vector>

namespace rgbdcal {

struct PublishedResult {
  int table = 0;                  // 1, 2 or 3
  const char* caption = "";       // e.g. "Table 2 (20 sets, unfiltered)"
  const char* rig = "";           // the dataset's rig: "cuboid" or "double-sided"
  const char* method = "";        // our method name: tcp, cuboid, double-sided
  const char* paper_method = "";  // the paper's name for it
  const char* filters = "";       // "off" / "on": the depth filter chain
  int sets = 0;                   // sets the value is averaged over
  double mae_mm = 0;
  double mse_as_printed = 0;
  double rmse_mm = 0;
  int points = 0;  // labelled pairs ("points") the paper reports for the table
};

// Every published row, Table 1 first.
const std::vector<PublishedResult>& PaperPublishedResults();

}  // namespace rgbdcal
