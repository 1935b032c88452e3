// The leave-one-(style, content)-out evaluation (translation_eval.h).
#include "core/harness/translation_eval.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/eval/clip_features.h"
#include "core/motion/dtw.h"
#include "core/motion/resample.h"
#include "core/eval/knn.h"
#include "core/eval/lda.h"
#include "core/io/bvh.h"
#include "core/skeleton/sequence.h"
#include "core/skeleton/unify.h"

namespace toonstyle::harness {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Shrinkage of the classifiers' LDA metric (lda.h): a fixed, data-independent
// regularization for ~100-200 clips in 91 dimensions.
constexpr double kLdaShrinkage = 0.1;

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}


// Per-fold classifiers on real clips (all but the held-out ones).
struct FoldClassifiers {
  std::optional<eval::LdaProjection> content_lda, style_lda;
  std::optional<eval::KnnClassifier> content, style;
  Eigen::MatrixXd content_mean;  // #contents by descriptor dim
};

struct Translation {
  bool ok = false;
  double error = 0, copy_error = 0;
  int predicted_style = -1, predicted_content = -1;
  Eigen::VectorXd descriptor;
  double ms = 0;
  std::string failure;
};

struct ItemResult {
  int fold = 0, method = 0, rank = 0;
  double train_s = 0;
  double rmse = kNaN;
  std::vector<Translation> translations;  // sources x 1
  std::vector<std::string> notes;
  std::string failure;
};

absl::StatusOr<double> MeanDtwError(const Eigen::MatrixXd& a,
                                    const std::vector<const Eigen::MatrixXd*>& targets) {
  double sum = 0;
  for (const Eigen::MatrixXd* t : targets) {
    absl::StatusOr<motion::DtwResult> r = motion::Dtw(a, *t);
    if (!r.ok()) return r.status();
    sum += r->mean_cost;
  }
  return sum / static_cast<double>(targets.size());
}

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
  return total > 0 ? static_cast<double>(hits) / static_cast<double>(total) : kNaN;
}

}  // namespace

