// The leave-one-(style, content)-out evaluation (translation_eval.h), in
// the order a fold runs: plan the work, gather the real clips' evidence,
// then per fold its view, its judges, the real row, and every method; then
// the separability of the codes and the table rows.
#include "core/harness/translation_eval.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/eval/knn.h"
#include "core/motion/resample.h"

namespace toonstyle::harness {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One translation, judged.
struct Judged {
  bool ok = false;
  std::string failure;
  Verdict verdict;
  double copy_error = 0, copy_angle_error = 0;  // the copy baseline on the same source
  double ms = 0;
};

// One (fold, method, rank) work item.
struct Item {
  int fold = 0, method = 0, rank = 0;
};
struct ItemResult {
  double train_s = 0;
  double rmse = kNotMeasured;
  std::vector<Judged> translations;  // one per fold source
  std::vector<std::string> notes;
  std::string failure;               // training failed
};

// The real row of one fold: each held-out clip judged.
struct RealResult {
  std::vector<Judged> clips;
};

absl::Status CheckOptions(const EvalDataset& data, const std::vector<MethodSpec>& methods,
                          const EvalOptions& options) {
  if (data.clips.empty()) return absl::InvalidArgumentError("no clips to evaluate");
  if (data.sequences.size() != data.clips.size())
    return absl::InvalidArgumentError("dataset has no imported sequences (build it with MakeDataset)");
  if (methods.empty()) return absl::InvalidArgumentError("no methods to evaluate");
  if (options.ranks.empty()) return absl::InvalidArgumentError("no ranks to evaluate");
  for (int k : options.ranks) {
    if (k < 1 || k > 1000) return absl::InvalidArgumentError(absl::StrCat("rank ", k, " outside [1, 1000]"));
  }
  if (options.threads < 1 || options.threads > 64)
    return absl::InvalidArgumentError(absl::StrCat("threads ", options.threads, " outside [1, 64]"));
  if (options.frame_stride < 1)
    return absl::InvalidArgumentError(absl::StrCat("frame_stride must be >= 1, got ", options.frame_stride));
  return absl::OkStatus();
}

// Every (fold, method, rank): rank-dependent methods at the table rank on
// every fold and at the other ranks on the sweep folds.
std::vector<std::vector<Item>> PlanItems(const std::vector<Fold>& folds, int num_styles,
                                         const std::vector<MethodSpec>& methods,
                                         const EvalOptions& options) {
  std::vector<bool> in_sweep(folds.size(), false);
  for (int f : ThinFolds(folds, num_styles, options.sweep_folds)) in_sweep[f] = true;
  std::vector<std::vector<Item>> out(folds.size());
  for (size_t f = 0; f < folds.size(); ++f) {
    for (size_t m = 0; m < methods.size(); ++m) {
      if (!methods[m].rank_dependent) {
        out[f].push_back({static_cast<int>(f), static_cast<int>(m), 0});
        continue;
      }
      for (int k : options.ranks) {
        if (k == options.table_rank || in_sweep[f])
          out[f].push_back({static_cast<int>(f), static_cast<int>(m), k});
      }
    }
  }
  return out;
}

// Runs fn(i) for i in [0, n) on `threads` threads; the first error wins.
absl::Status ParallelFor(int n, int threads, const std::function<absl::Status(int)>& fn) {
  std::atomic<int> next{0};
  std::mutex mu;
  absl::Status first;
  auto worker = [&]() {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= n) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!first.ok()) return;
      }
      absl::Status s = fn(i);
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mu);
        if (first.ok()) first = s;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return first;
}

class Runner {
 public:
  Runner(const EvalDataset& data, const std::vector<MethodSpec>& methods, const EvalOptions& options,
         const EvalProgress& progress, EvalReport* report)
      : data_(data), methods_(methods), options_(options), progress_(progress), report_(*report) {}

