#include "core/tracking/contour_energy.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

namespace toonstyle::tracking {
namespace {

using Mat32 = Eigen::Matrix<double, 3, 2>;

// One evaluation of the energy at `curves`, optionally with J^T J and J^T r
// in block-tridiagonal form over the variable frames 1..T-1.
class Evaluation {
 public:
  // level 0 samples colours at full resolution, level 1 and 2 on the
  // coarse copies (wider basins for the first iterations).
  Evaluation(const EnergyOptions& o, const IntervalProblem& p,
             const std::vector<LimbCurves>& curves, bool jacobian, int level = 0)
      : o_(o), p_(p), curves_(curves), jacobian_(jacobian), level_(level) {
    T_ = static_cast<int>(curves.size()) - 1;
    K_ = p.basis->num_control;
    S_ = p.basis->num_samples;
    nv_ = std::max(0, T_ - 1);
    nl_ = 4 * K_;
    per_frame_.assign(T_ + 1, 0.0);
    X_.resize(T_ + 1);
    N_.resize(T_ + 1);
    for (int f = 0; f <= T_; ++f) {
      for (int c = 0; c < 2; ++c) {
        X_[f][c] = p.basis->B * curves[f].control[c];
        N_[f][c] = SampleNormals(*p.basis, curves[f].control[c], kCurveSide[c]);
      }
    }
    if (jacobian_) {
      const int cells = nv_ * 2 * S_;
      A_.assign(cells, Eigen::Matrix2d::Zero());
      C_.assign(cells, Eigen::Matrix2d::Zero());
      V_.assign(cells, Eigen::Vector2d::Zero());
      diag_.assign(nv_, Eigen::MatrixXd::Zero(nl_, nl_));
      off_.assign(nv_, Eigen::MatrixXd::Zero(nl_, nl_));
      grad_.assign(nv_, Eigen::VectorXd::Zero(nl_));
    }
    Run();
  }

  double cost() const { return cost_; }
  const std::vector<double>& per_frame() const { return per_frame_; }
  int num_variables() const { return nv_ * nl_; }

  // J^T J (upper and lower) and J^T r over the variables.
  void Normal(Eigen::SparseMatrix<double>* H, Eigen::VectorXd* g) const {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<size_t>(nv_) * 3 * nl_ * nl_);
    g->resize(num_variables());
    for (int v = 0; v < nv_; ++v) {
      g->segment(v * nl_, nl_) = grad_[v];
      for (int i = 0; i < nl_; ++i) {
        for (int j = 0; j < nl_; ++j) {
          if (diag_[v](i, j) != 0) t.emplace_back(v * nl_ + i, v * nl_ + j, diag_[v](i, j));
          if (v + 1 < nv_ && off_[v](i, j) != 0) {
            t.emplace_back(v * nl_ + i, (v + 1) * nl_ + j, off_[v](i, j));
            t.emplace_back((v + 1) * nl_ + j, v * nl_ + i, off_[v](i, j));
          }
        }
      }
    }
    H->resize(num_variables(), num_variables());
    H->setFromTriplets(t.begin(), t.end());
  }

 private:
  int Var(int f) const { return f >= 1 && f <= T_ - 1 ? f - 1 : -1; }
  double Tau(int f) const { return static_cast<double>(f) / T_; }
  Eigen::Vector2d At(int f, int c, int s, double offset) const {
    return X_[f][c].row(s).transpose() + offset * N_[f][c].row(s).transpose();
  }
  void Color(int f, const Eigen::Vector2d& y, Eigen::Vector3d* I, Mat32* g) const {
    Eigen::Vector3d dx, dy;
    if (level_ == 0) {
      SampleColor(*p_.frames[f], y.x(), y.y(), I, g ? &dx : nullptr, g ? &dy : nullptr);
    } else {
      const double s = 1 << level_;
      SampleColorImage(p_.frames[f]->coarse[level_ - 1], y.x() / s, y.y() / s, I,
                       g ? &dx : nullptr, g ? &dy : nullptr);
      dx /= s;
      dy /= s;
    }
    if (g) {
      g->col(0) = dx;
      g->col(1) = dy;
    }
  }

