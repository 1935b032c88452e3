// Writing an EvalReport (translation_eval.h): the text table, CSV files and
// PNG plots of the style-translation evaluation.
//
// Files under the output folder:
//   results.csv       one row per (method, rank): every metric
//   per_style.csv     SRA, CRA, SRA2, CRA2 and top-1 per (method, rank,
//                     target style)
//   metrics_vs_rank.png  one panel per metric against rank (the paper's
//                     Fig. 7 axis); rank-independent methods are flat lines
//   style_bars.png    per target style SRA2 and retrieval top-1 of every
//                     method at the table rank, beside the real held-out clips
// Thread-safety: pure functions over the report.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "core/harness/translation_eval.h"

namespace toonstyle::harness {

// The table of rows at `rank` (plus the rank-independent ones and "real"),
// aligned columns, one line per row, with a header and a legend line.
std::string FormatTable(const EvalReport& report, int rank);

// CSV text of results.csv / per_style.csv.
std::string ResultsCsv(const EvalReport& report);
std::string PerStyleCsv(const EvalReport& report);

// Writes results.csv, per_style.csv and the two PNG plots into out_dir
// (created if missing). Errors name the file that could not be written.
absl::Status WriteReport(const EvalReport& report, int table_rank, const std::string& out_dir);

}  // namespace toonstyle::harness
