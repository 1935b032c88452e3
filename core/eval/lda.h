// Linear discriminant analysis as a metric for nearest-neighbour
// classification (evaluation.md "Style translation": SRA / CRA).
//
// Clip descriptors mix what a classifier should see with what it should
// ignore: a content classifier must not be swayed by the large posture and
// tempo differences between styles, nor a style classifier by content. LDA
// (Fisher 1936; Rao 1948) finds the directions that separate the labels
// relative to the spread within each label, so 1-NN in its space compares
// clips by what distinguishes the labels. The training points keep their
// identity under the map, so a query equal to a training point is still at
// distance 0 from it (the copy baseline stays at SRA 0 / CRA 1).
//
// Fit: features are z-scored (training mean and std; constant features only
// centred), the within-class scatter S_w (1/n) is shrunk towards a multiple
// of the identity, S = (1 - shrinkage) S_w + shrinkage tr(S_w)/d I (Ledoit &
// Wolf style regularization for few samples in many dimensions), and the
// top min(#labels - 1, d) generalized eigenvectors of (S_b, S) span the
// projection, each scaled to unit within-class variance.
//
// Thread-safety: an immutable value after Fit.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace toonstyle::eval {

class LdaProjection {
 public:
  // features: #samples by d; labels >= 0, one per sample, at least 2
  // distinct; shrinkage in (0, 1]. Errors name the offending field.
  static absl::StatusOr<LdaProjection> Fit(const Eigen::MatrixXd& features,
                                           const std::vector<int>& labels,
                                           double shrinkage = 0.1);

  // #rows by dims() projections of #rows by d inputs (row vectors).
  Eigen::MatrixXd Apply(const Eigen::MatrixXd& x) const;
  int dims() const { return static_cast<int>(w_.cols()); }
  int input_dim() const { return static_cast<int>(w_.rows()); }

 private:
  LdaProjection() = default;
  Eigen::RowVectorXd mean_, inv_scale_;
  Eigen::MatrixXd w_;  // d by dims
};

}  // namespace toonstyle::eval
