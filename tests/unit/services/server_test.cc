// RunServer in-process: binds an ephemeral port, writes the port file,
// reports SERVING, drains on SIGTERM and returns OK.
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "services/common/server.h"
#include "services/renderer/renderer_service.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::service {
namespace {

TEST(WritePortFile, WritesTheNumberAndLeavesNoTemporary) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("toonstyle_port_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = (dir / "port").string();
  ASSERT_TRUE(WritePortFile(path, 43210).ok());
  std::ifstream in(path);
  int port = 0;
  in >> port;
  EXPECT_EQ(port, 43210);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) {
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  std::filesystem::remove_all(dir);
  EXPECT_FALSE(WritePortFile("/nonexistent-dir/port", 1).ok());
}

TEST(RunServer, ServesThenDrainsOnSigterm) {
  const auto port_file = std::filesystem::temp_directory_path() /
                         ("toonstyle_srv_" + std::to_string(::getpid()));
  std::filesystem::remove(port_file);
  ServerOptions options;
  options.address = "127.0.0.1:0";
  options.port_file = port_file.string();
  options.grace_period_ms = 1000;
  auto logger = MakeServiceLogger("renderer_test", "warn");
  RendererService service(RenderLimits{}, logger);
  absl::Status result = absl::UnknownError("not run");
  bool drained = false;
  std::thread server_thread([&] {
    result = RunServer(options, {{&service, v1::Renderer::service_full_name()}},
                       logger, "renderer_test", [&] { drained = true; });
  });
  int port = 0;
  for (int i = 0; i < 600 && port == 0; ++i) {  // bounded wait for startup
    std::ifstream in(port_file);
    if (!(in >> port)) port = 0;
    if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GT(port, 0) << "server did not write its port file";

  // A real call: rendering nothing is INVALID_ARGUMENT from the service.
  auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                     grpc::InsecureChannelCredentials());
  auto stub = v1::Renderer::NewStub(channel);
  grpc::ClientContext ctx;
  v1::RenderRequest request;
  auto reader = stub->Render(&ctx, request);
  v1::RenderChunk chunk;
  while (reader->Read(&chunk)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // SIGTERM goes to the thread blocked in sigwait.
  pthread_kill(server_thread.native_handle(), SIGTERM);
  server_thread.join();
  EXPECT_TRUE(result.ok()) << result;
  EXPECT_TRUE(drained);
  std::filesystem::remove(port_file);
}

}  // namespace
}  // namespace toonstyle::service
