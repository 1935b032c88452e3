#include "core/eval/knn.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

namespace toonstyle::eval {
namespace {

// splitmix64 (Steele, Lea & Flood 2014): a tiny generator whose output is
// fixed by its definition, unlike std::uniform_int_distribution.
uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Integer in [0, n); the modulo bias (< n / 2^64) is immaterial here.
uint64_t Below(uint64_t* state, uint64_t n) { return SplitMix64(state) % n; }

}  // namespace

absl::StatusOr<KnnClassifier> KnnClassifier::Fit(
    const Eigen::MatrixXd& features, const std::vector<int>& labels, int k,
    const KnnOptions& options) {
  const Eigen::Index n = features.rows();
  if (n == 0 || features.cols() == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "kNN: no training data (%d samples by %d features)", n,
        features.cols()));
  }
  if (static_cast<Eigen::Index>(labels.size()) != n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "kNN: %d labels for %d samples", labels.size(), n));
  }
  if (k < 1 || k > n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "kNN: k = %d must be between 1 and the %d training samples", k, n));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (labels[i] < 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "kNN: label of sample %d is %d; labels must be >= 0", i, labels[i]));
    }
    for (Eigen::Index c = 0; c < features.cols(); ++c) {
      if (!std::isfinite(features(i, c))) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "kNN: sample %d feature %d is not finite", i, c));
      }
    }
  }
  KnnClassifier knn;
  knn.k_ = k;
  knn.labels_ = labels;
  knn.mean_ = Eigen::RowVectorXd::Zero(features.cols());
  knn.inv_scale_ = Eigen::RowVectorXd::Ones(features.cols());
  if (options.standardize) {
    knn.mean_ = features.colwise().mean();
    const Eigen::MatrixXd centred = features.rowwise() - knn.mean_;
    for (Eigen::Index c = 0; c < features.cols(); ++c) {
      const double sd =
          std::sqrt(centred.col(c).squaredNorm() / static_cast<double>(n));
      if (sd > 1e-12) knn.inv_scale_(c) = 1.0 / sd;
    }
  }
  knn.train_ = ((features.rowwise() - knn.mean_).array().rowwise() *
                knn.inv_scale_.array())
                   .matrix();
  return knn;
}

int KnnClassifier::Predict(const Eigen::RowVectorXd& query) const {
  if (query.size() != train_.cols() || !query.allFinite()) {
    return kInvalidLabel;
  }
  const Eigen::RowVectorXd q =
      ((query - mean_).array() * inv_scale_.array()).matrix();
  // (squared distance, label, index): the order of the tie-breaking rules.
  std::vector<std::tuple<double, int, int>> ranked(train_.rows());
  for (Eigen::Index i = 0; i < train_.rows(); ++i) {
    ranked[i] = {(train_.row(i) - q).squaredNorm(), labels_[i],
                 static_cast<int>(i)};
  }
  std::partial_sort(ranked.begin(), ranked.begin() + k_, ranked.end());
  // label -> (votes, nearest squared distance)
  std::map<int, std::pair<int, double>> votes;
  for (int r = 0; r < k_; ++r) {
    const auto& [d2, label, index] = ranked[r];
    auto [it, inserted] = votes.try_emplace(label, 0, d2);
    ++it->second.first;
  }
  int best_label = kInvalidLabel;
  int best_votes = -1;
  double best_near = 0.0;
  for (const auto& [label, v] : votes) {  // ascending label
    if (v.first > best_votes ||
        (v.first == best_votes && v.second < best_near)) {
      best_label = label, best_votes = v.first, best_near = v.second;
    }
  }
  return best_label;
}

std::vector<int> KnnClassifier::Predict(const Eigen::MatrixXd& queries) const {
  std::vector<int> out(queries.rows(), kInvalidLabel);
  if (queries.cols() != train_.cols()) return out;
  for (Eigen::Index i = 0; i < queries.rows(); ++i) {
    out[i] = Predict(Eigen::RowVectorXd(queries.row(i)));
  }
  return out;
}

absl::StatusOr<std::vector<int>> StratifiedFolds(const std::vector<int>& labels,
                                                 int folds, uint64_t seed) {
  const int n = static_cast<int>(labels.size());
  if (folds < 2 || folds > n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "cross-validation: %d folds for %d samples; need 2 <= folds <= "
        "samples",
        folds, n));
  }
  std::map<int, std::vector<int>> by_label;  // ascending label: fixed order
  for (int i = 0; i < n; ++i) {
    if (labels[i] < 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "cross-validation: label of sample %d is %d; labels must be >= 0", i,
          labels[i]));
    }
    by_label[labels[i]].push_back(i);
  }
  uint64_t state = seed;
  std::vector<int> fold_of(n, 0);
  int next = 0;
  for (auto& [label, members] : by_label) {
    for (size_t i = members.size(); i > 1; --i) {  // Fisher-Yates
      std::swap(members[i - 1], members[Below(&state, i)]);
    }
    for (int idx : members) {
      fold_of[idx] = next;
      next = (next + 1) % folds;
    }
  }
  return fold_of;
}

absl::StatusOr<std::vector<int>> CrossValidatedPredictions(
    const Eigen::MatrixXd& features, const std::vector<int>& labels, int folds,
    int k, uint64_t seed, const KnnOptions& options) {
  if (static_cast<Eigen::Index>(labels.size()) != features.rows()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "cross-validation: %d labels for %d samples", labels.size(),
        features.rows()));
  }
  absl::StatusOr<std::vector<int>> fold_of =
      StratifiedFolds(labels, folds, seed);
  if (!fold_of.ok()) return fold_of.status();
  std::vector<int> predicted(labels.size(), kInvalidLabel);
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train_rows, test_rows, train_labels;
    for (int i = 0; i < static_cast<int>(labels.size()); ++i) {
      if ((*fold_of)[i] == f) {
        test_rows.push_back(i);
      } else {
        train_rows.push_back(i);
        train_labels.push_back(labels[i]);
      }
    }
    Eigen::MatrixXd train(train_rows.size(), features.cols());
    for (size_t r = 0; r < train_rows.size(); ++r) {
      train.row(r) = features.row(train_rows[r]);
    }
    absl::StatusOr<KnnClassifier> knn =
        KnnClassifier::Fit(train, train_labels, k, options);
    if (!knn.ok()) {
      return absl::Status(knn.status().code(),
                          absl::StrFormat("fold %d of %d: %s", f, folds,
                                          knn.status().message()));
    }
    for (int i : test_rows) {
      predicted[i] = knn->Predict(Eigen::RowVectorXd(features.row(i)));
    }
  }
  return predicted;
}

absl::StatusOr<double> CrossValidatedAccuracy(
    const Eigen::MatrixXd& features, const std::vector<int>& labels, int folds,
    int k, uint64_t seed, const KnnOptions& options) {
  absl::StatusOr<std::vector<int>> predicted =
      CrossValidatedPredictions(features, labels, folds, k, seed, options);
  if (!predicted.ok()) return predicted.status();
  int correct = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    correct += (*predicted)[i] == labels[i] ? 1 : 0;
  }
  return static_cast<double>(correct) / static_cast<double>(labels.size());
}

}  // namespace toonstyle::eval
