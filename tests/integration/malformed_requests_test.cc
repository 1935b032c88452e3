// Integration: a corpus of malformed requests (issue 10) against the three
// real service binaries. Every case names the RPC and what is wrong with it
// (truncated, NaN / inf, wrong counts, absurd sizes, over the message limit,
// streams cut mid-way, 1 ms deadlines, unknown names, bad names) and expects
// one status code and a message substring naming the problem; afterwards
// every service still answers its health check SERVING.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "core/sample/motion_generator.h"
#include "core/skeleton/sequence_io.h"
#include "services/common/convert.h"
#include "tests/integration/cluster.h"
#include "toonstyle/v1/extractor.grpc.pb.h"
#include "toonstyle/v1/model.grpc.pb.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::testing {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Stubs {
  std::unique_ptr<v1::Extractor::Stub> extractor;
  std::unique_ptr<v1::ModelService::Stub> model;
  std::unique_ptr<v1::Renderer::Stub> renderer;
};

// One malformed request: `call` sends it and returns the status.
struct Case {
  std::string name;
  std::function<grpc::Status(Stubs&)> call;
  grpc::StatusCode code;
  std::string substring;  // in the message
};

void SetDeadline(grpc::ClientContext* ctx, std::chrono::milliseconds ms) {
  ctx->set_deadline(std::chrono::system_clock::now() + ms);
}

template <typename Stub, typename Req, typename Resp>
grpc::Status Unary(grpc::Status (Stub::*method)(grpc::ClientContext*, const Req&, Resp*),
                   Stub* stub, const Req& req,
                   std::chrono::milliseconds deadline = std::chrono::seconds(30)) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, deadline);
  Resp resp;
  return (stub->*method)(&ctx, req, &resp);
}

grpc::Status Import(Stubs& s, const v1::ImportMotionRequest& req,
                    std::chrono::milliseconds deadline = std::chrono::seconds(30)) {
  return Unary(&v1::Extractor::Stub::ImportMotion, s.extractor.get(), req, deadline);
}

// Reads a render until it ends; cancels after `cancel_after` chunks (-1 = never).
grpc::Status RenderStatus(Stubs& s, const v1::RenderRequest& req,
                          std::chrono::milliseconds deadline = std::chrono::seconds(60),
                          int cancel_after = -1) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, deadline);
  auto reader = s.renderer->Render(&ctx, req);
  v1::RenderChunk chunk;
  int n = 0;
  while (reader->Read(&chunk)) {
    if (++n == cancel_after) ctx.TryCancel();
  }
  return reader->Finish();
}

// Sends the chunks of an ExtractClip; `cancel` cuts the stream after them
// instead of closing it.
grpc::Status ExtractStatus(Stubs& s, const std::vector<v1::ClipChunk>& chunks, bool cancel = false,
                           std::chrono::milliseconds deadline = std::chrono::seconds(30)) {
  grpc::ClientContext ctx;
  SetDeadline(&ctx, deadline);
  // A short deadline passes before the first message goes out.
  if (deadline < std::chrono::milliseconds(10)) std::this_thread::sleep_for(2 * deadline);
  auto stream = s.extractor->ExtractClip(&ctx);
  for (const auto& c : chunks) {
    if (!stream->Write(c)) break;
  }
  if (cancel) {
    ctx.TryCancel();
  } else {
    stream->WritesDone();
  }
  v1::ExtractProgress p;
  while (stream->Read(&p)) {
  }
  return stream->Finish();
}

v1::ImportMotionRequest BvhRequest(const std::string& text) {
  v1::ImportMotionRequest req;
  req.set_format(v1::MOTION_FORMAT_BVH);
  req.set_file_name("bad.bvh");
  req.set_content(text);
  return req;
}

// A one-joint BVH with three rotation channels and `rows` as its motion.
std::string TinyBvh(const std::string& offset, int frames, const std::string& rows) {
  return "HIERARCHY\nROOT Hips\n{\n  OFFSET " + offset +
         "\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n"
         "}\nMOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.033\n" + rows;
}

std::string TinyBvh(int frames, const std::string& rows) { return TinyBvh("0 0 0", frames, rows); }

v1::ImportMotionRequest OpenPose(double min_confidence, int person = 0) {
  v1::ImportMotionRequest req;
  req.set_format(v1::MOTION_FORMAT_OPENPOSE);
  req.set_file_name("pose.json");
  req.set_content(R"({"version": 1.3, "people": []})");
  req.set_min_confidence(min_confidence);
  req.set_person_index(person);
  return req;
}

SkeletonSequence SampleClip() {
  static const std::vector<SkeletonSequence> library = *sample::GenerateSampleLibrary({});
  return library[0];
}

v1::SkeletonSequence SampleProto() { return service::ToProto(SampleClip()); }

// The sample clip with one value replaced (frame 3, joint 5 x).
v1::SkeletonSequence WithPoint(double x, double y) {
  v1::SkeletonSequence s = SampleProto();
  s.set_points(3 * 34 + 10, x);
  s.set_points(3 * 34 + 11, y);
  return s;
}

grpc::Status Add(Stubs& s, const v1::SkeletonSequence& seq, const std::string& dataset = "d") {
  v1::AddSequencesRequest req;
  req.set_dataset(dataset);
  req.set_create_if_missing(true);
  *req.add_sequences() = seq;
  return Unary(&v1::ModelService::Stub::AddSequences, s.model.get(), req);
}

