// The renderer's stored characters over real gRPC (in-process server): put a
// real AnimatedDrawings character, list, get, render it by name to MP4 (the
// cached deformer is used), delete; unknown names, bad images and both
// character fields are clear errors that store nothing, and the service
// stays healthy.
#include <grpcpp/create_channel.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/sample/motion_generator.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "services/common/convert.h"
#include "services/common/server.h"
#include "services/renderer/character_library.h"
#include "services/renderer/renderer_service.h"
#include "tests/support/shared_data.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::service {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr char kCharDir[] = "data/animated_drawings/characters/char2";

std::string ReadAll(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::string bytes(static_cast<size_t>(fs::file_size(path)), '\0');
  f.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

void ExpectCode(const grpc::Status& st, grpc::StatusCode code, const std::string& substring) {
  EXPECT_EQ(st.error_code(), code) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr(substring));
}

class RendererCharactersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("toonstyle_characters_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    CharacterLibraryOptions o;
    o.root = root_;
    o.cache_entries = 2;
    o.sync = false;
    auto library = CharacterLibrary::Open(o);
    ASSERT_TRUE(library.ok()) << library.status();
    library_ = *std::move(library);
    service_ = std::make_unique<RendererService>(
        RenderLimits{}, MakeServiceLogger("renderer_characters_test", "warn"), library_.get());
    grpc::EnableDefaultHealthCheckService(true);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    builder.SetMaxReceiveMessageSize(64 << 20);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port, 0);
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials());
    stub_ = v1::Renderer::NewStub(channel_);
  }

  void TearDown() override {
    if (server_) server_->Shutdown();
    fs::remove_all(root_);
  }

  // char2 from ../shared: texture, mask and its char_cfg.yaml.
  v1::Character RealCharacter(const std::string& dir) {
    v1::Character c;
    c.set_name("char2");
    c.set_texture_png(ReadAll(fs::path(dir) / "texture.png"));
    c.set_mask_png(ReadAll(fs::path(dir) / "mask.png"));
    c.set_char_cfg_yaml(ReadAll(fs::path(dir) / "char_cfg.yaml"));
    return c;
  }

  grpc::Status Put(const v1::Character& c, bool replace, v1::CharacterInfo* info) {
    grpc::ClientContext ctx;
    v1::PutCharacterRequest request;
    *request.mutable_character() = c;
    request.set_replace(replace);
    return stub_->PutCharacter(&ctx, request, info);
  }

  v1::ListCharactersResponse List() {
    grpc::ClientContext ctx;
    v1::ListCharactersResponse out;
    const grpc::Status st = stub_->ListCharacters(&ctx, {}, &out);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return out;
  }

  // A 24-frame walk drawn by the stored character, 200 x 240 MP4.
  v1::RenderRequest RenderByName(const std::string& name) {
    sample::SampleOptions so;
    so.frames_per_clip = 24;
    absl::StatusOr<SkeletonSequence> walk =
        sample::GenerateClip(sample::SampleCharacter(0, 7), "walk", 0, so);
    EXPECT_TRUE(walk.ok()) << walk.status();
    v1::RenderRequest r;
    if (walk.ok()) *r.mutable_sequence() = ToProto(*walk);
    r.mutable_style()->set_width(200);
    r.mutable_style()->set_height(240);
    r.set_format(v1::OUTPUT_FORMAT_MP4);
    r.set_character_name(name);
    return r;
  }

  grpc::Status Render(const v1::RenderRequest& r, std::string* bytes) {
    grpc::ClientContext ctx;
    auto reader = stub_->Render(&ctx, r);
    v1::RenderChunk chunk;
    while (reader->Read(&chunk)) *bytes += chunk.data();
    return reader->Finish();
  }

  bool Serving() {
    auto health = grpc::health::v1::Health::NewStub(channel_);
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    return health->Check(&ctx, request, &response).ok() &&
           response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }

  fs::path root_;
  std::unique_ptr<CharacterLibrary> library_;
  std::unique_ptr<RendererService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Renderer::Stub> stub_;
};

