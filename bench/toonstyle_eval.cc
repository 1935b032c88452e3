// toonstyle-eval: the style-translation evaluation of evaluation.md on a
// folder of BVH clips named <prefix>_<content>_<style>_<take>.bvh
// (core/harness/translation_eval.h has the protocol and every metric).
//
// Usage: toonstyle-eval --data DIR [--out DIR] [--quick] [--methods a,b,..]
//          [--ranks 1,2,..] [--table_rank K] [--source_style NAME]
//          [--azimuth DEG] [--elevation DEG] [--absolute_camera]
//          [--max_folds N] [--threads T] [--alpha A] [--beta B] [--gamma G]
//          [--max_iter N] [--pooled_iter N] [--encode_iter N] [--seed S]
// Prints progress to stderr, the table to stdout; writes results.csv,
// per_style.csv, metrics_vs_rank.png and style_bars.png into --out.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/harness/methods.h"
#include "core/harness/report.h"
#include "core/harness/translation_eval.h"
#include "core/store/npy.h"

namespace {

using namespace toonstyle;

constexpr const char* kUsage = R"(usage: toonstyle-eval --data DIR [options]

Leave-one-(style, content)-out evaluation of style translation on a folder of
BVH clips named <prefix>_<content>_<style>_<take>.bvh (evaluation.md).

