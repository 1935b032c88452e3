// Table, CSV and plots of an EvalReport (report.h).
#include "core/harness/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/plot/plot.h"

namespace toonstyle::harness {
namespace {

std::string Num(double v, const char* fmt = "%.3f") {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string CsvNum(double v) { return std::isfinite(v) ? absl::StrFormat("%.6g", v) : ""; }

absl::Status WriteFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return absl::UnavailableError(absl::StrCat("cannot write '", tmp, "'"));
    f << text;
    if (!f.flush()) return absl::UnavailableError(absl::StrCat("writing '", tmp, "' failed"));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("renaming to '", path, "': ", ec.message()));
  return absl::OkStatus();
}

}  // namespace

std::string FormatTable(const EvalReport& report, int rank) {
  std::string out = absl::StrFormat(
      "%-16s %4s %8s %6s %8s %6s %6s %6s %6s %8s %8s %9s %5s\n", "method", "k", "rmse", "sep",
      "error", "ratio", "SRA", "CRA", "hmean", "fd", "train_s", "transl_ms", "n");
  for (const MethodResult& r : report.rows) {
    if (r.rank != 0 && r.rank != rank) continue;
    out += absl::StrFormat("%-16s %4s %8s %6s %8s %6s %6s %6s %6s %8s %8s %9s %5d%s\n", r.method,
                           r.rank > 0 ? absl::StrCat(r.rank) : "-", Num(r.rmse, "%.4f"),
                           Num(r.separability), Num(r.error, "%.4f"), Num(r.ratio), Num(r.sra),
                           Num(r.cra), Num(r.hmean), Num(r.fd, "%.2f"), Num(r.train_s, "%.2f"),
                           Num(r.translate_ms, "%.1f"), r.translations,
                           r.failures > 0 ? absl::StrCat("  (", r.failures, " failed)") : "");
  }
  out += absl::StrFormat(
      "raw postures: separability %.3f. %d folds, source style %s. rmse/error in template units "
      "(standing height 1); sep = grouped 10-fold 1-NN motion-class accuracy of the codes; "
      "ratio = error / copy's; hmean = harmonic mean of SRA and CRA; real = the held-out clips.\n",
      report.raw_separability, report.folds.size(),
      report.source_style.empty() ? "each other" : report.source_style);
  return out;
}

std::string ResultsCsv(const EvalReport& report) {
  std::string out =
      "method,rank,rmse,separability,error,ratio,sra,cra,hmean,fd,train_s,translate_ms,"
      "translations,failures,folds\n";
  for (const MethodResult& r : report.rows) {
    out += absl::StrCat(r.method, ",", r.rank, ",", CsvNum(r.rmse), ",", CsvNum(r.separability), ",",
                        CsvNum(r.error), ",", CsvNum(r.ratio), ",", CsvNum(r.sra), ",", CsvNum(r.cra),
                        ",", CsvNum(r.hmean), ",", CsvNum(r.fd), ",", CsvNum(r.train_s), ",",
                        CsvNum(r.translate_ms), ",", r.translations, ",", r.failures, ",", r.folds, "\n");
  }
  return out;
}

std::string PerStyleCsv(const EvalReport& report) {
  std::string out = "method,rank,style,sra,cra\n";
  for (const MethodResult& r : report.rows) {
    for (size_t s = 0; s < r.sra_by_style.size() && s < report.styles.size(); ++s) {
      if (!std::isfinite(r.sra_by_style[s])) continue;
      out += absl::StrCat(r.method, ",", r.rank, ",", report.styles[s], ",", CsvNum(r.sra_by_style[s]),
                          ",", CsvNum(r.cra_by_style[s]), "\n");
    }
  }
  return out;
}

