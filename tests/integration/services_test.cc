// Integration: the three real service binaries on loopback (ephemeral ports),
// driven by the real `toonstyle` CLI and by raw gRPC calls.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <thread>

#include "core/io/bvh_import.h"
#include "core/io/rig_clip.h"
#include "core/sample/motion_generator.h"
#include "core/skeleton/sequence_io.h"
#include "core/tracking/annotations.h"
#include "services/common/convert.h"
#include "tests/integration/cluster.h"
#include "tests/support/shared_data.h"
#include "toonstyle/v1/extractor.grpc.pb.h"
#include "toonstyle/v1/model.grpc.pb.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::testing {
namespace {

namespace fs = std::filesystem;

int CountVideoFrames(const fs::path& file) {
  cv::VideoCapture cap(file.string());
  if (!cap.isOpened()) return -1;
  int n = 0;
  cv::Mat frame;
  while (cap.read(frame)) ++n;
  return n;
}

CommandResult Cli(const ServiceCluster& cluster, std::vector<std::string> args) {
  args.insert(args.begin(), TOONSTYLE_CLI_BIN);
  return RunCommand(args, cluster.ClientEnv());
}

void ExpectCleanStop(ServiceCluster& cluster) {
  const auto codes = cluster.Stop();
  for (const auto& [name, code] : codes) {
    EXPECT_EQ(code, 0) << name << " did not drain cleanly on SIGTERM; log:\n"
                       << cluster.Logs(name);
  }
  // Each service logged its drain (NOT_SERVING before shutdown).
  for (const char* name : {"extractor", "model", "renderer"}) {
    EXPECT_NE(cluster.Logs(name).find("event=draining"), std::string::npos)
        << name << " log has no drain record:\n" << cluster.Logs(name);
  }
}

// Bandai clips of the first two contents (in name order) for three styles
// that have both: a small, labelled, real training set.
std::vector<fs::path> PickBandaiClips(const fs::path& dir, std::vector<std::string>* styles,
                                      std::vector<std::string>* contents) {
  std::map<std::string, std::map<std::string, fs::path>> by_content;  // content -> style -> file
  std::vector<fs::path> all;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".bvh") all.push_back(e.path());
  }
  std::sort(all.begin(), all.end());
  for (const auto& p : all) {
    auto labels = io::ParseLabeledClipName(p.stem().string());
    if (!labels.ok()) continue;
    by_content[labels->content].emplace(labels->style, p);
  }
  std::vector<fs::path> out;
  if (by_content.size() < 2) return out;
  auto it = by_content.begin();
  const auto& a = it->second;
  const auto& b = (++it)->second;
  contents->push_back(by_content.begin()->first);
  contents->push_back(it->first);
  for (const auto& [style, file] : a) {
    if (b.count(style) && styles->size() < 3) styles->push_back(style);
  }
  for (const auto& s : *styles) {
    out.push_back(a.at(s));
    out.push_back(b.at(s));
  }
  return out;
}

