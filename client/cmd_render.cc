// `toonstyle render`: skeleton video (MP4) or PNG frames of one or more
// sequences side by side, through the renderer service.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/numbers.h"
#include "client/commands.h"
#include "client/render_output.h"

namespace toonstyle::cli {
namespace {

constexpr char kRenderUsage[] =
    "usage: toonstyle render FILE [MORE ...] -o OUT.mp4|OUT.gif|OUT_DIR/\n"
    "Draws the first sequence, and each further one as a panel to its right.\n"
    "FILE: a sequence (.json, .csv) or a motion capture (.bvh, imported\n"
    "through the extractor with its depth, so a drawn character's parts\n"
    "overlap in the motion's depth order).\n"
    "  --format mp4|gif|png  default: png if OUT ends with '/' or is a\n"
    "                        directory, gif if it ends with .gif, else mp4\n"
    "  --transparent         png with a drawn character: RGBA frames, no\n"
    "                        background\n"
    "  --depth F:L:P1,P2,..  drawn character: over frames F..L (L = end for the\n"
    "                        last) draw parts P1, P2, ... back to front\n"
    "                        (torso head l_upper_arm l_forearm r_upper_arm\n"
    "                        r_forearm l_thigh l_shin r_thigh r_shin);\n"
    "                        repeatable, a later one wins where they overlap\n"
    "  --azimuth A --elevation E  camera for .bvh files (degrees, default 0)\n"
    "  --bend F:LIMB:W1,W2   drawn character: limb LIMB (l_upper_arm ... r_shin)\n"
    "                        bent as omega (W1, W2) at frame F (Eq. 10; 0.5,0 =\n"
    "                        straight); keys interpolate, one key holds\n"
    "                        for the clip; repeatable\n"
    "  --scale S             drawn character: output pixels per drawing pixel\n"
    "                        (default: fit the clip into the frame)\n"
    "  --width W --height H  panel size in pixels (default 640 x 640)\n"
    "  --title T             panel title, repeatable (one per file, in order)\n"
    "  --character DIR       draw this character doing every sequence instead of\n"
    "                        skeletons: an AnimatedDrawings character folder\n"
    "                        (texture.png, mask.png, char_cfg.yaml)\n"
    "  --character-name N    the character's name (with --character), or a\n"
    "                        label on the first skeleton panel\n"
    "  --stored N            draw the character stored in the renderer as N\n"
    "                        (`toonstyle character put N DIR`) instead of\n"
    "                        sending one; not with --character\n"
    "  --fps F               frame rate (default: the first sequence's)\n";

}  // namespace

absl::StatusOr<v1::DepthOrderRange> ParseDepthRange(const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, ':');
  auto bad = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat("--depth '", text, "': ", why,
                                                   " (expected FIRST:LAST:part,part,... e.g. 0:end:r_forearm,torso)"));
  };
  if (parts.size() != 3) return bad("needs three fields separated by ':'");
  v1::DepthOrderRange range;
  int first = 0, last = 0;
  if (!absl::SimpleAtoi(parts[0], &first)) return bad("FIRST is not a frame number");
  if (parts[1] == "end") {
    last = -1;
  } else if (!absl::SimpleAtoi(parts[1], &last)) {
    return bad("LAST is not a frame number or 'end'");
  }
  range.set_first_frame(first);
  range.set_last_frame(last);
  for (absl::string_view p : absl::StrSplit(parts[2], ',', absl::SkipEmpty())) {
    range.add_back_to_front(std::string(p));
  }
  if (range.back_to_front_size() < 2) return bad("list two or more parts");
  return range;  // part names are checked by the renderer
}

