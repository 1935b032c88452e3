// services/renderer: GIF output, RGBA PNG frames and the drawn character's
// depth order (source depth, user ranges), on a real character from
// ../shared (read in place).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/sample/motion_generator.h"
#include "core/skeleton/joints.h"
#include "services/common/convert.h"
#include "services/renderer/render_job.h"
#include "tests/support/shared_data.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// The character in `dir` (char2) walking, `frames` frames at 160 x 200.
v1::RenderRequest CharacterRequest(const std::string& dir, int frames, v1::OutputFormat format) {
  v1::RenderRequest r;
  sample::SampleOptions so;
  so.frames_per_clip = frames;
  absl::StatusOr<SkeletonSequence> walk = sample::GenerateClip(sample::SampleCharacter(0, 7), "walk", 0, so);
  EXPECT_TRUE(walk.ok());
  *r.mutable_sequence() = ToProto(*walk);
  r.mutable_style()->set_width(160);
  r.mutable_style()->set_height(200);
  r.set_format(format);
  v1::Character* c = r.mutable_character();
  c->set_name("char2");
  c->set_texture_png(ReadAll(dir + "/texture.png"));
  c->set_mask_png(ReadAll(dir + "/mask.png"));
  c->set_char_cfg_yaml(ReadAll(dir + "/char_cfg.yaml"));
  return r;
}

// PNG frames by index, decoded unchanged (BGR or BGRA).
absl::StatusOr<std::map<int, cv::Mat>> RenderPngs(const v1::RenderRequest& r) {
  std::map<int, cv::Mat> frames;
  absl::Status st = RunRender(r, RenderLimits{}, [&](const v1::RenderChunk& c) {
    if (c.data().empty()) return true;
    std::vector<uchar> buf(c.data().begin(), c.data().end());
    frames[c.frame_index()] = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    return true;
  }, nullptr);
  if (!st.ok()) return st;
  return frames;
}

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(RenderFormats, AGifOfTheDrawnCharacterHasEveryFrame) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  v1::RenderRequest r = CharacterRequest(dir, 12, v1::OUTPUT_FORMAT_GIF);
  r.mutable_style()->set_width(161);  // GIF takes odd sizes
  std::string bytes, mime;
  int progress = 0;
  auto st = RunRender(r, RenderLimits{}, [&](const v1::RenderChunk& c) {
    bytes += c.data();
    if (c.data().empty()) ++progress;
    mime = c.mime_type();
    return true;
  }, nullptr);
  ASSERT_TRUE(st.ok()) << st;
  EXPECT_EQ(mime, "image/gif");
  EXPECT_EQ(progress, 12);
  ASSERT_GE(bytes.size(), 6u);
  EXPECT_EQ(bytes.substr(0, 6), "GIF89a");
  const std::string path = ::testing::TempDir() + "/render_formats.gif";
  std::ofstream(path, std::ios::binary) << bytes;
  cv::VideoCapture gif(path, cv::CAP_FFMPEG);
  ASSERT_TRUE(gif.isOpened());
  int frames = 0;
  cv::Mat img;
  while (gif.read(img)) {
    EXPECT_EQ(img.cols, 161);
    EXPECT_EQ(img.rows, 200);
    ++frames;
  }
  EXPECT_EQ(frames, 12);
}

TEST(RenderFormats, TransparentPngFramesCarryTheSilhouetteInAlpha) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  v1::RenderRequest r = CharacterRequest(dir, 3, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  r.mutable_style()->set_transparent(true);
  auto frames = RenderPngs(r);
  ASSERT_TRUE(frames.ok()) << frames.status();
  ASSERT_EQ(frames->size(), 3u);
  for (const auto& [f, img] : *frames) {
    ASSERT_EQ(img.channels(), 4) << "frame " << f;
    std::vector<cv::Mat> ch;
    cv::split(img, ch);
    EXPECT_EQ(ch[3].at<uchar>(0, 0), 0) << "corner is background";
    const int opaque = cv::countNonZero(ch[3] == 255);
    EXPECT_GT(opaque, 1000) << "the drawing is opaque";
    EXPECT_LT(opaque, img.total() / 2) << "the background is not";
  }
}

