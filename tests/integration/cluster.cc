#include "tests/integration/cluster.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"

namespace toonstyle::testing {
namespace {

using Clock = std::chrono::steady_clock;

pid_t Spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
            const std::filesystem::path& log) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // A test process that crashes or is killed (SIGPIPE from `| head`, a
  // timeout) takes its services with it instead of leaving them running.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(1);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  const int devnull = ::open("/dev/null", O_RDONLY);
  if (devnull >= 0) dup2(devnull, STDIN_FILENO);
  for (const auto& e : env) putenv(const_cast<char*>(strdup(e.c_str())));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  _exit(127);
}

// waitpid with a timeout; returns the exit code, -2 on timeout.
int WaitFor(pid_t pid, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    if (r < 0) return -1;
    if (Clock::now() > deadline) return -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

ServiceCluster::ServiceCluster(std::filesystem::path work) : work_(std::move(work)) {
  std::filesystem::remove_all(work_);
  std::filesystem::create_directories(work_);
  for (const auto& [name, binary] : {std::pair{"extractor", TOONSTYLE_EXTRACTOR_BIN},
                                     std::pair{"model", TOONSTYLE_MODEL_BIN},
                                     std::pair{"renderer", TOONSTYLE_RENDERER_BIN}}) {
    ServiceProcess p;
    p.name = name;
    p.binary = binary;
    procs_.push_back(std::move(p));
  }
}

ServiceCluster::~ServiceCluster() {
  for (auto& p : procs_) {
    if (p.pid > 0) {
      kill(p.pid, SIGKILL);
      WaitFor(p.pid, 5);
      p.pid = -1;
    }
  }
}

bool ServiceCluster::Start(std::string* error, double timeout_s) {
  std::vector<ServiceProcess*> started;
  for (auto& p : procs_) {
    if (p.pid > 0) continue;  // still running
    started.push_back(&p);
    const auto port_file = work_ / (p.name + ".port");
    std::filesystem::remove(port_file);  // a restart must not read the old port
    p.log = work_ / (p.name + ".log");
    std::vector<std::string> argv = {p.binary, "--address=127.0.0.1:0",
                                     "--port_file=" + port_file.string(),
                                     "--grace_ms=3000", "--log_level=debug"};
    if (p.name == "model") {
      argv.push_back("--data_dir=" + data_dir().string());
      argv.push_back("--training_threads=2");
    }
    // The renderer's character store lives beside the model repository.
    if (p.name == "renderer") argv.push_back("--data_dir=" + data_dir().string());
    argv.insert(argv.end(), extra_flags_.begin(), extra_flags_.end());
    p.pid = Spawn(argv, {}, p.log);
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (ServiceProcess* started_process : started) {
    ServiceProcess& p = *started_process;
    const auto port_file = work_ / (p.name + ".port");
    while (!std::filesystem::exists(port_file)) {
      if (Clock::now() > deadline || WaitFor(p.pid, 0) != -2) {
        *error = p.name + " did not start; log:\n" + ReadAll(p.log);
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    p.port = std::stoi(ReadAll(port_file));
    p.address = "127.0.0.1:" + std::to_string(p.port);
    while (Health(p.name) != "SERVING") {
      if (Clock::now() > deadline) {
        *error = p.name + " never reported SERVING; log:\n" + ReadAll(p.log);
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  return true;
}

void ServiceCluster::Kill(const std::string& name) {
  for (auto& p : procs_) {
    if (p.name != name || p.pid <= 0) continue;
    kill(p.pid, SIGKILL);
    WaitFor(p.pid, 10);
    p.pid = -1;
  }
}

std::map<std::string, int> ServiceCluster::Stop(double timeout_s) {
  std::map<std::string, int> codes;
  for (auto& p : procs_) {
    if (p.pid > 0) kill(p.pid, SIGTERM);
  }
  for (auto& p : procs_) {
    if (p.pid <= 0) continue;
    int code = WaitFor(p.pid, timeout_s);
    if (code == -2) {
      kill(p.pid, SIGKILL);
      WaitFor(p.pid, 5);
      code = -1;
    }
    codes[p.name] = code;
    p.pid = -1;
  }
  return codes;
}

bool ServiceCluster::Alive(const std::string& name) const {
  const auto& p = service(name);
  return p.pid > 0 && kill(p.pid, 0) == 0 && waitpid(p.pid, nullptr, WNOHANG) == 0;
}

std::string ServiceCluster::Health(const std::string& name,
                                   const std::string& service_name) const {
  auto stub = grpc::health::v1::Health::NewStub(Channel(name));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service_name);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status st = stub->Check(&ctx, req, &resp);
  if (!st.ok()) return "error: " + st.error_message();
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status());
}

const ServiceProcess& ServiceCluster::service(const std::string& name) const {
  for (const auto& p : procs_) {
    if (p.name == name) return p;
  }
  return procs_.front();
}

std::shared_ptr<grpc::Channel> ServiceCluster::Channel(const std::string& name) const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 * 1024 * 1024);
  args.SetMaxSendMessageSize(256 * 1024 * 1024);
  if (!server_name_.empty()) args.SetSslTargetNameOverride(server_name_);
  return grpc::CreateCustomChannel(
      service(name).address,
      credentials_ ? credentials_ : grpc::InsecureChannelCredentials(), args);
}

std::vector<std::string> ServiceCluster::ClientEnv() const {
  return {"TOONSTYLE_EXTRACTOR=" + service("extractor").address,
          "TOONSTYLE_MODEL=" + service("model").address,
          "TOONSTYLE_RENDERER=" + service("renderer").address};
}

std::string ServiceCluster::Logs(const std::string& name) const {
  return ReadAll(service(name).log);
}

CommandResult RunCommand(const std::vector<std::string>& argv,
                         const std::vector<std::string>& env, double timeout_s) {
  static int counter = 0;
  const auto log = std::filesystem::temp_directory_path() /
                   ("toonstyle_cmd_" + std::to_string(getpid()) + "_" +
                    std::to_string(counter++) + ".log");
  CommandResult r;
  const pid_t pid = Spawn(argv, env, log);
  r.exit_code = WaitFor(pid, timeout_s);
  if (r.exit_code == -2) {
    kill(pid, SIGKILL);
    WaitFor(pid, 5);
    r.exit_code = -1;
  }
  r.output = ReadAll(log);
  std::filesystem::remove(log);
  return r;
}

std::filesystem::path WorkDir(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("toonstyle_it_" + name + "_" + std::to_string(getpid()));
}

bool Terminal(const v1::Job& job) {
  return job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
         job.state() == v1::JOB_STATE_CANCELLED;
}

v1::Job GetJob(v1::ModelService::Stub* model, const std::string& id) {
  v1::GetJobRequest req;
  req.set_id(id);
  v1::Job job;
  const grpc::Status st = Call(&v1::ModelService::Stub::GetJob, model, req, &job);
  EXPECT_TRUE(st.ok()) << id << ": " << st.error_message();
  return job;
}

v1::Job WaitForJob(v1::ModelService::Stub* model, const std::string& id) {
  v1::Job job;
  for (int i = 0; i < 1200; ++i) {
    job = GetJob(model, id);
    if (Terminal(job)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return job;
}

}  // namespace toonstyle::testing
