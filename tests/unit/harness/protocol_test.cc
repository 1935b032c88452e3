// The evaluation protocol's pieces on small synthetic datasets: folds,
// thinning, the method registry and a whole run whose answers are known.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/harness/methods.h"
#include "core/harness/report.h"
#include "core/harness/translation_eval.h"

namespace toonstyle::harness {
namespace {

using ::testing::HasSubstr;

// styles: a, b, normal (sorted: a=0, b=1, normal=2); contents 0..2. Each
// clip is a still pose whose coordinates encode style and content plus a
// small sinusoid, so descriptors separate both labels.
EvalDataset MakeData(bool with_normal, int contents = 3, int takes = 1) {
  EvalDataset d;
  d.styles = with_normal ? std::vector<std::string>{"a", "b", "normal"}
                         : std::vector<std::string>{"a", "b", "c"};
  for (int m = 0; m < contents; ++m) d.contents.push_back("m" + std::to_string(m));
  for (int s = 0; s < 3; ++s) {
    for (int m = 0; m < contents; ++m) {
      for (int t = 0; t < takes; ++t) {
        LabeledClip c;
        const int n = 40 + 5 * m;
        c.frames.resize(n, kClipColumns);
        for (int f = 0; f < n; ++f) {
          for (int j = 0; j < kClipColumns; ++j) {
            c.frames(f, j) = 0.1 * s * ((j % 3) == 0) + 0.1 * m * ((j % 3) == 1) +
                             0.02 * std::sin(0.3 * f * (1 + m) + j + t);
          }
        }
        c.style = s;
        c.content = m;
        c.fps = 30;
        d.clips.push_back(c);
        d.names.push_back(d.styles[s] + "_" + d.contents[m] + "_" + std::to_string(t));
      }
    }
  }
  return d;
}

TEST(MakeFolds, SourceStyleNormalGivesOneFoldPerOtherCell) {
  const EvalDataset d = MakeData(true);
  std::string used;
  const std::vector<Fold> folds = MakeFolds(d, EvalOptions{}, &used);
  EXPECT_EQ(used, "normal");
  ASSERT_EQ(folds.size(), 6u);  // styles a, b x 3 contents
  for (const Fold& f : folds) {
    EXPECT_NE(f.style, 2);
    ASSERT_EQ(f.sources.size(), 1u);
    EXPECT_EQ(d.clips[f.sources[0]].style, 2);
    EXPECT_EQ(d.clips[f.sources[0]].content, f.content);
    ASSERT_EQ(f.held_out.size(), 1u);
    EXPECT_EQ(d.clips[f.held_out[0]].style, f.style);
  }
}

TEST(MakeFolds, WithoutTheSourceStyleEveryOtherStyleIsASource) {
  const EvalDataset d = MakeData(false);
  std::string used = "x";
  const std::vector<Fold> folds = MakeFolds(d, EvalOptions{}, &used);
  EXPECT_EQ(used, "");
  ASSERT_EQ(folds.size(), 9u);
  for (const Fold& f : folds) {
    EXPECT_EQ(f.sources.size(), 2u);
    for (int s : f.sources) EXPECT_NE(d.clips[s].style, f.style);
  }
}

TEST(ThinFolds, RoundRobinKeepsEveryStyle) {
  const EvalDataset d = MakeData(false);
  const std::vector<Fold> folds = MakeFolds(d, EvalOptions{}, nullptr);
  const std::vector<int> kept = ThinFolds(folds, 3, 3);
  ASSERT_EQ(kept.size(), 3u);
  std::set<int> styles, contents;
  for (int i : kept) {
    styles.insert(folds[i].style);
    contents.insert(folds[i].content);
  }
  EXPECT_EQ(styles.size(), 3u);
  EXPECT_EQ(contents.size(), 3u);  // each style starts at a different content
  EXPECT_EQ(ThinFolds(folds, 3, 0).size(), folds.size());
}

TEST(Methods, RegistryKnowsEveryNameAndRejectsOthers) {
  absl::StatusOr<std::vector<MethodSpec>> all = MakeMethods(AllMethodNames(), {});
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(all->size(), AllMethodNames().size());
  absl::StatusOr<std::vector<MethodSpec>> bad = MakeMethods({"copy", "warp"}, {});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("warp"));
  absl::StatusOr<nnsf::NnsfOptions> o =
      NnsfOptionsFor("nnsf:aligned+residual_moments+smooth=0.5+timing", {});
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->mode, "aligned");
  EXPECT_EQ(o->transfer, "residual_moments");
  EXPECT_TRUE(o->timing);
  EXPECT_DOUBLE_EQ(o->smooth_seconds, 0.5);
  EXPECT_FALSE(NnsfOptionsFor("nnsf:aligned+warp", {}).ok());
  EXPECT_FALSE(NnsfOptionsFor("nnsf:nonsense", {}).ok());
}

