// ExtractClip through an in-process gRPC server: spineboy_walk's mp4
// uploaded in chunks with keyframes every 15 frames from ground truth is
// tracked within a bound; bad uploads are rejected with clear messages and
// the service keeps serving.
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/io/rig_clip.h"
#include "core/tracking/annotations.h"
#include "services/common/convert.h"
#include "services/common/server.h"
#include "services/extractor/extractor_service.h"
#include "tests/support/shared_data.h"
#include "toonstyle/v1/extractor.grpc.pb.h"

namespace toonstyle::service {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// What one ExtractClip call gave back.
struct Outcome {
  grpc::Status status;
  std::vector<std::string> stages;  // distinct stages in order
  v1::ExtractProgress last;
};

class ExtractClipTest : public ::testing::Test {
 protected:
  void SetUp() override { Start(ClipLimits{}); }
  void TearDown() override {
    if (server_) server_->Shutdown();
  }

  void Start(const ClipLimits& limits) {
    if (server_) server_->Shutdown();
    service_ = std::make_unique<ExtractorService>(limits,
                                                  MakeServiceLogger("extract_clip_test", "warn"));
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::Extractor::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                                       grpc::InsecureChannelCredentials()));
  }

  Outcome Call(const std::vector<v1::ClipChunk>& chunks) {
    grpc::ClientContext ctx;
    auto stream = stub_->ExtractClip(&ctx);
    for (const auto& c : chunks) {
      if (!stream->Write(c)) break;  // the server ended the call early
    }
    stream->WritesDone();
    Outcome out;
    v1::ExtractProgress p;
    while (stream->Read(&p)) {
      if (out.stages.empty() || out.stages.back() != p.stage()) out.stages.push_back(p.stage());
      out.last = p;
    }
    out.status = stream->Finish();
    return out;
  }

  static v1::ClipChunk Header(const std::string& tracker) {
    v1::ClipChunk c;
    c.mutable_header()->set_character("spineboy");
    c.mutable_header()->set_motion_class("walk");
    c.mutable_header()->set_tracker(tracker);
    return c;
  }

  static void AddVideo(const std::string& bytes, size_t chunk, std::vector<v1::ClipChunk>* out) {
    for (size_t at = 0; at < bytes.size(); at += chunk) {
      v1::ClipChunk c;
      c.set_video_chunk(bytes.substr(at, chunk));
      out->push_back(std::move(c));
    }
  }

  static v1::ClipChunk Json(const tracking::Annotations& a) {
    v1::ClipChunk c;
    c.set_annotations_json(tracking::AnnotationsToJson(a));
    return c;
  }

  static void ExpectError(const Outcome& o, grpc::StatusCode code, const std::string& substr) {
    EXPECT_EQ(o.status.error_code(), code) << o.status.error_message();
    EXPECT_THAT(o.status.error_message(), HasSubstr(substr));
  }

  // A small valid upload (4 solid frames as PNG is not possible here, so a
  // 2-keyframe interpolate call on the real clip), to show the server is up.
  void ExpectStillServing(const std::string& mp4) {
    std::vector<v1::ClipChunk> chunks = {Header("interpolate")};
    AddVideo(mp4, 1 << 20, &chunks);
    tracking::Annotations a;
    tracking::Keyframe k;
    k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, 5.0);
    a.keyframes.push_back(k);
    chunks.push_back(Json(a));
    const Outcome o = Call(chunks);
    EXPECT_TRUE(o.status.ok()) << o.status.error_message();
    EXPECT_EQ(o.last.sequence().num_frames(), 60);
  }

  std::unique_ptr<ExtractorService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::Extractor::Stub> stub_;
};

// Mean per-joint error (px) over frames that are not keyframes.
double MeanError(const SkeletonSequence& seq, const Eigen::MatrixXd& truth,
                 const tracking::Annotations& a) {
  std::vector<bool> key(truth.rows(), false);
  for (const auto& k : a.keyframes) key[k.frame] = true;
  double sum = 0;
  int count = 0;
  for (int f = 0; f < truth.rows(); ++f) {
    if (key[f]) continue;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(truth(f, 2 * j))) continue;
      sum += (seq.at(f, j) - Eigen::Vector2d(truth(f, 2 * j), truth(f, 2 * j + 1))).norm();
      ++count;
    }
  }
  return sum / std::max(count, 1);
}

