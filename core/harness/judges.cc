// The judges of one fold (judges.h).
#include "core/harness/judges.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/eval/bone_angles.h"
#include "core/eval/clip_features.h"
#include "core/eval/dynamics_features.h"
#include "core/motion/dtw.h"
#include "core/motion/resample.h"
#include "core/skeleton/unify.h"

namespace toonstyle::harness {
namespace {

Eigen::MatrixXd Stack(const std::vector<Eigen::VectorXd>& rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), rows.empty() ? 0 : rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
  return m;
}

}  // namespace

absl::StatusOr<ClipEvidence> GatherEvidence(const Eigen::MatrixXd& frames, const Eigen::MatrixXd& root,
                                            double fps) {
  ClipEvidence e;
  const Eigen::MatrixXd* r = root.rows() == frames.rows() ? &root : nullptr;
  absl::StatusOr<Eigen::VectorXd> d = eval::ClipDescriptor(frames, fps, r);
  if (!d.ok()) return d.status();
  absl::StatusOr<Eigen::VectorXd> y = eval::DynamicsDescriptor(frames, fps, r);
  if (!y.ok()) return y.status();
  e.descriptor = *std::move(d);
  e.dynamics = *std::move(y);
  e.angles = eval::AngleFeatures(frames);
  return e;
}

void FoldJudges::Classifier::Predict(const Eigen::VectorXd& d, int content_of_query, int* style,
                                     int* content) const {
  const Eigen::RowVectorXd row = d.transpose();
  *content = this->content->Predict(Eigen::RowVectorXd(content_lda->Apply(row)));
  *style = this->style->Predict(
      Eigen::RowVectorXd(style_lda->Apply(Eigen::RowVectorXd(row - content_mean.row(content_of_query)))));
}

absl::StatusOr<FoldJudges::Classifier> FoldJudges::Fit(const std::vector<Eigen::VectorXd>& rows,
                                                       const std::vector<int>& style,
                                                       const std::vector<int>& content,
                                                       int num_contents, double shrinkage) {
  Classifier c;
  const Eigen::MatrixXd x = Stack(rows);
  c.content_mean = Eigen::MatrixXd::Zero(num_contents, x.cols());
  Eigen::VectorXd count = Eigen::VectorXd::Zero(num_contents);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    c.content_mean.row(content[i]) += x.row(i);
    count(content[i]) += 1;
  }
  for (int m = 0; m < num_contents; ++m) {
    if (count(m) > 0) c.content_mean.row(m) /= count(m);
  }
  Eigen::MatrixXd centred = x;
  for (Eigen::Index i = 0; i < x.rows(); ++i) centred.row(i) -= c.content_mean.row(content[i]);
  absl::StatusOr<eval::LdaProjection> cl = eval::LdaProjection::Fit(x, content, shrinkage);
  if (!cl.ok()) return cl.status();
  absl::StatusOr<eval::LdaProjection> sl = eval::LdaProjection::Fit(centred, style, shrinkage);
  if (!sl.ok()) return sl.status();
  absl::StatusOr<eval::KnnClassifier> ck = eval::KnnClassifier::Fit(cl->Apply(x), content, 1);
  if (!ck.ok()) return ck.status();
  absl::StatusOr<eval::KnnClassifier> sk = eval::KnnClassifier::Fit(sl->Apply(centred), style, 1);
  if (!sk.ok()) return sk.status();
  c.content_lda = *std::move(cl);
  c.style_lda = *std::move(sl);
  c.content = *std::move(ck);
  c.style = *std::move(sk);
  return c;
}

absl::StatusOr<FoldJudges> FoldJudges::Build(const std::vector<LabeledClip>& clips,
                                             const std::vector<ClipEvidence>& evidence,
                                             const Fold& fold, int num_styles, int num_contents,
                                             const JudgeOptions& options) {
  FoldJudges j;
  j.clips_ = &clips;
  j.evidence_ = &evidence;
  j.fold_ = fold;
  j.num_styles_ = num_styles;
  j.options_ = options;
  std::vector<bool> held(clips.size(), false);
  for (int h : fold.held_out) held[h] = true;
  std::vector<Eigen::VectorXd> d1, d2;
  std::vector<int> style, content;
  for (size_t i = 0; i < clips.size(); ++i) {
    if (held[i]) continue;
    d1.push_back(evidence[i].descriptor);
    d2.push_back(evidence[i].dynamics);
    style.push_back(clips[i].style);
    content.push_back(clips[i].content);
  }
  absl::StatusOr<Classifier> a = Fit(d1, style, content, num_contents, options.lda_shrinkage);
  if (!a.ok()) return absl::Status(a.status().code(), absl::StrCat("classifier 1: ", a.status().message()));
  absl::StatusOr<Classifier> b = Fit(d2, style, content, num_contents, options.lda_shrinkage);
  if (!b.ok()) return absl::Status(b.status().code(), absl::StrCat("classifier 2: ", b.status().message()));
  j.first_ = *std::move(a);
  j.second_ = *std::move(b);
  // z-scoring for the FD, on the training clips only.
  const Eigen::MatrixXd x = Stack(d1);
  j.z_mean_ = x.colwise().mean();
  j.z_scale_ = ((x.rowwise() - j.z_mean_).array().square().colwise().sum() /
                std::max<double>(1.0, static_cast<double>(x.rows()) - 1))
                   .sqrt();
  for (Eigen::Index c = 0; c < j.z_scale_.size(); ++c)
    j.z_scale_(c) = j.z_scale_(c) > 1e-12 ? 1.0 / j.z_scale_(c) : 1.0;
  std::vector<Eigen::VectorXd> target;
  for (size_t i = 0; i < d1.size(); ++i) {
    if (style[i] != fold.style) continue;
    target.push_back(((d1[i].transpose() - j.z_mean_).array() * j.z_scale_.array()).matrix().transpose());
  }
  if (!target.empty()) {
    absl::StatusOr<eval::Gaussian> g = eval::GaussianStats(Stack(target), {.ridge = options.fd_ridge});
    if (!g.ok()) return g.status();
    j.target_style_ = *std::move(g);
  }
  for (size_t i = 0; i < clips.size(); ++i) {
    if (clips[i].content == fold.content) j.candidates_.push_back(static_cast<int>(i));
  }
  const BodyProportion body = TemplateProportion();
  for (int s : fold.sources) {
    j.source_plausibility_.push_back(
        eval::MeasurePlausibility(clips[s].frames, clips[s].root, clips[s].fps, body, options.gate));
  }
  return j;
}

