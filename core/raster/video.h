// Encoding rendered frames: a single PNG, an MP4 video, a GIF, a PNG sequence.
//
// Frames come from a callback (`frame_source(i)` for i = 0..num_frames-1), so
// a long clip is never held in memory as a whole. Every frame must be
// CV_8UC3 (BGR); CV_8UC1 and CV_8UC4 are converted. All frames must have the
// size of frame 0.
//
// MP4 and GIF go through FFmpeg's libraries (av_encoder.h), muxed in memory.
// MP4: H.264 ('avc1', what browsers play; x264 preset `veryfast` by default)
// when the FFmpeg build has libx264, otherwise MPEG-4 Part 2 ('mp4v'). GIF:
// looping, one median-cut palette for the whole clip from frames spread over
// it (those frames are asked for twice).
//
// Thread-safety: the functions share no state and may run concurrently; the
// callbacks are called from the calling thread only, in frame order.
#pragma once

#include <functional>
#include <string>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/raster/av_encoder.h"

namespace toonstyle::raster {

// Returns frame i; an empty Mat is reported as an error for that frame.
using FrameSource = std::function<cv::Mat(int i)>;
// Called after each frame; returning false cancels (absl::CancelledError).
using ProgressCallback = std::function<bool(int done, int total)>;

inline constexpr double kMaxVideoFps = 240.0;

// OK when 0 < fps <= kMaxVideoFps; InvalidArgument otherwise.
absl::Status ValidateFps(double fps);

// PNG bytes of a CV_8UC1/3/4 8-bit image.
absl::StatusOr<std::string> EncodePng(const cv::Mat& image);

// What EncodeMp4 produced.
struct Mp4Result {
  std::string bytes;   // the .mp4 file
  std::string codec;   // fourcc actually used: "avc1" or "mp4v"
  int width = 0;       // frame size in pixels
  int height = 0;
  int num_frames = 0;
};

// Encodes frames 0..num_frames-1 at `fps` into an MP4 (see header comment).
// Width and height must be even. `progress` may be null.
absl::StatusOr<Mp4Result> EncodeMp4Video(int num_frames, const FrameSource& frame_source, double fps,
                                         const ProgressCallback& progress,
                                         const VideoEncodeOptions& options = {});

// EncodeMp4Video returning only the bytes.
absl::StatusOr<std::string> EncodeMp4(int num_frames, const FrameSource& frame_source, double fps,
                                      const ProgressCallback& progress = {},
                                      const VideoEncodeOptions& options = {});

// Encodes frames 0..num_frames-1 at `fps` into a looping GIF; the palette
// comes from `palette_samples` frames spread over the clip, asked of
// `palette_source` when given (e.g. when frame_source must be called in
// order, as FramePrefetcher::Get), else of frame_source. Any size.
absl::StatusOr<std::string> EncodeGif(int num_frames, const FrameSource& frame_source, double fps,
                                      const ProgressCallback& progress = {}, int palette_samples = 8,
                                      const FrameSource& palette_source = {});

// Writes frames as <folder>/frame_00000.png, frame_00001.png, ... (the folder
// is created if needed; existing files of the same names are overwritten).
// Returns the number of files written.
absl::StatusOr<int> WritePngSequence(const std::string& folder, int num_frames,
                                     const FrameSource& frame_source,
                                     const ProgressCallback& progress = {});

}  // namespace toonstyle::raster
