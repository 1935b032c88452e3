// toonstyle-deform-eval: every drawn character doing every motion
// (evaluation.md "Character deformation"): a table of triangle distortion,
// handle error and stage timings, and one contact sheet PNG per character
// (a row per motion, frames spread over the clip).
//
//   toonstyle-deform-eval [--characters DIR] [--motions DIR] [--out DIR]
//
// Characters: every sub-folder of --characters holding texture.png,
// mask.png and char_cfg.yaml (AnimatedDrawings layout). Motions: every .bvh
// of --motions. Defaults: ../shared/data/animated_drawings/{characters,bvh}
// (or $TOONSTYLE_SHARED_DIR/...).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/deform/character.h"
#include "core/deform/deformer.h"
#include "core/deform/retarget.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"
#include "core/raster/character_renderer.h"
#include "core/raster/panels.h"

ABSL_FLAG(std::string, characters, "", "folder of character folders (default: shared animated_drawings/characters)");
ABSL_FLAG(std::string, motions, "", "folder of .bvh motions (default: shared animated_drawings/bvh)");
ABSL_FLAG(std::string, out, "deform_out", "where results.csv and the contact sheets go");
ABSL_FLAG(int, width, 320, "frame width of the contact sheets");
ABSL_FLAG(int, height, 320, "frame height of the contact sheets");
ABSL_FLAG(int, stride, 1, "measure every n-th frame");
ABSL_FLAG(int, sheet_frames, 6, "frames per motion on a contact sheet");