TEST(RunTranslationEval, CopyIsSanityRowAndMeanOffsetRecoversAdditiveStyle) {
  const EvalDataset d = MakeData(true, 4, 2);
  absl::StatusOr<std::vector<MethodSpec>> methods =
      MakeMethods({"copy", "mean_offset", "nnsf_best"}, {});
  ASSERT_TRUE(methods.ok());
  EvalOptions o;
  o.ranks = {4};
  o.table_rank = 4;
  o.threads = 2;
  o.separability_folds = 2;
  absl::StatusOr<EvalReport> r = RunTranslationEval(d, *methods, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->rows.size(), 4u);  // 3 methods + real
  const MethodResult& copy = r->rows[0];
  EXPECT_EQ(copy.method, "copy");
  EXPECT_EQ(copy.sra, 0.0);
  EXPECT_EQ(copy.cra, 1.0);
  EXPECT_DOUBLE_EQ(copy.ratio, 1.0);
  EXPECT_EQ(copy.translations, 8 * 2);  // 8 folds x 2 sources
  // Style here is a pure posture offset: moving the mean removes most of
  // the error copy makes.
  const MethodResult& offset = r->rows[1];
  EXPECT_LT(offset.ratio, 0.5);
  EXPECT_EQ(offset.failures, 0);
  const MethodResult& best = r->rows[2];
  EXPECT_EQ(best.rank, 4);
  EXPECT_LT(best.ratio, 0.7);
  EXPECT_TRUE(std::isfinite(best.separability));
  EXPECT_EQ(r->rows[3].method, "real");
  // Report text and CSV carry every row.
  const std::string table = FormatTable(*r, 4);
  for (const char* m : {"copy", "mean_offset", "nnsf_best", "real"}) EXPECT_THAT(table, HasSubstr(m));
  EXPECT_THAT(ResultsCsv(*r), HasSubstr("copy,0,"));
}

TEST(RunTranslationEval, BadOptionsAreErrors) {
  const EvalDataset d = MakeData(true);
  absl::StatusOr<std::vector<MethodSpec>> methods = MakeMethods({"copy"}, {});
  ASSERT_TRUE(methods.ok());
  EvalOptions o;
  o.ranks = {0};
  EXPECT_FALSE(RunTranslationEval(d, *methods, o).ok());
  o.ranks = {4};
  o.threads = 0;
  EXPECT_FALSE(RunTranslationEval(d, *methods, o).ok());
  o.threads = 1;
  EXPECT_FALSE(RunTranslationEval(d, {}, o).ok());
  EXPECT_FALSE(RunTranslationEval(EvalDataset{}, *methods, o).ok());
}

TEST(LoadBvhFolder, MissingFolderNamesIt) {
  absl::StatusOr<EvalDataset> d = LoadBvhFolder("/nonexistent/bvh", {});
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("/nonexistent/bvh"));
}

}  // namespace
}  // namespace toonstyle::harness
