// Issue 10, TLS: the three real services with --tls_cert/--tls_key (and
// --tls_client_ca for mTLS), certificates made at test time with the
// openssl command (a throwaway CA, a server certificate for 127.0.0.1 and
// localhost, a client certificate); the loopback rule and the startup
// errors for bad certificate files; the CLI's --tls_* flags.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/cluster.h"
#include "toonstyle/v1/model.grpc.pb.h"

namespace toonstyle::testing {
namespace {

namespace fs = std::filesystem;

constexpr double kStartTimeoutS = 30;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A CA, a server certificate (SAN 127.0.0.1 and localhost) and a client
// certificate, all signed by the CA, in `dir`.
struct TestPki {
  fs::path dir;
  fs::path ca, server_cert, server_key, client_cert, client_key;
};

void Openssl(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {"/usr/bin/openssl"};
  argv.insert(argv.end(), args.begin(), args.end());
  const CommandResult r = RunCommand(argv, {}, 60);
  ASSERT_EQ(r.exit_code, 0) << "openssl " << args[0] << ":\n" << r.output;
}

void MakePki(const fs::path& dir, TestPki* pki) {
  ASSERT_TRUE(fs::exists("/usr/bin/openssl")) << "the openssl command is missing (scripts/setup.sh)";
  fs::create_directories(dir);
  pki->dir = dir;
  pki->ca = dir / "ca.pem";
  const auto ca_key = (dir / "ca.key").string();
  ASSERT_NO_FATAL_FAILURE(Openssl({"req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout",
                                   ca_key, "-out", pki->ca.string(), "-days", "1", "-subj",
                                   "/CN=toonstyle-test-ca"}));
  auto issue = [&](const std::string& name, const std::string& ext, fs::path* cert,
                   fs::path* key) {
    *cert = dir / (name + ".pem");
    *key = dir / (name + ".key");
    const auto csr = (dir / (name + ".csr")).string();
    const auto ext_file = dir / (name + ".ext");
    std::ofstream(ext_file) << ext << "\n";
    Openssl({"req", "-new", "-newkey", "rsa:2048", "-nodes", "-keyout", key->string(), "-out",
             csr, "-subj", "/CN=" + name});
    Openssl({"x509", "-req", "-in", csr, "-CA", pki->ca.string(), "-CAkey", ca_key,
             "-CAcreateserial", "-out", cert->string(), "-days", "1", "-extfile",
             ext_file.string()});
  };
  ASSERT_NO_FATAL_FAILURE(issue("server", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                                &pki->server_cert, &pki->server_key));
  ASSERT_NO_FATAL_FAILURE(
      issue("client", "extendedKeyUsage=clientAuth", &pki->client_cert, &pki->client_key));
}

std::shared_ptr<grpc::ChannelCredentials> TlsCredentials(const TestPki& pki,
                                                         bool with_client_cert) {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(pki.ca);
  if (with_client_cert) {
    ssl.pem_cert_chain = ReadFile(pki.client_cert);
    ssl.pem_private_key = ReadFile(pki.client_key);
  }
  return grpc::SslCredentials(ssl);
}

grpc::Status ListDatasets(const std::shared_ptr<grpc::Channel>& channel,
                          v1::ListDatasetsResponse* resp) {
  auto stub = v1::ModelService::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  return stub->ListDatasets(&ctx, v1::ListDatasetsRequest(), resp);
}

std::vector<std::string> TlsFlags(const TestPki& pki) {
  return {"--tls_cert=" + pki.server_cert.string(), "--tls_key=" + pki.server_key.string()};
}

// A service binary run with `flags` that must exit by itself within 20 s.
CommandResult RunExtractor(const std::vector<std::string>& flags, double timeout_s = 20) {
  std::vector<std::string> argv = {TOONSTYLE_EXTRACTOR_BIN};
  argv.insert(argv.end(), flags.begin(), flags.end());
  return RunCommand(argv, {}, timeout_s);
}

TEST(Tls, EveryServiceServesTlsAndRefusesPlaintextClients) {
  const fs::path work = WorkDir("tls");
  TestPki pki;
  ASSERT_NO_FATAL_FAILURE(MakePki(work / "pki", &pki));
  ServiceCluster cluster(work / "cluster");
  cluster.SetServiceFlags(TlsFlags(pki));
  cluster.SetChannelCredentials(TlsCredentials(pki, false));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error, kStartTimeoutS)) << error;
  for (const char* name : {"extractor", "model", "renderer"}) {
    EXPECT_EQ(cluster.Health(name), "SERVING") << name;
    EXPECT_NE(cluster.Logs(name).find("transport=tls"), std::string::npos) << name;
  }
  v1::ListDatasetsResponse resp;
  EXPECT_TRUE(ListDatasets(cluster.Channel("model"), &resp).ok());

  // The certificate's other name, checked through the override.
  cluster.SetChannelCredentials(TlsCredentials(pki, false), "localhost");
  EXPECT_EQ(cluster.Health("renderer"), "SERVING");

  cluster.SetChannelCredentials(nullptr);
  for (const char* name : {"extractor", "model", "renderer"}) {
    EXPECT_NE(cluster.Health(name), "SERVING") << name << " answered a plaintext client";
  }
  EXPECT_FALSE(ListDatasets(cluster.Channel("model"), &resp).ok());

