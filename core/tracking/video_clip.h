// Decoding a cartoon clip for the trackers: a video file (any container and
// codec OpenCV's FFmpeg backend reads: MP4, MOV, MKV, WebM, AVI) or its
// bytes -> a Clip of BGR frames.
//
// cv::VideoCapture reads only from files, so DecodeVideoClip writes the
// bytes to a private temporary directory (mkdtemp, mode 0700) that is
// removed on every path, errors included. A file that is not a video, has
// no frame, or decodes to fewer frames than its container declares (a
// truncated upload; 2% slack, at least one frame, for containers whose count
// is an estimate) is InvalidArgument; more frames, larger frames or more
// decoded bytes than the limits allow is ResourceExhausted. Nothing here
// throws or aborts on bad input.
//
// Thread-safety: the functions share no state; safe from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/tracking/tracker.h"

namespace toonstyle::tracking {

struct VideoLimits {
  // Most frames a clip may have.
  int max_frames = 100'000;
  // Largest frame width or height in pixels.
  int max_side = 8192;
  // Most bytes of decoded frames held at once (#frames x width x height x 3).
  int64_t max_decoded_bytes = int64_t{2} << 30;
};

// Decodes the video file at `path`. `progress` (may be null) is called per
// frame with stage "decoding" and the container's declared frame count as
// the total (0 when it declares none); false cancels. The clip's fps is the
// container's (30 when it gives none).
absl::StatusOr<Clip> ReadVideoClip(const std::string& path, const VideoLimits& limits = {},
                                   const TrackProgress& progress = nullptr);

// The same for a video file's bytes (e.g. uploaded in chunks).
absl::StatusOr<Clip> DecodeVideoClip(std::string_view bytes, const VideoLimits& limits = {},
                                     const TrackProgress& progress = nullptr);

}  // namespace toonstyle::tracking
