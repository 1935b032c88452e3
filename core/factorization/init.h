// Initialization of Algorithm 1 (internal to toonstyle::factorization):
// seeded random as in the paper, or NNDSVD (beyond the paper).
//
// Thread-safety: pure functions of their arguments.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "core/factorization/sparse_coding.h"

namespace toonstyle::nnsf::internal {

using RowMatrix = PackedMatrix::RowMajor;

// Deterministic uniform [0, 1) stream (splitmix64), the same on every
// platform, unlike std::uniform_real_distribution.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  double Uniform();

 private:
  uint64_t state_;
};

// Rescales every row to unit norm; an all-zero row becomes uniform 1/sqrt(k).
void NormalizeRows(RowMatrix* u);

// Seeded uniform codes (#frames by k, rows normalized).
RowMatrix RandomCodes(Eigen::Index rows, int k, uint64_t seed);

// Fills *u (#frames by k) and *v (k by d) from options.init.
void InitFactors(const PackedMatrix& x, int k, InitMethod method, uint64_t seed, RowMatrix* u,
                 Eigen::MatrixXd* v);

}  // namespace toonstyle::nnsf::internal
