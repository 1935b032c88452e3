// Frames drawn ahead of their consumer on worker threads: the frames of a
// video are independent, so drawing frame i + 1.. overlaps the encoding of
// frame i (the renderer service's MP4 path). Frames come out in order.
//
// Thread-safety: Get must be called from one thread, in order 0, 1, 2, ...;
// the source is called from the workers, several frames at once, so it must
// be safe to call concurrently (PanelComposer::ComposeFrame is).
#pragma once

#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "core/raster/video.h"

namespace toonstyle::raster {

class FramePrefetcher {
 public:
  // workers >= 1 threads draw at most `depth` (>= 1) frames ahead of Get.
  FramePrefetcher(int num_frames, FrameSource source, int workers = 1, int depth = 8);
  // Stops the workers (frames not yet taken are dropped) and joins them.
  ~FramePrefetcher();
  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  // Frame i (the source's result, an empty Mat included); blocks until drawn.
  // An empty Mat for i out of range or already taken.
  cv::Mat Get(int i);

 private:
  void Work();

  const int num_frames_, depth_;
  FrameSource source_;
  std::mutex mu_;
  std::condition_variable drawn_, room_;
  std::map<int, cv::Mat> ready_;
  int next_ = 0;      // next frame a worker takes
  int consumed_ = 0;  // frames Get has returned
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace toonstyle::raster
