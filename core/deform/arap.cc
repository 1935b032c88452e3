// Two-step ARAP (arap.h).
#include "core/deform/arap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::deform {
namespace {

using Sparse = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

// R90 (x, y) = (-y, x).
Eigen::Vector2d R90(const Eigen::Vector2d& u) { return {-u.y(), u.x()}; }

Eigen::Vector2d Row(const Eigen::MatrixXd& m, int i) { return {m(i, 0), m(i, 1)}; }

// Barycentric weights of p in triangle (a, b, c); false when degenerate.
bool Barycentric(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                 const Eigen::Vector2d& c, Eigen::Vector3d* w) {
  const Eigen::Vector2d v0 = b - a, v1 = c - a, v2 = p - a;
  const double den = v0.x() * v1.y() - v1.x() * v0.y();
  if (std::abs(den) < 1e-300) return false;
  const double s = (v2.x() * v1.y() - v1.x() * v2.y()) / den;
  const double t = (v0.x() * v2.y() - v2.x() * v0.y()) / den;
  *w = Eigen::Vector3d(1 - s - t, s, t);
  return true;
}

Eigen::Vector2d ClosestOnSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                 double* t_out) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  *t_out = t;
  return a + t * d;
}

// Step-1 residual coefficients of one (triangle, edge): r = sum_m A_m v_m
// over the edge's vertices (i, j) and the opposite vertex k; A_m are 2x2.
struct Step1Term {
  int v[3];
  Eigen::Matrix2d A[3];
};

Step1Term MakeStep1Term(int i, int j, int k, double x, double y) {
  Eigen::Matrix2d I = Eigen::Matrix2d::Identity(), R;
  R << 0, -1, 1, 0;
  Step1Term t;
  t.v[0] = i;
  t.v[1] = j;
  t.v[2] = k;
  t.A[0] = (x - 1) * I + y * R;
  t.A[1] = -x * I - y * R;
  t.A[2] = I;
  return t;
}

std::vector<Step1Term> Step1Terms(const ArapData& d) {
  std::vector<Step1Term> out;
  out.reserve(static_cast<size_t>(d.F.rows()) * 3);
  for (Eigen::Index f = 0; f < d.F.rows(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const int i = d.F(f, e), j = d.F(f, (e + 1) % 3), k = d.F(f, (e + 2) % 3);
      out.push_back(MakeStep1Term(i, j, k, d.local(3 * f + e, 0), d.local(3 * f + e, 1)));
    }
  }
  return out;
}

double Step1Energy(const ArapData& d, const Eigen::MatrixXd& V) {
  double e = 0;
  for (const Step1Term& t : Step1Terms(d)) {
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    for (int m = 0; m < 3; ++m) r += t.A[m] * Row(V, t.v[m]);
    e += r.squaredNorm();
  }
  return e;
}

// The rotated, translated rest triangle nearest to triangle f of V (3 by 2).
Eigen::Matrix<double, 3, 2> FitTriangle(const ArapData& d, const Eigen::MatrixXd& V, Eigen::Index f) {
  Eigen::Vector2d rc = Eigen::Vector2d::Zero(), vc = Eigen::Vector2d::Zero();
  for (int m = 0; m < 3; ++m) {
    rc += Row(d.rest, d.F(f, m)) / 3;
    vc += Row(V, d.F(f, m)) / 3;
  }
  double dot = 0, cross = 0;
  for (int m = 0; m < 3; ++m) {
    const Eigen::Vector2d p = Row(d.rest, d.F(f, m)) - rc, q = Row(V, d.F(f, m)) - vc;
    dot += p.dot(q);
    cross += p.x() * q.y() - p.y() * q.x();
  }
  const double th = std::atan2(cross, dot), c = std::cos(th), s = std::sin(th);
  Eigen::Matrix<double, 3, 2> out;
  for (int m = 0; m < 3; ++m) {
    const Eigen::Vector2d p = Row(d.rest, d.F(f, m)) - rc;
    out(m, 0) = vc.x() + c * p.x() - s * p.y();
    out(m, 1) = vc.y() + s * p.x() + c * p.y();
  }
  return out;
}

