// FramePrefetcher (frame_prefetch.h).
#include "core/raster/frame_prefetch.h"

#include <algorithm>

namespace toonstyle::raster {

FramePrefetcher::FramePrefetcher(int num_frames, FrameSource source, int workers, int depth)
    : num_frames_(std::max(0, num_frames)), depth_(std::max(1, depth)), source_(std::move(source)) {
  for (int w = 0; w < std::max(1, workers); ++w) workers_.emplace_back([this] { Work(); });
}

FramePrefetcher::~FramePrefetcher() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  room_.notify_all();
  drawn_.notify_all();
  for (auto& t : workers_) t.join();
}

void FramePrefetcher::Work() {
  for (;;) {
    int i = 0;
    {
      std::unique_lock<std::mutex> lock(mu_);
      room_.wait(lock, [&] { return stop_ || next_ >= num_frames_ || next_ < consumed_ + depth_; });
      if (stop_ || next_ >= num_frames_) return;
      i = next_++;
    }
    cv::Mat frame = source_(i);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_[i] = std::move(frame);
    }
    drawn_.notify_all();
  }
}

cv::Mat FramePrefetcher::Get(int i) {
  std::unique_lock<std::mutex> lock(mu_);
  // A frame out of range or already taken would never arrive.
  if (i < 0 || i >= num_frames_ || i < consumed_) return cv::Mat();
  drawn_.wait(lock, [&] { return stop_ || ready_.count(i) > 0; });
  auto it = ready_.find(i);
  if (it == ready_.end()) return cv::Mat();
  cv::Mat out = std::move(it->second);
  ready_.erase(it);
  consumed_ = std::max(consumed_, i + 1);
  lock.unlock();
  room_.notify_all();
  return out;
}

}  // namespace toonstyle::raster