absl::StatusOr<v1::LimbBendKey> ParseBendKey(const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, ':');
  auto bad = [&](const std::string& why) {
    return absl::InvalidArgumentError(
        absl::StrCat("--bend '", text, "': ", why, " (expected FRAME:LIMB:W1,W2 e.g. 0:r_forearm:0.5,0.2)"));
  };
  if (parts.size() != 3) return bad("needs three fields separated by ':'");
  v1::LimbBendKey key;
  int frame = 0;
  if (!absl::SimpleAtoi(parts[0], &frame)) return bad("FRAME is not a frame number");
  const std::vector<std::string> w = absl::StrSplit(parts[2], ',');
  double w1 = 0, w2 = 0;
  if (w.size() != 2 || !absl::SimpleAtod(w[0], &w1) || !absl::SimpleAtod(w[1], &w2)) return bad("W1,W2 are not two numbers");
  key.set_frame(frame);
  key.set_limb(parts[1]);
  key.set_w1(w1);
  key.set_w2(w2);
  return key;  // the limb name and ranges are checked by the renderer
}

absl::Status LoadCharacterFolder(const std::string& dir, v1::Character* out) {
  struct File {
    const char* name;
    std::string* field;
  } files[] = {{"texture.png", out->mutable_texture_png()},
               {"mask.png", out->mutable_mask_png()},
               {"char_cfg.yaml", out->mutable_char_cfg_yaml()}};
  for (const File& f : files) {
    auto bytes = ReadFileBytes((std::filesystem::path(dir) / f.name).string());
    if (!bytes.ok()) {
      return absl::Status(bytes.status().code(),
                          absl::StrCat("character folder '", dir, "': ", bytes.status().message()));
    }
    *f.field = std::move(*bytes);
  }
  if (out->name().empty()) out->set_name(std::filesystem::path(dir).filename().string());
  return absl::OkStatus();
}

absl::StatusOr<RenderSummary> RenderToPath(RendererClient& renderer,
                                           const v1::RenderRequest& request,
                                           const std::string& out, bool quiet) {
  const bool png = request.format() == v1::OUTPUT_FORMAT_PNG_SEQUENCE;
  RenderSummary summary;
  std::string video;
  absl::Status write_error;
  if (png) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) {
      return absl::PermissionDeniedError(
          absl::StrCat("cannot create directory '", out, "'"));
    }
  }
  auto st = renderer.Render(request, [&](const v1::RenderChunk& c) {
    summary.frames = c.frames_total();
    if (!quiet && c.frames_total() > 0) {
      static const bool tty = ::isatty(STDERR_FILENO) != 0;
      if (tty) {
        std::fprintf(stderr, "\rrendering %d/%d", c.frames_done(), c.frames_total());
      } else if (c.frames_done() == c.frames_total() && c.data().empty()) {
        std::fprintf(stderr, "rendered %d frames\n", c.frames_total());
      }
    }
    if (png) {
      if (c.data().empty()) return true;
      const std::string path = (std::filesystem::path(out) /
                                absl::StrFormat("frame_%05d.png", c.frame_index()))
                                   .string();
      write_error = WriteFileBytes(path, c.data());
      summary.bytes += static_cast<long long>(c.data().size());
      ++summary.files;
      return write_error.ok();
    }
    video += c.data();
    return true;
  });
  if (!quiet && ::isatty(STDERR_FILENO)) std::fprintf(stderr, "\n");
  if (!write_error.ok()) return write_error;
  if (!st.ok()) return st;
  if (!png) {
    if (video.empty()) return absl::DataLossError("the renderer sent no video");
    if (auto w = WriteFileBytes(out, video); !w.ok()) return w;
    summary.bytes = static_cast<long long>(video.size());
    summary.files = 1;
  }
  return summary;
}

