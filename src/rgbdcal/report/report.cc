#include "rgbdcal/report/report.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "rgbdcal/eval/published.h"
#include "rgbdcal/geometry/rigid3.h"
#include "rgbdcal/io/ply.h"
#include "rgbdcal/report/assets.h"
#include "rgbdcal/report/exports.h"
#include "rgbdcal/util/atomic_file.h"
#include "rgbdcal/util/error.h"
#include "rgbdcal/util/statistics.h"

namespace rgbdcal {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- text helpers

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Num(double value, int digits) {
  if (!std::isfinite(value)) return "&mdash;";
  char text[48];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

// The paper's MSE column as printed (plain for >= 1e-3, else with an exponent, as it reads).
std::string AsPrinted(double value) {
  char text[48];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

std::string Str(const json& j, const char* key, const std::string& fallback = "") {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}

double Dbl(const json& j, const char* key, double fallback = NAN) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

long long Int(const json& j, const char* key, long long fallback = -1) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<long long>() : fallback;
}

const json& Arr(const json& j, const char* key) {
  static const json kEmpty = json::array();
  const auto it = j.find(key);
  return it != j.end() && it->is_array() ? *it : kEmpty;
}

const json& Obj(const json& j, const char* key) {
  static const json kEmpty = json::object();
  const auto it = j.find(key);
  return it != j.end() && it->is_object() ? *it : kEmpty;
}

// Whether an accuracy entry takes part in the ranking (results.json from before `ranked` have
// every entry ranked).
bool Ranked(const json& entry) {
  const auto it = entry.find("ranked");
  return it == entry.end() || !it->is_boolean() || it->get<bool>();
}

// The accuracy entries that are not ranked, grouped by why (evaluate's why_not_ranked), in their
// order.
std::vector<std::pair<std::string, std::vector<const json*>>> UnrankedGroups(
    const std::vector<const json*>& entries) {
  std::vector<std::pair<std::string, std::vector<const json*>>> groups;
  for (const json* entry : entries) {
    if (Ranked(*entry)) continue;
    const std::string why =
        Str(*entry, "why_not_ranked", "its expected error leaves out an error the data show");
    auto group =
        std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == why; });
    if (group == groups.end()) group = groups.insert(groups.end(), {why, {}});
    group->second.push_back(entry);
  }
  return groups;
}

std::vector<const json*> Pointers(const json& array) {
  std::vector<const json*> out;
  for (const json& entry : array) out.push_back(&entry);
  return out;
}

// "a, b and c".
std::string MethodList(const std::vector<const json*>& entries) {
  std::string list;
  for (size_t i = 0; i < entries.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == entries.size() ? " and " : ", ") + Str(*entries[i], "method");
  }
  return list;
}

