// `toonstyle demo`: the whole pipeline on the project's own sample data.
//
// sample library (core/sample) -> DIR/samples/*.json -> Extractor.ImportMotion
// (SEQUENCE_JSON, proving the import path) -> dataset "demo" -> NNSF training
// with progress -> translate character A's walk into B's style -> a
// side-by-side MP4 (source | translated into B | a real clip of B walking).
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "client/render_output.h"
#include "client/train_watch.h"
#include <opencv2/imgcodecs.hpp>

#include "core/sample/drawn_character.h"
#include "core/sample/motion_generator.h"
#include "core/skeleton/sequence_io.h"

namespace toonstyle::cli {
namespace {

constexpr char kDemoUsage[] =
    "usage: toonstyle demo [--out DIR] [--model NAME] [--quick] [--rank K] [--wait S]\n"
    "Generates the sample library (3 characters x walk/jump/wave), imports it\n"
    "through the extractor, trains model NAME (default demo) on dataset\n"
    "'demo', translates a walk of the first character into the second's\n"
    "style and renders DIR/demo.mp4: the target character's drawing doing\n"
    "the source walk | the translated walk | its own real walk (and the same\n"
    "as skeletons in DIR/demo_skeleton.mp4).\n"
    "  --character DIR  draw this AnimatedDrawings character folder instead of\n"
    "                the built-in drawing of the target character\n"
    "  --out DIR     output folder (default toonstyle-demo)\n"
    "  --model NAME  model name (default demo)\n"
    "  --quick       fewer, shorter clips and fewer iterations\n"
    "  --rank K      NNSF rank (default 8: with 3 characters x 3 motions a\n"
    "                small rank makes the pooled components shared motion\n"
    "                parts rather than one character's poses, so each\n"
    "                character's V carries its own style of them)\n"
    "  --wait S      first wait up to S seconds for all three services to\n"
    "                accept connections (default 0: no waiting)\n";

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

const v1::SkeletonSequence* FindClip(
    const std::vector<v1::SkeletonSequence>& clips, const std::string& character,
    const std::string& motion_class) {
  for (const auto& c : clips) {
    if (c.character() == character && c.motion_class() == motion_class) return &c;
  }
  return nullptr;
}

// Blocks until every service accepts a connection or `wait_s` passes; for
// containers started together (docker-compose), where healthchecks may not
// run and the client must wait for readiness itself.
absl::Status WaitForServices(const Endpoints& ep, double wait_s) {
  const auto deadline =
      std::chrono::system_clock::now() +
      std::chrono::milliseconds(static_cast<long long>(wait_s * 1000));
  const std::pair<const char*, const std::string*> services[] = {
      {"extractor", &ep.extractor}, {"model", &ep.model}, {"renderer", &ep.renderer}};
  for (const auto& [name, address] : services) {
    grpc::ChannelArguments args;
    // Retry every second at most, so a service that comes up late is seen
    // soon instead of after gRPC's default exponential backoff.
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
    auto channel = MakeChannel(*address, ep.security, args);
    if (!channel->WaitForConnected(deadline)) {
      return absl::DeadlineExceededError(
          absl::StrCat(name, " service at ", *address, " did not accept a ",
                       "connection within --wait ", wait_s, " s"));
    }
  }
  return absl::OkStatus();
}

// The built-in drawing of sample character `name` (core/sample), as a
// Character message: PNGs and the 17 rest points.
absl::Status SampleCharacterProto(const std::string& name, const sample::SampleOptions& so, v1::Character* out) {
  const std::vector<sample::SampleCharacterTraits> traits = sample::SampleCharacters(so.num_characters, so.seed);
  for (size_t i = 0; i < traits.size(); ++i) {
    if (traits[i].name != name) continue;
    const sample::DrawnCharacter d = sample::DrawCharacter(traits[i], static_cast<int>(i));
    std::vector<uchar> texture, mask;
    if (!cv::imencode(".png", d.texture, texture) || !cv::imencode(".png", d.mask, mask))
      return absl::InternalError("cannot encode the sample character's images");
    out->set_name(name);
    out->set_texture_png(std::string(texture.begin(), texture.end()));
    out->set_mask_png(std::string(mask.begin(), mask.end()));
    for (Eigen::Index j = 0; j < d.rest.rows(); ++j) {
      out->add_rest_points(d.rest(j, 0));
      out->add_rest_points(d.rest(j, 1));
    }
    return absl::OkStatus();
  }
  return absl::NotFoundError(absl::StrCat("no sample character named '", name, "'"));
}

}  // namespace

int RunDemo(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"out", "model", "wait", "rank", "character"};
  spec.bool_flags = {"quick"};
  int code = 0;
  auto args = ParseOrExit("demo", raw, spec, kDemoUsage, &code);
  if (!args) return code;
  const std::filesystem::path dir = args->GetOr("out", "toonstyle-demo");
  const std::string model_name = args->GetOr("model", "demo");
  const bool quick = args->Has("quick");
  auto rank = args->GetInt("rank", 8);
  if (!rank.ok()) return UsageError("demo", rank.status(), kDemoUsage);
  if (*rank < 1 || *rank > 136) {
    return UsageError("demo", absl::InvalidArgumentError("--rank must be in 1..136"),
                      kDemoUsage);
  }
  auto wait_s = args->GetDouble("wait", 0);
  if (!wait_s.ok()) return UsageError("demo", wait_s.status(), kDemoUsage);
  if (*wait_s < 0) {
    return UsageError("demo", absl::InvalidArgumentError("--wait must be >= 0"),
                      kDemoUsage);
  }
  if (*wait_s > 0) {
    const auto tw = Clock::now();
    if (auto st = WaitForServices(ep, *wait_s); !st.ok()) return Fail("demo", st);
    std::cerr << "[0/5] all three services answered after " << Seconds(tw)
              << " s\n";
  }
  const auto t0 = Clock::now();

