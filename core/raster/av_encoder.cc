// AvEncoder (av_encoder.h).
#include "core/raster/av_encoder.h"

#include <algorithm>
#include <cstring>
#include <mutex>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavformat/avio.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "absl/strings/str_format.h"

namespace toonstyle::raster {
namespace {

std::string AvError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof(buf));
  return buf;
}

// FFmpeg logs to stderr by default (x264 prints statistics per file).
void QuietFfmpegOnce() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_ERROR); });
}

// The output file in memory, with the seeks the MP4 muxer does at the end.
struct MemoryFile {
  std::string data;
  int64_t pos = 0;
};

#if LIBAVFORMAT_VERSION_MAJOR >= 61
int WritePacket(void* opaque, const uint8_t* buf, int size) {
#else
int WritePacket(void* opaque, uint8_t* buf, int size) {
#endif
  auto* f = static_cast<MemoryFile*>(opaque);
  if (size < 0) return AVERROR(EINVAL);
  const size_t end = static_cast<size_t>(f->pos) + static_cast<size_t>(size);
  if (end > f->data.size()) f->data.resize(end);
  std::memcpy(f->data.data() + f->pos, buf, static_cast<size_t>(size));
  f->pos = static_cast<int64_t>(end);
  return size;
}

int64_t Seek(void* opaque, int64_t offset, int whence) {
  auto* f = static_cast<MemoryFile*>(opaque);
  const int64_t size = static_cast<int64_t>(f->data.size());
  if (whence & AVSEEK_SIZE) return size;
  whence &= ~AVSEEK_FORCE;
  int64_t to = 0;
  switch (whence) {
    case SEEK_SET: to = offset; break;
    case SEEK_CUR: to = f->pos + offset; break;
    case SEEK_END: to = size + offset; break;
    default: return AVERROR(EINVAL);
  }
  if (to < 0) return AVERROR(EINVAL);
  f->pos = to;
  return to;
}

}  // namespace

bool VideoEncodeOptions::IsValid(std::string* error) const {
  static constexpr const char* kPresets[] = {"ultrafast", "superfast", "veryfast", "faster", "fast",
                                             "medium",    "slow",      "slower",   "veryslow", "placebo"};
  if (std::find_if(std::begin(kPresets), std::end(kPresets), [&](const char* p) { return preset == p; }) ==
      std::end(kPresets)) {
    if (error) *error = absl::StrFormat("preset must be one of ultrafast..placebo (x264's names), got '%s'", preset);
    return false;
  }
  if (crf < 0 || crf > 51) {
    if (error) *error = absl::StrFormat("crf must be in [0, 51], got %d", crf);
    return false;
  }
  if (threads < 0 || threads > 64) {
    if (error) *error = absl::StrFormat("threads must be in [0, 64], got %d", threads);
    return false;
  }
  return true;
}

struct AvEncoder::State {
  VideoContainer container = VideoContainer::kMp4H264;
  int width = 0, height = 0;
  std::string codec;
  int frames = 0;
  bool finished = false;
  MemoryFile file;
  Palette palette;
  AVFormatContext* format = nullptr;
  AVIOContext* io = nullptr;
  AVCodecContext* encoder = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;

  ~State() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&encoder);
    if (format != nullptr) avformat_free_context(format);
    if (io != nullptr) {
      av_freep(&io->buffer);
      avio_context_free(&io);
    }
  }

  // Takes every packet the encoder has ready into the muxer.
  absl::Status Drain() {
    for (;;) {
      const int r = avcodec_receive_packet(encoder, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return absl::OkStatus();
      if (r < 0) return absl::InternalError("video encoder failed: " + AvError(r));
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int w = av_interleaved_write_frame(format, packet);
      av_packet_unref(packet);
      if (w < 0) return absl::InternalError("video muxer failed: " + AvError(w));
    }
  }
};

AvEncoder::AvEncoder(std::unique_ptr<State> state) : state_(std::move(state)) {}
AvEncoder::~AvEncoder() = default;
const std::string& AvEncoder::codec() const { return state_->codec; }
int AvEncoder::frames() const { return state_->frames; }

