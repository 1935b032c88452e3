// CPU rasterizer for a drawn character deformed by a triangle mesh (issue 8,
// Section 5 of the paper): the drawing is the texture, each vertex has a rest
// position in it (uv) and a deformed position in the output (positions).
//
// Coordinates, for uv and positions alike: continuous pixel coordinates,
// x right, y down, pixel (c, r) covers [c, c+1) x [r, r+1), so its centre is
// (c + 0.5, r + 0.5). The identity map (uv == positions) at 1:1 therefore
// reproduces the texture texel for texel. (OpenCV's cv::warpAffine puts
// centres at integers: subtract 0.5 to convert.)
//
// Canvas: premultiplied-alpha BGRA, CV_32FC4 (values in [0, 1]) or CV_8UC4
// ([0, 255]); zeros are transparent. Triangles are drawn "src over" one after
// the other in the given order, so later ones occlude earlier ones (the
// depth order of body parts). CompositeCanvas (canvas_composite.h) turns a
// canvas into BGR over a background, or straight-alpha BGRA for PNG.
//
// Sampling: bilinear on the premultiplied texture (premultiplied once in
// MeshRasterPrecompute), so transparent texels never bleed their colour;
// outside the texture everything is transparent. Texture coordinates are
// stepped in 16.16 fixed point; fully covered pixels interpolate with 7-bit
// weights in 16-bit integers (SSE2), the others in float. The texture's
// alpha is the drawing's silhouette: a drawing whose silhouette is a
// separate mask goes through TextureWithMask first.
//
// Triangles: edge functions (Pineda, "A parallel algorithm for polygon
// rasterization", SIGGRAPH 1988) with the top-left fill rule of Direct3D /
// OpenGL rasterizers. Edges: an edge used by one triangle only (a boundary edge of the mesh, the
// silhouette) is anti-aliased by the exact box-filter coverage of the pixel
// by the edge's half-plane (a pixel half crossed by an axis-aligned edge
// gets 0.5), for every pixel within reach of the edge, inside its triangle,
// in the triangles at its end vertices, and just outside it (the fringe).
// At a vertex where two boundary edges meet, one split line through it (the
// normal of their mean direction) decides which edge a nearby pixel belongs
// to, so a pixel is blended once and weighed by one edge there; at a sharp
// corner this slightly over-covers the pixels beyond it. Every other edge
// is decided by the pixel centre with the top-left rule, in exact integer
// arithmetic on positions snapped to 1/256 pixel: each pixel centre belongs
// to exactly one of the two triangles that share an edge, so interior edges
// leave no seam and no pixel is blended twice. Limitation: an interior edge
// that becomes visible (a part crossing over another part of the same mesh)
// is not anti-aliased.
//
// Per frame: one pass sets up every triangle (fixed-point edge functions,
// the affine uv map, its pixel box clipped to the canvas) and the boundary
// lines; then each row of a triangle gets its covered span from exact
// integer walkers (no per-pixel edge tests, no division per row) and only
// pixels within reach of a boundary edge compute a coverage.
//
// Threads: the canvas is split into horizontal bands taken by the threads in
// turn; each band draws every triangle clipped to its rows, so there are no
// locks, and a pixel's value does not depend on the band it falls in: the
// canvas is bit-identical for any num_threads. Each call with
// num_threads > 1 starts num_threads - 1 threads and joins them before
// returning; num_threads = 1 runs on the calling thread only.
//
// Thread-safety: the functions are reentrant; a MeshRasterPrecomputation is
// immutable after MeshRasterPrecompute and may be shared by concurrent calls
// drawing into different canvases. RasterizeMesh keeps its per-frame
// buffers (about 250 bytes per triangle) in thread-local storage of the
// calling thread, reused by its next call, so a frame loop does not
// allocate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::raster {

// Largest canvas side, and largest canvas area, in pixels.
inline constexpr int kMaxCanvasSide = 16384;
inline constexpr int64_t kMaxCanvasPixels = int64_t{1} << 26;
// |x| and |y| of every position must stay below this (pixels); the fixed
// point edge functions are exact up to it.
inline constexpr double kMaxPositionMagnitude = 1 << 20;

struct MeshRasterOptions {
  // Threads drawing bands of the canvas (the calling thread included), 1..256.
  int num_threads = 1;
  // Anti-aliased boundary edges; false decides every edge by the pixel
  // centre (hard, staircase silhouette).
  bool antialias = true;
  // Sets the canvas to transparent before drawing (done band by band by the
  // drawing threads); false draws over what the canvas holds.
  bool clear = false;

  // True when every field is in range; otherwise fills *error (if non-null)
  // with the name of the offending field and why.
  bool IsValid(std::string* error) const;
};

