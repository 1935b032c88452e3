// toonstyle-eval: the style-translation evaluation of evaluation.md on a
// folder of BVH clips named <prefix>_<content>_<style>_<take>.bvh
// (core/harness/translation_eval.h has the protocol and every judge).
// Prints progress to stderr, the table to stdout; writes results.csv,
// per_style.csv, metrics_vs_rank.png and style_bars.png into --out.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/harness/export.h"
#include "core/harness/methods.h"
#include "core/harness/report.h"
#include "core/harness/translation_eval.h"

ABSL_FLAG(std::string, data, "", "folder of labelled BVH clips (required)");
ABSL_FLAG(std::string, out, "eval_out", "where results.csv, per_style.csv and the PNG plots go");
ABSL_FLAG(bool, quick, false, "the CI setting: 14 folds, ranks 4,16, 60 iterations per NNSF stage");
ABSL_FLAG(std::string, methods, "", "comma-separated methods (default: all)");
ABSL_FLAG(std::string, ranks, "", "ranks k of the sweep (default 1,2,4,8,16,34; --quick 4,16)");
ABSL_FLAG(int, table_rank, 16, "rank of the printed table, run on every fold (or the nearest rank of the sweep)");
ABSL_FLAG(int, sweep_folds, 14, "the other ranks run on this many folds, round-robin over styles (0 = all)");
ABSL_FLAG(std::string, source_style, "normal", "style translated from (absent: every other style in turn)");
ABSL_FLAG(double, azimuth, 45, "camera turn about the up axis, degrees");
ABSL_FLAG(double, elevation, 0, "camera tilt, degrees");
ABSL_FLAG(bool, absolute_camera, false, "azimuth from the world axes, not from each clip's facing in frame 0");
ABSL_FLAG(int, max_folds, -1, "keep at most N folds, round-robin over styles (0 = all; --quick 14)");
ABSL_FLAG(int, threads, 2, "worker threads");
ABSL_FLAG(bool, strict, false, "fail on a file or style that cannot be imported instead of skipping it");
ABSL_FLAG(std::string, export_clips, "", "also write every loaded clip (template space) as DIR/<name>.npy + index.csv");
ABSL_FLAG(std::string, export_translations, "",
          "also write every translation of every method as DIR/<method>/<source>__<style>.npy + index.csv");
ABSL_FLAG(double, alpha, -1, "NNSF sparsity weight (default: NnsfOptions)");
ABSL_FLAG(double, beta, -1, "NNSF class-term weight (default: NnsfOptions)");
ABSL_FLAG(double, gamma, -1, "NNSF proximity weight (default: NnsfOptions)");
ABSL_FLAG(int, max_iter, -1, "NNSF iterations per character stage (default 100; --quick 60)");
ABSL_FLAG(int, pooled_iter, -1, "NNSF pooled iterations (default 100; --quick 60)");
ABSL_FLAG(int, encode_iter, -1, "NNSF encoding iterations (default 100; --quick 60)");
ABSL_FLAG(int64_t, seed, 42, "NNSF seed");

namespace {

using namespace toonstyle;

constexpr const char* kUsage = R"(usage: toonstyle-eval --data DIR [options]

Leave-one-(style, content)-out evaluation of style translation on a folder of
BVH clips named <prefix>_<content>_<style>_<take>.bvh (evaluation.md).

