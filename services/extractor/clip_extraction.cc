#include "services/extractor/clip_extraction.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/tracking/video_clip.h"
#include "services/common/limits.h"

namespace toonstyle::service {

absl::Status ClipExtraction::Accept(const v1::ClipChunk& chunk) {
  if (!has_header_ && chunk.payload_case() != v1::ClipChunk::kHeader) {
    return absl::InvalidArgumentError("the first ClipChunk must be a header (ClipHeader)");
  }
  switch (chunk.payload_case()) {
    case v1::ClipChunk::kHeader: return AcceptHeader(chunk.header());
    case v1::ClipChunk::kFrame: return AcceptFrame(chunk.frame());
    case v1::ClipChunk::kKeyframe: return AcceptKeyframe(chunk.keyframe());
    case v1::ClipChunk::kVideoChunk: return AcceptVideo(chunk.video_chunk());
    case v1::ClipChunk::kAnnotationsJson: return AcceptAnnotationsJson(chunk.annotations_json());
    case v1::ClipChunk::PAYLOAD_NOT_SET: break;
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "empty ClipChunk after %d frames and %d bytes (no header, frame, video_chunk, keyframe "
      "or annotations_json)",
      frames_received(), bytes_received_));
}

absl::Status ClipExtraction::CountBytes(size_t n, const char* what) {
  bytes_received_ += static_cast<int64_t>(n);
  if (bytes_received_ > limits_.max_upload_bytes) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%s: the upload exceeds %d bytes (--max_upload_mb)", what, limits_.max_upload_bytes));
  }
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptHeader(const v1::ClipHeader& header) {
  if (has_header_) return absl::InvalidArgumentError("a second ClipHeader; send only one");
  const std::string name = header.tracker().empty() ? "interpolate" : header.tracker();
  const tracking::TrackerSettings settings(header.tracker_options().begin(), header.tracker_options().end());
  auto tracker = tracking::MakeTracker(name, settings);
  if (!tracker.ok()) {
    const bool unknown_tracker = tracker.status().code() == absl::StatusCode::kNotFound;
    return absl::InvalidArgumentError(absl::StrCat(unknown_tracker ? "header.tracker: " : "header.tracker_options: ",
                                                   tracker.status().message()));
  }
  if (!std::isfinite(header.fps()) || header.fps() < 0 || header.fps() > 1000) {
    return absl::InvalidArgumentError("header.fps must be in [0, 1000] (0 = the video's, else 30)");
  }
  if (header.width() < 0 || header.height() < 0 || header.width() > limits_.max_side ||
      header.height() > limits_.max_side) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "header.width/height must be in [0, %d], got %d x %d", limits_.max_side, header.width(),
        header.height()));
  }
  header_ = header;
  header_.set_tracker(name);
  tracker_ = std::move(*tracker);
  width_ = header.width();
  height_ = header.height();
  has_header_ = true;
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptFrame(const std::string& bytes) {
  const int index = frames_received();
  if (source_ == Source::kVideo) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d: the clip is already coming as video_chunk; send frames or a video, not both",
        index));
  }
  source_ = Source::kFrames;
  if (auto st = CountBytes(bytes.size(), "frame"); !st.ok()) return st;
  if (index >= limits_.max_frames) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("clip has more than %d frames (--max_frames)", limits_.max_frames));
  }
  // The declared size before decoding: a tiny file may declare a huge image.
  if (auto st = CheckEncodedImageSize(absl::StrFormat("frame %d", index), bytes,
                                      limits_.max_side, "max_side");
      !st.ok()) {
    return st;
  }
  cv::Mat image;
  if (!bytes.empty()) {
    std::vector<uchar> buf(bytes.begin(), bytes.end());
    image = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
  if (image.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d: cannot decode %d bytes as PNG or JPEG", index, bytes.size()));
  }
  if (width_ == 0 && height_ == 0) {
    if (image.cols > limits_.max_side || image.rows > limits_.max_side) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "frame %d is %d x %d; at most %d pixels a side are accepted (--max_side)", index, image.cols,
          image.rows, limits_.max_side));
    }
    width_ = image.cols;
    height_ = image.rows;
  } else if (image.cols != width_ || image.rows != height_) {
    return absl::InvalidArgumentError(absl::StrFormat("frame %d is %d x %d but the clip is %d x %d",
                                                      index, image.cols, image.rows, width_,
                                                      height_));
  }
  decoded_bytes_ += static_cast<int64_t>(image.total() * image.elemSize());
  if (decoded_bytes_ > limits_.max_decoded_bytes) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "frame %d: the decoded clip exceeds %d bytes", index, limits_.max_decoded_bytes));
  }
  clip_.frames.push_back(std::move(image));
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptVideo(const std::string& bytes) {
  if (source_ == Source::kFrames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "video_chunk after %d frames; send frames or a video, not both", frames_received()));
  }
  source_ = Source::kVideo;
  if (auto st = CountBytes(bytes.size(), "video_chunk"); !st.ok()) return st;
  video_.append(bytes);
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptKeyframe(const v1::KeyframeAnnotation& key) {
  const int index = key.frame_index();
  if (json_annotations_) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "keyframe %d: annotations already came as annotations_json; send one or the other",
        index));
  }
  if (index < 0 || index >= limits_.max_frames) {
    return absl::InvalidArgumentError(absl::StrFormat("keyframe index %d is out of range", index));
  }
  if (key.points_size() != kFeatureDim) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "keyframe %d has %d values; expected 34 (x, y of 17 key points; NaN pairs for points "
        "not annotated)",
        index, key.points_size()));
  }
  if (!key_frames_.insert(index).second) {
    return absl::InvalidArgumentError(absl::StrFormat("keyframe %d is annotated twice", index));
  }
  if (auto st = CountBytes(key.ByteSizeLong(), "keyframe"); !st.ok()) return st;
  tracking::Keyframe k;
  k.frame = index;
  k.points.resize(kNumJoints, 2);
  for (int j = 0; j < kNumJoints; ++j) {
    const double x = key.points(2 * j), y = key.points(2 * j + 1);
    if (std::isnan(x) != std::isnan(y) || std::isinf(x) || std::isinf(y)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("keyframe %d joint %s: (%g, %g) is not a point or a NaN pair", index,
                          std::string(kJointNames[j]), x, y));
    }
    k.points(j, 0) = x;
    k.points(j, 1) = y;
  }
  keys_.push_back(std::move(k));
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptAnnotationsJson(const std::string& text) {
  if (json_annotations_ || !keys_.empty()) {
    return absl::InvalidArgumentError(
        "annotations_json: send one annotations document, or keyframe chunks, not both");
  }
  if (auto st = CountBytes(text.size(), "annotations_json"); !st.ok()) return st;
  auto a = tracking::ParseAnnotationsJson(text);
  if (!a.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("annotations_json: ", a.status().message()));
  }
  json_annotations_ = std::move(*a);
  return absl::OkStatus();
}

