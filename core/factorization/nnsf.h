// NNSF training over several characters, the class term (Eq. 6-8) and style
// translation (nnsf.md sections 3-5). In `paper` mode:
//   1. Algorithm 1 on all characters' frames pooled -> V_pooled;
//   2. every V_c starts from V_pooled (and U_c from its pooled codes), then
//      Algorithm 1 per character, so component j means the same in all V_c;
//   3. P (Eq. 6) and W* (Eq. 8) from the stacked codes; beta does not change
//      U or V ("two independent parts").
// The other modes (nnsf_options.h) replace step 2: `coupled` and `proximal`
// run the extended Algorithm 1 (extended.h) per character with the class or
// the proximity term; `aligned` stacks every row of NnsfData::aligned into
// one masked matrix [X_1 | ... | X_C] ~ U [V_1 | ... | V_C], so aligned
// frames share a code, then encodes each character's frames with its V_c.
// Algorithm 1 itself is in sparse_coding.cc.
//
// Thread-safety: the functions are reentrant; concurrent calls must not share
// output arguments.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

#include "core/factorization/nnsf_options.h"
#include "core/factorization/sparse_coding.h"

namespace toonstyle::nnsf {

struct NnsfData {
  std::vector<Eigen::MatrixXd> X;       // per character, #frames_c by d, >= 0
  std::vector<Eigen::VectorXi> labels;  // per character, #frames_c class indices in [0, num_classes)
  int num_classes = 0;                  // r
  // Mode "aligned" only: #rows by #characters; row i lists, for every
  // character c, the frame of X[c] aligned in time with the others (same
  // motion class, e.g. along DTW paths to a pivot clip), or -1 where c has
  // no such frame. Every row needs >= 1 frame, every character >= 1 row.
  Eigen::MatrixXi aligned;
};

struct NnsfModel {
  std::vector<Eigen::MatrixXd> U;  // per character, #frames_c by k, rows unit norm
  std::vector<Eigen::MatrixXd> V;  // per character, k by d (style weights)
  Eigen::MatrixXd V_pooled;        // k by d, the common starting point
  Eigen::MatrixXd W;               // r by k, Eq. 8
  Eigen::MatrixXd P;               // k by k, Eq. 6
};

struct TrainSummary {
  Summary pooled;
  std::vector<Summary> per_character;  // "aligned": each character's encoding
  Summary aligned;                     // "aligned": the joint factorization
  double objective = 0;   // Eq. 5 total, including beta * class_term
  double class_term = 0;  // ||U~ W^T - Y||_F^2
  double seconds = 0;
};

// Trains *model from data (see the header comment). Progress stages:
// "pooled", "character <index>", "class term". A callback returning false
// stops training with a CANCELLED status (model partly filled).
absl::StatusOr<TrainSummary> TrainNnsf(const NnsfData& data, const NnsfOptions& options,
                                       NnsfModel* model, const ProgressCallback& cb = {});

// Eq. 6: M = U^T U / n (k by k), a_1..a_r its top r eigenvectors,
// P = sum_i psi_i a_i a_i^T (psi empty = all 1; r is clamped to k).
// U_stacked: #frames (all characters) by k.
Eigen::MatrixXd ClassProjector(const Eigen::MatrixXd& U_stacked, int r,
                               const std::vector<double>& psi);

// Eq. 8: W* = Y^T U~ (U~^T U~ + ridge I)^-1. U_tilde: #frames by k,
// Y: #frames by r one-hot; returns r by k.
Eigen::MatrixXd SolveW(const Eigen::MatrixXd& U_tilde, const Eigen::MatrixXd& Y, double ridge);

// #frames by r one-hot matrix of labels.
Eigen::MatrixXd OneHot(const Eigen::VectorXi& labels, int num_classes);

// Class of each frame from its codes (#frames by k): argmax of U P W^T.
Eigen::VectorXi PredictClasses(const Eigen::MatrixXd& U, const NnsfModel& model);

// Section 5: X~ = U_src V_tgt (#frames by d): the source clip's codes
// (#frames by k) with the target character's style weights (k by d).
Eigen::MatrixXd TranslateCodes(const Eigen::MatrixXd& U_src, const Eigen::MatrixXd& V_tgt);

}  // namespace toonstyle::nnsf
