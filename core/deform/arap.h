// Two-step as-rigid-as-possible shape manipulation (Igarashi, Moscovich &
// Hughes 2005, "As-rigid-as-possible shape manipulation"; the soft,
// barycentric handle constraints of Igarashi & Igarashi 2009,
// "Implementing as-rigid-as-possible shape manipulation and surface
// flattening"), libigl style: ArapPrecompute factorizes both steps' systems
// once per mesh and handle set, ArapSolve only back-substitutes per frame.
//
//   V: #V by 2 rest positions          F: #F by 3 triangles (indices into V)
//   handles: #H by 2 rest positions of the handle points (anywhere on the
//            mesh: each is embedded in a triangle by barycentric weights)
//   targets: #H by 2 where the handles should go this frame
//
// Step 1 (scale-free construction): for each triangle and each of its three
// edges (i, j) with opposite vertex k, the rest triangle gives local
// coordinates (x, y) with v_k = v_i + x (v_j - v_i) + y R90 (v_j - v_i); the
// energy sum |v_k - v_i - x (v_j - v_i) - y R90 (v_j - v_i)|^2 is zero for
// every similarity transform of the rest mesh. Step 2 (scale adjustment):
// each triangle of the step-1 result is fitted by a rotated, translated copy
// of its rest triangle (closed-form rotation), and the positions minimizing
// sum over triangle edges |(v_a - v_b) - (r_a - r_b)|^2 are solved. In both
// steps the handles enter as w |sum_c b_c v_c - target|^2 (w =
// handle_weight), so the systems (G1 + w C^T C, G2 + w C^T C) depend only on
// the mesh and the handle set: factorized once (sparse LDL^T), each frame is
// two back-substitutions (step 1: 2#V unknowns; step 2: #V, for x and y).
//
// Thread-safety: ArapPrecompute fills its output; an ArapData is immutable
// afterwards and ArapSolve (const) may run from several threads at once.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "absl/status/status.h"

namespace toonstyle::deform {

struct ArapOptions {
  // Weight of the handle constraints against the shape terms (Igarashi
  // 2009 uses a large weight: handles are met almost exactly).
  double handle_weight = 1000.0;
  // A handle farther than this many rest-space units from the mesh is an
  // error; a nearer one outside every triangle is snapped to the closest
  // point of the mesh (reported in ArapData::snapped).
  double snap_distance = 20.0;

  bool IsValid(std::string* error) const;
};

// A point embedded in the rest mesh.
struct MeshPoint {
  int triangle = -1;
  Eigen::Vector3d weights = Eigen::Vector3d::Zero();  // barycentric, sum 1
};

// What ArapPrecompute factorizes and ArapSolve reuses.
struct ArapData {
  Eigen::MatrixXd rest;  // #V by 2
  Eigen::MatrixXi F;     // #F by 3
  std::vector<MeshPoint> handles;
  std::vector<int> snapped;     // handles that were outside the mesh and snapped
  double handle_weight = 0;
  // Step 1: per triangle and edge, the local coordinates (x, y) of the
  // opposite vertex (#F*3 by 2); the factorized 2#V system (unknowns
  // interleaved x0, y0, x1, y1, ...).
  Eigen::MatrixXd local;
  using Factorization = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
  std::shared_ptr<const Factorization> step1;  // shared: copies of the data share it
  // Step 2: the factorized #V system (one Laplacian for x and y).
  std::shared_ptr<const Factorization> step2;
  // C^T as a sparse #V by #H matrix (handle h = sum_c C(h, c) v_c).
  Eigen::SparseMatrix<double> Ct;
};

// Fills *data. Errors (InvalidArgument, naming the field or handle): shapes,
// indices out of range, non-finite positions, degenerate (zero-area)
// triangles, fewer than two handles or all handles at one point (the
// systems would be singular), a handle farther than snap_distance from the
// mesh.
absl::Status ArapPrecompute(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                            const Eigen::MatrixXd& handles, const ArapOptions& options,
                            ArapData* data);

struct ArapSolveInfo {
  double step1_energy = 0;  // shape term of step 1 at its solution
  double step2_energy_before = 0;  // step 2's shape term at the step-1 positions
  double step2_energy = 0;  // ... and at its own solution (never larger)
  double handle_error = 0;  // largest |handle - target| of the result
};

// The deformed mesh (#V by 2) for this frame's handle targets (#H by 2,
// finite). `step1_only` returns the scale-free construction (for tests and
// comparisons).
absl::Status ArapSolve(const ArapData& data, const Eigen::MatrixXd& targets, Eigen::MatrixXd* V_out,
                       ArapSolveInfo* info = nullptr, bool step1_only = false);

// Embeds points (#P by 2) in the mesh: the containing triangle, or (if
// within max_distance) the closest point of the mesh, its index listed in
// *snapped. Error naming the first point farther away.
absl::Status EmbedPoints(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                         const Eigen::MatrixXd& points, double max_distance,
                         std::vector<MeshPoint>* out, std::vector<int>* snapped);

// The position of an embedded point in (possibly deformed) vertices V.
Eigen::Vector2d PointOn(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const MeshPoint& p);

}  // namespace toonstyle::deform
