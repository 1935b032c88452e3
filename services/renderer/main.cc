// toonstyle-renderer: serves toonstyle.v1.Renderer (default port 50053).
// main only parses flags into options, opens the character store and calls
// RunServer.
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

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
         "                         (env TOONSTYLE_DATA_DIR; default ./toonstyle-data)\n";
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
  RendererService service(RenderLimits{}, logger, characters->get());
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