  absl::Status Run() {
    start_ = Clock::now();
    FoldOptions fo;
    fo.source_style = options_.source_style;
    fo.max_folds = options_.max_folds;
    report_.styles = data_.styles;
    report_.contents = data_.contents;
    report_.folds = MakeFolds(data_, fo, &report_.source_style);
    if (report_.folds.empty())
      return absl::FailedPreconditionError(
          "no fold: no (style, content) cell has a source clip of the same content in another style");
    const int S = static_cast<int>(data_.styles.size());
    const int F = static_cast<int>(report_.folds.size());
    plan_ = PlanItems(report_.folds, S, methods_, options_);
    for (const auto& v : plan_) total_items_ += v.size();
    items_.resize(F);
    real_.resize(F);
    Say(absl::StrFormat("%d clips, %d styles, %d contents; %d folds (source style %s), %d methods, "
                        "ranks %s: %d trainings on %d threads",
                        data_.clips.size(), S, data_.contents.size(), F,
                        report_.source_style.empty() ? "each other" : report_.source_style,
                        methods_.size(), absl::StrJoin(options_.ranks, ","), total_items_,
                        options_.threads));
    if (absl::Status s = GatherBaseEvidence(); !s.ok()) return s;
    return ParallelFor(F, options_.threads, [this](int f) { return RunFold(f); });
  }

  const std::vector<std::vector<Item>>& plan() const { return plan_; }
  const std::vector<std::vector<ItemResult>>& items() const { return items_; }
  const std::vector<RealResult>& real() const { return real_; }

 private:
  void Say(const std::string& s) {
    std::lock_guard<std::mutex> lock(log_mu_);
    if (progress_) progress_(s);
  }

  // Evidence of every clip as unified with its style's full proportion;
  // folds recompute only their target style's.
  absl::Status GatherBaseEvidence() {
    base_.resize(data_.clips.size());
    return ParallelFor(static_cast<int>(data_.clips.size()), options_.threads, [this](int i) {
      const LabeledClip& c = data_.clips[i];
      absl::StatusOr<ClipEvidence> e = GatherEvidence(c.frames, c.root, c.fps);
      if (!e.ok()) return absl::Status(e.status().code(), absl::StrCat(data_.names[i], ": ", e.status().message()));
      base_[i] = *std::move(e);
      return absl::OkStatus();
    });
  }