// A training request on the corpus's dataset with `edit` applied.
grpc::Status Train(Stubs& s, const std::function<void(v1::NnsfOptions*)>& edit,
                   const std::string& dataset = "corpus") {
  v1::TrainRequest req;
  req.set_dataset(dataset);
  req.set_model("m");
  edit(req.mutable_options());
  return Unary(&v1::ModelService::Stub::StartTraining, s.model.get(), req);
}

grpc::Status Translate(Stubs& s, const std::function<void(v1::TranslateRequest*)>& edit,
                       std::chrono::milliseconds deadline = std::chrono::seconds(30)) {
  v1::TranslateRequest req;
  req.set_model("corpus");
  *req.mutable_source() = SampleProto();
  req.set_source_character(SampleClip().character);
  req.set_target_character(SampleClip().character);
  edit(&req);
  return Unary(&v1::ModelService::Stub::Translate, s.model.get(), req, deadline);
}

grpc::Status Encode(Stubs& s, const std::function<void(v1::EncodeRequest*)>& edit) {
  v1::EncodeRequest req;
  req.set_model("corpus");
  *req.mutable_sequence() = SampleProto();
  req.set_character(SampleClip().character);
  edit(&req);
  return Unary(&v1::ModelService::Stub::Encode, s.model.get(), req);
}

v1::RenderRequest RenderOf(const v1::SkeletonSequence& seq) {
  v1::RenderRequest req;
  *req.mutable_sequence() = seq;
  req.set_format(v1::OUTPUT_FORMAT_PNG_SEQUENCE);
  req.mutable_style()->set_width(64);
  req.mutable_style()->set_height(64);
  return req;
}

grpc::Status Render(Stubs& s, const std::function<void(v1::RenderRequest*)>& edit) {
  v1::RenderRequest req = RenderOf(SampleProto());
  edit(&req);
  return RenderStatus(s, req);
}

// A sequence that claims `frames` frames and carries no points: the limits
// must refuse it from the count alone.
v1::SkeletonSequence Claimed(int frames) {
  v1::SkeletonSequence s;
  s.set_num_frames(frames);
  s.set_fps(30);
  return s;
}

v1::ClipChunk Header(int width = 0, const std::string& tracker = "") {
  v1::ClipChunk c;
  c.mutable_header()->set_width(width);
  c.mutable_header()->set_height(width);
  c.mutable_header()->set_tracker(tracker);
  return c;
}

// The first bytes of a PNG declaring w x h: a decompression bomb's header.
std::string PngHeader(uint32_t w, uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (uint32_t v : {w, h}) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xFF));
  }
  return s + std::string("\x08\x06\0\0\0", 5) + std::string(64, '\0');
}

v1::ClipChunk Frame(const std::string& bytes) {
  v1::ClipChunk c;
  c.set_frame(bytes);
  return c;
}