absl::StatusOr<Verdict> FoldJudges::JudgeClip(const Eigen::MatrixXd& frames, const Eigen::MatrixXd& root,
                                              double fps, const ClipEvidence& ev,
                                              const std::vector<int>& references, int exclude,
                                              const eval::Plausibility& source_plausibility) const {
  const std::vector<LabeledClip>& clips = *clips_;
  Verdict v;
  if (!references.empty()) {
    double err = 0, ang = 0;
    for (int h : references) {
      absl::StatusOr<motion::DtwResult> d = motion::Dtw(frames, clips[h].frames);
      if (!d.ok()) return d.status();
      absl::StatusOr<eval::AngleComparison> a =
          eval::CompareAngles(ev.angles, (*evidence_)[h].angles, /*features=*/true);
      if (!a.ok()) return a.status();
      err += d->mean_cost;
      ang += a->error_deg;
    }
    v.error = err / static_cast<double>(references.size());
    v.angle_error = ang / static_cast<double>(references.size());
  }
  first_.Predict(ev.descriptor, fold_.content, &v.style1, &v.content1);
  second_.Predict(ev.dynamics, fold_.content, &v.style2, &v.content2);
  std::vector<std::vector<double>> costs(num_styles_);
  for (int c : candidates_) {
    if (c == exclude) continue;
    absl::StatusOr<eval::AngleComparison> a =
        eval::CompareAngles(ev.angles, (*evidence_)[c].angles, /*features=*/true);
    if (!a.ok()) return a.status();
    costs[clips[c].style].push_back(a->dtw_cost);
  }
  v.rank = eval::RetrievalRank(costs, fold_.style);
  for (const auto& c : costs) v.ranked += !c.empty();
  if (target_style_.mean.size() > 0) {
    const Eigen::VectorXd z =
        ((ev.descriptor.transpose() - z_mean_).array() * z_scale_.array()).matrix().transpose();
    absl::StatusOr<double> fd = eval::FrechetDistance(
        z, Eigen::MatrixXd::Zero(z.size(), z.size()), target_style_.mean, target_style_.covariance);
    if (fd.ok()) v.fd = *fd;
  }
  v.plausibility = eval::MeasurePlausibility(frames, root, fps, TemplateProportion(), options_.gate);
  v.gate = eval::PassesGate(v.plausibility, source_plausibility, options_.gate, &v.gate_why);
  return v;
}

absl::StatusOr<Verdict> FoldJudges::Judge(const TranslatedClip& t, int source) const {
  const std::vector<LabeledClip>& clips = *clips_;
  const auto it = std::find(fold_.sources.begin(), fold_.sources.end(), source);
  if (it == fold_.sources.end())
    return absl::InvalidArgumentError(absl::StrCat("clip ", source, " is not a source of this fold"));
  const LabeledClip& src = clips[source];
  if (t.frames.rows() < 2 || t.frames.cols() != kClipColumns || !t.frames.allFinite())
    return absl::InvalidArgumentError(absl::StrCat("translation is ", t.frames.rows(), " by ",
                                                   t.frames.cols(), " or not finite"));
  Eigen::MatrixXd root = t.root;
  if (root.size() == 0) {
    root = src.root.rows() == t.frames.rows() ? src.root
                                              : motion::ResampleLinear(src.root, static_cast<int>(t.frames.rows()));
  }
  if (root.rows() != t.frames.rows() || root.cols() != 2 || !root.allFinite())
    return absl::InvalidArgumentError("translation root is not a finite #frames by 2 matrix");
  absl::StatusOr<ClipEvidence> ev = GatherEvidence(t.frames, root, src.fps);
  if (!ev.ok()) return ev.status();
  return JudgeClip(t.frames, root, src.fps, *ev, fold_.held_out, /*exclude=*/-1,
                   source_plausibility_[it - fold_.sources.begin()]);
}

absl::StatusOr<Verdict> FoldJudges::JudgeReal(int held_out) const {
  const std::vector<LabeledClip>& clips = *clips_;
  std::vector<int> others;
  for (int h : fold_.held_out) {
    if (h != held_out) others.push_back(h);
  }
  const LabeledClip& c = clips[held_out];
  return JudgeClip(c.frames, c.root, c.fps, (*evidence_)[held_out], others, held_out,
                   source_plausibility_.front());
}

}  // namespace toonstyle::harness