namespace {

using namespace toonstyle;
namespace fs = std::filesystem;

std::string SharedDir() {
  const char* env = std::getenv("TOONSTYLE_SHARED_DIR");
  return env != nullptr ? env : "../shared";
}

// |log sigma| of the two singular values of triangle f's affine map rest -> v.
std::pair<double, double> Distortion(const Eigen::MatrixXd& rest, const Eigen::MatrixXd& v, const Eigen::MatrixXi& F,
                                     Eigen::Index f) {
  Eigen::Matrix2d a, b;
  a.col(0) = (rest.row(F(f, 1)) - rest.row(F(f, 0))).transpose();
  a.col(1) = (rest.row(F(f, 2)) - rest.row(F(f, 0))).transpose();
  b.col(0) = (v.row(F(f, 1)) - v.row(F(f, 0))).transpose();
  b.col(1) = (v.row(F(f, 2)) - v.row(F(f, 0))).transpose();
  const Eigen::Matrix2d m = b * a.inverse();
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(m);
  const Eigen::Vector2d s = svd.singularValues();
  return {std::abs(std::log(std::max(s(0), 1e-12))), std::abs(std::log(std::max(s(1), 1e-12)))};
}

struct Row {
  std::string character, motion;
  int vertices = 0, triangles = 0, frames = 0;
  double distortion_mean = 0, distortion_worst = 0, handle_mean = 0, handle_worst = 0;
  double setup_ms = 0, solve_ms = 0, raster_ms = 0, composite_ms = 0;
};

int Fail(const std::string& m) {
  std::fprintf(stderr, "toonstyle-deform-eval: %s\n", m.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  std::string char_dir = absl::GetFlag(FLAGS_characters), motion_dir = absl::GetFlag(FLAGS_motions);
  if (char_dir.empty()) char_dir = SharedDir() + "/data/animated_drawings/characters";
  if (motion_dir.empty()) motion_dir = SharedDir() + "/data/animated_drawings/bvh";
  const std::string out = absl::GetFlag(FLAGS_out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return Fail(absl::StrCat("cannot create ", out, ": ", ec.message()));
  std::vector<fs::path> characters, motions;
  for (const auto& e : fs::directory_iterator(char_dir, ec)) {
    if (e.is_directory() && fs::exists(e.path() / "texture.png")) characters.push_back(e.path());
  }
  if (ec) return Fail(absl::StrCat("listing ", char_dir, ": ", ec.message()));
  for (const auto& e : fs::directory_iterator(motion_dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") motions.push_back(e.path());
  }
  if (ec) return Fail(absl::StrCat("listing ", motion_dir, ": ", ec.message()));
  std::sort(characters.begin(), characters.end());
  std::sort(motions.begin(), motions.end());
  if (characters.empty() || motions.empty()) return Fail("no characters or no motions found");
  // Motions once, as sequences.
  std::vector<std::pair<std::string, SkeletonSequence>> seqs;
  for (const fs::path& m : motions) {
    absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(m.string());
    io::BvhImportOptions o;
    o.camera.relative_to_facing = true;  // front view of the motion
    absl::StatusOr<io::BvhImport> imp = clip.ok() ? io::ImportBvh(*clip, o) : absl::StatusOr<io::BvhImport>(clip.status());
    if (!imp.ok()) {
      std::fprintf(stderr, "skipped %s: %s\n", m.filename().c_str(), std::string(imp.status().message()).c_str());
      continue;
    }
    seqs.emplace_back(m.stem().string(), std::move(imp->sequence));
  }
  std::vector<Row> rows;
  const int stride = std::max(1, absl::GetFlag(FLAGS_stride));
  for (const fs::path& cdir : characters) {
    absl::StatusOr<deform::Character> c = deform::ReadAnimatedDrawingsCharacter(cdir.string());
    if (!c.ok()) return Fail(std::string(c.status().message()));
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(*c);
    if (!d.ok()) return Fail(std::string(d.status().message()));
    const double setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    auto deformer = std::make_shared<const deform::CharacterDeformer>(*std::move(d));
    std::vector<cv::Mat> sheet_rows;
    for (const auto& [name, seq] : seqs) {
      absl::StatusOr<Eigen::MatrixXd> kp = deform::RetargetToCharacter(seq, *c);
      if (!kp.ok()) return Fail(absl::StrCat(c->name, " x ", name, ": ", kp.status().message()));
      raster::CharacterRenderOptions ro;
      ro.width = absl::GetFlag(FLAGS_width);
      ro.height = absl::GetFlag(FLAGS_height);
      absl::StatusOr<raster::CharacterRenderer> r = raster::CharacterRenderer::Create(deformer, *kp, ro);
      if (!r.ok()) return Fail(std::string(r.status().message()));
      Row row;
      row.character = c->name;
      row.motion = name;
      row.vertices = static_cast<int>(deformer->mesh().V.rows());
      row.triangles = static_cast<int>(deformer->mesh().F.rows());
      row.setup_ms = setup_ms;
      const Eigen::MatrixXd& rest = deformer->mesh().V;
      double dist_sum = 0;
      long long dist_n = 0;
      for (int f = 0; f < r->num_frames(); f += stride) {
        deform::ArapSolveInfo info;
        Eigen::MatrixXd pose(kNumJoints, 2), v;
        for (int j = 0; j < kNumJoints; ++j) pose.row(j) << (*kp)(f, 2 * j), (*kp)(f, 2 * j + 1);
        if (absl::Status s = deformer->Deform(pose, &v, &info); !s.ok()) return Fail(std::string(s.message()));
        for (Eigen::Index t = 0; t < deformer->mesh().F.rows(); ++t) {
          const auto [a, b] = Distortion(rest, v, deformer->mesh().F, t);
          dist_sum += a + b;
          dist_n += 2;
          row.distortion_worst = std::max({row.distortion_worst, a, b});
        }
        row.handle_mean += info.handle_error;
        row.handle_worst = std::max(row.handle_worst, info.handle_error);
        raster::FrameTimings ft;
        if (absl::StatusOr<cv::Mat> img = r->RenderFrame(f, &ft); !img.ok()) return Fail(std::string(img.status().message()));
        row.solve_ms += ft.solve_ms;
        row.raster_ms += ft.raster_ms;
        row.composite_ms += ft.composite_ms;
        ++row.frames;
      }
      row.distortion_mean = dist_sum / std::max<long long>(1, dist_n);
      row.handle_mean /= std::max(1, row.frames);
      row.solve_ms /= std::max(1, row.frames);
      row.raster_ms /= std::max(1, row.frames);
      row.composite_ms /= std::max(1, row.frames);
      rows.push_back(row);
      std::vector<cv::Mat> frames;
      const int k = std::max(1, absl::GetFlag(FLAGS_sheet_frames));
      for (int i = 0; i < k; ++i) {
        const int f = k == 1 ? 0 : i * (r->num_frames() - 1) / (k - 1);
        absl::StatusOr<cv::Mat> img = r->RenderFrame(f);
        if (!img.ok()) return Fail(std::string(img.status().message()));
        raster::DrawPanelTitle(absl::StrCat(name, " ", f), &*img);
        frames.push_back(*img);
      }
      sheet_rows.push_back(raster::ConcatPanels(frames));
      std::fprintf(stderr, "%s x %s: %d frames, distortion %.3f / %.3f, handle %.2f px\n", c->name.c_str(),
                   name.c_str(), row.frames, row.distortion_mean, row.distortion_worst, row.handle_worst);
    }
    cv::Mat sheet;
    cv::vconcat(sheet_rows, sheet);
    const std::string path = (fs::path(out) / absl::StrCat("sheet_", c->name, ".png")).string();
    if (!cv::imwrite(path, sheet)) return Fail(absl::StrCat("cannot write ", path));
  }
  std::string csv =
      "character,motion,vertices,triangles,frames,distortion_mean,distortion_worst,handle_error_mean_px,"
      "handle_error_worst_px,setup_ms,solve_ms,raster_ms,composite_ms\n";
  std::printf("%-8s %-14s %5s %5s %6s %8s %8s %8s %8s %8s %7s %7s %7s\n", "char", "motion", "#V", "#F", "frames",
              "dist", "worst", "handle", "h_worst", "setup", "solve", "raster", "comp");
  for (const Row& r : rows) {
    std::printf("%-8s %-14s %5d %5d %6d %8.4f %8.3f %8.3f %8.3f %8.1f %7.3f %7.3f %7.3f\n", r.character.c_str(),
                r.motion.c_str(), r.vertices, r.triangles, r.frames, r.distortion_mean, r.distortion_worst,
                r.handle_mean, r.handle_worst, r.setup_ms, r.solve_ms, r.raster_ms, r.composite_ms);
    csv += absl::StrFormat("%s,%s,%d,%d,%d,%.6g,%.6g,%.6g,%.6g,%.4g,%.4g,%.4g,%.4g\n", r.character, r.motion,
                           r.vertices, r.triangles, r.frames, r.distortion_mean, r.distortion_worst, r.handle_mean,
                           r.handle_worst, r.setup_ms, r.solve_ms, r.raster_ms, r.composite_ms);
  }
  std::printf("distortion: |log sigma| of each triangle's affine map (mean over triangles, frames, both sigmas; "
              "worst); handle: distance between a key point and where the deformed mesh puts it (px); times in ms "
              "per frame (setup: mesh + factorization, once per character); %dx%d frames.\n",
              absl::GetFlag(FLAGS_width), absl::GetFlag(FLAGS_height));
  std::ofstream f(fs::path(out) / "results.csv");
  f << csv;
  if (!f.flush()) return Fail("cannot write results.csv");
  return 0;
}
