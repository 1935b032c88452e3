#include "services/renderer/render_job.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <mutex>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/raster/video.h"
#include "services/common/convert.h"
#include "services/common/limits.h"
#include "core/deform/character.h"
#include "core/deform/deformer.h"
#include "core/deform/depth_order.h"
#include "core/deform/limb_model.h"
#include "core/raster/frame_prefetch.h"
#include "core/raster/panels.h"

namespace toonstyle::service {
namespace {

absl::Status Cancelled(int frame) {
  return absl::CancelledError(
      absl::StrFormat("render cancelled at frame %d", frame));
}

}  // namespace

absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> CharacterFromRequest(
    const v1::Character& proto) {
  const std::vector<double> rest(proto.rest_points().begin(), proto.rest_points().end());
  absl::StatusOr<deform::Character> c = deform::CharacterFromImages(
      proto.name().empty() ? "character" : proto.name(), proto.texture_png(), proto.mask_png(), rest,
      proto.char_cfg_yaml());
  if (!c.ok()) return absl::InvalidArgumentError(absl::StrCat("character: ", c.status().message()));
  absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(*c);
  if (!d.ok()) return absl::InvalidArgumentError(absl::StrCat("character: ", d.status().message()));
  return std::make_shared<const deform::CharacterDeformer>(*std::move(d));
}

raster::CharacterRenderOptions CharacterOptions(const raster::SkeletonRenderOptions& o) {
  raster::CharacterRenderOptions c;
  c.width = o.width;
  c.height = o.height;
  c.margin = o.margin;
  c.background_color = o.background_color;
  if (!o.background.empty()) {
    if (o.background.channels() == 1) {
      cv::cvtColor(o.background, c.background, cv::COLOR_GRAY2BGR);
    } else {
      c.background = o.background;
    }
  }
  c.for_video = o.for_video;
  return c;
}

absl::StatusOr<cv::Scalar> ParseHexColor(const std::string& text) {
  if (text.empty()) return cv::Scalar(255, 255, 255);
  auto bad = [&] {
    return absl::InvalidArgumentError(absl::StrCat(
        "style.background_color: '", text, "' is not of the form #rrggbb"));
  };
  if (text.size() != 7 || text[0] != '#') return bad();
  int rgb[3];
  for (int i = 0; i < 3; ++i) {
    int v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = static_cast<char>(std::tolower(text[1 + 2 * i + k]));
      int d = 0;
      if (c >= '0' && c <= '9') d = c - '0';
      else if (c >= 'a' && c <= 'f') d = 10 + c - 'a';
      else return bad();
      v = v * 16 + d;
    }
    rgb[i] = v;
  }
  return cv::Scalar(rgb[2], rgb[1], rgb[0]);
}

absl::StatusOr<raster::SkeletonRenderOptions> RenderOptionsFromRequest(
    const v1::RenderRequest& request, const RenderLimits& limits) {
  const auto& style = request.style();
  raster::SkeletonRenderOptions o;
  o.width = style.width() == 0 ? 640 : style.width();
  o.height = style.height() == 0 ? 640 : style.height();
  if (o.width < 16 || o.height < 16 || o.width > kMaxRenderSide ||
      o.height > kMaxRenderSide) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "style.width/height must be in [16, %d], got %d x %d",
        kMaxRenderSide, o.width, o.height));
  }
  if (o.width > limits.max_side || o.height > limits.max_side) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "style.width/height: %d x %d is over this server's limit of %d pixels a side "
        "(--max_side)",
        o.width, o.height, limits.max_side));
  }
  o.stroke_width = style.stroke_width();
  o.joint_radius = style.joint_radius();
  o.draw_trail = style.draw_trail();
  o.margin = style.margin() == 0 ? 0.08 : style.margin();
  auto color = ParseHexColor(style.background_color());
  if (!color.ok()) return color.status();
  o.background_color = *color;
  if (!style.background_png().empty()) {
    const std::string& png = style.background_png();
    if (auto st = CheckEncodedImageSize("style.background_png", png, limits.max_image_side,
                                        "max_image_side");
        !st.ok()) {
      return st;
    }
    std::vector<uchar> buf(png.begin(), png.end());
    o.background = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    if (o.background.empty() || o.background.depth() != CV_8U) {
      return absl::InvalidArgumentError(
          "style.background_png: not a decodable 8-bit PNG/JPEG image");
    }
  }
  const bool mp4 = request.format() == v1::OUTPUT_FORMAT_MP4 ||
                   request.format() == v1::OUTPUT_FORMAT_UNSPECIFIED;
  if (mp4 && (o.width % 2 != 0 || o.height % 2 != 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "style.width/height must be even for MP4 (H.264), got %d x %d",
        o.width, o.height));
  }
  o.for_video = mp4;
  std::string error;
  if (!o.IsValid(&error)) {
    return absl::InvalidArgumentError(absl::StrCat("style: ", error));
  }
  return o;
}