double Step2Energy(const ArapData& d, const Eigen::MatrixXd& V,
                   const std::vector<Eigen::Matrix<double, 3, 2>>& fitted) {
  double e = 0;
  for (Eigen::Index f = 0; f < d.F.rows(); ++f) {
    for (int m = 0; m < 3; ++m) {
      const int a = d.F(f, m), b = d.F(f, (m + 1) % 3);
      const Eigen::Vector2d want = fitted[f].row(m).transpose() - fitted[f].row((m + 1) % 3).transpose();
      e += (Row(V, a) - Row(V, b) - want).squaredNorm();
    }
  }
  return e;
}

}  // namespace

bool ArapOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (!(handle_weight > 0) || !std::isfinite(handle_weight))
    return fail(absl::StrCat("handle_weight must be finite and > 0, got ", handle_weight));
  if (!(snap_distance >= 0) || !std::isfinite(snap_distance))
    return fail(absl::StrCat("snap_distance must be finite and >= 0, got ", snap_distance));
  return true;
}

absl::Status EmbedPoints(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                         const Eigen::MatrixXd& points, double max_distance,
                         std::vector<MeshPoint>* out, std::vector<int>* snapped) {
  out->clear();
  if (snapped != nullptr) snapped->clear();
  for (Eigen::Index p = 0; p < points.rows(); ++p) {
    const Eigen::Vector2d q = Row(points, static_cast<int>(p));
    if (!q.allFinite()) return absl::InvalidArgumentError(absl::StrCat("handle ", p, " is not finite"));
    MeshPoint best;
    double best_d = std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector2d a = Row(V, F(f, 0)), b = Row(V, F(f, 1)), c = Row(V, F(f, 2));
      Eigen::Vector3d w;
      if (!Barycentric(q, a, b, c, &w)) continue;
      if (w.minCoeff() >= -1e-12) {
        best = {static_cast<int>(f), w};
        best_d = 0;
        break;
      }
      // Closest point of this triangle: on one of its edges.
      const Eigen::Vector2d corners[3] = {a, b, c};
      for (int e = 0; e < 3; ++e) {
        double t = 0;
        const Eigen::Vector2d x = ClosestOnSegment(q, corners[e], corners[(e + 1) % 3], &t);
        const double dist = (x - q).norm();
        if (dist < best_d) {
          best_d = dist;
          Eigen::Vector3d bw = Eigen::Vector3d::Zero();
          bw(e) = 1 - t;
          bw((e + 1) % 3) = t;
          best = {static_cast<int>(f), bw};
        }
      }
    }
    if (best.triangle < 0 || best_d > max_distance)
      return absl::InvalidArgumentError(absl::StrFormat(
          "handle %d at (%.1f, %.1f) is %.1f from the mesh, farther than the snap distance %.1f", p, q.x(),
          q.y(), best_d, max_distance));
    if (best_d > 0 && snapped != nullptr) snapped->push_back(static_cast<int>(p));
    out->push_back(best);
  }
  return absl::OkStatus();
}

Eigen::Vector2d PointOn(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const MeshPoint& p) {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  for (int m = 0; m < 3; ++m) x += p.weights(m) * Row(V, F(p.triangle, m));
  return x;
}