  --data DIR            folder of labelled BVH clips (required)
  --out DIR             where results.csv, per_style.csv and the PNG plots go
                        (default: eval_out)
  --quick               the CI setting: 14 folds, ranks 4,16, 60 iterations
  --methods LIST        comma-separated (default: all): %s
  --ranks LIST          ranks k of the sweep (default: 1,2,4,8,16,34)
  --table_rank K        rank of the printed table, run on every fold
                        (default 16, or the nearest rank of the sweep)
  --sweep_folds N       the other ranks run on N folds, round-robin over
                        styles (default 14, one per style; 0 = all folds)
  --source_style NAME   style translated from (default: normal; if absent,
                        every other style in turn)
  --azimuth DEG         camera turn about the up axis (default 45)
  --elevation DEG       camera tilt (default 0)
  --absolute_camera     azimuth from the world axes, not from each clip's
                        facing in its first frame
  --max_folds N         keep at most N folds, round-robin over styles (0 = all)
  --threads T           worker threads (default 2)
  --export_clips DIR    also write every loaded clip in template space as
                        DIR/<name>.npy (#frames by 34) plus DIR/index.csv
                        (name, style, content, fps), for Python tools
  --alpha/--beta/--gamma/--max_iter/--pooled_iter/--encode_iter/--seed
                        shared NNSF parameters (defaults: NnsfOptions, except
                        100 iterations each for max/pooled/encode)
)";

std::vector<int> ParseInts(const std::string& s, bool* ok) {
  std::vector<int> out;
  *ok = true;
  for (absl::string_view p : absl::StrSplit(s, ',', absl::SkipEmpty())) {
    int v = 0;
    if (!absl::SimpleAtoi(p, &v)) {
      *ok = false;
      return {};
    }
    out.push_back(v);
  }
  *ok = *ok && !out.empty();
  return out;
}

int Fail(const std::string& msg) {
  std::fprintf(stderr, "toonstyle-eval: %s\n", msg.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir, out_dir = "eval_out", export_dir;
  std::vector<std::string> methods = harness::AllMethodNames();
  std::vector<int> ranks = {1, 2, 4, 8, 16, 34};
  bool ranks_given = false, quick = false;
  int table_rank = 16;
  harness::EvalOptions eo;
  harness::LoadOptions lo;
  lo.camera.azimuth_deg = 45;
  lo.camera.relative_to_facing = true;
  harness::MethodParams params;
  int max_folds = -1, max_iter = -1, pooled_iter = -1, encode_iter = -1, sweep_folds = 14;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    std::string v;
    bool ok = true;
    if (a == "--help" || a == "-h") {
      std::printf(kUsage, absl::StrJoin(harness::AllMethodNames(), ",").c_str());
      return 0;
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--absolute_camera") {
      lo.camera.relative_to_facing = false;
    } else if (!value(&v)) {
      return Fail(absl::StrCat("unknown flag or missing value: ", a, " (see --help)"));
    } else if (a == "--data") {
      data_dir = v;
    } else if (a == "--export_clips") {
      export_dir = v;
    } else if (a == "--out") {
      out_dir = v;
    } else if (a == "--methods") {
      methods = absl::StrSplit(v, ',', absl::SkipEmpty());
    } else if (a == "--ranks") {
      ranks = ParseInts(v, &ok);
      ranks_given = true;
    } else if (a == "--table_rank") {
      ok = absl::SimpleAtoi(v, &table_rank);
    } else if (a == "--source_style") {
      eo.source_style = v;
    } else if (a == "--azimuth") {
      ok = absl::SimpleAtod(v, &lo.camera.azimuth_deg);
    } else if (a == "--elevation") {
      ok = absl::SimpleAtod(v, &lo.camera.elevation_deg);
    } else if (a == "--sweep_folds") {
      ok = absl::SimpleAtoi(v, &sweep_folds) && sweep_folds >= 0;
    } else if (a == "--max_folds") {
      ok = absl::SimpleAtoi(v, &max_folds);
    } else if (a == "--threads") {
      ok = absl::SimpleAtoi(v, &eo.threads);
    } else if (a == "--alpha") {
      ok = absl::SimpleAtod(v, &params.nnsf.alpha);
    } else if (a == "--beta") {
      ok = absl::SimpleAtod(v, &params.nnsf.beta);
    } else if (a == "--gamma") {
      ok = absl::SimpleAtod(v, &params.nnsf.gamma);
    } else if (a == "--max_iter") {
      ok = absl::SimpleAtoi(v, &max_iter);
    } else if (a == "--pooled_iter") {
      ok = absl::SimpleAtoi(v, &pooled_iter);
    } else if (a == "--encode_iter") {
      ok = absl::SimpleAtoi(v, &encode_iter);
    } else if (a == "--seed") {
      uint64_t s = 0;
      ok = absl::SimpleAtoi(v, &s);
      params.nnsf.seed = s;
    } else {
      return Fail(absl::StrCat("unknown flag: ", a, " (see --help)"));
    }
    if (!ok) return Fail(absl::StrCat("bad value for ", a, ": '", v, "'"));
  }
  if (data_dir.empty()) return Fail("--data DIR is required (see --help)");
  if (quick) {
    if (!ranks_given) ranks = {4, 16};
    if (max_folds < 0) max_folds = 14;
    if (max_iter < 0) max_iter = 60;
    if (pooled_iter < 0) pooled_iter = 60;
    if (encode_iter < 0) encode_iter = 60;
  }
  // The evaluation trains ~1,500 models; 100 iterations per stage keep the
  // default run within 15 minutes on 2 cores (README "Style translation").
  if (max_iter < 0) max_iter = 100;
  if (pooled_iter < 0) pooled_iter = 100;
  if (encode_iter < 0) encode_iter = 100;
  if (max_folds >= 0) eo.max_folds = max_folds;
  if (max_iter > 0) params.nnsf.max_iter = max_iter;
  if (pooled_iter > 0) params.nnsf.pooled_iter = pooled_iter;
  if (encode_iter > 0) params.nnsf.encode_iter = encode_iter;
  eo.ranks = ranks;
  eo.sweep_folds = sweep_folds;
  if (std::find(ranks.begin(), ranks.end(), table_rank) == ranks.end()) {
    int best = ranks.front();
    for (int k : ranks) {
      if (std::abs(k - table_rank) < std::abs(best - table_rank)) best = k;
    }
    table_rank = best;
  }
  eo.table_rank = table_rank;
  std::string error;
  if (!params.nnsf.IsValid(&error)) return Fail(error);

  absl::StatusOr<std::vector<harness::MethodSpec>> specs = harness::MakeMethods(methods, params);
  if (!specs.ok()) return Fail(std::string(specs.status().message()));
  for (int k : ranks) {
    if (k < 1 || k > 1000) return Fail(absl::StrCat("--ranks: rank ", k, " outside [1, 1000]"));
  }
  auto log = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
  absl::StatusOr<harness::EvalDataset> data = harness::LoadBvhFolder(data_dir, lo, log);
  if (!data.ok()) return Fail(std::string(data.status().message()));
  for (const auto& w : data->warnings) log(absl::StrCat("warning: ", w));
  if (!export_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(export_dir, ec);
    std::string index = "name,style,content,fps\n";
    for (size_t i = 0; i < data->clips.size(); ++i) {
      const auto& c = data->clips[i];
      if (absl::Status s = store::WriteNpyFile(export_dir + "/" + data->names[i] + ".npy", c.frames);
          !s.ok())
        return Fail(std::string(s.message()));
      if (c.root.size() > 0) {
        if (absl::Status s = store::WriteNpyFile(export_dir + "/" + data->names[i] + ".root.npy", c.root);
            !s.ok())
          return Fail(std::string(s.message()));
      }
      index += absl::StrCat(data->names[i], ",", data->styles[c.style], ",", data->contents[c.content],
                            ",", c.fps, "\n");
    }
    std::ofstream f(export_dir + "/index.csv");
    f << index;
    if (!f.flush()) return Fail(absl::StrCat("cannot write ", export_dir, "/index.csv"));
    log(absl::StrCat("exported ", data->clips.size(), " clips to ", export_dir));
  }
  absl::StatusOr<harness::EvalReport> report = harness::RunTranslationEval(*data, *specs, eo, log);
  if (!report.ok()) return Fail(std::string(report.status().message()));
  std::cout << harness::FormatTable(*report, table_rank);
  std::cout << absl::StrFormat("total %.1f s on %d threads\n", report->seconds, eo.threads);
  if (absl::Status s = harness::WriteReport(*report, table_rank, out_dir); !s.ok())
    return Fail(std::string(s.message()));
  log(absl::StrCat("wrote ", out_dir, "/results.csv, per_style.csv, metrics_vs_rank.png, style_bars.png"));
  return 0;
}