absl::StatusOr<std::unique_ptr<AvEncoder>> AvEncoder::Open(VideoContainer container, int width, int height,
                                                           double fps, const VideoEncodeOptions& options,
                                                           const Palette* palette) {
  QuietFfmpegOnce();
  if (width < 2 || height < 2 || width > 16384 || height > 16384) {
    return absl::InvalidArgumentError(absl::StrFormat("video size must be in [2, 16384], got %dx%d", width, height));
  }
  if (container == VideoContainer::kMp4H264 && (width % 2 != 0 || height % 2 != 0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("frame size must be even for MP4 (yuv420p), got %dx%d", width, height));
  }
  if (!(fps > 0 && fps <= 240)) {
    return absl::InvalidArgumentError(absl::StrFormat("fps must be in (0, 240], got %g", fps));
  }
  if (std::string error; !options.IsValid(&error)) return absl::InvalidArgumentError(error);
  if (container == VideoContainer::kGif && (palette == nullptr || palette->colors().empty())) {
    return absl::InvalidArgumentError("a GIF needs a palette");
  }

  auto s = std::make_unique<State>();
  s->container = container;
  s->width = width;
  s->height = height;
  const bool gif = container == VideoContainer::kGif;
  if (gif) s->palette = *palette;

  const AVCodec* codec = nullptr;
  if (gif) {
    codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
    s->codec = "gif";
  } else {
    codec = avcodec_find_encoder_by_name("libx264");
    s->codec = "avc1";
    if (codec == nullptr) {
      codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
      s->codec = "mp4v";
    }
  }
  if (codec == nullptr) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "this FFmpeg build has no %s encoder", gif ? "GIF" : "H.264 (libx264) or MPEG-4"));
  }

  if (int r = avformat_alloc_output_context2(&s->format, nullptr, gif ? "gif" : "mp4", nullptr); r < 0) {
    return absl::FailedPreconditionError("no FFmpeg muxer for " + std::string(gif ? "GIF" : "MP4") + ": " +
                                         AvError(r));
  }
  constexpr int kIoBuffer = 1 << 16;
  auto* io_buffer = static_cast<unsigned char*>(av_malloc(kIoBuffer));
  if (io_buffer == nullptr) return absl::ResourceExhaustedError("out of memory for the video buffer");
  s->io = avio_alloc_context(io_buffer, kIoBuffer, 1, &s->file, nullptr, &WritePacket, &Seek);
  if (s->io == nullptr) {
    av_free(io_buffer);
    return absl::ResourceExhaustedError("out of memory for the video buffer");
  }
  s->format->pb = s->io;
  s->format->flags |= AVFMT_FLAG_CUSTOM_IO;

  s->encoder = avcodec_alloc_context3(codec);
  s->frame = av_frame_alloc();
  s->packet = av_packet_alloc();
  if (s->encoder == nullptr || s->frame == nullptr || s->packet == nullptr) {
    return absl::ResourceExhaustedError("out of memory for the video encoder");
  }
  const AVRational rate = av_d2q(fps, 100000);
  s->encoder->width = width;
  s->encoder->height = height;
  s->encoder->framerate = rate;
  s->encoder->time_base = av_inv_q(rate);
  s->encoder->pix_fmt = gif ? AV_PIX_FMT_PAL8 : AV_PIX_FMT_YUV420P;
  s->encoder->thread_count = options.threads;
  if (!gif) {
    s->encoder->color_range = AVCOL_RANGE_MPEG;
    s->encoder->colorspace = AVCOL_SPC_BT470BG;  // what swscale's default BGR -> YUV matrix is
    s->encoder->gop_size = std::max(1, static_cast<int>(fps * 10));
  }
  if (s->format->oformat->flags & AVFMT_GLOBALHEADER) s->encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* codec_options = nullptr;
  if (s->codec == "avc1") {
    av_dict_set(&codec_options, "preset", options.preset.c_str(), 0);
    av_dict_set(&codec_options, "crf", std::to_string(options.crf).c_str(), 0);
  } else if (s->codec == "mp4v") {
    s->encoder->bit_rate = static_cast<int64_t>(width) * height * 4;
  }
  const int opened = avcodec_open2(s->encoder, codec, &codec_options);
  av_dict_free(&codec_options);
  if (opened < 0) {
    return absl::InternalError(absl::StrFormat("could not open the %s encoder at %dx%d, %g fps: %s", s->codec,
                                               width, height, fps, AvError(opened)));
  }
  s->stream = avformat_new_stream(s->format, nullptr);
  if (s->stream == nullptr) return absl::ResourceExhaustedError("out of memory for the video stream");
  s->stream->time_base = s->encoder->time_base;
  s->stream->avg_frame_rate = rate;
  if (int r = avcodec_parameters_from_context(s->stream->codecpar, s->encoder); r < 0) {
    return absl::InternalError("video stream parameters: " + AvError(r));
  }
  if (int r = avformat_write_header(s->format, nullptr); r < 0) {
    return absl::InternalError("video header: " + AvError(r));
  }
  s->frame->format = s->encoder->pix_fmt;
  s->frame->width = width;
  s->frame->height = height;
  if (int r = av_frame_get_buffer(s->frame, 0); r < 0) {
    return absl::ResourceExhaustedError("video frame buffer: " + AvError(r));
  }
  if (!gif) {
    s->sws = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                            nullptr, nullptr, nullptr);
    if (s->sws == nullptr) return absl::InternalError("no swscale conversion from BGR24 to yuv420p");
  }
  return std::unique_ptr<AvEncoder>(new AvEncoder(std::move(s)));
}

