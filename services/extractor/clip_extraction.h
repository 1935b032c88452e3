// One ExtractClip call, without gRPC: chunks go in one by one, a skeleton
// sequence comes out.
//
// Protocol (extractor.proto): the first chunk must be a ClipHeader; then
// frames (PNG/JPEG bytes, in order) and keyframe annotations in any order.
// Every frame is decoded (cv::imdecode) to check it and count it; its size
// must match the header's width/height (when the header leaves them 0 the
// first frame sets them). Keyframes carry 34 values and an index >= 0; that
// the index is below the number of frames is checked once all frames are in.
// Decoded pixels are not kept: the interpolate tracker needs only the
// annotations (image-based trackers will keep them).
//
// Thread-safety: not thread-safe; one instance per call, used by one thread.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "services/extractor/interpolate_tracker.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::service {

struct ClipLimits {
  // Most frames one clip may have.
  int max_frames = 100'000;
  // Largest frame width/height in pixels.
  int max_side = 8192;
};

class ClipExtraction {
 public:
  explicit ClipExtraction(ClipLimits limits = {}) : limits_(limits) {}

  // Takes the next chunk; InvalidArgument (naming the chunk / frame index)
  // when it breaks the protocol. After an error the call should end.
  absl::Status Accept(const v1::ClipChunk& chunk);

  // Runs the tracker over everything received. `progress` is called once
  // per frame (returning false cancels). The sequence is in image space with
  // the header's labels, fps and size.
  absl::StatusOr<SkeletonSequence> Finish(const TrackProgress& progress);

  bool has_header() const { return has_header_; }
  int frames_received() const { return num_frames_; }
  const v1::ClipHeader& header() const { return header_; }

 private:
  absl::Status AcceptHeader(const v1::ClipHeader& header);
  absl::Status AcceptFrame(const std::string& bytes);
  absl::Status AcceptKeyframe(const v1::KeyframeAnnotation& key);

  ClipLimits limits_;
  bool has_header_ = false;
  v1::ClipHeader header_;
  int width_ = 0;
  int height_ = 0;
  int num_frames_ = 0;
  KeyframeMap keys_;
};

}  // namespace toonstyle::service
