// One Render call without gRPC: validate the request, draw the panels,
// encode, and hand RenderChunk messages to a sink.
//
// MP4 and GIF: frames are drawn on a worker a few frames ahead of the
// encoder (raster::FramePrefetcher); every `progress_every` frames a progress
// chunk (frames_done / frames_total, no data) goes out, then the file
// follows in chunks of at most `chunk_bytes` (mime video/mp4 or image/gif).
// PNG_SEQUENCE: one chunk per frame carrying that frame's PNG and its index
// (RGBA with style.transparent and a drawn character).
//
// Drawn characters: overlapping parts in the depth order of
// deform/depth_order.h, from each sequence's depth (SkeletonSequence.depth)
// and the request's depth_order ranges.
//
// Limits guard the server and are checked from the request's numbers before
// any sequence is converted or character built: width/height outside
// [16, kMaxRenderSide] is InvalidArgument; over `max_side`, more than
// `max_panels` panels, frames * panels over `max_panel_frames`, a composed
// frame (panels side by side) wider or taller than `max_frame_side` or of
// more than `max_frame_pixels`, and frames * composed pixels over
// `max_pixels` are ResourceExhausted naming the limit's flag.
//
// Thread-safety: RunRender shares no state; calls may run concurrently.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/deform/deformer.h"
#include "core/raster/character_renderer.h"
#include "core/raster/skeleton_renderer.h"
#include "toonstyle/v1/renderer.pb.h"

namespace toonstyle::service {

// The encoders' largest side (core/raster/av_encoder.h): the hard range.
inline constexpr int kMaxRenderSide = 16384;

struct RenderLimits {
  // Largest panel width or height, pixels (--max_side).
  int max_side = 4096;
  // Largest side of an image sent in (style.background_png, a character's
  // texture and mask), read from its header before decoding (--max_image_side).
  int max_image_side = 8192;
  // Most panels in one request (sequence + panels) (--max_panels).
  int max_panels = 8;
  // Most frames * panels one request may draw (--max_panel_frames).
  long long max_panel_frames = 100'000;
  // Largest composed frame side, panels side by side (--max_frame_side).
  int max_frame_side = kMaxRenderSide;
  // Most pixels of one composed frame (--max_frame_mpixels, units of 2^20;
  // 16 = 4096 x 4096: with the frames drawn ahead of the encoder ~0.5 GB).
  long long max_frame_pixels = 4096LL * 4096;
  // Most pixels drawn by one request, frames x composed frame pixels
  // (--max_gpixels, units of 10^9; 40 = 97,000 frames at the default
  // 640 x 640, 19,000 at 1920 x 1080).
  long long max_pixels = 40'000'000'000LL;
  // Largest piece of an MP4 in one message, bytes (<= 1 MiB).
  int chunk_bytes = 1 << 20;
  // A progress message every this many frames while encoding an MP4.
  int progress_every = 1;
  // Threads drawing MP4/GIF frames ahead of the encoder (1..8).
  int draw_workers = 2;
  // Renders running at once in one server (RendererService; --max_renders);
  // one more is ResourceExhausted at once rather than queued.
  int max_renders = 4;
};

// Writes one message; false when the client is gone (stops the render).
using ChunkSink = std::function<bool(const v1::RenderChunk&)>;
// True once the call should stop (client cancelled, deadline passed).
using CancelledPredicate = std::function<bool()>;

// "#rrggbb" -> BGR; InvalidArgument naming the field otherwise. Empty = white.
absl::StatusOr<cv::Scalar> ParseHexColor(const std::string& text);

// Request -> renderer options (sizes, stroke, margin, background image and
// color), validated with SkeletonRenderOptions::IsValid.
absl::StatusOr<raster::SkeletonRenderOptions> RenderOptionsFromRequest(
    const v1::RenderRequest& request, const RenderLimits& limits);

// The request's drawn character (texture + mask + rest points or a
// char_cfg.yaml), meshed and factorized; InvalidArgument naming what is
// wrong.
absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> CharacterFromRequest(
    const v1::Character& character);

// The character renderer's options from the skeleton ones (size, margin,
// background, video).
raster::CharacterRenderOptions CharacterOptions(const raster::SkeletonRenderOptions& options);

// A stored character by name, built (CharacterLibrary::Resolve); NotFound
// for an unknown name.
using CharacterResolver =
    std::function<absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>>(
        const std::string& name)>;

// Runs the whole request; OK once every chunk went out. With a character
// (texture_png set) or a character_name (looked up with
// `resolve_character`; FailedPrecondition when it is null) every panel is
// the drawn character doing its sequence; otherwise skeletons. Both
// character and character_name set is InvalidArgument.
absl::Status RunRender(const v1::RenderRequest& request,
                       const RenderLimits& limits, const ChunkSink& sink,
                       const CancelledPredicate& cancelled,
                       const CharacterResolver& resolve_character = nullptr);

}  // namespace toonstyle::service
