// Internal to the mesh rasterizer (mesh_rasterizer.h): setting up one
// triangle in fixed point and drawing a range of its rows. Not a public API.
//
// Fixed point: positions are snapped to 1/kSubpixel pixel; the edge function
// of a directed edge from (x0, y0) by (dx, dy) at point (X, Y), fixed units,
//   E = dx (Y - y0) - dy (X - x0),
// is positive inside once the triangle is oriented so that E_01(P_2) > 0.
// With |coordinates| < 2^28 units every E, its per-pixel step and the split
// functions G = tx (X - px) + ty (Y - py) are exact in int64, so the top-left
// rule splits the pixel centres of a shared edge exactly, and a row's spans
// come from exact integer arithmetic (a quotient-and-remainder walker per
// edge down the rows) instead of per-pixel tests.
//
// Thread-safety: pure functions; DrawTriangleRows writes only rows
// [row0, row1) of the canvas, so calls on disjoint row ranges may run at once.
#pragma once

#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

namespace toonstyle::raster::internal {

inline constexpr int kSubpixelBits = 8;
inline constexpr int64_t kSubpixel = int64_t{1} << kSubpixelBits;

// Snaps a position (pixels) to fixed units.
inline int64_t ToFixed(double x) { return static_cast<int64_t>(std::llround(x * kSubpixel)); }

// A boundary edge of the mesh in one frame, oriented with the mesh inside
// (E > 0), with what its anti-aliasing needs.
struct CoverageLine {
  int64_t x0 = 0, y0 = 0, dx = 0, dy = 0;
  // |E| where the box filter stops: E >= half_width is fully inside,
  // E <= -half_width fully outside.
  int64_t half_width = 0;
  // Signed distance in pixels = E * inv_len; u >= v are the absolute normal
  // components (the pixel square projects onto the normal as [-(u+v)/2, (u+v)/2]).
  double inv_len = 0, u = 0, v = 0;
  // The pixels this edge speaks for lie between the split lines through its
  // ends (m = 0: start, 1: end), G_m = tx (X - px) + ty (Y - py): G_m >= 0
  // when ge[m], else G_m < 0. The other boundary edge at that vertex uses
  // the same line with the other side.
  int64_t px[2] = {0, 0}, py[2] = {0, 0}, tx[2] = {0, 0}, ty[2] = {0, 0};
  bool ge[2] = {true, true};
};

// Edge of a set-up triangle (binary pixel-centre test).
struct EdgeSetup {
  int64_t x0 = 0, y0 = 0, dx = 0, dy = 0;
  // 1 for a top or left edge (a centre exactly on it is inside), else 0: the
  // pixel centre is inside the edge when E + tie > 0.
  int64_t tie = 0;
  // The CoverageLine of this edge when it is an anti-aliased boundary edge
  // (its outer fringe is drawn by this triangle), else -1.
  int line = -1;
};

struct TriangleSetup {
  // Pixel rows [y0, y1) and columns [x0, x1) that may be touched, clipped to
  // the canvas; empty (y0 >= y1) when the triangle draws nothing.
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  EdgeSetup e[3];
  // Texture coordinates relative to texel centres at the centre of pixel
  // (c, r): u = u0 + ux c + uy r, v = v0 + vx c + vy r.
  double u0 = 0, ux = 0, uy = 0, v0 = 0, vx = 0, vy = 0;
};

// Most lines one triangle weighs (its own three and two at each vertex,
// more where boundary loops touch); MeshRasterPrecompute keeps no more.
inline constexpr int kMaxCoverageLines = 12;

// One triangle as the mesh gives it (vertex order of F).
struct TriangleInput {
  double p[3][2] = {};   // output positions, pixels (|p| < 2^20, checked by the caller)
  double uv[3][2] = {};  // texture coordinates, pixels
  // CoverageLine of edge k -> k+1 (mod 3) when it is anti-aliased, else -1.
  int line[3] = {-1, -1, -1};
  // Some boundary edge weighs in this triangle's coverage: its box must
  // reach the pixels near its edges, not only those with centres inside.
  bool near_boundary = false;
};

// Sets up one triangle for a canvas of width x height. Degenerate or
// off-canvas triangles get an empty box.
void SetupTriangle(const TriangleInput& in, int width, int height, TriangleSetup* t);

// The lines a triangle weighs its coverage by: lines[ids[0 .. count)].
struct LineSet {
  const CoverageLine* lines = nullptr;
  const int* ids = nullptr;
  int count = 0;
};

// Draws rows [row0, row1) of t src-over into *canvas (CV_32FC4 or CV_8UC4,
// premultiplied), sampling `texture` (CV_8UC4, premultiplied) bilinearly;
// pixels within reach of a line of `coverage` are weighed by its coverage.
void DrawTriangleRows(const TriangleSetup& t, const LineSet& coverage, const cv::Mat& texture,
                      int row0, int row1, cv::Mat* canvas);

// Fraction of a unit pixel square on the inner side of a straight edge whose
// centre lies at signed distance d (pixels, > 0 inside); u >= v >= 0 are the
// absolute components of the edge's unit normal (exact box filter).
double BoxCoverage(double d, double u, double v);

}  // namespace toonstyle::raster::internal