  absl::Status RunFold(int f) {
    const Fold& fold = report_.folds[f];
    const std::string where = absl::StrCat(data_.contents[fold.content], "/", data_.styles[fold.style]);
    // 1. The fold's view of the data.
    absl::StatusOr<std::vector<LabeledClip>> clips = FoldClips(data_, fold);
    if (!clips.ok()) return absl::Status(clips.status().code(), absl::StrCat(where, ": ", clips.status().message()));
    std::vector<ClipEvidence> evidence = base_;
    for (size_t i = 0; i < clips->size(); ++i) {
      if ((*clips)[i].style != fold.style) continue;
      absl::StatusOr<ClipEvidence> e = GatherEvidence((*clips)[i].frames, (*clips)[i].root, (*clips)[i].fps);
      if (!e.ok()) return e.status();
      evidence[i] = *std::move(e);
    }
    // 2. Its judges, the copy baseline and the real row.
    absl::StatusOr<FoldJudges> judges = FoldJudges::Build(
        *clips, evidence, fold, static_cast<int>(data_.styles.size()),
        static_cast<int>(data_.contents.size()), options_.judges);
    if (!judges.ok()) return absl::Status(judges.status().code(), absl::StrCat(where, ": ", judges.status().message()));
    std::vector<Verdict> copy;
    for (int s : fold.sources) {
      absl::StatusOr<Verdict> v = judges->Judge({(*clips)[s].frames, (*clips)[s].root}, s);
      if (!v.ok()) return v.status();
      copy.push_back(*std::move(v));
    }
    for (int h : fold.held_out) {
      absl::StatusOr<Verdict> v = judges->JudgeReal(h);
      if (!v.ok()) return v.status();
      Judged j;
      j.ok = true;
      j.verdict = *std::move(v);
      j.copy_error = copy.front().error;
      j.copy_angle_error = copy.front().angle_error;
      real_[f].clips.push_back(std::move(j));
    }
    // 3-4. Every method: train without the held-out cell, translate, judge.
    std::vector<LabeledClip> train;
    for (size_t i = 0; i < clips->size(); ++i) {
      if (std::find(fold.held_out.begin(), fold.held_out.end(), static_cast<int>(i)) == fold.held_out.end())
        train.push_back((*clips)[i]);
    }
    items_[f].resize(plan_[f].size());
    for (size_t it = 0; it < plan_[f].size(); ++it) {
      const Item& item = plan_[f][it];
      ItemResult& r = items_[f][it];
      std::unique_ptr<TranslationMethod> method = methods_[item.method].make(std::max(item.rank, 1));
      const auto t0 = Clock::now();
      const absl::Status st = method->Train(train, static_cast<int>(data_.styles.size()),
                                            static_cast<int>(data_.contents.size()));
      r.train_s = st.ok() && std::isfinite(method->train_seconds()) ? method->train_seconds() : SecondsSince(t0);
      if (!st.ok()) {
        r.failure = std::string(st.message());
      } else {
        r.rmse = method->training_rmse();
        for (size_t si = 0; si < fold.sources.size(); ++si) {
          Judged j = TranslateAndJudge(*method, *clips, *judges, fold, fold.sources[si], item);
          j.copy_error = copy[si].error;
          j.copy_angle_error = copy[si].angle_error;
          if (!j.ok && j.failure.rfind("sink: ", 0) == 0) return absl::InternalError(j.failure);
          r.translations.push_back(std::move(j));
        }
        r.notes = method->notes();
      }
      const size_t n_done = done_.fetch_add(1) + 1;
      const double el = SecondsSince(start_);
      Say(absl::StrFormat("[%*d/%d] %s %-18s %s train %.2f s  elapsed %.0f s, eta %.0f s",
                          static_cast<int>(std::to_string(total_items_).size()), n_done, total_items_,
                          where, methods_[item.method].name,
                          item.rank > 0 ? absl::StrCat("k=", item.rank) : std::string("    "), r.train_s, el,
                          el / static_cast<double>(n_done) * static_cast<double>(total_items_ - n_done)));
      if (!r.failure.empty()) Say(absl::StrCat("  training failed: ", r.failure));
    }
    return absl::OkStatus();
  }

  Judged TranslateAndJudge(const TranslationMethod& method, const std::vector<LabeledClip>& clips,
                           const FoldJudges& judges, const Fold& fold, int source, const Item& item) {
    Judged j;
    const auto t1 = Clock::now();
    absl::StatusOr<TranslatedClip> out = method.Translate(clips[source], fold.style);
    j.ms = 1000 * SecondsSince(t1);
    if (!out.ok()) {
      j.failure = std::string(out.status().message());
      return j;
    }
    if (out->frames.rows() < 2 || !out->frames.allFinite()) {
      j.failure = "non-finite or too short translation";
      return j;
    }
    if (out->root.size() == 0) {
      const LabeledClip& s = clips[source];
      out->root = s.root.rows() == out->frames.rows()
                      ? s.root
                      : motion::ResampleLinear(s.root, static_cast<int>(out->frames.rows()));
    }
    absl::StatusOr<Verdict> v = judges.Judge(*out, source);
    if (!v.ok()) {
      j.failure = std::string(v.status().message());
      return j;
    }
    j.ok = true;
    j.verdict = *std::move(v);
    if (options_.sink) {
      TranslationRecord rec{methods_[item.method].name, item.rank, &fold, source, &*out, j.verdict.gate};
      std::lock_guard<std::mutex> lock(sink_mu_);
      if (absl::Status s = options_.sink(rec); !s.ok()) {
        j.ok = false;
        j.failure = absl::StrCat("sink: ", s.message());
      }
    }
    return j;
  }

  const EvalDataset& data_;
  const std::vector<MethodSpec>& methods_;
  const EvalOptions& options_;
  const EvalProgress& progress_;
  EvalReport& report_;
  Clock::time_point start_;
  std::vector<std::vector<Item>> plan_;
  size_t total_items_ = 0;
  std::atomic<size_t> done_{0};
  std::vector<ClipEvidence> base_;
  std::vector<std::vector<ItemResult>> items_;
  std::vector<RealResult> real_;
  std::mutex log_mu_, sink_mu_;
};

