// One ExtractClip call, without gRPC: chunks go in one by one, a tracked
// skeleton sequence comes out. The tracking itself is core/tracking's; this
// class only checks the protocol, collects the clip and the annotations, and
// calls the tracker the header names.
//
// Protocol (extractor.proto): the first chunk must be a ClipHeader; then the
// clip as frames (PNG/JPEG bytes, in order; each decoded to BGR at once, its
// size checked against the header's width/height or, when those are 0,
// frame 0's) or as a video file in `video_chunk`s (decoded by
// tracking::DecodeVideoClip after the stream ends), not both; and the
// annotations as KeyframeAnnotation chunks (34 values each, an index >= 0,
// no index twice) or as one `annotations_json` document, not both. That the
// keyframes lie inside the clip is checked once it is decoded.
//
// Limits (ClipLimits): frames, frame side, uploaded bytes and decoded bytes;
// breaking one is ResourceExhausted (a header asking for frames larger than
// max_side is InvalidArgument). Every other bad input is InvalidArgument
// naming the chunk, frame or field.
//
// Thread-safety: not thread-safe; one instance per call, used by one thread.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/tracking/annotations.h"
#include "core/tracking/tracker.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::service {

struct ClipLimits {
  // Most frames one clip may have.
  int max_frames = 100'000;
  // Largest frame width/height in pixels.
  int max_side = 8192;
  // Most bytes of frames, video and annotations one call may upload.
  int64_t max_upload_bytes = int64_t{1} << 30;
  // Most bytes of decoded frames held for the tracker (frames x w x h x 3).
  int64_t max_decoded_bytes = int64_t{2} << 30;
  // Most bytes of outline curves sent in the last message (beyond it they
  // are left out, `curves_omitted`), well under the default 64 MiB message.
  int64_t max_curve_bytes = int64_t{16} << 20;
};

class ClipExtraction {
 public:
  explicit ClipExtraction(ClipLimits limits = {}) : limits_(limits) {}

  // Takes the next chunk; InvalidArgument / ResourceExhausted (naming the
  // chunk, frame index or field) when it breaks the protocol or a limit.
  // After an error the call should end.
  absl::Status Accept(const v1::ClipChunk& chunk);

  // Decodes the video (stage "decoding"), checks the annotations against the
  // clip and runs the header's tracker over everything received (its
  // stages); `progress` may be null, returning false cancels. The sequence
  // is in image space with the header's labels, the header's fps (else the
  // video's, else 30) and the clip's size.
  absl::StatusOr<tracking::TrackResult> Finish(const tracking::TrackProgress& progress);

  bool has_header() const { return has_header_; }
  int frames_received() const { return static_cast<int>(clip_.frames.size()); }
  int64_t bytes_received() const { return bytes_received_; }
  const v1::ClipHeader& header() const { return header_; }

 private:
  enum class Source { kNone, kFrames, kVideo };

  absl::Status AcceptHeader(const v1::ClipHeader& header);
  absl::Status AcceptFrame(const std::string& bytes);
  absl::Status AcceptVideo(const std::string& bytes);
  absl::Status AcceptKeyframe(const v1::KeyframeAnnotation& key);
  absl::Status AcceptAnnotationsJson(const std::string& text);
  absl::Status CountBytes(size_t n, const char* what);
  absl::StatusOr<tracking::Annotations> TakeAnnotations();

  ClipLimits limits_;
  bool has_header_ = false;
  v1::ClipHeader header_;
  std::unique_ptr<tracking::Tracker> tracker_;
  Source source_ = Source::kNone;
  int width_ = 0;
  int height_ = 0;
  int64_t bytes_received_ = 0;
  int64_t decoded_bytes_ = 0;
  tracking::Clip clip_;   // frames as they come (Source::kFrames)
  std::string video_;     // the video file (Source::kVideo)
  std::vector<tracking::Keyframe> keys_;              // from KeyframeAnnotation chunks
  std::set<int> key_frames_;                          // their frame indices
  std::optional<tracking::Annotations> json_annotations_;
};

}  // namespace toonstyle::service
