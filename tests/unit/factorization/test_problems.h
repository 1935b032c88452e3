// Seeded random problems shared by the factorization tests.
#pragma once

#include <random>

#include <Eigen/Core>

namespace toonstyle::nnsf::testing {

// Uniform [lo, hi) matrix from a seeded engine.
inline Eigen::MatrixXd Uniform(Eigen::Index rows, Eigen::Index cols, std::mt19937_64* rng,
                               double lo = 0, double hi = 1) {
  std::uniform_real_distribution<double> dist(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = dist(*rng);
  return m;
}

// Non-negative codes with unit rows, about `density` of the entries non-zero.
inline Eigen::MatrixXd SparseUnitRows(Eigen::Index rows, Eigen::Index k, std::mt19937_64* rng,
                                      double density = 0.5) {
  std::uniform_real_distribution<double> dist(0, 1);
  Eigen::MatrixXd u(rows, k);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) u(i, j) = dist(*rng) < density ? dist(*rng) : 0.0;
    u(i, std::uniform_int_distribution<Eigen::Index>(0, k - 1)(*rng)) += 0.5;
    u.row(i).normalize();
  }
  return u;
}

// X = U0 V0 with U0 sparse unit rows and V0 uniform [0, 1): exactly rank k.
struct Planted {
  Eigen::MatrixXd U0, V0, X;
};
inline Planted MakePlanted(Eigen::Index n, Eigen::Index k, Eigen::Index d, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Planted p;
  p.U0 = SparseUnitRows(n, k, &rng);
  p.V0 = Uniform(k, d, &rng);
  p.X = p.U0 * p.V0;
  return p;
}

}  // namespace toonstyle::nnsf::testing
