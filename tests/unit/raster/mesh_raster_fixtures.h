// Synthetic textures and meshes for the mesh rasterizer tests (no files
// from ../shared): seeded, so every run draws the same pictures.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "core/raster/mesh_rasterizer.h"

namespace toonstyle::raster::testing {

struct TestMesh {
  Eigen::MatrixXd uv;         // #V by 2 texture pixels
  Eigen::MatrixXd positions;  // #V by 2 output pixels
  Eigen::MatrixXi F;          // #F by 3
};

// BGRA texture with seeded random colours; alpha fixed (0..255) or random
// per texel when alpha < 0.
inline cv::Mat RandomTexture(int w, int h, uint32_t seed, int alpha = 255) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat t(h, w, CV_8UC4);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      cv::Vec4b& px = t.at<cv::Vec4b>(r, c);
      for (int k = 0; k < 3; ++k) px[k] = static_cast<uint8_t>(byte(rng));
      px[3] = static_cast<uint8_t>(alpha < 0 ? byte(rng) : alpha);
    }
  }
  return t;
}

// An nx by ny grid of cells over [0, w] x [0, h] (uv), each cell split into
// two triangles along alternating diagonals; interior vertices moved by up
// to `jitter` cells (seeded), so interior edges run at arbitrary slopes.
// positions = uv.
inline TestMesh GridMesh(int nx, int ny, double w, double h, double jitter = 0,
                         uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> off(-jitter, jitter);
  TestMesh m;
  m.uv.resize((nx + 1) * (ny + 1), 2);
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const bool interior = i > 0 && j > 0 && i < nx && j < ny;
      m.uv(j * (nx + 1) + i, 0) = (i + (interior ? off(rng) : 0)) * w / nx;
      m.uv(j * (nx + 1) + i, 1) = (j + (interior ? off(rng) : 0)) * h / ny;
    }
  }
  m.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        m.F.row(f++) << a, b, d;
        m.F.row(f++) << a, d, c;
      } else {
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << b, d, c;
      }
    }
  }
  m.positions = m.uv;
  return m;
}

// positions = A * uv + t, row by row.
inline void MapAffine(TestMesh* m, const Eigen::Matrix2d& a, const Eigen::Vector2d& t) {
  m->positions = (m->uv * a.transpose()).rowwise() + t.transpose();
}

// Rotation by `degrees` times `scale`.
inline Eigen::Matrix2d Similarity(double degrees, double scale) {
  const double r = degrees * 3.14159265358979323846 / 180;
  Eigen::Matrix2d a;
  a << std::cos(r), -std::sin(r), std::sin(r), std::cos(r);
  return scale * a;
}

// Draws m into a new transparent canvas; fails the test on error.
inline cv::Mat Render(const TestMesh& m, const cv::Mat& texture, int width, int height,
                      const MeshRasterOptions& options = {}, int type = CV_32FC4,
                      const std::vector<int>& order = {}) {
  cv::Mat canvas = *NewCanvas(width, height, type);
  const absl::Status s =
      RasterizeMesh(texture, m.uv, m.positions, m.F, order, options, &canvas);
  EXPECT_TRUE(s.ok()) << s;
  return canvas;
}

// Largest absolute difference between two images of the same size and type.
inline double MaxDiff(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_INF);
}

}  // namespace toonstyle::raster::testing
