// Constrained Delaunay triangulation of points in the plane, the step of
// MeshFromMask (mesh.h) that joins contour and lattice points.
//
// Points are inserted one by one (walk to the containing triangle, split,
// Lawson flips); then each constraint segment is forced in by flipping the
// edges it crosses and the Delaunay property is restored around it (Sloan
// 1993, "A fast algorithm for generating constrained Delaunay
// triangulations", Computers & Structures 47(3)). Inside triangles are those
// reached from the outside across an odd number of constraints (even-odd
// rule), so closed constraint loops bound the region, holes included.
//
// Coordinates are integers (callers snap to a fixed grid; mesh.cc uses
// kCdtScale units per pixel), so orientation and in-circle predicates are
// exact in int64 / __int128 and the regular, collinear and cocircular points
// of a lattice cannot make walks or flips inconsistent. |coordinate| must be
// at most kCdtMaxCoordinate.
//
// Thread-safety: one object per thread; separate objects are independent.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"

namespace toonstyle::deform::internal {

// Grid units per pixel of the coordinates mesh.cc hands to Cdt.
inline constexpr int64_t kCdtScale = 256;
// Largest |x|, |y| accepted: keeps the in-circle determinant (degree 4 in the
// coordinate differences of the enclosing triangle, 40 x this) in __int128.
inline constexpr int64_t kCdtMaxCoordinate = int64_t{1} << 23;

struct IPoint {
  int64_t x = 0;
  int64_t y = 0;
  friend bool operator==(const IPoint&, const IPoint&) = default;
};

// (b - a) x (c - a): > 0 when a, b, c turn counter-clockwise (x right, y up).
int64_t Orient(const IPoint& a, const IPoint& b, const IPoint& c);

// Exact closed-segment intersection (touching counts) of pq and rs.
bool SegmentsIntersect(const IPoint& p, const IPoint& q, const IPoint& r, const IPoint& s);

class Cdt {
 public:
  // Points inserted later must lie in the box [min_x, max_x] x [min_y, max_y].
  Cdt(int64_t min_x, int64_t min_y, int64_t max_x, int64_t max_y);

  // Inserts p and returns its index (0, 1, ... in insertion order); a point
  // equal to an earlier one returns the earlier index.
  int InsertPoint(const IPoint& p);

  // Forces the segment between points a and b into the triangulation. A point
  // lying on the segment splits it in two constraints. Fails (Internal) if
  // the segment crosses an earlier constraint.
  absl::Status InsertConstraint(int a, int b);

  // The triangles inside the constraint loops (even-odd rule), vertices in
  // counter-clockwise order (Orient > 0), and per triangle the index of its
  // connected piece (triangles joined across unconstrained edges).
  void InsideTriangles(std::vector<std::array<int, 3>>* triangles,
                       std::vector<int>* piece) const;

  int num_points() const { return static_cast<int>(points_.size()) - 3; }

 private:
  struct Triangle {
    std::array<int, 3> v;            // vertices, counter-clockwise
    std::array<int, 3> n;            // n[i]: neighbour across the edge opposite v[i], -1 none
    std::array<bool, 3> fixed{};     // fixed[i]: the edge opposite v[i] is a constraint
  };

  // Index of the edge of triangle t opposite vertex `vertex`.
  int Slot(int t, int vertex) const;
  // Triangle holding directed edge a -> b (as v[k+1], v[k+2]) and k; false if none.
  bool FindEdge(int a, int b, int* t, int* k) const;
  // Marks the edge opposite v[k] of t fixed, on both of its sides.
  void MarkFixed(int t, int k);
  void Set(int t, std::array<int, 3> v, std::array<int, 3> n, std::array<bool, 3> fixed);
  void Relink(int neighbour, int old_t, int new_t);
  // Walks to the triangle containing p; *on_edge is the slot of the edge p
  // lies on, -1 if strictly inside; *vertex an equal vertex, -1 if none.
  int Locate(const IPoint& p, int* on_edge, int* vertex);
  void SplitTriangle(int t, int p);
  void SplitEdge(int t, int k, int p);
  // Flips the edge opposite v[k] of triangle t; the new triangles are
  // (p, a, q) kept in t and (q, b, p) kept in the neighbour.
  void Flip(int t, int k);
  bool IsConvexQuad(int t, int k) const;
  bool NeedsFlip(int t, int k) const;
  void Legalize(int t, int k);
  const IPoint& P(int v) const { return points_[v]; }

  std::vector<IPoint> points_;      // 0..2: the enclosing triangle, then the caller's points
  std::vector<Triangle> tris_;
  std::vector<int> vertex_tri_;     // some triangle holding each vertex
  int last_ = 0;                    // where the next walk starts
  uint32_t rng_ = 12345;            // varies the walk's edge order (deterministic)
};

}  // namespace toonstyle::deform::internal