absl::Status WriteReport(const EvalReport& report, int table_rank, const std::string& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("creating '", out_dir, "': ", ec.message()));
  const std::string dir = out_dir + "/";
  if (absl::Status s = WriteFile(dir + "results.csv", ResultsCsv(report)); !s.ok()) return s;
  if (absl::Status s = WriteFile(dir + "per_style.csv", PerStyleCsv(report)); !s.ok()) return s;

  // Metrics against rank.
  std::set<int> ranks;
  for (const MethodResult& r : report.rows) {
    if (r.rank > 0) ranks.insert(r.rank);
  }
  struct Metric {
    const char* title;
    double MethodResult::*field;
  };
  const Metric metrics[] = {{"SRA", &MethodResult::sra},
                            {"CRA", &MethodResult::cra},
                            {"hmean(SRA, CRA)", &MethodResult::hmean},
                            {"error ratio to copy", &MethodResult::ratio},
                            {"Frechet distance", &MethodResult::fd},
                            {"training RMSE", &MethodResult::rmse},
                            {"class separability", &MethodResult::separability},
                            {"train seconds", &MethodResult::train_s}};
  std::vector<plot::LinePlot> panels;
  std::vector<std::string> names;
  for (const MethodResult& r : report.rows) {
    if (r.method != "real" && std::find(names.begin(), names.end(), r.method) == names.end())
      names.push_back(r.method);
  }
  if (!ranks.empty()) {
    for (const Metric& m : metrics) {
      plot::LinePlot p;
      p.title = m.title;
      p.x_label = "rank k";
      p.y_label = m.title;
      for (const std::string& n : names) {
        plot::Series s;
        s.name = n;
        for (const MethodResult& r : report.rows) {
          if (r.method != n) continue;
          if (r.rank == 0) {
            s.x = {static_cast<double>(*ranks.begin()), static_cast<double>(*ranks.rbegin())};
            s.y = {r.*(m.field), r.*(m.field)};
            break;
          }
          s.x.push_back(r.rank);
          s.y.push_back(r.*(m.field));
        }
        // Series without a value stay (empty) so every method keeps one
        // colour across panels.
        if (s.x.empty()) {
          s.x = {static_cast<double>(*ranks.begin())};
          s.y = {std::numeric_limits<double>::quiet_NaN()};
        }
        p.series.push_back(std::move(s));
      }
      bool any = false;
      for (const auto& ser : p.series) {
        for (double y : ser.y) any = any || std::isfinite(y);
      }
      if (any) panels.push_back(std::move(p));
    }
    absl::StatusOr<cv::Mat> grid = plot::RenderGrid(panels, 2, {900, 520});
    if (!grid.ok()) return grid.status();
    if (absl::Status s = plot::WritePng(*grid, dir + "metrics_vs_rank.png"); !s.ok()) return s;
  }

  // Per-style bars at the table rank.
  std::vector<plot::BarChart> charts(2);
  std::vector<int> style_idx;
  for (size_t s = 0; s < report.styles.size(); ++s) {
    bool has = false;
    for (const Fold& f : report.folds) has = has || f.style == static_cast<int>(s);
    if (has) style_idx.push_back(static_cast<int>(s));
  }
  for (int c = 0; c < 2; ++c) {
    charts[c].title = absl::StrCat(c == 0 ? "SRA" : "CRA", " by target style (k = ", table_rank, ")");
    charts[c].y_label = c == 0 ? "SRA" : "CRA";
    charts[c].y_min = 0;
    charts[c].y_max = 1;
    for (int s : style_idx) charts[c].categories.push_back(report.styles[s]);
    for (const MethodResult& r : report.rows) {
      if (r.rank != 0 && r.rank != table_rank) continue;
      plot::Series s;
      s.name = r.method;
      for (int si : style_idx) s.y.push_back(c == 0 ? r.sra_by_style[si] : r.cra_by_style[si]);
      charts[c].series.push_back(std::move(s));
    }
  }
  if (!style_idx.empty() && !charts[0].series.empty()) {
    absl::StatusOr<cv::Mat> a = plot::RenderBarChart(charts[0], {1400, 560});
    if (!a.ok()) return a.status();
    absl::StatusOr<cv::Mat> b = plot::RenderBarChart(charts[1], {1400, 560});
    if (!b.ok()) return b.status();
    cv::Mat both;
    cv::vconcat(*a, *b, both);
    if (absl::Status s = plot::WritePng(both, dir + "style_bars.png"); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::harness