// Makes a JSON text safe inside <script>: "</" cannot end the element ("<\/" is the same JSON).
std::string ScriptSafe(std::string text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

// JavaScript source inside <script>: a literal "</script" would end the element early.
std::string ScriptSafeJs(const std::string& js) {
  static const std::regex kEnd("</(script)", std::regex::icase);
  return std::regex_replace(js, kEnd, "<\\/$1");
}

// ---------------------------------------------------------------- results helpers

// Every method of the results in a stable order: as evaluate resolved them for each dataset (tcp,
// the rig chain, the others), then any others as they appear, "truth" (the floor) last.
std::vector<std::string> MethodOrder(const json& results) {
  std::vector<std::string> methods;
  const auto add = [&](const std::string& method) {
    if (!method.empty() && std::find(methods.begin(), methods.end(), method) == methods.end()) {
      methods.push_back(method);
    }
  };
  for (const json& dataset : Arr(results, "datasets")) {
    const auto config = dataset.find("config");
    if (config == dataset.end() || !config->is_object()) continue;
    for (const json& method : Arr(*config, "methods")) {
      if (method.is_string()) add(method.get<std::string>());
    }
  }
  for (const json& row : Arr(results, "summary")) add(Str(row, "method"));
  std::stable_partition(methods.begin(), methods.end(),
                        [](const std::string& m) { return m != "truth"; });
  return methods;
}

std::vector<std::string> Distinct(const json& rows, const char* key, const std::string& dataset) {
  std::vector<std::string> values;
  for (const json& row : rows) {
    if (!dataset.empty() && Str(row, "dataset") != dataset) continue;
    const std::string value = Str(row, key);
    if (std::find(values.begin(), values.end(), value) == values.end()) values.push_back(value);
  }
  return values;
}

const json* FindSummary(const json& results, const std::string& dataset, const std::string& method,
                        const std::string& reference, const std::string& filters,
                        const std::string& aggregation) {
  for (const json& row : Arr(results, "summary")) {
    if (Str(row, "dataset") == dataset && Str(row, "method") == method &&
        Str(row, "reference") == reference && Str(row, "filters") == filters &&
        Str(row, "aggregation") == aggregation) {
      return &row;
    }
  }
  return nullptr;
}

const json* FindSetStats(const json& dataset, long long set, const std::string& method,
                         const std::string& reference, const std::string& filters) {
  for (const json& row : Arr(dataset, "statistics")) {
    if (Int(row, "set") == set && Str(row, "method") == method &&
        Str(row, "reference") == reference && Str(row, "filters") == filters) {
      return &row;
    }
  }
  return nullptr;
}

bool HasReference(const json& results, const std::string& dataset, const std::string& reference) {
  const auto refs = Distinct(Arr(results, "summary"), "reference", dataset);
  return std::find(refs.begin(), refs.end(), reference) != refs.end();
}

std::vector<std::string> DatasetMethods(const json& results, const std::string& dataset) {
  std::vector<std::string> methods;
  const auto present = Distinct(Arr(results, "summary"), "method", dataset);
  for (const std::string& m : MethodOrder(results)) {
    if (std::find(present.begin(), present.end(), m) != present.end()) methods.push_back(m);
  }
  return methods;
}

// (pooled RMSE, method), best first. A method that placed nothing has no RMSE (null), and no rank.
std::vector<std::pair<double, std::string>> RankedByPooledRmse(const json& results,
                                                               const std::string& dataset,
                                                               const std::string& reference,
                                                               const std::string& filters) {
  std::vector<std::pair<double, std::string>> ranked;
  for (const std::string& method : DatasetMethods(results, dataset)) {
    const json* row = FindSummary(results, dataset, method, reference, filters, "pooled");
    if (row && std::isfinite(Dbl(*row, "rmse_mm")))
      ranked.push_back({Dbl(*row, "rmse_mm"), method});
  }
  std::sort(ranked.begin(), ranked.end());
  return ranked;
}
// ---------------------------------------------------------------- sections

void StatCells(std::ostream& out, const json* row, bool mse_mm2 = true) {
  if (!row) {
    out << "<td class=na>&mdash;</td><td class=na>&mdash;</td><td class=na>&mdash;</td>"
           "<td class=na>&mdash;</td>";
    return;
  }
  out << "<td>" << Num(Dbl(*row, "mae_mm"), 3) << "</td><td>"
      << (mse_mm2 ? Num(Dbl(*row, "mse_mm2"), 3) : "") << "</td><td><b>"
      << Num(Dbl(*row, "rmse_mm"), 3) << "</b></td><td>" << Int(*row, "pairs", 0) << "</td>";
}

void SummaryCards(std::ostream& out, const json& results) {
  out << "<section id=overview><h2>Overview</h2><div class=cards>";
  for (const json& dataset : Arr(results, "datasets")) {
    const std::string name = Str(dataset, "dataset");
    const auto& sets = Arr(dataset, "sets");
    size_t skipped = 0;
    for (const json& s : Arr(results, "skipped")) skipped += Str(s, "dataset") == name;
    out << "<div class=card><h3>" << Escape(name) << "</h3><p>" << sets.size()
        << " sets evaluated, " << Arr(dataset, "views").size() << " views, rig method <code>"
        << Escape(Str(dataset, "rig_method")) << "</code>"
        << (skipped ? ", <span class=warn>" + std::to_string(skipped) + " inputs skipped</span>"
                    : std::string())
        << ".</p>";
    const auto filters = Distinct(Arr(results, "summary"), "filters", name);
    const std::string variant =
        std::find(filters.begin(), filters.end(), "on") != filters.end() ? "on" : "off";
    for (const char* reference : {"truth", "paper"}) {
      if (!HasReference(results, name, reference)) continue;
      const auto ranked = RankedByPooledRmse(results, name, reference, variant);
      out << "<p>Pooled RMSE against the <b>" << reference << "</b> reference, filters " << variant
          << ": ";
      for (size_t i = 0; i < ranked.size(); ++i) {
        out << (i ? " &middot; " : "") << "<span class=m>" << Escape(ranked[i].second) << "</span> "
            << Num(ranked[i].first, 2) << " mm";
      }
      out << "</p>";
    }
    out << "</div>";
  }
  out << "</div></section>\n";
}

void PaperTables(std::ostream& out, const json& results) {
  out << "<section id=paper-tables><h2>Comparison with the paper (Tables 1&ndash;3)</h2>"
         "<p class=note>Ours against the paper's reference (camera 0's points replicated "
         "through the rig, eq. 12&ndash;13), in mm. <b>Mean of sets</b> is the paper's "
         "aggregation (each statistic per set, then averaged); <b>pooled</b> takes every "
         "labelled pair of every set together. The paper's MSE column matches neither mm&sup2; "
         "nor m&sup2; of its RMSE column and is shown as printed; ours is mm&sup2;. Table 1 is "
         "one set: ours is the first evaluated set. The paper had 20 sets; the number of sets "
         "behind ours is given per dataset.</p>";
  for (const json& dataset : Arr(results, "datasets")) {
    const std::string name = Str(dataset, "dataset");
    const std::string rig = Str(dataset, "rig_method");
    const auto& sets = Arr(dataset, "sets");
    if (!HasReference(results, name, "paper")) continue;
    const bool truth = HasReference(results, name, "truth");
    for (int table = 1; table <= 3; ++table) {
      const std::string filters = table == 3 ? "on" : "off";
      const std::string caption = table == 1   ? "Table 1 (one set)"
                                  : table == 2 ? "Table 2 (unfiltered)"
                                               : "Table 3 (filtered)";
      out << "<h3>" << Escape(name) << ": " << caption << "</h3>";
      out << "<table class=paper data-dataset=\"" << Escape(name) << "\" data-table=" << table
          << "><thead><tr><th rowspan=2>method</th><th colspan=4 class=paper-col>paper "
             "(published)</th>";
      if (table == 1) {
        out << "<th colspan=4>ours, set " << (sets.empty() ? 0 : sets.front().get<int>())
            << "</th>";
      } else {
        out << "<th colspan=4>ours, mean of " << sets.size() << " sets</th><th colspan=4>ours, "
            << "pooled over " << sets.size() << " sets</th>";
      }
      if (truth) {
        out << "<th rowspan=2>RMSE vs truth<br>(" << (table == 1 ? "same set" : "pooled")
            << ")</th>";
      }
      out << "</tr><tr>";
      const int groups = table == 1 ? 2 : 3;
      for (int g = 0; g < groups; ++g) {
        out << "<th>MAE</th><th>MSE" << (g == 0 ? "*" : " mm&sup2;") << "</th><th>RMSE</th><th>"
            << (g == 0 ? "points" : "pairs") << "</th>";
      }
      out << "</tr></thead><tbody>";
      for (const std::string& method : DatasetMethods(results, name)) {
        const PublishedResult* published = nullptr;
        for (const PublishedResult& row : PaperPublishedResults()) {
          if (row.table == table && row.method == method && row.rig == rig) published = &row;
        }
        out << "<tr><td class=m>" << Escape(method) << "</td>";
        if (published) {
          out << "<td class=paper-col>" << Num(published->mae_mm, 4) << "</td><td class=paper-col>"
              << AsPrinted(published->mse_as_printed) << "</td><td class=paper-col><b>"
              << Num(published->rmse_mm, 4) << "</b></td><td class=paper-col>" << published->points
              << "</td>";
        } else {
          out << "<td class=\"paper-col na\" colspan=4>not published</td>";
        }
        if (table == 1) {
          StatCells(out, sets.empty() ? nullptr
                                      : FindSetStats(dataset, sets.front().get<int>(), method,
                                                     "paper", filters));
        } else {
          StatCells(out, FindSummary(results, name, method, "paper", filters, "mean_of_sets"));
          StatCells(out, FindSummary(results, name, method, "paper", filters, "pooled"));
        }
        if (truth) {
          const json* row = table == 1
                                ? (sets.empty() ? nullptr
                                                : FindSetStats(dataset, sets.front().get<int>(),
                                                               method, "truth", filters))
                                : FindSummary(results, name, method, "truth", filters, "pooled");
          out << "<td>" << (row ? Num(Dbl(*row, "rmse_mm"), 3) : "&mdash;") << "</td>";
        }
        out << "</tr>";
      }
      out << "</tbody></table>";
    }
  }
  out << "<p class=note>* as printed in the paper.</p></section>\n";
}

void AllResultsTables(std::ostream& out, const json& results) {
  out << "<section id=all-results><h2>All results</h2><details><summary>Every method, "
         "reference, filter setting and aggregation (mm)</summary>";
  for (const json& dataset : Arr(results, "datasets")) {
    const std::string name = Str(dataset, "dataset");
    out << "<h3>" << Escape(name)
        << "</h3><table class=all><thead><tr><th>reference</th>"
           "<th>filters</th><th>method</th><th>aggregation</th><th>MAE</th><th>MSE mm&sup2;</th>"
           "<th>RMSE</th><th>median</th><th>P95</th><th>max</th><th>pairs</th></tr></thead>"
           "<tbody>";
    for (const std::string& reference : Distinct(Arr(results, "summary"), "reference", name)) {
      for (const std::string& filters : Distinct(Arr(results, "summary"), "filters", name)) {
        for (const std::string& method : DatasetMethods(results, name)) {
          for (const char* aggregation : {"pooled", "mean_of_sets"}) {
            const json* row = FindSummary(results, name, method, reference, filters, aggregation);
            if (!row) continue;
            out << "<tr><td>" << Escape(reference) << "</td><td>" << Escape(filters)
                << "</td><td class=m>" << Escape(method) << "</td><td>"
                << (std::string(aggregation) == "pooled" ? "pooled" : "mean of sets") << "</td><td>"
                << Num(Dbl(*row, "mae_mm"), 3) << "</td><td>" << Num(Dbl(*row, "mse_mm2"), 3)
                << "</td><td><b>" << Num(Dbl(*row, "rmse_mm"), 3) << "</b></td><td>"
                << Num(Dbl(*row, "median_mm"), 3) << "</td><td>" << Num(Dbl(*row, "p95_mm"), 3)
                << "</td><td>" << Num(Dbl(*row, "max_mm"), 3) << "</td><td>"
                << Int(*row, "pairs", 0) << "</td></tr>";
          }
        }
      }
    }
    out << "</tbody></table>";
  }
  out << "</details></section>\n";
}

void PoseErrorTables(std::ostream& out, const json& results) {
  const json& errors = Arr(results, "pose_errors");
  if (errors.empty()) return;
  out << "<section id=pose-errors><h2>Pose errors against the truth</h2><p class=note>Each "
         "method's camera poses against the simulator's exact ones: rotation angle of "
         "truth<sup>-1</sup>&middot;estimate (deg) and distance of the camera centres "
         "(mm), over every view of every set.</p>";
  for (const std::string& dataset : Distinct(errors, "dataset", "")) {
    // Poses do not depend on the depth filters; take one setting.
    const std::string filters = Str(errors.front(), "filters");
    std::map<std::string, std::map<long long, std::vector<std::pair<double, double>>>> by_method;
    std::set<long long> cameras;
    for (const json& e : errors) {
      if (Str(e, "dataset") != dataset || Str(e, "filters") != filters) continue;
      by_method[Str(e, "method")][Int(e, "camera")].push_back(
          {Dbl(e, "rotation_deg"), Dbl(e, "translation_mm")});
      cameras.insert(Int(e, "camera"));
    }
    out << "<h3>" << Escape(dataset)
        << "</h3><table class=pose><thead><tr><th>method</th>"
           "<th>views</th><th>rotation mean deg</th><th>rotation max deg</th><th>translation "
           "mean mm</th><th>translation max mm</th>";
    for (long long c : cameras) out << "<th>cam " << c << " mm</th>";
    out << "</tr></thead><tbody>";
    for (const std::string& method : MethodOrder(results)) {
      const auto found = by_method.find(method);
      if (found == by_method.end()) continue;
      double r_sum = 0, r_max = 0, t_sum = 0, t_max = 0;
      size_t n = 0;
      for (const auto& [camera, values] : found->second) {
        for (const auto& [r, t] : values) {
          r_sum += r;
          t_sum += t;
          r_max = std::max(r_max, r);
          t_max = std::max(t_max, t);
          ++n;
        }
      }
      out << "<tr><td class=m>" << Escape(method) << "</td><td>" << n << "</td><td>"
          << Num(r_sum / static_cast<double>(n), 4) << "</td><td>" << Num(r_max, 4) << "</td><td>"
          << Num(t_sum / static_cast<double>(n), 3) << "</td><td>" << Num(t_max, 3) << "</td>";
      for (long long c : cameras) {
        const auto values = found->second.find(c);
        if (values == found->second.end()) {
          out << "<td class=na>&mdash;</td>";
          continue;
        }
        double sum = 0;
        for (const auto& v : values->second) sum += v.second;
        out << "<td>" << Num(sum / static_cast<double>(values->second.size()), 3) << "</td>";
      }
      out << "</tr>";
    }
    out << "</tbody></table>";
  }
  out << "</section>\n";
}

// Which method to trust without the truth (results.json's datasets[].accuracy), per dataset.
void ExpectedAccuracyTables(std::ostream& out, const json& results) {
  bool any = false;
  for (const json& dataset : Arr(results, "datasets")) {
    const json& accuracy = Arr(dataset, "accuracy");
    if (accuracy.empty()) continue;
    if (!any) {
      out << "<section id=trust><h2>Which method to trust</h2><p class=note>Each method's pose "
             "error expected at the corners of the board each view sees (RMS over the views), "
             "from the error budget rgbdcal.yaml states (the arm's accuracy, the hand-eye's, the "
             "rig's build) and each board pose's own uncertainty, propagated through the method: "
             "no truth needed. Beside it, on simulated data, the actual error there.</p>";
      any = true;
    }
    const bool actual = accuracy.front().contains("actual_board_rms_mm");
    out << "<h3>" << Escape(Str(dataset, "dataset")) << "</h3><table class=pose><thead><tr>"
        << "<th>method</th><th>views</th><th>expected mm</th>"
        << (actual ? "<th>actual mm</th>" : "") << "</tr></thead><tbody>";
    for (const json& entry : accuracy) {
      out << "<tr><td class=m>" << Escape(Str(entry, "method"))
          << (Ranked(entry) ? "" : " (not ranked)") << "</td><td>" << Int(entry, "views")
          << "</td><td>" << Num(Dbl(entry, "predicted_board_rms_mm", 0), 3) << "</td>";
      if (actual) out << "<td>" << Num(Dbl(entry, "actual_board_rms_mm", 0), 3) << "</td>";
      out << "</tr>";
    }
    out << "</tbody></table>";
    for (const auto& [why, entries] : UnrankedGroups(Pointers(accuracy))) {
      out << "<p class=note>Not ranked: " << Escape(MethodList(entries)) << ", as " << Escape(why)
          << ".</p>";
    }
  }
  if (any) out << "</section>\n";
}

// The rig as the bundle measured it (results.json's datasets[].rig_as_built), per dataset.
void RigAsBuiltTables(std::ostream& out, const json& results) {
  bool any = false;
  for (const json& dataset : Arr(results, "datasets")) {
    const json& rig = dataset.contains("rig_as_built") ? dataset["rig_as_built"] : json();
    if (!rig.is_object()) continue;
    if (!any) {
      out << "<section id=rig-as-built><h2>The rig as built</h2><p class=note>Each board's pose "
             "in the rig as the bundle refined it per set, averaged over the sets: how far it "
             "moved from the rig file, its spread over the sets (RMS) and, on simulated data, "
             "how far the estimate and the rig file are from the faces as built. The poses are "
             "a rig file in <code>rigs/</code>, for the rig chain without a robot.</p>";
      any = true;
    }
    const std::string name = Str(dataset, "dataset");
    const bool truth =
        !Arr(rig, "boards").empty() && Arr(rig, "boards").front().contains("error_mm");
    out << "<h3>" << Escape(name) << " (" << Escape(Str(rig, "method")) << ", "
        << rig.value("sets", 0) << " sets; <code>" << Escape(Str(rig, "file"))
        << "</code>)</h3><table class=pose><thead><tr><th>board</th><th>moved mm</th>"
           "<th>moved deg</th><th>spread mm</th><th>spread deg</th>";
    if (truth) {
      out << "<th>off the truth mm</th><th>off the truth deg</th><th>rig file off mm</th>"
             "<th>rig file off deg</th>";
    }
    out << "</tr></thead><tbody>";
    for (const json& board : Arr(rig, "boards")) {
      out << "<tr><td class=m>" << Escape(Str(board, "board")) << "</td><td>"
          << Num(Dbl(board, "moved_mm", 0), 3) << "</td><td>" << Num(Dbl(board, "moved_deg", 0), 4)
          << "</td><td>" << Num(Dbl(board, "spread_mm", 0), 3) << "</td><td>"
          << Num(Dbl(board, "spread_deg", 0), 4) << "</td>";
      if (truth) {
        out << "<td>" << Num(Dbl(board, "error_mm", 0), 3) << "</td><td>"
            << Num(Dbl(board, "error_deg", 0), 4) << "</td><td>"
            << Num(Dbl(board, "nominal_error_mm", 0), 3) << "</td><td>"
            << Num(Dbl(board, "nominal_error_deg", 0), 4) << "</td>";
      }
      out << "</tr>";
    }
    out << "</tbody></table>";
  }
  if (any) out << "</section>\n";
}

// One row per method of results.json's datasets[].model_fits: its tested fits, how many were
// refuted, the range of chi2 / dof, the least chance, the corners' RMS (the bundle's and the
// views' own, medians) and the priors its refuted fits pulled.
struct FitRow {
  std::string method;
  int tested = 0, refuted = 0;
  double ratio_min = NAN, ratio_max = NAN, p_min = NAN;
  std::vector<double> bundle_px, own_px;
  std::set<std::string> pulled;
};
std::vector<FitRow> FitRows(const json& dataset) {
  std::vector<FitRow> rows;
  for (const json& fit : Arr(dataset, "model_fits")) {
    const auto tested = fit.find("tested");
    if (tested == fit.end() || !tested->is_boolean() || !tested->get<bool>()) continue;
    const std::string method = Str(fit, "method");
    auto row =
        std::find_if(rows.begin(), rows.end(), [&](const FitRow& r) { return r.method == method; });
    if (row == rows.end()) {
      row = rows.insert(rows.end(), FitRow());
      row->method = method;
    }
    ++row->tested;
    const auto refuted = fit.find("refuted");
    if (refuted != fit.end() && refuted->is_boolean() && refuted->get<bool>()) ++row->refuted;
    const double ratio = Dbl(fit, "chi2") / static_cast<double>(Int(fit, "dof", 0));
    if (std::isfinite(ratio)) {
      row->ratio_min = std::isnan(row->ratio_min) ? ratio : std::min(row->ratio_min, ratio);
      row->ratio_max = std::isnan(row->ratio_max) ? ratio : std::max(row->ratio_max, ratio);
    }
    const double p = Dbl(fit, "p_value");
    if (std::isfinite(p)) row->p_min = std::isnan(row->p_min) ? p : std::min(row->p_min, p);
    for (const auto& [key, values] :
         {std::pair{"reprojection_rms_px", &row->bundle_px}, {"views_rms_px", &row->own_px}}) {
      const double px = Dbl(fit, key);
      if (std::isfinite(px)) values->push_back(px);
    }
    for (const json& kind : Arr(fit, "pulled")) {
      if (kind.is_string()) row->pulled.insert(kind.get<std::string>());
    }
  }
  return rows;
}

// The cells of a FitRow: fits, refuted, chi2 / dof, least chance, corners px, pulled.
std::vector<std::string> FitCells(const FitRow& row) {
  char p[32];
  std::snprintf(p, sizeof(p), "%.2g", row.p_min);
  std::string pulled;
  for (const std::string& kind : row.pulled) pulled += (pulled.empty() ? "" : ", ") + kind;
  return {
      std::to_string(row.tested),
      std::to_string(row.refuted),
      Num(row.ratio_min, 2) + (row.ratio_max > row.ratio_min ? "-" + Num(row.ratio_max, 2) : ""),
      std::isfinite(row.p_min) ? p : "-",
      Num(Median(row.bundle_px), 3) + " / " + Num(Median(row.own_px), 3),
      pulled.empty() ? "-" : pulled};
}

// Whether each bundle's model fits the data (results.json's datasets[].model_fits), per dataset.
void ModelFitTables(std::ostream& out, const json& results) {
  bool any = false;
  for (const json& dataset : Arr(results, "datasets")) {
    const std::vector<FitRow> rows = FitRows(dataset);
    if (rows.empty()) continue;
    if (!any) {
      out << "<section id=model-fit><h2>Whether the bundles' models fit</h2><p class=note>Each "
             "bundle's corners against each view's own fit (its PnP board pose), and its priors "
             "against the sigmas rgbdcal.yaml states, in one chi-square test per set. A method "
             "refuted in half its sets or more (chance below 1e-6 and the corners 1.2x worse or "
             "a prior pulled by 2 sigmas) is warned of, and its expected error is not ranked.</p>";
      any = true;
    }
    out << "<h3>" << Escape(Str(dataset, "dataset"))
        << "</h3><table class=pose><thead><tr><th>method</th><th>fits</th><th>refuted</th>"
           "<th>chi2 / dof</th><th>least chance</th><th>corners px RMS: bundle / views' "
           "own</th><th>pulled</th></tr></thead><tbody>";
    for (const FitRow& row : rows) {
      out << "<tr><td class=m>" << Escape(row.method) << "</td>";
      const std::vector<std::string> cells = FitCells(row);
      for (size_t i = 0; i < cells.size(); ++i) {
        // The numbers are the page's own; the kinds come from the file.
        out << "<td>" << (i + 1 == cells.size() ? Escape(cells[i]) : cells[i]) << "</td>";
      }
      out << "</tr>";
    }
    out << "</tbody></table>";
  }
  if (any) out << "</section>\n";
}

// Each camera's colour intrinsics as a method estimated them (results.json's
// datasets[].color_intrinsics), per dataset.
void ColorIntrinsicsTables(std::ostream& out, const json& results) {
  bool any = false;
  for (const json& dataset : Arr(results, "datasets")) {
    const json& estimates = Arr(dataset, "color_intrinsics");
    if (estimates.empty()) continue;
    if (!any) {
      out << "<section id=color-intrinsics><h2>Each camera's colour intrinsics</h2><p "
             "class=note>As the bundle over the sets estimated them from each camera's corners "
             "(the lens as recorded), beside the recorded ones; the recorded ones' distance from "
             "the estimate in its covariance (Mahalanobis) and the chance of one as far were they "
             "right. The estimates are in <code>intrinsics/</code>: name them under "
             "<code>color_intrinsics_per_camera</code> in rgbdcal.yaml to lift every method's "
             "corners with them.</p>";
      any = true;
    }
    const bool truth = !Obj(estimates.front(), "truth_error_px").empty();
    out << "<h3>" << Escape(Str(dataset, "dataset")) << " ("
        << Escape(Str(estimates.front(), "method"))
        << ")</h3><table class=pose><thead><tr><th>camera</th><th>fx px</th><th>fy px</th>"
           "<th>cx px</th><th>cy px</th><th>recorded fx, fy, cx, cy</th><th>Mahalanobis</th>"
           "<th>p</th>";
    if (truth) out << "<th>estimate off the truth, px</th><th>recorded off the truth, px</th>";
    out << "</tr></thead><tbody>";
    for (const json& estimate : estimates) {
      const json& estimated = Obj(estimate, "estimated");
      const json& recorded = Obj(estimate, "recorded");
      const json& std_px = Obj(estimate, "std_px");
      out << "<tr><td class=m>" << Int(estimate, "camera") << "</td>";
      for (const char* key : {"fx", "fy", "cx", "cy"}) {
        out << "<td>" << Num(Dbl(estimated, key, 0), 2) << " &plusmn; "
            << Num(Dbl(std_px, key, 0), 2) << "</td>";
      }
      out << "<td>";
      for (const char* key : {"fx", "fy", "cx", "cy"}) {
        out << (std::string(key) == "fx" ? "" : ", ") << Num(Dbl(recorded, key, 0), 2);
      }
      out << "</td><td>" << Num(Dbl(estimate, "mahalanobis"), 1) << "</td><td>";
      const double p_value = Dbl(estimate, "p_value");
      char p[32];
      std::snprintf(p, sizeof(p), "%.2g", p_value);
      out << (std::isfinite(p_value) ? p : "&mdash;") << "</td>";
      if (truth) {
        for (const char* which : {"truth_error_px", "recorded_truth_error_px"}) {
          const json& error = Obj(estimate, which);
          double largest = 0;
          for (const char* key : {"fx", "fy", "cx", "cy"}) {
            largest = std::max(largest, std::abs(Dbl(error, key, 0)));
          }
          out << "<td>up to " << Num(largest, 2) << "</td>";
        }
      }
      out << "</tr>";
    }
    out << "</tbody></table>";
  }
  if (any) out << "</section>\n";
}

void ChartSections(std::ostream& out) {
  out << "<section id=charts-section><h2>Charts</h2><div id=chart-controls class=controls>"
         "</div><div id=charts class=charts></div></section>\n";
  out << "<section id=corners-section><h2>Error per labelled corner</h2><p class=note>Each "
         "marker corner on each board face, coloured by its RMSE (mm) over every set and "
         "camera that measured it; hollow: never paired. Board frame as OpenCV's ChArUco "
         "(origin top left, x right, y down).</p><div id=corner-controls class=controls></div>"
         "<div id=corner-maps class=corner-maps></div></section>\n";
}

void DepthTables(std::ostream& out, const json& results) {
  out << "<section id=no-depth><h2>Corners without valid depth, per view</h2><p class=note>"
         "Labelled corners found in the colour image whose depth pixel had no valid value "
         "(unfiltered / filtered); cells marked <span class=warn>no pose</span> had no PnP "
         "pose of their board.</p>";
  for (const json& dataset : Arr(results, "datasets")) {
    const json& views = Arr(dataset, "views");
    if (views.empty()) continue;
    std::set<long long> cameras, takes;
    std::map<std::pair<long long, long long>, const json*> cell;
    for (const json& v : views) {
      cameras.insert(Int(v, "camera"));
      takes.insert(Int(v, "take"));
      cell[{Int(v, "take"), Int(v, "camera")}] = &v;
    }
    out << "<h3>" << Escape(Str(dataset, "dataset"))
        << "</h3><table class=depth><thead><tr>"
           "<th>set</th>";
    for (long long c : cameras) out << "<th>cam " << c << "</th>";
    out << "</tr></thead><tbody>";
    std::map<long long, std::pair<long long, long long>> totals;
    for (long long t : takes) {
      out << "<tr><td>" << t << "</td>";
      for (long long c : cameras) {
        const auto found = cell.find({t, c});
        if (found == cell.end()) {
          out << "<td class=na>&mdash;</td>";
          continue;
        }
        const json& v = *found->second;
        const long long off = Int(v, "corners_without_depth_filters_off", -1);
        const long long on = Int(v, "corners_without_depth_filters_on", -1);
        if (off > 0) totals[c].first += off;
        if (on > 0) totals[c].second += on;
        out << "<td title=\"" << Escape(Str(v, "file")) << ": board " << Escape(Str(v, "board"))
            << ", " << Int(v, "markers_found", 0) << " markers, with depth "
            << Int(v, "corners_with_depth_filters_off", 0) << " / "
            << Int(v, "corners_with_depth_filters_on", 0) << "\">"
            << (off >= 0 ? std::to_string(off) : "&ndash;") << " / "
            << (on >= 0 ? std::to_string(on) : "&ndash;");
        const auto pnp = v.find("pnp_found");
        if (pnp != v.end() && pnp->is_boolean() && !pnp->get<bool>()) {
          out << " <span class=warn>no pose</span>";
        }
        out << "</td>";
      }
      out << "</tr>";
    }
    out << "<tr class=total><td>total</td>";
    for (long long c : cameras) {
      out << "<td>" << totals[c].first << " / " << totals[c].second << "</td>";
    }
    out << "</tr></tbody></table>";
  }
  out << "</section>\n";
}

std::string MatrixTranslationMm(const json& m) {
  if (!m.is_array() || m.size() < 3) return "&mdash;";
  std::string text = "[";
  for (size_t r = 0; r < 3; ++r) {
    if (!m[r].is_array() || m[r].size() < 4 || !m[r][3].is_number()) return "&mdash;";
    text += (r ? " " : "") + Num(1e3 * m[r][3].get<double>(), 3);
  }
  return text + "]";
}

double MatrixAngleDeg(const json& m) {
  if (!m.is_array() || m.size() < 3) return NAN;
  double trace = 0;
  for (size_t i = 0; i < 3; ++i) {
    if (!m[i].is_array() || m[i].size() <= i || !m[i][i].is_number()) return NAN;
    trace += m[i][i].get<double>();
  }
  return RadToDeg(std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)));
}