// What stays fixed while a character moves: its drawing, the rest uv of the
// mesh and the mesh topology. Filled once by MeshRasterPrecompute.
struct MeshRasterPrecomputation {
  // #V, the number of vertices (rows of uv and of every positions).
  int num_vertices = 0;
  // #F by 3 vertex indices, in [0, #V).
  Eigen::MatrixXi F;
  // #B by 3: each boundary edge (an edge used by one triangle only; edges of
  // three or more triangles count as interior) as (i, j, o): its vertices in
  // the order of its triangle's row of F, and that triangle's third vertex,
  // which tells the inside of the edge in every frame.
  Eigen::MatrixXi boundary_edges;
  // #F by 3: index into boundary_edges of edge (F(f,k), F(f,k+1)), or -1
  // for an interior edge.
  Eigen::MatrixXi face_boundary_edge;
  // #V by 2: the two vertices joined to each vertex by boundary edges, in
  // increasing order; (-1, -1) for interior vertices and for vertices with
  // any other number of boundary neighbours (where loops touch). Where two
  // boundary edges meet, one line through the vertex splits the pixels near
  // it between them, so none is blended by both.
  Eigen::MatrixXi boundary_neighbors;
  // The boundary edges whose coverage triangle f weighs in (its own and the
  // ones at its vertices: a triangle touching the silhouette at one vertex
  // still has pixels the silhouette crosses):
  // coverage_edges[coverage_offsets[f] .. coverage_offsets[f + 1]).
  std::vector<int> coverage_offsets;
  std::vector<int> coverage_edges;
  // #V by 2 texture pixel coordinates of the vertices.
  Eigen::MatrixXd uv;
  // The texture, CV_8UC4 BGRA with premultiplied alpha.
  cv::Mat premultiplied;
};

// Validates and precomputes.
//   texture: CV_8UC4 BGRA with straight (non-premultiplied) alpha: the
//     drawing, its alpha the silhouette (cv::imread(..., IMREAD_UNCHANGED) of
//     an RGBA PNG gives this layout; see TextureWithMask for drawings whose
//     alpha is opaque everywhere)
//   uv: #V by 2 texture pixel coordinates of each vertex (finite; may lie
//     outside the texture, which is transparent there)
//   F: #F by 3 vertex indices, #F >= 1
absl::Status MeshRasterPrecompute(const cv::Mat& texture, const Eigen::MatrixXd& uv,
                                  const Eigen::MatrixXi& F, MeshRasterPrecomputation* data);

// Draws the mesh into *canvas (the per-frame call).
//   positions: #V by 2 output pixel coordinates of each vertex (finite,
//     |x|, |y| < kMaxPositionMagnitude); triangles may be of either
//     orientation, partly or wholly off the canvas; degenerate ones draw
//     nothing
//   order: the triangles in drawing order (later ones over earlier ones),
//     each in [0, #F) at most once, a subset allowed; empty = 0..#F-1
//   canvas: CV_32FC4 or CV_8UC4 premultiplied BGRA, allocated by the caller
//     (NewCanvas), at most kMaxCanvasSide per side and kMaxCanvasPixels
absl::Status RasterizeMesh(const MeshRasterPrecomputation& data,
                           const Eigen::MatrixXd& positions, const std::vector<int>& order,
                           const MeshRasterOptions& options, cv::Mat* canvas);

// MeshRasterPrecompute then RasterizeMesh, for one-off drawings; a sequence
// should precompute once and call the overload above per frame.
absl::Status RasterizeMesh(const cv::Mat& texture, const Eigen::MatrixXd& uv,
                           const Eigen::MatrixXd& positions, const Eigen::MatrixXi& F,
                           const std::vector<int>& order, const MeshRasterOptions& options,
                           cv::Mat* canvas);

// The texture RasterizeMesh wants, from a drawing whose silhouette is a
// separate mask (AnimatedDrawings' texture.png is opaque everywhere, its
// mask.png holds the silhouette): alpha = texture alpha * mask / 255.
//   texture: CV_8UC3 (BGR) or CV_8UC4 (BGRA, straight alpha)
//   mask: CV_8UC1 of the texture's size, 0 outside the drawing
absl::StatusOr<cv::Mat> TextureWithMask(const cv::Mat& texture, const cv::Mat& mask);

// A transparent canvas of width x height, type CV_32FC4 or CV_8UC4.
absl::StatusOr<cv::Mat> NewCanvas(int width, int height, int type = CV_32FC4);

// OK when `canvas` is a non-empty CV_32FC4 or CV_8UC4 image within the size
// limits above; `what` names it in the error.
absl::Status ValidateCanvas(const cv::Mat& canvas, const char* what = "canvas");

}  // namespace toonstyle::raster
