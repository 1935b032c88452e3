// render_bench: the AnimatedDrawings example job through toonstyle's
// renderer (issue 8 target: request to MP4 within 3 s): char1 of ../shared
// (or $TOONSTYLE_SHARED_DIR) driven by zombie.bvh, 779 frames, 500x500
// H.264, as the Render RPC runs it (service::RunRender, no network), best
// and median of --runs. In the same run, the baseline: the design before
// (frames drawn and encoded one after the other, x264 preset `medium` as
// OpenCV's writer used), and the stages alone (setup, drawing, encoding).
//
// AnimatedDrawings' own time for this job on these 2 cores (38.4 s best of 3,
// from the issue) is printed for reference: it is not installed here.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "core/deform/character.h"
#include "core/deform/retarget.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"
#include "core/raster/panels.h"
#include "core/raster/video.h"
#include "services/common/convert.h"
#include "services/renderer/render_job.h"

ABSL_FLAG(std::string, character, "", "AnimatedDrawings character folder (default: shared char1)");
ABSL_FLAG(std::string, motion, "", "BVH motion (default: shared zombie.bvh)");
ABSL_FLAG(int, width, 500, "frame width");
ABSL_FLAG(int, height, 500, "frame height");
ABSL_FLAG(int, runs, 3, "runs of the job; best and median are printed");
ABSL_FLAG(bool, baseline, true, "also time the sequential x264-medium baseline");

namespace {

using namespace toonstyle;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

int Fail(const std::string& m) {
  std::fprintf(stderr, "render_bench: %s\n", m.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const char* env = std::getenv("TOONSTYLE_SHARED_DIR");
  const std::string shared = env != nullptr ? env : "../shared";
  std::string char_dir = absl::GetFlag(FLAGS_character);
  if (char_dir.empty()) char_dir = shared + "/data/animated_drawings/characters/char1";
  std::string motion = absl::GetFlag(FLAGS_motion);
  if (motion.empty()) motion = shared + "/data/animated_drawings/bvh/zombie.bvh";

  // The request a client sends: the character's files and the imported motion.
  absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(motion);
  if (!clip.ok()) return Fail(std::string(clip.status().message()));
  absl::StatusOr<io::BvhImport> imported = io::ImportBvh(*clip, {});
  if (!imported.ok()) return Fail(std::string(imported.status().message()));
  v1::RenderRequest request;
  *request.mutable_sequence() = service::ToProto(imported->sequence);
  for (int f = 0; f < imported->depth.rows(); ++f)
    for (int j = 0; j < imported->depth.cols(); ++j) request.mutable_sequence()->add_depth(imported->depth(f, j));
  v1::Character* c = request.mutable_character();
  c->set_name("char1");
  c->set_texture_png(ReadAll(char_dir + "/texture.png"));
  c->set_mask_png(ReadAll(char_dir + "/mask.png"));
  c->set_char_cfg_yaml(ReadAll(char_dir + "/char_cfg.yaml"));
  request.mutable_style()->set_width(absl::GetFlag(FLAGS_width));
  request.mutable_style()->set_height(absl::GetFlag(FLAGS_height));
  request.set_format(v1::OUTPUT_FORMAT_MP4);
  const int frames = imported->sequence.num_frames();
  std::printf("job: %s driven by %s, %d frames, %dx%d H.264\n", char_dir.c_str(), motion.c_str(), frames,
              absl::GetFlag(FLAGS_width), absl::GetFlag(FLAGS_height));

  // toonstyle: the Render RPC's work, request to MP4 bytes.
  for (int workers : {1, 2}) {
  service::RenderLimits limits;
  limits.draw_workers = workers;
  std::vector<double> times;
  size_t bytes = 0;
  for (int r = 0; r < std::max(1, absl::GetFlag(FLAGS_runs)); ++r) {
    size_t got = 0;
    const auto t0 = Clock::now();
    absl::Status st = service::RunRender(request, limits, [&](const v1::RenderChunk& chunk) {
      got += chunk.data().size();
      return true;
    }, nullptr);
    times.push_back(Seconds(t0));
    if (!st.ok()) return Fail(std::string(st.message()));
    bytes = got;
  }
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  std::printf("toonstyle RunRender (request -> MP4, %zu bytes), %d drawing thread(s)%s: best %.2f s, median %.2f s "
              "of %zu runs (target 3 s)\n",
              bytes, workers, workers == service::RenderLimits{}.draw_workers ? " (the default)" : "", sorted.front(),
              sorted[sorted.size() / 2], sorted.size());
  }

  // Stages alone, and the baseline.
  const auto t_setup = Clock::now();
  absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> deformer =
      service::CharacterFromRequest(request.character());
  if (!deformer.ok()) return Fail(std::string(deformer.status().message()));
  absl::StatusOr<raster::SkeletonRenderOptions> so = service::RenderOptionsFromRequest(request, {});
  if (!so.ok()) return Fail(std::string(so.status().message()));
  absl::StatusOr<raster::PanelComposer> composer =
      raster::PanelComposer::Characters(*deformer, {imported->sequence}, service::CharacterOptions(*so), {});
  if (!composer.ok()) return Fail(std::string(composer.status().message()));
  const double setup_s = Seconds(t_setup);
  std::vector<cv::Mat> drawn(static_cast<size_t>(frames));
  const auto t_draw = Clock::now();
  for (int f = 0; f < frames; ++f) {
    absl::StatusOr<cv::Mat> m = composer->ComposeFrame(f);
    if (!m.ok()) return Fail(std::string(m.status().message()));
    drawn[f] = *std::move(m);
  }
  const double draw_s = Seconds(t_draw);
  auto from_memory = [&](int f) { return drawn[f]; };
  const auto t_enc = Clock::now();
  if (auto mp4 = raster::EncodeMp4(frames, from_memory, imported->sequence.fps); !mp4.ok())
    return Fail(std::string(mp4.status().message()));
  const double encode_s = Seconds(t_enc);
  std::printf("stages alone: setup (decode, mesh, factorize) %.0f ms; drawing %.2f ms/frame; "
              "H.264 veryfast encoding %.2f ms/frame\n",
              setup_s * 1e3, draw_s * 1e3 / frames, encode_s * 1e3 / frames);
  if (absl::GetFlag(FLAGS_baseline)) {
    raster::VideoEncodeOptions medium;
    medium.preset = "medium";
    const auto t_enc_m = Clock::now();
    if (auto mp4 = raster::EncodeMp4(frames, from_memory, imported->sequence.fps, {}, medium); !mp4.ok())
      return Fail(std::string(mp4.status().message()));
    const double medium_s = Seconds(t_enc_m);
    std::printf("baseline (the earlier design: draw, then encode with x264 medium, one thread): "
                "%.2f s = setup + drawing + %.2f ms/frame encoding\n",
                setup_s + draw_s + medium_s, medium_s * 1e3 / frames);
  }
  std::printf("AnimatedDrawings, same job, these 2 cores (issue 8, not run here): 38.4 s best of 3\n");
  return 0;
}
