// Bad inputs to the mesh rasterizer and the compositor: each is rejected
// with InvalidArgument and a message naming the field (and the vertex,
// triangle or entry) that is wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "core/raster/canvas_composite.h"
#include "core/raster/mesh_rasterizer.h"
#include "tests/unit/raster/mesh_raster_fixtures.h"

namespace toonstyle::raster {
namespace {

using ::testing::HasSubstr;
using testing::GridMesh;
using testing::RandomTexture;
using testing::TestMesh;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void ExpectInvalid(const absl::Status& s, const std::string& part) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(part));
}

struct Inputs {
  cv::Mat texture = RandomTexture(8, 8, 1);
  TestMesh mesh = GridMesh(2, 1, 8, 8);  // 6 vertices, 4 triangles
  std::vector<int> order;
  MeshRasterOptions options;
  cv::Mat canvas = *NewCanvas(16, 16);

  absl::Status Run() {
    return RasterizeMesh(texture, mesh.uv, mesh.positions, mesh.F, order, options, &canvas);
  }
};

TEST(MeshRasterErrors, GoodInputsAreAccepted) {
  Inputs in;
  EXPECT_TRUE(in.Run().ok());
}

TEST(MeshRasterErrors, TextureEmptyOrNotBgra) {
  Inputs in;
  in.texture = cv::Mat();
  ExpectInvalid(in.Run(), "texture is empty");
  in.texture = cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0));
  ExpectInvalid(in.Run(), "texture must be CV_8UC4");
}

TEST(MeshRasterErrors, UvShapeAndValues) {
  Inputs in;
  in.mesh.uv = Eigen::MatrixXd::Zero(6, 3);
  ExpectInvalid(in.Run(), "uv is 6 by 3");
  in = Inputs();
  in.mesh.uv(2, 1) = kNaN;
  ExpectInvalid(in.Run(), "uv of vertex 2 is not finite");
  in = Inputs();
  in.mesh.uv.resize(0, 2);
  ExpectInvalid(in.Run(), "uv has no vertices");
}

TEST(MeshRasterErrors, FacesShapeAndIndices) {
  Inputs in;
  in.mesh.F = Eigen::MatrixXi::Zero(2, 4);
  ExpectInvalid(in.Run(), "F is 2 by 4");
  in = Inputs();
  in.mesh.F.resize(0, 3);
  ExpectInvalid(in.Run(), "F is 0 by 3");
  in = Inputs();
  in.mesh.F(1, 2) = 9;
  ExpectInvalid(in.Run(), "F(1, 2) = 9 is outside [0, #V = 6)");
  in = Inputs();
  in.mesh.F(0, 0) = -1;
  ExpectInvalid(in.Run(), "F(0, 0) = -1");
  in = Inputs();
  in.mesh.F.row(3) << 4, 4, 5;
  ExpectInvalid(in.Run(), "F row 3 (4, 4, 5) repeats a vertex");
}

TEST(MeshRasterErrors, PositionsShapeNaNAndMagnitudeNameTheVertex) {
  Inputs in;
  in.mesh.positions = in.mesh.positions.topRows(5).eval();
  ExpectInvalid(in.Run(), "positions is 5 by 2, expected #V by 2 with #V = 6");
  in = Inputs();
  in.mesh.positions(3, 0) = kNaN;
  ExpectInvalid(in.Run(), "positions of vertex 3 is not finite");
  in = Inputs();
  in.mesh.positions(1, 1) = -std::numeric_limits<double>::infinity();
  ExpectInvalid(in.Run(), "positions of vertex 1 is not finite");
  in = Inputs();
  in.mesh.positions(4, 0) = 1e9;
  ExpectInvalid(in.Run(), "positions of vertex 4");
}

TEST(MeshRasterErrors, OrderOutOfRangeOrRepeated) {
  Inputs in;
  in.order = {0, 4};
  ExpectInvalid(in.Run(), "order[1] = 4 is outside [0, #F = 4)");
  in.order = {2, -1};
  ExpectInvalid(in.Run(), "order[1] = -1");
  in.order = {2, 0, 2};
  ExpectInvalid(in.Run(), "order[2] = 2 repeats order[0]");
}

