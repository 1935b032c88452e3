// core/tracking/video_clip.h (decode round trip, corrupt and truncated
// input, limits, no temporary files left) and overlay.h.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/raster/video.h"
#include "core/tracking/overlay.h"
#include "core/tracking/video_clip.h"

namespace toonstyle::tracking {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Frame i: a white square at x = 10 + 4 i on grey, 96 x 64.
cv::Mat SquareFrame(int i) {
  cv::Mat m(64, 96, CV_8UC3, cv::Scalar(90, 90, 90));
  cv::rectangle(m, cv::Rect(10 + 4 * i, 20, 16, 16), cv::Scalar(255, 255, 255), cv::FILLED);
  return m;
}

std::string SquareMp4(int n) {
  auto mp4 = raster::EncodeMp4(n, SquareFrame, 25.0);
  EXPECT_TRUE(mp4.ok()) << mp4.status();
  return mp4.ok() ? *mp4 : std::string();
}

int LeftoverTempDirs() {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    n += e.path().filename().string().rfind("toonstyle-clip-", 0) == 0;
  }
  return n;
}

TEST(VideoClip, Mp4BytesDecodeToTheEncodedFrames) {
  const std::string mp4 = SquareMp4(12);
  int calls = 0;
  auto clip = DecodeVideoClip(mp4, {}, [&](int done, int total, std::string_view stage) {
    EXPECT_EQ(stage, "decoding");
    EXPECT_EQ(total, 12);
    EXPECT_EQ(done, ++calls);
    return true;
  });
  ASSERT_TRUE(clip.ok()) << clip.status();
  ASSERT_EQ(clip->frames.size(), 12u);
  EXPECT_NEAR(clip->fps, 25.0, 1e-6);
  EXPECT_TRUE(ValidateClip(*clip).ok());
  for (int i : {0, 5, 11}) {
    const cv::Mat& f = clip->frames[i];
    ASSERT_EQ(f.size(), cv::Size(96, 64));
    // Inside the square white, far from it grey (lossy codec: tolerances).
    EXPECT_GT(f.at<cv::Vec3b>(28, 18 + 4 * i)[1], 220) << i;
    EXPECT_NEAR(f.at<cv::Vec3b>(55, 90 - (i > 8 ? 80 : 0))[1], 90, 12) << i;
  }
  EXPECT_EQ(LeftoverTempDirs(), 0);
}

TEST(VideoClip, NotAVideoTruncatedAndEmptyAreInvalidArgument) {
  const int before = LeftoverTempDirs();
  auto garbage = DecodeVideoClip(std::string(4096, 'z'));
  EXPECT_EQ(garbage.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(garbage.status().message()), HasSubstr("not a video"));
  const std::string mp4 = SquareMp4(12);
  // Cut in the frame data, inside the index (moov, at the end), in the header.
  const size_t moov = mp4.find("moov");
  ASSERT_NE(moov, std::string::npos);
  for (size_t keep : {mp4.size() / 2, moov + 100, size_t{100}}) {
    auto cut = DecodeVideoClip(mp4.substr(0, keep));
    EXPECT_EQ(cut.status().code(), absl::StatusCode::kInvalidArgument) << keep;
    EXPECT_THAT(std::string(cut.status().message()), HasSubstr("video:")) << keep;
  }
  EXPECT_EQ(DecodeVideoClip("").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadVideoClip("/nonexistent/clip.mp4").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LeftoverTempDirs(), before);
}

uint32_t Be32(const std::string& b, size_t at) {
  return (uint32_t{static_cast<uint8_t>(b[at])} << 24) |
         (uint32_t{static_cast<uint8_t>(b[at + 1])} << 16) |
         (uint32_t{static_cast<uint8_t>(b[at + 2])} << 8) | uint32_t{static_cast<uint8_t>(b[at + 3])};
}
void PutBe32(std::string* b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<char>((v >> (24 - 8 * i)) & 0xff);
}

// Adds `delta` to every chunk offset (stco) in the boxes of b[begin, end).
void ShiftChunkOffsets(std::string* b, size_t begin, size_t end, uint32_t delta) {
  for (size_t at = begin; at + 8 <= end;) {
    const uint32_t size = Be32(*b, at);
    const std::string type = b->substr(at + 4, 4);
    if (size < 8 || at + size > end) return;
    if (type == "trak" || type == "mdia" || type == "minf" || type == "stbl") {
      ShiftChunkOffsets(b, at + 8, at + size, delta);
    } else if (type == "stco") {
      const uint32_t count = Be32(*b, at + 12);
      for (uint32_t i = 0; i < count; ++i) {
        const size_t e = at + 16 + 4 * i;
        PutBe32(b, e, Be32(*b, e) + delta);
      }
    }
    at += size;
  }
}

