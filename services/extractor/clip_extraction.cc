#include "services/extractor/clip_extraction.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace toonstyle::service {

absl::Status ClipExtraction::Accept(const v1::ClipChunk& chunk) {
  if (!has_header_ && chunk.payload_case() != v1::ClipChunk::kHeader) {
    return absl::InvalidArgumentError(
        "the first ClipChunk must be a header (ClipHeader)");
  }
  switch (chunk.payload_case()) {
    case v1::ClipChunk::kHeader: return AcceptHeader(chunk.header());
    case v1::ClipChunk::kFrame: return AcceptFrame(chunk.frame());
    case v1::ClipChunk::kKeyframe: return AcceptKeyframe(chunk.keyframe());
    case v1::ClipChunk::PAYLOAD_NOT_SET: break;
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "empty ClipChunk after %d frames (no header, frame or keyframe)",
      num_frames_));
}

absl::Status ClipExtraction::AcceptHeader(const v1::ClipHeader& header) {
  if (has_header_) {
    return absl::InvalidArgumentError("a second ClipHeader; send only one");
  }
  std::string tracker = header.tracker().empty() ? "interpolate"
                                                 : header.tracker();
  bool known = false;
  for (const auto& t : KnownTrackers()) known = known || t == tracker;
  if (!known) {
    return absl::InvalidArgumentError(absl::StrCat(
        "header.tracker: unknown tracker '", tracker,
        "'; available: ", absl::StrJoin(KnownTrackers(), ", ")));
  }
  if (!std::isfinite(header.fps()) || header.fps() < 0) {
    return absl::InvalidArgumentError("header.fps must be >= 0 (0 = 30)");
  }
  if (header.width() < 0 || header.height() < 0 ||
      header.width() > limits_.max_side || header.height() > limits_.max_side) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "header.width/height must be in [0, %d], got %d x %d",
        limits_.max_side, header.width(), header.height()));
  }
  header_ = header;
  header_.set_tracker(tracker);
  width_ = header.width();
  height_ = header.height();
  has_header_ = true;
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptFrame(const std::string& bytes) {
  const int index = num_frames_;
  if (index >= limits_.max_frames) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "clip has more than %d frames", limits_.max_frames));
  }
  cv::Mat image;
  if (!bytes.empty()) {
    std::vector<uchar> buf(bytes.begin(), bytes.end());
    image = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  }
  if (image.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d: cannot decode %d bytes as PNG or JPEG", index,
        bytes.size()));
  }
  if (width_ == 0 && height_ == 0) {
    width_ = image.cols;
    height_ = image.rows;
  } else if (image.cols != width_ || image.rows != height_) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d is %d x %d but the clip is %d x %d", index, image.cols,
        image.rows, width_, height_));
  }
  ++num_frames_;
  return absl::OkStatus();
}

absl::Status ClipExtraction::AcceptKeyframe(const v1::KeyframeAnnotation& key) {
  const int index = key.frame_index();
  if (index < 0 || index >= limits_.max_frames) {
    return absl::InvalidArgumentError(
        absl::StrFormat("keyframe index %d is out of range", index));
  }
  if (key.points_size() != kFeatureDim) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "keyframe %d has %d values; expected 34 (x, y of 17 key points)",
        index, key.points_size()));
  }
  if (keys_.count(index) != 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("keyframe %d is annotated twice", index));
  }
  Eigen::RowVectorXd row(kFeatureDim);
  for (int j = 0; j < kNumJoints; ++j) {
    const double x = key.points(2 * j);
    const double y = key.points(2 * j + 1);
    if (std::isnan(x) != std::isnan(y) || std::isinf(x) || std::isinf(y)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keyframe %d joint %s: (%g, %g) is not a point or a NaN pair",
          index, std::string(kJointNames[j]), x, y));
    }
    row(2 * j) = x;
    row(2 * j + 1) = y;
  }
  keys_.emplace(index, std::move(row));
  return absl::OkStatus();
}

absl::StatusOr<SkeletonSequence> ClipExtraction::Finish(
    const TrackProgress& progress) {
  if (!has_header_) {
    return absl::InvalidArgumentError("the stream ended without a ClipHeader");
  }
  if (num_frames_ == 0) {
    return absl::InvalidArgumentError("the stream carried no frame");
  }
  auto seq = InterpolateKeyframes(keys_, num_frames_, progress);
  if (!seq.ok()) return seq.status();
  seq->character = header_.character();
  seq->motion_class = header_.motion_class();
  seq->fps = header_.fps() > 0 ? header_.fps() : 30.0;
  seq->image_width = width_;
  seq->image_height = height_;
  return seq;
}

}  // namespace toonstyle::service