TEST_F(ExtractClipTest, SpineboyWalkMp4InChunksTrackedWithinBound) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const fs::path clip_dir(dir);
  auto truth = io::ReadRigClip(clip_dir, clip_dir.parent_path() / "keypoints17_map.json");
  ASSERT_TRUE(truth.ok()) << truth.status();
  const std::string mp4 = ReadAll(clip_dir / "clip.mp4");
  const tracking::Annotations a = tracking::KeyframesFromTruth(truth->points, 15);

  std::vector<v1::ClipChunk> chunks = {Header("lk")};
  AddVideo(mp4, 64 << 10, &chunks);
  ASSERT_GT(chunks.size(), 3u);  // really in chunks
  chunks.push_back(Json(a));
  const Outcome o = Call(chunks);
  ASSERT_TRUE(o.status.ok()) << o.status.error_message();
  EXPECT_EQ(o.stages, (std::vector<std::string>{"decoding", "lk forward", "lk backward",
                                                "lk done", "done"}));
  auto seq = FromProto(o.last.sequence());
  ASSERT_TRUE(seq.ok()) << seq.status();
  EXPECT_EQ(seq->num_frames(), 60);
  EXPECT_EQ(seq->character, "spineboy");
  EXPECT_EQ(seq->motion_class, "walk");
  EXPECT_EQ(seq->space, CoordinateSpace::kImage);
  EXPECT_EQ(seq->image_width, 640);
  EXPECT_EQ(seq->image_height, 640);
  EXPECT_NEAR(seq->fps, 30.0, 1e-6);  // the container's
  const double lk = MeanError(*seq, truth->points, a);

  // The same keyframes as KeyframeAnnotation chunks, interpolate tracker.
  std::vector<v1::ClipChunk> plain = {Header("interpolate")};
  AddVideo(mp4, 64 << 10, &plain);
  for (const auto& k : a.keyframes) {
    v1::ClipChunk c;
    c.mutable_keyframe()->set_frame_index(k.frame);
    for (int j = 0; j < kNumJoints; ++j) {
      c.mutable_keyframe()->add_points(k.points(j, 0));
      c.mutable_keyframe()->add_points(k.points(j, 1));
    }
    plain.push_back(std::move(c));
  }
  const Outcome oi = Call(plain);
  ASSERT_TRUE(oi.status.ok()) << oi.status.error_message();
  auto interp = FromProto(oi.last.sequence());
  ASSERT_TRUE(interp.ok()) << interp.status();
  const double ip = MeanError(*interp, truth->points, a);
  std::printf("ExtractClip spineboy_walk mp4, keyframes every 15: lk mean %.2f px, interpolate "
              "%.2f px\n", lk, ip);
  // Measured 2026-12-15 from the mp4: lk 4.74 px, interpolate 10.27 px
  // (character height 215 px); the bound leaves about 35% margin.
  constexpr double kLkMeanBoundPx = 6.5;
  EXPECT_LT(lk, kLkMeanBoundPx);
  EXPECT_LT(lk, ip);

  // The paper's tracker through the same path: below the baseline, and the
  // tracked outlines come back per frame for the overlay.
  std::vector<v1::ClipChunk> contour = {Header("contour")};
  AddVideo(mp4, 64 << 10, &contour);
  contour.push_back(Json(a));
  const Outcome oc = Call(contour);
  ASSERT_TRUE(oc.status.ok()) << oc.status.error_message();
  auto cs = FromProto(oc.last.sequence());
  ASSERT_TRUE(cs.ok()) << cs.status();
  const double ce = MeanError(*cs, truth->points, a);
  std::printf("ExtractClip spineboy_walk mp4, keyframes every 15: contour mean %.2f px\n", ce);
  // Measured 2026-12-15: contour 2.96 px; bound with 50% margin.
  constexpr double kContourMeanBoundPx = 4.5;
  EXPECT_LT(ce, kContourMeanBoundPx);
  EXPECT_LT(ce, lk);
  ASSERT_EQ(oc.last.curves_size(), 60);
  int drawn = 0;
  for (const auto& frame : oc.last.curves()) {
    for (const auto& line : frame.curves()) drawn += line.xy_size() >= 4;
  }
  EXPECT_GE(drawn, 60) << "every frame should carry at least one outline polyline";
  EXPECT_FALSE(oc.last.curves_omitted());

  // Curves beyond the message budget are left out, and said so.
  ClipLimits small;
  small.max_curve_bytes = 1000;
  Start(small);
  const Outcome omitted = Call(contour);
  ASSERT_TRUE(omitted.status.ok()) << omitted.status.error_message();
  EXPECT_EQ(omitted.last.curves_size(), 0);
  EXPECT_TRUE(omitted.last.curves_omitted());
  EXPECT_EQ(omitted.last.sequence().num_frames(), 60);
}