namespace {

// The work a request asks for, from its numbers alone (before any sequence
// is converted or character built): a render that cannot finish is refused
// at once, naming the limit.
absl::Status CheckRenderBudget(const v1::RenderRequest& request,
                               const raster::SkeletonRenderOptions& options,
                               const RenderLimits& limits) {
  const int num_panels = 1 + request.panels_size();
  long long longest = 0, total = 0;
  for (int i = 0; i < num_panels; ++i) {
    const long long n =
        std::max(0, (i == 0 ? request.sequence() : request.panels(i - 1)).num_frames());
    longest = std::max(longest, n);
    total += n;
  }
  // Held frames are drawn too, so the work is longest * panels.
  const long long panel_frames = std::max(longest * num_panels, total);
  if (panel_frames > limits.max_panel_frames) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "sequence.num_frames: %d frames x %d panels = %d panel frames is over this "
        "server's limit of %d (--max_panel_frames)",
        longest, num_panels, panel_frames, limits.max_panel_frames));
  }
  const long long width = static_cast<long long>(options.width) * num_panels;
  const long long height = options.height;
  if (width > limits.max_frame_side || height > limits.max_frame_side) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "style.width: %d panels x %d px = a %d x %d frame, over this server's limit of %d "
        "pixels a side (--max_frame_side)",
        num_panels, options.width, width, height, limits.max_frame_side));
  }
  if (width * height > limits.max_frame_pixels) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "style.width/height: a %d x %d frame (%d panels) has %d pixels, over this server's "
        "limit of %d (--max_frame_mpixels)",
        width, height, num_panels, width * height, limits.max_frame_pixels));
  }
  const double pixels = static_cast<double>(longest) * static_cast<double>(width * height);
  if (pixels > static_cast<double>(limits.max_pixels)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "sequence.num_frames: %d frames of %d x %d pixels = %.3g pixels to draw, over this "
        "server's limit of %.3g (--max_gpixels)",
        longest, width, height, pixels, static_cast<double>(limits.max_pixels)));
  }
  return absl::OkStatus();
}

