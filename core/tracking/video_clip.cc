#include "core/tracking/video_clip.h"

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <opencv2/videoio.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::tracking {
namespace {

// A private directory under the system's temp dir, removed with everything
// in it when this goes out of scope.
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    std::string tmpl = (std::filesystem::temp_directory_path(ec) / "toonstyle-clip-XXXXXX").string();
    if (ec) tmpl = "/tmp/toonstyle-clip-XXXXXX";
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
    else error_ = std::strerror(errno);
  }
  ~TempDir() {
    if (path_.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  const std::string& error() const { return error_; }

 private:
  std::string path_;
  std::string error_;
};

}  // namespace

absl::StatusOr<Clip> ReadVideoClip(const std::string& path, const VideoLimits& limits,
                                   const TrackProgress& progress) {
  cv::VideoCapture cap;
  try {
    cap.open(path, cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("video: cannot open: ", e.what()));
  }
  if (!cap.isOpened()) {
    return absl::InvalidArgumentError(
        "video: not a video file this build can decode (container or codec unknown, or the file "
        "is truncated before its index)");
  }
  const double declared = cap.get(cv::CAP_PROP_FRAME_COUNT);
  const int total = std::isfinite(declared) && declared > 0 && declared < 1e9
                        ? static_cast<int>(std::lround(declared))
                        : 0;
  if (total > limits.max_frames) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "video: %d frames; at most %d are accepted", total, limits.max_frames));
  }
  Clip clip;
  const double fps = cap.get(cv::CAP_PROP_FPS);
  clip.fps = std::isfinite(fps) && fps > 0 && fps <= 1000 ? fps : 30.0;
  int64_t bytes = 0;
  for (;;) {
    cv::Mat frame;
    try {
      if (!cap.read(frame) || frame.empty()) break;
    } catch (const cv::Exception& e) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "video: frame %d cannot be decoded: %s", clip.frames.size(), e.what()));
    }
    const int index = static_cast<int>(clip.frames.size());
    if (frame.cols > limits.max_side || frame.rows > limits.max_side) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "video: frames are %d x %d; at most %d pixels a side are accepted", frame.cols,
          frame.rows, limits.max_side));
    }
    if (frame.type() != CV_8UC3) {
      return absl::InvalidArgumentError(
          absl::StrFormat("video: frame %d decoded to type %d, not 8-bit BGR", index, frame.type()));
    }
    if (index > 0 && frame.size() != clip.frames[0].size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "video: frame %d is %d x %d but frame 0 is %d x %d", index, frame.cols, frame.rows,
          clip.frames[0].cols, clip.frames[0].rows));
    }
    if (index >= limits.max_frames) {
      return absl::ResourceExhaustedError(
          absl::StrFormat("video: more than %d frames", limits.max_frames));
    }
    bytes += static_cast<int64_t>(frame.total() * frame.elemSize());
    if (bytes > limits.max_decoded_bytes) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "video: more than %d bytes of decoded frames after %d frames of %d x %d",
          limits.max_decoded_bytes, index + 1, frame.cols, frame.rows));
    }
    clip.frames.push_back(std::move(frame));
    if (progress && !progress(index + 1, total, "decoding")) {
      return absl::CancelledError(absl::StrFormat("decoding cancelled at frame %d", index));
    }
  }
  if (clip.frames.empty()) return absl::InvalidArgumentError("video: no frame could be decoded");
  // Containers that store no frame count give an estimate (duration x
  // fps), so a frame or two (2%) short is not called truncated.
  const int slack = std::max(1, total / 50);
  if (total > 0 && static_cast<int>(clip.frames.size()) < total - slack) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "video: truncated or corrupt: the container declares %d frames but only %d decode",
        total, clip.frames.size()));
  }
  return clip;
}

absl::StatusOr<Clip> DecodeVideoClip(std::string_view bytes, const VideoLimits& limits,
                                     const TrackProgress& progress) {
  if (bytes.empty()) return absl::InvalidArgumentError("video: no bytes");
  TempDir dir;
  if (dir.path().empty()) {
    return absl::InternalError(absl::StrCat("video: cannot create a temporary directory: ",
                                            dir.error()));
  }
  const std::string file = dir.path() + "/clip";
  {
    std::ofstream out(file, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      return absl::InternalError(absl::StrCat("video: cannot write ", bytes.size(),
                                              " bytes to the temporary directory"));
    }
  }
  return ReadVideoClip(file, limits, progress);
}

}  // namespace toonstyle::tracking