// A fixed scale draws the character at that size whatever the clip: twice
// the scale, about four times the opaque pixels.
TEST(RenderFormats, AFixedScaleSetsTheDrawingsSize) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  auto opaque = [&](double scale) {
    v1::RenderRequest r = CharacterRequest(dir, 2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
    r.mutable_style()->set_width(400);
    r.mutable_style()->set_height(400);
    r.mutable_style()->set_transparent(true);
    r.mutable_style()->set_scale(scale);
    auto frames = RenderPngs(r);
    EXPECT_TRUE(frames.ok()) << frames.status();
    if (!frames.ok() || frames->empty()) return 0;
    std::vector<cv::Mat> ch;
    cv::split(frames->begin()->second, ch);
    return cv::countNonZero(ch[3] > 127);
  };
  const int small = opaque(0.25), large = opaque(0.5);
  ASSERT_GT(small, 100);
  EXPECT_NEAR(static_cast<double>(large) / small, 4.0, 0.4);
  auto sink = [](const v1::RenderChunk&) { return true; };
  v1::RenderRequest bad = CharacterRequest(dir, 2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  bad.mutable_style()->set_scale(-1);
  EXPECT_THAT(std::string(RunRender(bad, {}, sink, nullptr).message()), HasSubstr("style.scale"));
}

TEST(RenderFormats, TransparencyOnlyWhereItCanExist) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  auto sink = [](const v1::RenderChunk&) { return true; };
  v1::RenderRequest mp4 = CharacterRequest(dir, 2, v1::OUTPUT_FORMAT_MP4);
  mp4.mutable_style()->set_transparent(true);
  EXPECT_THAT(std::string(RunRender(mp4, {}, sink, nullptr).message()), HasSubstr("style.transparent"));
  v1::RenderRequest skeleton = CharacterRequest(dir, 2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  skeleton.clear_character();
  skeleton.mutable_style()->set_transparent(true);
  EXPECT_THAT(std::string(RunRender(skeleton, {}, sink, nullptr).message()), HasSubstr("needs a drawn character"));
}

// The arms behind everything: with a user range on frames 2..3 only those
// frames change; with the source's depth putting the arms far behind, every
// frame draws as that range does.
TEST(RenderFormats, DepthOrderRangesAndSourceDepthReorderTheParts) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  const int n = 6;
  v1::RenderRequest plain = CharacterRequest(dir, n, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  auto base = RenderPngs(plain);
  ASSERT_TRUE(base.ok()) << base.status();

  v1::RenderRequest ranged = plain;
  v1::DepthOrderRange* range = ranged.add_depth_order();
  range->set_first_frame(2);
  range->set_last_frame(3);
  for (const char* p : {"l_forearm", "l_upper_arm", "r_forearm", "r_upper_arm", "l_shin", "l_thigh", "r_shin",
                        "r_thigh", "torso", "head"})
    range->add_back_to_front(p);
  auto with_range = RenderPngs(ranged);
  ASSERT_TRUE(with_range.ok()) << with_range.status();
  int changed = 0;
  for (int f = 0; f < n; ++f) {
    const bool same = Same(base->at(f), with_range->at(f));
    if (f < 2 || f > 3) {
      EXPECT_TRUE(same) << "frame " << f << " is outside the range";
    } else if (!same) {
      ++changed;
    }
  }
  EXPECT_GE(changed, 1) << "the arms behind the body must show somewhere";

  // Source depth: the arms 1000 units behind the body on every frame.
  v1::RenderRequest deep = plain;
  for (int f = 0; f < n; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      const bool arm = j == Index(Joint::kLElbow) || j == Index(Joint::kLWrist) || j == Index(Joint::kRElbow) ||
                       j == Index(Joint::kRWrist);
      deep.mutable_sequence()->add_depth(arm ? -1000.0 : 0.0);
    }
  auto with_depth = RenderPngs(deep);
  ASSERT_TRUE(with_depth.ok()) << with_depth.status();
  int differs = 0;
  for (int f = 0; f < n; ++f) differs += Same(base->at(f), with_depth->at(f)) ? 0 : 1;
  EXPECT_GE(differs, 1);
}

// One bend key on the right forearm holds over the whole clip, so every
// frame changes; bad keys are named.
TEST(RenderFormats, LimbBendKeysBendTheDrawnLimb) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  v1::RenderRequest plain = CharacterRequest(dir, 4, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  auto base = RenderPngs(plain);
  ASSERT_TRUE(base.ok()) << base.status();
  v1::RenderRequest bent = plain;
  v1::LimbBendKey* k = bent.add_limb_bends();
  k->set_frame(0);
  k->set_limb("r_forearm");
  k->set_w1(0.5);
  k->set_w2(0.35);
  auto with_bend = RenderPngs(bent);
  ASSERT_TRUE(with_bend.ok()) << with_bend.status();
  for (int f = 0; f < 4; ++f) EXPECT_FALSE(Same(base->at(f), with_bend->at(f))) << "frame " << f;

  auto sink = [](const v1::RenderChunk&) { return true; };
  v1::RenderRequest bad = plain;
  bad.add_limb_bends()->set_limb("tail");
  EXPECT_THAT(std::string(RunRender(bad, {}, sink, nullptr).message()), HasSubstr("limb_bends[0].limb: 'tail'"));
  v1::RenderRequest twice = bent;
  *twice.add_limb_bends() = *k;
  EXPECT_THAT(std::string(RunRender(twice, {}, sink, nullptr).message()), HasSubstr("two keys at frame 0"));
  v1::RenderRequest nan = bent;
  nan.mutable_limb_bends(0)->set_w2(NAN);
  EXPECT_THAT(std::string(RunRender(nan, {}, sink, nullptr).message()), HasSubstr("finite"));
}

TEST(RenderFormats, BadDepthInputIsNamed) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  auto sink = [](const v1::RenderChunk&) { return true; };
  auto msg = [&](const v1::RenderRequest& r) { return std::string(RunRender(r, {}, sink, nullptr).message()); };
  v1::RenderRequest r = CharacterRequest(dir, 4, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  v1::RenderRequest unknown = r;
  auto* range = unknown.add_depth_order();
  range->add_back_to_front("torso");
  range->add_back_to_front("tail");
  EXPECT_THAT(msg(unknown), HasSubstr("depth_order[0]: unknown body part 'tail'"));
  v1::RenderRequest outside = r;
  range = outside.add_depth_order();
  range->set_first_frame(9);
  range->add_back_to_front("torso");
  range->add_back_to_front("head");
  EXPECT_THAT(msg(outside), HasSubstr("first_frame 9"));
  v1::RenderRequest short_depth = r;
  short_depth.mutable_sequence()->add_depth(1.0);
  EXPECT_THAT(msg(short_depth), HasSubstr("sequence.depth: expected 68 values"));
  v1::RenderRequest skeleton = unknown;
  skeleton.clear_character();
  EXPECT_THAT(msg(skeleton), HasSubstr("depth_order"));
}

}  // namespace
}  // namespace toonstyle::service