// Sums that make one row.
struct Tally {
  // gated: a translation that fails the gate is recognized as nothing (the
  // real row is judged ungated: its gate share shows how strict the gate is).
  Tally(int num_styles, bool gated)
      : gated(gated), s1(num_styles, 0), c1(num_styles, 0), s2(num_styles, 0), c2(num_styles, 0), top(num_styles, 0),
        ranked(num_styles, 0), count(num_styles, 0) {}
  // where: "<content>/<style>" of the fold, for the gate's log lines.
  void Add(const Judged& j, const Fold& fold, const std::string& where) {
    const Verdict& v = j.verdict;
    ++n;
    ms += j.ms;
    if (std::isfinite(v.error)) {
      err += v.error;
      ang += v.angle_error;
      copy += j.copy_error;
      copy_ang += j.copy_angle_error;
      ++gt;
    }
    gate += v.gate;
    stretch += v.plausibility.stretch;
    skating += v.plausibility.skating;
    drift += v.plausibility.drift;
    if (!v.gate && gate_why.size() < 5) gate_why.insert(absl::StrCat(where, ": ", v.gate_why));
    const int s = fold.style;
    const bool ok = v.gate || !gated;
    const bool hs1 = ok && v.style1 == s, hc1 = ok && v.content1 == fold.content;
    const bool hs2 = ok && v.style2 == s, hc2 = ok && v.content2 == fold.content;
    s1[s] += hs1, c1[s] += hc1, s2[s] += hs2, c2[s] += hc2;
    ++count[s];
    if (v.rank > 0) {
      const bool top1 = ok && v.rank == 1;
      top[s] += top1;
      ++ranked[s];
      ++retrieved;
      rank_sum += ok ? v.rank : v.ranked;
    }
    if (std::isfinite(v.fd)) {
      fd += v.fd;
      ++n_fd;
    }
  }
  static double Share(double hits, double n) { return n > 0 ? hits / n : kNotMeasured; }
  static double Sum(const std::vector<int>& v) {
    double s = 0;
    for (int x : v) s += x;
    return s;
  }
  void Fill(MethodResult* row) const {
    row->translations = n;
    row->ground_truth = gt;
    row->error = Share(err, gt);
    row->angle_error = Share(ang, gt);
    row->ratio = copy > 0 ? err / copy : kNotMeasured;
    row->angle_ratio = copy_ang > 0 ? ang / copy_ang : kNotMeasured;
    row->gate = Share(gate, n);
    row->stretch = Share(stretch, n);
    row->skating = Share(skating, n);
    row->drift = Share(drift, n);
    row->sra = Share(Sum(s1), n);
    row->cra = Share(Sum(c1), n);
    row->sra2 = Share(Sum(s2), n);
    row->cra2 = Share(Sum(c2), n);
    row->retrieved = retrieved;
    row->top1 = Share(Sum(top), retrieved);
    row->mean_rank = Share(rank_sum, retrieved);
    auto hm = [](double a, double b) { return a + b > 0 ? 2 * a * b / (a + b) : 0.0; };
    row->hmean = hm(row->sra, row->cra);
    row->style_score = std::isfinite(row->top1) ? 0.5 * (row->sra2 + row->top1) : row->sra2;
    row->content_score = row->cra2;
    row->score = hm(row->style_score, row->content_score);
    row->fd = Share(fd, n_fd);
    row->translate_ms = Share(ms, n);
    for (size_t s = 0; s < count.size(); ++s) {
      row->sra_by_style.push_back(Share(s1[s], count[s]));
      row->cra_by_style.push_back(Share(c1[s], count[s]));
      row->sra2_by_style.push_back(Share(s2[s], count[s]));
      row->cra2_by_style.push_back(Share(c2[s], count[s]));
      row->top1_by_style.push_back(Share(top[s], ranked[s]));
    }
    row->gate_failures.assign(gate_why.begin(), gate_why.end());
  }
  bool gated = true;
  int n = 0, gt = 0, retrieved = 0, n_fd = 0;
  double err = 0, ang = 0, copy = 0, copy_ang = 0, gate = 0, stretch = 0, skating = 0, drift = 0;
  double rank_sum = 0, fd = 0, ms = 0;
  std::vector<int> s1, c1, s2, c2, top, ranked, count;
  std::set<std::string> gate_why;
};