void HandEyeSection(std::ostream& out, const json& handeye) {
  out << "<section id=handeye><h2>Hand-eye calibration</h2>";
  if (handeye.is_null()) {
    out << "<p class=note>No hand-eye result beside results.json (write one with "
           "<code>rgbdcal handeye DIR --json &gt; handeye.json</code> or <code>--out "
           "handeye.yaml</code>).</p></section>\n";
    return;
  }
  out << "<p>" << Escape(Str(handeye, "configuration", "hand-eye")) << ", "
      << Int(handeye, "poses", 0) << " poses";
  if (handeye.contains("best_closed_form")) {
    out << "; best closed form <span class=m>" << Escape(Str(handeye, "best_closed_form"))
        << "</span>";
  }
  out << ".</p>";
  const auto methods = handeye.find("methods");
  if (methods != handeye.end() && methods->is_object()) {
    out << "<table class=handeye><thead><tr><th>method</th><th>translation mm</th><th>rotation "
           "deg</th><th>AX=XB rms mm</th><th>AX=XB rms deg</th><th>reprojection rms px</th>"
           "<th>std t mm</th><th>std r deg</th><th>time ms</th></tr></thead><tbody>";
    for (const auto& item : methods->items()) {
      // Not a structured binding: lambdas below use `m` (C++17 cannot capture bindings).
      const std::string name = item.key();
      const json& m = item.value();
      out << "<tr><td class=m>" << Escape(name) << "</td>";
      const auto success = m.find("success");
      if (success != m.end() && success->is_boolean() && !success->get<bool>()) {
        out << "<td colspan=7 class=warn>failed: " << Escape(Str(m, "message")) << "</td><td>"
            << Num(Dbl(m, "time_ms"), 1) << "</td></tr>";
        continue;
      }
      const json* x = nullptr;
      for (const char* key : {"tcp_from_cam", "base_from_cam"}) {
        if (m.contains(key)) x = &m.at(key);
      }
      const json residuals = m.value("residuals", json::object());
      const auto triple = [&](const char* key, int digits) {
        std::string text;
        for (const json& v : Arr(m, key)) {
          text += (text.empty() ? "" : " ") + (v.is_number() ? Num(v.get<double>(), digits) : "?");
        }
        return text.empty() ? std::string("&mdash;") : text;
      };
      const std::string std_t = triple("translation_std_mm", 3);
      const std::string std_r = triple("rotation_std_deg", 4);
      out << "<td>" << (x ? MatrixTranslationMm(*x) : "&mdash;") << "</td><td>"
          << (x ? Num(MatrixAngleDeg(*x), 4) : "&mdash;") << "</td><td>"
          << Num(Dbl(residuals, "translation_rms_mm"), 3) << "</td><td>"
          << Num(Dbl(residuals, "rotation_rms_deg"), 4) << "</td><td>"
          << Num(Dbl(m, "reprojection_rms_px"), 3) << "</td><td>" << std_t << "</td><td>" << std_r
          << "</td><td>" << Num(Dbl(m, "time_ms"), 1) << "</td></tr>";
    }
    out << "</tbody></table>";
    // The colour camera's intrinsics, when the refinement estimated them (handeye --intrinsics).
    const json refined = methods->value("refined", json::object());
    if (refined.contains("color_intrinsics")) {
      const json& k = refined["color_intrinsics"];
      const json std_px = refined.value("color_intrinsics_std_px", json::object());
      const json recorded = refined.value("recorded_color_intrinsics", json::object());
      out << "<p>Colour intrinsics as the refinement estimated them (px):";
      const char* separator = " ";
      for (const char* key : {"fx", "fy", "cx", "cy"}) {
        out << separator << key << " " << Num(Dbl(k, key), 2) << " &plusmn; "
            << Num(Dbl(std_px, key), 2) << " (recorded " << Num(Dbl(recorded, key), 2) << ")";
        separator = ", ";
      }
      out << ".</p>";
      // And the lens, when it was estimated too (handeye --distortion).
      if (refined.contains("color_distortion_std") && k.contains("coeffs") &&
          k["coeffs"].is_array() && (k["coeffs"].size() == 5 || k["coeffs"].size() == 8)) {
        const json& sd = refined["color_distortion_std"];
        const char* names[8] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
        out << "<p>Lens (" << Escape(Str(k, "model", "?")) << "):";
        for (int i = 0; i < static_cast<int>(k["coeffs"].size()); ++i) {
          const double value = k["coeffs"][i].is_number() ? k["coeffs"][i].get<double>() : 0.0;
          out << (i > 0 ? ", " : " ") << names[i] << " " << Num(value, 5);
          const double sigma = Dbl(sd, names[i]);
          out << (sigma > 0 ? " &plusmn; " + Num(sigma, 5) : std::string(" (held)"));
        }
        out << "; up to " << Num(Dbl(refined, "lens_difference_px"), 2)
            << " px from the recordings' lens.</p>";
      }
    }
  }
  const auto spread = handeye.find("spread");
  if (spread != handeye.end() && spread->is_object()) {
    out << "<p>Agreement: the closed forms lie within " << Num(Dbl(*spread, "translation_mm"), 3)
        << " mm and " << Num(Dbl(*spread, "rotation_deg"), 4) << " deg of the best.</p>";
  }
  for (const json& w : Arr(handeye, "warnings")) {
    if (w.is_string()) out << "<p class=warn>warning: " << Escape(w.get<std::string>()) << "</p>";
  }
  out << "</section>\n";
}