  // The CLI: with the CA it works, without it the call fails with exit 1.
  const CommandResult with_ca = RunCommand(
      {TOONSTYLE_CLI_BIN, "--tls_ca", pki.ca.string(), "dataset", "list"}, cluster.ClientEnv());
  EXPECT_EQ(with_ca.exit_code, 0) << with_ca.output;
  const CommandResult plain =
      RunCommand({TOONSTYLE_CLI_BIN, "--timeout", "5", "dataset", "list"}, cluster.ClientEnv());
  EXPECT_NE(plain.exit_code, 0) << plain.output;
  const CommandResult missing_ca = RunCommand(
      {TOONSTYLE_CLI_BIN, "--tls_ca", (work / "nope.pem").string(), "dataset", "list"},
      cluster.ClientEnv());
  EXPECT_EQ(missing_ca.exit_code, 2);
  EXPECT_NE(missing_ca.output.find("nope.pem"), std::string::npos) << missing_ca.output;

  for (const auto& [name, code] : cluster.Stop()) EXPECT_EQ(code, 0) << name;
  fs::remove_all(work);
}

TEST(Tls, ClientCaRequiresAClientCertificate) {
  const fs::path work = WorkDir("mtls");
  TestPki pki;
  ASSERT_NO_FATAL_FAILURE(MakePki(work / "pki", &pki));
  ServiceCluster cluster(work / "cluster");
  std::vector<std::string> flags = TlsFlags(pki);
  flags.push_back("--tls_client_ca=" + pki.ca.string());
  cluster.SetServiceFlags(flags);
  cluster.SetChannelCredentials(TlsCredentials(pki, true));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error, kStartTimeoutS)) << error;
  v1::ListDatasetsResponse resp;
  EXPECT_TRUE(ListDatasets(cluster.Channel("model"), &resp).ok());
  EXPECT_NE(cluster.Logs("model").find("transport=mtls"), std::string::npos);

  cluster.SetChannelCredentials(TlsCredentials(pki, false));
  for (const char* name : {"extractor", "model", "renderer"}) {
    EXPECT_NE(cluster.Health(name), "SERVING") << name << " answered a client without a cert";
  }
  EXPECT_FALSE(ListDatasets(cluster.Channel("model"), &resp).ok());

  const std::vector<std::string> cli = {TOONSTYLE_CLI_BIN, "--timeout", "5",
                                        "--tls_ca",        pki.ca.string()};
  std::vector<std::string> with_cert = cli;
  with_cert.insert(with_cert.end(), {"--tls_cert", pki.client_cert.string(), "--tls_key",
                                     pki.client_key.string(), "dataset", "list"});
  const CommandResult ok = RunCommand(with_cert, cluster.ClientEnv());
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  std::vector<std::string> without_cert = cli;
  without_cert.insert(without_cert.end(), {"dataset", "list"});
  const CommandResult refused = RunCommand(without_cert, cluster.ClientEnv());
  EXPECT_NE(refused.exit_code, 0) << refused.output;

  for (const auto& [name, code] : cluster.Stop()) EXPECT_EQ(code, 0) << name;
  fs::remove_all(work);
}

TEST(Tls, NonLoopbackPlaintextIsRefusedUnlessInsecure) {
  const CommandResult refused = RunExtractor({"--address=0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("'0.0.0.0:0' is not loopback"), std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("--insecure"), std::string::npos) << refused.output;

  // With --insecure it serves (and says so): it runs until the timeout.
  const fs::path work = WorkDir("insecure");
  fs::create_directories(work);
  const CommandResult insecure = RunExtractor(
      {"--address=0.0.0.0:0", "--insecure", "--port_file=" + (work / "port").string()}, 3);
  EXPECT_EQ(insecure.exit_code, -1) << "exited by itself:\n" << insecure.output;
  EXPECT_NE(insecure.output.find("event=insecure"), std::string::npos) << insecure.output;
  EXPECT_TRUE(fs::exists(work / "port"));
  fs::remove_all(work);
}

TEST(Tls, BadCertificateFilesAreStartupErrorsNamingTheFile) {
  const fs::path work = WorkDir("badfiles");
  TestPki pki;
  ASSERT_NO_FATAL_FAILURE(MakePki(work / "pki", &pki));
  const std::string cert = "--tls_cert=" + pki.server_cert.string();
  const std::string missing_key = (work / "missing.key").string();
  const fs::path garbage = work / "garbage.pem";
  std::ofstream(garbage) << "not a certificate\n";
  struct Case {
    std::vector<std::string> flags;
    std::string expected;  // in the output
  } cases[] = {
      {{cert, "--tls_key=" + missing_key}, "--tls_key: '" + missing_key + "' cannot be read"},
      {{"--tls_cert=" + (work / "missing.pem").string(), "--tls_key=" + pki.server_key.string()},
       "missing.pem' cannot be read"},
      {{"--tls_cert=" + garbage.string(), "--tls_key=" + pki.server_key.string()},
       "garbage.pem' holds no PEM certificate"},
      {{cert, "--tls_key=" + garbage.string()}, "garbage.pem' holds no PEM private key"},
      {{cert, "--tls_key=" + pki.client_key.string()},
       "client.key' is not the private key of the certificate"},
      {{cert, "--tls_key=" + pki.server_key.string(), "--tls_client_ca=" + garbage.string()},
       "--tls_client_ca: '" + garbage.string() + "' holds no PEM certificate"},
      {{cert}, "--tls_cert needs --tls_key"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunExtractor(c.flags);
    EXPECT_NE(r.exit_code, 0) << c.expected;
    EXPECT_NE(r.exit_code, -1) << "still running: " << c.expected;
    EXPECT_LT(r.exit_code, 128) << "crashed: " << c.expected << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos)
        << "expected '" << c.expected << "' in:\n" << r.output;
  }
  fs::remove_all(work);
}

}  // namespace
}  // namespace toonstyle::testing
