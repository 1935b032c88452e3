// Tests of the anti-aliased silhouette: coverage of pixels crossed by
// boundary edges against exact areas (half pixels, slanted edges, bends
// measured by supersampling, the area of randomly placed meshes).
#include "core/raster/mesh_rasterizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tests/unit/raster/mesh_raster_fixtures.h"

namespace toonstyle::raster {
namespace {

using testing::GridMesh;
using testing::MapAffine;
using testing::Render;
using testing::Similarity;
using testing::TestMesh;

// Coverage of a pixel crossed by an edge, as the exact box filter gives it,
// up to float rounding and the 1/256 pixel snapping of positions.
constexpr double kCoverageTolerance = 0.005;
// Coverage near a vertex where the silhouette bends: one edge's box filter
// stands in for the exact coverage of the corner there.
constexpr double kCornerTolerance = 0.1;

TEST(MeshRaster, EdgeAtHalfPixelGivesHalfCoverage) {
  const cv::Mat white(40, 40, CV_8UC4, cv::Scalar::all(255));
  TestMesh m = GridMesh(1, 1, 20, 20);
  m.uv.array() += 5;  // well inside the texture: samples stay opaque
  // Left and right edges through pixel centres, top edge a quarter pixel in.
  MapAffine(&m, Eigen::Matrix2d::Identity(), Eigen::Vector2d(5.5, 5.25));
  const cv::Mat canvas = Render(m, white, 40, 40);
  auto alpha = [&](int r, int c) { return canvas.at<cv::Vec4f>(r, c)[3]; };
  for (int r = 12; r < 28; ++r) {
    EXPECT_NEAR(alpha(r, 10), 0.5, kCoverageTolerance) << r;
    EXPECT_NEAR(alpha(r, 30), 0.5, kCoverageTolerance) << r;
    EXPECT_EQ(alpha(r, 9), 0.0f);
    EXPECT_EQ(alpha(r, 31), 0.0f);
    EXPECT_NEAR(alpha(r, 11), 1.0, kCoverageTolerance);
  }
  for (int c = 12; c < 28; ++c) {
    EXPECT_NEAR(alpha(10, c), 0.75, kCoverageTolerance) << c;
    EXPECT_NEAR(alpha(30, c), 0.25, kCoverageTolerance) << c;
    EXPECT_EQ(alpha(9, c), 0.0f);
  }
}

// Column sums of alpha under a slanted straight edge: with the box filter
// each equals the exact area of the column under the edge; a staircase
// (pixel centre sampling) gives whole numbers instead.
std::vector<double> ColumnAreaErrors(bool antialias, double slope) {
  const cv::Mat white(140, 100, CV_8UC4, cv::Scalar::all(255));
  TestMesh m;
  m.uv.resize(4, 2);
  m.uv << 10, 20, 90, 20 + 80 * slope, 90, 130, 10, 130;
  m.positions = m.uv;
  m.F.resize(2, 3);
  m.F << 0, 1, 3, 1, 2, 3;
  MeshRasterOptions o;
  o.antialias = antialias;
  const cv::Mat canvas = Render(m, white, 100, 140, o);
  std::vector<double> errors;
  for (int c = 16; c < 84; ++c) {
    double sum = 0;
    for (int r = 0; r < canvas.rows; ++r) sum += canvas.at<cv::Vec4f>(r, c)[3];
    const double exact = 130 - (20 + (c + 0.5 - 10) * slope);
    errors.push_back(sum - exact);
  }
  return errors;
}

TEST(MeshRaster, SlantedEdgeCoverageIsSmoothNotStaircase) {
  for (double slope : {0.137, 0.61, 1.0, 1.3}) {
    double worst = 0;
    for (double e : ColumnAreaErrors(true, slope)) worst = std::max(worst, std::abs(e));
    EXPECT_LT(worst, kCoverageTolerance) << "slope " << slope;
    double worst_hard = 0;
    for (double e : ColumnAreaErrors(false, slope)) worst_hard = std::max(worst_hard, std::abs(e));
    EXPECT_GT(worst_hard, 0.2) << "slope " << slope << ": the hard edge should be a staircase";
  }
}

// Share of pixel (c, r) inside the simple polygon `poly`, by 32 x 32 point
// samples (crossing number).
double SupersampledCoverage(const std::vector<Eigen::Vector2d>& poly, int c, int r) {
  constexpr int kN = 32;
  int inside = 0;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      const Eigen::Vector2d p(c + (i + 0.5) / kN, r + (j + 0.5) / kN);
      bool in = false;
      for (size_t k = 0, l = poly.size() - 1; k < poly.size(); l = k++) {
        const Eigen::Vector2d& a = poly[k];
        const Eigen::Vector2d& b = poly[l];
        if ((a.y() > p.y()) != (b.y() > p.y()) &&
            p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) {
          in = !in;
        }
      }
      inside += in;
    }
  }
  return static_cast<double>(inside) / (kN * kN);
}