std::vector<Case> Corpus() {
  using grpc::StatusCode;
  const StatusCode kInvalid = StatusCode::INVALID_ARGUMENT;
  const StatusCode kExhausted = StatusCode::RESOURCE_EXHAUSTED;
  const StatusCode kNotFound = StatusCode::NOT_FOUND;
  const StatusCode kDeadline = StatusCode::DEADLINE_EXCEEDED;
  const StatusCode kCancelled = StatusCode::CANCELLED;
  const std::string good_row = "0 0 0\n";
  std::vector<Case> c;
  auto add = [&](std::string name, std::function<grpc::Status(Stubs&)> call, StatusCode code,
                 std::string substring) {
    c.push_back({std::move(name), std::move(call), code, std::move(substring)});
  };
  auto import = [&](std::string name, v1::ImportMotionRequest req, StatusCode code,
                    std::string substring) {
    add(std::move(name), [req](Stubs& s) { return Import(s, req); }, code, std::move(substring));
  };

  // --- Extractor.ImportMotion
  import("bvh truncated hierarchy", BvhRequest("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"),
         kInvalid, "bad.bvh");
  import("bvh motion value 1e308", BvhRequest(TinyBvh(1, "0 1e308 0\n")), kInvalid,
         "out of range");
  import("bvh 1e308 names the joint and channel", BvhRequest(TinyBvh(1, "0 1e308 0\n")),
         kInvalid, "joint 'Hips' Xrotation");
  import("bvh offset 1e308", BvhRequest(TinyBvh("0 1e308 0", 1, good_row)), kInvalid,
         "OFFSET of 'Hips'");
  import("bvh value nan", BvhRequest(TinyBvh(1, "0 nan 0\n")), kInvalid, "non-finite");
  import("bvh value inf", BvhRequest(TinyBvh(1, "inf 0 0\n")), kInvalid, "non-finite");
  import("bvh Frames: 0", BvhRequest(TinyBvh(0, "")), kInvalid, "Frames: 0");
  import("bvh Frames: -1", BvhRequest(TinyBvh(-1, "")), kInvalid, "non-negative integer");
  import("bvh fewer rows than Frames", BvhRequest(TinyBvh(5, good_row + good_row)), kInvalid,
         "truncated motion");
  import("bvh row with too few values", BvhRequest(TinyBvh(1, "0 0\n")), kInvalid,
         "2 values, expected 3");
  import("bvh Frame Time 0",
         BvhRequest("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n End Site\n {\n  OFFSET "
                    "0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0\n\n"),
         kInvalid, "Frame Time");
  {
    v1::ImportMotionRequest r = BvhRequest(TinyBvh(1, good_row));
    r.mutable_camera()->set_elevation_deg(kNaN);
    import("bvh camera elevation NaN", r, kInvalid, "camera.elevation_deg");
    r.mutable_camera()->set_elevation_deg(0);
    r.mutable_camera()->set_azimuth_deg(kInf);
    import("bvh camera azimuth inf", r, kInvalid, "camera.azimuth_deg");
    r.mutable_camera()->set_azimuth_deg(1e300);
    import("bvh camera azimuth 1e300", r, kInvalid, "camera.azimuth_deg");
  }
  {
    std::string rows;
    for (int i = 0; i < 100'001; ++i) rows += good_row;
    import("bvh over the frame limit", BvhRequest(TinyBvh(100'001, rows)), kExhausted,
           "--max_frames");
  }
  {
    std::string sites;
    for (int i = 0; i < 600; ++i) sites += "  End Site\n  {\n    OFFSET 0 1 0\n  }\n";
    import("bvh over the joint limit",
           BvhRequest("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 0\n" + sites +
                      "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n"),
           kExhausted, "--max_bvh_joints");
  }
  {
    v1::ImportMotionRequest r = BvhRequest(TinyBvh(1, good_row));
    (*r.mutable_joint_map())["head"] = "NoSuchJoint";
    import("bvh joint_map to an unknown joint", r, kInvalid, "NoSuchJoint");
  }
  {
    v1::ImportMotionRequest r = BvhRequest("");
    import("empty content", r, kInvalid, "content");
    r.set_content("x");
    r.set_format(static_cast<v1::MotionFormat>(99));
    import("unknown format value", r, kInvalid, "format");
    r.set_format(v1::MOTION_FORMAT_UNSPECIFIED);
    r.set_file_name("motion.xyz");
    import("unspecified format, unknown extension", r, kInvalid, "format");
  }
  {
    v1::ImportMotionRequest r;
    r.set_format(v1::MOTION_FORMAT_COCO);
    r.set_file_name("coco.json");
    r.set_content(R"({"annotations": [ {"keypoints": [1, 2)");
    import("coco truncated JSON", r, kInvalid, "coco.json");
    r.set_content(R"({"annotations": []})");
    r.set_fps(kNaN);
    import("coco fps NaN", r, kInvalid, "fps");
  }
  import("openpose min_confidence NaN", OpenPose(kNaN), kInvalid, "min_confidence");
  import("openpose min_confidence 2", OpenPose(2.0), kInvalid, "min_confidence");
  import("openpose person_index -1", OpenPose(0.1, -1), kInvalid, "person_index");
  {
    SkeletonSequence far = SampleClip();
    far.points(2, 6) = 1e300;
    v1::ImportMotionRequest r;
    r.set_format(v1::MOTION_FORMAT_SEQUENCE_JSON);
    r.set_file_name("far.json");
    r.set_content(WriteSequenceJson(far));
    import("sequence JSON with a point of 1e300", r, kInvalid, "out of range");
  }
  {
    v1::ImportMotionRequest r;
    r.set_format(v1::MOTION_FORMAT_SEQUENCE_CSV);
    r.set_file_name("seq.csv");
    r.set_content("frame,pelvis_x\n0,");
    import("sequence CSV truncated", r, kInvalid, "seq.csv");
  }
  {
    v1::ImportMotionRequest r;
    r.set_format(v1::MOTION_FORMAT_BVH);
    r.set_file_name("huge.bvh");
    r.set_content(std::string(65 << 20, ' '));
    import("over the 64 MiB message limit", r, kExhausted, "larger than max");
  }
  {
    std::string rows;
    for (int i = 0; i < 20'000; ++i) rows += good_row;
    v1::ImportMotionRequest r = BvhRequest(TinyBvh(20'000, rows));
    add("import with a 1 ms deadline",
        [r](Stubs& s) { return Import(s, r, std::chrono::milliseconds(1)); }, kDeadline, "");
  }

  // --- Extractor.ExtractClip
  add("clip without a header first", [](Stubs& s) { return ExtractStatus(s, {Frame("x")}); },
      kInvalid, "first ClipChunk must be a header");
  add("clip header of absurd size",
      [](Stubs& s) { return ExtractStatus(s, {Header(100'000)}); }, kInvalid, "header.width");
  add("clip with an unknown tracker",
      [](Stubs& s) { return ExtractStatus(s, {Header(0, "nosuch")}); }, kInvalid,
      "header.tracker");
  add("clip frame that is not an image",
      [](Stubs& s) { return ExtractStatus(s, {Header(), Frame("not a png")}); }, kInvalid,
      "cannot decode");
  add("clip frame declaring 60000 x 60000",
      [](Stubs& s) { return ExtractStatus(s, {Header(), Frame(PngHeader(60000, 60000))}); },
      kExhausted, "--max_side");
  add("clip stream with only a header", [](Stubs& s) { return ExtractStatus(s, {Header()}); },
      kInvalid, "no frame and no video_chunk");
  add("clip with an empty chunk",
      [](Stubs& s) { return ExtractStatus(s, {Header(), v1::ClipChunk()}); }, kInvalid,
      "empty ClipChunk");
  {
    v1::ClipChunk key;
    key.mutable_keyframe()->set_frame_index(0);
    for (int i = 0; i < 33; ++i) key.mutable_keyframe()->add_points(1.0);
    add("clip keyframe with 33 values", [key](Stubs& s) { return ExtractStatus(s, {Header(), key}); },
        kInvalid, "33 values");
    v1::ClipChunk neg = key;
    neg.mutable_keyframe()->set_frame_index(-4);
    add("clip keyframe index -4", [neg](Stubs& s) { return ExtractStatus(s, {Header(), neg}); },
        kInvalid, "keyframe index -4");
  }
  add("clip stream cut mid-way",
      [](Stubs& s) {
        v1::ClipChunk video;
        video.set_video_chunk(std::string(4096, 'v'));
        return ExtractStatus(s, {Header(), video, video}, /*cancel=*/true);
      },
      kCancelled, "");
  add("clip with a 1 ms deadline",
      [](Stubs& s) { return ExtractStatus(s, {Header()}, false, std::chrono::milliseconds(1)); },
      kDeadline, "");

  // --- ModelService: datasets
  add("sequence with a wrong point count",
      [](Stubs& s) {
        v1::SkeletonSequence q = SampleProto();
        q.mutable_points()->RemoveLast();
        return Add(s, q);
      },
      kInvalid, "sequences[0].points");
  add("sequence with x NaN but y not", [](Stubs& s) { return Add(s, WithPoint(kNaN, 1.0)); },
      kInvalid, "frame 3 joint l_knee");
  add("sequence with an infinite point", [](Stubs& s) { return Add(s, WithPoint(kInf, 1.0)); },
      kInvalid, "infinite");
  add("sequence with a point of 1e300", [](Stubs& s) { return Add(s, WithPoint(1e300, 1.0)); },
      kInvalid, "out of range");
  add("sequence with negative num_frames", [](Stubs& s) { return Add(s, Claimed(-2)); },
      kInvalid, "num_frames");
  add("sequence with a wrong confidence count",
      [](Stubs& s) {
        v1::SkeletonSequence q = SampleProto();
        q.add_confidence(1.0);
        return Add(s, q);
      },
      kInvalid, "confidence");
  add("sequence with confidence 2",
      [](Stubs& s) {
        v1::SkeletonSequence q = SampleProto();
        q.clear_confidence();
        for (int i = 0; i < q.num_frames() * 17; ++i) q.add_confidence(i == 40 ? 2.0 : 1.0);
        return Add(s, q);
      },
      kInvalid, "not in [0, 1]");
  add("sequence with fps NaN",
      [](Stubs& s) {
        v1::SkeletonSequence q = SampleProto();
        q.set_fps(kNaN);
        return Add(s, q);
      },
      kInvalid, "fps");
  add("sequence without labels",
      [](Stubs& s) {
        v1::SkeletonSequence q = SampleProto();
        q.clear_character();
        return Add(s, q);
      },
      kInvalid, "needs a character");
  add("sequence over the frame limit", [](Stubs& s) { return Add(s, Claimed(200'000)); },
      kExhausted, "--max_frames");
  add("no sequences at all",
      [](Stubs& s) {
        v1::AddSequencesRequest req;
        req.set_dataset("d");
        return Unary(&v1::ModelService::Stub::AddSequences, s.model.get(), req);
      },
      kInvalid, "sequences");
  add("unknown dataset",
      [](Stubs& s) {
        v1::GetDatasetRequest req;
        req.set_name("nosuch");
        return Unary(&v1::ModelService::Stub::GetDataset, s.model.get(), req);
      },
      kNotFound, "nosuch");

  // --- ModelService: training
  add("rank 2^31-1", [](Stubs& s) { return Train(s, [](auto* o) { o->set_rank(2147483647); }); },
      kExhausted, "--max_rank");
  add("rank -3", [](Stubs& s) { return Train(s, [](auto* o) { o->set_rank(-3); }); }, kInvalid,
      "rank");
  add("max_iter 2^31-1",
      [](Stubs& s) { return Train(s, [](auto* o) { o->set_max_iter(2147483647); }); }, kExhausted,
      "options.max_iter");
  add("max_iter -1", [](Stubs& s) { return Train(s, [](auto* o) { o->set_max_iter(-1); }); },
      kInvalid, "max_iter");
  add("pooled_iter 10^9",
      [](Stubs& s) { return Train(s, [](auto* o) { o->set_pooled_iter(1'000'000'000); }); },
      kExhausted, "options.pooled_iter");
  add("training encode_iter -5",
      [](Stubs& s) { return Train(s, [](auto* o) { o->set_encode_iter(-5); }); }, kInvalid,
      "encode_iter");
  add("training encode_iter 10^9",
      [](Stubs& s) { return Train(s, [](auto* o) { o->set_encode_iter(1'000'000'000); }); },
      kExhausted, "--max_encode_iter");
  add("psi of the wrong length",
      [](Stubs& s) {
        return Train(s, [](auto* o) {
          for (int i = 0; i < 7; ++i) o->add_psi(1.0);
        });
      },
      kInvalid, "options.psi: 7 weights");
  add("psi NaN",
      [](Stubs& s) { return Train(s, [](auto* o) { o->add_psi(kNaN); }); }, kInvalid, "psi[0]");
  add("alpha NaN", [](Stubs& s) { return Train(s, [](auto* o) { o->set_alpha(kNaN); }); },
      kInvalid, "alpha");
  add("unknown mode", [](Stubs& s) { return Train(s, [](auto* o) { o->set_mode("magic"); }); },
      kInvalid, "magic");
  add("unknown step rule",
      [](Stubs& s) { return Train(s, [](auto* o) { o->set_step_rule("huge"); }); }, kInvalid,
      "step_rule");
  add("training on an unknown dataset",
      [](Stubs& s) { return Train(s, [](auto*) {}, "nosuch"); }, kNotFound, "nosuch");
  add("training on an empty dataset name", [](Stubs& s) { return Train(s, [](auto*) {}, ""); },
      kInvalid, "dataset");
  add("watch an unknown job",
      [](Stubs& s) {
        grpc::ClientContext ctx;
        SetDeadline(&ctx, std::chrono::seconds(30));
        v1::WatchJobRequest req;
        req.set_id("job-999999");
        auto reader = s.model->WatchJob(&ctx, req);
        v1::JobEvent ev;
        while (reader->Read(&ev)) {
        }
        return reader->Finish();
      },
      kNotFound, "job-999999");
  add("get an unknown job",
      [](Stubs& s) {
        v1::GetJobRequest req;
        req.set_id("job-999999");
        return Unary(&v1::ModelService::Stub::GetJob, s.model.get(), req);
      },
      kNotFound, "job-999999");
  add("cancel an unknown job",
      [](Stubs& s) {
        v1::CancelJobRequest req;
        req.set_id("nope");
        return Unary(&v1::ModelService::Stub::CancelJob, s.model.get(), req);
      },
      kNotFound, "nope");

  // --- ModelService: models
  add("translate encode_iter -1",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_encode_iter(-1); }); }, kInvalid,
      "encode_iter");
  add("translate encode_iter 2^31-1",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_encode_iter(2147483647); }); },
      kExhausted, "--max_encode_iter");
  add("translate to an unknown character",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_target_character("nobody"); }); },
      kNotFound, "nobody");
  add("translate without a target",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->clear_target_character(); }); },
      kInvalid, "target_character");
  add("translate a source point of 1e300",
      [](Stubs& s) {
        return Translate(s, [](auto* r) { *r->mutable_source() = WithPoint(1e300, 0); });
      },
      kInvalid, "source.points");
  add("translate a source over the frame limit",
      [](Stubs& s) { return Translate(s, [](auto* r) { *r->mutable_source() = Claimed(200'000); }); },
      kExhausted, "source.num_frames");
  add("translate with an unknown model",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_model("nosuch"); }); }, kNotFound,
      "nosuch");
  add("translate version -1",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_version(-1); }); }, kInvalid,
      "version");
  add("translate an unknown version",
      [](Stubs& s) { return Translate(s, [](auto* r) { r->set_version(999); }); }, kNotFound,
      "999");
  add("translate with a 1 ms deadline",
      [](Stubs& s) {
        // 20,000 frames: more than a millisecond of work for the server.
        return Translate(
            s,
            [](auto* r) {
              v1::SkeletonSequence one = SampleProto(), many = one;
              many.clear_confidence();
              while (many.num_frames() < 20'000) {
                many.mutable_points()->MergeFrom(one.points());
                many.set_num_frames(many.num_frames() + one.num_frames());
              }
              *r->mutable_source() = many;
            },
            std::chrono::milliseconds(1));
      },
      kDeadline, "");
  add("encode encode_iter -1",
      [](Stubs& s) { return Encode(s, [](auto* r) { r->set_encode_iter(-1); }); }, kInvalid,
      "encode_iter");
  add("encode a sequence over the frame limit",
      [](Stubs& s) { return Encode(s, [](auto* r) { *r->mutable_sequence() = Claimed(200'000); }); },
      kExhausted, "sequence.num_frames");
  add("encode an unknown character",
      [](Stubs& s) { return Encode(s, [](auto* r) { r->set_character("nobody"); }); }, kNotFound,
      "nobody");
  add("unknown model",
      [](Stubs& s) {
        v1::GetModelRequest req;
        req.set_name("nosuch");
        return Unary(&v1::ModelService::Stub::GetModel, s.model.get(), req);
      },
      kNotFound, "nosuch");

  // --- Renderer
  add("render 100,000 frames at 4096 x 4096",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          *r->mutable_sequence() = Claimed(100'000);
          r->mutable_style()->set_width(4096);
          r->mutable_style()->set_height(4096);
        });
      },
      kExhausted, "--max_gpixels");
  add("render 8 panels at 4096 px",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          for (int i = 0; i < 7; ++i) *r->add_panels() = SampleProto();
          r->mutable_style()->set_width(4096);
          r->mutable_style()->set_height(4096);
        });
      },
      kExhausted, "--max_frame_side");
  add("render 4 panels at 4096 px",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          for (int i = 0; i < 3; ++i) *r->add_panels() = SampleProto();
          r->mutable_style()->set_width(4096);
          r->mutable_style()->set_height(4096);
        });
      },
      kExhausted, "--max_frame_mpixels");
  add("render 9 panels",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          for (int i = 0; i < 8; ++i) *r->add_panels() = SampleProto();
        });
      },
      kExhausted, "--max_panels");
  add("render frames x panels over the limit",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          *r->mutable_sequence() = Claimed(60'000);
          *r->add_panels() = Claimed(60'000);
        });
      },
      kExhausted, "--max_panel_frames");
  add("render width 100000",
      [](Stubs& s) { return Render(s, [](auto* r) { r->mutable_style()->set_width(100'000); }); },
      kInvalid, "style.width");
  add("render width 8",
      [](Stubs& s) { return Render(s, [](auto* r) { r->mutable_style()->set_width(8); }); },
      kInvalid, "style.width");
  add("render width 5000 over max_side",
      [](Stubs& s) { return Render(s, [](auto* r) { r->mutable_style()->set_width(5000); }); },
      kExhausted, "--max_side");
  add("render an odd-width MP4",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          r->set_format(v1::OUTPUT_FORMAT_MP4);
          r->mutable_style()->set_width(63);
        });
      },
      kInvalid, "even");
  add("render an unknown format",
      [](Stubs& s) {
        return Render(s, [](auto* r) { r->set_format(static_cast<v1::OutputFormat>(42)); });
      },
      kInvalid, "format");
  add("render a bad background colour",
      [](Stubs& s) {
        return Render(s, [](auto* r) { r->mutable_style()->set_background_color("blue"); });
      },
      kInvalid, "background_color");
  add("render a background that is not an image",
      [](Stubs& s) {
        return Render(s, [](auto* r) { r->mutable_style()->set_background_png("garbage"); });
      },
      kInvalid, "background_png");
  add("render a background declaring 60000 x 60000",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          r->mutable_style()->set_background_png(PngHeader(60000, 60000));
        });
      },
      kExhausted, "--max_image_side");
  add("render scale NaN",
      [](Stubs& s) { return Render(s, [](auto* r) { r->mutable_style()->set_scale(kNaN); }); },
      kInvalid, "style.scale");
  add("render fps NaN", [](Stubs& s) { return Render(s, [](auto* r) { r->set_fps(kNaN); }); },
      kInvalid, "fps");
  add("render a point of 1e300",
      [](Stubs& s) { return Render(s, [](auto* r) { *r->mutable_sequence() = WithPoint(1e300, 0); }); },
      kInvalid, "sequence.points");
  add("render a panel with a wrong point count",
      [](Stubs& s) { return Render(s, [](auto* r) { r->add_panels()->set_num_frames(3); }); },
      kInvalid, "panels[0].points");
  add("render an unknown stored character",
      [](Stubs& s) { return Render(s, [](auto* r) { r->set_character_name("nobody"); }); },
      kNotFound, "nobody");
  add("render limb bends without a character",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          auto* k = r->add_limb_bends();
          k->set_limb("l_forearm");
        });
      },
      kInvalid, "limb_bends");
  add("render transparent MP4",
      [](Stubs& s) {
        return Render(s, [](auto* r) {
          r->set_format(v1::OUTPUT_FORMAT_MP4);
          r->mutable_style()->set_transparent(true);
        });
      },
      kInvalid, "transparent");
  add("render stream cut mid-way",
      [](Stubs& s) {
        v1::RenderRequest r = RenderOf(SampleProto());  // PNGs, one message a frame
        r.mutable_style()->set_width(1024);
        r.mutable_style()->set_height(1024);
        return RenderStatus(s, r, std::chrono::seconds(60), /*cancel_after=*/1);
      },
      kCancelled, "");
  add("render with a 1 ms deadline",
      [](Stubs& s) {
        v1::RenderRequest r = RenderOf(SampleProto());
        r.set_format(v1::OUTPUT_FORMAT_MP4);
        return RenderStatus(s, r, std::chrono::milliseconds(1));
      },
      kDeadline, "");
  add("put a character whose texture is not a PNG",
      [](Stubs& s) {
        v1::PutCharacterRequest req;
        req.mutable_character()->set_name("broken");
        req.mutable_character()->set_texture_png("not a png");
        req.mutable_character()->set_mask_png("not a png");
        return Unary(&v1::Renderer::Stub::PutCharacter, s.renderer.get(), req);
      },
      kInvalid, "character");
  add("put a character whose texture declares 60000 x 60000",
      [](Stubs& s) {
        v1::PutCharacterRequest req;
        req.mutable_character()->set_name("bomb");
        req.mutable_character()->set_texture_png(PngHeader(60000, 60000));
        req.mutable_character()->set_mask_png(PngHeader(60000, 60000));
        return Unary(&v1::Renderer::Stub::PutCharacter, s.renderer.get(), req);
      },
      kExhausted, "character.texture_png");
  add("get an unknown character",
      [](Stubs& s) {
        v1::GetCharacterRequest req;
        req.set_name("nobody");
        return Unary(&v1::Renderer::Stub::GetCharacter, s.renderer.get(), req);
      },
      kNotFound, "nobody");
  add("delete an unknown character",
      [](Stubs& s) {
        v1::DeleteCharacterRequest req;
        req.set_name("nobody");
        return Unary(&v1::Renderer::Stub::DeleteCharacter, s.renderer.get(), req);
      },
      kNotFound, "nobody");
  return c;
}