  --data DIR              folder of labelled BVH clips (required)
  --out DIR               results.csv, per_style.csv, metrics_vs_rank.png,
                          style_bars.png (default eval_out)
  --quick                 the CI setting: 14 folds, ranks 4,16, 60 iterations
  --methods LIST          comma-separated (default: all): %s,
                          or nnsf:<mode>+<option>... (core/harness/methods.h)
  --ranks LIST            ranks k of the sweep (default 1,2,4,8,16,34)
  --table_rank K          rank of the printed table, run on every fold
                          (default 16, or the nearest rank of the sweep)
  --sweep_folds N         the other ranks run on N folds, round-robin over
                          styles (default 14; 0 = all folds)
  --source_style NAME     style translated from (default normal; if absent,
                          every other style in turn)
  --azimuth DEG           camera turn about the up axis (default 45)
  --elevation DEG         camera tilt (default 0)
  --absolute_camera       azimuth from the world axes, not from each clip's
                          facing in its first frame
  --max_folds N           keep at most N folds, round-robin over styles
  --threads T             worker threads (default 2)
  --strict                fail on a file or style that cannot be imported
                          (default: report it and skip it)
  --export_clips DIR      also write every loaded clip in template space as
                          DIR/<name>.npy (+ .root.npy) and DIR/index.csv
  --export_translations DIR
                          also write every translation of every method as
                          DIR/<method>[_k<rank>]/<source>__<style>.npy (+ .root.npy)
                          and DIR/index.csv (method, rank, file, source,
                          styles, content, held-out clips, fps, gate)
  --alpha/--beta/--gamma/--max_iter/--pooled_iter/--encode_iter/--seed
                          shared NNSF parameters (defaults: NnsfOptions, except
                          100 iterations each for max/pooled/encode; the
                          table's settings line says what ran)
)";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "toonstyle-eval: %s\n", msg.c_str());
  return 2;
}