absl::Status AvEncoder::Add(const cv::Mat& bgr) {
  State& s = *state_;
  if (s.finished) return absl::FailedPreconditionError("the video is already finished");
  if (bgr.type() != CV_8UC3 || bgr.cols != s.width || bgr.rows != s.height) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frame %d: expected %dx%d 8-bit BGR, got %dx%d with %d channel(s)", s.frames, s.width, s.height, bgr.cols,
        bgr.rows, bgr.channels()));
  }
  // The encoder may still hold a reference to the last frame's buffers.
  if (int r = av_frame_make_writable(s.frame); r < 0) {
    return absl::ResourceExhaustedError("video frame buffer: " + AvError(r));
  }
  if (s.container == VideoContainer::kGif) {
    const cv::Mat index = s.palette.Index(bgr);
    for (int y = 0; y < s.height; ++y) {
      std::memcpy(s.frame->data[0] + static_cast<ptrdiff_t>(y) * s.frame->linesize[0], index.ptr(y),
                  static_cast<size_t>(s.width));
    }
    auto* pal = reinterpret_cast<uint32_t*>(s.frame->data[1]);
    std::fill(pal, pal + 256, 0xFF000000u);
    for (size_t i = 0; i < s.palette.colors().size(); ++i) pal[i] = 0xFF000000u | s.palette.colors()[i];
  } else {
    const uint8_t* src[1] = {bgr.data};
    const int stride[1] = {static_cast<int>(bgr.step[0])};
    sws_scale(s.sws, src, stride, 0, s.height, s.frame->data, s.frame->linesize);
  }
  s.frame->pts = s.frames;
  if (int r = avcodec_send_frame(s.encoder, s.frame); r < 0) {
    return absl::InternalError(absl::StrFormat("frame %d: video encoder refused it: %s", s.frames, AvError(r)));
  }
  ++s.frames;
  return s.Drain();
}

absl::StatusOr<std::string> AvEncoder::Finish() {
  State& s = *state_;
  if (s.finished) return absl::FailedPreconditionError("the video is already finished");
  s.finished = true;
  if (s.frames == 0) return absl::InvalidArgumentError("a video needs at least one frame");
  if (int r = avcodec_send_frame(s.encoder, nullptr); r < 0) {
    return absl::InternalError("video encoder flush: " + AvError(r));
  }
  if (absl::Status d = s.Drain(); !d.ok()) return d;
  if (int r = av_write_trailer(s.format); r < 0) return absl::InternalError("video trailer: " + AvError(r));
  avio_flush(s.io);
  return std::move(s.file.data);
}

}  // namespace toonstyle::raster