// Accuracy of 1-NN with explicit fold ids (grouped cross-validation).
double FoldedAccuracy(const Eigen::MatrixXd& x, const std::vector<int>& labels,
                      const std::vector<int>& fold_of, int folds) {
  int64_t hits = 0, total = 0;
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train_idx, test_idx;
    for (size_t i = 0; i < labels.size(); ++i) {
      (fold_of[i] == f ? test_idx : train_idx).push_back(static_cast<int>(i));
    }
    if (train_idx.empty() || test_idx.empty()) continue;
    Eigen::MatrixXd tr(train_idx.size(), x.cols());
    std::vector<int> tl(train_idx.size());
    for (size_t i = 0; i < train_idx.size(); ++i) {
      tr.row(i) = x.row(train_idx[i]);
      tl[i] = labels[train_idx[i]];
    }
    absl::StatusOr<eval::KnnClassifier> knn = eval::KnnClassifier::Fit(tr, tl, 1);
    if (!knn.ok()) continue;
    for (int i : test_idx) {
      hits += knn->Predict(x.row(i)) == labels[i];
      ++total;
    }
  }
  return total > 0 ? static_cast<double>(hits) / static_cast<double>(total) : kNotMeasured;
}

// Grouped 1-NN motion-class accuracy of per-frame features (every
// frame_stride-th frame of every clip, folds by clip).
class Separability {
 public:
  Separability(const EvalDataset& data, const EvalOptions& options) : data_(data), options_(options) {
    std::vector<int> content(data.clips.size());
    for (size_t i = 0; i < data.clips.size(); ++i) content[i] = data.clips[i].content;
    folds_ = std::min<int>(options.separability_folds, static_cast<int>(data.clips.size()));
    absl::StatusOr<std::vector<int>> f = eval::StratifiedFolds(content, folds_, options.seed);
    if (f.ok()) clip_fold_ = *std::move(f);
  }
  // NaN when get fails for a clip (a method without codes) or the folds could not be made.
  double Of(const std::function<absl::StatusOr<Eigen::MatrixXd>(int)>& get) const {
    if (clip_fold_.empty()) return kNotMeasured;
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<int> labels, folds;
    for (size_t i = 0; i < data_.clips.size(); ++i) {
      absl::StatusOr<Eigen::MatrixXd> m = get(static_cast<int>(i));
      if (!m.ok()) return kNotMeasured;
      for (Eigen::Index f = 0; f < m->rows(); f += options_.frame_stride) {
        rows.push_back(m->row(f));
        labels.push_back(data_.clips[i].content);
        folds.push_back(clip_fold_[i]);
      }
    }
    Eigen::MatrixXd x(static_cast<Eigen::Index>(rows.size()), rows.empty() ? 0 : rows[0].size());
    for (size_t r = 0; r < rows.size(); ++r) x.row(static_cast<Eigen::Index>(r)) = rows[r];
    return FoldedAccuracy(x, labels, folds, folds_);
  }

 private:
  const EvalDataset& data_;
  const EvalOptions& options_;
  int folds_ = 0;
  std::vector<int> clip_fold_;
};

