// Algorithm 1 of the paper (Hoyer 2002 non-negative sparse coding) on one
// non-negative matrix, and encoding with fixed style weights (nnsf.md
// section 4). Implementation: sparse_coding.cc (the algorithm, with its line
// numbers) and row_pass.* (the fused streaming pass each iteration uses).
//
//   X: #frames by d, >= 0        U: #frames by k, >= 0, rows unit norm
//   V: k by d, >= 0              C = 1/2 ||X - U V||_F^2 + alpha sum(V)
//
// Thread-safety: the functions are reentrant; concurrent calls must not share
// output arguments. With options.num_threads > 1 each call starts its own
// worker threads; results are bit-identical for any thread count.
#pragma once

#include <Eigen/Core>

#include "absl/status/statusor.h"

#include "core/factorization/nnsf_options.h"

namespace toonstyle::nnsf {

// Row-major n by d storage of X, made once per matrix so the training loop
// streams contiguous frames and never copies X per iteration.
class PackedMatrix {
 public:
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // Validates (finite, >= 0, non-empty) and copies; `what` names X in errors.
  static absl::StatusOr<PackedMatrix> Create(const Eigen::MatrixXd& x,
                                             std::string_view what = "X");
  static absl::StatusOr<PackedMatrix> Create(RowMajor x, std::string_view what = "X");
  const RowMajor& data() const { return x_; }
  Eigen::Index rows() const { return x_.rows(); }
  Eigen::Index cols() const { return x_.cols(); }
  double squared_norm() const { return squared_norm_; }  // ||X||_F^2, for the trace identity

 private:
  RowMajor x_;
  double squared_norm_ = 0;
};

struct Factors {
  Eigen::MatrixXd U;  // #frames by k, rows unit norm, >= 0
  Eigen::MatrixXd V;  // k by d, >= 0
};

// Algorithm 1 on X. If f->U and f->V are non-empty they are the
// initialization (shapes, sign and finiteness checked; rows of U are
// renormalized), otherwise options.init decides (seeded). Runs at most
// options.max_iter iterations; C never increases from one record to the next.
absl::StatusOr<Summary> SparseCode(const Eigen::MatrixXd& X, const NnsfOptions& options,
                                   Factors* f, const ProgressCallback& cb = {});
absl::StatusOr<Summary> SparseCode(const PackedMatrix& X, const NnsfOptions& options,
                                   Factors* f, const ProgressCallback& cb = {},
                                   std::string_view stage = "sparse code");

// Lines 1-3 with V (k by d) fixed, options.encode_iter iterations: codes of a
// new clip X (#frames by d) of a character whose V is known. *U (#frames by
// k) is overwritten, initialized seeded random (options.seed).
absl::StatusOr<Summary> EncodeFixedV(const Eigen::MatrixXd& X, const Eigen::MatrixXd& V,
                                     const NnsfOptions& options, Eigen::MatrixXd* U,
                                     const ProgressCallback& cb = {});

// 1/2 ||X - U V||_F^2, computed directly (not by the trace identity);
// NaN if the shapes do not match.
double ReconstructionTerm(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                          const Eigen::MatrixXd& V);

// Which row-pass kernel this CPU runs ("avx2+fma" or "generic"), for reports.
const char* KernelName();

}  // namespace toonstyle::nnsf