// Trains the small model "corpus" on the sample library (dataset "corpus"),
// so that model requests reach the checks behind the model lookup.
void TrainCorpusModel(Stubs& s) {
  v1::AddSequencesRequest add;
  add.set_dataset("corpus");
  add.set_create_if_missing(true);
  const absl::StatusOr<std::vector<SkeletonSequence>> library = sample::GenerateSampleLibrary({});
  ASSERT_TRUE(library.ok()) << library.status();
  for (const auto& seq : *library) *add.add_sequences() = service::ToProto(seq);
  ASSERT_TRUE(Unary(&v1::ModelService::Stub::AddSequences, s.model.get(), add).ok());
  v1::TrainRequest train;
  train.set_dataset("corpus");
  train.set_model("corpus");
  train.mutable_options()->set_rank(4);
  train.mutable_options()->set_max_iter(20);
  train.mutable_options()->set_pooled_iter(20);
  train.mutable_options()->set_encode_iter(20);
  grpc::ClientContext ctx;
  SetDeadline(&ctx, std::chrono::seconds(30));
  v1::StartTrainingResponse started;
  ASSERT_TRUE(s.model->StartTraining(&ctx, train, &started).ok());
  for (int i = 0; i < 600; ++i) {
    v1::GetJobRequest req;
    req.set_id(started.job().id());
    grpc::ClientContext jc;
    v1::Job job;
    ASSERT_TRUE(s.model->GetJob(&jc, req, &job).ok());
    if (job.state() == v1::JOB_STATE_SUCCEEDED) return;
    ASSERT_NE(job.state(), v1::JOB_STATE_FAILED) << job.message();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  FAIL() << "training the corpus model did not finish";
}

class MalformedRequests : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cluster_ = new ServiceCluster(WorkDir("malformed"));
    std::string error;
    ASSERT_TRUE(cluster_->Start(&error)) << error;
  }
  static void TearDownTestSuite() {
    delete cluster_;
    cluster_ = nullptr;
  }
  Stubs MakeStubs() const {
    return {v1::Extractor::NewStub(cluster_->Channel("extractor")),
            v1::ModelService::NewStub(cluster_->Channel("model")),
            v1::Renderer::NewStub(cluster_->Channel("renderer"))};
  }
  void ExpectAllServing() const {
    for (const char* name : {"extractor", "model", "renderer"}) {
      EXPECT_TRUE(cluster_->Alive(name)) << name << " died; log:\n" << cluster_->Logs(name);
      EXPECT_EQ(cluster_->Health(name), "SERVING") << name;
    }
  }
  static ServiceCluster* cluster_;
};