absl::StatusOr<tracking::Annotations> ClipExtraction::TakeAnnotations() {
  if (json_annotations_) return std::move(*json_annotations_);
  if (keys_.empty()) {
    return absl::InvalidArgumentError(
        "no annotations: send KeyframeAnnotation chunks or one annotations_json document");
  }
  tracking::Annotations a;
  a.keyframes = std::move(keys_);
  std::sort(a.keyframes.begin(), a.keyframes.end(),
            [](const auto& x, const auto& y) { return x.frame < y.frame; });
  return a;
}

absl::StatusOr<tracking::TrackResult> ClipExtraction::Finish(
    const tracking::TrackProgress& progress) {
  if (!has_header_) return absl::InvalidArgumentError("the stream ended without a ClipHeader");
  if (source_ == Source::kNone) {
    return absl::InvalidArgumentError("the stream carried no frame and no video_chunk");
  }
  double source_fps = 30.0;
  if (source_ == Source::kVideo) {
    tracking::VideoLimits vl;
    vl.max_frames = limits_.max_frames;
    vl.max_side = limits_.max_side;
    vl.max_decoded_bytes = limits_.max_decoded_bytes;
    auto clip = tracking::DecodeVideoClip(video_, vl, progress);
    if (!clip.ok()) return clip.status();
    std::string().swap(video_);
    const cv::Mat& f0 = clip->frames.front();
    if ((width_ != 0 || height_ != 0) && (f0.cols != width_ || f0.rows != height_)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "the video is %d x %d but header.width/height say %d x %d", f0.cols, f0.rows, width_,
          height_));
    }
    width_ = f0.cols;
    height_ = f0.rows;
    source_fps = clip->fps;
    clip_ = std::move(*clip);
  }
  clip_.fps = header_.fps() > 0 ? header_.fps() : source_fps;
  auto annotations = TakeAnnotations();
  if (!annotations.ok()) return annotations.status();
  const int n = frames_received();
  if (auto st = tracking::ValidateAnnotations(*annotations, n); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrFormat("annotations (clip of %d frames): %s", n,
                                                      st.message()));
  }
  auto result = tracker_->Track(clip_, *annotations, progress);
  if (!result.ok()) return result.status();
  result->sequence.character = header_.character();
  result->sequence.motion_class = header_.motion_class();
  return result;
}

}  // namespace toonstyle::service
