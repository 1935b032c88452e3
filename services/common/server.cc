#include "services/common/server.h"

#include <grpc/grpc.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server.h>
#include <grpcpp/server_builder.h>
#include <grpcpp/support/server_interceptor.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "services/common/deadline.h"
#include "services/common/tls.h"

namespace toonstyle::service {
namespace {

// Counts the calls the server has started and not yet finished: one
// interceptor per call, alive as long as the call is.
class CallCounter final : public grpc::experimental::Interceptor {
 public:
  explicit CallCounter(std::atomic<int>* calls) : calls_(calls) { ++*calls_; }
  ~CallCounter() override { --*calls_; }
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    methods->Proceed();
  }

 private:
  std::atomic<int>* calls_;
};

class CallCounterFactory final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CallCounterFactory(std::atomic<int>* calls) : calls_(calls) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo*) override {
    return new CallCounter(calls_);
  }

 private:
  std::atomic<int>* calls_;
};

// Server::Shutdown(deadline) waits for the calls in flight, but also for
// every connection to acknowledge the shutdown's GOAWAY ping, which an idle
// client that is not polling its channel never does: the exit would come
// at the deadline. So Shutdown runs on a helper thread while this one
// watches the call count; once no call is left, the remaining (idle)
// connections are closed with grpc_server_cancel_all_calls, as Shutdown
// itself would do at the deadline.
void ShutdownWhenIdle(grpc::Server* server, const std::atomic<int>& calls,
                      std::chrono::system_clock::time_point deadline) {
  std::atomic<bool> done{false};
  std::thread shutdown([&] {
    server->Shutdown(deadline);
    done = true;
  });
  // Let Shutdown stop accepting calls first (cancel_all_calls is meant for
  // after it; before, it would only drop connections that then reconnect).
  // A call is counted once its request has arrived whole (the sync server
  // starts the handler then), so a large request still on the wire at the
  // signal is not counted yet: the count must stay at zero for kSettle
  // before the idle connections are closed.
  constexpr auto kSettle = std::chrono::milliseconds(250);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto idle_since = std::chrono::steady_clock::now();
  while (!done && std::chrono::system_clock::now() < deadline) {
    if (calls.load() != 0) {
      idle_since = std::chrono::steady_clock::now();
    } else if (std::chrono::steady_clock::now() - idle_since >= kSettle) {
      grpc_server_cancel_all_calls(server->c_server());
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  shutdown.join();
}

}  // namespace

std::shared_ptr<spdlog::logger> MakeServiceLogger(const std::string& name,
                                                  const std::string& level) {
  auto logger = spdlog::get(name);
  if (!logger) {
    logger = spdlog::stderr_color_mt(name);
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e level=%l service=%n %v");
  }
  auto lvl = spdlog::level::from_str(level);
  // from_str maps unknown names to off; flags are validated before, so an
  // unknown name here is a programming slip: keep info rather than silence.
  if (lvl == spdlog::level::off && level != "off") lvl = spdlog::level::info;
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  return logger;
}

absl::Status WritePortFile(const std::string& path, int port) {
  const std::string tmp = absl::StrCat(path, ".tmp.", ::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      return absl::InternalError(
          absl::StrCat("cannot write port file '", tmp, "'"));
    }
    out << port << "\n";
    if (!out.flush()) {
      return absl::InternalError(absl::StrCat("cannot write '", tmp, "'"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return absl::InternalError(
        absl::StrCat("cannot rename port file to '", path, "'"));
  }
  return absl::OkStatus();
}

absl::Status RunServer(const ServerOptions& options,
                       const std::vector<ServiceRegistration>& services,
                       const std::shared_ptr<spdlog::logger>& logger,
                       absl::string_view name,
                       const std::function<void()>& before_shutdown) {
  // Block the stop signals before gRPC starts its threads, so that only
  // sigwait below ever receives them.
  auto credentials = LoadServerCredentials(options);
  if (!credentials.ok()) return credentials.status();
  const char* transport = options.tls_cert.empty()        ? "plaintext"
                          : options.tls_client_ca.empty() ? "tls"
                                                          : "mtls";
  if (options.tls_cert.empty() && !IsLoopbackAddress(options.address)) {
    logger->warn("event=insecure address={} message=\"--insecure: plaintext on a "
                 "non-loopback address; anyone who can connect can call every RPC\"",
                 options.address);
  }
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigset_t old_mask;
  pthread_sigmask(SIG_BLOCK, &stop_signals, &old_mask);
  auto restore_mask = [&] { pthread_sigmask(SIG_SETMASK, &old_mask, nullptr); };

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int selected_port = 0;
  builder.AddListeningPort(options.address, *credentials, &selected_port);
  // No SO_REUSEPORT: with it gRPC clones the listener for its second poller
  // and, for port 0, binds the clone to a second ephemeral port that no port
  // file names (and a second server on a fixed port would start silently
  // and split the connections).
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  if (options.threads > 0) {
    grpc::ResourceQuota quota(absl::StrCat(name, "_quota"));
    quota.SetMaxThreads(options.threads);
    builder.SetResourceQuota(quota);
  }
  for (const auto& s : services) builder.RegisterService(s.service);
  std::atomic<int> calls{0};
  {
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>>
        interceptors;
    interceptors.push_back(std::make_unique<CallCounterFactory>(&calls));
    builder.experimental().SetInterceptorCreators(std::move(interceptors));
  }

  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || selected_port == 0) {
    restore_mask();
    return absl::UnavailableError(
        absl::StrCat(name, ": cannot listen on '", options.address, "'"));
  }
  auto* health = server->GetHealthCheckService();
  auto set_health = [&](bool serving) {
    if (health == nullptr) return;
    health->SetServingStatus("", serving);
    for (const auto& s : services) health->SetServingStatus(s.full_name, serving);
  };
  set_health(true);
  if (!options.port_file.empty()) {
    if (auto st = WritePortFile(options.port_file, selected_port); !st.ok()) {
      server->Shutdown();
      restore_mask();
      return st;
    }
  }
  logger->info("event=serving address={} port={} transport={} max_message_bytes={}",
               options.address, selected_port, transport, options.max_message_bytes);

  int sig = 0;
  while (sigwait(&stop_signals, &sig) != 0) {
  }
  // The grace period counts from the signal, background work included.
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = std::chrono::system_clock::now() +
                        std::chrono::milliseconds(options.grace_period_ms);
  logger->info("event=draining signal={} grace_ms={}",
               sig == SIGTERM ? "SIGTERM" : "SIGINT", options.grace_period_ms);
  set_health(false);
  // Long handlers (renders, tracking, watches) see it at their next
  // CheckAlive and return UNAVAILABLE "server shutting down" at once,
  // instead of running on until gRPC cancels them at the deadline.
  BeginShutdown();
  if (before_shutdown) {
    before_shutdown();
    logger->info("event=background_stopped ms={}",
                 std::chrono::duration_cast<std::chrono::milliseconds>(
                     std::chrono::steady_clock::now() - start)
                     .count());
  }
  ShutdownWhenIdle(server.get(), calls, deadline);
  server->Wait();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now() - start)
                      .count();
  logger->info("event=stopped drain_ms={}", ms);
  restore_mask();
  return absl::OkStatus();
}

}  // namespace toonstyle::service