  // 1. Sample library, written as sequence JSON.
  sample::SampleOptions so;
  so.num_characters = 3;
  so.motion_classes = {"walk", "jump", "wave"};
  so.clips_per_pair = quick ? 1 : 2;
  so.frames_per_clip = quick ? 48 : 90;
  auto library = sample::GenerateSampleLibrary(so);
  if (!library.ok()) return Fail("demo", library.status());
  std::vector<std::string> files;
  long long total_frames = 0;
  for (size_t i = 0; i < library->size(); ++i) {
    const auto& s = (*library)[i];
    const auto path = dir / "samples" /
                      absl::StrCat(s.character, "_", s.motion_class, "_", i, ".json");
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    if (auto st = WriteSequenceFile(path, s); !st.ok()) return Fail("demo", st);
    files.push_back(path.string());
    total_frames += s.num_frames();
  }
  std::cerr << "[1/5] wrote " << files.size() << " sample clips ("
            << total_frames << " frames) to " << (dir / "samples").string() << "\n";
  const double t_samples = Seconds(t0);

  // 2. Import each through the extractor.
  const auto t1 = Clock::now();
  ExtractorClient extractor(ep.extractor, ep.timeout_s, ep.security);
  ImportFlags flags;
  flags.format = v1::MOTION_FORMAT_SEQUENCE_JSON;
  std::vector<v1::SkeletonSequence> imported;
  for (const auto& f : files) {
    auto r = ImportFile(extractor, f, flags);
    if (!r.ok()) return Fail("demo", r.status());
    imported.push_back(r->sequence());
  }
  std::cerr << "[2/5] imported " << imported.size() << " clips through the "
            << "extractor at " << ep.extractor << "\n";
  const double t_import = Seconds(t1);

  // 3. Dataset "demo" (replaced if it exists).
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  if (auto st = model.DeleteDataset("demo");
      !st.ok() && st.code() != absl::StatusCode::kNotFound) {
    return Fail("demo", st);
  }
  v1::AddSequencesRequest add;
  add.set_dataset("demo");
  add.set_create_if_missing(true);
  for (const auto& s : imported) *add.add_sequences() = s;
  auto added = model.AddSequences(add);
  if (!added.ok()) return Fail("demo", added.status());
  std::cerr << "[3/5] dataset demo: " << added->dataset().num_sequences()
            << " sequences, " << added->dataset().num_frames() << " frames\n";