MethodResult MethodRow(const Runner& run, const EvalReport& report, const MethodSpec& spec, int m,
                       int rank, const Separability& sep, const EvalDataset& data) {
  MethodResult row;
  row.method = spec.name;
  row.rank = rank;
  Tally tally(static_cast<int>(report.styles.size()), /*gated=*/true);
  double train = 0, rmse = 0;
  int n_train = 0, n_rmse = 0;
  std::set<std::string> notes;
  for (size_t f = 0; f < run.plan().size(); ++f) {
    for (size_t it = 0; it < run.plan()[f].size(); ++it) {
      const Item& item = run.plan()[f][it];
      if (item.method != m || item.rank != rank) continue;
      const ItemResult& r = run.items()[f][it];
      const Fold& fold = report.folds[f];
      ++row.folds;
      train += r.train_s;
      ++n_train;
      if (!r.failure.empty()) {
        row.failures += static_cast<int>(fold.sources.size());
        notes.insert(r.failure);
        continue;
      }
      if (std::isfinite(r.rmse)) {
        rmse += r.rmse;
        ++n_rmse;
      }
      notes.insert(r.notes.begin(), r.notes.end());
      for (const Judged& j : r.translations) {
        if (!j.ok) {
          ++row.failures;
          notes.insert(j.failure);
          continue;
        }
        tally.Add(j, fold, absl::StrCat(report.contents[fold.content], "/", report.styles[fold.style]));
      }
    }
  }
  tally.Fill(&row);
  row.rmse = n_rmse > 0 ? rmse / n_rmse : kNotMeasured;
  row.train_s = n_train > 0 ? train / n_train : kNotMeasured;
  row.notes.assign(notes.begin(), notes.end());
  // Separability of this method's codes, from a model on all clips.
  std::unique_ptr<TranslationMethod> full = spec.make(std::max(rank, 1));
  if (full->Train(data.clips, static_cast<int>(data.styles.size()), static_cast<int>(data.contents.size())).ok())
    row.separability = sep.Of([&](int i) { return full->Codes(data.clips[i]); });
  return row;
}

MethodResult RealRow(const Runner& run, const EvalReport& report) {
  MethodResult row;
  row.method = "real";
  Tally tally(static_cast<int>(report.styles.size()), /*gated=*/false);
  for (size_t f = 0; f < report.folds.size(); ++f) {
    const Fold& fold = report.folds[f];
    for (const Judged& j : run.real()[f].clips)
      tally.Add(j, fold, absl::StrCat(report.contents[fold.content], "/", report.styles[fold.style]));
  }
  tally.Fill(&row);
  row.folds = static_cast<int>(report.folds.size());
  row.translate_ms = kNotMeasured;
  return row;
}

}  // namespace

absl::StatusOr<EvalReport> RunTranslationEval(const EvalDataset& data,
                                              const std::vector<MethodSpec>& methods,
                                              const EvalOptions& options,
                                              const EvalProgress& progress) {
  if (absl::Status s = CheckOptions(data, methods, options); !s.ok()) return s;
  const auto start = Clock::now();
  EvalReport report;
  Runner run(data, methods, options, progress, &report);
  if (absl::Status s = run.Run(); !s.ok()) return s;

  Separability sep(data, options);
  report.raw_separability = sep.Of([&](int i) -> absl::StatusOr<Eigen::MatrixXd> { return data.clips[i].frames; });
  if (progress) progress(absl::StrFormat("separability of raw postures: %.3f", report.raw_separability));
  for (size_t m = 0; m < methods.size(); ++m) {
    const std::vector<int> ranks = methods[m].rank_dependent ? options.ranks : std::vector<int>{0};
    for (int k : ranks) {
      MethodResult row = MethodRow(run, report, methods[m], static_cast<int>(m), k, sep, data);
      if (row.folds == 0) continue;  // a sweep rank no fold ran
      if (progress) {
        progress(absl::StrFormat("%-18s %s score %.3f (SRA2 %.3f CRA2 %.3f top1 %.3f) gate %.3f ratio %.3f",
                                 row.method, k > 0 ? absl::StrCat("k=", k) : std::string("   "), row.score,
                                 row.sra2, row.cra2, row.top1, row.gate, row.ratio));
        for (const std::string& why : row.gate_failures) progress(absl::StrCat("  gate failed: ", why));
      }
      report.rows.push_back(std::move(row));
    }
  }
  report.rows.push_back(RealRow(run, report));
  if (progress) {
    for (const std::string& why : report.rows.back().gate_failures) progress(absl::StrCat("  real clip outside the gate: ", why));
  }
  report.seconds = SecondsSince(start);
  return report;
}

}  // namespace toonstyle::harness
