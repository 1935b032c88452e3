// Side-by-side panels (core/raster/panels.h): skeleton panels, holding,
// one shared scale, titles, errors; character panels on the procedural
// drawn character.
#include "core/raster/panels.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/figures.h"

#include "core/sample/drawn_character.h"
#include "core/sample/motion_generator.h"

namespace toonstyle::raster {
namespace {

using ::testing::HasSubstr;

SkeletonSequence Figure(int frames, double step) { return testing::SlidingFigure(frames, step); }

SkeletonRenderOptions SmallOptions() {
  SkeletonRenderOptions o;
  o.width = 64;
  o.height = 48;
  return o;
}

TEST(PanelComposer, HeldFrameClampsToLastFrame) {
  EXPECT_EQ(HeldFrame(0, 5), 0);
  EXPECT_EQ(HeldFrame(4, 5), 4);
  EXPECT_EQ(HeldFrame(9, 5), 4);
}

TEST(PanelComposer, PanelsSideBySideShorterOneHolds) {
  auto composer = PanelComposer::Skeletons({Figure(3, 10), Figure(8, 10)},
                                        SmallOptions(), {}, {});
  ASSERT_TRUE(composer.ok()) << composer.status();
  EXPECT_EQ(composer->num_frames(), 8);
  EXPECT_EQ(composer->num_panels(), 2);
  const cv::Mat f2 = *composer->ComposeFrame(2);
  const cv::Mat f7 = *composer->ComposeFrame(7);
  ASSERT_EQ(f7.cols, 128);
  ASSERT_EQ(f7.rows, 48);
  const cv::Rect left(0, 0, 64, 48), right(64, 0, 64, 48);
  // The 3-frame panel shows its last frame from frame 2 on ...
  EXPECT_EQ(cv::norm(f2(left), f7(left), cv::NORM_L1), 0.0);
  // ... while the 8-frame panel keeps moving.
  EXPECT_GT(cv::norm(f2(right), f7(right), cv::NORM_L1), 0.0);
}

// Rows of a panel that hold anything but the background.
int InkRows(const cv::Mat& panel) {
  int rows = 0;
  for (int r = 0; r < panel.rows; ++r) {
    for (int c = 0; c < panel.cols; ++c) {
      const cv::Vec3b px = panel.at<cv::Vec3b>(r, c);
      if (px[0] < 200 || px[1] < 200 || px[2] < 200) {
        ++rows;
        break;
      }
    }
  }
  return rows;
}

TEST(PanelComposer, PanelsShareOneScaleSoSizesCompare) {
  // The same standing figure, the second twice as tall: alone each fills its
  // frame; side by side the second must be drawn about twice as tall.
  SkeletonSequence small = Figure(1, 0), big = Figure(1, 0);
  big.points *= 2.0;
  SkeletonRenderOptions o;
  o.width = 160;
  o.height = 160;
  auto alone = PanelComposer::Skeletons({small}, o, {}, {});
  ASSERT_TRUE(alone.ok()) << alone.status();
  auto both = PanelComposer::Skeletons({small, big}, o, {}, {});
  ASSERT_TRUE(both.ok()) << both.status();
  const cv::Mat f = *both->ComposeFrame(0);
  const int h_small = InkRows(f(cv::Rect(0, 0, 160, 160)));
  const int h_big = InkRows(f(cv::Rect(160, 0, 160, 160)));
  EXPECT_NEAR(static_cast<double>(h_big) / h_small, 2.0, 0.25)
      << h_small << " vs " << h_big;
  EXPECT_GT(InkRows(*alone->ComposeFrame(0)), h_small + 20);
}

TEST(PanelComposer, TitleIsDrawnInTheTopBand) {
  auto plain = PanelComposer::Skeletons({Figure(2, 1)}, SmallOptions(), {}, {});
  auto titled =
      PanelComposer::Skeletons({Figure(2, 1)}, SmallOptions(), {"source"}, {});
  ASSERT_TRUE(plain.ok() && titled.ok());
  const cv::Mat a = *plain->ComposeFrame(0), b = *titled->ComposeFrame(0);
  const cv::Rect top(0, 0, 64, 10), bottom(0, 38, 64, 10);
  EXPECT_GT(cv::norm(a(top), b(top), cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a(bottom), b(bottom), cv::NORM_L1), 0.0);
}

TEST(PanelComposer, ErrorsNameThePanel) {
  auto empty = PanelComposer::Skeletons({Figure(2, 1), Figure(0, 1)},
                                     SmallOptions(), {}, {});
  EXPECT_THAT(std::string(empty.status().message()), HasSubstr("panels[0]"));
  EXPECT_FALSE(PanelComposer::Skeletons({}, SmallOptions(), {}, {}).ok());
}

TEST(PanelComposer, CharacterPanelsDrawTheCharacterDoingEachMotion) {
  const sample::DrawnCharacter drawn = sample::DrawCharacter(sample::SampleCharacter(1, 7), 1);
  deform::Character c;
  c.name = "sample";
  c.texture = drawn.texture;
  c.mask = drawn.mask;
  c.rest = drawn.rest;
  absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(c);
  ASSERT_TRUE(d.ok()) << d.status();
  auto deformer = std::make_shared<const deform::CharacterDeformer>(*std::move(d));
  sample::SampleOptions so;
  so.frames_per_clip = 20;
  absl::StatusOr<SkeletonSequence> walk = sample::GenerateClip(sample::SampleCharacter(0, 7), "walk", 0, so);
  absl::StatusOr<SkeletonSequence> wave = sample::GenerateClip(sample::SampleCharacter(2, 7), "wave", 0, so);
  ASSERT_TRUE(walk.ok() && wave.ok());
  CharacterRenderOptions o;
  o.width = 160;
  o.height = 200;
  auto composer = PanelComposer::Characters(deformer, {*walk, *wave}, o, {"walk", "wave"});
  ASSERT_TRUE(composer.ok()) << composer.status();
  EXPECT_EQ(composer->num_frames(), 20);
  absl::StatusOr<cv::Mat> f0 = composer->ComposeFrame(0), f9 = composer->ComposeFrame(9);
  ASSERT_TRUE(f0.ok() && f9.ok());
  ASSERT_EQ(f0->cols, 320);
  ASSERT_EQ(f0->rows, 200);
  // The drawing is there (ink below the title band) and it moves.
  EXPECT_GT(InkRows((*f0)(cv::Rect(0, 40, 160, 160))), 40);
  EXPECT_GT(cv::norm((*f0)(cv::Rect(0, 40, 160, 160)), (*f9)(cv::Rect(0, 40, 160, 160)), cv::NORM_L1), 0.0);
  EXPECT_FALSE(PanelComposer::Characters(nullptr, {*walk}, o, {}).ok());
}

}  // namespace
}  // namespace toonstyle::raster
