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
      "%-18s %3s %7s %6s %6s %6s %5s | %5s %5s %5s %5s %6s | %5s %5s %5s | %7s %7s %5s %7s %7s %5s\n",
      "method", "k", "error", "ratio", "angle", "aratio", "gate", "SRA2", "CRA2", "top1", "rank",
      "score", "SRA", "CRA", "hmean", "fd", "rmse", "sep", "train_s", "ms", "n");
  for (const MethodResult& r : report.rows) {
    if (r.rank != 0 && r.rank != rank) continue;
    out += absl::StrFormat(
        "%-18s %3s %7s %6s %6s %6s %5s | %5s %5s %5s %5s %6s | %5s %5s %5s | %7s %7s %5s %7s %7s %5d%s\n",
        r.method, r.rank > 0 ? absl::StrCat(r.rank) : "-", Num(r.error, "%.4f"), Num(r.ratio),
        Num(r.angle_error, "%.2f"), Num(r.angle_ratio), Num(r.gate, "%.2f"), Num(r.sra2, "%.2f"),
        Num(r.cra2, "%.2f"), Num(r.top1, "%.2f"), Num(r.mean_rank, "%.1f"), Num(r.score),
        Num(r.sra, "%.2f"), Num(r.cra, "%.2f"), Num(r.hmean, "%.2f"), Num(r.fd, "%.1f"),
        Num(r.rmse, "%.4f"), Num(r.separability, "%.2f"), Num(r.train_s, "%.2f"),
        Num(r.translate_ms, "%.1f"), r.translations,
        r.failures > 0 ? absl::StrCat("  (", r.failures, " failed)") : "");
  }
  out += absl::StrFormat(
      "%d folds, source style %s; raw postures: separability %.3f.%s%s\n"
      "error = DTW per-joint error to the held-out clips (template units, standing height 1), ratio = / copy's; "
      "angle = bone-angle error in degrees, aratio = / copy's; gate = share passing the plausibility gate "
      "(bones <= 1.02x, foot skating, ground drift, against the source); SRA2/CRA2 = classifier on dynamics "
      "features; top1/rank = retrieval of the target style by bone-angle DTW among the real clips of the "
      "content; score = hmean(mean(SRA2, top1), CRA2); SRA/CRA/hmean = classifier on posture statistics "
      "(gated too); fd = Frechet distance to the target style's real clips; real = the held-out clips "
      "(error/angle/top1: one take against the other where a cell has two).\n",
      report.folds.size(), report.source_style.empty() ? "each other" : report.source_style,
      report.raw_separability, report.settings.empty() ? "" : " ", report.settings);
  return out;
}

std::string ResultsCsv(const EvalReport& report) {
  std::string out =
      "method,rank,rmse,separability,error,ratio,angle_error,angle_ratio,ground_truth,gate,stretch,"
      "skating,drift,sra2,cra2,top1,mean_rank,retrieved,style_score,content_score,score,sra,cra,hmean,"
      "fd,train_s,translate_ms,translations,failures,folds\n";
  for (const MethodResult& r : report.rows) {
    out += absl::StrCat(r.method, ",", r.rank, ",", CsvNum(r.rmse), ",", CsvNum(r.separability), ",",
                        CsvNum(r.error), ",", CsvNum(r.ratio), ",", CsvNum(r.angle_error), ",",
                        CsvNum(r.angle_ratio), ",", r.ground_truth, ",", CsvNum(r.gate), ",",
                        CsvNum(r.stretch), ",", CsvNum(r.skating), ",", CsvNum(r.drift), ",");
    absl::StrAppend(&out, CsvNum(r.sra2), ",", CsvNum(r.cra2), ",", CsvNum(r.top1), ",",
                    CsvNum(r.mean_rank), ",", r.retrieved, ",", CsvNum(r.style_score), ",",
                    CsvNum(r.content_score), ",", CsvNum(r.score), ",", CsvNum(r.sra), ",",
                    CsvNum(r.cra), ",", CsvNum(r.hmean), ",", CsvNum(r.fd), ",", CsvNum(r.train_s),
                    ",", CsvNum(r.translate_ms), ",", r.translations, ",", r.failures, ",", r.folds,
                    "\n");
  }
  return out;
}

std::string PerStyleCsv(const EvalReport& report) {
  std::string out = "method,rank,style,sra,cra,sra2,cra2,top1\n";
  for (const MethodResult& r : report.rows) {
    for (size_t s = 0; s < r.sra_by_style.size() && s < report.styles.size(); ++s) {
      if (!std::isfinite(r.sra_by_style[s])) continue;
      out += absl::StrCat(r.method, ",", r.rank, ",", report.styles[s], ",", CsvNum(r.sra_by_style[s]),
                          ",", CsvNum(r.cra_by_style[s]), ",", CsvNum(r.sra2_by_style[s]), ",",
                          CsvNum(r.cra2_by_style[s]), ",", CsvNum(r.top1_by_style[s]), "\n");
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
  const Metric metrics[] = {{"score (combined, gated)", &MethodResult::score},
                            {"plausibility gate pass", &MethodResult::gate},
                            {"SRA2 (dynamics classifier)", &MethodResult::sra2},
                            {"CRA2 (dynamics classifier)", &MethodResult::cra2},
                            {"retrieval top-1", &MethodResult::top1},
                            {"error ratio to copy", &MethodResult::ratio},
                            {"bone-angle error ratio to copy", &MethodResult::angle_ratio},
                            {"hmean(SRA, CRA)", &MethodResult::hmean},
                            {"training RMSE", &MethodResult::rmse},
                            {"class separability", &MethodResult::separability}};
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
    charts[c].title = absl::StrCat(c == 0 ? "SRA2 (dynamics classifier)" : "retrieval top-1",
                                   " by target style (k = ", table_rank, ")");
    charts[c].y_label = c == 0 ? "SRA2" : "top-1";
    charts[c].y_min = 0;
    charts[c].y_max = 1;
    for (int s : style_idx) charts[c].categories.push_back(report.styles[s]);
    for (const MethodResult& r : report.rows) {
      if (r.rank != 0 && r.rank != table_rank) continue;
      plot::Series s;
      s.name = r.method;
      for (int si : style_idx) s.y.push_back(c == 0 ? r.sra2_by_style[si] : r.top1_by_style[si]);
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
