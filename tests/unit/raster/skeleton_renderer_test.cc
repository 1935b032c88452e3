// Tests of SkeletonRenderer: strokes where the limbs are, colors, the fit
// transform, missing points and input validation.
#include "core/raster/skeleton_renderer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/sample/motion_generator.h"

namespace toonstyle::raster {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Anti-aliasing only touches stroke borders; the centre of a stroke several
// pixels wide has exactly the stroke color, up to this rounding.
constexpr int kColorTolerance = 3;

// A standing figure in kWorld (cm, y up): arms straight out to the sides.
SkeletonSequence StickFigure(int frames = 1) {
  const double xy[kNumJoints][2] = {
      {0, 100},  {10, 95},  {10, 50},  {10, 5},   {-10, 95}, {-10, 50},
      {-10, 5},  {0, 125},  {0, 150},  {0, 160},  {0, 175},  {-20, 150},
      {-45, 150}, {-70, 150}, {20, 150}, {45, 150}, {70, 150}};
  SkeletonSequence s;
  s.character = "stick";
  s.space = CoordinateSpace::kWorld;
  s.points.resize(frames, kFeatureDim);
  s.confidence = Eigen::MatrixXd::Ones(frames, kNumJoints);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      s.set(f, j, Eigen::Vector2d(xy[j][0] + 5 * f, xy[j][1]));
    }
  }
  return s;
}

cv::Vec3b PixelAt(const cv::Mat& img, const Eigen::Vector2d& p) {
  return img.at<cv::Vec3b>(static_cast<int>(std::lround(p.y())),
                           static_cast<int>(std::lround(p.x())));
}

bool Near(const cv::Vec3b& px, const cv::Scalar& c) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(px[k] - static_cast<int>(c[k])) > kColorTolerance) return false;
  }
  return true;
}

Eigen::Vector2d Mid(const SkeletonRenderer& r, int f, Joint a, Joint b) {
  return 0.5 * (r.PixelAt(f, Index(a)) + r.PixelAt(f, Index(b)));
}

TEST(SkeletonRenderer, DrawsSideColorsAtLimbMidpointsAndBackgroundElsewhere) {
  SkeletonRenderOptions o;
  o.width = 320;
  o.height = 240;
  auto r = SkeletonRenderer::Create(StickFigure(), o);
  ASSERT_TRUE(r.ok()) << r.status();
  const cv::Mat img = r->RenderFrame(0);
  ASSERT_EQ(img.type(), CV_8UC3);
  ASSERT_EQ(img.cols, 320);
  ASSERT_EQ(img.rows, 240);
  EXPECT_TRUE(Near(PixelAt(img, Mid(*r, 0, Joint::kRKnee, Joint::kRAnkle)),
                   o.right_color));
  EXPECT_TRUE(Near(PixelAt(img, Mid(*r, 0, Joint::kLKnee, Joint::kLAnkle)),
                   o.left_color));
  EXPECT_TRUE(Near(PixelAt(img, Mid(*r, 0, Joint::kLElbow, Joint::kLWrist)),
                   o.left_color));
  EXPECT_TRUE(Near(PixelAt(img, Mid(*r, 0, Joint::kPelvis, Joint::kSpine)),
                   o.center_color));
  EXPECT_TRUE(Near(PixelAt(img, r->PixelAt(0, Index(Joint::kRKnee))),
                   o.joint_color));
  // Far from the figure: corners and the empty space between arm and leg.
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(2, 2), o.background_color));
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(237, 317), o.background_color));
  const Eigen::Vector2d gap(r->PixelAt(0, Index(Joint::kRWrist)).x(),
                            r->PixelAt(0, Index(Joint::kRKnee)).y());
  EXPECT_TRUE(Near(PixelAt(img, gap), o.background_color));
}

TEST(SkeletonRenderer, WorldIsFlippedToImageRowsButImageSpaceIsNot) {
  SkeletonSequence world = StickFigure();
  SkeletonSequence image = world;
  image.space = CoordinateSpace::kImage;
  auto rw = SkeletonRenderer::Create(world, {});
  auto ri = SkeletonRenderer::Create(image, {});
  ASSERT_TRUE(rw.ok() && ri.ok());
  const int head = Index(Joint::kHead), ankle = Index(Joint::kRAnkle);
  EXPECT_LT(rw->PixelAt(0, head).y(), rw->PixelAt(0, ankle).y());
  EXPECT_GT(ri->PixelAt(0, head).y(), ri->PixelAt(0, ankle).y());
}

