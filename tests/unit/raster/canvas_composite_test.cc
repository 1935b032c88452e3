// Tests of CompositeCanvas: premultiplied canvas over a colour or an image
// into BGR, and straight-alpha BGRA for PNG.
#include "core/raster/canvas_composite.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/raster/mesh_rasterizer.h"
#include "tests/unit/raster/mesh_raster_fixtures.h"

namespace toonstyle::raster {
namespace {

// One 8-bit level: the rounding of a value in [0, 1] to a byte.
constexpr int kByteTolerance = 1;

cv::Mat OnePixelCanvas(const cv::Vec4f& premultiplied, int type = CV_32FC4) {
  cv::Mat c(1, 1, CV_32FC4, cv::Scalar(premultiplied[0], premultiplied[1], premultiplied[2],
                                       premultiplied[3]));
  if (type == CV_8UC4) c.convertTo(c, CV_8UC4, 255.0);
  return c;
}

void ExpectBytes(const uchar* got, const std::vector<double>& want, const std::string& what) {
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_NEAR(got[k], want[k], kByteTolerance) << what << " channel " << k;
  }
}

TEST(Composite, CanvasOverColourGivesPremultipliedSum) {
  // Half-transparent orange-ish over grey (40, 80, 120): out = c + (1 - a) bg.
  const cv::Vec4f px(0.1f, 0.2f, 0.4f, 0.5f);
  for (int type : {CV_32FC4, CV_8UC4}) {
    CompositeOptions o;
    o.background_color = cv::Scalar(40, 80, 120);
    cv::Mat out;
    ASSERT_TRUE(CompositeCanvas(OnePixelCanvas(px, type), o, &out).ok());
    ASSERT_EQ(out.type(), CV_8UC3);
    ExpectBytes(out.ptr(0), {0.1 * 255 + 20, 0.2 * 255 + 40, 0.4 * 255 + 60}, "bgr");
  }
}

TEST(Composite, BgraOutputIsStraightAlpha) {
  const cv::Vec4f px(0.25f, 0.1f, 0.0f, 0.5f);
  CompositeOptions o;
  o.output = CompositeOutput::kBgra;
  cv::Mat out;
  ASSERT_TRUE(CompositeCanvas(OnePixelCanvas(px), o, &out).ok());
  ASSERT_EQ(out.type(), CV_8UC4);
  ExpectBytes(out.ptr(0), {127.5, 51, 0, 127.5}, "straight");
  // Transparent stays transparent black (no division by zero).
  ASSERT_TRUE(CompositeCanvas(OnePixelCanvas({0, 0, 0, 0}), o, &out).ok());
  ExpectBytes(out.ptr(0), {0, 0, 0, 0}, "transparent");
}

TEST(Composite, BackgroundImagesBgrAndBgraOverColour) {
  const cv::Vec4f px(0.2f, 0.0f, 0.0f, 0.25f);
  CompositeOptions o;
  o.background_color = cv::Scalar(0, 0, 200);
  o.background = cv::Mat(1, 1, CV_8UC3, cv::Scalar(100, 50, 10));
  cv::Mat out;
  ASSERT_TRUE(CompositeCanvas(OnePixelCanvas(px), o, &out).ok());
  ExpectBytes(out.ptr(0), {51 + 75, 37.5, 7.5}, "over BGR image");
  // A half-transparent background image sits over the colour itself.
  o.background = cv::Mat(1, 1, CV_8UC4, cv::Scalar(100, 50, 10, 128));
  ASSERT_TRUE(CompositeCanvas(OnePixelCanvas(px), o, &out).ok());
  const double a = 128 / 255.0;
  ExpectBytes(out.ptr(0),
              {51 + 0.75 * (100 * a), 0.75 * (50 * a), 0.75 * (10 * a + 200 * (1 - a))},
              "over BGRA image over colour");
  // kBgra over a BGRA image: alphas combine, colour un-premultiplied.
  o.output = CompositeOutput::kBgra;
  ASSERT_TRUE(CompositeCanvas(OnePixelCanvas(px), o, &out).ok());
  const double out_a = 0.25 + 0.75 * a;
  ExpectBytes(out.ptr(0),
              {(0.2 + 0.75 * a * 100 / 255) / out_a * 255, 0.75 * a * 50 / out_a,
               0.75 * a * 10 / out_a, out_a * 255},
              "bgra over image");
}

TEST(Composite, ThreadCountsGiveIdenticalFramesAndOutIsReused) {
  const cv::Mat tex = testing::RandomTexture(90, 70, 3, -1);
  testing::TestMesh m = testing::GridMesh(9, 7, 90, 70, 0.3, 3);
  testing::MapAffine(&m, testing::Similarity(30, 1.4), Eigen::Vector2d(60, 5));
  const cv::Mat canvas = testing::Render(m, tex, 161, 131);
  for (CompositeOutput kind : {CompositeOutput::kBgr, CompositeOutput::kBgra}) {
    CompositeOptions o;
    o.output = kind;
    cv::Mat one, many;
    ASSERT_TRUE(CompositeCanvas(canvas, o, &one).ok());
    const uchar* buffer = one.data;
    ASSERT_TRUE(CompositeCanvas(canvas, o, &one).ok());
    EXPECT_EQ(one.data, buffer);  // same size and type: no new allocation
    o.num_threads = 3;
    ASSERT_TRUE(CompositeCanvas(canvas, o, &many).ok());
    EXPECT_EQ(cv::norm(one, many, cv::NORM_INF), 0);
  }
}

}  // namespace
}  // namespace toonstyle::raster
