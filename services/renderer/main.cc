// toonstyle-renderer: serves toonstyle.v1.Renderer (default port 50053).
// main only parses flags into ServerOptions and calls RunServer.
#include <spdlog/spdlog.h>

#include <iostream>
#include <string>
#include <vector>

#include "services/common/server.h"
#include "services/common/server_options.h"
#include "services/renderer/renderer_service.h"

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  constexpr int kDefaultPort = 50053;
  const std::vector<std::string> args(argv + 1, argv + argc);
  auto parsed = ParseServerFlags("renderer", kDefaultPort, args);
  if (!parsed.ok()) {
    std::cerr << "toonstyle-renderer: " << parsed.status().message() << "\n\n"
              << ServerUsage("toonstyle-renderer", "renderer", kDefaultPort);
    return 2;
  }
  if (parsed->show_help) {
    std::cout << ServerUsage("toonstyle-renderer", "renderer", kDefaultPort);
    return 0;
  }
  auto logger = MakeServiceLogger("renderer", parsed->options.log_level);
  RendererService service(RenderLimits{}, logger);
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
