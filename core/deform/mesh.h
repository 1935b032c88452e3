// A triangle mesh of a drawn character's mask, the rest shape that two-step
// ARAP (Igarashi, Moscovich & Hughes 2005) deforms (paper section 5, issue 8).
//
// Construction (mesh.cc):
//   1. foreground of the mask (rule below); pieces and holes smaller than
//      options.min_piece_area pixels dropped / filled and counted;
//   2. contours by marching squares half a pixel outside the foreground
//      pixel centres, every outer contour and every hole, resampled at
//      arc-length steps of about s (the spacing); chords that would touch or
//      cross are split at contour vertices;
//   3. interior points on a triangular (hex) lattice of spacing s, each kept
//      only when at least options.boundary_margin * s from every contour
//      chord, so no lattice point crowds the contour into slivers;
//   4. constrained Delaunay triangulation of all points with the resampled
//      contours as constraint edges (cdt.h); a triangle is kept when it lies
//      inside the contour polygons by the even-odd rule. Triangles therefore
//      never bridge a concavity or cover a hole, and each contour edge is an
//      edge of exactly one triangle, so the triangles tile the polygons with
//      holes exactly.
//
// Quality bound (checked by tests/unit/deform on synthetic and real masks):
// triangles are Delaunay except across contour edges; for masks whose parts
// are wider than about 2 s, at least 99% of triangles have a smallest angle
// of 20 degrees or more and none has an area below 0.02 s^2; the triangles'
// total area is the mask's pixel count within 3% (contour chords cut convex
// corners and bulge into concave ones by at most a step's sagitta); every
// mask pixel deeper than s is covered, none twice. Measured: discs, rings,
// blobs, a C with a 3 px slit, corner-touching squares: all angles >= 23
// degrees; the AnimatedDrawings characters at 500-3000 vertices: <= 0.14% of
// triangles below 20 degrees, the worst (9 degrees) where a spike or notch
// of the outline is narrower than s, area within 0.4%. Parts thinner than s
// (a 1-pixel stroke, a 16-pixel speck) are still meshed, with the thin
// triangles their shape forces.
//
// Thread-safety: MeshFromMask is reentrant (no shared state).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"

namespace toonstyle::deform {

// Masks larger than this many pixels a side are refused.
inline constexpr int kMaxMaskSide = 16384;

struct Mesh {
  // #V by 2 list of rest positions in image pixels (x right, y down; pixel
  // (x, y) centred at (x, y)). Contour vertices first, loop by loop, then
  // the interior lattice vertices. Contour vertices lie on the pixel edges
  // half a pixel outside the outermost foreground centres (so down to -0.5
  // where the drawing touches the image border). Also the texture coordinates.
  Eigen::MatrixXd V;
  // #F by 3 list of vertex indices; each triangle has positive signed area
  // (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0) > 0 in pixel coordinates.
  Eigen::MatrixXi F;
  // Every closed boundary loop (outer contours and holes), vertex indices in
  // order, the last joining the first. Ordered like the triangles: each
  // directed edge (loop[k], loop[k+1]) is a directed edge of exactly one
  // triangle, so outer loops have positive signed area, holes negative.
  std::vector<std::vector<int>> boundary;
  // #F list: the connected piece of the mask each triangle belongs to,
  // 0-based, pieces numbered by decreasing area (piece 0 is the largest).
  Eigen::VectorXi piece;
};

struct MeshOptions {
  // Distance between neighbouring vertices in pixels, along the contours and
  // in the interior lattice; at least 1. 0: chosen so that the mesh has
  // about target_vertices vertices.
  double spacing = 0;
  // Vertex count aimed at when spacing is 0 (met within a few percent;
  // the spacing never goes below 1 pixel, so tiny masks get fewer).
  int target_vertices = 1500;
  // Pieces (4-connected foreground components) and holes smaller than this
  // many pixels are dropped / filled; MeshSummary counts them.
  int min_piece_area = 16;
  // Lattice points closer than this fraction of the spacing to a contour are
  // dropped: smaller keeps more points near the contour, thinner triangles.
  double boundary_margin = 0.6;
  // Refuse meshes that would have more vertices than this.
  int max_vertices = 200000;

  // True when every field is in range; otherwise *error names the field.
  bool IsValid(std::string* error) const;
};

struct MeshSummary {
  double spacing = 0;                 // pixels, the one used
  int mask_pixels = 0;                // foreground pixels after dropping / filling specks
  int dropped_pieces = 0;             // pieces below min_piece_area
  int filled_holes = 0;               // holes below min_piece_area
  int num_pieces = 0;                 // == max(piece) + 1
  int boundary_vertices = 0;          // vertices on the loops
  double mesh_area = 0;               // pixels^2, sum of the triangles' areas
  double min_angle_degrees = 0;       // smallest angle of any triangle
  double fraction_below_20_degrees = 0;  // of triangles whose smallest angle is below 20
  double min_area_over_spacing2 = 0;  // smallest triangle area / spacing^2
};

// Triangulates the foreground of `mask`.
//   mask: CV_8UC1, foreground where > 0 (AnimatedDrawings' grey mask.png);
//         CV_8UC3, foreground where any channel is > 0;
//         CV_8UC4, foreground where alpha > 0 if any pixel is not opaque (an
//         RGBA cut-out), else as CV_8UC3 (a colour mask saved with alpha).
// Errors (InvalidArgument): empty or oversized mask, unsupported type, no
// foreground pixels, nothing left after dropping specks, invalid options, a
// spacing that would give more than options.max_vertices vertices.
// summary (optional): spacing used, dropped specks, quality figures.
absl::StatusOr<Mesh> MeshFromMask(const cv::Mat& mask, const MeshOptions& options,
                                  MeshSummary* summary = nullptr);

}  // namespace toonstyle::deform