void TimingTables(std::ostream& out, const json& results) {
  out << "<section id=timings><h2>Timings per stage</h2><p class=note>Stages in pipeline order; "
         "per-view stages are summed over views (CPU time over all threads), so they can add up "
         "to more than the dataset's elapsed (<code>wall</code>) time.</p><div class=cards>";
  static const char* kOrder[] = {"read", "hash", "filter", "align", "detect", "estimate"};
  for (const json& dataset : Arr(results, "datasets")) {
    const auto timings = dataset.find("timings_ms");
    if (timings == dataset.end() || !timings->is_object()) continue;
    std::vector<std::pair<std::string, double>> stages;
    for (const char* stage : kOrder) {
      const auto it = timings->find(stage);
      if (it != timings->end() && it->is_number()) stages.push_back({stage, it->get<double>()});
    }
    for (const auto& item : timings->items()) {
      const std::string stage = item.key();
      const bool listed = std::find_if(std::begin(kOrder), std::end(kOrder), [&](const char* s) {
                            return stage == s;
                          }) != std::end(kOrder);
      if (!listed && item.value().is_number() && stage != "evaluate" && stage != "wall") {
        stages.push_back({stage, item.value().get<double>()});
      }
    }
    for (const char* stage : {"evaluate", "wall"}) {
      const auto it = timings->find(stage);
      if (it != timings->end() && it->is_number()) stages.push_back({stage, it->get<double>()});
    }
    double largest = 0;
    for (const auto& [stage, ms] : stages) {
      if (stage != "wall") largest = std::max(largest, ms);
    }
    out << "<div class=card><h3>" << Escape(Str(dataset, "dataset"))
        << "</h3><table class=timings><tbody>";
    for (const auto& [stage, ms] : stages) {
      const bool wall = stage == "wall";
      out << "<tr" << (wall ? " class=total" : "") << "><td>" << Escape(stage) << "</td><td>"
          << Num(ms, 1) << " ms</td><td class=barcell>";
      if (!wall) {
        out << "<span class=bar style=\"width:" << Num(largest > 0 ? 100 * ms / largest : 0, 1)
            << "%\"></span>";
      }
      out << "</td></tr>";
    }
    out << "</tbody></table></div>";
  }
  out << "</div></section>\n";
}