TEST(ServicesEndToEnd, BandaiClipsFlowThroughTheCli) {
  const std::string bandai = TOONSTYLE_SHARED_FILE("data/bandai1");
  ServiceCluster cluster(WorkDir("bandai"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;

  std::vector<std::string> styles, contents;
  const auto clips = PickBandaiClips(bandai, &styles, &contents);
  ASSERT_EQ(clips.size(), 6u);

  std::vector<std::string> add = {"dataset", "add", "bandai", "--create"};
  for (const auto& c : clips) add.push_back(c.string());
  auto r = Cli(cluster, add);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  r = Cli(cluster, {"dataset", "show", "bandai"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const auto& s : styles) EXPECT_NE(r.output.find(s), std::string::npos) << r.output;

  r = Cli(cluster, {"train", "--dataset", "bandai", "--model", "bandai", "--rank", "12",
                    "--max-iter", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");

  r = Cli(cluster, {"models", "list"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("bandai"), std::string::npos) << r.output;

  const fs::path src = cluster.work() / "src.json";
  r = Cli(cluster, {"import", clips[0].string(), "-o", src.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto source = ReadSequenceFile(src);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_EQ(source->character, styles[0]);
  EXPECT_EQ(source->motion_class, contents[0]);

  const fs::path out = cluster.work() / "translated.json";
  r = Cli(cluster, {"translate", "--model", "bandai", "--source", src.string(), "--from",
                    styles[0], "--to", styles[1], "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");
  auto translated = ReadSequenceFile(out);
  ASSERT_TRUE(translated.ok()) << translated.status();
  EXPECT_EQ(translated->num_frames(), source->num_frames());
  EXPECT_EQ(translated->character, styles[1]);
  EXPECT_TRUE(IsComplete(*translated));
  // The translation is not the copy: it moved the key points.
  EXPECT_GT((translated->points - source->points).cwiseAbs().mean(), 1e-3);

  const fs::path video = cluster.work() / "compare.mp4";
  r = Cli(cluster, {"render", src.string(), out.string(), "-o", video.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("renderer");
  EXPECT_EQ(CountVideoFrames(video), source->num_frames());

  // A failing command exits non-zero with a message, and nothing went down.
  r = Cli(cluster, {"translate", "--model", "no-such-model", "--source", src.string(),
                    "--from", styles[0], "--to", styles[1], "-o", out.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no-such-model"), std::string::npos) << r.output;
  for (const char* s : {"extractor", "model", "renderer"}) EXPECT_TRUE(cluster.Alive(s)) << s;
  ExpectCleanStop(cluster);
}

// Issue 9's loop: cartoon clips (mp4) with keyframes every 15 frames go in
// through `toonstyle extract`, the sequences (and an overlay video) come out,
// train with Bandai clips of the same motions and translate like any other;
// a file that is not a video is a clear error and the services stay up.
TEST(ServicesEndToEnd, CartoonClipsExtractedThroughTheCliTrainAndTranslate) {
  const std::string clips = TOONSTYLE_SHARED_FILE("data/clips");
  const std::string bandai = TOONSTYLE_SHARED_FILE("data/bandai1");
  ServiceCluster cluster(WorkDir("extract"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  std::vector<std::string> add = {"dataset", "add", "cartoon", "--create"};
  for (const std::string motion : {"walk", "run"}) {
    const fs::path dir = fs::path(clips) / ("spineboy_" + motion);
    auto truth = io::ReadRigClip(dir, fs::path(clips) / "keypoints17_map.json");
    ASSERT_TRUE(truth.ok()) << truth.status();
    const fs::path keys = cluster.work() / (motion + "_keys.json");
    std::ofstream(keys) << tracking::AnnotationsToJson(tracking::KeyframesFromTruth(truth->points, 15));
    const fs::path out = cluster.work() / ("spineboy_" + motion + ".json");
    const fs::path overlay = cluster.work() / ("spineboy_" + motion + "_overlay.mp4");
    auto r = Cli(cluster, {"extract", (dir / "clip.mp4").string(), "--annotations", keys.string(),
                           "-o", out.string(), "--tracker", "lk", "--overlay", overlay.string(),
                           "--character", "spineboy", "--class", motion});
    ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("extractor");
    auto seq = ReadSequenceFile(out);
    ASSERT_TRUE(seq.ok()) << seq.status();
    EXPECT_EQ(seq->num_frames(), truth->num_frames());
    EXPECT_EQ(seq->character, "spineboy");
    EXPECT_EQ(seq->motion_class, motion);
    EXPECT_EQ(CountVideoFrames(overlay), truth->num_frames());
    add.push_back(out.string());
    for (const char* style : {"active", "angry"}) {
      add.push_back((fs::path(bandai) / ("dataset-1_" + motion + "_" + style + "_001.bvh")).string());
    }
  }
  auto r = Cli(cluster, add);
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");
  r = Cli(cluster, {"train", "--dataset", "cartoon", "--model", "cartoon", "--rank", "12",
                    "--max-iter", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");
  const fs::path src = cluster.work() / "spineboy_walk.json";
  const fs::path out = cluster.work() / "spineboy_walk_active.json";
  r = Cli(cluster, {"translate", "--model", "cartoon", "--source", src.string(), "--from",
                    "spineboy", "--to", "active", "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");
  auto translated = ReadSequenceFile(out);
  ASSERT_TRUE(translated.ok()) << translated.status();
  EXPECT_EQ(translated->num_frames(), 60);
  EXPECT_EQ(translated->character, "active");

  const fs::path junk = cluster.work() / "junk.mp4";
  std::ofstream(junk) << std::string(10000, 'j');
  r = Cli(cluster, {"extract", junk.string(), "--annotations",
                    (cluster.work() / "walk_keys.json").string(), "-o",
                    (cluster.work() / "junk.json").string(), "--tracker", "lk"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not a video"), std::string::npos) << r.output;
  for (const char* s : {"extractor", "model", "renderer"}) EXPECT_TRUE(cluster.Alive(s)) << s;
  ExpectCleanStop(cluster);
}

// A drawn character stored once, used by name from a BVH (imported with its
// depth) to GIF and RGBA PNG frames with depth and bend keys, surviving a
// restart of the services; deleted, it is NOT_FOUND by name.
TEST(ServicesEndToEnd, StoredDrawnCharacterRendersABvhThroughTheCli) {
  const std::string character = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char4");
  const std::string motion = TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/jumping_jacks.bvh");
  ServiceCluster cluster(WorkDir("characters"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto r = Cli(cluster, {"character", "put", "hero", character});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("renderer");
  r = Cli(cluster, {"character", "list"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("hero"), std::string::npos) << r.output;

  // Restarted: the store is on disk.
  cluster.Stop();
  ASSERT_TRUE(cluster.Start(&error)) << error;
  const fs::path gif = cluster.work() / "hero.gif";
  r = Cli(cluster, {"render", motion, "--stored", "hero", "--width", "160", "--height", "160", "--depth",
                    "10:40:l_forearm,l_upper_arm,torso", "--bend", "0:r_forearm:0.5,0.2", "-o", gif.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("renderer") << cluster.Logs("extractor");
  EXPECT_EQ(CountVideoFrames(gif), 125);  // jumping_jacks.bvh has 125 frames
  const fs::path frames = cluster.work() / "frames/";
  r = Cli(cluster, {"render", motion, "--stored", "hero", "--width", "120", "--height", "120", "--transparent",
                    "-o", frames.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("renderer");
  const cv::Mat png = cv::imread((frames / "frame_00000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.channels(), 4);
  EXPECT_EQ(png.at<cv::Vec4b>(0, 0)[3], 0);  // background is transparent

  r = Cli(cluster, {"character", "delete", "hero"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = Cli(cluster, {"render", motion, "--stored", "hero", "-o", gif.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("hero"), std::string::npos) << r.output;
  for (const char* s : {"extractor", "model", "renderer"}) EXPECT_TRUE(cluster.Alive(s)) << s;
  ExpectCleanStop(cluster);
}

TEST(ServicesEndToEnd, DemoRunsOnGeneratedSampleData) {
  ServiceCluster cluster(WorkDir("demo"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  const fs::path out = cluster.work() / "demo";
  auto r = Cli(cluster, {"demo", "--out", out.string(), "--quick"});
  ASSERT_EQ(r.exit_code, 0) << r.output << cluster.Logs("model");
  EXPECT_GT(CountVideoFrames(out / "demo.mp4"), 10) << r.output;
  ExpectCleanStop(cluster);
}

TEST(ServicesEndToEnd, BadRequestsGetClearErrorsAndServicesStayUp) {
  ServiceCluster cluster(WorkDir("bad"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto extractor = v1::Extractor::NewStub(cluster.Channel("extractor"));
  auto model = v1::ModelService::NewStub(cluster.Channel("model"));
  auto renderer = v1::Renderer::NewStub(cluster.Channel("renderer"));

  {  // truncated BVH
    v1::ImportMotionRequest req;
    req.set_format(v1::MOTION_FORMAT_BVH);
    req.set_file_name("broken.bvh");
    req.set_content("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n");
    v1::ImportMotionResponse resp;
    auto st = Call(&v1::Extractor::Stub::ImportMotion, extractor.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("broken.bvh"), std::string::npos) << st.error_message();
  }
  {  // garbage JSON for COCO
    v1::ImportMotionRequest req;
    req.set_format(v1::MOTION_FORMAT_COCO);
    req.set_content("{\"annotations\": [ {\"keypoints\": [1, 2");
    v1::ImportMotionResponse resp;
    auto st = Call(&v1::Extractor::Stub::ImportMotion, extractor.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  }
  {  // unknown model
    v1::TranslateRequest req;
    req.set_model("nope");
    req.set_target_character("x");
    *req.mutable_source() = service::ToProto((*sample::GenerateSampleLibrary({}))[0]);
    v1::TranslateResponse resp;
    auto st = Call(&v1::ModelService::Stub::Translate, model.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND) << st.error_message();
    EXPECT_NE(st.error_message().find("nope"), std::string::npos) << st.error_message();
  }
  {  // wrong number of point values
    v1::AddSequencesRequest req;
    req.set_dataset("d");
    req.set_create_if_missing(true);
    auto* s = req.add_sequences();
    s->set_character("a");
    s->set_motion_class("b");
    s->set_fps(30);
    s->set_num_frames(2);
    for (int i = 0; i < 67; ++i) s->add_points(1.0);
    v1::AddSequencesResponse resp;
    auto st = Call(&v1::ModelService::Stub::AddSequences, model.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("points"), std::string::npos) << st.error_message();
  }
  {  // NaN in training data
    v1::AddSequencesRequest req;
    req.set_dataset("d");
    req.set_create_if_missing(true);
    auto seq = (*sample::GenerateSampleLibrary({}))[0];
    seq.points(4, 6) = std::numeric_limits<double>::quiet_NaN();
    seq.points(4, 7) = std::numeric_limits<double>::quiet_NaN();
    seq.confidence(4, 3) = 0;
    *req.add_sequences() = service::ToProto(seq);
    v1::AddSequencesResponse resp;
    auto st = Call(&v1::ModelService::Stub::AddSequences, model.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("frame 4"), std::string::npos) << st.error_message();
  }
  {  // unknown dataset, bad options, bad model name
    v1::GetDatasetRequest req;
    req.set_name("missing");
    v1::GetDatasetResponse resp;
    auto st = Call(&v1::ModelService::Stub::GetDataset, model.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND) << st.error_message();
    v1::TrainRequest train;
    train.set_dataset("missing");
    train.set_model("m");
    v1::StartTrainingResponse tr;
    st = Call(&v1::ModelService::Stub::StartTraining, model.get(), train, &tr);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND) << st.error_message();
    train.mutable_options()->set_rank(-3);
    st = Call(&v1::ModelService::Stub::StartTraining, model.get(), train, &tr);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    v1::GetModelRequest gm;
    gm.set_name("../etc");
    v1::GetModelResponse gmr;
    st = Call(&v1::ModelService::Stub::GetModel, model.get(), gm, &gmr);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  }
  {  // empty sequence to render
    v1::RenderRequest req;
    v1::RenderChunk chunk;
    grpc::ClientContext ctx;
    auto reader = renderer->Render(&ctx, req);
    while (reader->Read(&chunk)) {
    }
    auto st = reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  }
  for (const char* s : {"extractor", "model", "renderer"}) {
    EXPECT_TRUE(cluster.Alive(s)) << s;
    EXPECT_EQ(cluster.Health(s), "SERVING") << s;
  }
  ExpectCleanStop(cluster);
}

TEST(ServicesEndToEnd, JobsOutliveWatchersAndCorruptVersionsAreRefused) {
  ServiceCluster cluster(WorkDir("jobs"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto model = v1::ModelService::NewStub(cluster.Channel("model"));

  v1::AddSequencesRequest add;
  add.set_dataset("sample");
  add.set_create_if_missing(true);
  const auto lib = *sample::GenerateSampleLibrary({});
  for (const auto& s : lib) *add.add_sequences() = service::ToProto(s);
  v1::AddSequencesResponse added;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::AddSequences, model.get(), add, &added).ok());
  EXPECT_EQ(added.dataset().num_sequences(), static_cast<int>(lib.size()));

  v1::TrainRequest train;
  train.set_dataset("sample");
  train.set_model("m");
  train.mutable_options()->set_rank(10);
  train.mutable_options()->set_max_iter(100);
  v1::StartTrainingResponse started;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), train, &started).ok());
  {  // a watcher that goes away after the first event
    grpc::ClientContext ctx;
    v1::WatchJobRequest w;
    w.set_id(started.job().id());
    auto reader = model->WatchJob(&ctx, w);
    v1::JobEvent ev;
    EXPECT_TRUE(reader->Read(&ev));
    ctx.TryCancel();
    while (reader->Read(&ev)) {
    }
    reader->Finish();
  }
  v1::Job job = WaitForJob(model.get(), started.job().id());
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.message();
  EXPECT_EQ(job.version(), 1);

  // Version 2, then corrupt it on disk: explicit loads are refused, the
  // latest-version path keeps serving version 1.
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), train, &started).ok());
  job = WaitForJob(model.get(), started.job().id());
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.message();
  ASSERT_EQ(job.version(), 2);
  const fs::path v2 = cluster.data_dir() / "models" / "m" / "2" / "V_000.npy";
  ASSERT_TRUE(fs::exists(v2));
  {
    std::fstream f(v2, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.write("\x7f\x7f\x7f\x7f", 4);
  }
  v1::GetModelRequest gm;
  gm.set_name("m");
  gm.set_version(2);
  v1::GetModelResponse gmr;
  auto st = Call(&v1::ModelService::Stub::GetModel, model.get(), gm, &gmr);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DATA_LOSS) << st.error_message();
  v1::TranslateRequest tr;
  tr.set_model("m");
  *tr.mutable_source() = service::ToProto(lib[0]);
  tr.set_target_character(lib.back().character);
  v1::TranslateResponse trr;
  st = Call(&v1::ModelService::Stub::Translate, model.get(), tr, &trr);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(trr.sequence().num_frames(), lib[0].num_frames());
  EXPECT_EQ(trr.sequence().character(), lib.back().character);

  // Cancelling a long job (the most iterations the server allows per stage).
  train.mutable_options()->set_max_iter(20000);
  train.mutable_options()->set_pooled_iter(20000);
  train.mutable_options()->set_tol(1e-300);
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), train, &started).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  v1::CancelJobRequest cancel;
  cancel.set_id(started.job().id());
  v1::Job cancelled;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::CancelJob, model.get(), cancel, &cancelled).ok());
  job = WaitForJob(model.get(), started.job().id());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED) << job.message();
  ExpectCleanStop(cluster);
}

}  // namespace
}  // namespace toonstyle::testing