  // 4. Train.
  const auto t2 = Clock::now();
  v1::TrainRequest train;
  train.set_dataset("demo");
  train.set_model(model_name);
  // The server's default mode: the project's best translation (README).
  train.mutable_options()->set_mode("");
  train.mutable_options()->set_rank(static_cast<int>(*rank));
  if (quick) train.mutable_options()->set_max_iter(60);
  auto job = model.StartTraining(train);
  if (!job.ok()) return Fail("demo", job.status());
  std::cerr << "[4/5] training job " << job->id() << "\n";
  bool detached = false;
  auto done = WatchWithProgress(model, job->id(), &detached);
  if (!done.ok()) return Fail("demo", done.status());
  if (detached) return 1;
  if (done->state() != v1::JOB_STATE_SUCCEEDED) {
    return Fail("demo", absl::InternalError(absl::StrCat(
                            "training ", JobStateName(done->state()), ": ",
                            done->message())));
  }
  const double t_train = Seconds(t2);

  // 5. Translate A's walk into B's style; render the comparison.
  const auto t3 = Clock::now();
  const std::string a = (*library)[0].character;
  std::string b;
  for (const auto& s : *library) {
    if (s.character != a) {
      b = s.character;
      break;
    }
  }
  const v1::SkeletonSequence* source = FindClip(imported, a, "walk");
  const v1::SkeletonSequence* real_b = FindClip(imported, b, "walk");
  if (source == nullptr || real_b == nullptr) {
    return Fail("demo", absl::InternalError("the sample library lacks walks"));
  }
  v1::TranslateRequest tr;
  tr.set_model(model_name);
  *tr.mutable_source() = *source;
  tr.set_source_character(a);
  tr.set_target_character(b);
  auto translated = model.Translate(tr);
  if (!translated.ok()) return Fail("demo", translated.status());
  const auto translated_path = dir / absl::StrCat(a, "_walk_as_", b, ".json");
  if (auto st = SaveSequenceProto(translated_path.string(), translated->sequence());
      !st.ok()) {
    return Fail("demo", st);
  }
  v1::RenderRequest render;
  *render.mutable_sequence() = *source;
  *render.add_panels() = translated->sequence();
  *render.add_panels() = *real_b;
  render.add_titles(absl::StrCat("source: ", a, " walk"));
  render.add_titles(absl::StrCat("translated: ", a, " -> ", b));
  render.add_titles(absl::StrCat("real: ", b, " walk"));
  render.mutable_style()->set_width(quick ? 320 : 480);
  render.mutable_style()->set_height(quick ? 320 : 480);
  render.set_format(v1::OUTPUT_FORMAT_MP4);
  RendererClient renderer(ep.renderer, ep.timeout_s, ep.security);
  const auto video_path = dir / "demo.mp4";
  // The drawn character: the target's own procedural drawing (or --character).
  v1::RenderRequest drawn = render;
  if (auto dir = args->Get("character")) {
    if (auto st = LoadCharacterFolder(*dir, drawn.mutable_character()); !st.ok()) return Fail("demo", st);
  } else {
    if (auto st = SampleCharacterProto(b, so, drawn.mutable_character()); !st.ok()) return Fail("demo", st);
  }
  auto rendered = RenderToPath(renderer, drawn, video_path.string());
  if (!rendered.ok()) return Fail("demo", rendered.status());
  const auto skeleton_path = dir / "demo_skeleton.mp4";
  auto skeletons = RenderToPath(renderer, render, skeleton_path.string(), /*quiet=*/true);
  if (!skeletons.ok()) return Fail("demo", skeletons.status());
  const double t_render = Seconds(t3);
  std::cerr << "[5/5] rendered " << video_path.string() << "\n";

  std::cout << "demo summary\n"
            << "  samples:     " << files.size() << " clips, " << total_frames
            << " frames (" << t_samples << " s)\n"
            << "  import:      " << imported.size() << " clips via extractor ("
            << t_import << " s)\n"
            << "  training:    model " << model_name << " version "
            << done->version() << ", " << done->total_iterations()
            << " iterations, objective " << done->objective() << " ("
            << t_train << " s)\n"
            << "  translation: " << a << " walk -> " << b << ", "
            << translated->sequence().num_frames() << " frames, encode "
            << "objective " << translated->encode_objective() << "\n"
            << "  outputs:     " << video_path.string() << " ("
            << rendered->frames << " frames, " << rendered->bytes
            << " bytes, render " << t_render << " s)\n"
            << "               " << skeleton_path.string() << " (skeletons)\n"
            << "               " << translated_path.string() << "\n"
            << "               " << (dir / "samples").string() << "/\n"
            << "  total:       " << Seconds(t0) << " s\n";
  return 0;
}

}  // namespace toonstyle::cli
