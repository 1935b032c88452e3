// Seeded random and NNDSVD initialization (init.h).
#include "core/factorization/init.h"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace toonstyle::nnsf::internal {

double Rng::Uniform() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

void NormalizeRows(RowMatrix* u) {
  const double uniform = 1.0 / std::sqrt(static_cast<double>(u->cols()));
  for (Eigen::Index i = 0; i < u->rows(); ++i) {
    const double norm = u->row(i).norm();
    if (norm > 0) {
      u->row(i) /= norm;
    } else {
      u->row(i).setConstant(uniform);
    }
  }
}

RowMatrix RandomCodes(Eigen::Index rows, int k, uint64_t seed) {
  Rng rng(seed);
  RowMatrix u(rows, k);
  for (Eigen::Index i = 0; i < u.size(); ++i) u.data()[i] = rng.Uniform();
  NormalizeRows(&u);
  return u;
}

namespace {

// Scales v so that s U V is the least-squares fit of X over s > 0, so the
// first steps are not spent fixing the overall magnitude.
void FitScale(const PackedMatrix& x, const RowMatrix& u, Eigen::MatrixXd* v) {
  const Eigen::MatrixXd utx = u.transpose() * x.data();
  const Eigen::MatrixXd utu = u.transpose() * u;
  const double num = (utx.array() * v->array()).sum();
  const double den = (utu.array() * (*v * v->transpose()).array()).sum();
  if (num > 0 && den > 0) *v *= num / den;
}

void InitRandom(const PackedMatrix& x, int k, uint64_t seed, RowMatrix* u, Eigen::MatrixXd* v) {
  *u = RandomCodes(x.rows(), k, seed);
  Rng rng(seed ^ 0x5DEECE66DULL);
  v->resize(k, x.cols());
  for (Eigen::Index i = 0; i < v->size(); ++i) v->data()[i] = rng.Uniform();
  FitScale(x, *u, v);
}

// NNDSVD (Boutsidis & Gallopoulos 2008) from the eigenvectors of X^T X
// (d by d, cheap for tall X). Components beyond d, or degenerate ones, are
// random; zeros are filled with a small positive value (NNDSVDa-like) so the
// multiplicative update of line 4 can still move them.
void InitNndsvd(const PackedMatrix& x, int k, uint64_t seed, RowMatrix* u, Eigen::MatrixXd* v) {
  InitRandom(x, k, seed, u, v);
  const Eigen::MatrixXd gram = x.data().transpose() * x.data();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  const Eigen::Index d = x.cols();
  const Eigen::Index usable = std::min<Eigen::Index>(k, d);
  for (Eigen::Index j = 0; j < usable; ++j) {
    const double lambda = eig.eigenvalues()(d - 1 - j);
    if (!(lambda > 0)) break;
    const Eigen::VectorXd y = eig.eigenvectors().col(d - 1 - j);
    const double sigma = std::sqrt(lambda);
    const Eigen::VectorXd xs = x.data() * y / sigma;
    const Eigen::VectorXd xp = xs.cwiseMax(0), xn = (-xs).cwiseMax(0);
    const Eigen::VectorXd yp = y.cwiseMax(0), yn = (-y).cwiseMax(0);
    const double mp = xp.norm() * yp.norm(), mn = xn.norm() * yn.norm();
    const bool pos = mp >= mn;
    const double m = pos ? mp : mn;
    if (!(m > 0)) continue;
    const Eigen::VectorXd& cu = pos ? xp : xn;
    const Eigen::VectorXd& cv = pos ? yp : yn;
    const double scale = std::sqrt(sigma * m);
    u->col(j) = cu / cu.norm() * scale;
    v->row(j) = (cv / cv.norm() * scale).transpose();
  }
  const double fill_u = std::max(1e-12, u->mean() * 0.01);
  const double fill_v = std::max(1e-12, v->mean() * 0.01);
  *u = u->cwiseMax(fill_u);
  *v = v->cwiseMax(fill_v);
  NormalizeRows(u);
  FitScale(x, *u, v);
}

}  // namespace

void InitFactors(const PackedMatrix& x, int k, InitMethod method, uint64_t seed, RowMatrix* u,
                 Eigen::MatrixXd* v) {
  switch (method) {
    case InitMethod::kRandom: InitRandom(x, k, seed, u, v); return;
    case InitMethod::kNndsvd: InitNndsvd(x, k, seed, u, v); return;
  }
  InitRandom(x, k, seed, u, v);
}

}  // namespace toonstyle::nnsf::internal
