#include "core/raster/mesh_boundary.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

namespace toonstyle::raster::internal {
namespace {

// Split-line normals are scaled to about this length (fixed units): exact
// int64 products with any coordinate difference below 2^30.
constexpr double kNormalScale = 1 << 20;

struct Fixed {
  int64_t x, y;
};

Fixed At(const Eigen::MatrixXd& positions, int v) {
  return {ToFixed(positions(v, 0)), ToFixed(positions(v, 1))};
}

}  // namespace

void FindBoundary(MeshRasterPrecomputation* d) {
  const Eigen::MatrixXi& F = d->F;
  const Eigen::Index nf = F.rows();
  const int nv = d->num_vertices;
  std::vector<std::pair<uint64_t, int>> edges;
  edges.reserve(3 * nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = F(f, k), b = F(f, (k + 1) % 3);
      const uint64_t key = (uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      edges.emplace_back(key, static_cast<int>(3 * f + k));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<std::array<int, 3>> boundary;
  d->face_boundary_edge.setConstant(nf, 3, -1);
  std::vector<std::vector<int>> at_vertex(nv);  // boundary edges at each vertex
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 1) {
      const int f = edges[i].second / 3, k = edges[i].second % 3;
      const int id = static_cast<int>(boundary.size());
      boundary.push_back({F(f, k), F(f, (k + 1) % 3), F(f, (k + 2) % 3)});
      d->face_boundary_edge(f, k) = id;
      at_vertex[F(f, k)].push_back(id);
      at_vertex[F(f, (k + 1) % 3)].push_back(id);
    }
    i = j;
  }
  d->boundary_edges.resize(static_cast<Eigen::Index>(boundary.size()), 3);
  for (size_t b = 0; b < boundary.size(); ++b) {
    for (int c = 0; c < 3; ++c) d->boundary_edges(b, c) = boundary[b][c];
  }
  // A vertex on exactly two boundary edges knows its two neighbours along
  // the boundary; anywhere else the edges fall back to their perpendiculars.
  d->boundary_neighbors.setConstant(nv, 2, -1);
  for (int v = 0; v < nv; ++v) {
    if (at_vertex[v].size() != 2) continue;
    int n[2];
    for (int m = 0; m < 2; ++m) {
      const auto& e = boundary[at_vertex[v][m]];
      n[m] = e[0] == v ? e[1] : e[0];
    }
    d->boundary_neighbors(v, 0) = std::min(n[0], n[1]);
    d->boundary_neighbors(v, 1) = std::max(n[0], n[1]);
  }
  // Each triangle weighs the boundary edges at its vertices (its own among them).
  d->coverage_offsets.assign(nf + 1, 0);
  d->coverage_edges.clear();
  for (Eigen::Index f = 0; f < nf; ++f) {
    const size_t first = d->coverage_edges.size();
    for (int k = 0; k < 3; ++k) {
      for (int id : at_vertex[F(f, k)]) {
        const auto begin = d->coverage_edges.begin() + static_cast<std::ptrdiff_t>(first);
        if (std::find(begin, d->coverage_edges.end(), id) == d->coverage_edges.end() &&
            d->coverage_edges.size() - first < static_cast<size_t>(kMaxCoverageLines)) {
          d->coverage_edges.push_back(id);
        }
      }
    }
    d->coverage_offsets[f + 1] = static_cast<int>(d->coverage_edges.size());
  }
}

void BoundaryLines(const MeshRasterPrecomputation& d, const Eigen::MatrixXd& positions,
                   std::vector<CoverageLine>* lines) {
  // The split normal at each vertex with two boundary neighbours a < b: the
  // sum of the unit directions a -> v and v -> b (zero: fall back). Computed
  // once per vertex so that both of its edges use the very same line.
  const int nv = d.num_vertices;
  std::vector<Fixed> normal(nv, Fixed{0, 0});
  for (int v = 0; v < nv; ++v) {
    const int a = d.boundary_neighbors(v, 0), b = d.boundary_neighbors(v, 1);
    if (a < 0) continue;
    const Fixed pa = At(positions, a), pv = At(positions, v), pb = At(positions, b);
    const double x1 = static_cast<double>(pv.x - pa.x), y1 = static_cast<double>(pv.y - pa.y);
    const double x2 = static_cast<double>(pb.x - pv.x), y2 = static_cast<double>(pb.y - pv.y);
    const double l1 = std::hypot(x1, y1), l2 = std::hypot(x2, y2);
    if (l1 == 0 || l2 == 0) continue;
    normal[v] = {std::llround(kNormalScale * (x1 / l1 + x2 / l2)),
                 std::llround(kNormalScale * (y1 / l1 + y2 / l2))};
  }
  const Eigen::Index nb = d.boundary_edges.rows();
  lines->assign(static_cast<size_t>(nb), CoverageLine{});
  for (Eigen::Index b = 0; b < nb; ++b) {
    int i = d.boundary_edges(b, 0), j = d.boundary_edges(b, 1);
    const int o = d.boundary_edges(b, 2);
    Fixed pi = At(positions, i), pj = At(positions, j);
    const Fixed po = At(positions, o);
    // Inside is where the edge's triangle is, in this frame.
    if ((pj.x - pi.x) * (po.y - pi.y) - (pj.y - pi.y) * (po.x - pi.x) < 0) {
      std::swap(i, j);
      std::swap(pi, pj);
    }
    CoverageLine& l = (*lines)[b];
    l.x0 = pi.x;
    l.y0 = pi.y;
    l.dx = pj.x - pi.x;
    l.dy = pj.y - pi.y;
    if (l.dx == 0 && l.dy == 0) continue;  // half_width 0: speaks for no pixel
    const double len = std::sqrt(static_cast<double>(l.dx * l.dx + l.dy * l.dy));
    l.u = static_cast<double>(std::max(std::abs(l.dx), std::abs(l.dy))) / len;
    l.v = static_cast<double>(std::min(std::abs(l.dx), std::abs(l.dy))) / len;
    l.inv_len = 1.0 / (len * kSubpixel);
    // |E| at distance (u + v) / 2, rounded outwards by one unit.
    l.half_width = static_cast<int64_t>(std::ceil(0.5 * (l.u + l.v) * len * kSubpixel)) + 1;
    const int ends[2] = {i, j};
    const Fixed at[2] = {pi, pj};
    for (int m = 0; m < 2; ++m) {
      const int v = ends[m], other = ends[1 - m];
      l.px[m] = at[m].x;
      l.py[m] = at[m].y;
      if (normal[v].x != 0 || normal[v].y != 0) {
        // The normal points from neighbour a's side to b's side.
        l.tx[m] = normal[v].x;
        l.ty[m] = normal[v].y;
        l.ge[m] = other == d.boundary_neighbors(v, 1);
      } else {  // the edge's own perpendicular at v, keeping the edge's side
        l.tx[m] = at[1 - m].x - at[m].x;
        l.ty[m] = at[1 - m].y - at[m].y;
        l.ge[m] = true;
      }
    }
  }
}

}  // namespace toonstyle::raster::internal