void ViewerSection(std::ostream& out, bool have_three, const std::string& why) {
  out << "<section id=viewer-section><h2>Fused clouds</h2><p class=note>The first set's views "
         "placed in the robot base frame (without a robot: the world camera's frame) by each "
         "method (filtered depth). Drag to orbit, wheel "
         "to zoom, right-drag to pan. Cameras are drawn as frusta with their ids.</p>"
         "<div id=viewer-controls class=controls></div><div id=viewer class=viewer>";
  if (!have_three) out << "<p class=warn>3-D viewer unavailable: " << Escape(why) << "</p>";
  out << "</div></section>\n";
}

void FilesSection(std::ostream& out, const json& results, const std::vector<std::string>& exports,
                  const std::vector<std::string>& clouds) {
  out << "<section id=files><h2>Files</h2><p>Next to this report: <a href=\"results.json\">"
         "results.json</a>";
  for (const std::string& file : clouds) {
    out << ", <a href=\"" << Escape(file) << "\">" << Escape(file) << "</a>";
  }
  out << ".</p>";
  if (!exports.empty()) {
    out << "<p>Camera extrinsics (base &rarr; cam_K, mean over the sets): ";
    for (size_t i = 0; i < exports.size(); ++i) {
      out << (i ? ", " : "") << "<a href=\"" << Escape(exports[i]) << "\">" << Escape(exports[i])
          << "</a>";
    }
    out << ".</p>";
  }
  const json& skipped = Arr(results, "skipped");
  if (!skipped.empty()) {
    out << "<details><summary>" << skipped.size()
        << " inputs skipped</summary><table><thead>"
           "<tr><th>dataset</th><th>input</th><th>reason</th></tr></thead><tbody>";
    for (const json& s : skipped) {
      out << "<tr><td>" << Escape(Str(s, "dataset")) << "</td><td>" << Escape(Str(s, "input"))
          << "</td><td>" << Escape(Str(s, "reason")) << "</td></tr>";
    }
    out << "</tbody></table></details>";
  }
  out << "</section>\n";
}

// ---------------------------------------------------------------- clouds

struct EmbeddedCloud {
  json meta;
  std::string base64;
};

using PoseKey = std::tuple<std::string, std::string, long long, long long>;  // dataset, method,
                                                                             // set, camera

std::map<PoseKey, Rigid3d> IndexPoses(const json& results) {
  std::map<PoseKey, Rigid3d> poses;
  for (const json& p : Arr(results, "poses")) {
    const json& t = Arr(p, "translation_m");
    const json& q = Arr(p, "rotation_xyzw");
    if (t.size() != 3 || q.size() != 4) continue;
    try {
      poses[{Str(p, "dataset"), Str(p, "method"), Int(p, "set"), Int(p, "camera")}] =
          Rigid3d::FromQuaternionXyzw(
              q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>(),
              Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()));
    } catch (const std::exception&) {
      // A malformed pose only loses its frustum.
    }
  }
  return poses;
}

// "<prefix>_<cam>_<take>" -> (cam, take).
std::optional<std::pair<long long, long long>> CameraAndTake(const std::string& view_name) {
  static const std::regex kPattern(".*_([0-9]+)_([0-9]+)$");
  std::smatch match;
  if (!std::regex_match(view_name, match, kPattern)) return std::nullopt;
  return std::make_pair(std::stoll(match[1]), std::stoll(match[2]));
}

EmbeddedCloud EmbedCloud(const ViewCloud& cloud, const std::string& dataset,
                         const std::string& method, const std::string& file, size_t budget,
                         const std::map<PoseKey, Rigid3d>& poses, ReportCloud* summary) {
  const size_t n_all = cloud.size();
  std::vector<uint32_t> keep(n_all);
  std::iota(keep.begin(), keep.end(), 0u);
  if (n_all > budget) {
    // A fixed-seed random subset (partial Fisher-Yates), in file order: the same page every time.
    std::mt19937 rng(1);
    for (size_t i = 0; i < budget; ++i) {
      std::uniform_int_distribution<size_t> pick(i, n_all - 1);
      std::swap(keep[i], keep[pick(rng)]);
    }
    keep.resize(budget);
    std::sort(keep.begin(), keep.end());
  }
  const size_t n = keep.size();

  // Views -> cameras and the poses of this method (frusta) and of the truth (errors).
  json views = json::array(), cameras = json::array();
  std::vector<std::optional<Rigid3d>> truth_from_method(cloud.view_names.size());
  bool has_error = method != "truth";
  std::set<long long> drawn;
  for (size_t v = 0; v < cloud.view_names.size(); ++v) {
    const auto ids = CameraAndTake(cloud.view_names[v]);
    json view = {{"index", v}, {"name", cloud.view_names[v]}};
    if (ids) {
      view["camera"] = ids->first;
      view["set"] = ids->second;
      const auto pose = poses.find({dataset, method, ids->second, ids->first});
      const auto truth = poses.find({dataset, "truth", ids->second, ids->first});
      if (pose != poses.end()) {
        if (drawn.insert(ids->first).second) {
          const Eigen::Quaterniond& q = pose->second.rotation;
          const Eigen::Vector3d& t = pose->second.translation;
          cameras.push_back({{"camera", ids->first},
                             {"set", ids->second},
                             {"t", {t.x(), t.y(), t.z()}},
                             {"q", {q.x(), q.y(), q.z(), q.w()}}});
        }
        if (truth != poses.end()) truth_from_method[v] = truth->second * pose->second.Inverse();
      }
    }
    if (!truth_from_method[v]) has_error = false;
    views.push_back(view);
  }

  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (uint32_t i : keep) {
    lo = lo.cwiseMin(cloud.points_m[i]);
    hi = hi.cwiseMax(cloud.points_m[i]);
  }
  if (n == 0) lo = hi = Eigen::Vector3f::Zero();
  Eigen::Vector3f scale = (hi - lo) / 65535.0f;
  for (int a = 0; a < 3; ++a) {
    if (!(scale[a] > 0)) scale[a] = 1e-9f;
  }
  // Layout: x y z as uint16 (6n bytes), r g b (3n), view (n), then the error as uint16 in 0.01 mm
  // (2n, only with has_error); little-endian; every block starts at an even offset.
  std::vector<uint8_t> bytes(n * (has_error ? 12 : 10));
  std::vector<double> errors_mm;
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = keep[k];
    const Eigen::Vector3f& p = cloud.points_m[i];
    for (int a = 0; a < 3; ++a) {
      const long q = std::lround((p[a] - lo[a]) / scale[a]);
      const auto value = static_cast<uint16_t>(std::clamp<long>(q, 0, 65535));
      bytes[6 * k + 2 * a] = static_cast<uint8_t>(value & 0xff);
      bytes[6 * k + 2 * a + 1] = static_cast<uint8_t>(value >> 8);
    }
    for (int c = 0; c < 3; ++c) bytes[6 * n + 3 * k + c] = cloud.colors_rgb[i][c];
    bytes[9 * n + k] = static_cast<uint8_t>(std::clamp<int32_t>(cloud.view[i], 0, 255));
    if (has_error) {
      const size_t v = static_cast<size_t>(std::max<int32_t>(cloud.view[i], 0));
      double e_mm = 0;
      if (v < truth_from_method.size() && truth_from_method[v]) {
        const Eigen::Vector3d x = p.cast<double>();
        e_mm = 1e3 * ((*truth_from_method[v]) * x - x).norm();
      }
      errors_mm.push_back(e_mm);
      const auto value = static_cast<uint16_t>(std::clamp<long>(std::lround(e_mm * 100), 0, 65535));
      bytes[10 * n + 2 * k] = static_cast<uint8_t>(value & 0xff);
      bytes[10 * n + 2 * k + 1] = static_cast<uint8_t>(value >> 8);
    }
  }
  EmbeddedCloud out;
  out.meta = {{"dataset", dataset},
              {"method", method},
              {"file", file},
              {"points", n},
              {"points_in_file", n_all},
              {"min", {lo.x(), lo.y(), lo.z()}},
              {"scale", {scale.x(), scale.y(), scale.z()}},
              {"views", views},
              {"cameras", cameras},
              {"has_error", has_error}};
  if (has_error && !errors_mm.empty()) {
    std::vector<double> sorted = errors_mm;
    const size_t p95 = std::min(sorted.size() - 1, sorted.size() * 95 / 100);
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(p95), sorted.end());
    out.meta["error_p95_mm"] = sorted[p95];
  }
  out.base64 = Base64Encode(bytes);
  summary->dataset = dataset;
  summary->method = method;
  summary->points_in_file = n_all;
  summary->points_embedded = n;
  summary->has_error = has_error;
  return out;
}