  // A residual vector r (m rows) on sample s of curve c, depending on the
  // sample point in frame fa (Jacobian ja, m by 2) and optionally in frame fb.
  template <int M>
  void AddSample(int fa, int fb, int c, int s, const Eigen::Matrix<double, M, 2>& ja,
                 const Eigen::Matrix<double, M, 2>& jb, const Eigen::Matrix<double, M, 1>& r) {
    const double e = r.squaredNorm();
    cost_ += e;
    if (fb < 0) {
      per_frame_[fa] += e;
    } else {
      per_frame_[fa] += 0.5 * e;
      per_frame_[fb] += 0.5 * e;
    }
    if (!jacobian_) return;
    const int va = Var(fa), vb = fb >= 0 ? Var(fb) : -1;
    if (va >= 0) {
      A_[Cell(va, c, s)] += ja.transpose() * ja;
      V_[Cell(va, c, s)] += ja.transpose() * r;
    }
    if (vb >= 0) {
      A_[Cell(vb, c, s)] += jb.transpose() * jb;
      V_[Cell(vb, c, s)] += jb.transpose() * r;
    }
    if (va >= 0 && vb == va + 1) C_[Cell(va, c, s)] += ja.transpose() * jb;
    if (vb >= 0 && va == vb + 1) C_[Cell(vb, c, s)] += jb.transpose() * ja;
  }

  // A scalar residual with its derivatives with respect to control point
  // coordinates: (frame, curve, control, dim, value).
  struct Entry {
    int f, c, k, d;
    double value;
  };
  void AddRow(const Entry* e, int n, double r) {
    cost_ += r * r;
    int fmin = e[0].f, fmax = e[0].f;
    for (int i = 1; i < n; ++i) {
      fmin = std::min(fmin, e[i].f);
      fmax = std::max(fmax, e[i].f);
    }
    per_frame_[fmin] += 0.5 * r * r;
    per_frame_[fmax] += 0.5 * r * r;
    if (!jacobian_) return;
    for (int i = 0; i < n; ++i) {
      const int vi = Var(e[i].f);
      if (vi < 0) continue;
      const int li = Local(e[i]);
      grad_[vi](li) += e[i].value * r;
      for (int j = 0; j < n; ++j) {
        const int vj = Var(e[j].f);
        if (vj == vi) diag_[vi](li, Local(e[j])) += e[i].value * e[j].value;
        if (vj == vi + 1) off_[vi](li, Local(e[j])) += e[i].value * e[j].value;
      }
    }
  }
  int Local(const Entry& e) const { return e.c * 2 * K_ + 2 * e.k + e.d; }
  int Cell(int v, int c, int s) const { return (v * 2 + c) * S_ + s; }

  void Run() {
    if (o_.edge_weight > 0 && level_ == 0) EdgeTerm();
    if (o_.appearance_weight > 0) AppearanceTerm();
    if (o_.sketch && o_.sketch_weight > 0) SketchTerm();
    if (o_.color_penalty && o_.color_weight > 0) ColorTerm();
    if (o_.shape_weight > 0) ShapeTerm();
    if (o_.keyframe_shape_weight > 0) KeyframeShapeTerm();
    if (jacobian_) Expand();
  }

  void EdgeTerm() {
    const double sc = std::sqrt(o_.edge_weight / (2.0 * S_));
    for (int f = 1; f < T_; ++f) {
      for (int c = 0; c < 2; ++c) {
        for (int s = 0; s < S_; ++s) {
          const Eigen::Vector2d y = At(f, c, s, 0);
          double dx = 0, dy = 0;
          const double e = SampleEdge(*p_.frames[f], y.x(), y.y(), &dx, &dy);
          Eigen::Matrix<double, 1, 2> j(-sc * dx, -sc * dy);
          Eigen::Matrix<double, 1, 1> r(sc * (1.0 - e));
          AddSample<1>(f, -1, c, s, j, j, r);
        }
      }
    }
  }

  void AppearanceTerm() {
    const double sc = std::sqrt(o_.appearance_weight / (2.0 * S_ * 2 * 3));
    for (int f = 0; f < T_; ++f) {
      if (Var(f) < 0 && Var(f + 1) < 0) continue;
      for (int c = 0; c < 2; ++c) {
        for (int s = 0; s < S_; ++s) {
          for (double off : {-o_.appearance_offset, o_.appearance_offset}) {
            Eigen::Vector3d ia, ib;
            Mat32 ga, gb;
            Color(f, At(f, c, s, off), &ia, &ga);
            Color(f + 1, At(f + 1, c, s, off), &ib, &gb);
            AddSample<3>(f, f + 1, c, s, Mat32(sc * ga), Mat32(-sc * gb),
                         Eigen::Vector3d(sc * (ia - ib)));
          }
        }
      }
    }
  }

