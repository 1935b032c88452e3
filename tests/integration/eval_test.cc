// Integration: `toonstyle-eval --quick` on the real Bandai-1 clips, as CI
// runs it (issue 3). Checks the table's structure, the files it writes, and
// the sanity row that cannot pass by accident: the copy baseline is the
// source itself, a training clip of the classifiers, so it must score SRA 0
// and CRA 1 exactly.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "tests/integration/cluster.h"
#include "tests/support/shared_data.h"

namespace toonstyle::testing {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::map<std::string, std::string>> ReadResults(const fs::path& csv,
                                                                     std::vector<std::string>* header) {
  std::ifstream in(csv);
  std::string line;
  std::map<std::string, std::map<std::string, std::string>> rows;
  if (!std::getline(in, line)) return rows;
  *header = absl::StrSplit(line, ',');
  while (std::getline(in, line)) {
    std::vector<std::string> cells = absl::StrSplit(line, ',');
    if (cells.size() != header->size()) continue;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size(); ++i) row[(*header)[i]] = cells[i];
    rows[row["method"] + "@" + row["rank"]] = row;
  }
  return rows;
}

double Num(const std::map<std::string, std::string>& row, const std::string& key) {
  double v = -1;
  EXPECT_TRUE(absl::SimpleAtod(row.at(key), &v)) << key << " = '" << row.at(key) << "'";
  return v;
}

