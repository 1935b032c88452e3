// services/common: proto conversions, flag parsing, status mapping.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "services/common/convert.h"
#include "services/common/server_options.h"
#include "services/common/status.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

v1::SkeletonSequence MakeProto(int frames) {
  v1::SkeletonSequence p;
  p.set_character("bouncy");
  p.set_motion_class("walk");
  p.set_fps(24);
  p.set_space(v1::COORDINATE_SPACE_IMAGE);
  p.set_num_frames(frames);
  for (int i = 0; i < frames * kFeatureDim; ++i) p.add_points(i * 0.5);
  return p;
}

TEST(Convert, RoundTripKeepsEveryField) {
  v1::SkeletonSequence p = MakeProto(3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p.set_points(2 * kFeatureDim + 4, nan);
  p.set_points(2 * kFeatureDim + 5, nan);
  auto seq = FromProto(p);
  ASSERT_TRUE(seq.ok()) << seq.status();
  EXPECT_EQ(seq->num_frames(), 3);
  EXPECT_EQ(seq->character, "bouncy");
  EXPECT_EQ(seq->space, CoordinateSpace::kImage);
  EXPECT_DOUBLE_EQ(seq->points(1, 3), (kFeatureDim + 3) * 0.5);
  EXPECT_EQ(seq->confidence(2, 2), 0.0);  // the NaN pair is missing
  EXPECT_EQ(seq->confidence(2, 3), 1.0);  // empty confidence means 1
  const v1::SkeletonSequence back = ToProto(*seq);
  ASSERT_EQ(back.points_size(), 3 * kFeatureDim);
  EXPECT_TRUE(std::isnan(back.points(2 * kFeatureDim + 4)));
  EXPECT_EQ(back.points(7), p.points(7));
  EXPECT_EQ(back.confidence_size(), 3 * kNumJoints);
  EXPECT_EQ(back.fps(), 24);
}

TEST(Convert, RejectsWrongPointCountNamingField) {
  v1::SkeletonSequence p = MakeProto(2);
  p.add_points(1.0);
  auto seq = FromProto(p, "panels[1]");
  ASSERT_EQ(seq.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(seq.status().message()),
              HasSubstr("panels[1].points"));
}

TEST(Convert, RejectsHalfMissingPointNamingFrameAndJoint) {
  v1::SkeletonSequence p = MakeProto(4);
  p.set_points(3 * kFeatureDim + 2 * 13, std::nan(""));  // frame 3 l_wrist x
  auto seq = FromProto(p);
  ASSERT_FALSE(seq.ok());
  EXPECT_THAT(std::string(seq.status().message()), HasSubstr("frame 3"));
  EXPECT_THAT(std::string(seq.status().message()), HasSubstr("l_wrist"));
}

TEST(Convert, RejectsBadConfidenceShapeAndRange) {
  v1::SkeletonSequence p = MakeProto(2);
  p.add_confidence(1.0);
  EXPECT_THAT(std::string(FromProto(p).status().message()),
              HasSubstr("sequence.confidence"));
  p.clear_confidence();
  for (int i = 0; i < 2 * kNumJoints; ++i) p.add_confidence(i == 5 ? 1.5 : 1.0);
  EXPECT_EQ(FromProto(p).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Convert, RejectsInfiniteValuesAndNegativeFrames) {
  v1::SkeletonSequence p = MakeProto(1);
  p.set_points(0, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(FromProto(p).ok());
  v1::SkeletonSequence q;
  q.set_num_frames(-1);
  EXPECT_THAT(std::string(FromProto(q).status().message()),
              HasSubstr("num_frames"));
}

TEST(Convert, CharacterRestPointsNeed34Values) {
  v1::Character c;
  c.set_name("nezha");
  auto none = RestPointsFromProto(c);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->size(), 0);
  c.add_rest_points(1.0);
  EXPECT_EQ(RestPointsFromProto(c).status().code(),
            absl::StatusCode::kInvalidArgument);
  Eigen::RowVectorXd rest = Eigen::RowVectorXd::LinSpaced(kFeatureDim, 0, 33);
  auto made = MakeCharacterProto("nezha", rest);
  auto parsed = RestPointsFromProto(made);
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ((*parsed - rest).norm(), 0.0);
}

TEST(ToGrpcStatus, MapsEveryCodeOneToOneAndKeepsMessage) {
  EXPECT_TRUE(ToGrpcStatus(absl::OkStatus()).ok());
  for (int code = 1; code <= 16; ++code) {
    const absl::Status st(static_cast<absl::StatusCode>(code), "frame 7: bad");
    const grpc::Status g = ToGrpcStatus(st);
    EXPECT_EQ(static_cast<int>(g.error_code()), code);
    EXPECT_EQ(g.error_message(), "frame 7: bad");
    EXPECT_EQ(FromGrpcStatus(g), st);
  }
  EXPECT_EQ(ToGrpcStatus(absl::InvalidArgumentError("x")).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(ToGrpcStatus(absl::ResourceExhaustedError("x")).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
}

EnvLookup FakeEnv(std::map<std::string, std::string> vars) {
  return [vars](const char* name) -> std::optional<std::string> {
    auto it = vars.find(name);
    if (it == vars.end()) return std::nullopt;
    return it->second;
  };
}

TEST(ServerFlags, DefaultsUseTheServicePort) {
  auto p = ParseServerFlags("extractor", 50051, {}, FakeEnv({}));
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->options.address, "127.0.0.1:50051");
  EXPECT_EQ(p->options.max_message_bytes, 64 * 1024 * 1024);
  EXPECT_EQ(p->options.grace_period_ms, 5000);
  EXPECT_FALSE(p->show_help);
}

TEST(ServerFlags, DataDirFromFlagThenEnvThenDefaultAndTakenOutOfArgs) {
  std::vector<std::string> none = {"--threads", "2"};
  EXPECT_EQ(*TakeDataDir(none, FakeEnv({})), "toonstyle-data");
  EXPECT_EQ(*TakeDataDir(none, FakeEnv({{"TOONSTYLE_DATA_DIR", "/srv/ts"}})), "/srv/ts");
  std::vector<std::string> both = {"--data_dir", "/a", "--threads", "2"};
  EXPECT_EQ(*TakeDataDir(both, FakeEnv({{"TOONSTYLE_DATA_DIR", "/srv/ts"}})), "/a");
  EXPECT_EQ(both, (std::vector<std::string>{"--threads", "2"}));
  std::vector<std::string> eq = {"--data_dir=/b"};
  EXPECT_EQ(*TakeDataDir(eq, FakeEnv({})), "/b");
  EXPECT_TRUE(eq.empty());
  std::vector<std::string> empty = {"--data_dir="};
  EXPECT_THAT(std::string(TakeDataDir(empty, FakeEnv({})).status().message()), HasSubstr("--data_dir: empty"));
}

TEST(ServerFlags, ParsesEveryFlagInBothForms) {
  auto p = ParseServerFlags(
      "renderer", 50053,
      {"--address", "127.0.0.1:0", "--max_message_mb=8", "--grace_ms", "250",
       "--port_file", "/tmp/p", "--log_level=debug", "--threads", "3"},
      FakeEnv({}));
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->options.address, "127.0.0.1:0");
  EXPECT_EQ(p->options.max_message_bytes, 8 * 1024 * 1024);
  EXPECT_EQ(p->options.grace_period_ms, 250);
  EXPECT_EQ(p->options.port_file, "/tmp/p");
  EXPECT_EQ(p->options.log_level, "debug");
  EXPECT_EQ(p->options.threads, 3);
}

TEST(ServerFlags, EnvSetsAddressAndFlagWins) {
  auto env = FakeEnv({{"TOONSTYLE_MODEL_ADDRESS", "0.0.0.0:7000"}});
  EXPECT_EQ(AddressEnvVar("model"), "TOONSTYLE_MODEL_ADDRESS");
  auto from_env = ParseServerFlags("model", 50052, {"--insecure"}, env);
  ASSERT_TRUE(from_env.ok()) << from_env.status();
  EXPECT_EQ(from_env->options.address, "0.0.0.0:7000");
  auto from_flag =
      ParseServerFlags("model", 50052, {"--address=127.0.0.1:9"}, env);
  ASSERT_TRUE(from_flag.ok());
  EXPECT_EQ(from_flag->options.address, "127.0.0.1:9");
}

TEST(ServerFlags, BadInputGetsErrorsNamingTheFlag) {
  const auto env = FakeEnv({});
  auto unknown = ParseServerFlags("x", 1, {"--prot", "1"}, env);
  EXPECT_THAT(std::string(unknown.status().message()), HasSubstr("--prot"));
  auto bad_num = ParseServerFlags("x", 1, {"--grace_ms", "soon"}, env);
  EXPECT_THAT(std::string(bad_num.status().message()), HasSubstr("--grace_ms"));
  auto missing = ParseServerFlags("x", 1, {"--port_file"}, env);
  EXPECT_THAT(std::string(missing.status().message()), HasSubstr("needs a value"));
  auto bad_addr = ParseServerFlags("x", 1, {"--address", "localhost"}, env);
  EXPECT_EQ(bad_addr.status().code(), absl::StatusCode::kInvalidArgument);
  auto bad_port = ParseServerFlags("x", 1, {"--address", "h:99999"}, env);
  EXPECT_FALSE(bad_port.ok());
  auto bad_level = ParseServerFlags("x", 1, {"--log_level", "loud"}, env);
  EXPECT_THAT(std::string(bad_level.status().message()), HasSubstr("loud"));
  auto stray = ParseServerFlags("x", 1, {"extra"}, env);
  EXPECT_FALSE(stray.ok());
  auto bad_env = ParseServerFlags(
      "x", 1, {}, FakeEnv({{"TOONSTYLE_X_ADDRESS", "nonsense"}}));
  EXPECT_THAT(std::string(bad_env.status().message()),
              HasSubstr("TOONSTYLE_X_ADDRESS"));
}

TEST(ServerFlags, TlsFlagsAndTheLoopbackRule) {
  const auto env = FakeEnv({});
  auto tls = ParseServerFlags("x", 1,
                              {"--address=0.0.0.0:0", "--tls_cert", "c.pem", "--tls_key=k.pem",
                               "--tls_client_ca=ca.pem"},
                              env);
  ASSERT_TRUE(tls.ok()) << tls.status();
  EXPECT_EQ(tls->options.tls_cert, "c.pem");
  EXPECT_EQ(tls->options.tls_key, "k.pem");
  EXPECT_EQ(tls->options.tls_client_ca, "ca.pem");
  EXPECT_FALSE(tls->options.insecure);

  for (const char* address : {"0.0.0.0:1", "[::]:1", "10.0.0.5:1", "example.org:1"}) {
    auto refused = ParseServerFlags("x", 1, {"--address", address}, env);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << address;
    EXPECT_THAT(std::string(refused.status().message()), HasSubstr("--insecure")) << address;
    auto insecure = ParseServerFlags("x", 1, {"--address", address, "--insecure"}, env);
    EXPECT_TRUE(insecure.ok() && insecure->options.insecure) << address;
  }
  for (const char* address : {"127.0.0.1:1", "127.1.2.3:1", "localhost:1", "[::1]:1"}) {
    EXPECT_TRUE(IsLoopbackAddress(address)) << address;
    EXPECT_TRUE(ParseServerFlags("x", 1, {"--address", address}, env).ok()) << address;
  }

  auto key_alone = ParseServerFlags("x", 1, {"--tls_key=k.pem"}, env);
  EXPECT_THAT(std::string(key_alone.status().message()), HasSubstr("--tls_key needs --tls_cert"));
  auto cert_alone = ParseServerFlags("x", 1, {"--tls_cert=c.pem"}, env);
  EXPECT_THAT(std::string(cert_alone.status().message()), HasSubstr("--tls_cert needs --tls_key"));
  auto ca_alone = ParseServerFlags("x", 1, {"--tls_client_ca=ca.pem"}, env);
  EXPECT_THAT(std::string(ca_alone.status().message()), HasSubstr("--tls_client_ca needs"));
  auto valued = ParseServerFlags("x", 1, {"--insecure=false"}, env);
  EXPECT_THAT(std::string(valued.status().message()), HasSubstr("--insecure takes no value"));
  auto empty = ParseServerFlags("x", 1, {"--tls_cert="}, env);
  EXPECT_THAT(std::string(empty.status().message()), HasSubstr("--tls_cert: empty path"));
}

TEST(ServerFlags, HelpIsReported) {
  auto p = ParseServerFlags("x", 1, {"--help"}, FakeEnv({}));
  ASSERT_TRUE(p.ok());
  EXPECT_TRUE(p->show_help);
  EXPECT_THAT(ServerUsage("toonstyle-x", "x", 1), HasSubstr("--port_file"));
}

}  // namespace
}  // namespace toonstyle::service
