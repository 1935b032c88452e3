// The style-translation evaluation (LoadBvhFolder + RunTranslationEval, as
// bench/toonstyle_eval.cc runs them) on labelled BVH folders the tests write
// themselves (tests/support/bvh_dataset.h), so it is not tied to Bandai-1's
// rig, frame rate, labels or up axis:
//   (a) the CMU rig (coinciding joints) at 120 fps, Z-up, 3 styles (one
//       "normal") x 3 contents x 2 takes;
//   (b) a four-spine Mixamo-like rig at 60 fps, Y-up, 4 styles (no
//       "normal": every other style is a source) x 2 contents x 1 take;
// and a folder with a corrupt file and a style whose rig has no hands,
// skipped with warnings or, when strict, an error naming the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "core/harness/dataset.h"
#include "core/harness/methods.h"
#include "core/harness/translation_eval.h"
#include "tests/support/bvh_dataset.h"

namespace toonstyle::harness {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::toonstyle::testing::BuiltInStyles;
using ::toonstyle::testing::CmuRig;
using ::toonstyle::testing::FourSpineRig;
using ::toonstyle::testing::Rig;
using ::toonstyle::testing::SyntheticDataset;
using ::toonstyle::testing::WriteSyntheticDataset;

constexpr int kIterations = 30;  // per NNSF stage: enough to run, not to converge
constexpr int kRank = 4;

// A fresh folder under the test temp dir (named with the process id, so
// concurrent runs do not share it), removed again by the destructor.
class TempFolder {
 public:
  explicit TempFolder(const std::string& name)
      : path_(fs::path(::testing::TempDir()) / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  fs::path operator/(const std::string& file) const { return path_ / file; }

 private:
  fs::path path_;
};

// The loader as toonstyle-eval configures it by default.
LoadOptions EvalLoadOptions() {
  LoadOptions options;
  options.camera.azimuth_deg = 45;
  options.camera.relative_to_facing = true;
  return options;
}

std::vector<std::string> Skipped(const EvalDataset& data) {
  std::vector<std::string> out;
  for (const std::string& w : data.warnings) {
    if (w.find("skipped") != std::string::npos) out.push_back(w);
  }
  return out;
}

const MethodResult* Row(const EvalReport& report, const std::string& method) {
  for (const MethodResult& r : report.rows) {
    if (r.method == method) return &r;
  }
  ADD_FAILURE() << "no row " << method;
  return nullptr;
}

// Writes `spec`, loads it, runs copy, mean_offset and nnsf_best and checks
// what holds on any dataset: every file loaded at its rate, no failed
// translation, copy's exact scores, every nnsf_best translation a body on
// the ground, finite errors.
void ExpectEvaluates(const SyntheticDataset& spec, const std::string& folder,
                     const std::string& expected_source, int expected_folds) {
  const TempFolder dir(folder);
  absl::StatusOr<std::vector<std::string>> files = WriteSyntheticDataset(dir.str(), spec);
  ASSERT_TRUE(files.ok()) << files.status();

  absl::StatusOr<EvalDataset> data = LoadBvhFolder(dir.str(), EvalLoadOptions());
  ASSERT_TRUE(data.ok()) << data.status();
  EXPECT_THAT(Skipped(*data), ::testing::IsEmpty());
  ASSERT_EQ(data->clips.size(), files->size());
  EXPECT_EQ(data->styles.size(), spec.styles.size());
  EXPECT_EQ(data->contents.size(), spec.contents.size());
  for (size_t i = 0; i < data->clips.size(); ++i) {
    EXPECT_NEAR(data->clips[i].fps, spec.fps, 1e-6 * spec.fps) << data->names[i];
    EXPECT_NEAR(data->sequences[i].fps, spec.fps, 1e-6 * spec.fps) << data->names[i];
    EXPECT_TRUE(data->clips[i].frames.allFinite()) << data->names[i];
  }

  MethodParams params;
  params.nnsf.max_iter = kIterations;
  params.nnsf.pooled_iter = kIterations;
  params.nnsf.encode_iter = kIterations;
  absl::StatusOr<std::vector<MethodSpec>> methods =
      MakeMethods({"copy", "mean_offset", "nnsf_best"}, params);
  ASSERT_TRUE(methods.ok()) << methods.status();
  EvalOptions options;
  options.ranks = {kRank};
  options.table_rank = kRank;
  options.threads = 2;
  absl::StatusOr<EvalReport> report = RunTranslationEval(*data, *methods, options);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->source_style, expected_source);
  EXPECT_EQ(static_cast<int>(report->folds.size()), expected_folds);