// Per panel, the drawn character's depth order per frame: the panel's
// sequence depth (SkeletonSequence.depth) and the request's ranges (frame
// numbers of the composed video; a shorter panel holds its last frame, so
// its ranges are cut at its end).
absl::StatusOr<std::vector<std::vector<deform::PartRanks>>> DepthRanksFromRequest(
    const v1::RenderRequest& request, const std::vector<SkeletonSequence>& sequences) {
  int longest = 0;
  for (const auto& s : sequences) longest = std::max(longest, s.num_frames());
  std::vector<deform::DepthOrderRange> ranges;
  for (int r = 0; r < request.depth_order_size(); ++r) {
    const v1::DepthOrderRange& in = request.depth_order(r);
    deform::DepthOrderRange range;
    range.first_frame = in.first_frame();
    range.last_frame = in.last_frame();
    for (const std::string& name : in.back_to_front()) {
      absl::StatusOr<deform::BodyPart> part = deform::ParseBodyPart(name);
      if (!part.ok()) return absl::InvalidArgumentError(absl::StrCat("depth_order[", r, "]: ", part.status().message()));
      range.back_to_front.push_back(*part);
    }
    ranges.push_back(std::move(range));
  }
  // Validated once against the whole video.
  if (absl::Status s = deform::FrameDepthRanks(std::max(1, longest), {}, {}, ranges).status(); !s.ok()) return s;
  std::vector<std::vector<deform::PartRanks>> out;
  bool any = !ranges.empty();
  for (size_t i = 0; i < sequences.size(); ++i) {
    const v1::SkeletonSequence& proto = i == 0 ? request.sequence() : request.panels(static_cast<int>(i) - 1);
    any = any || proto.depth_size() > 0;
  }
  if (!any) return out;
  for (size_t i = 0; i < sequences.size(); ++i) {
    const v1::SkeletonSequence& proto = i == 0 ? request.sequence() : request.panels(static_cast<int>(i) - 1);
    const std::string field = i == 0 ? std::string("sequence") : absl::StrCat("panels[", i - 1, "]");
    const int n = sequences[i].num_frames();
    Eigen::MatrixXd depth;
    if (proto.depth_size() > 0) {
      if (proto.depth_size() != n * kNumJoints) {
        return absl::InvalidArgumentError(absl::StrFormat("%s.depth: expected %d values (%d frames x 17), got %d",
                                                          field, n * kNumJoints, n, proto.depth_size()));
      }
      depth = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          proto.depth().data(), n, kNumJoints);
    }
    std::vector<deform::DepthOrderRange> cut;
    for (deform::DepthOrderRange r : ranges) {
      if (r.first_frame >= n) continue;
      if (r.last_frame < 0 || r.last_frame >= n) r.last_frame = n - 1;
      cut.push_back(std::move(r));
    }
    absl::StatusOr<std::vector<deform::PartRanks>> ranks =
        deform::FrameDepthRanks(n, sequences[i].points, depth, cut);
    if (!ranks.ok()) return absl::Status(ranks.status().code(), absl::StrCat(field, ": ", ranks.status().message()));
    out.push_back(*std::move(ranks));
  }
  return out;
}

// The request's limb bends as omega keys per limb.
absl::StatusOr<deform::LimbOmegaKeys> LimbKeysFromRequest(const v1::RenderRequest& request) {
  deform::LimbOmegaKeys keys;
  for (int i = 0; i < request.limb_bends_size(); ++i) {
    const v1::LimbBendKey& k = request.limb_bends(i);
    const std::string field = absl::StrCat("limb_bends[", i, "]");
    int limb = -1;
    for (int l = 0; l < deform::kNumLimbs; ++l) {
      if (deform::kBodyPartNames[static_cast<int>(deform::kLimbParts[l])] == k.limb()) limb = l;
    }
    if (limb < 0) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".limb: '", k.limb(),
                                                     "' is not a limb (l_upper_arm, l_forearm, r_upper_arm, "
                                                     "r_forearm, l_thigh, l_shin, r_thigh, r_shin)"));
    }
    if (k.frame() < 0) return absl::InvalidArgumentError(absl::StrCat(field, ".frame must be >= 0, got ", k.frame()));
    if (!std::isfinite(k.w1()) || !std::isfinite(k.w2()) || std::abs(k.w1()) > 10 || std::abs(k.w2()) > 10) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": w1 and w2 must be finite and within [-10, 10], got ", k.w1(), ", ", k.w2()));
    }
    if (!keys.keys[limb].emplace(k.frame(), deform::Omega{k.w1(), k.w2()}).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": limb '", k.limb(), "' has two keys at frame ", k.frame()));
    }
  }
  return keys;
}

}  // namespace