TEST_F(RendererCharactersTest, PutListGetRenderByNameThenDelete) {
  const std::string dir = TOONSTYLE_SHARED_FILE(kCharDir);
  const v1::Character real = RealCharacter(dir);
  const cv::Mat texture = cv::imread(dir + "/texture.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(texture.empty());

  v1::CharacterInfo info;
  grpc::Status st = Put(real, false, &info);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(info.name(), "char2");
  EXPECT_EQ(info.width(), texture.cols);
  EXPECT_EQ(info.height(), texture.rows);
  EXPECT_GT(info.bytes(), static_cast<int64_t>(real.texture_png().size() + real.mask_png().size()));
  EXPECT_EQ(info.created_at().size(), 20u);  // YYYY-MM-DDTHH:MM:SSZ
  EXPECT_TRUE(fs::exists(root_ / "char2" / "character.json"));

  const v1::ListCharactersResponse list = List();
  ASSERT_EQ(list.characters_size(), 1);
  EXPECT_EQ(list.characters(0).name(), "char2");
  EXPECT_EQ(list.characters(0).bytes(), info.bytes());
  EXPECT_EQ(list.characters(0).created_at(), info.created_at());

  {
    grpc::ClientContext ctx;
    v1::GetCharacterRequest request;
    request.set_name("char2");
    v1::Character got;
    st = stub_->GetCharacter(&ctx, request, &got);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(got.texture_png(), real.texture_png());
    EXPECT_EQ(got.mask_png(), real.mask_png());
    EXPECT_EQ(got.rest_points_size(), 34);  // char_cfg.yaml became rest points
  }

  // Render by name, twice: both are served by the deformer Put built.
  for (int round = 1; round <= 2; ++round) {
    std::string bytes;
    st = Render(RenderByName("char2"), &bytes);
    ASSERT_TRUE(st.ok()) << st.error_message();
    const std::string path = (root_ / ("by_name" + std::to_string(round) + ".mp4")).string();
    std::ofstream(path, std::ios::binary) << bytes;
    cv::VideoCapture video(path);
    ASSERT_TRUE(video.isOpened());
    int frames = 0;
    cv::Mat img, first;
    while (video.read(img)) {
      EXPECT_EQ(img.cols, 200);
      EXPECT_EQ(img.rows, 240);
      if (frames == 0) first = img.clone();
      ++frames;
    }
    EXPECT_EQ(frames, 24);
    ASSERT_FALSE(first.empty());
    cv::Mat grey;
    cv::cvtColor(first, grey, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(grey < 150), 200);  // the drawing's ink
    EXPECT_EQ(library_->cache().hits(), round);
    EXPECT_EQ(library_->cache().misses(), 0);
  }

  ExpectCode(Put(real, false, &info), grpc::StatusCode::ALREADY_EXISTS, "char2");
  v1::RenderRequest both = RenderByName("char2");
  *both.mutable_character() = real;
  std::string ignored;
  ExpectCode(Render(both, &ignored), grpc::StatusCode::INVALID_ARGUMENT, "character_name");

  {
    grpc::ClientContext ctx;
    v1::DeleteCharacterRequest request;
    request.set_name("char2");
    v1::DeleteCharacterResponse response;
    st = stub_->DeleteCharacter(&ctx, request, &response);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  EXPECT_EQ(List().characters_size(), 0);
  EXPECT_FALSE(fs::exists(root_ / "char2"));
  ExpectCode(Render(RenderByName("char2"), &ignored), grpc::StatusCode::NOT_FOUND, "char2");
  ExpectCode(Render(RenderByName("nobody"), &ignored), grpc::StatusCode::NOT_FOUND,
             "character_name");
  {
    grpc::ClientContext ctx;
    v1::DeleteCharacterRequest request;
    request.set_name("char2");
    v1::DeleteCharacterResponse response;
    ExpectCode(stub_->DeleteCharacter(&ctx, request, &response), grpc::StatusCode::NOT_FOUND,
               "char2");
  }
  EXPECT_TRUE(Serving());
}

TEST_F(RendererCharactersTest, BadCharactersAreInvalidAndStoreNothing) {
  const std::string dir = TOONSTYLE_SHARED_FILE(kCharDir);
  v1::Character bad = RealCharacter(dir);
  bad.set_texture_png("not an image");
  v1::CharacterInfo info;
  ExpectCode(Put(bad, false, &info), grpc::StatusCode::INVALID_ARGUMENT, "character");

  v1::Character no_ink = RealCharacter(dir);  // a mask with no foreground
  const cv::Mat mask = cv::imread(dir + "/mask.png", cv::IMREAD_GRAYSCALE);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat::zeros(mask.size(), CV_8UC1), png));
  no_ink.set_mask_png(std::string(png.begin(), png.end()));
  ExpectCode(Put(no_ink, false, &info), grpc::StatusCode::INVALID_ARGUMENT, "character");

  v1::Character escaping = RealCharacter(dir);
  escaping.set_name("../outside");
  ExpectCode(Put(escaping, true, &info), grpc::StatusCode::INVALID_ARGUMENT, "character.name");

  EXPECT_EQ(List().characters_size(), 0);
  EXPECT_TRUE(fs::is_empty(root_));
  EXPECT_FALSE(fs::exists(root_.parent_path() / "outside"));
  EXPECT_TRUE(Serving());
  // Still working: a good character goes in after the bad ones.
  grpc::Status st = Put(RealCharacter(dir), false, &info);
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(List().characters_size(), 1);
}

// The cache holds `cache_entries` deformers: with two slots, a third
// character evicts the least recently used, which is rebuilt on demand; a
// replaced character is never served from its old entry.
TEST_F(RendererCharactersTest, TheDeformerCacheEvictsAndFollowsReplacements) {
  const std::string dir = TOONSTYLE_SHARED_FILE(kCharDir);
  v1::CharacterInfo info;
  for (const char* name : {"a", "b", "c"}) {
    v1::Character c = RealCharacter(dir);
    c.set_name(name);
    ASSERT_TRUE(Put(c, false, &info).ok());
  }
  EXPECT_EQ(library_->cache().size(), 2);
  ASSERT_TRUE(library_->Resolve("a").ok());  // evicted: rebuilt
  EXPECT_EQ(library_->cache().misses(), 1);
  ASSERT_TRUE(library_->Resolve("a").ok());
  EXPECT_EQ(library_->cache().hits(), 1);

  auto before = library_->Resolve("a");
  ASSERT_TRUE(before.ok());
  v1::Character moved = RealCharacter(dir);
  moved.set_name("a");
  ASSERT_TRUE(Put(moved, true, &info).ok());
  auto after = library_->Resolve("a");
  ASSERT_TRUE(after.ok());
  EXPECT_NE(before->get(), after->get());  // the replacement's own deformer
}

}  // namespace
}  // namespace toonstyle::service