TEST(SkeletonRenderer, FitKeepsAspectRatio) {
  SkeletonRenderOptions o;
  o.width = 400;
  o.height = 200;  // wide image, tall figure: height limits the scale
  auto r = SkeletonRenderer::Create(StickFigure(), o);
  ASSERT_TRUE(r.ok());
  // The arm is horizontal (25 cm per bone), the shin vertical (45 cm).
  const double arm = (r->PixelAt(0, Index(Joint::kRWrist)) -
                      r->PixelAt(0, Index(Joint::kRElbow))).norm();
  const double shin = (r->PixelAt(0, Index(Joint::kRAnkle)) -
                       r->PixelAt(0, Index(Joint::kRKnee))).norm();
  EXPECT_NEAR(arm / 25.0, shin / 45.0, 1e-9);
}

TEST(SkeletonRenderer, FitKeepsEveryFrameOfAMovingClipInsideTheImage) {
  sample::SampleOptions so;
  so.num_characters = 1;
  so.motion_classes = {"walk"};
  so.clips_per_pair = 1;
  so.frames_per_clip = 60;
  auto lib = sample::GenerateSampleLibrary(so);
  ASSERT_TRUE(lib.ok()) << lib.status();
  SkeletonRenderOptions o;
  o.width = 160;
  o.height = 96;
  o.margin = 0;  // the tightest fit still must not cut anything off
  auto r = SkeletonRenderer::Create(lib->front(), o);
  ASSERT_TRUE(r.ok()) << r.status();
  for (int f = 0; f < r->num_frames(); ++f) {
    const cv::Mat img = r->RenderFrame(f);
    int ink_on_border = 0;
    for (int x = 0; x < img.cols; ++x) {
      ink_on_border += !Near(img.at<cv::Vec3b>(0, x), o.background_color);
      ink_on_border += !Near(img.at<cv::Vec3b>(img.rows - 1, x),
                             o.background_color);
    }
    for (int y = 0; y < img.rows; ++y) {
      ink_on_border += !Near(img.at<cv::Vec3b>(y, 0), o.background_color);
      ink_on_border += !Near(img.at<cv::Vec3b>(y, img.cols - 1),
                             o.background_color);
    }
    ASSERT_EQ(ink_on_border, 0) << "frame " << f;
  }
}

TEST(SkeletonRenderer, UsesBackgroundColorAndScaledBackdrop) {
  SkeletonRenderOptions o;
  o.width = 200;
  o.height = 200;
  o.background_color = cv::Scalar(10, 200, 30);
  // A 2:1 red backdrop fits as 200x100, centred: rows 50..149.
  o.background = cv::Mat(50, 100, CV_8UC3, cv::Scalar(0, 0, 255));
  auto r = SkeletonRenderer::Create(StickFigure(), o);
  ASSERT_TRUE(r.ok());
  const cv::Mat img = r->RenderFrame(0);
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(5, 3), o.background_color));
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(194, 3), o.background_color));
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(100, 3), cv::Scalar(0, 0, 255)));

  // Fully transparent BGRA backdrop: only background_color shows.
  o.background = cv::Mat(50, 100, CV_8UC4, cv::Scalar(0, 0, 255, 0));
  auto rt = SkeletonRenderer::Create(StickFigure(), o);
  ASSERT_TRUE(rt.ok());
  EXPECT_TRUE(Near(rt->RenderFrame(0).at<cv::Vec3b>(100, 3),
                   o.background_color));
}