// ---------------------------------------------------------------- inputs

json YamlToJson(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      json out = json::object();
      for (const auto& entry : node) out[entry.first.as<std::string>()] = YamlToJson(entry.second);
      return out;
    }
    case YAML::NodeType::Sequence: {
      json out = json::array();
      for (const auto& entry : node) out.push_back(YamlToJson(entry));
      return out;
    }
    case YAML::NodeType::Scalar: {
      const std::string text = node.Scalar();
      if (node.Tag() != "!") {  // unquoted: a number or boolean where it reads as one
        if (text == "true") return true;
        if (text == "false") return false;
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (!text.empty() && end == text.c_str() + text.size()) return value;
      }
      return text;
    }
    default:
      return nullptr;
  }
}

json LoadHandEye(const fs::path& dir, const json& results, std::vector<std::string>* warnings) {
  if (results.contains("handeye") && results["handeye"].is_object()) return results["handeye"];
  // Beside results.json, or in handeye/ as the demo writes it.
  for (const fs::path& json_file : {dir / "handeye.json", dir / "handeye" / "handeye.json"}) {
    if (!fs::exists(json_file)) continue;
    std::ifstream in(json_file);
    json parsed = json::parse(in, nullptr, false);
    if (parsed.is_object()) return parsed;
    warnings->push_back(json_file.string() + ": not a JSON object; hand-eye summary left out");
  }
  for (const fs::path& yaml_file :
       {dir / "handeye.yaml", dir / "handeye.yml", dir / "handeye" / "handeye.yaml"}) {
    if (!fs::exists(yaml_file)) continue;
    try {
      const YAML::Node node = YAML::LoadFile(yaml_file.string());
      if (node["result"]) return YamlToJson(node["result"]);
      return YamlToJson(node);
    } catch (const YAML::Exception& e) {
      warnings->push_back(yaml_file.string() + ": " + e.what() + "; hand-eye summary left out");
    }
  }
  return nullptr;
}

json LoadResults(const fs::path& dir) {
  const fs::path file = dir / "results.json";
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw InputError(file, "is a folder, not a results file");
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot be read (run rgbdcal evaluate or demo first)");
  json results = json::parse(in, nullptr, false);
  if (results.is_discarded()) throw InputError(file, "is not valid JSON");
  if (!results.is_object() || !results.contains("summary") || !results["summary"].is_array() ||
      !results.contains("datasets") || !results["datasets"].is_array()) {
    throw InputError(file, "is not an rgbdcal results file (no summary or datasets)");
  }
  return results;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---------------------------------------------------------------- page

std::string RenderPage(const json& results, const std::vector<EmbeddedCloud>& clouds,
                       const json& handeye, const std::string& three_js, const std::string& why,
                       const std::vector<std::string>& exports,
                       const std::vector<std::string>& cloud_files) {
  std::ostringstream out;
  const json tool = results.value("tool", json::object());
  out << "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>"
         "<meta name=viewport content=\"width=device-width, initial-scale=1\">"
         "<title>rgbdcal report</title><style>"
      << ReportAsset("report.css") << "</style></head>\n<body data-status=loading>\n";
  // First: the error counter, so that later scripts' errors are counted.
  out << "<script>" << ReportAsset("errors.js") << "</script>\n";
  out << "<header><h1>rgbdcal report</h1><p>" << Escape(Str(tool, "name", "rgbdcal")) << " "
      << Escape(Str(tool, "version")) << "; datasets: ";
  const json& datasets = Arr(results, "datasets");
  for (size_t i = 0; i < datasets.size(); ++i) {
    out << (i ? ", " : "") << Escape(Str(datasets[i], "dataset"));
  }
  out << ". Lengths in mm, angles in degrees.</p><nav><a href=\"#overview\">overview</a> "
         "<a href=\"#paper-tables\">paper tables</a> <a href=\"#pose-errors\">pose errors</a> "
         "<a href=\"#trust\">trust</a> <a href=\"#model-fit\">fit</a> "
         "<a href=\"#rig-as-built\">rig</a> "
         "<a href=\"#charts-section\">charts</a> <a href=\"#corners-section\">corners</a> "
         "<a href=\"#no-depth\">depth</a> <a href=\"#handeye\">hand-eye</a> "
         "<a href=\"#timings\">timings</a> <a href=\"#viewer-section\">3-D</a> "
         "<a href=\"#files\">files</a></nav></header>\n<main>\n";
  SummaryCards(out, results);
  PaperTables(out, results);
  AllResultsTables(out, results);
  PoseErrorTables(out, results);
  ExpectedAccuracyTables(out, results);
  RigAsBuiltTables(out, results);
  ModelFitTables(out, results);
  ColorIntrinsicsTables(out, results);
  ChartSections(out);
  DepthTables(out, results);
  HandEyeSection(out, handeye);
  TimingTables(out, results);
  ViewerSection(out, !three_js.empty(), why);
  FilesSection(out, results, exports, cloud_files);
  out << "</main>\n";

  // Data for the scripts: the results without the input hashes, the method order, the clouds.
  json data = results;
  for (json& dataset : data["datasets"]) dataset.erase("inputs");
  data["methods"] = MethodOrder(results);
  json cloud_meta = json::array();
  for (size_t i = 0; i < clouds.size(); ++i) {
    json meta = clouds[i].meta;
    meta["blob"] = "cloud-" + std::to_string(i);
    cloud_meta.push_back(meta);
  }
  data["clouds"] = cloud_meta;
  out << "<script type=\"application/json\" id=rgbdcal-data>"
      << ScriptSafe(data.dump(-1, ' ', false, json::error_handler_t::replace)) << "</script>\n";
  for (size_t i = 0; i < clouds.size(); ++i) {
    out << "<script type=\"application/octet-stream\" id=cloud-" << i << ">" << clouds[i].base64
        << "</script>\n";
  }
  if (!three_js.empty()) out << "<script>" << three_js << "</script>\n";
  out << "<script>" << ReportAsset("charts.js") << "</script>\n";
  out << "<script>" << ReportAsset("viewer.js") << "</script>\n";
  out << "<script>" << ReportAsset("report.js") << "</script>\n";
  out << "</body></html>\n";
  return out.str();
}

}  // namespace

void ReportOptions::Check() const {
  if (max_points_per_cloud < 1) throw InputError("report: max points per cloud must be >= 1");
  if (max_points_total < 1) throw InputError("report: max points in total must be >= 1");
}