TEST(MeshRaster, BentSilhouetteNearItsVertexMatchesTheExactCoverage) {
  // Pentagons whose top bends at (40.3, y) by about 37 degrees, up (convex)
  // or down (concave), fanned from the bottom corners: near the bend each
  // pixel is weighed by one edge or the other (a split line shared by both),
  // never by both (the concave side) and never by none (the convex side).
  // Sixteen sub-pixel placements, so that some pixel centres fall where
  // the two edges' reaches meet.
  const cv::Mat white(100, 100, CV_8UC4, cv::Scalar::all(255));
  for (double bend_y : {20.2, 40.1}) {
    double worst = 0;
    for (int shift = 0; shift < 16; ++shift) {
      const Eigen::Vector2d d((shift % 4) * 0.25, (shift / 4) * 0.25);
      std::vector<Eigen::Vector2d> poly = {
          {10.2, 30.1}, {40.3, bend_y}, {70.4, 30.3}, {70.1, 60.2}, {10.3, 60.4}};
      TestMesh m;
      m.positions.resize(5, 2);
      for (int v = 0; v < 5; ++v) {
        poly[v] += d;
        m.positions.row(v) = poly[v].transpose();
      }
      m.uv = m.positions.array() + 10;
      m.F.resize(3, 3);
      m.F << 4, 0, 1, 4, 1, 3, 3, 1, 2;
      const cv::Mat canvas = Render(m, white, 100, 100);
      const int r0 = static_cast<int>(bend_y) - 4, c0 = 36;
      for (int r = r0; r < r0 + 9; ++r) {
        for (int c = c0; c < c0 + 9; ++c) {
          worst = std::max(worst, std::abs(canvas.at<cv::Vec4f>(r, c)[3] -
                                           SupersampledCoverage(poly, c, r)));
        }
      }
    }
    EXPECT_LT(worst, kCornerTolerance) << "bend at y = " << bend_y;
  }
}

TEST(MeshRaster, AreaIsPreservedUnderSeededRandomSimilarities) {
  // Property over many placements: the alpha integral of an opaque mesh is
  // its area (box filter: exact along straight edges; each sharp corner
  // over-covers by about 0.1 pixel^2, snapping adds less), and no pixel
  // exceeds full coverage.
  constexpr double kAreaTolerance = 1.0;  // pixels^2, for areas of 150..5400
  const cv::Mat white(40, 50, CV_8UC4, cv::Scalar::all(255));  // past the uv on all sides
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> angle(0, 360), scale(0.5, 3), shift(-3, 3);
  for (int trial = 0; trial < 300; ++trial) {
    TestMesh m = GridMesh(4, 3, 30, 20, 0.3, trial);
    m.uv.array() += 10;
    const double s = scale(rng);
    const Eigen::Matrix2d a = Similarity(angle(rng), s);
    const Eigen::Vector2d centre(64 + shift(rng), 64 + shift(rng));
    MapAffine(&m, a, centre - a * Eigen::Vector2d(25, 20));
    const cv::Mat canvas = Render(m, white, 128, 128);
    double sum = 0, most = 0;
    for (int r = 0; r < canvas.rows; ++r) {
      for (int c = 0; c < canvas.cols; ++c) {
        const float alpha = canvas.at<cv::Vec4f>(r, c)[3];
        sum += alpha;
        most = std::max(most, static_cast<double>(alpha));
      }
    }
    ASSERT_NEAR(sum, 600 * s * s, kAreaTolerance) << "trial " << trial << " scale " << s;
    ASSERT_LE(most, 1 + 1e-6) << "trial " << trial;
  }
}

}  // namespace
}  // namespace toonstyle::raster
