// `toonstyle render`: skeleton video (MP4) or PNG frames of one or more
// sequences side by side, through the renderer service.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/render_output.h"

namespace toonstyle::cli {
namespace {

constexpr char kRenderUsage[] =
    "usage: toonstyle render FILE.json [MORE.json ...] -o OUT.mp4|OUT_DIR/\n"
    "Draws the first sequence, and each further one as a panel to its right.\n"
    "  --format mp4|png      default: png if OUT ends with '/' or is a\n"
    "                        directory, else mp4\n"
    "  --width W --height H  panel size in pixels (default 640 x 640)\n"
    "  --title T             panel title, repeatable (one per file, in order)\n"
    "  --character DIR       draw this character doing every sequence instead of\n"
    "                        skeletons: an AnimatedDrawings character folder\n"
    "                        (texture.png, mask.png, char_cfg.yaml)\n"
    "  --character-name N    the character's name (with --character), or a\n"
    "                        label on the first skeleton panel\n"
    "  --character_name N    draw the character stored in the renderer as N\n"
    "                        (`toonstyle character put N DIR`) instead of\n"
    "                        sending one; not with --character\n"
    "  --fps F               frame rate (default: the first sequence's)\n";

}  // namespace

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
                      "character", "character-name", "character_name", "fps"};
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
    format = (out.back() == '/' || std::filesystem::is_directory(out)) ? "png"
                                                                        : "mp4";
  }
  if (format != "mp4" && format != "png") {
    return UsageError("render", absl::InvalidArgumentError(
                                    "--format: mp4 or png, got '" + format + "'"),
                      kRenderUsage);
  }
  auto width = args->GetInt("width", 0);
  auto height = args->GetInt("height", 0);
  auto fps = args->GetDouble("fps", 0);
  for (const absl::Status& s : {width.status(), height.status(), fps.status()}) {
    if (!s.ok()) return UsageError("render", s, kRenderUsage);
  }
  v1::RenderRequest request;
  for (size_t i = 0; i < files.size(); ++i) {
    auto seq = LoadSequenceProto(files[i]);
    if (!seq.ok()) return Fail("render", seq.status());
    if (i == 0) {
      *request.mutable_sequence() = std::move(*seq);
    } else {
      *request.add_panels() = std::move(*seq);
    }
  }
  for (const auto& t : args->GetAll("title")) request.add_titles(t);
  if (auto n = args->Get("character-name")) request.mutable_character()->set_name(*n);
  if (auto stored = args->Get("character_name")) {
    if (args->Get("character") || args->Get("character-name")) {
      return UsageError("render", absl::InvalidArgumentError(
                                      "--character_name (a stored character) cannot be combined "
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
  request.set_format(format == "png" ? v1::OUTPUT_FORMAT_PNG_SEQUENCE
                                     : v1::OUTPUT_FORMAT_MP4);
  RendererClient renderer(ep.renderer, ep.timeout_s);
  auto summary = RenderToPath(renderer, request, out);
  if (!summary.ok()) return Fail("render", summary.status());
  std::cout << "wrote " << out << ": " << summary->frames << " frames, "
            << summary->files << " file(s), " << summary->bytes << " bytes\n";
  return 0;
}

}  // namespace toonstyle::cli