// The MP4 with its index (moov) moved before the frame data, as a
// "faststart" file is: a cut then keeps the index but loses frames.
std::string Faststart(const std::string& mp4) {
  std::map<std::string, std::pair<size_t, size_t>> boxes;  // type -> (offset, size)
  std::vector<std::string> order;
  for (size_t at = 0; at + 8 <= mp4.size();) {
    const uint32_t size = Be32(mp4, at);
    if (size < 8) break;
    const std::string type = mp4.substr(at + 4, 4);
    boxes[type] = {at, size};
    order.push_back(type);
    at += size;
  }
  EXPECT_TRUE(boxes.count("moov") && boxes.count("mdat")) << "unexpected MP4 layout";
  std::string moov = mp4.substr(boxes["moov"].first, boxes["moov"].second);
  ShiftChunkOffsets(&moov, 8, moov.size(), static_cast<uint32_t>(moov.size()));
  std::string out;
  for (const auto& t : order) {
    if (t == "moov") continue;
    if (t == "mdat") out += moov;
    out += mp4.substr(boxes[t].first, boxes[t].second);
  }
  return out;
}

TEST(VideoClip, TruncatedFaststartMp4IsInvalidArgumentNamingTheFrameCounts) {
  const std::string fast = Faststart(SquareMp4(12));
  auto whole = DecodeVideoClip(fast);
  ASSERT_TRUE(whole.ok()) << whole.status();  // the rearranged file is valid
  ASSERT_EQ(whole->frames.size(), 12u);
  // The first (key) frame is most of the data; cut into the last few.
  auto cut = DecodeVideoClip(fast.substr(0, fast.size() - 150));
  EXPECT_EQ(cut.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(cut.status().message()),
              HasSubstr("truncated or corrupt: the container declares 12 frames"));
}

TEST(VideoClip, LimitsAreResourceExhaustedAndProgressCancels) {
  const std::string mp4 = SquareMp4(12);
  VideoLimits frames;
  frames.max_frames = 11;
  EXPECT_EQ(DecodeVideoClip(mp4, frames).status().code(), absl::StatusCode::kResourceExhausted);
  VideoLimits side;
  side.max_side = 95;
  EXPECT_THAT(std::string(DecodeVideoClip(mp4, side).status().message()), HasSubstr("96 x 64"));
  VideoLimits bytes;
  bytes.max_decoded_bytes = 96 * 64 * 3 * 5;
  EXPECT_EQ(DecodeVideoClip(mp4, bytes).status().code(), absl::StatusCode::kResourceExhausted);
  auto cancelled = DecodeVideoClip(mp4, {}, [](int done, int, std::string_view) { return done < 3; });
  EXPECT_EQ(cancelled.status().code(), absl::StatusCode::kCancelled);
}

TEST(Overlay, PointsColouredByConfidenceMissingSkippedCurvesDrawn) {
  const cv::Mat black(60, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  SkeletonSequence seq;
  seq.space = CoordinateSpace::kImage;
  seq.Resize(2);
  seq.set(1, 0, Eigen::Vector2d(10, 10));
  seq.confidence(1, 0) = 1.0;
  seq.set(1, 1, Eigen::Vector2d(60, 40));
  seq.confidence(1, 1) = 0.0 + 1e-3;
  std::vector<Eigen::MatrixXd> curves(1, Eigen::MatrixXd(2, 2));
  curves[0] << 5, 55, 75, 55;
  OverlayStyle style;
  style.draw_bones = false;
  const cv::Mat out = DrawTrackOverlay(black, seq, 1, &curves, false, style);
  EXPECT_EQ(black.at<cv::Vec3b>(10, 10), cv::Vec3b(0, 0, 0));  // input untouched
  const cv::Vec3b confident = out.at<cv::Vec3b>(10, 10);
  EXPECT_GT(confident[1], 200);  // green
  EXPECT_LT(confident[2], 50);
  const cv::Vec3b doubtful = out.at<cv::Vec3b>(40, 60);
  EXPECT_GT(doubtful[2], 200);  // red
  EXPECT_LT(doubtful[1], 50);
  EXPECT_GT(out.at<cv::Vec3b>(55, 40)[0], 200);  // the curve (blue-ish)
  EXPECT_EQ(out.at<cv::Vec3b>(30, 30), cv::Vec3b(0, 0, 0));
  // Frame 0 has only missing points: nothing but the curve is drawn.
  const cv::Mat empty = DrawTrackOverlay(black, seq, 0, nullptr, true, style);
  EXPECT_EQ(cv::countNonZero(empty.reshape(1)), 0);
}

}  // namespace
}  // namespace toonstyle::tracking
