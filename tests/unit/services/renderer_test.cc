// services/renderer: panel composition and the Render request pipeline.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "services/common/convert.h"
#include "services/renderer/panel_composer.h"
#include "services/renderer/render_job.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

// A standing figure that slides right by `step` per frame.
SkeletonSequence Figure(int frames, double step) {
  SkeletonSequence s;
  s.space = CoordinateSpace::kWorld;
  s.points.resize(frames, kFeatureDim);
  s.confidence = Eigen::MatrixXd::Ones(frames, kNumJoints);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      s.points(f, 2 * j) = f * step + (j % 3) * 5.0;
      s.points(f, 2 * j + 1) = j * 6.0;
    }
  }
  return s;
}

raster::SkeletonRenderOptions SmallOptions() {
  raster::SkeletonRenderOptions o;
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
  auto composer = PanelComposer::Create({Figure(3, 10), Figure(8, 10)},
                                        SmallOptions(), {}, {});
  ASSERT_TRUE(composer.ok()) << composer.status();
  EXPECT_EQ(composer->num_frames(), 8);
  EXPECT_EQ(composer->num_panels(), 2);
  const cv::Mat f2 = composer->ComposeFrame(2);
  const cv::Mat f7 = composer->ComposeFrame(7);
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
  raster::SkeletonRenderOptions o;
  o.width = 160;
  o.height = 160;
  auto alone = PanelComposer::Create({small}, o, {}, {});
  ASSERT_TRUE(alone.ok()) << alone.status();
  auto both = PanelComposer::Create({small, big}, o, {}, {});
  ASSERT_TRUE(both.ok()) << both.status();
  const cv::Mat f = both->ComposeFrame(0);
  const int h_small = InkRows(f(cv::Rect(0, 0, 160, 160)));
  const int h_big = InkRows(f(cv::Rect(160, 0, 160, 160)));
  EXPECT_NEAR(static_cast<double>(h_big) / h_small, 2.0, 0.25)
      << h_small << " vs " << h_big;
  EXPECT_GT(InkRows(alone->ComposeFrame(0)), h_small + 20);
}

TEST(PanelComposer, TitleIsDrawnInTheTopBand) {
  auto plain = PanelComposer::Create({Figure(2, 1)}, SmallOptions(), {}, {});
  auto titled =
      PanelComposer::Create({Figure(2, 1)}, SmallOptions(), {"source"}, {});
  ASSERT_TRUE(plain.ok() && titled.ok());
  const cv::Mat a = plain->ComposeFrame(0), b = titled->ComposeFrame(0);
  const cv::Rect top(0, 0, 64, 10), bottom(0, 38, 64, 10);
  EXPECT_GT(cv::norm(a(top), b(top), cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a(bottom), b(bottom), cv::NORM_L1), 0.0);
}

TEST(PanelComposer, ErrorsNameThePanel) {
  auto empty = PanelComposer::Create({Figure(2, 1), Figure(0, 1)},
                                     SmallOptions(), {}, {});
  EXPECT_THAT(std::string(empty.status().message()), HasSubstr("panels[0]"));
  EXPECT_FALSE(PanelComposer::Create({}, SmallOptions(), {}, {}).ok());
}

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
