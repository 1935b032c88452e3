// Renders real data (the spineboy walk clip's rig bones mapped to the 17 key
// points, image space) and a generated sample clip. Set
// TOONSTYLE_PREVIEW_DIR to also write the frames as PNGs for a human look.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>


#include "core/raster/skeleton_renderer.h"
#include "core/raster/video.h"
#include "core/sample/motion_generator.h"
#include "core/io/rig_clip.h"
#include "tests/support/shared_data.h"

namespace toonstyle::raster {
namespace {

constexpr int kColorTolerance = 3;

// shared/data/clips/spineboy_walk as a kImage sequence (core/io/rig_clip.h).
SkeletonSequence LoadSpineboy(const std::string& clips_dir) {
  auto s = io::ReadRigClip(std::filesystem::path(clips_dir) / "spineboy_walk",
                           std::filesystem::path(clips_dir) / "keypoints17_map.json");
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : SkeletonSequence();
}

void MaybeWritePreview(const cv::Mat& img, const std::string& name) {
  const char* dir = std::getenv("TOONSTYLE_PREVIEW_DIR");
  if (dir == nullptr || *dir == '\0') return;
  std::filesystem::create_directories(dir);
  auto png = EncodePng(img);
  ASSERT_TRUE(png.ok()) << png.status();
  std::ofstream(std::filesystem::path(dir) / name, std::ios::binary)
      .write(png->data(), static_cast<std::streamsize>(png->size()));
}

bool IsBackground(const cv::Vec3b& px, const cv::Scalar& bg) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(px[k] - static_cast<int>(bg[k])) > kColorTolerance) return false;
  }
  return true;
}

TEST(SpineboyRender, MappedRigFrameDrawsAnUprightFigure) {
  const std::string clips = TOONSTYLE_SHARED_FILE("data/clips");
  const SkeletonSequence s = LoadSpineboy(clips);
  ASSERT_GT(s.num_frames(), 0);
  SkeletonRenderOptions o;
  o.label = "spineboy_walk frame 0";
  auto r = SkeletonRenderer::Create(s, o);
  ASSERT_TRUE(r.ok()) << r.status();
  const cv::Mat img = r->RenderFrame(0);
  MaybeWritePreview(img, "spineboy_walk_frame0.png");

  // Image space is y down already: the head stays above the pelvis, the
  // feet below it.
  const auto at = [&](Joint j) { return r->PixelAt(0, Index(j)); };
  EXPECT_LT(at(Joint::kHead).y(), at(Joint::kPelvis).y());
  EXPECT_GT(at(Joint::kRAnkle).y(), at(Joint::kPelvis).y());
  // Every bone with both ends present is inked at its midpoint.
  int inked = 0, bones_present = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    const Eigen::Vector2d a = r->PixelAt(0, j);
    const Eigen::Vector2d b = r->PixelAt(0, kJointParents[j]);
    if (!std::isfinite(a.x()) || !std::isfinite(b.x())) continue;
    ++bones_present;
    const Eigen::Vector2d m = 0.5 * (a + b);
    inked += !IsBackground(img.at<cv::Vec3b>(static_cast<int>(m.y()),
                                             static_cast<int>(m.x())),
                           o.background_color);
  }
  EXPECT_GE(bones_present, 14);
  EXPECT_EQ(inked, bones_present);
}

TEST(SpineboyRender, KeepImageCoordinatesLinesUpWithTheSourceFrame) {
  const std::string clips = TOONSTYLE_SHARED_FILE("data/clips");
  const SkeletonSequence s = LoadSpineboy(clips);
  SkeletonRenderOptions o;
  o.width = o.height = 320;  // half the source size
  o.keep_image_coordinates = true;
  auto r = SkeletonRenderer::Create(s, o);
  ASSERT_TRUE(r.ok()) << r.status();
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector2d src = s.at(5, j);
    if (!std::isfinite(src.x())) continue;
    EXPECT_NEAR((r->PixelAt(5, j) - 0.5 * src).norm(), 0.0, 1e-9)
        << kJointNames[j];
  }
  SkeletonSequence world = s;
  world.space = CoordinateSpace::kWorld;
  EXPECT_THAT(std::string(SkeletonRenderer::Create(world, o).status().message()),
              ::testing::HasSubstr("keep_image_coordinates"));
}

TEST(SpineboyRender, SampleClipRendersWithHeadAboveFeet) {
  sample::SampleOptions so;
  so.num_characters = 3;
  so.motion_classes = {"walk", "jump", "wave"};
  so.clips_per_pair = 1;
  auto lib = sample::GenerateSampleLibrary(so);
  ASSERT_TRUE(lib.ok()) << lib.status();
  for (const SkeletonSequence& s : *lib) {
    SkeletonRenderOptions o;
    o.label = s.character + " / " + s.motion_class;
    o.draw_trail = true;
    auto r = SkeletonRenderer::Create(s, o);
    ASSERT_TRUE(r.ok()) << r.status();
    const int f = s.num_frames() / 2;
    MaybeWritePreview(r->RenderFrame(f),
                      "sample_" + s.character + "_" + s.motion_class + ".png");
    EXPECT_LT(r->PixelAt(f, Index(Joint::kHead)).y(),
              r->PixelAt(f, Index(Joint::kLAnkle)).y());
  }
}

}  // namespace
}  // namespace toonstyle::raster
