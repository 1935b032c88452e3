// toonstyle-deform-eval: every drawn character doing every motion
// (evaluation.md "Character deformation"): a table of triangle distortion,
// handle error and stage timings, and one contact sheet PNG per character
// (a row per motion, frames spread over the clip).
//
// The paper's Fig. 8 comparison (Liang, Xiao & Zhuang 2012, Section 5): each
// character x motion is deformed twice on the same frames, with the 17 key
// points (and anchors) only ("kp") and with the subkey points on the limbs'
// Bezier spines added ("sk", core/deform/subkeys.h): triangle distortion,
// key-point handle error and limb width preservation for both. Width: per
// limb, mean over t in [0.2, 0.8] of |log(w / w_rest)|, w the deformed
// mesh's width across the frame's spine, w_rest the rest mesh's across the
// rest spine (LimbWidthChange; both runs measured along the same fitted
// spines); the table shows the mean over limbs and frames and the worst
// limb's mean, results.csv every limb. Contact sheets: the "sk" deformer
// (the default), the "kp" one with --nosheet_subkeys.
//
//   toonstyle-deform-eval [--characters DIR] [--motions DIR] [--out DIR]
//
// Characters: every sub-folder of --characters holding texture.png,
// mask.png and char_cfg.yaml (AnimatedDrawings layout). Motions: every .bvh
// of --motions. Defaults: ../shared/data/animated_drawings/{characters,bvh}
// (or $TOONSTYLE_SHARED_DIR/...).
#include <algorithm>
#include <array>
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
#include "core/deform/limb_model.h"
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
ABSL_FLAG(int, subkeys_per_bone, 3, "subkey points per limb bone in the 'sk' run");
ABSL_FLAG(bool, sheet_subkeys, true, "render the contact sheets with the subkey deformer (else key points only)");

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

// One deformer's figures on a clip.
struct Variant {
  double distortion_mean = 0, distortion_worst = 0, handle_mean = 0, handle_worst = 0;
  double width_mean = 0;                  // over limbs and frames
  std::array<double, deform::kNumLimbs> width_limb{};  // per limb, over frames
  std::array<int, deform::kNumLimbs> width_n{};
  double solve_ms = 0;
  // Accumulators.
  double dist_sum = 0;
  long long dist_n = 0;
};

struct Row {
  std::string character, motion;
  int vertices = 0, triangles = 0, frames = 0, subkeys = 0;
  Variant kp, sk;  // key points only; key points + subkeys
  double setup_ms = 0, setup_sk_ms = 0, raster_ms = 0, composite_ms = 0;
};

// Deforms one frame with d and adds its figures to *out.
absl::Status Measure(const deform::CharacterDeformer& d, const deform::CharacterDeformer& spines,
                     const Eigen::MatrixXd& pose, const Eigen::VectorXd& ts, Variant* out) {
  Eigen::MatrixXd v;
  const auto t0 = std::chrono::steady_clock::now();
  if (absl::Status s = d.Deform(pose, &v); !s.ok()) return s;
  out->solve_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const Eigen::MatrixXd& rest = d.mesh().V;
  for (Eigen::Index t = 0; t < d.mesh().F.rows(); ++t) {
    const auto [a, b] = Distortion(rest, v, d.mesh().F, t);
    out->dist_sum += a + b;
    out->dist_n += 2;
    out->distortion_worst = std::max({out->distortion_worst, a, b});
  }
  // Key points only (the subkeys' own error is not comparable across runs).
  double handle = 0;
  for (int j = 0; j < kNumJoints; ++j)
    handle = std::max(handle, (deform::PointOn(v, d.mesh().F, d.arap().handles[j]) - pose.row(j).transpose()).norm());
  out->handle_mean += handle;
  out->handle_worst = std::max(out->handle_worst, handle);
  const Eigen::VectorXd w = deform::LimbWidthChange(spines, pose, spines.subkeys().omega, v, ts);
  for (int l = 0; l < deform::kNumLimbs; ++l) {
    if (!std::isfinite(w(l))) continue;
    out->width_limb[l] += w(l);
    ++out->width_n[l];
  }
  return absl::OkStatus();
}