absl::StatusOr<EvalDataset> LoadBvhFolder(const std::string& dir, const LoadOptions& options,
                                          const std::function<void(const std::string&)>& log) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return absl::NotFoundError(absl::StrCat("BVH folder '", dir, "' does not exist or is not a directory"));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") files.push_back(e.path());
  }
  if (ec) return absl::UnavailableError(absl::StrCat("listing '", dir, "': ", ec.message()));
  std::sort(files.begin(), files.end());
  if (files.size() > options.max_clips)
    return absl::ResourceExhaustedError(absl::StrCat("'", dir, "' holds ", files.size(),
                                                     " BVH files, more than the limit of ",
                                                     options.max_clips));
  EvalDataset data;
  std::vector<SkeletonSequence> seqs;
  std::vector<io::ClipLabels> labels;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string stem = files[i].stem().string();
    absl::StatusOr<io::ClipLabels> l = io::ParseLabeledClipName(stem);
    if (!l.ok()) {
      data.warnings.push_back(absl::StrCat("skipped ", files[i].filename().string(), ": ",
                                           l.status().message()));
      continue;
    }
    absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(files[i].string());
    if (!clip.ok()) return clip.status();
    io::BvhImportOptions io_options;
    io_options.camera = options.camera;
    io_options.character = l->style;
    io_options.motion_class = l->content;
    absl::StatusOr<io::BvhImport> imp = io::ImportBvh(*clip, io_options);
    if (!imp.ok())
      return absl::InvalidArgumentError(absl::StrCat(files[i].filename().string(), ": ",
                                                     imp.status().message()));
    if (imp->sequence.num_frames() == 0) {
      data.warnings.push_back(absl::StrCat("skipped ", files[i].filename().string(), ": no frames"));
      continue;
    }
    seqs.push_back(std::move(imp->sequence));
    labels.push_back(*l);
    data.names.push_back(stem);
    if (log && (seqs.size() % 25 == 0 || i + 1 == files.size()))
      log(absl::StrFormat("loaded %d/%d clips", i + 1, files.size()));
  }
  std::set<std::string> styles, contents;
  for (const auto& l : labels) {
    styles.insert(l.style);
    contents.insert(l.content);
  }
  data.styles.assign(styles.begin(), styles.end());
  data.contents.assign(contents.begin(), contents.end());
  if (data.styles.size() < 2)
    return absl::InvalidArgumentError(absl::StrCat("'", dir, "' has ", data.styles.size(),
                                                   " style(s) among its labelled clips; need >= 2"));
  std::vector<BodyProportion> prop(data.styles.size());
  for (size_t s = 0; s < data.styles.size(); ++s) {
    std::vector<const SkeletonSequence*> mine;
    for (const auto& q : seqs) {
      if (q.character == data.styles[s]) mine.push_back(&q);
    }
    absl::StatusOr<BodyProportion> p = EstimateProportion(ConcatenateFrames(mine));
    if (!p.ok())
      return absl::InvalidArgumentError(absl::StrCat("style '", data.styles[s], "': ",
                                                     p.status().message()));
    prop[s] = *p;
  }
  for (size_t i = 0; i < seqs.size(); ++i) {
    const int s = static_cast<int>(
        std::lower_bound(data.styles.begin(), data.styles.end(), labels[i].style) - data.styles.begin());
    const int m = static_cast<int>(std::lower_bound(data.contents.begin(), data.contents.end(),
                                                    labels[i].content) -
                                   data.contents.begin());
    absl::StatusOr<Unifier> u = Unifier::Create(prop[s]);
    if (!u.ok()) return u.status();
    absl::StatusOr<UnifiedSequence> t = u->ToTemplate(seqs[i]);
    if (!t.ok())
      return absl::InvalidArgumentError(absl::StrCat(data.names[i], ": ", t.status().message()));
    LabeledClip c;
    c.frames = t->templ.points;
    // Root travel in template units: divided by the style's standing height
    // (legs + trunk + head, as the template's own unit is defined).
    const auto& b = prop[s].bone_length;
    const double height = 0.5 * (b[Index(Joint::kRKnee)] + b[Index(Joint::kLKnee)] +
                                 b[Index(Joint::kRAnkle)] + b[Index(Joint::kLAnkle)]) +
                          b[Index(Joint::kSpine)] + b[Index(Joint::kThorax)] +
                          b[Index(Joint::kNeck)] + b[Index(Joint::kHead)];
    if (t->root.allFinite() && t->root.rows() > 0 && height > 0) {
      c.root = (t->root.rowwise() - t->root.row(0)) / height;
    }
    c.style = s;
    c.content = m;
    c.fps = seqs[i].fps > 0 ? seqs[i].fps : 30.0;
    if (!c.frames.allFinite())
      return absl::InvalidArgumentError(absl::StrCat(data.names[i], ": non-finite key points after unification"));
    data.clips.push_back(std::move(c));
  }
  return data;
}

std::vector<Fold> MakeFolds(const EvalDataset& data, const EvalOptions& options,
                            std::string* source_style_used) {
  const int S = static_cast<int>(data.styles.size());
  const int M = static_cast<int>(data.contents.size());
  int src = -1;
  for (int s = 0; s < S; ++s) {
    if (!options.source_style.empty() && data.styles[s] == options.source_style) src = s;
  }
  if (source_style_used != nullptr) *source_style_used = src >= 0 ? data.styles[src] : "";
  std::vector<std::vector<std::vector<int>>> cell(S, std::vector<std::vector<int>>(M));
  for (size_t i = 0; i < data.clips.size(); ++i)
    cell[data.clips[i].style][data.clips[i].content].push_back(static_cast<int>(i));
  std::vector<std::vector<Fold>> by_style(S);
  for (int s = 0; s < S; ++s) {
    if (s == src) continue;
    for (int m = 0; m < M; ++m) {
      if (cell[s][m].empty()) continue;
      Fold f;
      f.style = s;
      f.content = m;
      f.held_out = cell[s][m];
      for (int o = 0; o < S; ++o) {
        if (o == s || (src >= 0 && o != src)) continue;
        f.sources.insert(f.sources.end(), cell[o][m].begin(), cell[o][m].end());
      }
      if (!f.sources.empty()) by_style[s].push_back(std::move(f));
    }
  }
  std::vector<Fold> all;
  for (auto& v : by_style) all.insert(all.end(), v.begin(), v.end());
  std::vector<Fold> out;
  for (int idx : ThinFolds(all, S, options.max_folds)) out.push_back(all[idx]);
  return out;
}