absl::Status ArapPrecompute(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                            const Eigen::MatrixXd& handles, const ArapOptions& options,
                            ArapData* data) {
  if (data == nullptr) return absl::InvalidArgumentError("ArapPrecompute: output is null");
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError(error);
  const Eigen::Index n = V.rows();
  if (V.cols() != 2 || n < 3)
    return absl::InvalidArgumentError(absl::StrCat("V must be #V (>= 3) by 2, got ", n, " by ", V.cols()));
  if (F.cols() != 3 || F.rows() < 1)
    return absl::InvalidArgumentError(absl::StrCat("F must be #F (>= 1) by 3, got ", F.rows(), " by ", F.cols()));
  if (!V.allFinite()) return absl::InvalidArgumentError("V has a non-finite entry");
  if (handles.cols() != 2) return absl::InvalidArgumentError("handles must be #H by 2");
  if (F.minCoeff() < 0 || F.maxCoeff() >= n)
    return absl::InvalidArgumentError(absl::StrCat("F has an index outside [0, ", n, ")"));
  const double extent = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector2d a = Row(V, F(f, 0)), b = Row(V, F(f, 1)), c = Row(V, F(f, 2));
    const double area = 0.5 * std::abs((b - a).x() * (c - a).y() - (c - a).x() * (b - a).y());
    if (!(area > 1e-12 * extent * extent))
      return absl::InvalidArgumentError(absl::StrCat("triangle ", f, " is degenerate (area ", area, ")"));
  }
  ArapData d;
  d.rest = V;
  d.F = F;
  d.handle_weight = options.handle_weight;
  if (absl::Status s = EmbedPoints(V, F, handles, options.snap_distance, &d.handles, &d.snapped); !s.ok())
    return s;
  const Eigen::Index H = static_cast<Eigen::Index>(d.handles.size());
  double spread = 0;
  for (Eigen::Index h = 1; h < H; ++h) spread = std::max(spread, (handles.row(h) - handles.row(0)).norm());
  if (H < 2 || !(spread > 1e-9 * extent))
    return absl::InvalidArgumentError(
        "ARAP needs at least two handles at different points (the shape terms are blind to a similarity)");

  // Local coordinates of each triangle's opposite vertices.
  d.local.resize(F.rows() * 3, 2);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d vi = Row(V, F(f, e)), vj = Row(V, F(f, (e + 1) % 3)), vk = Row(V, F(f, (e + 2) % 3));
      const Eigen::Vector2d ex = vj - vi, ey = R90(ex), dv = vk - vi;
      d.local(3 * f + e, 0) = dv.dot(ex) / ex.squaredNorm();
      d.local(3 * f + e, 1) = dv.dot(ey) / ex.squaredNorm();
    }
  }
  // C^T (#V by #H).
  std::vector<Triplet> ct;
  for (Eigen::Index h = 0; h < H; ++h) {
    for (int m = 0; m < 3; ++m) {
      if (d.handles[h].weights(m) != 0)
        ct.emplace_back(F(d.handles[h].triangle, m), static_cast<int>(h), d.handles[h].weights(m));
    }
  }
  d.Ct.resize(n, H);
  d.Ct.setFromTriplets(ct.begin(), ct.end());
  const Sparse CtC = d.Ct * Sparse(d.Ct.transpose());

  // Step 1: sum over terms of A^T A in the 2#V interleaved unknowns.
  std::vector<Triplet> g1;
  for (const Step1Term& t : Step1Terms(d)) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        const Eigen::Matrix2d block = t.A[a].transpose() * t.A[b];
        for (int r = 0; r < 2; ++r) {
          for (int c = 0; c < 2; ++c) g1.emplace_back(2 * t.v[a] + r, 2 * t.v[b] + c, block(r, c));
        }
      }
    }
  }
  for (int k = 0; k < CtC.outerSize(); ++k) {
    for (Sparse::InnerIterator it(CtC, k); it; ++it) {
      for (int r = 0; r < 2; ++r)
        g1.emplace_back(2 * static_cast<int>(it.row()) + r, 2 * static_cast<int>(it.col()) + r,
                        options.handle_weight * it.value());
    }
  }
  Sparse G1(2 * n, 2 * n);
  G1.setFromTriplets(g1.begin(), g1.end());
  auto step1 = std::make_shared<ArapData::Factorization>(G1);
  d.step1 = step1;
  if (step1->info() != Eigen::Success)
    return absl::InvalidArgumentError("ARAP step 1: the system could not be factorized (disconnected mesh piece without a handle?)");

  // Step 2: the edge Laplacian plus the handles.
  std::vector<Triplet> g2;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int m = 0; m < 3; ++m) {
      const int a = F(f, m), b = F(f, (m + 1) % 3);
      g2.emplace_back(a, a, 1);
      g2.emplace_back(b, b, 1);
      g2.emplace_back(a, b, -1);
      g2.emplace_back(b, a, -1);
    }
  }
  for (int k = 0; k < CtC.outerSize(); ++k) {
    for (Sparse::InnerIterator it(CtC, k); it; ++it)
      g2.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), options.handle_weight * it.value());
  }
  Sparse G2(n, n);
  G2.setFromTriplets(g2.begin(), g2.end());
  auto step2 = std::make_shared<ArapData::Factorization>(G2);
  d.step2 = step2;
  if (step2->info() != Eigen::Success)
    return absl::InvalidArgumentError("ARAP step 2: the system could not be factorized (disconnected mesh piece without a handle?)");
  *data = std::move(d);
  return absl::OkStatus();
}