void Finish(int frames, Variant* v) {
  v->distortion_mean = v->dist_sum / std::max<long long>(1, v->dist_n);
  v->handle_mean /= std::max(1, frames);
  v->solve_ms /= std::max(1, frames);
  double sum = 0;
  int n = 0;
  for (int l = 0; l < deform::kNumLimbs; ++l) {
    sum += v->width_limb[l];
    n += v->width_n[l];
    v->width_limb[l] = v->width_n[l] > 0 ? v->width_limb[l] / v->width_n[l] : std::nan("");
  }
  v->width_mean = n > 0 ? sum / n : std::nan("");
}

double WorstLimb(const Variant& v) {
  double w = 0;
  for (double x : v.width_limb) {
    if (std::isfinite(x)) w = std::max(w, x);
  }
  return w;
}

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
    deform::DeformerOptions key_points_only;
    key_points_only.subkeys.enabled = false;
    absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(*c, key_points_only);
    if (!d.ok()) return Fail(std::string(d.status().message()));
    const auto t1 = std::chrono::steady_clock::now();
    const double setup_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    auto plain = std::make_shared<const deform::CharacterDeformer>(*std::move(d));
    deform::DeformerOptions with_subkeys;
    with_subkeys.subkeys.enabled = true;
    with_subkeys.subkeys.points_per_bone = absl::GetFlag(FLAGS_subkeys_per_bone);
    absl::StatusOr<deform::CharacterDeformer> ds = deform::CharacterDeformer::Create(*c, with_subkeys);
    if (!ds.ok()) return Fail(std::string(ds.status().message()));
    const double setup_sk_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    auto subkeyed = std::make_shared<const deform::CharacterDeformer>(*std::move(ds));
    for (int l = 0; l < deform::kNumLimbs; ++l) {
      const deform::LimbFit& fit = subkeyed->subkeys().fits[l];
      std::fprintf(stderr, "%s %s: omega (%.3f, %.3f)%s%s\n", c->name.c_str(), deform::LimbName(l).c_str(),
                   subkeyed->subkeys().omega[l].w1, subkeyed->subkeys().omega[l].w2, fit.measured ? "" : ", straight: ",
                   fit.reason.c_str());
    }
    std::fprintf(stderr, "%s: setup %.1f ms key points only, %.1f ms with %d subkeys\n", c->name.c_str(), setup_ms,
                 setup_sk_ms, subkeyed->num_subkeys());
    auto deformer = absl::GetFlag(FLAGS_sheet_subkeys) ? subkeyed : plain;
    const Eigen::VectorXd ts = Eigen::VectorXd::LinSpaced(7, 0.2, 0.8);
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
      row.setup_sk_ms = setup_sk_ms;
      row.subkeys = subkeyed->num_subkeys();
      for (int f = 0; f < r->num_frames(); f += stride) {
        Eigen::MatrixXd pose(kNumJoints, 2);
        for (int j = 0; j < kNumJoints; ++j) pose.row(j) << (*kp)(f, 2 * j), (*kp)(f, 2 * j + 1);
        for (auto [dd, var] : {std::pair{plain.get(), &row.kp}, std::pair{subkeyed.get(), &row.sk}}) {
          if (absl::Status s = Measure(*dd, *subkeyed, pose, ts, var); !s.ok())
            return Fail(absl::StrCat(c->name, " x ", name, " frame ", f, ": ", s.message()));
        }
        raster::FrameTimings ft;
        if (absl::StatusOr<cv::Mat> img = r->RenderFrame(f, &ft); !img.ok()) return Fail(std::string(img.status().message()));
        row.raster_ms += ft.raster_ms;
        row.composite_ms += ft.composite_ms;
        ++row.frames;
      }
      Finish(row.frames, &row.kp);
      Finish(row.frames, &row.sk);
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
      std::fprintf(stderr, "%s x %s: %d frames, distortion %.3f / %.3f (subkeys %.3f / %.3f), width %.4f (%.4f)\n",
                   c->name.c_str(), name.c_str(), row.frames, row.kp.distortion_mean, row.kp.distortion_worst,
                   row.sk.distortion_mean, row.sk.distortion_worst, row.kp.width_mean, row.sk.width_mean);
    }
    cv::Mat sheet;
    cv::vconcat(sheet_rows, sheet);
    const std::string path = (fs::path(out) / absl::StrCat("sheet_", c->name, ".png")).string();
    if (!cv::imwrite(path, sheet)) return Fail(absl::StrCat("cannot write ", path));
  }
  std::string csv = "character,motion,vertices,triangles,frames,subkeys";
  for (const char* v : {"kp", "sk"}) {
    csv += absl::StrCat(",", v, "_distortion_mean,", v, "_distortion_worst,", v, "_handle_error_mean_px,", v,
                        "_handle_error_worst_px,", v, "_width_mean,", v, "_solve_ms");
    for (int l = 0; l < deform::kNumLimbs; ++l) csv += absl::StrCat(",", v, "_width_", deform::LimbName(l));
  }
  csv += ",kp_setup_ms,sk_setup_ms,raster_ms,composite_ms\n";
  std::printf("%-6s %-14s %5s %6s %3s | %7s %7s %7s %7s %6s %6s | %7s %7s %7s %7s %6s %6s\n", "char", "motion", "#V",
              "frames", "#S", "dist", "worst", "width", "w_limb", "handle", "solve", "dist", "worst", "width",
              "w_limb", "handle", "solve");
  Variant kp_all, sk_all;
  for (const Row& r : rows) {
    std::printf("%-6s %-14s %5d %6d %3d | %7.4f %7.3f %7.4f %7.4f %6.3f %6.3f | %7.4f %7.3f %7.4f %7.4f %6.3f %6.3f\n",
                r.character.c_str(), r.motion.c_str(), r.vertices, r.frames, r.subkeys, r.kp.distortion_mean,
                r.kp.distortion_worst, r.kp.width_mean, WorstLimb(r.kp), r.kp.handle_worst, r.kp.solve_ms,
                r.sk.distortion_mean, r.sk.distortion_worst, r.sk.width_mean, WorstLimb(r.sk), r.sk.handle_worst,
                r.sk.solve_ms);
    csv += absl::StrFormat("%s,%s,%d,%d,%d,%d", r.character, r.motion, r.vertices, r.triangles, r.frames, r.subkeys);
    for (const Variant* v : {&r.kp, &r.sk}) {
      csv += absl::StrFormat(",%.6g,%.6g,%.6g,%.6g,%.6g,%.4g", v->distortion_mean, v->distortion_worst,
                             v->handle_mean, v->handle_worst, v->width_mean, v->solve_ms);
      for (double w : v->width_limb) csv += absl::StrFormat(",%.6g", w);
    }
    csv += absl::StrFormat(",%.4g,%.4g,%.4g,%.4g\n", r.setup_ms, r.setup_sk_ms, r.raster_ms, r.composite_ms);
    for (auto [all, v] : {std::pair{&kp_all, &r.kp}, std::pair{&sk_all, &r.sk}}) {
      all->distortion_mean += v->distortion_mean / static_cast<double>(rows.size());
      all->distortion_worst = std::max(all->distortion_worst, v->distortion_worst);
      all->width_mean += v->width_mean / static_cast<double>(rows.size());
      all->handle_worst = std::max(all->handle_worst, v->handle_worst);
      all->solve_ms += v->solve_ms / static_cast<double>(rows.size());
    }
  }
  std::printf("%-6s %-14s %5s %6s %3s | %7.4f %7.3f %7.4f %7s %6.3f %6.3f | %7.4f %7.3f %7.4f %7s %6.3f %6.3f\n", "all",
              "(mean of rows)", "", "", "", kp_all.distortion_mean, kp_all.distortion_worst, kp_all.width_mean, "",
              kp_all.handle_worst, kp_all.solve_ms, sk_all.distortion_mean, sk_all.distortion_worst, sk_all.width_mean,
              "", sk_all.handle_worst, sk_all.solve_ms);
  std::printf("left: key points only; right: key points + subkeys (#S per character). dist: |log sigma| of each "
              "triangle's affine map (mean over triangles, frames, both sigmas; worst); width: mean over limbs and "
              "frames of |log(w / w_rest)| across the limb's Bezier spine; w_limb: the worst limb's mean; handle: "
              "worst distance between a key point and where the deformed mesh puts it (px); solve: ms per frame.\n");
  std::ofstream f(fs::path(out) / "results.csv");
  f << csv;
  if (!f.flush()) return Fail("cannot write results.csv");
  return 0;
}