  for (const char* name : {"copy", "mean_offset", "nnsf_best"}) {
    const MethodResult* row = Row(*report, name);
    ASSERT_NE(row, nullptr);
    SCOPED_TRACE(name);
    EXPECT_EQ(row->failures, 0) << (row->notes.empty() ? "" : row->notes.front());
    EXPECT_GT(row->translations, 0);
    EXPECT_TRUE(std::isfinite(row->error)) << row->error;
    EXPECT_TRUE(std::isfinite(row->angle_error)) << row->angle_error;
  }
  const MethodResult* copy = Row(*report, "copy");
  ASSERT_NE(copy, nullptr);
  // The source is one of the classifiers' training clips: style never, content always.
  EXPECT_EQ(copy->sra, 0);
  EXPECT_EQ(copy->cra, 1);
  EXPECT_EQ(copy->sra2, 0);
  EXPECT_EQ(copy->cra2, 1);
  EXPECT_EQ(copy->ratio, 1);
  EXPECT_EQ(copy->gate, 1);
  const MethodResult* best = Row(*report, "nnsf_best");
  ASSERT_NE(best, nullptr);
  EXPECT_EQ(best->gate, 1) << "nnsf_best translations off the gate: "
                           << (best->gate_failures.empty() ? "" : best->gate_failures.front());
  if (spec.takes >= 2) {
    const MethodResult* real = Row(*report, "real");
    ASSERT_NE(real, nullptr);
    EXPECT_TRUE(std::isfinite(real->error))
        << "two takes per cell give the real row a ground truth";
  }
}

TEST(BvhDatasets, CmuRigAt120FpsZUpWithANormalStyleEvaluates) {
  SyntheticDataset spec;
  spec.rig = CmuRig();
  spec.fps = 120;
  spec.z_up = true;
  spec.styles = BuiltInStyles({"normal", "proud", "tired"});
  spec.contents = {"walk", "wave", "squat"};
  spec.takes = 2;
  spec.prefix = "cmu";
  // Sources: the normal clips; folds: the other 2 styles x 3 contents.
  ExpectEvaluates(spec, "toonstyle_bvh_datasets_cmu", "normal", 6);
}

TEST(BvhDatasets, FourSpineRigAt60FpsYUpWithoutANormalStyleEvaluates) {
  SyntheticDataset spec;
  spec.rig = FourSpineRig();
  spec.fps = 60;
  spec.z_up = false;
  spec.styles = BuiltInStyles({"proud", "tired", "happy", "sneaky"});
  spec.contents = {"walk", "squat"};
  spec.takes = 1;
  spec.prefix = "mixamo_set";
  spec.seed = 7;
  // No normal style: every other style is a source; folds: 4 styles x 2 contents.
  ExpectEvaluates(spec, "toonstyle_bvh_datasets_four_spine", "", 8);
}

// The CMU rig without hands: ImportBvh cannot place the wrists.
Rig HandlessRig() {
  Rig rig = CmuRig();
  rig.Remove("LeftHand");
  rig.Remove("RightHand");
  return rig;
}

TEST(BvhDatasets, CorruptFileAndHandlessStyleAreSkippedOrFailWhenStrict) {
  const TempFolder dir("toonstyle_bvh_datasets_bad");
  SyntheticDataset good;
  good.styles = BuiltInStyles({"normal", "proud", "tired"});
  good.contents = {"walk", "squat"};
  ASSERT_TRUE(WriteSyntheticDataset(dir.str(), good).ok());
  SyntheticDataset handless = good;
  handless.rig = HandlessRig();
  handless.styles = BuiltInStyles({"angry"});
  ASSERT_TRUE(WriteSyntheticDataset(dir.str(), handless).ok());
  const std::string corrupt = "synth_walk_proud_002.bvh";
  {
    std::ofstream out(dir / corrupt);
    out << "this is not\na BVH file {\n";
  }

  absl::StatusOr<EvalDataset> data = LoadBvhFolder(dir.str(), EvalLoadOptions());
  ASSERT_TRUE(data.ok()) << data.status();
  EXPECT_EQ(data->styles, (std::vector<std::string>{"normal", "proud", "tired"}));
  EXPECT_EQ(data->clips.size(), 6u);
  const std::vector<std::string> skipped = Skipped(*data);
  EXPECT_THAT(skipped, ::testing::Contains(HasSubstr(corrupt)));
  EXPECT_THAT(skipped, ::testing::Contains(HasSubstr("synth_walk_angry_001.bvh")));
  EXPECT_THAT(skipped, ::testing::Contains(HasSubstr("synth_squat_angry_001.bvh")));
  EXPECT_EQ(skipped.size(), 3u);
  for (const std::string& name : data->names) EXPECT_THAT(name, Not(HasSubstr("angry")));

  LoadOptions strict = EvalLoadOptions();
  strict.strict = true;
  absl::StatusOr<EvalDataset> failed = LoadBvhFolder(dir.str(), strict);
  ASSERT_FALSE(failed.ok());
  // Files load in name order: the handless squat comes first.
  EXPECT_THAT(std::string(failed.status().message()), HasSubstr("synth_squat_angry_001.bvh"));
  EXPECT_THAT(std::string(failed.status().message()), HasSubstr("wrist"));

  fs::remove(dir / "synth_squat_angry_001.bvh");
  fs::remove(dir / "synth_walk_angry_001.bvh");
  failed = LoadBvhFolder(dir.str(), strict);
  ASSERT_FALSE(failed.ok());
  EXPECT_THAT(std::string(failed.status().message()), HasSubstr(corrupt));
}

}  // namespace
}  // namespace toonstyle::harness
