// services/common/limits.h and the limits of each service's request classes
// (RenderLimits, ImportLimits): the code says which kind of "too much" it is
// and the message names the field and the flag.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "services/common/convert.h"
#include "services/common/limits.h"
#include "services/extractor/motion_import.h"
#include "services/renderer/render_job.h"
#include "tests/support/figures.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

void ExpectStatus(const absl::Status& st, absl::StatusCode code, const std::string& part) {
  EXPECT_EQ(st.code(), code) << st;
  EXPECT_THAT(std::string(st.message()), HasSubstr(part));
}

TEST(Limits, CheckNameRefusesWhatCouldLeaveTheDataDirectory) {
  EXPECT_TRUE(CheckName("name", "dataset name", "walk-2_v1.0").ok());
  for (const std::string& bad : {std::string(".."), std::string("../x"), std::string("/abs"),
                                std::string("a\0b", 3), std::string(101, 'a'), std::string()}) {
    ExpectStatus(CheckName("name", "dataset name", bad), absl::StatusCode::kInvalidArgument,
                 "name: dataset name");
  }
}

TEST(Limits, CheckLimitIsResourceExhaustedNamingFieldAndFlag) {
  EXPECT_TRUE(CheckLimit("options.rank", 256, 256, "max_rank").ok());
  ExpectStatus(CheckLimit("options.rank", 257, 256, "max_rank"),
               absl::StatusCode::kResourceExhausted,
               "options.rank: 257 is over this server's limit of 256 (--max_rank)");
  ExpectStatus(CheckLimit("sequences", 9, 8, "max_sequences", "sequences"),
               absl::StatusCode::kResourceExhausted, "sequences: 9 sequences is over");
}

TEST(Limits, LimitFlagsAreTakenOutAndRangeChecked) {
  std::vector<std::string> args = {"--max_rank=12", "--port_file", "p", "--max_iter", "50"};
  int rank = 256, iters = 20'000, untouched = 7;
  ASSERT_TRUE(TakeLimitFlag(args, "max_rank", 1, 1000, &rank).ok());
  ASSERT_TRUE(TakeLimitFlag(args, "max_iter", 1, 1000, &iters).ok());
  ASSERT_TRUE(TakeLimitFlag(args, "max_frames", 1, 1000, &untouched).ok());
  EXPECT_EQ(rank, 12);
  EXPECT_EQ(iters, 50);
  EXPECT_EQ(untouched, 7);
  EXPECT_EQ(args, (std::vector<std::string>{"--port_file", "p"}));
  for (const char* bad : {"--max_rank=0", "--max_rank=1001", "--max_rank=x", "--max_rank="}) {
    std::vector<std::string> a = {bad};
    ExpectStatus(TakeLimitFlag(a, "max_rank", 1, 1000, &rank), absl::StatusCode::kInvalidArgument,
                 "flag --max_rank");
  }
}

TEST(Limits, ConcurrencySlotsAreBoundedAndGivenBack) {
  std::atomic<int> in_use{0};
  {
    const ConcurrencySlot a(&in_use, 2), b(&in_use, 2);
    EXPECT_TRUE(a.acquired() && b.acquired());
    const ConcurrencySlot c(&in_use, 2);
    EXPECT_FALSE(c.acquired());
    ExpectStatus(c.status("Render", "renders", "max_renders"),
                 absl::StatusCode::kResourceExhausted,
                 "Render: 2 renders already running, this server's limit (--max_renders)");
    EXPECT_EQ(in_use.load(), 2);
  }
  EXPECT_EQ(in_use.load(), 0);
  const ConcurrencySlot d(&in_use, 2);
  EXPECT_TRUE(d.acquired());
  EXPECT_TRUE(d.status("Render", "renders", "max_renders").ok());
}

// The first bytes of a PNG declaring w x h (no pixel data: never decoded).
std::string PngHeader(uint32_t w, uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (uint32_t v : {w, h}) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xFF));
  }
  return s + std::string("\x08\x06\0\0\0", 5);
}

TEST(Limits, EncodedImageSizeIsReadFromTheHeaderBeforeDecoding) {
  EXPECT_TRUE(CheckEncodedImageSize("frame 0", PngHeader(640, 480), 8192, "max_side").ok());
  ExpectStatus(CheckEncodedImageSize("frame 3", PngHeader(60000, 60000), 8192, "max_side"),
               absl::StatusCode::kResourceExhausted,
               "frame 3: a 60000 x 60000 image is over this server's limit of 8192 pixels a "
               "side (--max_side)");
  ExpectStatus(CheckEncodedImageSize("t", PngHeader(4294967295u, 1), 8192, ""),
               absl::StatusCode::kResourceExhausted, "4294967295 x 1 image is over the limit");
  ExpectStatus(CheckEncodedImageSize("t", PngHeader(1, 1).substr(0, 20), 8192, "x"),
               absl::StatusCode::kInvalidArgument, "t: truncated PNG header");
  // JPEG: an APP0 segment, then SOF0 declaring 9000 x 100 (height first).
  const std::string jpeg("\xFF\xD8\xFF\xE0\x00\x04" "ab\xFF\xC0\x00\x11\x08\x00\x64\x23\x28", 17);
  ExpectStatus(CheckEncodedImageSize("bg", jpeg, 8192, "max_image_side"),
               absl::StatusCode::kResourceExhausted, "a 9000 x 100 image");
  EXPECT_TRUE(CheckEncodedImageSize("bg", jpeg, 9000, "max_image_side").ok());
  ExpectStatus(CheckEncodedImageSize("bg", jpeg.substr(0, 8), 8192, "x"),
               absl::StatusCode::kInvalidArgument, "JPEG without a frame header");
  // Not PNG or JPEG: left to the decoder.
  EXPECT_TRUE(CheckEncodedImageSize("x", "GIF89a", 16, "x").ok());
}