absl::Status ArapSolve(const ArapData& d, const Eigen::MatrixXd& targets, Eigen::MatrixXd* V_out,
                       ArapSolveInfo* info, bool step1_only) {
  if (V_out == nullptr) return absl::InvalidArgumentError("ArapSolve: output is null");
  if (d.step1 == nullptr || d.step2 == nullptr)
    return absl::FailedPreconditionError("ArapSolve: the data was not filled by ArapPrecompute");
  const Eigen::Index n = d.rest.rows(), H = static_cast<Eigen::Index>(d.handles.size());
  if (targets.rows() != H || targets.cols() != 2)
    return absl::InvalidArgumentError(
        absl::StrCat("targets must be ", H, " by 2 (one per handle), got ", targets.rows(), " by ", targets.cols()));
  for (Eigen::Index h = 0; h < H; ++h) {
    if (!targets.row(h).allFinite())
      return absl::InvalidArgumentError(absl::StrCat("target of handle ", h, " is not finite"));
  }
  const double w = d.handle_weight;
  // Step 1: (G1 + w C^T C) v = w C^T q, interleaved.
  const Eigen::MatrixXd ctq = d.Ct * targets;  // #V by 2
  Eigen::VectorXd rhs1(2 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    rhs1(2 * i) = w * ctq(i, 0);
    rhs1(2 * i + 1) = w * ctq(i, 1);
  }
  const Eigen::VectorXd v1 = d.step1->solve(rhs1);
  Eigen::MatrixXd V1(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) V1.row(i) << v1(2 * i), v1(2 * i + 1);
  if (!V1.allFinite()) return absl::InternalError("ARAP step 1 produced a non-finite result");
  Eigen::MatrixXd result;
  std::vector<Eigen::Matrix<double, 3, 2>> fitted;
  if (step1_only) {
    result = std::move(V1);
  } else {
    // Step 2: fit each triangle, then (G2 + w C^T C) v = sum edges + w C^T q.
    fitted.resize(static_cast<size_t>(d.F.rows()));
    Eigen::MatrixXd rhs2 = w * ctq;
    for (Eigen::Index f = 0; f < d.F.rows(); ++f) {
      fitted[f] = FitTriangle(d, V1, f);
      for (int m = 0; m < 3; ++m) {
        const int a = d.F(f, m), b = d.F(f, (m + 1) % 3);
        const Eigen::RowVector2d e = fitted[f].row(m) - fitted[f].row((m + 1) % 3);
        rhs2.row(a) += e;
        rhs2.row(b) -= e;
      }
    }
    result.resize(n, 2);
    result.col(0) = d.step2->solve(rhs2.col(0));
    result.col(1) = d.step2->solve(rhs2.col(1));
    if (!result.allFinite()) return absl::InternalError("ARAP step 2 produced a non-finite result");
    if (info != nullptr) {
      info->step2_energy_before = Step2Energy(d, V1, fitted);
      info->step2_energy = Step2Energy(d, result, fitted);
    }
    if (info != nullptr) info->step1_energy = Step1Energy(d, V1);
  }
  if (info != nullptr) {
    if (step1_only) info->step1_energy = Step1Energy(d, result);
    double err = 0;
    for (Eigen::Index h = 0; h < H; ++h)
      err = std::max(err, (PointOn(result, d.F, d.handles[h]) - Row(targets, static_cast<int>(h))).norm());
    info->handle_error = err;
  }
  *V_out = std::move(result);
  return absl::OkStatus();
}

}  // namespace toonstyle::deform
