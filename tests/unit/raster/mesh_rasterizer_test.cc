// Tests of RasterizeMesh: texture reproduction, scaling, drawing order,
// seams, wild input and thread counts. Anti-aliasing is in
// mesh_raster_antialias_test.cc, bad inputs in mesh_rasterizer_errors_test.cc,
// golden images in mesh_raster_golden_test.cc.
#include "core/raster/mesh_rasterizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "tests/unit/raster/mesh_raster_fixtures.h"

namespace toonstyle::raster {
namespace {

using testing::GridMesh;
using testing::MapAffine;
using testing::MaxDiff;
using testing::RandomTexture;
using testing::Render;
using testing::Similarity;
using testing::TestMesh;

// A float canvas holds premultiplied 8-bit texels divided by 255; this is
// the rounding of premultiplying a texel, in canvas units.
constexpr double kTexelTolerance = 0.5 / 255;
// Colour of the same sample point interpolated from different triangles:
// the bilinear weights have 7 bits, so two such samples differ by a few levels.
constexpr double kBilinearTolerance = 3.0 / 255;
// Coverage of a pixel crossed by an edge, as the exact box filter gives it,
// up to float rounding and the 1/256 pixel snapping of positions.
constexpr double kCoverageTolerance = 0.005;

cv::Vec4f PremultipliedTexel(const cv::Mat& tex, int r, int c) {
  const cv::Vec4b t = tex.at<cv::Vec4b>(r, c);
  const double a = t[3] / 255.0;
  return cv::Vec4f(static_cast<float>(t[0] * a / 255), static_cast<float>(t[1] * a / 255),
                   static_cast<float>(t[2] * a / 255), static_cast<float>(a));
}

double MaxChannelDiff(const cv::Vec4f& a, const cv::Vec4f& b) {
  double d = 0;
  for (int k = 0; k < 4; ++k) d = std::max(d, std::abs(static_cast<double>(a[k] - b[k])));
  return d;
}

TEST(MeshRaster, IdentityQuadReproducesTextureAtOneToOne) {
  const cv::Mat tex = RandomTexture(40, 30, 3, /*alpha=*/-1);
  TestMesh m = GridMesh(1, 1, 40, 30);
  MapAffine(&m, Eigen::Matrix2d::Identity(), Eigen::Vector2d(5, 7));
  const cv::Mat canvas = Render(m, tex, 60, 50);
  double worst_inside = 0, worst_outside = 0;
  for (int r = 0; r < canvas.rows; ++r) {
    for (int c = 0; c < canvas.cols; ++c) {
      const cv::Vec4f px = canvas.at<cv::Vec4f>(r, c);
      const bool inside = c >= 5 && c < 45 && r >= 7 && r < 37;
      if (inside) {
        worst_inside = std::max(worst_inside,
                                MaxChannelDiff(px, PremultipliedTexel(tex, r - 7, c - 5)));
      } else {
        worst_outside = std::max(worst_outside, MaxChannelDiff(px, cv::Vec4f(0, 0, 0, 0)));
      }
    }
  }
  EXPECT_LE(worst_inside, kTexelTolerance);
  EXPECT_EQ(worst_outside, 0);

  // The 8-bit canvas holds the premultiplied texel itself.
  const cv::Mat bytes = Render(m, tex, 60, 50, {}, CV_8UC4);
  for (int r = 0; r < tex.rows; ++r) {
    for (int c = 0; c < tex.cols; ++c) {
      const cv::Vec4f p = PremultipliedTexel(tex, r, c) * 255.0f;
      const cv::Vec4b got = bytes.at<cv::Vec4b>(r + 7, c + 5);
      for (int k = 0; k < 4; ++k) ASSERT_NEAR(got[k], p[k], 0.5 + 1e-3) << r << "," << c;
    }
  }
}

TEST(MeshRaster, DoubleScaleKeepsBlockColours) {
  // 4 x 4 blocks of 8 x 8 texels, each of one opaque colour.
  const cv::Mat colours = RandomTexture(4, 4, 11);
  cv::Mat tex;
  cv::resize(colours, tex, cv::Size(32, 32), 0, 0, cv::INTER_NEAREST);
  TestMesh m = GridMesh(4, 4, 32, 32);
  MapAffine(&m, 2 * Eigen::Matrix2d::Identity(), Eigen::Vector2d(3, 3));
  const cv::Mat canvas = Render(m, tex, 70, 70);
  // At 2x, pixels 3 or more from a block's border sample that block only.
  for (int bj = 0; bj < 4; ++bj) {
    for (int bi = 0; bi < 4; ++bi) {
      const cv::Vec4f want = PremultipliedTexel(colours, bj, bi);
      for (int r = 3 + 16 * bj + 3; r < 3 + 16 * bj + 13; ++r) {
        for (int c = 3 + 16 * bi + 3; c < 3 + 16 * bi + 13; ++c) {
          ASSERT_LE(MaxChannelDiff(canvas.at<cv::Vec4f>(r, c), want), kTexelTolerance)
              << "block " << bi << "," << bj << " pixel " << c << "," << r;
        }
      }
    }
  }
}

TEST(MeshRaster, LaterTriangleIsDrawnOverEarlierInEitherOrder) {
  cv::Mat tex(10, 20, CV_8UC4, cv::Scalar(0, 0, 255, 255));                 // red
  tex(cv::Rect(10, 0, 10, 10)).setTo(cv::Scalar(255, 0, 0, 255));           // blue
  TestMesh m;
  m.uv.resize(6, 2);
  m.uv << 1, 1, 9, 1, 1, 9, 11, 1, 19, 1, 11, 9;
  m.positions.resize(6, 2);
  m.positions << 10, 10, 40, 10, 10, 40, 15, 15, 45, 15, 15, 45;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 3, 4, 5;
  const cv::Vec4f red(0, 0, 1, 1), blue(1, 0, 0, 1);
  const struct {
    std::vector<int> order;
    cv::Vec4f on_top;
  } cases[] = {{{}, blue}, {{0, 1}, blue}, {{1, 0}, red}};
  for (const auto& k : cases) {
    const cv::Mat canvas = Render(m, tex, 50, 50, {}, CV_32FC4, k.order);
    EXPECT_LE(MaxChannelDiff(canvas.at<cv::Vec4f>(20, 20), k.on_top), kTexelTolerance)
        << "order size " << k.order.size();
    EXPECT_LE(MaxChannelDiff(canvas.at<cv::Vec4f>(12, 12), red), kTexelTolerance);
    EXPECT_LE(MaxChannelDiff(canvas.at<cv::Vec4f>(17, 40), blue), kTexelTolerance);
  }
  // A subset draws only its triangles.
  const cv::Mat only_b = Render(m, tex, 50, 50, {}, CV_32FC4, {1});
  EXPECT_EQ(only_b.at<cv::Vec4f>(12, 12)[3], 0.0f);
}

TEST(MeshRaster, ManyTrianglesLeaveNoSeamAndNoDoubleBlend) {
  // Half transparent: a seam would show as alpha below 0.5, a pixel blended
  // twice as 0.75.
  const cv::Mat tex = RandomTexture(64, 48, 5, /*alpha=*/128);
  const double alpha = 128 / 255.0;
  TestMesh coarse = GridMesh(1, 1, 64, 48);
  TestMesh fine = GridMesh(12, 9, 64, 48, /*jitter=*/0.35, /*seed=*/5);
  const Eigen::Matrix2d a = Similarity(17, 1.3);
  const Eigen::Vector2d t(25.3, 5.6);
  MapAffine(&coarse, a, t);
  MapAffine(&fine, a, t);
  for (bool antialias : {true, false}) {
    MeshRasterOptions o;
    o.antialias = antialias;
    const cv::Mat c2 = Render(coarse, tex, 130, 100, o);
    const cv::Mat cn = Render(fine, tex, 130, 100, o);
    const Eigen::Matrix2d inv = a.inverse();
    int interior = 0;
    for (int r = 0; r < cn.rows; ++r) {
      for (int c = 0; c < cn.cols; ++c) {
        const Eigen::Vector2d uv = inv * (Eigen::Vector2d(c + 0.5, r + 0.5) - t);
        if (uv.x() < 1.5 || uv.y() < 1.5 || uv.x() > 62.5 || uv.y() > 46.5) continue;
        ++interior;
        ASSERT_NEAR(cn.at<cv::Vec4f>(r, c)[3], alpha, 1e-6) << c << "," << r;
      }
    }
    EXPECT_GT(interior, 4000);
    // Same picture as the two-triangle quad, borders included: coverage to
    // kCoverageTolerance, colour to the bilinear weights' rounding (each
    // triangle derives its own texture map from its own vertices).
    double alpha_diff = 0, colour_diff = 0;
    for (int r = 0; r < cn.rows; ++r) {
      for (int c = 0; c < cn.cols; ++c) {
        const cv::Vec4f p = c2.at<cv::Vec4f>(r, c), q = cn.at<cv::Vec4f>(r, c);
        alpha_diff = std::max(alpha_diff, std::abs(static_cast<double>(p[3] - q[3])));
        for (int k = 0; k < 3; ++k) {
          colour_diff = std::max(colour_diff, std::abs(static_cast<double>(p[k] - q[k])));
        }
      }
    }
    EXPECT_LE(alpha_diff, kCoverageTolerance) << "antialias " << antialias;
    EXPECT_LE(colour_diff, kBilinearTolerance) << "antialias " << antialias;
  }
}

TEST(MeshRaster, SharedEdgesThroughPixelCentresAreDrawnOnce) {
  // Every interior edge (rows, columns and diagonals of a 5-pixel grid
  // shifted by half a pixel) runs through pixel centres: the fill rule must
  // give each such centre to exactly one triangle, or alpha shows 0 or 0.75.
  const cv::Mat tex = RandomTexture(40, 30, 6, /*alpha=*/128);
  for (double scale : {1.0, 2.0}) {
    TestMesh m = GridMesh(8, 6, 40, 30);
    MapAffine(&m, scale * Eigen::Matrix2d::Identity(), Eigen::Vector2d(2.5, 3.5));
    const cv::Mat canvas = Render(m, tex, 90, 70);
    for (int r = 5; r < static_cast<int>(3 + 30 * scale) - 1; ++r) {
      for (int c = 4; c < static_cast<int>(2 + 40 * scale) - 1; ++c) {
        ASSERT_NEAR(canvas.at<cv::Vec4f>(r, c)[3], 128 / 255.0, 1e-6)
            << "scale " << scale << " pixel " << c << "," << r;
      }
    }
  }
}

TEST(MeshRaster, WildTrianglesAreDrawnOrSkippedSafely) {
  // Seeded garbage: slivers, repeated positions, mirrored and huge triangles
  // reaching far off the canvas (up to the position limit), both canvases.
  const cv::Mat tex = RandomTexture(16, 16, 3, -1);
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> near(-20, 80), unit(0, 1);
  const double far = kMaxPositionMagnitude - 1;
  for (int trial = 0; trial < 200; ++trial) {
    TestMesh m = GridMesh(3, 3, 16, 16, 0.3, trial);
    for (Eigen::Index v = 0; v < m.positions.rows(); ++v) {
      const double pick = unit(rng);
      for (int c = 0; c < 2; ++c) {
        m.positions(v, c) = pick < 0.1 ? (unit(rng) < 0.5 ? -far : far) * unit(rng)
                            : pick < 0.2 ? m.positions(0, c)  // collapses onto vertex 0
                                         : near(rng);
      }
    }
    for (int type : {CV_32FC4, CV_8UC4}) {
      const cv::Mat canvas = Render(m, tex, 64, 48, {}, type);
      double most = 0;
      cv::minMaxLoc(canvas.reshape(1), nullptr, &most);
      ASSERT_LE(most, type == CV_32FC4 ? 1 + 1e-5 : 255) << "trial " << trial;
    }
  }
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

TEST(MeshRaster, ThreadCountsGiveBitIdenticalCanvases) {
  const cv::Mat tex = RandomTexture(200, 150, 9, /*alpha=*/-1);
  TestMesh m = GridMesh(20, 15, 200, 150, 0.35, 9);
  // A smooth bend that folds the mesh over itself in places, drawn in a
  // seeded random order, so overlapping triangles depend on the order.
  for (Eigen::Index i = 0; i < m.uv.rows(); ++i) {
    const double x = m.uv(i, 0), y = m.uv(i, 1);
    m.positions(i, 0) = 20 + x + 30 * std::sin(y / 25.0);
    m.positions(i, 1) = 15 + y + 40 * std::sin(x / 40.0);
  }
  std::vector<int> order(m.F.rows());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(4));
  for (int type : {CV_32FC4, CV_8UC4}) {
    for (bool clear : {false, true}) {
      MeshRasterOptions o;
      o.clear = clear;
      const cv::Mat one = Render(m, tex, 257, 233, o, type, order);
      for (int threads : {2, 3, 7}) {
        o.num_threads = threads;
        EXPECT_TRUE(Identical(one, Render(m, tex, 257, 233, o, type, order)))
            << threads << " threads, type " << type << " clear " << clear;
      }
    }
  }
}

TEST(MeshRaster, PrecomputedCallMatchesOneOffCallAndClears) {
  const cv::Mat tex = RandomTexture(50, 40, 21, -1);
  TestMesh m = GridMesh(5, 4, 50, 40, 0.3, 21);
  MapAffine(&m, Similarity(-25, 1.7), Eigen::Vector2d(30, 40));
  MeshRasterPrecomputation data;
  ASSERT_TRUE(MeshRasterPrecompute(tex, m.uv, m.F, &data).ok());
  cv::Mat canvas(120, 120, CV_32FC4, cv::Scalar(0.2, 0.2, 0.2, 0.5));  // left-over
  MeshRasterOptions o;
  o.clear = true;
  ASSERT_TRUE(RasterizeMesh(data, m.positions, {}, o, &canvas).ok());
  EXPECT_TRUE(Identical(canvas, Render(m, tex, 120, 120)));
}

TEST(MeshRaster, TextureWithMaskTakesTheSilhouetteFromTheMask) {
  cv::Mat opaque = RandomTexture(6, 4, 8);  // alpha 255 everywhere
  cv::Mat mask(4, 6, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(1, 1, 3, 2)).setTo(255);
  mask.at<uchar>(0, 5) = 128;
  opaque.at<cv::Vec4b>(0, 5)[3] = 128;  // both halve: 64
  const absl::StatusOr<cv::Mat> t = TextureWithMask(opaque, mask);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->at<cv::Vec4b>(2, 2)[3], 255);
  EXPECT_EQ(t->at<cv::Vec4b>(0, 0)[3], 0);
  EXPECT_EQ(t->at<cv::Vec4b>(0, 5)[3], 64);
  EXPECT_EQ(t->at<cv::Vec4b>(2, 2)[1], opaque.at<cv::Vec4b>(2, 2)[1]);  // colour kept
  cv::Mat bgr;
  cv::cvtColor(opaque, bgr, cv::COLOR_BGRA2BGR);
  EXPECT_EQ(TextureWithMask(bgr, mask)->at<cv::Vec4b>(2, 2)[3], 255);
}

TEST(MeshRaster, BoundaryOfGridIsItsPerimeter) {
  const TestMesh m = GridMesh(5, 4, 50, 40, 0.2);
  MeshRasterPrecomputation data;
  ASSERT_TRUE(MeshRasterPrecompute(RandomTexture(8, 8, 1), m.uv, m.F, &data).ok());
  EXPECT_EQ(data.boundary_edges.rows(), 2 * (5 + 4));
  EXPECT_EQ(data.boundary_neighbors(0, 0), 1);  // corner: right and below
  EXPECT_EQ(data.boundary_neighbors(0, 1), 6);
  EXPECT_EQ(data.boundary_neighbors(7, 0), -1);  // interior vertex
  int boundary_vertices = 0;
  for (Eigen::Index v = 0; v < data.boundary_neighbors.rows(); ++v) {
    boundary_vertices += data.boundary_neighbors(v, 0) >= 0;
  }
  EXPECT_EQ(boundary_vertices, 2 * (5 + 4));
}

}  // namespace
}  // namespace toonstyle::raster