std::vector<int> ThinFolds(const std::vector<Fold>& folds, int num_styles, int n) {
  std::vector<int> out;
  if (n <= 0 || static_cast<int>(folds.size()) <= n) {
    for (size_t i = 0; i < folds.size(); ++i) out.push_back(static_cast<int>(i));
    return out;
  }
  std::vector<std::vector<int>> by_style(num_styles);
  for (size_t i = 0; i < folds.size(); ++i) by_style[folds[i].style].push_back(static_cast<int>(i));
  for (int round = 0; static_cast<int>(out.size()) < n; ++round) {
    bool any = false;
    for (int s = 0; s < num_styles && static_cast<int>(out.size()) < n; ++s) {
      const auto& v = by_style[s];
      if (round >= static_cast<int>(v.size())) continue;
      out.push_back(v[(round + s) % v.size()]);
      any = true;
    }
    if (!any) break;
  }
  std::sort(out.begin(), out.end());
  return out;
}

absl::StatusOr<EvalReport> RunTranslationEval(const EvalDataset& data,
                                              const std::vector<MethodSpec>& methods,
                                              const EvalOptions& options,
                                              const EvalProgress& progress) {
  const auto start = Clock::now();
  if (data.clips.empty()) return absl::InvalidArgumentError("no clips to evaluate");
  if (methods.empty()) return absl::InvalidArgumentError("no methods to evaluate");
  if (options.ranks.empty()) return absl::InvalidArgumentError("no ranks to evaluate");
  for (int k : options.ranks) {
    if (k < 1 || k > 1000) return absl::InvalidArgumentError(absl::StrCat("rank ", k, " outside [1, 1000]"));
  }
  if (options.threads < 1 || options.threads > 64)
    return absl::InvalidArgumentError(absl::StrCat("threads ", options.threads, " outside [1, 64]"));
  if (options.frame_stride < 1)
    return absl::InvalidArgumentError(absl::StrCat("frame_stride must be >= 1, got ", options.frame_stride));
  const int S = static_cast<int>(data.styles.size());
  const int M = static_cast<int>(data.contents.size());
  const int N = static_cast<int>(data.clips.size());
  EvalReport report;
  report.styles = data.styles;
  report.contents = data.contents;
  report.folds = MakeFolds(data, options, &report.source_style);
  if (report.folds.empty())
    return absl::FailedPreconditionError(
        "no fold: no (style, content) cell has a source clip of the same content in another style");
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };

  // Descriptors of the real clips, and global z-scoring for the FD.
  Eigen::MatrixXd desc(N, eval::kDescriptorDim);
  for (int i = 0; i < N; ++i) {
    absl::StatusOr<Eigen::VectorXd> d =
        eval::ClipDescriptor(data.clips[i].frames, data.clips[i].fps, &data.clips[i].root);
    if (!d.ok()) return absl::InvalidArgumentError(absl::StrCat(data.names[i], ": ", d.status().message()));
    desc.row(i) = d->transpose();
  }
  const Eigen::RowVectorXd zmean = desc.colwise().mean();
  Eigen::RowVectorXd zscale =
      ((desc.rowwise() - zmean).array().square().colwise().sum() / std::max(1, N - 1)).sqrt();
  for (Eigen::Index j = 0; j < zscale.size(); ++j) zscale(j) = zscale(j) > 1e-12 ? 1.0 / zscale(j) : 1.0;
  auto zscore = [&](const Eigen::RowVectorXd& d) {
    return Eigen::RowVectorXd((d - zmean).array() * zscale.array());
  };

  // Per-fold classifiers on real clips.
  const int F = static_cast<int>(report.folds.size());
  std::vector<FoldClassifiers> cls(F);
  for (int f = 0; f < F; ++f) {
    const Fold& fold = report.folds[f];
    std::vector<int> train;
    for (int i = 0; i < N; ++i) {
      if (std::find(fold.held_out.begin(), fold.held_out.end(), i) == fold.held_out.end()) train.push_back(i);
    }
    Eigen::MatrixXd x(train.size(), desc.cols());
    std::vector<int> content(train.size()), style(train.size());
    cls[f].content_mean = Eigen::MatrixXd::Zero(M, desc.cols());
    Eigen::VectorXd count = Eigen::VectorXd::Zero(M);
    for (size_t t = 0; t < train.size(); ++t) {
      x.row(t) = desc.row(train[t]);
      content[t] = data.clips[train[t]].content;
      style[t] = data.clips[train[t]].style;
      cls[f].content_mean.row(content[t]) += x.row(t);
      count(content[t]) += 1;
    }
    for (int m = 0; m < M; ++m) {
      if (count(m) > 0) cls[f].content_mean.row(m) /= count(m);
    }
    Eigen::MatrixXd centred = x;
    for (size_t t = 0; t < train.size(); ++t) centred.row(t) -= cls[f].content_mean.row(content[t]);
    absl::StatusOr<eval::LdaProjection> cl = eval::LdaProjection::Fit(x, content, kLdaShrinkage);
    absl::StatusOr<eval::LdaProjection> sl = eval::LdaProjection::Fit(centred, style, kLdaShrinkage);
    if (!cl.ok()) return cl.status();
    if (!sl.ok()) return sl.status();
    absl::StatusOr<eval::KnnClassifier> c = eval::KnnClassifier::Fit(cl->Apply(x), content, 1);
    absl::StatusOr<eval::KnnClassifier> s = eval::KnnClassifier::Fit(sl->Apply(centred), style, 1);
    if (!c.ok()) return c.status();
    if (!s.ok()) return s.status();
    cls[f].content_lda = *std::move(cl);
    cls[f].style_lda = *std::move(sl);
    cls[f].content = *std::move(c);
    cls[f].style = *std::move(s);
  }
  auto classify = [&](int f, const Eigen::RowVectorXd& d, Translation* t) {
    const int m = report.folds[f].content;
    t->predicted_content = cls[f].content->Predict(Eigen::RowVectorXd(cls[f].content_lda->Apply(d)));
    t->predicted_style = cls[f].style->Predict(
        Eigen::RowVectorXd(cls[f].style_lda->Apply(Eigen::RowVectorXd(d - cls[f].content_mean.row(m)))));
  };

  // Copy errors (the ratio's denominator) per fold and source.
  std::vector<std::vector<double>> copy_error(F);
  for (int f = 0; f < F; ++f) {
    std::vector<const Eigen::MatrixXd*> targets;
    for (int h : report.folds[f].held_out) targets.push_back(&data.clips[h].frames);
    for (int src : report.folds[f].sources) {
      absl::StatusOr<double> e = MeanDtwError(data.clips[src].frames, targets);
      if (!e.ok()) return e.status();
      copy_error[f].push_back(*e);
    }
  }

  // Work items: (fold, method, rank), fold-major.
  struct Item { int fold, method, rank; };
  std::vector<Item> items;
  std::vector<bool> in_sweep(F, false);
  for (int f : ThinFolds(report.folds, S, options.sweep_folds)) in_sweep[f] = true;
  for (int f = 0; f < F; ++f) {
    for (size_t m = 0; m < methods.size(); ++m) {
      if (methods[m].rank_dependent) {
        for (int k : options.ranks) {
          if (k == options.table_rank || in_sweep[f]) items.push_back({f, static_cast<int>(m), k});
        }
      } else {
        items.push_back({f, static_cast<int>(m), 0});
      }
    }
  }
  say(absl::StrFormat("%d clips, %d styles, %d contents; %d folds (source style %s), %d methods, "
                      "ranks %s: %d trainings on %d threads",
                      N, S, M, F, report.source_style.empty() ? "each other" : report.source_style,
                      methods.size(), absl::StrJoin(options.ranks, ","), items.size(), options.threads));
  std::vector<ItemResult> results(items.size());
  std::atomic<size_t> next{0};
  std::atomic<size_t> done{0};
  std::mutex log_mu;
  auto worker = [&]() {
    for (;;) {
      const size_t idx = next.fetch_add(1);
      if (idx >= items.size()) return;
      const Item& it = items[idx];
      const Fold& fold = report.folds[it.fold];
      ItemResult& r = results[idx];
      r.fold = it.fold;
      r.method = it.method;
      r.rank = it.rank;
      std::vector<LabeledClip> train;
      train.reserve(data.clips.size());
      for (int i = 0; i < N; ++i) {
        if (std::find(fold.held_out.begin(), fold.held_out.end(), i) == fold.held_out.end())
          train.push_back(data.clips[i]);
      }
      std::unique_ptr<TranslationMethod> method = methods[it.method].make(std::max(it.rank, 1));
      const auto t0 = Clock::now();
      absl::Status st = method->Train(train, S, M);
      r.train_s = SecondsSince(t0);
      if (st.ok() && std::isfinite(method->train_seconds())) r.train_s = method->train_seconds();
      if (!st.ok()) {
        r.failure = std::string(st.message());
      } else {
        r.rmse = method->training_rmse();
        std::vector<const Eigen::MatrixXd*> targets;
        for (int h : fold.held_out) targets.push_back(&data.clips[h].frames);
        for (size_t si = 0; si < fold.sources.size(); ++si) {
          Translation t;
          t.copy_error = copy_error[it.fold][si];
          const auto t1 = Clock::now();
          absl::StatusOr<Eigen::MatrixXd> out = method->Translate(data.clips[fold.sources[si]], fold.style);
          t.ms = 1000 * SecondsSince(t1);
          if (!out.ok()) {
            t.failure = std::string(out.status().message());
          } else if (!out->allFinite() || out->rows() == 0) {
            t.failure = "non-finite or empty translation";
          } else {
            absl::StatusOr<double> e = MeanDtwError(*out, targets);
            const LabeledClip& sc = data.clips[fold.sources[si]];
            const Eigen::MatrixXd root =
                sc.root.rows() == out->rows() || sc.root.size() == 0
                    ? sc.root
                    : motion::ResampleLinear(sc.root, static_cast<int>(out->rows()));
            absl::StatusOr<Eigen::VectorXd> d = eval::ClipDescriptor(*out, sc.fps, &root);
            if (!e.ok() || !d.ok()) {
              t.failure = std::string(!e.ok() ? e.status().message() : d.status().message());
            } else {
              t.ok = true;
              t.error = *e;
              t.descriptor = *d;
              classify(it.fold, d->transpose(), &t);
            }
          }
          r.translations.push_back(std::move(t));
        }
        r.notes = method->notes();
      }
      const size_t n_done = done.fetch_add(1) + 1;
      std::lock_guard<std::mutex> lock(log_mu);
      const double el = SecondsSince(start);
      say(absl::StrFormat("[%*d/%d] %s/%s %-18s %s train %.2f s  elapsed %.0f s, eta %.0f s",
                          static_cast<int>(std::to_string(items.size()).size()), n_done,
                          items.size(), data.contents[fold.content], data.styles[fold.style],
                          methods[it.method].name,
                          it.rank > 0 ? absl::StrCat("k=", it.rank) : std::string("    "), r.train_s,
                          el, el / n_done * (items.size() - n_done)));
      if (!r.failure.empty()) say(absl::StrCat("  training failed: ", r.failure));
    }
  };
  {
    std::vector<std::thread> pool;
    for (int t = 0; t < options.threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }

  // Separability: 1-NN on frames (grouped by clip), from models on all clips.
  std::vector<int> clip_content(N);
  for (int i = 0; i < N; ++i) clip_content[i] = data.clips[i].content;
  const int sep_folds = std::min(options.separability_folds, N);
  absl::StatusOr<std::vector<int>> clip_fold = eval::StratifiedFolds(clip_content, sep_folds, options.seed);
  if (!clip_fold.ok()) return clip_fold.status();
  auto frames_of = [&](const std::function<absl::StatusOr<Eigen::MatrixXd>(int)>& get,
                       Eigen::MatrixXd* x, std::vector<int>* labels, std::vector<int>* folds) -> absl::Status {
    std::vector<Eigen::RowVectorXd> rows;
    labels->clear();
    folds->clear();
    for (int i = 0; i < N; ++i) {
      absl::StatusOr<Eigen::MatrixXd> m = get(i);
      if (!m.ok()) return m.status();
      for (Eigen::Index f = 0; f < m->rows(); f += options.frame_stride) {
        rows.push_back(m->row(f));
        labels->push_back(data.clips[i].content);
        folds->push_back((*clip_fold)[i]);
      }
    }
    x->resize(static_cast<Eigen::Index>(rows.size()), rows.empty() ? 0 : rows[0].size());
    for (size_t r = 0; r < rows.size(); ++r) x->row(static_cast<Eigen::Index>(r)) = rows[r];
    return absl::OkStatus();
  };
  {
    Eigen::MatrixXd x;
    std::vector<int> labels, folds;
    absl::Status st = frames_of([&](int i) -> absl::StatusOr<Eigen::MatrixXd> { return data.clips[i].frames; },
                                &x, &labels, &folds);
    if (!st.ok()) return st;
    report.raw_separability = FoldedAccuracy(x, labels, folds, sep_folds);
    say(absl::StrFormat("separability of raw postures: %.3f", report.raw_separability));
  }

  // Aggregate rows.
  for (size_t m = 0; m < methods.size(); ++m) {
    const std::vector<int> ranks = methods[m].rank_dependent ? options.ranks : std::vector<int>{0};
    for (int k : ranks) {
      MethodResult row;
      row.method = methods[m].name;
      row.rank = k;
      double err = 0, copy = 0, rmse = 0, train = 0, ms = 0;
      int hits_s = 0, hits_c = 0, n = 0, n_rmse = 0, n_train = 0;
      std::set<int> folds_seen;
      std::vector<int> sh(S, 0), ch(S, 0), cnt(S, 0);
      std::vector<std::vector<Eigen::RowVectorXd>> by_target(S);
      std::set<std::string> notes;
      for (const ItemResult& r : results) {
        if (r.method != static_cast<int>(m) || r.rank != k) continue;
        train += r.train_s;
        ++n_train;
        folds_seen.insert(r.fold);
        if (!r.failure.empty()) {
          row.failures += static_cast<int>(report.folds[r.fold].sources.size());
          notes.insert(r.failure);
          continue;
        }
        if (std::isfinite(r.rmse)) {
          rmse += r.rmse;
          ++n_rmse;
        }
        for (const auto& note : r.notes) notes.insert(note);
        const Fold& fold = report.folds[r.fold];
        for (const Translation& t : r.translations) {
          if (!t.ok) {
            ++row.failures;
            notes.insert(t.failure);
            continue;
          }
          ++n;
          err += t.error;
          copy += t.copy_error;
          ms += t.ms;
          const bool s_ok = t.predicted_style == fold.style;
          const bool c_ok = t.predicted_content == fold.content;
          hits_s += s_ok;
          hits_c += c_ok;
          sh[fold.style] += s_ok;
          ch[fold.style] += c_ok;
          ++cnt[fold.style];
          by_target[fold.style].push_back(zscore(t.descriptor.transpose()));
        }
      }
      row.translations = n;
      row.folds = static_cast<int>(folds_seen.size());
      row.rmse = n_rmse > 0 ? rmse / n_rmse : kNaN;
      row.error = n > 0 ? err / n : kNaN;
      row.ratio = copy > 0 ? err / copy : kNaN;
      row.sra = n > 0 ? static_cast<double>(hits_s) / n : kNaN;
      row.cra = n > 0 ? static_cast<double>(hits_c) / n : kNaN;
      row.hmean = row.sra + row.cra > 0 ? 2 * row.sra * row.cra / (row.sra + row.cra) : 0;
      row.train_s = n_train > 0 ? train / n_train : kNaN;
      row.translate_ms = n > 0 ? ms / n : kNaN;
      for (int s = 0; s < S; ++s) {
        row.sra_by_style.push_back(cnt[s] > 0 ? static_cast<double>(sh[s]) / cnt[s] : kNaN);
        row.cra_by_style.push_back(cnt[s] > 0 ? static_cast<double>(ch[s]) / cnt[s] : kNaN);
      }
      // FD per target style, averaged.
      double fd = 0;
      int nfd = 0;
      for (int s = 0; s < S; ++s) {
        if (by_target[s].size() < 2) continue;
        std::vector<int> real;
        for (int i = 0; i < N; ++i) {
          if (data.clips[i].style == s) real.push_back(i);
        }
        if (real.size() < 2) continue;
        Eigen::MatrixXd a(by_target[s].size(), desc.cols()), b(real.size(), desc.cols());
        for (size_t i = 0; i < by_target[s].size(); ++i) a.row(i) = by_target[s][i];
        for (size_t i = 0; i < real.size(); ++i) b.row(i) = zscore(desc.row(real[i]));
        absl::StatusOr<eval::Gaussian> ga = eval::GaussianStats(a, {.ridge = 0.01});
        absl::StatusOr<eval::Gaussian> gb = eval::GaussianStats(b, {.ridge = 0.01});
        if (!ga.ok() || !gb.ok()) continue;
        absl::StatusOr<double> d = eval::FrechetDistance(*ga, *gb);
        if (!d.ok()) continue;
        fd += *d;
        ++nfd;
      }
      row.fd = nfd > 0 ? fd / nfd : kNaN;
      row.notes.assign(notes.begin(), notes.end());
      // Separability of this method's codes, from a model on all clips.
      row.separability = kNaN;
      std::unique_ptr<TranslationMethod> full = methods[m].make(std::max(k, 1));
      if (full->Train(data.clips, S, M).ok()) {
        // Methods without codes fail on the first clip (kUnimplemented): NaN.
        Eigen::MatrixXd x;
        std::vector<int> labels, folds;
        absl::Status st =
            frames_of([&](int i) { return full->Codes(data.clips[i]); }, &x, &labels, &folds);
        if (st.ok()) row.separability = FoldedAccuracy(x, labels, folds, sep_folds);
      }
      say(absl::StrFormat("%-18s %s SRA %.3f CRA %.3f hmean %.3f error %.4f sep %.3f", row.method,
                          k > 0 ? absl::StrCat("k=", k) : std::string("   "), row.sra, row.cra,
                          row.hmean, row.error, row.separability));
      report.rows.push_back(std::move(row));
    }
  }

  // The ceiling: held-out real clips on the same classifiers.
  {
    MethodResult row;
    row.method = "real";
    row.rmse = row.separability = row.ratio = row.fd = row.train_s = row.translate_ms = kNaN;
    int hs = 0, hc = 0, n = 0;
    std::vector<int> sh(S, 0), ch(S, 0), cnt(S, 0);
    for (int f = 0; f < F; ++f) {
      const Fold& fold = report.folds[f];
      for (int h : fold.held_out) {
        Translation t;
        classify(f, desc.row(h), &t);
        const bool s_ok = t.predicted_style == fold.style, c_ok = t.predicted_content == fold.content;
        hs += s_ok;
        hc += c_ok;
        sh[fold.style] += s_ok;
        ch[fold.style] += c_ok;
        ++cnt[fold.style];
        ++n;
      }
    }
    row.translations = n;
    row.folds = F;
    row.error = 0;
    row.sra = n > 0 ? static_cast<double>(hs) / n : kNaN;
    row.cra = n > 0 ? static_cast<double>(hc) / n : kNaN;
    row.hmean = row.sra + row.cra > 0 ? 2 * row.sra * row.cra / (row.sra + row.cra) : 0;
    for (int s = 0; s < S; ++s) {
      row.sra_by_style.push_back(cnt[s] > 0 ? static_cast<double>(sh[s]) / cnt[s] : kNaN);
      row.cra_by_style.push_back(cnt[s] > 0 ? static_cast<double>(ch[s]) / cnt[s] : kNaN);
    }
    report.rows.push_back(std::move(row));
  }
  report.seconds = SecondsSince(start);
  return report;
}

}  // namespace toonstyle::harness
