#include "core/raster/video.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_format.h"
#include "core/raster/av_encoder.h"
#include "core/raster/palette.h"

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

namespace {

// Frames 0..num_frames-1 through one AvEncoder (frame 0 already fetched).
absl::StatusOr<Mp4Result> EncodeWith(VideoContainer container, int num_frames, const FrameSource& frame_source,
                                     cv::Mat first, double fps, const ProgressCallback& progress,
                                     const VideoEncodeOptions& options, const Palette* palette) {
  const cv::Size size = first.size();
  absl::StatusOr<std::unique_ptr<AvEncoder>> encoder =
      AvEncoder::Open(container, size.width, size.height, fps, options, palette);
  if (!encoder.ok()) return encoder.status();
  const char* what = container == VideoContainer::kGif ? "GIF" : "MP4";
  for (int i = 0; i < num_frames; ++i) {
    absl::StatusOr<cv::Mat> frame = i == 0 ? absl::StatusOr<cv::Mat>(std::move(first)) : ToBgr(frame_source(i), i);
    if (!frame.ok()) return frame.status();
    if (frame->size() != size) {
      return absl::InvalidArgumentError(absl::StrFormat("frame %d: size %dx%d differs from frame 0 (%dx%d)", i,
                                                        frame->cols, frame->rows, size.width, size.height));
    }
    if (absl::Status s = (*encoder)->Add(*frame); !s.ok()) return s;
    if (progress && !progress(i + 1, num_frames)) {
      return absl::CancelledError(
          absl::StrFormat("%s encoding cancelled after %d of %d frames", what, i + 1, num_frames));
    }
  }
  absl::StatusOr<std::string> bytes = (*encoder)->Finish();
  if (!bytes.ok()) return bytes.status();
  Mp4Result result;
  result.bytes = *std::move(bytes);
  result.codec = (*encoder)->codec();
  result.width = size.width;
  result.height = size.height;
  result.num_frames = num_frames;
  return result;
}

}  // namespace

absl::StatusOr<Mp4Result> EncodeMp4Video(int num_frames, const FrameSource& frame_source, double fps,
                                         const ProgressCallback& progress, const VideoEncodeOptions& options) {
  if (absl::Status s = ValidateCount(num_frames); !s.ok()) return s;
  if (absl::Status s = ValidateFps(fps); !s.ok()) return s;
  if (!frame_source) return absl::InvalidArgumentError("frame_source is null");
  absl::StatusOr<cv::Mat> first = ToBgr(frame_source(0), 0);
  if (!first.ok()) return first.status();
  if (first->cols % 2 != 0 || first->rows % 2 != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame size must be even for MP4 (yuv420p), got %dx%d", first->cols, first->rows));
  }
  absl::StatusOr<Mp4Result> result = EncodeWith(VideoContainer::kMp4H264, num_frames, frame_source,
                                                *std::move(first), fps, progress, options, nullptr);
  if (!result.ok()) return result.status();
  // An ISO-BMFF file starts with a box of type 'ftyp'.
  if (result->bytes.size() < 8 || result->bytes.compare(4, 4, "ftyp") != 0) {
    return absl::InternalError(absl::StrFormat("encoder (%s) produced %d bytes that are not an MP4 file",
                                               result->codec, result->bytes.size()));
  }
  return result;
}

absl::StatusOr<std::string> EncodeGif(int num_frames, const FrameSource& frame_source, double fps,
                                      const ProgressCallback& progress, int palette_samples,
                                      const FrameSource& palette_source) {
  if (absl::Status s = ValidateCount(num_frames); !s.ok()) return s;
  if (absl::Status s = ValidateFps(fps); !s.ok()) return s;
  if (!frame_source) return absl::InvalidArgumentError("frame_source is null");
  if (palette_samples < 1) {
    return absl::InvalidArgumentError(absl::StrFormat("palette_samples must be >= 1, got %d", palette_samples));
  }
  // The palette from frames spread over the clip (frame 0 among them).
  std::vector<cv::Mat> samples;
  const int n = std::min(palette_samples, num_frames);
  for (int k = 0; k < n; ++k) {
    const int i = n == 1 ? 0 : static_cast<int>(static_cast<long long>(k) * (num_frames - 1) / (n - 1));
    absl::StatusOr<cv::Mat> frame = ToBgr(palette_source ? palette_source(i) : frame_source(i), i);
    if (!frame.ok()) return frame.status();
    samples.push_back(frame->clone());
  }
  const Palette palette = Palette::MedianCut(samples);
  absl::StatusOr<cv::Mat> first = ToBgr(frame_source(0), 0);
  if (!first.ok()) return first.status();
  absl::StatusOr<Mp4Result> result = EncodeWith(VideoContainer::kGif, num_frames, frame_source, *std::move(first),
                                                fps, progress, VideoEncodeOptions{}, &palette);
  if (!result.ok()) return result.status();
  return std::move(result->bytes);
}

absl::StatusOr<std::string> EncodeMp4(int num_frames, const FrameSource& frame_source, double fps,
                                      const ProgressCallback& progress, const VideoEncodeOptions& options) {
  absl::StatusOr<Mp4Result> r =
      EncodeMp4Video(num_frames, frame_source, fps, progress, options);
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
