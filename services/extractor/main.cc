// toonstyle-extractor: serves toonstyle.v1.Extractor (default port 50051).
// main only parses flags into ServerOptions and calls RunServer.
#include <spdlog/spdlog.h>

#include <iostream>
#include <string>
#include <vector>

#include "services/common/server.h"
#include "services/common/server_options.h"
#include "services/extractor/extractor_service.h"

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  constexpr int kDefaultPort = 50051;
  const std::vector<std::string> args(argv + 1, argv + argc);
  auto parsed = ParseServerFlags("extractor", kDefaultPort, args);
  if (!parsed.ok()) {
    std::cerr << "toonstyle-extractor: " << parsed.status().message() << "\n\n"
              << ServerUsage("toonstyle-extractor", "extractor", kDefaultPort);
    return 2;
  }
  if (parsed->show_help) {
    std::cout << ServerUsage("toonstyle-extractor", "extractor", kDefaultPort);
    return 0;
  }
  auto logger = MakeServiceLogger("extractor", parsed->options.log_level);
  ExtractorService service(ClipLimits{}, logger);
  const auto status = RunServer(
      parsed->options,
      {{&service, toonstyle::v1::Extractor::service_full_name()}}, logger,
      "extractor");
  if (!status.ok()) {
    logger->error("event=failed message=\"{}\"", std::string(status.message()));
    return 1;
  }
  return 0;
}