TEST(MeshRasterErrors, CanvasNullEmptyWrongTypeOrAbsurdSize) {
  Inputs in;
  EXPECT_EQ(RasterizeMesh(in.texture, in.mesh.uv, in.mesh.positions, in.mesh.F, {}, {}, nullptr)
                .code(),
            absl::StatusCode::kInvalidArgument);
  in.canvas = cv::Mat();
  ExpectInvalid(in.Run(), "canvas is empty");
  in.canvas = cv::Mat(16, 16, CV_8UC3);
  ExpectInvalid(in.Run(), "canvas must be CV_32FC4 or CV_8UC4");
  in.canvas = cv::Mat(16, 16, CV_64FC4);
  ExpectInvalid(in.Run(), "got CV_64FC4");
  in.canvas = cv::Mat(1, kMaxCanvasSide + 1, CV_8UC4);
  ExpectInvalid(in.Run(), "canvas is 16385 x 1 pixels");
  ExpectInvalid(NewCanvas(0, 10).status(), "canvas size 0 x 10");
  ExpectInvalid(NewCanvas(100000, 100000).status(), "canvas size 100000 x 100000");
  ExpectInvalid(NewCanvas(16, 16, CV_8UC3).status(), "canvas type");
}

TEST(MeshRasterErrors, OptionsAndUnfilledPrecomputation) {
  Inputs in;
  in.options.num_threads = 0;
  ExpectInvalid(in.Run(), "options: num_threads = 0");
  MeshRasterPrecomputation empty;
  ExpectInvalid(RasterizeMesh(empty, in.mesh.positions, {}, {}, &in.canvas),
                "call MeshRasterPrecompute first");
  ExpectInvalid(MeshRasterPrecompute(in.texture, in.mesh.uv, in.mesh.F, nullptr), "data is null");
}

TEST(MeshRasterErrors, TextureWithMaskTypesAndSizes) {
  const cv::Mat tex = RandomTexture(8, 6, 1);
  ExpectInvalid(TextureWithMask(cv::Mat(), cv::Mat()).status(), "an empty one");
  ExpectInvalid(TextureWithMask(cv::Mat(6, 8, CV_32FC4), cv::Mat(6, 8, CV_8UC1)).status(),
                "got CV_32FC4");
  ExpectInvalid(TextureWithMask(tex, cv::Mat(6, 7, CV_8UC1)).status(),
                "mask must be CV_8UC1 of the texture's size 8 x 6, got CV_8UC1 of 7 x 6");
  ExpectInvalid(TextureWithMask(tex, cv::Mat(6, 8, CV_8UC3)).status(), "got CV_8UC3");
}

TEST(CompositeErrors, BackgroundOptionsAndCanvas) {
  const cv::Mat canvas = *NewCanvas(8, 6);
  cv::Mat out;
  CompositeOptions o;
  o.background = cv::Mat(6, 9, CV_8UC3);
  ExpectInvalid(CompositeCanvas(canvas, o, &out), "background is 9 x 6 but the canvas is 8 x 6");
  o.background = cv::Mat(6, 8, CV_32FC3);
  ExpectInvalid(CompositeCanvas(canvas, o, &out), "options: background must be CV_8UC3");
  o = CompositeOptions();
  o.background_color = cv::Scalar(0, 300, 0);
  ExpectInvalid(CompositeCanvas(canvas, o, &out), "background_color[1] = 300");
  o = CompositeOptions();
  o.num_threads = 999;
  ExpectInvalid(CompositeCanvas(canvas, o, &out), "num_threads = 999");
  ExpectInvalid(CompositeCanvas(cv::Mat(6, 8, CV_8UC3), {}, &out), "canvas must be");
  ExpectInvalid(CompositeCanvas(canvas, {}, nullptr), "out is null");
}

}  // namespace
}  // namespace toonstyle::raster
