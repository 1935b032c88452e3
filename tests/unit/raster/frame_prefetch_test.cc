// FramePrefetcher: frames come out in order and intact whatever the worker
// count, drawing runs ahead by at most `depth`, and stopping early (an
// encoder that gives up) neither hangs nor leaks work.
#include "core/raster/frame_prefetch.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace toonstyle::raster {
namespace {

cv::Mat Numbered(int i) { return cv::Mat(4, 6, CV_8UC3, cv::Scalar(i % 256, i / 256, 7)); }

TEST(FramePrefetcherTest, FramesComeOutInOrderWithAnyWorkerCount) {
  for (int workers : {1, 2, 4}) {
    FramePrefetcher frames(300, [](int i) { return Numbered(i); }, workers, /*depth=*/5);
    for (int i = 0; i < 300; ++i) {
      const cv::Mat m = frames.Get(i);
      ASSERT_FALSE(m.empty()) << "frame " << i << " workers " << workers;
      EXPECT_EQ(m.at<cv::Vec3b>(2, 3)[0], i % 256);
      EXPECT_EQ(m.at<cv::Vec3b>(2, 3)[1], i / 256);
    }
    EXPECT_TRUE(frames.Get(300).empty());  // past the end: no hang
    EXPECT_TRUE(frames.Get(10).empty());   // already taken: no hang
  }
}

TEST(FramePrefetcherTest, DrawsAtMostDepthFramesAhead) {
  std::atomic<int> started{0};
  FramePrefetcher frames(
      100,
      [&](int i) {
        started.fetch_add(1);
        return Numbered(i);
      },
      /*workers=*/2, /*depth=*/3);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_LE(started.load(), 3);
  EXPECT_FALSE(frames.Get(0).empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_LE(started.load(), 4);
}

TEST(FramePrefetcherTest, StoppingEarlyJoinsTheWorkers) {
  std::atomic<int> drawn{0};
  {
    FramePrefetcher frames(
        1000,
        [&](int i) {
          drawn.fetch_add(1);
          return Numbered(i);
        },
        /*workers=*/2, /*depth=*/4);
    EXPECT_FALSE(frames.Get(0).empty());
    EXPECT_FALSE(frames.Get(1).empty());
  }  // destroyed with 998 frames never asked for
  EXPECT_LT(drawn.load(), 20);
}

TEST(FramePrefetcherTest, AnEmptyFrameFromTheSourcePassesThrough) {
  FramePrefetcher frames(5, [](int i) { return i == 2 ? cv::Mat() : Numbered(i); });
  EXPECT_FALSE(frames.Get(0).empty());
  EXPECT_FALSE(frames.Get(1).empty());
  EXPECT_TRUE(frames.Get(2).empty());
}

}  // namespace
}  // namespace toonstyle::raster