// The uploads' temp dirs go to a private TMPDIR, so the check below sees
// only this test's (other test processes upload clips at the same time).
class PrivateTmpDir {
 public:
  PrivateTmpDir() : path_(fs::path(::testing::TempDir()) / ("extract_tmp_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
    if (const char* old = std::getenv("TMPDIR")) old_ = old;
    ::setenv("TMPDIR", path_.c_str(), 1);
  }
  ~PrivateTmpDir() {
    if (old_) {
      ::setenv("TMPDIR", old_->c_str(), 1);
    } else {
      ::unsetenv("TMPDIR");
    }
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::optional<std::string> old_;
};

TEST_F(ExtractClipTest, BadUploadsAreRejectedClearlyAndTheServiceStaysUp) {
  const PrivateTmpDir tmp;
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const fs::path clip_dir(dir);
  const std::string mp4 = ReadAll(clip_dir / "clip.mp4");
  tracking::Annotations one;
  tracking::Keyframe k;
  k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, 100.0);
  one.keyframes.push_back(k);

  {  // not a video
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(std::string(5000, 'x'), 1024, &c);
    c.push_back(Json(one));
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT, "not a video");
  }
  {  // zero frames: a header and annotations only
    ExpectError(Call({Header("lk"), Json(one)}), grpc::StatusCode::INVALID_ARGUMENT,
                "no frame and no video_chunk");
  }
  {  // truncated mp4 (its index is at the end)
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(mp4.substr(0, mp4.size() / 2), 32 << 10, &c);
    c.push_back(Json(one));
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT, "video:");
  }
  {  // keyframe outside the clip
    tracking::Annotations late = one;
    late.keyframes[0].frame = 60;
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(mp4, 1 << 20, &c);
    c.push_back(Json(late));
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT,
                "keyframes[0].frame: 60 is outside the clip's frames [0, 60)");
  }
  {  // annotations with missing points: 16 of 17 in the JSON, 33 values in a chunk
    std::string json = R"({"format": "toonstyle.annotations", "version": 1, "keyframes": [)"
                       R"({"frame": 0, "points": [)";
    for (int p = 0; p < 16; ++p) json += (p ? ", " : "") + std::string("[100, 100]");
    json += "]}]}";
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(mp4, 1 << 20, &c);
    v1::ClipChunk j;
    j.set_annotations_json(json);
    c.push_back(j);
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT,
                "annotations_json: keyframes[0].points: expected 17 entries");
    v1::ClipChunk key;
    key.mutable_keyframe()->set_frame_index(3);
    for (int i = 0; i < 33; ++i) key.mutable_keyframe()->add_points(1.0);
    ExpectError(Call({Header("lk"), key}), grpc::StatusCode::INVALID_ARGUMENT,
                "keyframe 3 has 33 values; expected 34");
  }
  {  // no annotations at all
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(mp4, 1 << 20, &c);
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT, "no annotations");
  }
  {  // frames and video together
    v1::ClipChunk frame;
    frame.set_frame("not decoded: rejected first");
    std::vector<v1::ClipChunk> c = {Header("lk")};
    AddVideo(mp4.substr(0, 100), 100, &c);
    c.push_back(frame);
    ExpectError(Call(c), grpc::StatusCode::INVALID_ARGUMENT, "frames or a video, not both");
  }
  {  // unknown tracker
    ExpectError(Call({Header("optical")}), grpc::StatusCode::INVALID_ARGUMENT,
                "known trackers: interpolate, lk");
  }
  {  // a tracker option the tracker does not have, and one out of range
    v1::ClipChunk h = Header("lk");
    (*h.mutable_header()->mutable_tracker_options())["windowsize"] = 21;
    ExpectError(Call({h}), grpc::StatusCode::INVALID_ARGUMENT,
                "header.tracker_options: tracker option 'windowsize' is unknown for lk");
    v1::ClipChunk r = Header("lk");
    (*r.mutable_header()->mutable_tracker_options())["window_size"] = 2;
    ExpectError(Call({r}), grpc::StatusCode::INVALID_ARGUMENT, "window_size");
  }
  ExpectStillServing(mp4);
  // Every upload's temporary directory is gone, failed ones included.
  ASSERT_EQ(fs::temp_directory_path(), tmp.path());
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(e.path().filename().string().rfind("toonstyle-clip-", 0), std::string::npos)
        << e.path();
  }
}

