// Internal to the mesh rasterizer (mesh_rasterizer.h): the boundary of the
// mesh (edges used by one triangle), found once per topology, and its
// anti-aliasing lines, set up once per frame. Not a public API.
//
// Thread-safety: pure functions of their arguments.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/raster/mesh_rasterizer.h"
#include "core/raster/triangle_raster.h"

namespace toonstyle::raster::internal {

// Fills boundary_edges, face_boundary_edge, boundary_neighbors,
// coverage_offsets and coverage_edges of *d from d->F and d->num_vertices.
void FindBoundary(MeshRasterPrecomputation* d);

// One CoverageLine per boundary edge for these positions (#V by 2, checked):
// oriented with its triangle inside, split lines shared at the vertices
// where two boundary edges meet.
void BoundaryLines(const MeshRasterPrecomputation& d, const Eigen::MatrixXd& positions,
                   std::vector<CoverageLine>* lines);

}  // namespace toonstyle::raster::internal