TEST(SkeletonRenderer, SkipsMissingPointsAndTheirBones) {
  SkeletonSequence s = StickFigure(3);
  auto full = SkeletonRenderer::Create(s, {});
  ASSERT_TRUE(full.ok());
  const Eigen::Vector2d forearm =
      Mid(*full, 0, Joint::kRElbow, Joint::kRWrist);
  ASSERT_TRUE(Near(PixelAt(full->RenderFrame(0), forearm),
                   SkeletonRenderOptions().right_color));

  s.set(0, Index(Joint::kRWrist), {kNaN, kNaN});
  s.set(1, Index(Joint::kRElbow), {kNaN, kNaN});
  s.set(2, Index(Joint::kHead), {kNaN, kNaN});
  auto r = SkeletonRenderer::Create(s, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(std::isnan(r->PixelAt(0, Index(Joint::kRWrist)).x()));
  // The bounds changed a little; take the midpoint from this renderer.
  const Eigen::Vector2d mid = 0.5 * (r->PixelAt(0, Index(Joint::kRElbow)) +
                                     r->PixelAt(1, Index(Joint::kRWrist)));
  EXPECT_TRUE(Near(PixelAt(r->RenderFrame(0), mid),
                   SkeletonRenderOptions().background_color));
  for (int f = 0; f < 3; ++f) EXPECT_FALSE(r->RenderFrame(f).empty());
}

TEST(SkeletonRenderer, OutOfRangeFrameGivesBackgroundOnly) {
  auto r = SkeletonRenderer::Create(StickFigure(), {});
  ASSERT_TRUE(r.ok());
  for (int f : {-1, 1, 1000}) {
    const cv::Mat img = r->RenderFrame(f);
    ASSERT_EQ(img.size(), cv::Size(640, 640));
    EXPECT_EQ(cv::countNonZero(img.reshape(1) != 255), 0) << "frame " << f;
  }
}

TEST(SkeletonRenderer, TrailMarksWhereThePelvisWas) {
  SkeletonSequence s = StickFigure(20);  // moves 5 cm right per frame
  SkeletonRenderOptions o;
  o.draw_trail = true;
  o.label = "stick / test";
  auto with = SkeletonRenderer::Create(s, o);
  o.draw_trail = false;
  auto without = SkeletonRenderer::Create(s, o);
  ASSERT_TRUE(with.ok() && without.ok());
  const Eigen::Vector2d start = with->PixelAt(0, Index(Joint::kPelvis));
  EXPECT_FALSE(Near(PixelAt(with->RenderFrame(19), start), o.background_color));
  EXPECT_TRUE(Near(PixelAt(without->RenderFrame(19), start), o.background_color));
}

TEST(SkeletonRenderer, RejectsBadSequencesWithMessages) {
  SkeletonSequence empty;
  empty.points.resize(0, kFeatureDim);
  EXPECT_THAT(SkeletonRenderer::Create(empty, {}).status().message(),
              HasSubstr("no frames"));

  SkeletonSequence narrow = StickFigure();
  narrow.points.conservativeResize(1, 33);
  auto st = SkeletonRenderer::Create(narrow, {}).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("34"));

  SkeletonSequence bad_conf = StickFigure(2);
  bad_conf.confidence = Eigen::MatrixXd::Ones(1, kNumJoints);
  EXPECT_THAT(SkeletonRenderer::Create(bad_conf, {}).status().message(),
              HasSubstr("confidence"));

  SkeletonSequence missing = StickFigure(2);
  missing.points.setConstant(kNaN);
  EXPECT_THAT(SkeletonRenderer::Create(missing, {}).status().message(),
              HasSubstr("missing"));

  SkeletonSequence inf = StickFigure(3);
  inf.set(2, Index(Joint::kRKnee),
          {std::numeric_limits<double>::infinity(), 1.0});
  st = SkeletonRenderer::Create(inf, {}).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("frame 2"));
  EXPECT_THAT(st.message(), HasSubstr("r_knee"));

  SkeletonSequence half = StickFigure();
  half.set(0, Index(Joint::kLWrist), {kNaN, 3.0});
  EXPECT_THAT(SkeletonRenderer::Create(half, {}).status().message(),
              HasSubstr("l_wrist"));
}

TEST(SkeletonRenderOptions, RejectsBadFieldsWithMessages) {
  std::string error;
  EXPECT_TRUE(SkeletonRenderOptions().IsValid(&error)) << error;
  auto message = [](const SkeletonRenderOptions& o) {
    std::string e;
    EXPECT_FALSE(o.IsValid(&e));
    return e;
  };
  SkeletonRenderOptions o;
  o.width = 8;
  EXPECT_THAT(message(o), HasSubstr("width"));
  o = {};
  o.height = 5000;
  EXPECT_THAT(message(o), HasSubstr("height"));
  o = {};
  o.margin = 0.6;
  EXPECT_THAT(message(o), HasSubstr("margin"));
  o = {};
  o.stroke_width = -1;
  EXPECT_THAT(message(o), HasSubstr("stroke_width"));
  o = {};
  o.joint_radius = std::nan("");
  EXPECT_THAT(message(o), HasSubstr("joint_radius"));
  o = {};
  o.for_video = true;
  o.width = 641;
  EXPECT_THAT(message(o), HasSubstr("even"));
  o = {};
  o.background = cv::Mat(4, 4, CV_32FC3);
  EXPECT_THAT(message(o), HasSubstr("background"));
  o.width = 8;
  EXPECT_THAT(SkeletonRenderer::Create(StickFigure(), o).status().message(),
              HasSubstr("render options"));
}

}  // namespace
}  // namespace toonstyle::raster
