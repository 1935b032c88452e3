// From a mask to the boundary polygons of MeshFromMask (mesh.h): the
// foreground rule, dropping specks, marching squares and resampling.
//
// Conventions: image pixels, x right, y down, pixel (x, y) centred at
// (x, y). A Loop is closed (the last point joins the first) and has the
// region on its positive side: Orient(p[k], p[k+1], inside) > 0 with the
// Orient of cdt.h, the same turn as the mesh's triangles. So outer contours
// have positive signed area and holes negative.
//
// Thread-safety: free functions without shared state; reentrant.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/deform/cdt.h"

namespace toonstyle::deform::internal {

using Loop = std::vector<Eigen::Vector2d>;

// 0/1 CV_8UC1 image of a mask already checked to be CV_8UC1, CV_8UC3 or
// CV_8UC4; the rule is documented at MeshFromMask.
cv::Mat Foreground(const cv::Mat& mask);

// Drops pieces (4-connected foreground components) of fewer than min_area
// pixels and fills holes (8-connected background components not touching
// the image border) of fewer than min_area pixels, counting both.
void RemoveSpecks(int min_area, cv::Mat* fg, int* dropped_pieces, int* filled_holes);

// Marching squares on fg at level 1/2: vertices are the midpoints between a
// foreground and a background pixel centre, so a loop runs half a pixel
// outside the outermost foreground centres and encloses about as much area
// as the pixel count. Diagonal-only contacts do not join foreground pixels
// (pieces are 4-connected), so the loops are disjoint simple polygons.
// Collinear runs are merged. Order: by first crossing in raster order.
std::vector<Loop> TraceLoops(const cv::Mat& fg);

// Perimeter of a closed loop.
double Perimeter(const Loop& loop);

// Each loop resampled at equal arc-length steps close to `spacing` (at
// least 3 vertices), snapped to the Cdt grid (kCdtScale units per pixel).
// Chords that touch or cross another chord (possible where the contour turns
// sharply within a step or two contours run closer than a step) are split at
// the loop's own vertices until none do, so the result is a set of disjoint
// simple polygons fit to be Cdt constraints.
std::vector<std::vector<IPoint>> ResampleLoops(const std::vector<Loop>& loops, double spacing);

// Grid point <-> pixel coordinates.
IPoint Snap(const Eigen::Vector2d& p);
Eigen::Vector2d Unsnap(const IPoint& p);

}  // namespace toonstyle::deform::internal
