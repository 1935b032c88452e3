// toonstyle-extractor: serves toonstyle.v1.Extractor (default port 50051).
// main only parses flags into ServerOptions and calls RunServer.
#include <spdlog/spdlog.h>

#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "core/io/bvh.h"
#include "core/skeleton/sequence.h"
#include "services/common/limits.h"
#include "services/common/server.h"
#include "services/common/server_options.h"
#include "services/extractor/extractor_service.h"

namespace {

constexpr int kDefaultPort = 50051;

std::string Usage() {
  return toonstyle::service::ServerUsage("toonstyle-extractor", "extractor", kDefaultPort) +
         "\nPer-request limits (over one: RESOURCE_EXHAUSTED naming the flag):\n"
         "  --max_frames=N         frames of an imported motion or an uploaded clip\n"
         "                         (default 100000)\n"
         "  --max_side=N           clip frame width/height in pixels (default 8192)\n"
         "  --max_upload_mb=N      bytes one ExtractClip may upload, MiB (default 1024)\n"
         "  --max_import_mb=N      bytes of one ImportMotion file, MiB (default 64)\n"
         "  --max_bvh_joints=N     joints of a BVH hierarchy (default 500)\n";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  std::vector<std::string> args(argv + 1, argv + argc);
  ClipLimits clip_limits;
  ImportLimits import_limits;
  int64_t upload_mb = clip_limits.max_upload_bytes >> 20;
  int64_t import_mb = import_limits.max_bytes >> 20;
  for (absl::Status st :
       {TakeLimitFlag(args, "max_frames", 1, toonstyle::kMaxSequenceFrames, &clip_limits.max_frames),
        TakeLimitFlag(args, "max_side", 16, 1 << 16, &clip_limits.max_side),
        TakeLimitFlag(args, "max_upload_mb", int64_t{1}, int64_t{1} << 20, &upload_mb),
        TakeLimitFlag(args, "max_import_mb", int64_t{1}, int64_t{1} << 12, &import_mb),
        TakeLimitFlag(args, "max_bvh_joints", 1, toonstyle::io::kMaxBvhJoints,
                      &import_limits.max_bvh_joints)}) {
    if (!st.ok()) {
      std::cerr << "toonstyle-extractor: " << st.message() << "\n\n" << Usage();
      return 2;
    }
  }
  import_limits.max_frames = clip_limits.max_frames;
  clip_limits.max_upload_bytes = upload_mb << 20;
  import_limits.max_bytes = import_mb << 20;
  auto parsed = ParseServerFlags("extractor", kDefaultPort, args);
  if (!parsed.ok()) {
    std::cerr << "toonstyle-extractor: " << parsed.status().message() << "\n\n" << Usage();
    return 2;
  }
  if (parsed->show_help) {
    std::cout << Usage();
    return 0;
  }
  auto logger = MakeServiceLogger("extractor", parsed->options.log_level);
  ExtractorService service(clip_limits, logger, import_limits);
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
