// Tests of the constrained Delaunay triangulation (core/deform/cdt.h) that
// MeshFromMask is built on: tiling, constraints present, the empty-circle
// property across unconstrained edges, degenerate lattices, holes, errors.
#include "core/deform/cdt.h"

#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace toonstyle::deform::internal {
namespace {

using Tri = std::array<int, 3>;

struct Result {
  std::vector<Tri> tris;
  std::vector<int> piece;
};

double Area2(const std::vector<IPoint>& p, const Tri& t) {
  return static_cast<double>(Orient(p[t[0]], p[t[1]], p[t[2]]));
}

// Circumcircle test in long double: enough for the small test coordinates.
bool StrictlyInCircle(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  auto row = [&](const IPoint& p) {
    const long double x = p.x - d.x, y = p.y - d.y;
    return std::array<long double, 3>{x, y, x * x + y * y};
  };
  const auto A = row(a), B = row(b), C = row(c);
  const long double det = A[0] * (B[1] * C[2] - C[1] * B[2]) - A[1] * (B[0] * C[2] - C[0] * B[2]) +
                          A[2] * (B[0] * C[1] - C[0] * B[1]);
  return det > 0;
}

// Triangles positive, each directed edge once, constraints present, and no
// unconstrained interior edge with the opposite vertex inside the circle.
void ExpectConstrainedDelaunay(const std::vector<IPoint>& p, const Result& r,
                               const std::set<std::pair<int, int>>& constraints) {
  std::map<std::pair<int, int>, std::pair<int, int>> edge;  // directed -> (triangle, opposite)
  for (size_t t = 0; t < r.tris.size(); ++t) {
    ASSERT_GT(Area2(p, r.tris[t]), 0) << t;
    for (int k = 0; k < 3; ++k) {
      const std::pair e{r.tris[t][(k + 1) % 3], r.tris[t][(k + 2) % 3]};
      ASSERT_FALSE(edge.count(e)) << "edge twice";
      edge[e] = {static_cast<int>(t), r.tris[t][k]};
    }
  }
  for (const auto& [a, b] : constraints) {
    EXPECT_TRUE(edge.count({a, b}) || edge.count({b, a})) << "constraint " << a << "-" << b;
  }
  for (const auto& [e, to] : edge) {
    const auto it = edge.find({e.second, e.first});
    if (it == edge.end() || constraints.count(e) || constraints.count({e.second, e.first})) continue;
    const Tri& t = r.tris[to.first];
    EXPECT_FALSE(StrictlyInCircle(p[t[0]], p[t[1]], p[t[2]], p[it->second.second]))
        << "edge " << e.first << "-" << e.second << " not Delaunay";
  }
}

std::vector<IPoint> Unique(const std::vector<IPoint>& pts) {
  std::vector<IPoint> out;
  std::set<std::pair<int64_t, int64_t>> seen;
  for (const IPoint& q : pts) {
    if (seen.insert({q.x, q.y}).second) out.push_back(q);
  }
  return out;
}

// Square loop 0..3 (constraints) around the given interior points.
Result Square(std::vector<IPoint>* pts, int64_t side, std::set<std::pair<int, int>>* cons) {
  std::vector<IPoint> all = {{0, 0}, {side, 0}, {side, side}, {0, side}};
  all.insert(all.end(), pts->begin(), pts->end());
  *pts = all = Unique(all);
  Cdt cdt(0, 0, side, side);
  for (const IPoint& q : all) cdt.InsertPoint(q);
  for (int k = 0; k < 4; ++k) {
    EXPECT_TRUE(cdt.InsertConstraint(k, (k + 1) % 4).ok());
    cons->insert({k, (k + 1) % 4});
  }
  Result r;
  cdt.InsideTriangles(&r.tris, &r.piece);
  return r;
}

TEST(Cdt, RandomPointsInASquareTileItAndAreDelaunay) {
  for (int trial = 0; trial < 30; ++trial) {
    std::mt19937 rng(50 + trial);
    std::uniform_int_distribution<int64_t> c(1, 999);
    std::vector<IPoint> pts;
    for (int k = 0; k < 20 + 20 * trial; ++k) pts.push_back({c(rng), c(rng)});
    std::set<std::pair<int, int>> cons;
    const Result r = Square(&pts, 1000, &cons);
    double area = 0;
    for (const Tri& t : r.tris) area += Area2(pts, t) / 2;
    EXPECT_EQ(area, 1e6) << trial;
    ExpectConstrainedDelaunay(pts, r, cons);
  }
}

TEST(Cdt, DegenerateLatticeWithCollinearAndCocircularPoints) {
  std::vector<IPoint> pts;
  for (int64_t y = 10; y < 100; y += 10) {
    for (int64_t x = 10; x < 100; x += 10) pts.push_back({x, y});
  }
  pts.push_back({50, 0});  // on the square's bottom edge: splits the constraint
  std::set<std::pair<int, int>> cons;
  const Result r = Square(&pts, 100, &cons);
  double area = 0;
  for (const Tri& t : r.tris) area += Area2(pts, t) / 2;
  EXPECT_EQ(area, 1e4);
  cons.erase({0, 1});
  ExpectConstrainedDelaunay(pts, r, cons);
}

TEST(Cdt, LongConstraintThroughManyTrianglesAndAHole) {
  // Outer square, an inner diamond loop as a hole, and random points; the
  // diamond's edges cross many Delaunay edges before they are forced in.
  std::mt19937 rng(9);
  std::uniform_int_distribution<int64_t> c(1, 1999);
  std::vector<IPoint> pts = {{1000, 300}, {1700, 1000}, {1000, 1700}, {300, 1000}};
  for (int k = 0; k < 400; ++k) {
    const IPoint q{c(rng), c(rng)};
    if (std::abs(q.x - 1000) + std::abs(q.y - 1000) > 720 || std::abs(q.x - 1000) + std::abs(q.y - 1000) < 680) {
      pts.push_back(q);
    }
  }
  std::vector<IPoint> all = {{0, 0}, {2000, 0}, {2000, 2000}, {0, 2000}};
  all.insert(all.end(), pts.begin(), pts.end());
  all = Unique(all);
  Cdt cdt(0, 0, 2000, 2000);
  for (const IPoint& q : all) ASSERT_EQ(cdt.InsertPoint(q), &q - all.data());
  std::set<std::pair<int, int>> cons;
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(cdt.InsertConstraint(k, (k + 1) % 4).ok());
    ASSERT_TRUE(cdt.InsertConstraint(4 + k, 4 + (k + 1) % 4).ok());
    cons.insert({k, (k + 1) % 4});
    cons.insert({4 + k, 4 + (k + 1) % 4});
  }
  Result r;
  cdt.InsideTriangles(&r.tris, &r.piece);
  double area = 0;
  for (const Tri& t : r.tris) area += Area2(all, t) / 2;
  EXPECT_EQ(area, 2000.0 * 2000.0 - 2 * 700.0 * 700.0);  // square minus the diamond
  ExpectConstrainedDelaunay(all, r, cons);
  EXPECT_EQ(std::set<int>(r.piece.begin(), r.piece.end()).size(), 1u);
}

TEST(Cdt, CrossingConstraintsAreAnError) {
  Cdt cdt(0, 0, 10, 10);
  for (const IPoint& q : std::vector<IPoint>{{0, 0}, {10, 10}, {10, 0}, {0, 10}}) cdt.InsertPoint(q);
  ASSERT_TRUE(cdt.InsertConstraint(0, 1).ok());
  const absl::Status s = cdt.InsertConstraint(2, 3);
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(cdt.InsertPoint({10, 10}), 1);  // duplicates map to the first
}

}  // namespace
}  // namespace toonstyle::deform::internal