int RunRender(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"out", "format", "width", "height", "title",
                      "character", "character-name", "stored", "fps",
                      "depth", "azimuth", "elevation", "scale", "bend"};
  spec.bool_flags = {"transparent"};
  int code = 0;
  auto args = ParseOrExit("render", raw, spec, kRenderUsage, &code);
  if (!args) return code;
  const auto& files = args->positional();
  if (files.empty() || !args->Get("out")) {
    return UsageError("render", absl::InvalidArgumentError(
                                    "needs at least one FILE and -o OUT"),
                      kRenderUsage);
  }
  const std::string out = *args->Get("out");
  std::string format = args->GetOr("format", "");
  if (format.empty()) {
    const std::string ext = std::filesystem::path(out).extension().string();
    format = (out.back() == '/' || std::filesystem::is_directory(out)) ? "png"
             : ext == ".gif" || ext == ".GIF"                         ? "gif"
                                                                      : "mp4";
  }
  if (format != "mp4" && format != "png" && format != "gif") {
    return UsageError("render", absl::InvalidArgumentError(
                                    "--format: mp4, gif or png, got '" + format + "'"),
                      kRenderUsage);
  }
  auto width = args->GetInt("width", 0);
  auto height = args->GetInt("height", 0);
  auto fps = args->GetDouble("fps", 0);
  for (const absl::Status& s : {width.status(), height.status(), fps.status()}) {
    if (!s.ok()) return UsageError("render", s, kRenderUsage);
  }
  auto scale = args->GetDouble("scale", 0);
  if (!scale.ok()) return UsageError("render", scale.status(), kRenderUsage);
  auto azimuth = args->GetDouble("azimuth", 0);
  auto elevation = args->GetDouble("elevation", 0);
  for (const absl::Status& s : {azimuth.status(), elevation.status()}) {
    if (!s.ok()) return UsageError("render", s, kRenderUsage);
  }
  v1::RenderRequest request;
  for (const std::string& spec_text : args->GetAll("depth")) {
    auto range = ParseDepthRange(spec_text);
    if (!range.ok()) return UsageError("render", range.status(), kRenderUsage);
    *request.add_depth_order() = *std::move(range);
  }
  for (const std::string& text : args->GetAll("bend")) {
    auto key = ParseBendKey(text);
    if (!key.ok()) return UsageError("render", key.status(), kRenderUsage);
    *request.add_limb_bends() = *std::move(key);
  }
  for (size_t i = 0; i < files.size(); ++i) {
    absl::StatusOr<v1::SkeletonSequence> seq;
    std::string ext = std::filesystem::path(files[i]).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".bvh") {
      ExtractorClient extractor(ep.extractor, ep.timeout_s, ep.security);
      ImportFlags flags;
      flags.format = v1::MOTION_FORMAT_BVH;
      flags.azimuth_deg = *azimuth;
      flags.elevation_deg = *elevation;
      auto imported = ImportFile(extractor, files[i], flags);
      if (!imported.ok()) return Fail("render", imported.status());
      seq = std::move(*imported->mutable_sequence());
    } else {
      seq = LoadSequenceProto(files[i]);
    }
    if (!seq.ok()) return Fail("render", seq.status());
    if (i == 0) {
      *request.mutable_sequence() = std::move(*seq);
    } else {
      *request.add_panels() = std::move(*seq);
    }
  }
  for (const auto& t : args->GetAll("title")) request.add_titles(t);
  if (auto n = args->Get("character-name")) request.mutable_character()->set_name(*n);
  if (auto stored = args->Get("stored")) {
    if (args->Get("character") || args->Get("character-name")) {
      return UsageError("render", absl::InvalidArgumentError(
                                      "--stored (a stored character) cannot be combined "
                                      "with --character or --character-name"),
                        kRenderUsage);
    }
    request.set_character_name(*stored);
  }
  if (auto dir = args->Get("character")) {
    auto st = LoadCharacterFolder(*dir, request.mutable_character());
    if (!st.ok()) return Fail("render", st);
  }
  request.mutable_style()->set_width(static_cast<int>(*width));
  request.mutable_style()->set_height(static_cast<int>(*height));
  request.set_fps(*fps);
  request.set_format(format == "png"   ? v1::OUTPUT_FORMAT_PNG_SEQUENCE
                     : format == "gif" ? v1::OUTPUT_FORMAT_GIF
                                       : v1::OUTPUT_FORMAT_MP4);
  request.mutable_style()->set_transparent(args->Has("transparent"));
  request.mutable_style()->set_scale(*scale);
  RendererClient renderer(ep.renderer, ep.timeout_s, ep.security);
  auto summary = RenderToPath(renderer, request, out);
  if (!summary.ok()) return Fail("render", summary.status());
  std::cout << "wrote " << out << ": " << summary->frames << " frames, "
            << summary->files << " file(s), " << summary->bytes << " bytes\n";
  return 0;
}

}  // namespace toonstyle::cli
