// The evaluation protocol's pieces on the procedural sample characters
// (core/sample: bodies with style traits, bones of fixed length): folds,
// thinning, the method registry, the leave-out of the held-out cell, a whole
// run whose answers are known, and reproducibility.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/harness/dataset.h"
#include "core/harness/judges.h"
#include "core/harness/methods.h"
#include "core/harness/report.h"
#include "core/harness/translation_eval.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/sample/motion_generator.h"

namespace toonstyle::harness {
namespace {

using ::testing::HasSubstr;

// Styles bouncy, slouch, stiff (sorted: bouncy=0, slouch=1, stiff=2) doing
// `classes`, `takes` clips each, named <style>_<class>_<take>.
std::vector<SkeletonSequence> SampleSequences(const std::vector<std::string>& classes, int takes,
                                              std::vector<std::string>* names) {
  sample::SampleOptions o;
  o.num_characters = 3;
  o.motion_classes = classes;
  o.clips_per_pair = takes;
  o.frames_per_clip = 75;
  absl::StatusOr<std::vector<SkeletonSequence>> lib = sample::GenerateSampleLibrary(o);
  EXPECT_TRUE(lib.ok()) << lib.status();
  names->clear();
  std::vector<int> take_of(lib->size());
  for (size_t i = 0; i < lib->size(); ++i) {
    const SkeletonSequence& s = (*lib)[i];
    names->push_back(absl::StrCat(s.character, "_", s.motion_class, "_", i % takes));
  }
  return *std::move(lib);
}

EvalDataset MakeData(const std::vector<std::string>& classes = {"walk", "jump", "wave"}, int takes = 1) {
  std::vector<std::string> names;
  std::vector<SkeletonSequence> seqs = SampleSequences(classes, takes, &names);
  absl::StatusOr<EvalDataset> d = MakeDataset(std::move(seqs), std::move(names));
  EXPECT_TRUE(d.ok()) << d.status();
  return *std::move(d);
}

FoldOptions Source(const std::string& style) {
  FoldOptions o;
  o.source_style = style;
  return o;
}

TEST(MakeFolds, ASourceStyleGivesOneFoldPerOtherCell) {
  const EvalDataset d = MakeData();
  std::string used;
  const std::vector<Fold> folds = MakeFolds(d, Source("stiff"), &used);
  EXPECT_EQ(used, "stiff");
  ASSERT_EQ(folds.size(), 6u);  // bouncy, slouch x 3 contents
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
  const EvalDataset d = MakeData();
  std::string used = "x";
  const std::vector<Fold> folds = MakeFolds(d, Source("normal"), &used);  // no such style
  EXPECT_EQ(used, "");
  ASSERT_EQ(folds.size(), 9u);
  for (const Fold& f : folds) {
    EXPECT_EQ(f.sources.size(), 2u);
    for (int s : f.sources) EXPECT_NE(d.clips[s].style, f.style);
  }
}

TEST(ThinFolds, RoundRobinKeepsEveryStyle) {
  const EvalDataset d = MakeData();
  const std::vector<Fold> folds = MakeFolds(d, Source(""), nullptr);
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

// A marker planted in the held-out cell (its clips' bodies stretched and
// their motion replaced by noise) must not reach anything a method or a
// judge fits: the fold's proportion, its training clips, the classifiers,
// the FD reference and the gate see the same numbers with and without it.
TEST(FoldClips, NothingButTheGroundTruthSeesTheHeldOutCell) {
  std::vector<std::string> names;
  std::vector<SkeletonSequence> seqs = SampleSequences({"walk", "jump", "wave"}, 1, &names);
  std::vector<SkeletonSequence> marked = seqs;
  int planted = 0;
  for (SkeletonSequence& s : marked) {
    if (s.character != "bouncy" || s.motion_class != "wave") continue;
    for (Eigen::Index f = 0; f < s.points.rows(); ++f) {
      for (int c = 0; c < s.points.cols(); ++c)
        s.points(f, c) = 3.0 * s.points(f, c) + 20.0 * std::sin(1.3 * f + 7.1 * c);
    }
    ++planted;
  }
  ASSERT_EQ(planted, 1);
  absl::StatusOr<EvalDataset> a = MakeDataset(seqs, names);
  absl::StatusOr<EvalDataset> b = MakeDataset(marked, names);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  // The full-data proportion of bouncy does see it (that is why folds re-estimate).
  EXPECT_NE(a->proportions[0].bone_length, b->proportions[0].bone_length);
  const std::vector<Fold> folds = MakeFolds(*a, Source("stiff"), nullptr);
  const Fold* fold = nullptr;
  for (const Fold& f : folds) {
    if (a->styles[f.style] == "bouncy" && a->contents[f.content] == "wave") fold = &f;
  }
  ASSERT_NE(fold, nullptr);
  BodyProportion pa, pb;
  absl::StatusOr<std::vector<LabeledClip>> ca = FoldClips(*a, *fold, &pa);
  absl::StatusOr<std::vector<LabeledClip>> cb = FoldClips(*b, *fold, &pb);
  ASSERT_TRUE(ca.ok()) << ca.status();
  ASSERT_TRUE(cb.ok()) << cb.status();
  EXPECT_EQ(pa.bone_length, pb.bone_length);
  std::vector<ClipEvidence> ea, eb;
  for (size_t i = 0; i < ca->size(); ++i) {
    const bool held = std::find(fold->held_out.begin(), fold->held_out.end(), static_cast<int>(i)) !=
                      fold->held_out.end();
    if (!held) {
      EXPECT_TRUE((*ca)[i].frames == (*cb)[i].frames) << "clip " << i;
      EXPECT_TRUE((*ca)[i].root == (*cb)[i].root) << "clip " << i;
    } else {
      EXPECT_FALSE((*ca)[i].frames == (*cb)[i].frames) << "the marker was not planted";
    }
    absl::StatusOr<ClipEvidence> x = GatherEvidence((*ca)[i].frames, (*ca)[i].root, (*ca)[i].fps);
    absl::StatusOr<ClipEvidence> y = GatherEvidence((*cb)[i].frames, (*cb)[i].root, (*cb)[i].fps);
    ASSERT_TRUE(x.ok() && y.ok());
    ea.push_back(*x);
    eb.push_back(*y);
  }
  absl::StatusOr<FoldJudges> ja = FoldJudges::Build(*ca, ea, *fold, 3, 3);
  absl::StatusOr<FoldJudges> jb = FoldJudges::Build(*cb, eb, *fold, 3, 3);
  ASSERT_TRUE(ja.ok() && jb.ok());
  // Judge one and the same translation (the source shifted a little).
  const int src = fold->sources[0];
  TranslatedClip t{(*ca)[src].frames, (*ca)[src].root};
  t.frames.array() += 0.01;
  absl::StatusOr<Verdict> va = ja->Judge(t, src), vb = jb->Judge(t, src);
  ASSERT_TRUE(va.ok() && vb.ok());
  EXPECT_EQ(va->style1, vb->style1);
  EXPECT_EQ(va->content1, vb->content1);
  EXPECT_EQ(va->style2, vb->style2);
  EXPECT_EQ(va->content2, vb->content2);
  EXPECT_EQ(va->fd, vb->fd);
  EXPECT_EQ(va->gate, vb->gate);
  EXPECT_EQ(va->plausibility.stretch, vb->plausibility.stretch);
  // ...while the ground truth is the held-out cell, so it does see it.
  EXPECT_NE(va->error, vb->error);
}

TEST(RunTranslationEval, CopyIsTheSanityRowAndTheDefaultIsASkeletonOnTheGround) {
  const EvalDataset d = MakeData({"walk", "jump", "wave"}, 2);
  absl::StatusOr<std::vector<MethodSpec>> methods = MakeMethods({"copy", "mean_offset", "nnsf_best"}, {});
  ASSERT_TRUE(methods.ok());
  EvalOptions o;
  o.source_style = "stiff";
  o.ranks = {4};
  o.table_rank = 4;
  o.threads = 2;
  o.separability_folds = 2;
  std::string log;
  absl::StatusOr<EvalReport> r =
      RunTranslationEval(d, *methods, o, [&log](const std::string& s) { log += s + "\n"; });
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->rows.size(), 4u);  // 3 methods + real
  const MethodResult& copy = r->rows[0];
  EXPECT_EQ(copy.method, "copy");
  EXPECT_EQ(copy.sra, 0.0);
  EXPECT_EQ(copy.cra, 1.0);
  EXPECT_EQ(copy.sra2, 0.0);
  EXPECT_EQ(copy.cra2, 1.0);
  EXPECT_EQ(copy.top1, 0.0);
  EXPECT_EQ(copy.gate, 1.0);
  EXPECT_DOUBLE_EQ(copy.ratio, 1.0);
  EXPECT_DOUBLE_EQ(copy.angle_ratio, 1.0);
  EXPECT_EQ(copy.translations, 6 * 2);  // 6 folds x 2 sources
  EXPECT_EQ(copy.failures, 0);
  const MethodResult& best = r->rows[2];
  EXPECT_EQ(best.method, "nnsf_best");
  EXPECT_EQ(best.rank, 4);
  EXPECT_EQ(best.failures, 0);
  EXPECT_EQ(best.gate, 1.0) << log;
  EXPECT_EQ(best.stretch, 0.0);
  EXPECT_TRUE(std::isfinite(best.separability));
  const MethodResult& real = r->rows[3];
  EXPECT_EQ(real.method, "real");
  EXPECT_EQ(real.translations, 6 * 2);  // every held-out clip
  EXPECT_EQ(real.ground_truth, 6 * 2);  // two takes per cell: each against the other
  // Report text and CSV carry every row and the new columns.
  const std::string table = FormatTable(*r, 4);
  for (const char* m : {"copy", "mean_offset", "nnsf_best", "real", "SRA2", "top1", "gate", "score"})
    EXPECT_THAT(table, HasSubstr(m));
  EXPECT_THAT(ResultsCsv(*r), HasSubstr("copy,0,"));
  EXPECT_THAT(ResultsCsv(*r), HasSubstr(",sra2,cra2,top1,"));
}

TEST(RunTranslationEval, IsReproducibleWithASeed) {
  const EvalDataset d = MakeData({"walk", "wave"}, 1);
  absl::StatusOr<std::vector<MethodSpec>> methods = MakeMethods({"affine", "nnsf_aligned"}, {});
  ASSERT_TRUE(methods.ok());
  EvalOptions o;
  o.source_style = "";
  o.ranks = {3};
  o.table_rank = 3;
  o.separability_folds = 2;
  std::vector<std::string> csv;
  for (int threads : {1, 2}) {
    o.threads = threads;
    absl::StatusOr<EvalReport> r = RunTranslationEval(d, *methods, o);
    ASSERT_TRUE(r.ok()) << r.status();
    std::string text = ResultsCsv(*r);
    // Timings differ run to run: compare everything else.
    std::vector<std::string> lines = absl::StrSplit(text, '\n');
    for (std::string& line : lines) {
      std::vector<std::string> cells = absl::StrSplit(line, ',');
      if (cells.size() > 26) cells[25] = cells[26] = "";  // train_s, translate_ms
      line = absl::StrJoin(cells, ",");
    }
    csv.push_back(absl::StrJoin(lines, "\n"));
  }
  EXPECT_EQ(csv[0], csv[1]);
}

TEST(RunTranslationEval, BadOptionsAreErrors) {
  const EvalDataset d = MakeData();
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

TEST(MakeDataset, ASequenceThatCannotBeUnifiedIsSkippedOrFatalWhenStrict) {
  std::vector<std::string> names;
  std::vector<SkeletonSequence> seqs = SampleSequences({"walk", "wave"}, 1, &names);
  seqs[1].points(3, 2 * 5) = std::nan("");  // a missing knee
  seqs[1].points(3, 2 * 5 + 1) = std::nan("");
  seqs[1].confidence(3, 5) = 0;
  absl::StatusOr<EvalDataset> d = MakeDataset(seqs, names);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->clips.size(), seqs.size() - 1);
  ASSERT_FALSE(d->warnings.empty());
  EXPECT_THAT(d->warnings[0], HasSubstr(names[1]));
  absl::StatusOr<EvalDataset> strict = MakeDataset(seqs, names, /*strict=*/true);
  ASSERT_FALSE(strict.ok());
  EXPECT_THAT(std::string(strict.status().message()), HasSubstr(names[1]));
}

TEST(LoadBvhFolder, MissingFolderNamesIt) {
  absl::StatusOr<EvalDataset> d = LoadBvhFolder("/nonexistent/bvh", {});
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("/nonexistent/bvh"));
}

}  // namespace
}  // namespace toonstyle::harness