std::string Base64Encode(const std::vector<uint8_t>& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint32_t{bytes[i]} << 16) | (uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint32_t{bytes[i]} << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint32_t{bytes[i]} << 16) | (uint32_t{bytes[i + 1]} << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string FormatRunSummary(const json& results, const ReportSummary& report) {
  std::ostringstream out;
  char line[256];
  out << "\nsummary (pooled RMSE in mm, ranked; pose error vs truth: mean over views)\n";
  for (const json& dataset : Arr(results, "datasets")) {
    const std::string name = Str(dataset, "dataset");
    size_t skipped = 0;
    for (const json& s : Arr(results, "skipped")) skipped += Str(s, "dataset") == name;
    const auto filters = Distinct(Arr(results, "summary"), "filters", name);
    const std::string variant =
        std::find(filters.begin(), filters.end(), "on") != filters.end() ? "on" : "off";
    out << "  " << name << ": " << Arr(dataset, "sets").size() << " sets, " << skipped
        << " inputs skipped, depth " << (variant == "on" ? "filtered" : "unfiltered") << "\n";
    for (const std::string& reference : Distinct(Arr(results, "summary"), "reference", name)) {
      const auto ranked = RankedByPooledRmse(results, name, reference, variant);
      std::snprintf(line, sizeof(line), "    vs %-6s", reference.c_str());
      out << line;
      for (size_t i = 0; i < ranked.size(); ++i) {
        std::snprintf(line, sizeof(line), "%s%s %.2f", i ? " | " : " ", ranked[i].second.c_str(),
                      ranked[i].first);
        out << line;
      }
      out << "\n";
    }
    std::map<std::string, std::tuple<double, double, int>> pose;
    std::map<std::string, double> board_sum_sq;
    std::string pose_filters;
    for (const json& e : Arr(results, "pose_errors")) {
      if (Str(e, "dataset") != name || Str(e, "method") == "truth") continue;
      if (pose_filters.empty()) pose_filters = Str(e, "filters");
      if (Str(e, "filters") != pose_filters) continue;
      auto& [t, r, n] = pose[Str(e, "method")];
      t += Dbl(e, "translation_mm", 0);
      r += Dbl(e, "rotation_deg", 0);
      board_sum_sq[Str(e, "method")] += std::pow(Dbl(e, "board_rms_mm", 0), 2);
      ++n;
    }
    if (!pose.empty()) {
      out << "    pose   ";
      bool first = true;
      for (const std::string& method : DatasetMethods(results, name)) {
        const auto found = pose.find(method);
        if (found == pose.end()) continue;
        const auto& [t, r, n] = found->second;
        std::snprintf(line, sizeof(line), "%s%s %.2f mm %.3f deg", first ? " " : " | ",
                      method.c_str(), t / n, r / n);
        out << line;
        first = false;
      }
      out << "\n    pose at its board's corners (RMS mm)";
      first = true;
      for (const std::string& method : DatasetMethods(results, name)) {
        const auto found = pose.find(method);
        if (found == pose.end()) continue;
        std::snprintf(line, sizeof(line), "%s%s %.2f", first ? " " : " | ", method.c_str(),
                      std::sqrt(board_sum_sq[method] / std::get<2>(found->second)));
        out << line;
        first = false;
      }
      out << "\n";
    }
    // Which to trust without the truth: the expected error at the corners, lowest first.
    const json& accuracy = Arr(dataset, "accuracy");
    std::vector<const json*> ranked, unranked;
    for (const json& entry : accuracy) (Ranked(entry) ? ranked : unranked).push_back(&entry);
    // Lowest expected first, as evaluate writes them (a hand-edited file need not be).
    for (std::vector<const json*>* part : {&ranked, &unranked}) {
      std::stable_sort(part->begin(), part->end(), [](const json* a, const json* b) {
        return Dbl(*a, "predicted_board_rms_mm", 0) < Dbl(*b, "predicted_board_rms_mm", 0);
      });
    }
    if (!accuracy.empty()) {
      out << "    expected at its board's corners (RMS mm, from the error budget; no truth needed)";
      for (size_t i = 0; i < ranked.size(); ++i) {
        std::snprintf(line, sizeof(line), "%s%s %.2f", i ? " | " : " ",
                      Str(*ranked[i], "method").c_str(),
                      Dbl(*ranked[i], "predicted_board_rms_mm", 0));
        out << line;
      }
      if (!ranked.empty()) {
        // Methods within 10 % of the best are named with it: the expectation cannot tell them
        // apart.
        const double best = Dbl(*ranked[0], "predicted_board_rms_mm", 0);
        out << "\n      -> trust " << Str(*ranked[0], "method");
        std::string close;
        for (size_t i = 1; i < ranked.size(); ++i) {
          if (Dbl(*ranked[i], "predicted_board_rms_mm", 0) <= 1.1 * best) {
            close += " or " + Str(*ranked[i], "method");
          }
        }
        out << (close.empty() ? "" : close + " (within 10 %)");
      }
      out << "\n";
    }
    if (ranked.empty() && !unranked.empty()) {
      out << "      -> trust none by the expected errors: the data refute them all (below, and "
             "the warnings)\n";
    }
    // Expectations that leave out an error the data show: shown, but not as a choice.
    for (const auto& [why, entries] : UnrankedGroups(unranked)) {
      out << "      not ranked (" << why << "):";
      for (size_t i = 0; i < entries.size(); ++i) {
        std::snprintf(line, sizeof(line), "%s%s %.2f", i ? " | " : " ",
                      Str(*entries[i], "method").c_str(),
                      Dbl(*entries[i], "predicted_board_rms_mm", 0));
        out << line;
      }
      out << "\n";
    }
    const json& rig = dataset.contains("rig_as_built") ? dataset["rig_as_built"] : json();
    if (rig.is_object()) {
      std::snprintf(line, sizeof(line),
                    "    rig as built (%s, %d sets):", Str(rig, "method").c_str(),
                    rig.value("sets", 0));
      out << line;
      bool first = true;
      for (const json& board : Arr(rig, "boards")) {
        if (Dbl(board, "moved_mm", 0) == 0 && Dbl(board, "moved_deg", 0) == 0)
          continue;  // the frame
        std::snprintf(line, sizeof(line), "%s%s moved %.2f mm %.3f deg from the rig file",
                      first ? " " : " | ", Str(board, "board").c_str(), Dbl(board, "moved_mm", 0),
                      Dbl(board, "moved_deg", 0));
        out << line;
        if (board.contains("error_mm")) {
          std::snprintf(line, sizeof(line),
                        ", off the truth %.2f mm %.3f deg (the rig file: %.2f mm %.3f deg)",
                        Dbl(board, "error_mm", 0), Dbl(board, "error_deg", 0),
                        Dbl(board, "nominal_error_mm", 0), Dbl(board, "nominal_error_deg", 0));
          out << line;
        }
        first = false;
      }
      out << "\n      -> " << (report.html.parent_path() / Str(rig, "file")).string() << "\n";
    }
  }
  std::snprintf(line, sizeof(line), "report: %s (%.1f MB)%s%s\n", report.html.string().c_str(),
                report.bytes / 1e6, report.markdown.empty() ? "" : ", the tables as Markdown: ",
                report.markdown.string().c_str());
  out << line;
  if (!report.exports.empty()) {
    out << "extrinsics: " << report.exports.front().parent_path().string() << "/ ("
        << report.exports.size() << " files: JSON, OpenCV YAML, ROS static transforms, URDF)\n";
  }
  return out.str();
}

std::string RenderReportMarkdown(const json& results) {
  std::ostringstream out;
  const json& tool = results.contains("tool") ? results["tool"] : json::object();
  out << "# rgbdcal results\n\n"
      << "Written by " << Str(tool, "name", "rgbdcal") << " " << Str(tool, "version", "?")
      << " from `results.json` (the HTML report has the charts and the 3-D view). Errors in mm: "
         "each labelled corner against the reference's point for it; **pooled** over every pair "
         "of every set, **mean of sets** as the paper averages.\n";
  for (const json& dataset : Arr(results, "datasets")) {
    const std::string name = Str(dataset, "dataset");
    out << "\n## " << name << "\n\n"
        << Arr(dataset, "sets").size() << " sets, rig method `" << Str(dataset, "rig_method")
        << "`.\n";
    for (const json& s : Arr(results, "skipped")) {
      if (Str(s, "dataset") == name) {
        out << "- skipped `" << Str(s, "input") << "`: " << Str(s, "reason") << "\n";
      }
    }
    for (const json& w : Arr(dataset, "warnings")) {
      if (w.is_string()) out << "- warning: " << w.get<std::string>() << "\n";
    }
    for (const json& f : Arr(dataset, "pose_failures")) {
      out << "- `" << Str(f, "method") << "` placed no pose for `" << Str(f, "file")
          << "`: " << Str(f, "reason") << "\n";
    }
    for (const std::string& filters : Distinct(Arr(results, "summary"), "filters", name)) {
      out << "\n### Depth filters " << filters << "\n\n"
          << "| method | reference | aggregation | MAE | MSE mm^2 | RMSE | median | P95 | pairs |\n"
          << "|---|---|---|---:|---:|---:|---:|---:|---:|\n";
      for (const std::string& method : DatasetMethods(results, name)) {
        for (const std::string& reference : Distinct(Arr(results, "summary"), "reference", name)) {
          for (const char* aggregation : {"pooled", "mean_of_sets"}) {
            const json* row = FindSummary(results, name, method, reference, filters, aggregation);
            if (!row) continue;
            out << "| " << method << " | " << reference << " | " << aggregation << " | "
                << Num(Dbl(*row, "mae_mm"), 3) << " | " << Num(Dbl(*row, "mse_mm2"), 3) << " | **"
                << Num(Dbl(*row, "rmse_mm"), 3) << "** | " << Num(Dbl(*row, "median_mm"), 3)
                << " | " << Num(Dbl(*row, "p95_mm"), 3) << " | " << Int(*row, "pairs", 0) << " |\n";
          }
        }
      }
    }
    // Pose errors against the truth, mean over views (one filter setting: poses do not depend
    // on it).
    std::map<std::string, std::tuple<double, double, double, int>> pose;
    std::string pose_filters;
    for (const json& e : Arr(results, "pose_errors")) {
      if (Str(e, "dataset") != name) continue;
      if (pose_filters.empty()) pose_filters = Str(e, "filters");
      if (Str(e, "filters") != pose_filters) continue;
      auto& [r, t, board_sq, n] = pose[Str(e, "method")];
      r += Dbl(e, "rotation_deg", 0);
      t += Dbl(e, "translation_mm", 0);
      board_sq += std::pow(Dbl(e, "board_rms_mm", 0), 2);
      ++n;
    }
    if (!pose.empty()) {
      out << "\n### Pose errors against the truth\n\n"
          << "| method | views | rotation mean deg | translation mean mm | at its board's corners "
             "RMS mm |\n|---|---:|---:|---:|---:|\n";
      for (const std::string& method : DatasetMethods(results, name)) {
        const auto found = pose.find(method);
        if (found == pose.end()) continue;
        const auto& [r, t, board_sq, n] = found->second;
        out << "| " << method << " | " << n << " | " << Num(r / n, 4) << " | " << Num(t / n, 3)
            << " | " << Num(std::sqrt(board_sq / n), 3) << " |\n";
      }
    }
    const json& accuracy = Arr(dataset, "accuracy");
    if (!accuracy.empty()) {
      const bool actual = accuracy.front().contains("actual_board_rms_mm");
      out << "\n### Which method to trust: the error expected at the board's corners\n\n"
          << "From the error budget and each board pose's own uncertainty, no truth needed; RMS "
             "over the views, mm, lowest first.\n\n| method | views | expected mm |"
          << (actual ? " actual mm |\n|---|---:|---:|---:|\n" : "\n|---|---:|---:|\n");
      for (const json& entry : accuracy) {
        out << "| " << Str(entry, "method") << (Ranked(entry) ? "" : " (not ranked)") << " | "
            << Int(entry, "views") << " | " << Num(Dbl(entry, "predicted_board_rms_mm", 0), 3)
            << " |";
        if (actual) out << " " << Num(Dbl(entry, "actual_board_rms_mm", 0), 3) << " |";
        out << "\n";
      }
      for (const auto& [why, entries] : UnrankedGroups(Pointers(accuracy))) {
        out << "\nNot ranked: " << MethodList(entries) << ", as " << why << ".\n";
      }
    }
    const json& as_built = dataset.contains("rig_as_built") ? dataset["rig_as_built"] : json();
    if (as_built.is_object()) {
      out << "\n### The rig as built (`" << Str(as_built, "method") << "`, "
          << as_built.value("sets", 0) << " sets; `" << Str(as_built, "file") << "`)\n\n"
          << "| board | moved mm | moved deg | spread mm | spread deg | off the truth mm | off the "
             "truth deg | rig file off mm | rig file off deg |\n"
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
      for (const json& board : Arr(as_built, "boards")) {
        out << "| " << Str(board, "board") << " | " << Num(Dbl(board, "moved_mm", 0), 3) << " | "
            << Num(Dbl(board, "moved_deg", 0), 4) << " | " << Num(Dbl(board, "spread_mm", 0), 3)
            << " | " << Num(Dbl(board, "spread_deg", 0), 4);
        for (const char* key : {"error_mm", "error_deg", "nominal_error_mm", "nominal_error_deg"}) {
          const bool deg = std::string(key).find("deg") != std::string::npos;
          out << " | " << (board.contains(key) ? Num(Dbl(board, key, 0), deg ? 4 : 3) : "-");
        }
        out << " |\n";
      }
    }
    const std::vector<FitRow> fits = FitRows(dataset);
    if (!fits.empty()) {
      out << "\n### Whether the bundles' models fit\n\nEach bundle's corners against each view's "
             "own fit and its priors against their stated sigmas, one chi-square test per set.\n\n"
             "| method | fits | refuted | chi2 / dof | least chance | corners px RMS: bundle / "
             "views' own | pulled |\n|---|---:|---:|---:|---:|---:|---|\n";
      for (const FitRow& row : fits) {
        out << "| " << row.method;
        for (const std::string& cell : FitCells(row)) out << " | " << cell;
        out << " |\n";
      }
    }
    const json& intrinsics = Arr(dataset, "color_intrinsics");
    if (!intrinsics.empty()) {
      out << "\n### Each camera's colour intrinsics (`" << Str(intrinsics.front(), "method")
          << "`)\n\n| camera | fx px | fy px | cx px | cy px | recorded fx, fy, cx, cy | "
             "Mahalanobis | p |\n|---:|---:|---:|---:|---:|---|---:|---:|\n";
      for (const json& estimate : intrinsics) {
        out << "| " << Int(estimate, "camera");
        for (const char* key : {"fx", "fy", "cx", "cy"}) {
          out << " | " << Num(Dbl(Obj(estimate, "estimated"), key), 2) << " +- "
              << Num(Dbl(Obj(estimate, "std_px"), key), 2);
        }
        out << " | ";
        for (const char* key : {"fx", "fy", "cx", "cy"}) {
          out << (std::string(key) == "fx" ? "" : ", ")
              << Num(Dbl(Obj(estimate, "recorded"), key), 2);
        }
        const double p_value = Dbl(estimate, "p_value");
        char p[32];
        std::snprintf(p, sizeof(p), "%.2g", p_value);
        out << " | " << Num(Dbl(estimate, "mahalanobis"), 1) << " | "
            << (std::isfinite(p_value) ? p : "-") << " |\n";
      }
    }
    // The paper's Tables 2-3 beside ours (its reference, mean of sets).
    const std::string rig = Str(dataset, "rig_method");
    bool header = false;
    for (const PublishedResult& published : PaperPublishedResults()) {
      if (published.rig != rig || published.table == 1) continue;
      const json* ours = FindSummary(results, name, published.method, "paper",
                                     published.table == 3 ? "on" : "off", "mean_of_sets");
      if (!header) {
        out << "\n### Beside the paper (its reference, mean of sets)\n\n"
            << "| table | method | paper MAE | paper RMSE | paper points | our MAE | our RMSE | "
               "our pairs |\n|---|---|---:|---:|---:|---:|---:|---:|\n";
        header = true;
      }
      out << "| " << published.table << " | " << published.method << " | "
          << Num(published.mae_mm, 4) << " | " << Num(published.rmse_mm, 4) << " | "
          << published.points << " | " << (ours ? Num(Dbl(*ours, "mae_mm"), 3) : "-") << " | "
          << (ours ? Num(Dbl(*ours, "rmse_mm"), 3) : "-") << " | "
          << (ours ? std::to_string(Int(*ours, "pairs", 0)) : "-") << " |\n";
    }
  }
  return out.str();
}

std::string RenderReportHtml(const json& results) {
  return RenderPage(results, {}, nullptr, "", "not embedded in this page", {}, {});
}

ReportSummary WriteReport(const fs::path& dir, const ReportOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  ReportSummary summary;
  const json results = LoadResults(dir);
  summary.html = dir / "report.html";

  // Clouds: clouds/<dataset>_<method>.ply for the datasets of these results.
  std::vector<std::tuple<std::string, std::string, fs::path>> files;
  std::vector<std::string> datasets;
  for (const json& d : Arr(results, "datasets")) datasets.push_back(Str(d, "dataset"));
  std::sort(datasets.begin(), datasets.end(),
            [](const std::string& a, const std::string& b) { return a.size() > b.size(); });
  std::error_code ec;
  if (fs::is_directory(dir / "clouds", ec)) {
    for (const auto& entry : fs::directory_iterator(dir / "clouds", ec)) {
      if (entry.path().extension() != ".ply") continue;
      const std::string stem = entry.path().stem().string();
      for (const std::string& dataset : datasets) {
        if (stem.size() > dataset.size() + 1 && stem.compare(0, dataset.size(), dataset) == 0 &&
            stem[dataset.size()] == '_') {
          files.emplace_back(dataset, stem.substr(dataset.size() + 1), entry.path());
          break;
        }
      }
    }
  }
  const std::vector<std::string> order = MethodOrder(results);
  const auto rank = [&](const std::string& method) {
    return std::find(order.begin(), order.end(), method) - order.begin();
  };
  std::sort(files.begin(), files.end(), [&](const auto& a, const auto& b) {
    return std::make_tuple(std::get<0>(a), rank(std::get<1>(a)), std::get<1>(a)) <
           std::make_tuple(std::get<0>(b), rank(std::get<1>(b)), std::get<1>(b));
  });

  // three.js from Debian's libjs-three.
  std::string three_js, why;
  const fs::path three = options.javascript_dir / "three" / "three.min.js";
  const fs::path orbit =
      options.javascript_dir / "three" / "examples" / "js" / "controls" / "OrbitControls.js";
  if (fs::exists(three) && fs::exists(orbit)) {
    three_js = ScriptSafeJs(ReadText(three)) + "\n" + ScriptSafeJs(ReadText(orbit));
    summary.viewer = true;
  } else {
    why = "three.js not found (" + three.string() + "; Debian package libjs-three)";
    summary.warnings.push_back("3-D viewer left out: " + why);
  }

  std::vector<EmbeddedCloud> clouds;
  std::vector<std::string> cloud_files;
  {
    Progress progress("report", files.size() + 1, options.progress);
    const std::map<PoseKey, Rigid3d> poses = IndexPoses(results);
    const size_t budget = files.empty() ? options.max_points_per_cloud
                                        : std::min(options.max_points_per_cloud,
                                                   options.max_points_total / files.size());
    for (const auto& [dataset, method, path] : files) {
      const std::string relative = "clouds/" + path.filename().string();
      try {
        const ViewCloud cloud = ReadPly(path);
        ReportCloud& entry = summary.clouds.emplace_back();
        entry.file = path;
        clouds.push_back(EmbedCloud(cloud, dataset, method, relative, std::max<size_t>(budget, 1),
                                    poses, &entry));
        cloud_files.push_back(relative);
      } catch (const InputError& e) {
        summary.warnings.push_back(std::string("cloud left out: ") + e.what());
      }
      progress.Advance();
    }
    if (!summary.viewer) clouds.clear();  // nothing could show them

    std::vector<std::string> exports;
    summary.exports = WriteExports(results, dir);
    for (const fs::path& file : summary.exports) {
      exports.push_back("extrinsics/" + file.filename().string());
    }
    const json handeye = LoadHandEye(dir, results, &summary.warnings);
    summary.handeye = !handeye.is_null();
    const std::string html =
        RenderPage(results, clouds, handeye, three_js, why, exports, cloud_files);
    WriteFileAtomically(summary.html, html);
    summary.bytes = html.size();
    summary.markdown = dir / "report.md";
    WriteFileAtomically(summary.markdown, RenderReportMarkdown(results));
    if (summary.bytes > (50u << 20)) {
      summary.warnings.push_back("the page is " + std::to_string(summary.bytes >> 20) +
                                 " MB; lower the points per cloud (--max-points) to lighten it");
    }
    progress.Advance();
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace rgbdcal
