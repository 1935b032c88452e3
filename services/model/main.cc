// toonstyle-model: serves toonstyle.v1.ModelService (default port 50052).
// main only turns flags into options and calls RunServer.
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "core/skeleton/sequence.h"
#include "services/common/limits.h"
#include "services/common/server.h"
#include "services/common/server_options.h"
#include "services/model/model_core.h"
#include "services/model/model_service.h"

namespace {

constexpr int kDefaultPort = 50052;

std::string Usage() {
  return toonstyle::service::ServerUsage("toonstyle-model", "model", kDefaultPort) +
         "\nModel service flags:\n"
         "  --data_dir=DIR         datasets.sqlite3 and models/ live here\n"
         "                         (env TOONSTYLE_DATA_DIR; default ./toonstyle-data)\n"
         "  --training_workers=N   training jobs run at once (default 1)\n"
         "  --training_threads=N   threads per training job (default 2)\n"
         "Per-request limits (over one: RESOURCE_EXHAUSTED naming the flag):\n"
         "  --max_rank=N           NNSF rank of a training request (default 256)\n"
         "  --max_iter=N           max_iter / pooled_iter per stage (default 20000)\n"
         "  --max_encode_iter=N    encode_iter of training, Translate, Encode (default 10000)\n"
         "  --max_frames=N         frames of one sequence (default 100000)\n"
         "  --max_sequences=N      sequences in one AddSequences (default 10000)\n"
         "  --max_jobs=N           training jobs queued or running at once (default 16)\n";
}

bool ParsePositive(const std::string& s, int* out) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || v < 1 || v > 256) return false;
  *out = static_cast<int>(v);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toonstyle::service;
  std::vector<std::string> args(argv + 1, argv + argc);
  ModelCoreOptions core_options;
  absl::StatusOr<std::string> dir = TakeDataDir(args);
  if (!dir.ok()) {
    std::cerr << "toonstyle-model: " << dir.status().message() << "\n\n" << Usage();
    return 2;
  }
  core_options.data_dir = *dir;
  std::string value;
  if (TakeServiceFlag(args, "training_workers", &value) &&
      !ParsePositive(value, &core_options.training_workers)) {
    std::cerr << "toonstyle-model: --training_workers: '" << value
              << "' is not an integer in 1..256\n";
    return 2;
  }
  if (TakeServiceFlag(args, "training_threads", &value) &&
      !ParsePositive(value, &core_options.training_threads)) {
    std::cerr << "toonstyle-model: --training_threads: '" << value
              << "' is not an integer in 1..256\n";
    return 2;
  }
  ModelLimits& limits = core_options.limits;
  for (absl::Status st :
       {TakeLimitFlag(args, "max_rank", 1, 1 << 20, &limits.max_rank),
        TakeLimitFlag(args, "max_iter", 1, 1 << 30, &limits.max_iter),
        TakeLimitFlag(args, "max_encode_iter", 1, 1 << 30, &limits.max_encode_iter),
        TakeLimitFlag(args, "max_frames", 1, toonstyle::kMaxSequenceFrames, &limits.max_frames),
        TakeLimitFlag(args, "max_sequences", 1, 1 << 30, &limits.max_sequences),
        TakeLimitFlag(args, "max_jobs", 1, 1 << 20, &limits.max_jobs)}) {
    if (!st.ok()) {
      std::cerr << "toonstyle-model: " << st.message() << "\n\n" << Usage();
      return 2;
    }
  }
  auto parsed = ParseServerFlags("model", kDefaultPort, args);
  if (!parsed.ok()) {
    std::cerr << "toonstyle-model: " << parsed.status().message() << "\n\n" << Usage();
    return 2;
  }
  if (parsed->show_help) {
    std::cout << Usage();
    return 0;
  }
  auto logger = MakeServiceLogger("model", parsed->options.log_level);
  auto core = ModelCore::Create(core_options, logger);
  if (!core.ok()) {
    logger->error("event=failed message=\"{}\"", std::string(core.status().message()));
    return 1;
  }
  logger->info("event=data_dir path={}", core_options.data_dir.string());
  ModelServiceImpl service(core->get(), logger);
  const auto status = RunServer(
      parsed->options, {{&service, toonstyle::v1::ModelService::service_full_name()}},
      logger, "model", [&] { (*core)->Shutdown(); });
  if (!status.ok()) {
    logger->error("event=failed message=\"{}\"", std::string(status.message()));
    return 1;
  }
  return 0;
}