ServiceCluster* MalformedRequests::cluster_ = nullptr;

TEST_F(MalformedRequests, EachGetsItsCodeAndAMessageNamingTheProblem) {
  Stubs s = MakeStubs();
  TrainCorpusModel(s);
  const std::vector<Case> corpus = Corpus();
  EXPECT_GE(corpus.size(), 60u);
  for (const Case& c : corpus) {
    SCOPED_TRACE(c.name);
    const auto start = Clock::now();
    const grpc::Status st = c.call(s);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    EXPECT_EQ(st.error_code(), c.code) << c.name << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(c.substring), std::string::npos)
        << c.name << ": '" << st.error_message() << "' does not name '" << c.substring << "'";
    // Refused up front, not after the work: no case takes long.
    EXPECT_LT(seconds, 10.0) << c.name;
  }
  ExpectAllServing();
}

// The refusal of an absurd render comes from the request's numbers alone.
TEST_F(MalformedRequests, AnAbsurdRenderIsRefusedAtOnce) {
  Stubs s = MakeStubs();
  v1::RenderRequest r = RenderOf(Claimed(100'000));
  r.mutable_style()->set_width(4096);
  r.mutable_style()->set_height(4096);
  r.set_format(v1::OUTPUT_FORMAT_MP4);
  const auto start = Clock::now();
  const grpc::Status st = RenderStatus(s, r);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 1.0);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_NE(st.error_message().find("100000 frames of 4096 x 4096"), std::string::npos)
      << st.error_message();
  ExpectAllServing();
}

// Every RPC that takes a dataset, model or character name refuses names
// that could reach outside the data directory, before touching disk.
TEST_F(MalformedRequests, EveryNamedRpcRefusesBadNames) {
  Stubs s = MakeStubs();
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"dot-dot", ".."},
      {"parent path", "../x"},
      {"deeper parent path", "a/../../etc"},
      {"absolute path", "/etc/passwd"},
      {"NUL byte", std::string("ok\0bad", 6)},
      {"very long", std::string(10'000, 'a')},
      {"empty", ""},
      {"backslash", "..\\x"},
  };
  using Call = std::function<grpc::Status(const std::string&)>;
  const std::vector<std::pair<std::string, Call>> rpcs = {
      {"CreateDataset",
       [&](const std::string& n) {
         v1::CreateDatasetRequest r;
         r.set_name(n);
         return Unary(&v1::ModelService::Stub::CreateDataset, s.model.get(), r);
       }},
      {"AddSequences",
       [&](const std::string& n) { return Add(s, SampleProto(), n); }},
      {"GetDataset",
       [&](const std::string& n) {
         v1::GetDatasetRequest r;
         r.set_name(n);
         return Unary(&v1::ModelService::Stub::GetDataset, s.model.get(), r);
       }},
      {"DeleteDataset",
       [&](const std::string& n) {
         v1::DeleteDatasetRequest r;
         r.set_name(n);
         return Unary(&v1::ModelService::Stub::DeleteDataset, s.model.get(), r);
       }},
      {"StartTraining.dataset", [&](const std::string& n) { return Train(s, [](auto*) {}, n); }},
      {"StartTraining.model",
       [&](const std::string& n) {
         v1::TrainRequest r;
         r.set_dataset("corpus");
         r.set_model(n);
         return Unary(&v1::ModelService::Stub::StartTraining, s.model.get(), r);
       }},
      {"GetModel",
       [&](const std::string& n) {
         v1::GetModelRequest r;
         r.set_name(n);
         return Unary(&v1::ModelService::Stub::GetModel, s.model.get(), r);
       }},
      {"Translate", [&](const std::string& n) { return Translate(s, [&](auto* r) { r->set_model(n); }); }},
      {"Encode", [&](const std::string& n) { return Encode(s, [&](auto* r) { r->set_model(n); }); }},
      {"Render.character_name",
       [&](const std::string& n) {
         v1::RenderRequest r = RenderOf(SampleProto());
         r.set_character_name(n);
         return RenderStatus(s, r);
       }},
      {"PutCharacter",
       [&](const std::string& n) {
         v1::PutCharacterRequest r;
         r.mutable_character()->set_name(n);
         return Unary(&v1::Renderer::Stub::PutCharacter, s.renderer.get(), r);
       }},
      {"GetCharacter",
       [&](const std::string& n) {
         v1::GetCharacterRequest r;
         r.set_name(n);
         return Unary(&v1::Renderer::Stub::GetCharacter, s.renderer.get(), r);
       }},
      {"DeleteCharacter",
       [&](const std::string& n) {
         v1::DeleteCharacterRequest r;
         r.set_name(n);
         return Unary(&v1::Renderer::Stub::DeleteCharacter, s.renderer.get(), r);
       }},
  };
  for (const auto& [rpc, call] : rpcs) {
    for (const auto& [what, name] : bad) {
      // Render with an empty character_name is a skeleton render, not a name.
      if (rpc == "Render.character_name" && name.empty()) continue;
      const grpc::Status st = call(name);
      EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
          << rpc << " with a " << what << " name: " << st.error_message();
      EXPECT_NE(st.error_message().find(" name"), std::string::npos)
          << rpc << " with a " << what << " name: " << st.error_message();
    }
  }
  // Nothing was created outside (or inside) the data directory.
  const fs::path data = cluster_->data_dir();
  EXPECT_FALSE(fs::exists(data.parent_path() / "x"));
  EXPECT_FALSE(fs::exists(data / "models" / "x"));
  EXPECT_FALSE(fs::exists(data / "characters" / "x"));
  ExpectAllServing();
}

// Renders at once are capped (--max_renders, default 4): one more is
// refused at once while the others go on.
TEST_F(MalformedRequests, RendersBeyondTheConcurrencyCapAreRefused) {
  Stubs s = MakeStubs();
  v1::RenderRequest slow = RenderOf(SampleProto());  // 1 PNG a frame, slow at this size
  slow.mutable_style()->set_width(2048);
  slow.mutable_style()->set_height(2048);
  constexpr int kCap = 4;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::RenderChunk>>> running;
  for (int i = 0; i < kCap; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    SetDeadline(contexts.back().get(), std::chrono::seconds(120));
    running.push_back(s.renderer->Render(contexts.back().get(), slow));
    v1::RenderChunk first;
    ASSERT_TRUE(running.back()->Read(&first)) << "render " << i << " did not start";
  }
  const grpc::Status refused = RenderStatus(s, RenderOf(SampleProto()));
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("--max_renders"), std::string::npos)
      << refused.error_message();
  for (auto& c : contexts) c->TryCancel();
  for (auto& r : running) {
    v1::RenderChunk chunk;
    while (r->Read(&chunk)) {
    }
    r->Finish();
  }
  // The slots are given back: a render goes through again.
  grpc::Status again;
  for (int attempt = 0; attempt < 50; ++attempt) {
    again = RenderStatus(s, RenderOf(SampleProto()));
    if (again.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(again.ok()) << again.error_message();
  ExpectAllServing();
}

// Training jobs queued or running are capped (--max_jobs, default 16).
TEST_F(MalformedRequests, TrainingJobsBeyondTheQueueCapAreRefused) {
  Stubs s = MakeStubs();
  auto long_job = [](v1::NnsfOptions* o) {
    o->set_max_iter(20000);
    o->set_pooled_iter(20000);
    o->set_tol(1e-300);
  };
  v1::AddSequencesRequest add;
  add.set_dataset("queue");
  add.set_create_if_missing(true);
  const absl::StatusOr<std::vector<SkeletonSequence>> library = sample::GenerateSampleLibrary({});
  ASSERT_TRUE(library.ok()) << library.status();
  for (const auto& seq : *library) *add.add_sequences() = service::ToProto(seq);
  ASSERT_TRUE(Unary(&v1::ModelService::Stub::AddSequences, s.model.get(), add).ok());
  std::vector<std::string> ids;
  grpc::Status st;
  for (int i = 0; i < 40; ++i) {
    v1::TrainRequest req;
    req.set_dataset("queue");
    req.set_model("queued");
    long_job(req.mutable_options());
    grpc::ClientContext ctx;
    SetDeadline(&ctx, std::chrono::seconds(30));
    v1::StartTrainingResponse resp;
    st = s.model->StartTraining(&ctx, req, &resp);
    if (!st.ok()) break;
    ids.push_back(resp.job().id());
  }
  EXPECT_EQ(ids.size(), 16u);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_NE(st.error_message().find("--max_jobs"), std::string::npos) << st.error_message();
  for (const std::string& id : ids) {
    v1::CancelJobRequest req;
    req.set_id(id);
    EXPECT_TRUE(Unary(&v1::ModelService::Stub::CancelJob, s.model.get(), req).ok()) << id;
  }
  ExpectAllServing();
}

}  // namespace
}  // namespace toonstyle::testing
