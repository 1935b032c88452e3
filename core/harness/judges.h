// The judges of one fold of the style-translation evaluation
// (evaluation.md, "Metrics" and "Judges that a translation method cannot
// write"), built from the fold's real clips only (FoldClips: nothing they
// fit sees the held-out cell, except the ground truth, which is the
// held-out cell by definition):
//   - ground truth: DTW per-joint error (template units) and bone-angle
//     error (degrees, eval::CompareAngles) to the held-out clips of (s, m);
//   - classifier 1: 1-NN in an LDA metric on eval::ClipDescriptor (mean
//     posture, spread, speeds, frequencies, root velocity), content from the
//     descriptor, style from the descriptor minus its content's mean;
//   - classifier 2: the same machinery on eval::DynamicsDescriptor (spectra,
//     coordination, angle dynamics: nothing a moment transfer writes);
//   - retrieval: the rank of style s among the styles' real clips of content
//     m by DTW cost on bone angles (eval::RetrievalRank);
//   - fd: Frechet distance of the translation's z-scored descriptor (a point)
//     to the Gaussian of the target style's real training clips, z-scored on
//     the fold's training clips;
//   - the plausibility gate (eval::PassesGate) against the source clip.
// Classifier training sets are every real clip but the held-out ones; the
// source is one of them, so the copy baseline scores SRA 0 / CRA 1 exactly.
//
// Thread-safety: FoldJudges is immutable after Build; Judge may be called
// from several threads at once.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/eval/clip_features.h"
#include "core/eval/knn.h"
#include "core/eval/lda.h"
#include "core/eval/plausibility.h"
#include "core/harness/dataset.h"
#include "core/harness/rivals.h"

namespace toonstyle::harness {

// What the judges need of one real clip, computed once per unification.
struct ClipEvidence {
  Eigen::VectorXd descriptor;  // eval::ClipDescriptor
  Eigen::VectorXd dynamics;    // eval::DynamicsDescriptor
  Eigen::MatrixXd angles;      // eval::AngleFeatures
};
absl::StatusOr<ClipEvidence> GatherEvidence(const Eigen::MatrixXd& frames, const Eigen::MatrixXd& root,
                                            double fps);

struct JudgeOptions {
  // Shrinkage of the classifiers' LDA metric (eval::LdaProjection): a fixed,
  // data-independent regularization for ~100-200 clips in ~100 dimensions.
  double lda_shrinkage = 0.1;
  double fd_ridge = 0.01;
  eval::PlausibilityOptions gate;
};

inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

struct Verdict {
  // Ground truth, means over the reference clips; NaN when there is none (a
  // real clip whose cell has a single take).
  double error = kNotMeasured;        // DTW mean per-joint distance
  double angle_error = kNotMeasured;  // degrees along the angle DTW path
  // Predicted labels (-1: not classified).
  int style1 = -1, content1 = -1;  // classifier 1
  int style2 = -1, content2 = -1;  // classifier 2
  int rank = 0;  // retrieval rank of the target style (1 = nearest); 0 = n/a
  int ranked = 0;  // number of styles ranked
  double fd = kNotMeasured;
  eval::Plausibility plausibility;
  bool gate = true;
  std::string gate_why;  // why the gate failed
};

class FoldJudges {
 public:
  // clips: the fold's view (FoldClips); evidence: GatherEvidence of those
  // clips (index-aligned). Both are kept by pointer and must outlive the
  // judges. Errors: a classifier that cannot be fitted (fewer
  // than two labels among the training clips).
  static absl::StatusOr<FoldJudges> Build(const std::vector<LabeledClip>& clips,
                                          const std::vector<ClipEvidence>& evidence,
                                          const Fold& fold, int num_styles, int num_contents,
                                          const JudgeOptions& options = {});

  // A translation of clips[source] (one of fold.sources) into fold.style.
  // t.root empty: the source's root (resampled to the translation's length).
  absl::StatusOr<Verdict> Judge(const TranslatedClip& t, int source) const;

  // A held-out clip itself, the `real` row: ground truth against the other
  // held-out takes (none: NaN), retrieval without the clip itself (the other
  // takes of the cell stand for style s; none: rank 0), the gate against the
  // fold's first source.
  absl::StatusOr<Verdict> JudgeReal(int held_out) const;

  const Fold& fold() const { return fold_; }

 private:
  struct Classifier {
    std::optional<eval::LdaProjection> content_lda, style_lda;
    std::optional<eval::KnnClassifier> content, style;
    Eigen::MatrixXd content_mean;  // #contents by dim
    void Predict(const Eigen::VectorXd& d, int content_of_query, int* style, int* content) const;
  };
  static absl::StatusOr<Classifier> Fit(const std::vector<Eigen::VectorXd>& x,
                                        const std::vector<int>& style,
                                        const std::vector<int>& content, int num_contents,
                                        double shrinkage);
  absl::StatusOr<Verdict> JudgeClip(const Eigen::MatrixXd& frames, const Eigen::MatrixXd& root,
                                    double fps, const ClipEvidence& ev,
                                    const std::vector<int>& references, int exclude,
                                    const eval::Plausibility& source_plausibility) const;

  const std::vector<LabeledClip>* clips_ = nullptr;
  const std::vector<ClipEvidence>* evidence_ = nullptr;
  Fold fold_;
  int num_styles_ = 0;
  JudgeOptions options_;
  Classifier first_, second_;
  Eigen::RowVectorXd z_mean_, z_scale_;
  eval::Gaussian target_style_;  // z-scored descriptors of style s (training clips)
  std::vector<int> candidates_;  // real clips of content m, every style
  std::vector<eval::Plausibility> source_plausibility_;  // per fold.sources entry
};

}  // namespace toonstyle::harness