  void SketchTerm() {
    const int nr = static_cast<int>(o_.ribbon_offsets.size());
    const double sc = std::sqrt(o_.sketch_weight / (2.0 * S_ * 2 * nr * 3));
    for (int c = 0; c < 2; ++c) {
      for (int s = 0; s < S_; ++s) {
        for (int side = -1; side <= 1; side += 2) {
          for (double r0 : o_.ribbon_offsets) {
            const double off = side * r0;
            Eigen::Vector3d key0, key1;
            Color(0, At(0, c, s, off), &key0, nullptr);
            Color(T_, At(T_, c, s, off), &key1, nullptr);
            for (int f = 1; f < T_; ++f) {
              Eigen::Vector3d i;
              Mat32 g;
              Color(f, At(f, c, s, off), &i, &g);
              const double w0 = std::sqrt(1.0 - Tau(f)) * sc, w1 = std::sqrt(Tau(f)) * sc;
              AddSample<3>(f, -1, c, s, Mat32(w0 * g), Mat32(w0 * g),
                           Eigen::Vector3d(w0 * (i - key0)));
              AddSample<3>(f, -1, c, s, Mat32(w1 * g), Mat32(w1 * g),
                           Eigen::Vector3d(w1 * (i - key1)));
            }
          }
        }
      }
    }
  }

  void ColorTerm() {
    const double sc = std::sqrt(o_.color_weight / (2.0 * S_ * 4));
    for (int c = 0; c < 2; ++c) {
      for (int s = 0; s < S_; ++s) {
        Eigen::Vector3d in0, in1, out0, out1;
        Color(0, At(0, c, s, -o_.color_inside), &in0, nullptr);
        Color(T_, At(T_, c, s, -o_.color_inside), &in1, nullptr);
        Color(0, At(0, c, s, o_.color_outside), &out0, nullptr);
        Color(T_, At(T_, c, s, o_.color_outside), &out1, nullptr);
        const bool separates =
            (in0 - out0).norm() > o_.color_margin && (in1 - out1).norm() > o_.color_margin;
        for (int f = 1; f < T_; ++f) {
          const Eigen::Vector3d target = (1 - Tau(f)) * in0 + Tau(f) * in1;
          Eigen::Vector3d i;
          Mat32 g;
          Color(f, At(f, c, s, -o_.color_inside), &i, &g);
          AddSample<3>(f, -1, c, s, Mat32(sc * g), Mat32(sc * g),
                       Eigen::Vector3d(sc * (i - target)));
          if (!separates) continue;
          Color(f, At(f, c, s, o_.color_outside), &i, &g);
          const Eigen::Vector3d diff = i - target;
          const double d = diff.norm();
          if (d >= o_.color_margin || d < 1e-9) continue;
          Eigen::Matrix<double, 1, 2> j = -sc * (diff.transpose() * g) / d;
          AddSample<1>(f, -1, c, s, j, j, Eigen::Matrix<double, 1, 1>(sc * (o_.color_margin - d)));
        }
      }
    }
  }

  double MeanSegment(int f, int c) const {
    const Eigen::MatrixXd& P = curves_[f].control[c];
    double sum = 0;
    for (int k = 0; k + 1 < K_; ++k) sum += (P.row(k + 1) - P.row(k)).norm();
    return std::max(1.0, sum / (K_ - 1));
  }

