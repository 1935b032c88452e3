// k-nearest-neighbour classification and stratified k-fold cross-validation
// (evaluation.md "Style translation": class separability of codes, style and
// content recognition of translated clips; the paper's 10-fold protocol).
//
// Distances are Euclidean, optionally after z-scoring every feature with the
// mean and standard deviation of the training set (fitted on the training
// fold only during cross-validation, so no test statistics leak in).
//
// Determinism, so that every figure can be rerun exactly:
// - neighbours are ranked by distance, equal distances by the smaller label,
//   then by the smaller training index;
// - the label with the most votes among the k nearest wins; a tie in votes
//   goes to the tied label whose nearest member is nearer, and if those are
//   equally near, to the smaller label;
// - folds come from a splitmix64 shuffle (same numbers on every platform and
//   standard library), seeded by the caller.
//
// Thread-safety: KnnClassifier is an immutable value after Fit; const methods
// may be called from many threads at once. Free functions are pure.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace toonstyle::eval {

// Returned by Predict for a query of the wrong dimension (labels are >= 0).
inline constexpr int kInvalidLabel = -1;

struct KnnOptions {
  // Z-score each feature with the training set's mean and standard deviation
  // (features with zero spread are only centred).
  bool standardize = false;
};

class KnnClassifier {
 public:
  // features: #samples by dim training points; labels: one per sample, each
  // >= 0; 1 <= k <= #samples. Errors name the offending sample/feature.
  static absl::StatusOr<KnnClassifier> Fit(const Eigen::MatrixXd& features,
                                           const std::vector<int>& labels,
                                           int k,
                                           const KnnOptions& options = {});

  // Label of one query (1 by dim), or kInvalidLabel if its size is not dim.
  int Predict(const Eigen::RowVectorXd& query) const;
  // Labels of #queries by dim queries; all kInvalidLabel on a size mismatch.
  std::vector<int> Predict(const Eigen::MatrixXd& queries) const;
  // Eigen expressions (x.row(i), a Constant, ...) convert to both of the
  // above; pick by shape at compile time: one row -> int, else all rows.
  template <typename Derived>
  auto Predict(const Eigen::MatrixBase<Derived>& queries) const {
    if constexpr (Derived::RowsAtCompileTime == 1) {
      return Predict(Eigen::RowVectorXd(queries));
    } else {
      return Predict(Eigen::MatrixXd(queries));
    }
  }

  int k() const { return k_; }
  int dim() const { return static_cast<int>(train_.cols()); }
  int num_samples() const { return static_cast<int>(train_.rows()); }

 private:
  KnnClassifier() = default;

  Eigen::MatrixXd train_;        // #samples by dim, already standardized
  std::vector<int> labels_;      // one per row of train_
  Eigen::RowVectorXd mean_;      // subtracted before scale_ (zeros if off)
  Eigen::RowVectorXd inv_scale_; // 1 / std per feature (ones if off)
  int k_ = 1;
};

// Fold index (0..folds-1) of each sample: within each label the samples are
// shuffled (splitmix64 seeded with `seed`) and dealt round-robin, continuing
// the deal across labels so fold sizes differ by at most one. Every fold
// holds every label that has at least `folds` samples.
// Errors: folds < 2, folds > #samples, a negative label.
absl::StatusOr<std::vector<int>> StratifiedFolds(const std::vector<int>& labels,
                                                 int folds, uint64_t seed);

// Predicted label of every sample when its fold is held out and a k-NN
// classifier is fitted on the other folds. Errors: those of StratifiedFolds
// and Fit (including a training fold smaller than k).
absl::StatusOr<std::vector<int>> CrossValidatedPredictions(
    const Eigen::MatrixXd& features, const std::vector<int>& labels,
    int folds = 10, int k = 1, uint64_t seed = 1,
    const KnnOptions& options = {});

// Share of samples whose cross-validated prediction equals their label.
absl::StatusOr<double> CrossValidatedAccuracy(
    const Eigen::MatrixXd& features, const std::vector<int>& labels,
    int folds = 10, int k = 1, uint64_t seed = 1,
    const KnnOptions& options = {});

}  // namespace toonstyle::eval
