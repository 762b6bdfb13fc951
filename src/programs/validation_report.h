// The Markdown report of `berm_sim validate all` (validation_report.cpp).
#pragma once

#include <string>
#include <vector>

#include "berm_sim/assets/json_line.h"

namespace berm_sim {

/// Writes <dir>/report.md (a table of every figure beside its target and
/// tolerance, the charts, the raw JSON) from the validations' JSON objects
/// (as `berm_sim validate` prints them), and
/// the chart data (coast_down.csv; back_analysis/ is written by the caller)
/// and charts (scripts/validation_charts). `settings` describes the run (a
/// sentence). Returns true when no check failed. Throws AssetError when the
/// folder cannot be written.
bool writeValidationReport(const std::string& dir, const std::vector<Json>& results, const std::string& settings);

}  // namespace berm_sim
