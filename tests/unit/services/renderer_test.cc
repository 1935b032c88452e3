// services/renderer: the Render request pipeline.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/figures.h"

#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/sample/motion_generator.h"
#include "tests/support/shared_data.h"

#include "services/common/convert.h"
#include "services/renderer/render_job.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

SkeletonSequence Figure(int frames, double step) { return testing::SlidingFigure(frames, step); }

v1::RenderRequest Request(int frames, v1::OutputFormat format) {
  v1::RenderRequest r;
  *r.mutable_sequence() = ToProto(Figure(frames, 2));
  r.mutable_style()->set_width(64);
  r.mutable_style()->set_height(48);
  r.set_format(format);
  r.set_fps(10);
  return r;
}

TEST(RunRender, PngSequenceSendsOneDecodablePngPerFrame) {
  v1::RenderRequest r = Request(4, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  *r.add_panels() = ToProto(Figure(2, 3));
  r.add_titles("a");
  std::vector<v1::RenderChunk> chunks;
  auto st = RunRender(r, RenderLimits{}, [&](const v1::RenderChunk& c) {
    chunks.push_back(c);
    return true;
  }, nullptr);
  ASSERT_TRUE(st.ok()) << st;
  ASSERT_EQ(chunks.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(chunks[i].frame_index(), i);
    EXPECT_EQ(chunks[i].frames_total(), 4);
    std::vector<uchar> buf(chunks[i].data().begin(), chunks[i].data().end());
    const cv::Mat img = cv::imdecode(buf, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, 128);  // two panels
    EXPECT_EQ(img.rows, 48);
  }
}

TEST(RunRender, Mp4StreamsProgressThenBoundedChunks) {
  RenderLimits limits;
  limits.chunk_bytes = 1000;
  std::vector<v1::RenderChunk> chunks;
  auto st = RunRender(Request(12, v1::OUTPUT_FORMAT_MP4), limits,
                      [&](const v1::RenderChunk& c) {
                        chunks.push_back(c);
                        return true;
                      }, nullptr);
  ASSERT_TRUE(st.ok()) << st;
  int progress = 0;
  std::string bytes;
  for (const auto& c : chunks) {
    EXPECT_LE(c.data().size(), 1000u);
    EXPECT_EQ(c.frames_total(), 12);
    if (c.data().empty()) ++progress;
    bytes += c.data();
  }
  EXPECT_EQ(progress, 12);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(4, 4), "ftyp");  // an MP4 file
}

TEST(RunRender, LimitsAndBadRequestsAreRejected) {
  auto sink = [](const v1::RenderChunk&) { return true; };
  RenderLimits tight;
  tight.max_panel_frames = 10;
  v1::RenderRequest many = Request(6, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  *many.add_panels() = ToProto(Figure(6, 1));
  EXPECT_EQ(RunRender(many, tight, sink, nullptr).code(),
            absl::StatusCode::kResourceExhausted);

  v1::RenderRequest odd = Request(2, v1::OUTPUT_FORMAT_MP4);
  odd.mutable_style()->set_width(63);
  EXPECT_THAT(std::string(RunRender(odd, {}, sink, nullptr).message()),
              HasSubstr("even"));
  v1::RenderRequest huge = Request(2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  huge.mutable_style()->set_width(100000);
  EXPECT_EQ(RunRender(huge, {}, sink, nullptr).code(),
            absl::StatusCode::kInvalidArgument);
  v1::RenderRequest bad_panel = Request(2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  bad_panel.add_panels()->set_num_frames(3);
  EXPECT_THAT(std::string(RunRender(bad_panel, {}, sink, nullptr).message()),
              HasSubstr("panels[0].points"));
  v1::RenderRequest color = Request(2, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  color.mutable_style()->set_background_color("blue");
  EXPECT_THAT(std::string(RunRender(color, {}, sink, nullptr).message()),
              HasSubstr("background_color"));
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// A real drawn character (../shared, read in place) doing a motion, to MP4:
// every frame is there at the requested size.
TEST(RunRender, ADrawnCharacterRendersToMp4WithEveryFrame) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char2");
  v1::RenderRequest r;
  sample::SampleOptions so;
  so.frames_per_clip = 24;
  absl::StatusOr<SkeletonSequence> walk = sample::GenerateClip(sample::SampleCharacter(0, 7), "walk", 0, so);
  ASSERT_TRUE(walk.ok());
  *r.mutable_sequence() = ToProto(*walk);
  r.mutable_style()->set_width(200);
  r.mutable_style()->set_height(240);
  r.set_format(v1::OUTPUT_FORMAT_MP4);
  v1::Character* c = r.mutable_character();
  c->set_name("char2");
  c->set_texture_png(ReadAll(dir + "/texture.png"));
  c->set_mask_png(ReadAll(dir + "/mask.png"));
  c->set_char_cfg_yaml(ReadAll(dir + "/char_cfg.yaml"));
  std::string bytes;
  auto st = RunRender(r, RenderLimits{}, [&](const v1::RenderChunk& chunk) {
    bytes += chunk.data();
    return true;
  }, nullptr);
  ASSERT_TRUE(st.ok()) << st;
  const std::string path = ::testing::TempDir() + "/character.mp4";
  {
    std::ofstream f(path, std::ios::binary);
    f << bytes;
  }
  cv::VideoCapture video(path);
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  cv::Mat img, first;
  while (video.read(img)) {
    EXPECT_EQ(img.cols, 200);
    EXPECT_EQ(img.rows, 240);
    if (frames == 0) first = img.clone();
    ++frames;
  }
  EXPECT_EQ(frames, 24);
  // Not a blank frame: the drawing's ink is there.
  cv::Mat grey;
  cv::cvtColor(first, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey < 150), 200);
}

TEST(RunRender, ABadCharacterIsAClearError) {
  auto sink = [](const v1::RenderChunk&) { return true; };
  v1::RenderRequest r = Request(3, v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  r.mutable_character()->set_texture_png("not an image");
  r.mutable_character()->set_mask_png("nor this");
  const absl::Status st = RunRender(r, {}, sink, nullptr);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(st.message()), HasSubstr("character"));
}

TEST(RunRender, CancellationStopsTheRender) {
  int sent = 0;
  auto st = RunRender(Request(20, v1::OUTPUT_FORMAT_PNG_SEQUENCE), {},
                      [&](const v1::RenderChunk&) { return ++sent < 3; },
                      nullptr);
  EXPECT_EQ(st.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(sent, 3);
  auto pre = RunRender(Request(20, v1::OUTPUT_FORMAT_MP4), {},
                       [](const v1::RenderChunk&) { return true; },
                       [] { return true; });
  EXPECT_EQ(pre.code(), absl::StatusCode::kCancelled);
}

TEST(ParseHexColor, ReadsRrggbbAsBgr) {
  auto c = ParseHexColor("#ff8000");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ((*c)[0], 0);
  EXPECT_EQ((*c)[1], 128);
  EXPECT_EQ((*c)[2], 255);
  EXPECT_FALSE(ParseHexColor("#ff80zz").ok());
}

}  // namespace
}  // namespace toonstyle::service
