// A streaming video encoder on FFmpeg's libraries (libavcodec, libavformat,
// libswscale): frames go in one by one, the finished file comes out as bytes,
// muxed in memory (no temp file).
//
//   kMp4H264: H.264 (libx264, yuv420p) in MP4 ('avc1', what browsers play),
//             x264 preset and CRF settable; MPEG-4 Part 2 ('mp4v') when the
//             FFmpeg build has no libx264.
//   kGif:     GIF89a, looping, one palette for every frame (palette.h), with
//             FFmpeg's frame-difference optimization.
//
// Why not cv::VideoWriter: OpenCV 4.6 cannot set the x264 preset (its
// default, `medium`, made encoding the bottleneck of a render: 3 ms of the
// 5 ms per frame at 500x500) and writes only to files; it has no GIF writer.
//
// Thread-safety: an AvEncoder is used by one thread at a time; separate
// encoders may run concurrently.
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/raster/palette.h"

namespace toonstyle::raster {

enum class VideoContainer { kMp4H264, kGif };

struct VideoEncodeOptions {
  // x264 speed/size trade-off: ultrafast .. placebo (x264's names).
  std::string preset = "veryfast";
  // x264 constant rate factor, 0 (lossless) .. 51; 23 is x264's default.
  int crf = 23;
  // Encoder threads; 0 = FFmpeg's choice.
  int threads = 0;

  bool IsValid(std::string* error) const;
};

class AvEncoder {
 public:
  // width, height: 2..16384 (even for kMp4H264); 0 < fps <= 240; palette:
  // required for kGif (ignored otherwise). Errors name the bad argument, or
  // FailedPrecondition when the FFmpeg build lacks an encoder.
  static absl::StatusOr<std::unique_ptr<AvEncoder>> Open(VideoContainer container, int width, int height,
                                                         double fps, const VideoEncodeOptions& options = {},
                                                         const Palette* palette = nullptr);
  ~AvEncoder();
  AvEncoder(const AvEncoder&) = delete;
  AvEncoder& operator=(const AvEncoder&) = delete;

  // Appends a CV_8UC3 BGR frame of the opened size.
  absl::Status Add(const cv::Mat& bgr);
  // Flushes the encoder, writes the trailer and returns the file's bytes;
  // the encoder takes no frames afterwards.
  absl::StatusOr<std::string> Finish();

  // "avc1", "mp4v" or "gif".
  const std::string& codec() const;
  int frames() const;

  struct State;

 private:
  explicit AvEncoder(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace toonstyle::raster