// The client gets CANCELLED at once; the server stops at its tracker's next
// progress call (per segment for contour) and keeps serving.
TEST_F(ExtractClipTest, ClientCancelEndsTheCallAndTheServiceStaysUp) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const std::string mp4 = ReadAll(fs::path(dir) / "clip.mp4");
  tracking::Annotations a;
  tracking::Keyframe k;
  k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, 320.0);
  a.keyframes.push_back(k);
  grpc::ClientContext ctx;
  auto stream = stub_->ExtractClip(&ctx);
  std::vector<v1::ClipChunk> chunks = {Header("contour")};
  AddVideo(mp4, 64 << 10, &chunks);
  chunks.push_back(Json(a));
  for (const auto& c : chunks) ASSERT_TRUE(stream->Write(c));
  stream->WritesDone();
  v1::ExtractProgress p;
  bool tracking_started = false;
  while (stream->Read(&p)) {
    if (p.stage() != "decoding") {
      tracking_started = true;
      ctx.TryCancel();
      break;
    }
  }
  EXPECT_TRUE(tracking_started);
  const auto cancelled_at = std::chrono::steady_clock::now();
  while (stream->Read(&p)) {
  }
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - cancelled_at, std::chrono::seconds(2));
  ExpectStillServing(mp4);
}

TEST_F(ExtractClipTest, LimitsAreResourceExhausted) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const std::string mp4 = ReadAll(fs::path(dir) / "clip.mp4");
  tracking::Annotations one;
  tracking::Keyframe k;
  k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, 100.0);
  one.keyframes.push_back(k);
  auto upload = [&] {
    std::vector<v1::ClipChunk> c = {Header("interpolate")};
    AddVideo(mp4, 64 << 10, &c);
    c.push_back(Json(one));
    return Call(c);
  };
  ClipLimits bytes;
  bytes.max_upload_bytes = 100'000;
  Start(bytes);
  ExpectError(upload(), grpc::StatusCode::RESOURCE_EXHAUSTED, "exceeds 100000 bytes");
  ClipLimits frames;
  frames.max_frames = 59;
  Start(frames);
  ExpectError(upload(), grpc::StatusCode::RESOURCE_EXHAUSTED, "60 frames; at most 59");
  ClipLimits side;
  side.max_side = 600;
  Start(side);
  ExpectError(upload(), grpc::StatusCode::RESOURCE_EXHAUSTED, "640 x 640");
  ClipLimits decoded;
  decoded.max_decoded_bytes = 640 * 640 * 3 * 10;
  Start(decoded);
  ExpectError(upload(), grpc::StatusCode::RESOURCE_EXHAUSTED, "bytes of decoded frames");
  Start(ClipLimits{});
  ExpectStillServing(mp4);
}

TEST(ClipExtractionCancel, ProgressFalseCancelsDecodingAndTracking) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const std::string mp4 = ReadAll(fs::path(dir) / "clip.mp4");
  for (const std::string stage : {"decoding", "lk forward"}) {
    ClipExtraction x;
    v1::ClipChunk h;
    h.mutable_header()->set_tracker("lk");
    ASSERT_TRUE(x.Accept(h).ok());
    v1::ClipChunk v;
    v.set_video_chunk(mp4);
    ASSERT_TRUE(x.Accept(v).ok());
    tracking::Annotations a;
    tracking::Keyframe k;
    k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, 320.0);
    a.keyframes.push_back(k);
    v1::ClipChunk j;
    j.set_annotations_json(tracking::AnnotationsToJson(a));
    ASSERT_TRUE(x.Accept(j).ok());
    auto r = x.Finish([&](int, int, std::string_view s) { return s != stage; });
    EXPECT_EQ(r.status().code(), absl::StatusCode::kCancelled) << stage << ": " << r.status();
  }
}

}  // namespace
}  // namespace toonstyle::service