TEST(EvalQuick, BandaiTableHasEveryMethodAndCopyIsTheSanityRow) {
  const std::string bandai = TOONSTYLE_SHARED_FILE("data/bandai1");
  const fs::path out = fs::temp_directory_path() / ("toonstyle_eval_" + std::to_string(getpid()));
  fs::remove_all(out);
  const CommandResult r =
      RunCommand({TOONSTYLE_EVAL_BIN, "--data", bandai, "--out", out.string(), "--quick"}, {}, 900);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // Progress (folds, eta) and the table, whose header starts "method".
  EXPECT_NE(r.output.find("folds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eta"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("NNSF ran 60/60/60 iterations"), std::string::npos) << r.output;
  std::vector<std::string> lines = absl::StrSplit(r.output, '\n');
  size_t head = 0;
  while (head < lines.size() && lines[head].rfind("method ", 0) != 0) ++head;
  ASSERT_LT(head, lines.size()) << "no table header in:\n" << r.output;
  const std::vector<std::string> table(lines.begin() + head, lines.end());
  for (const char* col : {"method", "error", "ratio", "angle", "aratio", "gate", "SRA2", "CRA2", "top1",
                          "rank", "score", "SRA", "CRA", "hmean", "fd", "rmse", "sep", "train_s", "ms"}) {
    EXPECT_NE(table[0].find(col), std::string::npos) << "table header lacks " << col << ":\n" << r.output;
  }
  for (const char* m : {"copy", "mean_offset", "affine", "bilinear", "nmf", "nnsf_paper",
                        "nnsf_coupled", "nnsf_proximal", "nnsf_aligned", "nnsf_timing",
                        "nnsf_residual", "nnsf_best", "ablation_moments", "real"}) {
    bool found = false;
    for (const auto& line : table) found = found || line.rfind(std::string(m) + " ", 0) == 0;
    EXPECT_TRUE(found) << "no table row for " << m << ":\n" << r.output;
  }

  // Files.
  for (const char* f : {"results.csv", "per_style.csv", "metrics_vs_rank.png", "style_bars.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
    if (fs::exists(out / f)) {
      EXPECT_GT(fs::file_size(out / f), 100u) << f;
    }
  }
  std::vector<std::string> header;
  const auto rows = ReadResults(out / "results.csv", &header);
  ASSERT_FALSE(rows.empty());
  ASSERT_TRUE(rows.count("copy@0")) << "results.csv has no copy row";
  const auto& copy = rows.at("copy@0");
  // On both classifiers, in retrieval and through the gate.
  EXPECT_EQ(Num(copy, "sra"), 0.0);
  EXPECT_EQ(Num(copy, "cra"), 1.0);
  EXPECT_EQ(Num(copy, "sra2"), 0.0);
  EXPECT_EQ(Num(copy, "cra2"), 1.0);
  EXPECT_EQ(Num(copy, "top1"), 0.0);
  EXPECT_EQ(Num(copy, "gate"), 1.0);
  EXPECT_EQ(Num(copy, "score"), 0.0);
  EXPECT_DOUBLE_EQ(Num(copy, "ratio"), 1.0);
  EXPECT_DOUBLE_EQ(Num(copy, "angle_ratio"), 1.0);
  EXPECT_GT(Num(copy, "translations"), 0);
  EXPECT_EQ(Num(copy, "failures"), 0);
  // Every rank of the quick sweep has a row per NNSF method, with metrics in range.
  for (const char* m : {"nnsf_paper", "nnsf_best"}) {
    for (const char* k : {"4", "16"}) {
      const std::string key = std::string(m) + "@" + k;
      ASSERT_TRUE(rows.count(key)) << "results.csv has no row " << key;
      const auto& row = rows.at(key);
      for (const char* metric : {"sra", "cra", "sra2", "cra2", "top1", "gate", "score", "separability"}) {
        EXPECT_GE(Num(row, metric), 0.0) << key << " " << metric;
        EXPECT_LE(Num(row, metric), 1.0) << key << " " << metric;
      }
      EXPECT_GT(Num(row, "error"), 0.0) << key;
      EXPECT_GT(Num(row, "angle_error"), 0.0) << key;
      EXPECT_GT(Num(row, "rmse"), 0.0) << key;
      EXPECT_EQ(Num(row, "failures"), 0) << key;
    }
  }
  // The real held-out clips bound what the classifiers can recognize; they
  // must be recognized far better than chance (15 styles, 16 contents).
  // The project's default is a skeleton on the ground in every translation.
  EXPECT_EQ(Num(rows.at("nnsf_best@16"), "gate"), 1.0);
  EXPECT_EQ(Num(rows.at("nnsf_best@16"), "stretch"), 0.0);
  ASSERT_TRUE(rows.count("real@0"));
  EXPECT_GT(Num(rows.at("real@0"), "sra"), 0.3);
  EXPECT_GT(Num(rows.at("real@0"), "cra"), 0.3);
  EXPECT_GT(Num(rows.at("real@0"), "cra2"), 0.3);
  fs::remove_all(out);
}

// --export_translations: one .npy per translation (template space, 34
// columns) with its root, and an index naming method, clips and styles.
TEST(EvalQuick, ExportWritesEveryTranslationWithAnIndex) {
  const std::string bandai = TOONSTYLE_SHARED_FILE("data/bandai1");
  const fs::path out = fs::temp_directory_path() / ("toonstyle_eval_export_" + std::to_string(getpid()));
  fs::remove_all(out);
  const CommandResult r = RunCommand({TOONSTYLE_EVAL_BIN, "--data", bandai, "--out", (out / "report").string(),
                                      "--quick", "--methods", "copy,nnsf_best", "--max_folds", "3",
                                      "--ranks", "4", "--export_translations", (out / "tr").string()},
                                     {}, 600);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream index(out / "tr" / "index.csv");
  std::string line;
  ASSERT_TRUE(std::getline(index, line));
  EXPECT_EQ(line, "method,rank,file,source,source_style,target_style,content,held_out,fps,gate");
  int rows = 0;
  std::map<std::string, int> per_method;
  while (std::getline(index, line)) {
    const std::vector<std::string> cells = absl::StrSplit(line, ',');
    ASSERT_EQ(cells.size(), 10u) << line;
    ++rows;
    ++per_method[cells[0]];
    const fs::path npy = out / "tr" / cells[2];
    ASSERT_TRUE(fs::exists(npy)) << npy;
    fs::path root = npy;
    root.replace_extension(".root.npy");
    EXPECT_TRUE(fs::exists(root)) << root;
    // The .npy header names the shape (#frames, 34).
    std::ifstream f(npy, std::ios::binary);
    std::string head(128, '\0');
    f.read(head.data(), 128);
    EXPECT_NE(head.find(", 34)"), std::string::npos) << head;
    EXPECT_EQ(cells[4], "normal") << line;
    EXPECT_NE(cells[5], "normal") << line;
    EXPECT_FALSE(cells[7].empty()) << line;
  }
  EXPECT_EQ(per_method["copy"], per_method["nnsf_best"]);
  EXPECT_GE(rows, 6);
  fs::remove_all(out);
}

TEST(EvalQuick, BadInputIsAClearError) {
  const fs::path out = fs::temp_directory_path() / ("toonstyle_eval_bad_" + std::to_string(getpid()));
  CommandResult r = RunCommand({TOONSTYLE_EVAL_BIN, "--data", "/nonexistent/folder", "--out", out.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("/nonexistent/folder"), std::string::npos) << r.output;
  r = RunCommand({TOONSTYLE_EVAL_BIN, "--data", "/tmp", "--methods", "copy,warp_drive"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("warp_drive"), std::string::npos) << r.output;
  r = RunCommand({TOONSTYLE_EVAL_BIN, "--ranks", "0,x", "--data", "/tmp"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--ranks"), std::string::npos) << r.output;
  r = RunCommand({TOONSTYLE_EVAL_BIN});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--data"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace toonstyle::testing