bool ParseInts(const std::string& s, std::vector<int>* out) {
  out->clear();
  for (absl::string_view p : absl::StrSplit(s, ',', absl::SkipEmpty())) {
    int v = 0;
    if (!absl::SimpleAtoi(p, &v)) return false;
    out->push_back(v);
  }
  return !out->empty();
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "--helpfull") {
      std::printf(kUsage, absl::StrJoin(harness::AllMethodNames(), ",").c_str());
      return 0;
    }
  }
  absl::ParseCommandLine(argc, argv);
  const std::string data_dir = absl::GetFlag(FLAGS_data);
  if (data_dir.empty()) return Fail("--data DIR is required (see --help)");
  const bool quick = absl::GetFlag(FLAGS_quick);
  std::vector<int> ranks = quick ? std::vector<int>{4, 16} : std::vector<int>{1, 2, 4, 8, 16, 34};
  if (!absl::GetFlag(FLAGS_ranks).empty() && !ParseInts(absl::GetFlag(FLAGS_ranks), &ranks))
    return Fail(absl::StrCat("--ranks: '", absl::GetFlag(FLAGS_ranks), "' is not a list of integers"));
  for (int k : ranks) {
    if (k < 1 || k > 1000) return Fail(absl::StrCat("--ranks: rank ", k, " outside [1, 1000]"));
  }
  std::vector<std::string> methods = harness::AllMethodNames();
  if (!absl::GetFlag(FLAGS_methods).empty())
    methods = absl::StrSplit(absl::GetFlag(FLAGS_methods), ',', absl::SkipEmpty());

  harness::LoadOptions lo;
  lo.camera.azimuth_deg = absl::GetFlag(FLAGS_azimuth);
  lo.camera.elevation_deg = absl::GetFlag(FLAGS_elevation);
  lo.camera.relative_to_facing = !absl::GetFlag(FLAGS_absolute_camera);
  lo.strict = absl::GetFlag(FLAGS_strict);

  harness::MethodParams params;
  auto set_if = [](double v, double* field) {
    if (v >= 0) *field = v;
  };
  set_if(absl::GetFlag(FLAGS_alpha), &params.nnsf.alpha);
  set_if(absl::GetFlag(FLAGS_beta), &params.nnsf.beta);
  set_if(absl::GetFlag(FLAGS_gamma), &params.nnsf.gamma);
  // The evaluation trains ~2,000 models; 100 iterations per stage keep the
  // default run within the budget on 2 cores (README "Style translation").
  auto iters = [quick](int v) { return v > 0 ? v : quick ? 60 : 100; };
  params.nnsf.max_iter = iters(absl::GetFlag(FLAGS_max_iter));
  params.nnsf.pooled_iter = iters(absl::GetFlag(FLAGS_pooled_iter));
  params.nnsf.encode_iter = iters(absl::GetFlag(FLAGS_encode_iter));
  params.nnsf.seed = static_cast<uint64_t>(absl::GetFlag(FLAGS_seed));
  std::string error;
  if (!params.nnsf.IsValid(&error)) return Fail(error);

  harness::EvalOptions eo;
  eo.ranks = ranks;
  eo.threads = absl::GetFlag(FLAGS_threads);
  eo.source_style = absl::GetFlag(FLAGS_source_style);
  eo.sweep_folds = absl::GetFlag(FLAGS_sweep_folds);
  const int max_folds = absl::GetFlag(FLAGS_max_folds);
  eo.max_folds = max_folds >= 0 ? max_folds : quick ? 14 : 0;
  int table_rank = absl::GetFlag(FLAGS_table_rank);
  if (std::find(ranks.begin(), ranks.end(), table_rank) == ranks.end()) {
    int best = ranks.front();
    for (int k : ranks) {
      if (std::abs(k - table_rank) < std::abs(best - table_rank)) best = k;
    }
    table_rank = best;
  }
  eo.table_rank = table_rank;

  absl::StatusOr<std::vector<harness::MethodSpec>> specs = harness::MakeMethods(methods, params);
  if (!specs.ok()) return Fail(std::string(specs.status().message()));
  auto log = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
  absl::StatusOr<harness::EvalDataset> data = harness::LoadBvhFolder(data_dir, lo, log);
  if (!data.ok()) return Fail(std::string(data.status().message()));
  for (const auto& w : data->warnings) log(absl::StrCat("warning: ", w));
  if (const std::string dir = absl::GetFlag(FLAGS_export_clips); !dir.empty()) {
    if (absl::Status s = harness::ExportClips(dir, *data); !s.ok()) return Fail(std::string(s.message()));
    log(absl::StrCat("exported ", data->clips.size(), " clips to ", dir));
  }
  std::unique_ptr<harness::TranslationExporter> exporter;
  if (const std::string dir = absl::GetFlag(FLAGS_export_translations); !dir.empty()) {
    absl::StatusOr<std::unique_ptr<harness::TranslationExporter>> e =
        harness::TranslationExporter::Create(dir, *data);
    if (!e.ok()) return Fail(std::string(e.status().message()));
    exporter = *std::move(e);
    eo.sink = [&exporter](const harness::TranslationRecord& r) { return exporter->Write(r); };
  }
  absl::StatusOr<harness::EvalReport> report = harness::RunTranslationEval(*data, *specs, eo, log);
  if (!report.ok()) return Fail(std::string(report.status().message()));
  report->settings = absl::StrFormat(
      "NNSF ran %d/%d/%d iterations (per character/pooled/encode; the model service's defaults are "
      "300/200/200), seed %d; %d clips loaded, %d skipped.",
      params.nnsf.max_iter, params.nnsf.pooled_iter, params.nnsf.encode_iter, params.nnsf.seed,
      data->clips.size(), data->warnings.size());
  std::cout << harness::FormatTable(*report, table_rank);
  std::cout << absl::StrFormat("total %.1f s on %d threads\n", report->seconds, eo.threads);
  if (exporter) {
    absl::StatusOr<int> n = exporter->Finish();
    if (!n.ok()) return Fail(std::string(n.status().message()));
    log(absl::StrCat("exported ", *n, " translations to ", absl::GetFlag(FLAGS_export_translations)));
  }
  if (absl::Status s = harness::WriteReport(*report, table_rank, absl::GetFlag(FLAGS_out)); !s.ok())
    return Fail(std::string(s.message()));
  log(absl::StrCat("wrote ", absl::GetFlag(FLAGS_out), "/results.csv, per_style.csv, metrics_vs_rank.png, style_bars.png"));
  return 0;
}