absl::Status RunRender(const v1::RenderRequest& request,
                       const RenderLimits& limits, const ChunkSink& sink,
                       const CancelledPredicate& cancelled,
                       const CharacterResolver& resolve_character) {
  if (!v1::OutputFormat_IsValid(request.format())) {
    return absl::InvalidArgumentError(
        absl::StrCat("format: unknown output format ", request.format()));
  }
  const int num_panels = 1 + request.panels_size();
  if (num_panels > limits.max_panels) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "panels: %d panels requested, over this server's limit of %d (--max_panels)",
        num_panels, limits.max_panels));
  }
  auto options = RenderOptionsFromRequest(request, limits);
  if (!options.ok()) return options.status();
  if (absl::Status st = CheckRenderBudget(request, *options, limits); !st.ok()) return st;
  if (!(request.style().scale() >= 0 && request.style().scale() <= 100)) {
    return absl::InvalidArgumentError(
        absl::StrCat("style.scale: output pixels per drawing pixel must be in [0, 100] (0 = fit), got ",
                     request.style().scale()));
  }
  if (request.style().transparent()) {
    if (request.format() != v1::OUTPUT_FORMAT_PNG_SEQUENCE) {
      return absl::InvalidArgumentError("style.transparent: only PNG_SEQUENCE frames carry alpha (not MP4 or GIF)");
    }
    if (request.character_name().empty() && request.character().texture_png().empty()) {
      return absl::InvalidArgumentError("style.transparent: needs a drawn character (skeletons draw on a background)");
    }
  }

  std::vector<SkeletonSequence> sequences;
  for (int i = 0; i < num_panels; ++i) {
    const auto& proto = i == 0 ? request.sequence() : request.panels(i - 1);
    const std::string field =
        i == 0 ? std::string("sequence") : absl::StrCat("panels[", i - 1, "]");
    auto seq = FromProto(proto, field);
    if (!seq.ok()) return seq.status();
    sequences.push_back(std::move(*seq));
  }
  std::vector<std::string> titles(request.titles().begin(),
                                  request.titles().end());
  absl::StatusOr<raster::PanelComposer> composer = absl::UnknownError("");
  if (!request.character_name().empty() && request.has_character()) {
    return absl::InvalidArgumentError(
        "character and character_name are both set: send the character or its stored name");
  }
  if (!request.character_name().empty()) {
    absl::Status st = CheckName("character_name", "character name", request.character_name());
    if (!st.ok()) return st;
  }
  if (!request.character_name().empty() && !resolve_character) {
    return absl::FailedPreconditionError("character_name: this renderer has no character store");
  }
  if (!request.character_name().empty() || !request.character().texture_png().empty()) {
    // The drawn character does every panel's motion (issue 8): sent, or
    // stored and resolved (cached) by name.
    for (auto [field, bytes] : {std::pair{"character.texture_png", &request.character().texture_png()},
                                std::pair{"character.mask_png", &request.character().mask_png()}}) {
      if (auto st = CheckEncodedImageSize(field, *bytes, limits.max_image_side, "max_image_side");
          !st.ok()) {
        return st;
      }
    }
    absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> deformer =
        request.character_name().empty() ? CharacterFromRequest(request.character())
                                         : resolve_character(request.character_name());
    if (!deformer.ok()) return deformer.status();
    auto depth_ranks = DepthRanksFromRequest(request, sequences);
    if (!depth_ranks.ok()) return depth_ranks.status();
    raster::CharacterRenderOptions character_options = CharacterOptions(*options);
    character_options.transparent = request.style().transparent();
    character_options.shared_scale = request.style().scale();
    auto keys = LimbKeysFromRequest(request);
    if (!keys.ok()) return keys.status();
    character_options.limb_keys = *std::move(keys);
    composer = raster::PanelComposer::Characters(*deformer, sequences, character_options, titles, *depth_ranks);
  } else {
    std::vector<std::string> labels;
    if (!request.character().name().empty()) {
      labels.push_back(request.character().name());
    }
    if (request.limb_bends_size() > 0) {
      return absl::InvalidArgumentError("limb_bends: only a drawn character has limbs to bend (no character given)");
    }
    if (request.depth_order_size() > 0) {
      return absl::InvalidArgumentError("depth_order: only a drawn character has parts to order (no character given)");
    }
    composer = raster::PanelComposer::Skeletons(sequences, *options, titles, labels);
  }
  if (!composer.ok()) return composer.status();
  if (!(request.fps() >= 0)) {  // NaN too: 0 means the sequence's rate
    return absl::InvalidArgumentError(
        absl::StrCat("fps: must be >= 0 (0 = the sequence's), got ", request.fps()));
  }
  const double fps = request.fps() > 0 ? request.fps() : sequences[0].fps;
  if (auto st = raster::ValidateFps(fps); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("fps: ", st.message()));
  }
  const int total = composer->num_frames();

  if (request.format() == v1::OUTPUT_FORMAT_PNG_SEQUENCE) {
    for (int f = 0; f < total; ++f) {
      if (cancelled && cancelled()) return Cancelled(f);
      absl::StatusOr<cv::Mat> frame = composer->ComposeFrame(f);
      if (!frame.ok()) return frame.status();
      auto png = raster::EncodePng(*frame);
      if (!png.ok()) return png.status();
      v1::RenderChunk chunk;
      chunk.set_frames_done(f + 1);
      chunk.set_frames_total(total);
      chunk.set_frame_index(f);
      chunk.set_mime_type("image/png");
      chunk.set_data(std::move(*png));
      if (!sink(chunk)) return Cancelled(f);
    }
    return absl::OkStatus();
  }

  const bool gif = request.format() == v1::OUTPUT_FORMAT_GIF;
  const std::string mime = gif ? "image/gif" : "video/mp4";
  bool sink_gone = false;
  auto progress = [&](int done, int all) {
    if (cancelled && cancelled()) return false;
    if (done % std::max(1, limits.progress_every) != 0 && done != all) {
      return true;
    }
    v1::RenderChunk chunk;
    chunk.set_frames_done(done);
    chunk.set_frames_total(all);
    chunk.set_mime_type(mime);
    if (!sink(chunk)) {
      sink_gone = true;
      return false;
    }
    return true;
  };
  // Frames are drawn on a worker while the encoder takes them in order, so
  // drawing overlaps encoding (the frames are independent).
  absl::Status frame_error;
  std::mutex error_mu;
  auto draw = [&](int f) {
    absl::StatusOr<cv::Mat> frame = composer->ComposeFrame(f);
    if (frame.ok()) return *std::move(frame);
    std::lock_guard<std::mutex> lock(error_mu);
    if (frame_error.ok()) frame_error = frame.status();
    return cv::Mat();  // the encoder stops at an empty frame
  };
  raster::FramePrefetcher frames(total, draw, std::clamp(limits.draw_workers, 1, 8), /*depth=*/8);
  auto in_order = [&](int f) { return frames.Get(f); };
  // GIF: the palette's sample frames are drawn directly (out of order).
  auto mp4 = gif ? raster::EncodeGif(total, in_order, fps, progress, /*palette_samples=*/8, draw)
                 : raster::EncodeMp4(total, in_order, fps, progress);
  {
    std::lock_guard<std::mutex> lock(error_mu);
    if (!frame_error.ok()) return frame_error;
  }
  if (!mp4.ok()) {
    if (sink_gone || (cancelled && cancelled())) {
      return absl::CancelledError("render cancelled by the client");
    }
    return mp4.status();
  }
  const std::string& bytes = *mp4;
  const size_t piece = static_cast<size_t>(
      std::clamp(limits.chunk_bytes, 1, 1 << 20));
  for (size_t off = 0; off < bytes.size(); off += piece) {
    if (cancelled && cancelled()) return Cancelled(total);
    v1::RenderChunk chunk;
    chunk.set_frames_done(total);
    chunk.set_frames_total(total);
    chunk.set_mime_type(mime);
    chunk.set_data(bytes.substr(off, piece));
    if (!sink(chunk)) return absl::CancelledError("client went away");
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::service
