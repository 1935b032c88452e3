// Golden images of the mesh rasterizer + compositor: a synthetic drawing (a
// soft-edged disk with stripes and a separate "arm" strip) on a grid mesh
// clipped to its alpha, bent smoothly, the arm drawn over the body.
//
// The goldens live in tests/unit/raster/golden/. To regenerate them after a
// deliberate change of the rendering, run the test with
//   TOONSTYLE_UPDATE_GOLDEN=1 ./toonstyle_mesh_raster_test --gtest_filter='MeshRasterGolden*'
// and look at the new PNGs before keeping them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "core/raster/canvas_composite.h"
#include "core/raster/mesh_rasterizer.h"
#include "tests/unit/raster/mesh_raster_fixtures.h"

namespace toonstyle::raster {
namespace {

// Largest per-channel difference (8-bit levels) allowed against a golden:
// float rounding differences between compilers or CPUs, nothing visible.
constexpr double kGoldenTolerance = 2;

std::filesystem::path GoldenDir() { return TOONSTYLE_RASTER_GOLDEN_DIR; }

bool UpdateGoldens() {
  const char* v = std::getenv("TOONSTYLE_UPDATE_GOLDEN");
  return v != nullptr && std::string(v) == "1";
}

// 96 x 96: a disk of radius 34 with a one-pixel soft rim (straight alpha),
// colour gradients and diagonal stripes; plus a 40 x 10 striped bar at the
// bottom-left corner (the arm).
cv::Mat SyntheticDrawing() {
  cv::Mat t(96, 96, CV_8UC4, cv::Scalar::all(0));
  for (int r = 0; r < 96; ++r) {
    for (int c = 0; c < 96; ++c) {
      const double d = std::hypot(c + 0.5 - 48, r + 0.5 - 42);
      const double a = std::clamp(34.5 - d, 0.0, 1.0);
      const bool stripe = ((c + r) / 6) % 2 == 0;
      cv::Vec4b& px = t.at<cv::Vec4b>(r, c);
      px = cv::Vec4b(static_cast<uchar>(stripe ? 40 : 200), static_cast<uchar>(2 * r),
                     static_cast<uchar>(255 - 2 * c), static_cast<uchar>(std::lround(255 * a)));
      if (r >= 84 && r < 94 && c >= 2 && c < 42) {
        px = cv::Vec4b(static_cast<uchar>((c / 4) % 2 ? 30 : 90), 160, 60, 255);
      }
    }
  }
  return t;
}

// Grid triangles (cells of 6 texels) whose centroid has alpha > 0, in two
// parts: the body (disk), then the arm (bar); arm vertices are separate.
testing::TestMesh ClippedMesh(const cv::Mat& tex, int* body_triangles) {
  const testing::TestMesh grid = testing::GridMesh(16, 16, 96, 96);
  testing::TestMesh m;
  const Eigen::Index nv = grid.uv.rows();
  m.uv.resize(2 * nv, 2);
  m.uv << grid.uv, grid.uv;
  std::vector<Eigen::Vector3i> body, arm;
  for (Eigen::Index f = 0; f < grid.F.rows(); ++f) {
    const Eigen::Vector2d centroid =
        (grid.uv.row(grid.F(f, 0)) + grid.uv.row(grid.F(f, 1)) + grid.uv.row(grid.F(f, 2))) / 3;
    const int c = static_cast<int>(centroid.x()), r = static_cast<int>(centroid.y());
    if (tex.at<cv::Vec4b>(r, c)[3] == 0) continue;
    const bool in_arm = r >= 84 && c < 42;
    const Eigen::Vector3i tri = grid.F.row(f).transpose() + Eigen::Vector3i::Constant(in_arm ? nv : 0);
    (in_arm ? arm : body).push_back(tri);
  }
  m.F.resize(static_cast<Eigen::Index>(body.size() + arm.size()), 3);
  Eigen::Index f = 0;
  for (const auto& t : body) m.F.row(f++) = t.transpose();
  for (const auto& t : arm) m.F.row(f++) = t.transpose();
  *body_triangles = static_cast<int>(body.size());
  // Body: bent like a bow and moved right; arm: raised across the body.
  m.positions.resize(m.uv.rows(), 2);
  for (Eigen::Index v = 0; v < m.uv.rows(); ++v) {
    const double x = m.uv(v, 0), y = m.uv(v, 1);
    if (v < nv) {
      m.positions.row(v) << 40 + x + 8 * std::sin(y / 30.0), 8 + y + 6 * std::cos(x / 25.0);
    } else {
      const double s = std::sin(0.5), k = std::cos(0.5);
      const double lx = x - 2, ly = y - 89;  // about the bar's left end
      m.positions.row(v) << 55 + k * lx + s * ly + 0.002 * lx * lx, 70 - s * lx + k * ly;
    }
  }
  return m;
}

void CheckOrUpdate(const cv::Mat& image, const std::string& name) {
  const std::filesystem::path path = GoldenDir() / name;
  if (UpdateGoldens()) {
    std::filesystem::create_directories(GoldenDir());
    ASSERT_TRUE(cv::imwrite(path.string(), image)) << path;
    GTEST_SKIP() << "wrote golden " << path;
  }
  const cv::Mat golden = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(golden.empty()) << "missing golden " << path
                               << " (run with TOONSTYLE_UPDATE_GOLDEN=1 to create it)";
  ASSERT_EQ(golden.size(), image.size()) << name;
  ASSERT_EQ(golden.type(), image.type()) << name;
  EXPECT_LE(cv::norm(golden, image, cv::NORM_INF), kGoldenTolerance) << name;
}

struct Scene {
  cv::Mat canvas;
  int body_triangles = 0;
  int num_triangles = 0;
};

Scene Draw(int type) {
  const cv::Mat tex = SyntheticDrawing();
  Scene s;
  const testing::TestMesh m = ClippedMesh(tex, &s.body_triangles);
  s.num_triangles = static_cast<int>(m.F.rows());
  s.canvas = testing::Render(m, tex, 160, 120, {}, type);
  return s;
}

TEST(MeshRasterGolden, BentCharacterOverColourBgr) {
  const Scene s = Draw(CV_32FC4);
  ASSERT_GT(s.body_triangles, 200);
  ASSERT_GT(s.num_triangles - s.body_triangles, 10);
  CompositeOptions o;
  o.background_color = cv::Scalar(225, 235, 240);
  cv::Mat bgr;
  ASSERT_TRUE(CompositeCanvas(s.canvas, o, &bgr).ok());
  CheckOrUpdate(bgr, "mesh_raster_bent_bgr.png");
}

TEST(MeshRasterGolden, BentCharacterStraightAlphaBgraFrom8BitCanvas) {
  const Scene s = Draw(CV_8UC4);
  CompositeOptions o;
  o.output = CompositeOutput::kBgra;
  cv::Mat bgra;
  ASSERT_TRUE(CompositeCanvas(s.canvas, o, &bgra).ok());
  CheckOrUpdate(bgra, "mesh_raster_bent_bgra.png");
}

}  // namespace
}  // namespace toonstyle::raster
