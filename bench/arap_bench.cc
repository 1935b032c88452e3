// arap_bench: the per-frame cost of two-step ARAP on a real drawn character
// (issue 8 target: under 0.5 ms at ~2,000 vertices), against the baseline
// of re-factorizing the systems every frame (what AnimatedDrawings does),
// in the same run. Mesh: char1 of ../shared (or $TOONSTYLE_SHARED_DIR),
// --vertices; motion: zombie.bvh retargeted onto it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "core/deform/character.h"
#include "core/deform/deformer.h"
#include "core/deform/retarget.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"

ABSL_FLAG(int, vertices, 2000, "mesh vertices (MeshOptions::target_vertices)");
ABSL_FLAG(int, frames, 300, "frames timed per run");
ABSL_FLAG(int, runs, 5, "runs; the best median is printed");
ABSL_FLAG(int, baseline_frames, 20, "frames of the re-factorizing baseline");

namespace {

using namespace toonstyle;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const char* env = std::getenv("TOONSTYLE_SHARED_DIR");
  const std::string shared = env != nullptr ? env : "../shared";
  absl::StatusOr<deform::Character> c =
      deform::ReadAnimatedDrawingsCharacter(shared + "/data/animated_drawings/characters/char1");
  absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(shared + "/data/animated_drawings/bvh/zombie.bvh");
  if (!c.ok() || !clip.ok()) {
    std::fprintf(stderr, "arap_bench: needs %s/data/animated_drawings (char1, zombie.bvh)\n", shared.c_str());
    return 2;
  }
  io::BvhImportOptions io_options;
  io_options.camera.relative_to_facing = true;
  absl::StatusOr<io::BvhImport> imp = io::ImportBvh(*clip, io_options);
  absl::StatusOr<Eigen::MatrixXd> kp = imp.ok() ? deform::RetargetToCharacter(imp->sequence, *c)
                                                : absl::StatusOr<Eigen::MatrixXd>(imp.status());
  deform::DeformerOptions options;
  options.mesh.target_vertices = absl::GetFlag(FLAGS_vertices);
  const auto t0 = Clock::now();
  absl::StatusOr<deform::CharacterDeformer> d = kp.ok() ? deform::CharacterDeformer::Create(*c, options)
                                                        : absl::StatusOr<deform::CharacterDeformer>(kp.status());
  const double setup_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!d.ok()) {
    std::fprintf(stderr, "arap_bench: %s\n", std::string(d.status().message()).c_str());
    return 2;
  }
  auto pose = [&](int f) {
    Eigen::MatrixXd p(kNumJoints, 2);
    for (int j = 0; j < kNumJoints; ++j) p.row(j) << (*kp)(f, 2 * j), (*kp)(f, 2 * j + 1);
    return p;
  };
  const int frames = std::min<int>(absl::GetFlag(FLAGS_frames), static_cast<int>(kp->rows()));
  double best = 1e300;
  Eigen::MatrixXd v;
  for (int run = 0; run < absl::GetFlag(FLAGS_runs); ++run) {
    std::vector<double> ms;
    for (int f = 0; f < frames; ++f) {
      const Eigen::MatrixXd p = pose(f);
      const auto t = Clock::now();
      (void)d->Deform(p, &v);
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    }
    best = std::min(best, Median(ms));
  }
  // Baseline: the same solve with both systems factorized again each frame.
  std::vector<double> base;
  Eigen::MatrixXd handles(d->arap().handles.size(), 2);
  for (size_t h = 0; h < d->arap().handles.size(); ++h)
    handles.row(static_cast<Eigen::Index>(h)) = deform::PointOn(d->mesh().V, d->mesh().F, d->arap().handles[h]).transpose();
  for (int f = 0; f < std::min(frames, absl::GetFlag(FLAGS_baseline_frames)); ++f) {
    Eigen::MatrixXd targets = handles;
    targets.topRows(kNumJoints) = pose(f);
    const auto t = Clock::now();
    deform::ArapData fresh;
    (void)deform::ArapPrecompute(d->mesh().V, d->mesh().F, handles, options.arap, &fresh);
    (void)deform::ArapSolve(fresh, targets, &v);
    base.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  std::printf("two-step ARAP on char1 x zombie: %d vertices, %d triangles, %zu handles\n",
              static_cast<int>(d->mesh().V.rows()), static_cast<int>(d->mesh().F.rows()), d->arap().handles.size());
  std::printf("  setup (mesh + both factorizations, once): %.1f ms\n", setup_ms);
  std::printf("  per frame, prefactorized (median, best of %d x %d frames): %.3f ms   (target < 0.5 ms)\n",
              absl::GetFlag(FLAGS_runs), frames, best);
  std::printf("  baseline, factorized again every frame (median of %zu): %.3f ms   (%.1fx)\n", base.size(),
              Median(base), Median(base) / best);
  return 0;
}
