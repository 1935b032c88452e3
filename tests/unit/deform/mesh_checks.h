// Property checks shared by the mesh tests: what every MeshFromMask result
// must satisfy for the mask it came from, measured independently of the
// library (own areas, angles, coverage raster, edge bookkeeping).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "core/deform/mesh.h"

namespace toonstyle::deform::testing {

// Figures of one mesh against its mask (fg: CV_8UC1, 0/1 after specks).
struct MeshFacts {
  double area = 0;                 // sum of triangle areas, px^2
  double min_angle = 180;          // degrees
  double fraction_below_20 = 0;    // of triangles with min angle < 20 degrees
  double min_area_over_s2 = 0;     // smallest triangle area / spacing^2
  int pieces = 0;                  // distinct labels in mesh.piece
  int uncovered_deep_pixels = 0;   // fg pixels farther than s from the background, not covered
  int doubly_covered_pixels = 0;   // pixel centres inside two triangles
  int far_background_covered = 0;  // covered pixel centres farther than `tol` from fg
};

// Tolerance for how far (px) a triangle may reach past the mask: a contour
// chord cuts a concave corner by at most about 0.36 s.
double OutsideTolerance(double spacing);

// Checks topology (indices, orientation, every vertex used, each directed
// edge in at most one triangle, the one-triangle edges being exactly the
// loop edges, loops closed), inside-ness of centroids and edge midpoints
// (within OutsideTolerance of fg), pieces being the 4-connected components
// of fg, and fills the facts. Adds gtest failures; `what` names the case.
MeshFacts CheckMesh(const Mesh& mesh, const cv::Mat& fg, double spacing, const std::string& what);

// The quality bound of mesh.h: >= 99% of triangles with min angle >= 20
// degrees, none below 0.02 s^2, area within 3% of the pixel count, every
// pixel deeper than s covered, none twice, no far background covered.
void ExpectQuality(const MeshFacts& facts, const cv::Mat& fg, const std::string& what);

// Foreground of a grey test mask as 0/1.
cv::Mat Binary(const cv::Mat& mask);

}  // namespace toonstyle::deform::testing