  void ShapeTerm() {
    const double sc = std::sqrt(o_.shape_weight / (2.0 * ((K_ - 1) + 2 * (K_ - 2))));
    for (int c = 0; c < 2; ++c) {
      const double l = 0.5 * (MeanSegment(0, c) + MeanSegment(T_, c));
      for (int f = 0; f < T_; ++f) {
        if (Var(f) < 0 && Var(f + 1) < 0) continue;
        const Eigen::MatrixXd& P = curves_[f].control[c];
        const Eigen::MatrixXd& Q = curves_[f + 1].control[c];
        for (int k = 0; k + 1 < K_; ++k) {
          const Eigen::Vector2d ep = (P.row(k + 1) - P.row(k)).transpose();
          const Eigen::Vector2d eq = (Q.row(k + 1) - Q.row(k)).transpose();
          const double lp = std::max(1e-9, ep.norm()), lq = std::max(1e-9, eq.norm());
          const Eigen::Vector2d up = ep / lp * (sc / l), uq = eq / lq * (sc / l);
          const Entry e[8] = {{f, c, k + 1, 0, up.x()},      {f, c, k + 1, 1, up.y()},
                              {f, c, k, 0, -up.x()},         {f, c, k, 1, -up.y()},
                              {f + 1, c, k + 1, 0, -uq.x()}, {f + 1, c, k + 1, 1, -uq.y()},
                              {f + 1, c, k, 0, uq.x()},      {f + 1, c, k, 1, uq.y()}};
          AddRow(e, 8, sc * (lp - lq) / l);
        }
        for (int k = 1; k + 1 < K_; ++k) {
          for (int d = 0; d < 2; ++d) {
            const double dp = P(k - 1, d) - 2 * P(k, d) + P(k + 1, d);
            const double dq = Q(k - 1, d) - 2 * Q(k, d) + Q(k + 1, d);
            const double w = sc / l;
            const Entry e[6] = {{f, c, k - 1, d, w},      {f, c, k, d, -2 * w},
                                {f, c, k + 1, d, w},      {f + 1, c, k - 1, d, -w},
                                {f + 1, c, k, d, 2 * w},  {f + 1, c, k + 1, d, -w}};
            AddRow(e, 6, w * (dp - dq));
          }
        }
      }
    }
  }

  void KeyframeShapeTerm() {
    const double sc = std::sqrt(o_.keyframe_shape_weight / (2.0 * (K_ - 1) + K_));
    auto width = [&](int f, int k) {
      return (curves_[f].control[0].row(k) - curves_[f].control[1].row(k)).norm();
    };
    double mean_width = 0;
    for (int k = 0; k < K_; ++k) mean_width += 0.5 * (width(0, k) + width(T_, k)) / K_;
    mean_width = std::max(1.0, mean_width);
    for (int f = 1; f < T_; ++f) {
      const double tau = Tau(f);
      for (int c = 0; c < 2; ++c) {
        const double l = 0.5 * (MeanSegment(0, c) + MeanSegment(T_, c));
        const Eigen::MatrixXd& P = curves_[f].control[c];
        for (int k = 0; k + 1 < K_; ++k) {
          const Eigen::Vector2d ep = (P.row(k + 1) - P.row(k)).transpose();
          const double lp = std::max(1e-9, ep.norm());
          const double target =
              (1 - tau) * (curves_[0].control[c].row(k + 1) - curves_[0].control[c].row(k)).norm() +
              tau * (curves_[T_].control[c].row(k + 1) - curves_[T_].control[c].row(k)).norm();
          const Eigen::Vector2d u = ep / lp * (sc / l);
          const Entry e[4] = {{f, c, k + 1, 0, u.x()}, {f, c, k + 1, 1, u.y()},
                              {f, c, k, 0, -u.x()},    {f, c, k, 1, -u.y()}};
          AddRow(e, 4, sc * (lp - target) / l);
        }
      }
      for (int k = 0; k < K_; ++k) {
        const Eigen::Vector2d dv =
            (curves_[f].control[0].row(k) - curves_[f].control[1].row(k)).transpose();
        const double w = std::max(1e-9, dv.norm());
        const double target = (1 - tau) * width(0, k) + tau * width(T_, k);
        const Eigen::Vector2d u = dv / w * (sc / mean_width);
        const Entry e[4] = {{f, 0, k, 0, u.x()},  {f, 0, k, 1, u.y()},
                            {f, 1, k, 0, -u.x()}, {f, 1, k, 1, -u.y()}};
        AddRow(e, 4, sc * (w - target) / mean_width);
      }
    }
  }

  // Sample blocks -> control point blocks: (2 x 2) kron (b b^T).
  void Expand() {
    const Eigen::MatrixXd& B = p_.basis->B;
    for (int v = 0; v < nv_; ++v) {
      for (int c = 0; c < 2; ++c) {
        const int base = c * 2 * K_;
        for (int s = 0; s < S_; ++s) {
          const int cell = Cell(v, c, s);
          const Eigen::Matrix2d& A = A_[cell];
          const Eigen::Matrix2d& C = C_[cell];
          const Eigen::Vector2d& V = V_[cell];
          for (int k = 0; k < K_; ++k) {
            const double bk = B(s, k);
            if (bk == 0) continue;
            grad_[v].segment<2>(base + 2 * k) += bk * V;
            for (int k2 = 0; k2 < K_; ++k2) {
              const double w = bk * B(s, k2);
              if (w == 0) continue;
              diag_[v].block<2, 2>(base + 2 * k, base + 2 * k2) += w * A;
              if (v + 1 < nv_) off_[v].block<2, 2>(base + 2 * k, base + 2 * k2) += w * C;
            }
          }
        }
      }
    }
  }

