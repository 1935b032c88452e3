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

// Takes `--name=value` / `--name value` out of args (the rest are common).
bool TakeFlag(std::vector<std::string>& args, const std::string& name, std::string* value) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--" + name + "=", 0) == 0) {
      *value = a.substr(name.size() + 3);
      args.erase(args.begin() + static_cast<long>(i));
      return true;
    }
    if (a == "--" + name && i + 1 < args.size()) {
      *value = args[i + 1];
      args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
      return true;
    }
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  std::vector<std::string> args(argv + 1, argv + argc);
  std::filesystem::path data_dir = "toonstyle-data";  // as toonstyle-model's
  if (const char* env = std::getenv("TOONSTYLE_DATA_DIR"); env && *env) data_dir = env;
  std::string value;
  if (TakeFlag(args, "data_dir", &value)) {
    if (value.empty()) {
      std::cerr << "toonstyle-renderer: --data_dir: empty path\n\n" << Usage();
      return 2;
    }
    data_dir = value;
  }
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