// A render request claiming `frames` frames (no points: the budget is
// checked from the numbers before anything is converted).
v1::RenderRequest Claimed(int frames, int side, int panels) {
  v1::RenderRequest r;
  r.set_format(v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  r.mutable_sequence()->set_num_frames(frames);
  for (int i = 1; i < panels; ++i) r.add_panels()->set_num_frames(frames);
  r.mutable_style()->set_width(side);
  r.mutable_style()->set_height(side);
  return r;
}

absl::Status RenderWith(const v1::RenderRequest& r, const RenderLimits& limits = {}) {
  return RunRender(r, limits, [](const v1::RenderChunk&) { return true; }, nullptr);
}

TEST(RenderLimits, AbsurdRendersAreRefusedFromTheirNumbers) {
  const auto kExhausted = absl::StatusCode::kResourceExhausted;
  ExpectStatus(RenderWith(Claimed(100'000, 4096, 1)), kExhausted,
               "100000 frames of 4096 x 4096 pixels");
  ExpectStatus(RenderWith(Claimed(100'000, 4096, 1)), kExhausted, "(--max_gpixels)");
  ExpectStatus(RenderWith(Claimed(10, 4096, 8)), kExhausted, "(--max_frame_side)");
  ExpectStatus(RenderWith(Claimed(10, 4096, 2)), kExhausted, "(--max_frame_mpixels)");
  ExpectStatus(RenderWith(Claimed(10, 64, 9)), kExhausted, "(--max_panels)");
  ExpectStatus(RenderWith(Claimed(60'000, 64, 2)), kExhausted, "(--max_panel_frames)");
  ExpectStatus(RenderWith(Claimed(10, 5000, 1)), kExhausted, "(--max_side)");
  ExpectStatus(RenderWith(Claimed(10, 20'000, 1)), absl::StatusCode::kInvalidArgument,
               "style.width/height must be in [16, 16384]");
  RenderLimits tight;
  tight.max_pixels = 64 * 64 * 9;
  ExpectStatus(RenderWith(Claimed(10, 64, 1), tight), kExhausted, "(--max_gpixels)");
  // Within every limit the request goes on to its own checks (no points).
  ExpectStatus(RenderWith(Claimed(10, 64, 1)), absl::StatusCode::kInvalidArgument, "sequence.points");
}

TEST(RenderLimits, RequestFpsMustBeANumber) {
  v1::RenderRequest r;
  r.set_format(v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  *r.mutable_sequence() = ToProto(testing::SlidingFigure(3, 2));
  r.mutable_style()->set_width(64);
  r.mutable_style()->set_height(64);
  r.set_fps(std::nan(""));
  ExpectStatus(RenderWith(r), absl::StatusCode::kInvalidArgument, "fps: must be >= 0");
}

v1::ImportMotionRequest Bvh(int frames, int end_sites) {
  std::string text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n";
  for (int i = 0; i < end_sites; ++i) text += " End Site\n {\n  OFFSET 0 1 0\n }\n";
  text += "}\nMOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.1\n";
  text += std::string(static_cast<size_t>(frames) + 1, '\n');
  v1::ImportMotionRequest r;
  r.set_format(v1::MOTION_FORMAT_BVH);
  r.set_file_name("t.bvh");
  r.set_content(text);
  return r;
}

TEST(ImportLimits, FramesJointsAndBytesAreResourceExhausted) {
  ImportLimits limits;
  limits.max_frames = 50;
  limits.max_bvh_joints = 10;
  limits.max_bytes = 1000;
  const auto kExhausted = absl::StatusCode::kResourceExhausted;
  ExpectStatus(ImportMotion(Bvh(51, 1), limits).status(), kExhausted, "51 frames");
  ExpectStatus(ImportMotion(Bvh(51, 1), limits).status(), kExhausted, "(--max_frames)");
  ExpectStatus(ImportMotion(Bvh(5, 12), limits).status(), kExhausted, "(--max_bvh_joints)");
  ExpectStatus(ImportMotion(Bvh(990, 1), limits).status(), kExhausted, "(--max_import_mb)");
  ExpectStatus(ImportMotion(Bvh(0, 1), limits).status(), absl::StatusCode::kInvalidArgument,
               "Frames: 0");
}

TEST(ImportLimits, KeypointOptionsAreRangeChecked) {
  v1::ImportMotionRequest r;
  r.set_format(v1::MOTION_FORMAT_OPENPOSE);
  r.set_file_name("p.json");
  r.set_content(R"({"people": []})");
  r.set_min_confidence(std::nan(""));
  ExpectStatus(ImportMotion(r).status(), absl::StatusCode::kInvalidArgument, "min_confidence");
  r.set_min_confidence(0.2);
  r.set_fps(-1);
  ExpectStatus(ImportMotion(r).status(), absl::StatusCode::kInvalidArgument, "fps");
}

}  // namespace
}  // namespace toonstyle::service