  const EnergyOptions& o_;
  const IntervalProblem& p_;
  const std::vector<LimbCurves>& curves_;
  const bool jacobian_;
  const int level_;
  int T_ = 0, K_ = 0, S_ = 0, nv_ = 0, nl_ = 0;
  std::vector<std::array<Eigen::MatrixXd, 2>> X_, N_;
  std::vector<Eigen::Matrix2d> A_, C_;
  std::vector<Eigen::Vector2d> V_;
  std::vector<Eigen::MatrixXd> diag_, off_;
  std::vector<Eigen::VectorXd> grad_;
  double cost_ = 0;
  std::vector<double> per_frame_;
};

std::vector<LimbCurves> Step(const std::vector<LimbCurves>& curves, const Eigen::VectorXd& delta,
                             int K) {
  std::vector<LimbCurves> out = curves;
  const int T = static_cast<int>(curves.size()) - 1;
  for (int f = 1; f < T; ++f) {
    for (int c = 0; c < 2; ++c) {
      for (int k = 0; k < K; ++k) {
        for (int d = 0; d < 2; ++d) {
          out[f].control[c](k, d) += delta((f - 1) * 4 * K + c * 2 * K + 2 * k + d);
        }
      }
    }
  }
  return out;
}

}  // namespace

double EvaluateEnergy(const EnergyOptions& options, const IntervalProblem& problem,
                      std::vector<double>* per_frame) {
  Evaluation e(options, problem, problem.curves, false);
  if (per_frame) *per_frame = e.per_frame();
  return e.cost();
}

namespace {

// Levenberg-Marquardt at one pyramid level; returns the iterations used.
int Minimize(const EnergyOptions& options, IntervalProblem* problem, int level, int max_iterations) {
  const int K = problem->basis->num_control;
  auto current = std::make_unique<Evaluation>(options, *problem, problem->curves, true, level);
  if (current->num_variables() == 0) return 0;
  double lambda = options.initial_lambda;
  Eigen::SparseMatrix<double> H;
  Eigen::VectorXd g;
  current->Normal(&H, &g);
  int it = 0;
  while (it < max_iterations) {
    ++it;
    Eigen::SparseMatrix<double> damped = H;
    for (int i = 0; i < damped.rows(); ++i) {
      damped.coeffRef(i, i) += lambda * std::max(H.coeff(i, i), 1e-6) + 1e-9;
    }
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(damped);
    if (solver.info() != Eigen::Success) break;
    const Eigen::VectorXd delta = solver.solve(-g);
    std::vector<LimbCurves> trial = Step(problem->curves, delta, K);
    const double trial_cost = Evaluation(options, *problem, trial, false, level).cost();
    if (trial_cost < current->cost()) {
      const double decrease = (current->cost() - trial_cost) / std::max(current->cost(), 1e-12);
      problem->curves = std::move(trial);
      current = std::make_unique<Evaluation>(options, *problem, problem->curves, true, level);
      current->Normal(&H, &g);
      lambda = std::max(lambda / 3.0, 1e-9);
      if (decrease < options.function_tolerance) break;
    } else {
      lambda *= 4.0;
      if (lambda > 1e8) break;
    }
  }
  return it;
}

}  // namespace

IntervalSummary SolveInterval(const EnergyOptions& options, IntervalProblem* problem) {
  IntervalSummary summary;
  summary.initial_cost = Evaluation(options, *problem, problem->curves, false).cost();
  // Coarse to fine: the colour terms first on the half-resolution copies.
  for (int level = std::clamp(options.coarse_levels, 0, 2); level >= 0; --level) {
    summary.iterations += Minimize(options, problem, level, options.max_iterations);
  }
  Evaluation final(options, *problem, problem->curves, false);
  summary.final_cost = final.cost();
  summary.frame_cost = final.per_frame();
  return summary;
}

}  // namespace toonstyle::tracking
