#include "core/raster/video.h"

#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "absl/strings/str_format.h"

namespace toonstyle::raster {
namespace {

namespace fs = std::filesystem;

// Brings a frame to CV_8UC3 BGR or explains why it cannot.
absl::StatusOr<cv::Mat> ToBgr(const cv::Mat& m, int i) {
  if (m.empty()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("frame %d: frame source returned an empty image", i));
  }
  if (m.depth() != CV_8U || m.dims != 2) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d: expected an 8-bit 2-D image, got depth %d", i, m.depth()));
  }
  cv::Mat out;
  switch (m.channels()) {
    case 3: return m;
    case 1: cv::cvtColor(m, out, cv::COLOR_GRAY2BGR); return out;
    case 4: cv::cvtColor(m, out, cv::COLOR_BGRA2BGR); return out;
    default:
      return absl::InvalidArgumentError(absl::StrFormat(
          "frame %d: expected 1, 3 or 4 channels, got %d", i, m.channels()));
  }
}

// A fresh private directory under the temp dir, removed on destruction, so
// concurrent encodes never collide and nothing is left behind on errors.
class TempDir {
 public:
  static absl::StatusOr<TempDir> Make() {
    std::error_code ec;
    const fs::path base = fs::temp_directory_path(ec);
    if (ec) {
      return absl::InternalError("no temp directory: " + ec.message());
    }
    std::string tmpl = (base / "toonstyle_mp4_XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) {
      return absl::InternalError("could not create a temp directory under " +
                                 base.string());
    }
    return TempDir(tmpl);
  }
  TempDir(TempDir&& o) noexcept : path_(std::move(o.path_)) { o.path_.clear(); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  ~TempDir() {
    if (path_.empty()) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  explicit TempDir(fs::path p) : path_(std::move(p)) {}
  fs::path path_;
};

absl::StatusOr<std::string> ReadFile(const fs::path& p) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  std::ifstream in(p, std::ios::binary);
  if (ec || !in) return absl::InternalError("cannot read back " + p.string());
  std::string bytes(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in) return absl::InternalError("short read of " + p.string());
  return bytes;
}

absl::Status ValidateCount(int num_frames) {
  if (num_frames <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("num_frames must be positive, got %d", num_frames));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateFps(double fps) {
  if (!std::isfinite(fps) || fps <= 0 || fps > kMaxVideoFps) {
    return absl::InvalidArgumentError(
        absl::StrFormat("fps must be in (0, %g], got %g", kMaxVideoFps, fps));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> EncodePng(const cv::Mat& image) {
  absl::StatusOr<cv::Mat> bgr = ToBgr(image, 0);
  if (!bgr.ok()) return bgr.status();
  std::vector<uchar> buf;
  try {
    // Keep the source's channels (alpha survives); ToBgr only validated.
    if (!cv::imencode(".png", image, buf)) {
      return absl::InternalError("cv::imencode(.png) failed");
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(std::string("PNG encoding failed: ") + e.what());
  }
  return std::string(buf.begin(), buf.end());
}

absl::StatusOr<Mp4Result> EncodeMp4Video(int num_frames,
                                         const FrameSource& frame_source,
                                         double fps,
                                         const ProgressCallback& progress) {
  if (absl::Status s = ValidateCount(num_frames); !s.ok()) return s;
  if (absl::Status s = ValidateFps(fps); !s.ok()) return s;
  if (!frame_source) return absl::InvalidArgumentError("frame_source is null");

  absl::StatusOr<cv::Mat> first = ToBgr(frame_source(0), 0);
  if (!first.ok()) return first.status();
  const cv::Size size = first->size();
  if (size.width % 2 != 0 || size.height % 2 != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame size must be even for MP4 (yuv420p), got %dx%d", size.width,
        size.height));
  }
  absl::StatusOr<TempDir> dir = TempDir::Make();
  if (!dir.ok()) return dir.status();
  const fs::path file = dir->path() / "video.mp4";

  Mp4Result result;
  try {
    cv::VideoWriter writer;
    // H.264 first: it is what browsers and most players accept.
    for (const char* codec : {"avc1", "mp4v"}) {
      const int fourcc =
          cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]);
      if (writer.open(file.string(), cv::CAP_FFMPEG, fourcc, fps, size, true) &&
          writer.isOpened()) {
        result.codec = codec;
        break;
      }
    }
    if (!writer.isOpened()) {
      return absl::FailedPreconditionError(
          "cv::VideoWriter could not open an MP4 encoder (tried fourcc avc1 "
          "and mp4v with the FFmpeg backend); is OpenCV built with FFmpeg?");
    }
    for (int i = 0; i < num_frames; ++i) {
      absl::StatusOr<cv::Mat> frame =
          i == 0 ? std::move(first) : ToBgr(frame_source(i), i);
      if (!frame.ok()) return frame.status();
      if (frame->size() != size) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "frame %d: size %dx%d differs from frame 0 (%dx%d)", i,
            frame->cols, frame->rows, size.width, size.height));
      }
      writer.write(*frame);
      if (progress && !progress(i + 1, num_frames)) {
        return absl::CancelledError(
            absl::StrFormat("MP4 encoding cancelled after %d of %d frames",
                            i + 1, num_frames));
      }
    }
    writer.release();
  } catch (const cv::Exception& e) {
    return absl::InternalError(std::string("MP4 encoding failed: ") + e.what());
  }

  absl::StatusOr<std::string> bytes = ReadFile(file);
  if (!bytes.ok()) return bytes.status();
  // An ISO-BMFF file starts with a box of type 'ftyp'.
  if (bytes->size() < 8 || bytes->compare(4, 4, "ftyp") != 0) {
    return absl::InternalError(absl::StrFormat(
        "encoder (%s) produced %d bytes that are not an MP4 file",
        result.codec, bytes->size()));
  }
  result.bytes = *std::move(bytes);
  result.width = size.width;
  result.height = size.height;
  result.num_frames = num_frames;
  return result;
}

absl::StatusOr<std::string> EncodeMp4(int num_frames,
                                      const FrameSource& frame_source,
                                      double fps,
                                      const ProgressCallback& progress) {
  absl::StatusOr<Mp4Result> r =
      EncodeMp4Video(num_frames, frame_source, fps, progress);
  if (!r.ok()) return r.status();
  return std::move(r->bytes);
}

absl::StatusOr<int> WritePngSequence(const std::string& folder, int num_frames,
                                     const FrameSource& frame_source,
                                     const ProgressCallback& progress) {
  if (absl::Status s = ValidateCount(num_frames); !s.ok()) return s;
  if (!frame_source) return absl::InvalidArgumentError("frame_source is null");
  if (folder.empty()) return absl::InvalidArgumentError("folder is empty");
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "cannot create folder %s: %s", folder, ec ? ec.message() : "not a dir"));
  }
  for (int i = 0; i < num_frames; ++i) {
    const cv::Mat frame = frame_source(i);
    absl::StatusOr<cv::Mat> bgr = ToBgr(frame, i);
    if (!bgr.ok()) return bgr.status();
    absl::StatusOr<std::string> png = EncodePng(frame);
    if (!png.ok()) return png.status();
    const fs::path path =
        fs::path(folder) / absl::StrFormat("frame_%05d.png", i);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(png->data(), static_cast<std::streamsize>(png->size()));
    if (!out) {
      return absl::InternalError("could not write " + path.string());
    }
    if (progress && !progress(i + 1, num_frames)) {
      return absl::CancelledError(absl::StrFormat(
          "PNG sequence cancelled after %d of %d frames", i + 1, num_frames));
    }
  }
  return num_frames;
}

}  // namespace toonstyle::raster
