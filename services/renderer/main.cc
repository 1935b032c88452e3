// toonstyle-renderer: serves toonstyle.v1.Renderer (default port 50053).
// main only parses flags into options, opens the character store and calls
// RunServer.
#include <spdlog/spdlog.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "services/common/limits.h"
#include "services/common/server.h"
#include "services/common/server_options.h"
#include "services/renderer/character_library.h"
#include "services/renderer/renderer_service.h"

namespace {

constexpr int kDefaultPort = 50053;

std::string Usage() {
  return toonstyle::service::ServerUsage("toonstyle-renderer", "renderer", kDefaultPort) +
         "\nRenderer flags:\n"
         "  --data_dir=DIR         stored characters live in DIR/characters\n"
         "                         (env TOONSTYLE_DATA_DIR; default ./toonstyle-data)\n"
         "Per-request limits (over one: RESOURCE_EXHAUSTED naming the flag):\n"
         "  --max_side=N           panel width/height in pixels (default 4096)\n"
         "  --max_image_side=N     side of a background or character image sent in\n"
         "                         (default 8192)\n"
         "  --max_panels=N         panels in one render (default 8)\n"
         "  --max_panel_frames=N   longest panel's frames x panels (default 100000)\n"
         "  --max_frame_side=N     composed frame (panels side by side) width/height\n"
         "                         (default 16384)\n"
         "  --max_frame_mpixels=N  composed frame pixels, units of 2^20 (default 16)\n"
         "  --max_gpixels=N        frames x composed frame pixels, units of 10^9\n"
         "                         (default 40)\n"
         "  --max_renders=N        renders at once; one more is refused (default 4)\n";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  std::vector<std::string> args(argv + 1, argv + argc);
  absl::StatusOr<std::string> dir = TakeDataDir(args);  // as toonstyle-model's
  if (!dir.ok()) {
    std::cerr << "toonstyle-renderer: " << dir.status().message() << "\n\n" << Usage();
    return 2;
  }
  const std::filesystem::path data_dir = *dir;
  RenderLimits limits;
  int64_t frame_mpixels = limits.max_frame_pixels >> 20;
  int64_t gpixels = limits.max_pixels / 1'000'000'000;
  int64_t panel_frames = limits.max_panel_frames;
  for (absl::Status st :
       {TakeLimitFlag(args, "max_side", 16, kMaxRenderSide, &limits.max_side),
        TakeLimitFlag(args, "max_image_side", 16, 1 << 16, &limits.max_image_side),
        TakeLimitFlag(args, "max_panels", 1, 64, &limits.max_panels),
        TakeLimitFlag(args, "max_panel_frames", int64_t{1}, int64_t{1} << 40, &panel_frames),
        TakeLimitFlag(args, "max_frame_side", 16, kMaxRenderSide, &limits.max_frame_side),
        TakeLimitFlag(args, "max_frame_mpixels", int64_t{1}, int64_t{256}, &frame_mpixels),
        TakeLimitFlag(args, "max_gpixels", int64_t{1}, int64_t{1} << 20, &gpixels),
        TakeLimitFlag(args, "max_renders", 1, 1024, &limits.max_renders)}) {
    if (!st.ok()) {
      std::cerr << "toonstyle-renderer: " << st.message() << "\n\n" << Usage();
      return 2;
    }
  }
  limits.max_frame_pixels = frame_mpixels << 20;
  limits.max_pixels = gpixels * 1'000'000'000;
  limits.max_panel_frames = panel_frames;
  auto parsed = ParseServerFlags("renderer", kDefaultPort, args);
  if (!parsed.ok()) {
    std::cerr << "toonstyle-renderer: " << parsed.status().message() << "\n\n" << Usage();
    return 2;
  }
  if (parsed->show_help) {
    std::cout << Usage();
    return 0;
  }
  auto logger = MakeServiceLogger("renderer", parsed->options.log_level);
  CharacterLibraryOptions library_options;
  library_options.root = data_dir / "characters";
  auto characters = CharacterLibrary::Open(library_options);
  if (!characters.ok()) {
    logger->error("event=failed message=\"{}\"", std::string(characters.status().message()));
    return 1;
  }
  logger->info("event=data_dir path={}", library_options.root.string());
  RendererService service(limits, logger, characters->get());
  const auto status = RunServer(
      parsed->options,
      {{&service, toonstyle::v1::Renderer::service_full_name()}}, logger,
      "renderer");
  if (!status.ok()) {
    logger->error("event=failed message=\"{}\"", std::string(status.message()));
    return 1;
  }
  return 0;
}
