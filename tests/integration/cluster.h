// Starts the three real service binaries on loopback with ephemeral ports
// (each writes its bound port to a file), waits until each answers the gRPC
// health check, and stops them with SIGTERM, recording their exit codes.
//
// Thread-safety: one cluster per test; not shared between threads.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "toonstyle/v1/model.grpc.pb.h"

namespace toonstyle::testing {

struct ServiceProcess {
  std::string name;       // "extractor", "model", "renderer"
  std::string binary;
  pid_t pid = -1;
  int port = 0;
  std::string address;    // 127.0.0.1:<port>
  std::filesystem::path log;
};

class ServiceCluster {
 public:
  // `work` is a fresh folder for port files, logs and the model's data.
  explicit ServiceCluster(std::filesystem::path work);
  ~ServiceCluster();  // kills whatever still runs

  // Starts every service that is not running (all again after Stop: the
  // data stays); false (with *error) if one fails to come up within
  // `timeout_s`.
  bool Start(std::string* error, double timeout_s = 60);
  // SIGKILL to one service (a crash), reaped; Start brings it back.
  void Kill(const std::string& name);
  // SIGTERM to each, waits up to `timeout_s`; returns name -> exit code
  // (-1 when it had to be killed).
  std::map<std::string, int> Stop(double timeout_s = 30);
  // True if the process is still running.
  bool Alive(const std::string& name) const;
  // "SERVING", "NOT_SERVING", ... or the RPC error.
  std::string Health(const std::string& name, const std::string& service = "") const;

  // Extra flags for every service on its next Start (e.g. --tls_cert=...).
  void SetServiceFlags(std::vector<std::string> flags) { extra_flags_ = std::move(flags); }
  // Credentials for Channel() and Health() (default: plaintext), and the
  // name the server certificate is checked against when not the address.
  void SetChannelCredentials(std::shared_ptr<grpc::ChannelCredentials> credentials,
                             std::string server_name = "") {
    credentials_ = std::move(credentials);
    server_name_ = std::move(server_name);
  }

  const ServiceProcess& service(const std::string& name) const;
  std::shared_ptr<grpc::Channel> Channel(const std::string& name) const;
  const std::filesystem::path& work() const { return work_; }
  std::filesystem::path data_dir() const { return work_ / "data"; }
  // Environment settings that point the CLI at this cluster.
  std::vector<std::string> ClientEnv() const;
  std::string Logs(const std::string& name) const;

 private:
  std::filesystem::path work_;
  std::vector<ServiceProcess> procs_;
  std::vector<std::string> extra_flags_;
  std::shared_ptr<grpc::ChannelCredentials> credentials_;
  std::string server_name_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// A fresh-per-process scratch folder for one test:
// <temp>/toonstyle_it_<name>_<pid> (names are unique across the tests).
std::filesystem::path WorkDir(const std::string& name);

// A unary call with a 30 s deadline.
template <typename Stub, typename Req, typename Resp>
grpc::Status Call(grpc::Status (Stub::*method)(grpc::ClientContext*, const Req&, Resp*),
                  Stub* stub, const Req& req, Resp* resp) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return (stub->*method)(&ctx, req, resp);
}

// True for SUCCEEDED, FAILED and CANCELLED.
bool Terminal(const v1::Job& job);
// GetJob; a failed call is a test failure (the returned job is then empty).
v1::Job GetJob(v1::ModelService::Stub* model, const std::string& id);
// The job once terminal (GetJob every 100 ms, at most 120 s).
v1::Job WaitForJob(v1::ModelService::Stub* model, const std::string& id);

// Runs argv with extra environment entries ("K=V"), capturing output.
CommandResult RunCommand(const std::vector<std::string>& argv,
                         const std::vector<std::string>& env = {},
                         double timeout_s = 600);

}  // namespace toonstyle::testing
