// Benchmark of the CPU mesh rasterizer (issue 8: rasterization under 4 ms
// per frame at 1280x720 with a ~2,000-vertex mesh on these 2 cores).
//
// Scene: a real drawn character (AnimatedDrawings char1 texture.png, from
// $TOONSTYLE_SHARED_DIR or the build's ../shared; its alpha is opaque
// everywhere, so mask.png beside it becomes the alpha), triangulated by a
// regular grid clipped to that alpha (cells with any non-transparent texel
// within one texel; the bench's own helper, not core/deform's mesh from
// mask), scaled so that the mesh's area is a third of a 1280x720 frame (the
// portrait character is then a little taller than the frame: hair and feet
// leave it), and bent smoothly about its feet, differently in every frame.
// Reports, in one run:
//   - the mesh (vertices, triangles, boundary edges) and the share of the
//     frame it and the silhouette cover on the canvas;
//   - RasterizeMesh per frame, float and 8-bit canvases, 1 and 2 threads:
//     the draw alone (canvas cleared before, untimed) and with the clear
//     fused (options.clear); median and mean wall time over the frames and
//     the process CPU time per frame (all threads: the work, whatever else
//     runs on the machine), of the run with the lowest median;
//   - the baseline the issue names: per triangle cv::warpAffine of the
//     texture into the triangle's box + a fillConvexPoly mask + copyTo
//     (no blending, no anti-aliasing), with OpenCV's threads as configured
//     and with cv::setNumThreads(1);
//   - CompositeCanvas (canvas over white into BGR for MP4, or straight BGRA
//     for PNG), 1 and 2 threads;
//   - how far the baseline's frame is from ours (mean |difference| in BGR
//     levels over the frame: both draw the same picture);
//   - a RESULT line against the target.
//
// Usage: raster_bench [--frames=N] [--runs=R] [--vertices=V] [--texture=PATH]
//                     [--scale=S] [--png=PATH (writes one composited frame)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <time.h>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "core/raster/canvas_composite.h"
#include "core/raster/mesh_rasterizer.h"

ABSL_FLAG(int, frames, 100, "frames per run (each with its own bend)");
ABSL_FLAG(int, runs, 5, "runs per configuration; the one with the lowest median is reported");
ABSL_FLAG(int, vertices, 2000, "approximate mesh vertex count");
ABSL_FLAG(std::string, texture, "", "texture PNG (default: <shared>/data/animated_drawings/"
                                    "characters/char1/texture.png)");
ABSL_FLAG(std::string, png, "", "if set, writes one composited frame there");
ABSL_FLAG(double, scale, 0, "texture pixels to frame pixels; 0: the mesh's area is a "
                            "third of the frame");

namespace {

using Clock = std::chrono::steady_clock;
using toonstyle::raster::CompositeCanvas;
using toonstyle::raster::CompositeOptions;
using toonstyle::raster::CompositeOutput;
using toonstyle::raster::MeshRasterOptions;
using toonstyle::raster::MeshRasterPrecomputation;

constexpr int kWidth = 1280, kHeight = 720;
constexpr double kTargetMs = 4.0;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Stats {
  double median = 0, mean = 0;
  double cpu = 0;  // process CPU time per frame (all threads), ms
};

// CPU time of the whole process: what the work costs, whatever else runs.
double CpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

Stats Summarize(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  Stats s;
  s.median = v[v.size() / 2];
  for (double x : v) s.mean += x / v.size();
  return s;
}

struct Mesh {
  Eigen::MatrixXd uv;  // #V by 2 texture pixels
  Eigen::MatrixXi F;   // #F by 3
};

// Grid of cells `step` texels wide; a cell is kept when a texel within one
// texel of it is not transparent; each kept cell gives two triangles.
Mesh GridMeshFromAlpha(const cv::Mat& texture, int step) {
  cv::Mat alpha;
  cv::extractChannel(texture, alpha, 3);
  cv::dilate(alpha, alpha, cv::Mat::ones(3, 3, CV_8U));
  const int nx = (texture.cols + step - 1) / step, ny = (texture.rows + step - 1) / step;
  std::vector<int> index((nx + 1) * (ny + 1), -1);
  std::vector<Eigen::Vector2d> verts;
  std::vector<Eigen::Vector3i> tris;
  auto vertex = [&](int i, int j) {
    int& id = index[j * (nx + 1) + i];
    if (id < 0) {
      id = static_cast<int>(verts.size());
      verts.emplace_back(i * step, j * step);
    }
    return id;
  };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const cv::Rect cell(i * step, j * step, std::min(step, texture.cols - i * step),
                          std::min(step, texture.rows - j * step));
      if (cv::countNonZero(alpha(cell)) == 0) continue;
      const int a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i, j + 1), d = vertex(i + 1, j + 1);
      tris.emplace_back(a, b, d);
      tris.emplace_back(a, d, c);
    }
  }
  Mesh m;
  m.uv.resize(static_cast<Eigen::Index>(verts.size()), 2);
  for (size_t v = 0; v < verts.size(); ++v) m.uv.row(v) = verts[v].transpose();
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) m.F.row(f) = tris[f].transpose();
  return m;
}

double MeshArea(const Eigen::MatrixXd& p, const Eigen::MatrixXi& F) {
  double area = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector2d a = p.row(F(f, 0)), b = p.row(F(f, 1)), c = p.row(F(f, 2));
    const Eigen::Vector2d u = b - a, w = c - a;
    area += 0.5 * std::abs(u.x() * w.y() - u.y() * w.x());
  }
  return area;
}

// Frame f: uv scaled by s, feet at the bottom centre of the frame, bent about
// the feet by an angle that grows towards the head and swings with f.
Eigen::MatrixXd Pose(const Mesh& m, const cv::Size& tex, double s, int f) {
  const double bend = 0.35 * std::sin(2 * 3.14159265358979 * f / 50.0);
  const Eigen::Vector2d feet(tex.width / 2.0, tex.height);
  Eigen::MatrixXd p(m.uv.rows(), 2);
  for (Eigen::Index v = 0; v < m.uv.rows(); ++v) {
    const Eigen::Vector2d d = (Eigen::Vector2d(m.uv.row(v)) - feet) * s;
    const double up = std::clamp(-d.y() / (tex.height * s), 0.0, 1.0);
    const double angle = bend * up * up;
    const Eigen::Vector2d r(std::cos(angle) * d.x() - std::sin(angle) * d.y(),
                            std::sin(angle) * d.x() + std::cos(angle) * d.y());
    // Centred: as much leaves the frame at the top as at the bottom.
    p.row(v) = (r + Eigen::Vector2d(kWidth / 2.0, 0.5 * (kHeight + tex.height * s))).transpose();
  }
  return p;
}

// The baseline: per triangle, warp the texture into the triangle's
// box and copy it through a polygon mask (straight BGRA, last one wins).
void WarpAffineBaseline(const cv::Mat& texture, const Mesh& m, const Eigen::MatrixXd& p,
                        cv::Mat* canvas) {
  const cv::Rect frame(0, 0, canvas->cols, canvas->rows);
  cv::Mat patch, mask;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    cv::Point2f src[3], dst[3];
    std::vector<cv::Point> poly(3);
    for (int k = 0; k < 3; ++k) {
      const int v = m.F(f, k);
      // OpenCV puts pixel centres at integers: continuous - 0.5.
      src[k] = cv::Point2f(static_cast<float>(m.uv(v, 0) - 0.5), static_cast<float>(m.uv(v, 1) - 0.5));
      dst[k] = cv::Point2f(static_cast<float>(p(v, 0) - 0.5), static_cast<float>(p(v, 1) - 0.5));
    }
    const cv::Rect box = cv::boundingRect(std::vector<cv::Point2f>(dst, dst + 3)) & frame;
    if (box.empty()) continue;
    for (int k = 0; k < 3; ++k) {
      dst[k] -= cv::Point2f(static_cast<float>(box.x), static_cast<float>(box.y));
      poly[k] = cv::Point(cvRound(dst[k].x * 16), cvRound(dst[k].y * 16));
    }
    const cv::Mat a = cv::getAffineTransform(src, dst);
    cv::warpAffine(texture, patch, a, box.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    mask.create(box.size(), CV_8U);
    mask.setTo(0);
    cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8, 4);
    patch.copyTo((*canvas)(box), mask);
  }
}

// The run with the lowest median of `runs` runs of `frames` frames (on a
// shared machine other jobs only ever add time); frame_ms(f) times frame f.
template <typename Fn>
Stats BestOf(int runs, int frames, Fn&& frame_ms) {
  Stats best{1e30, 1e30, 0};
  for (int r = 0; r < runs; ++r) {
    std::vector<double> t;
    const double cpu0 = CpuMs();
    for (int f = 0; f < frames; ++f) t.push_back(frame_ms(f));
    Stats s = Summarize(t);
    s.cpu = (CpuMs() - cpu0) / frames;
    if (s.median < best.median) best = s;
  }
  return best;
}

// Loads the texture (alpha from mask.png beside it when there is one);
// false with a message on failure.
bool LoadCharacter(std::string path, cv::Mat* texture, std::string* alpha_from) {
  if (path.empty()) {
    const char* env = std::getenv("TOONSTYLE_SHARED_DIR");
    const std::filesystem::path shared = env && *env ? env : TOONSTYLE_DEFAULT_SHARED_DIR;
    path = (shared / "data/animated_drawings/characters/char1/texture.png").string();
  }
  *texture = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (texture->empty() || texture->type() != CV_8UC4) {
    std::fprintf(stderr, "cannot read an RGBA texture from %s\n", path.c_str());
    return false;
  }
  // AnimatedDrawings' texture.png is opaque everywhere; the silhouette is
  // mask.png beside it, which becomes the alpha.
  const std::string mask_path = (std::filesystem::path(path).parent_path() / "mask.png").string();
  const cv::Mat mask = cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
  *alpha_from = "texture alpha";
  if (!mask.empty()) {
    absl::StatusOr<cv::Mat> masked = toonstyle::raster::TextureWithMask(*texture, mask);
    if (!masked.ok()) {
      std::fprintf(stderr, "%s: %s\n", mask_path.c_str(),
                   std::string(masked.status().message()).c_str());
      return false;
    }
    *texture = *masked;
    *alpha_from = "texture alpha x mask.png";
  }
  std::printf("texture %s (%d x %d), silhouette from %s\n", path.c_str(), texture->cols,
              texture->rows, alpha_from->c_str());
  return true;
}

// What the canvas shows of frame `pose`: the mesh (drawn with an opaque
// texture) and the silhouette, as shares of the frame.
void ReportCoverage(const cv::Mat& texture, const Mesh& mesh,
                    const MeshRasterPrecomputation& data, const Eigen::MatrixXd& pose) {
  const cv::Mat white(texture.size(), CV_8UC4, cv::Scalar::all(255));
  cv::Mat all = *toonstyle::raster::NewCanvas(kWidth, kHeight, CV_8UC4);
  cv::Mat drawing = all.clone();
  (void)toonstyle::raster::RasterizeMesh(white, mesh.uv, pose, mesh.F, {}, {}, &all);
  (void)toonstyle::raster::RasterizeMesh(data, pose, {}, {}, &drawing);
  cv::Mat a, b;
  cv::extractChannel(all, a, 3);
  cv::extractChannel(drawing, b, 3);
  std::printf("on the canvas (frame 0): mesh %.1f%%, silhouette %.1f%% of the pixels\n",
              100.0 * cv::countNonZero(a) / (kWidth * kHeight),
              100.0 * cv::countNonZero(b) / (kWidth * kHeight));
}

// RasterizeMesh on both canvas types and 1, 2 threads; returns the 2-thread
// medians (float, 8-bit) and leaves the float canvas of the last frame.
std::pair<double, double> BenchRasterizer(const MeshRasterPrecomputation& data,
                                          const std::vector<Eigen::MatrixXd>& poses, int runs,
                                          cv::Mat* float_canvas) {
  const int frames = static_cast<int>(poses.size());
  double draw_float = 0, draw_bytes = 0;
  for (int type : {CV_32FC4, CV_8UC4}) {
    for (int threads : {1, 2}) {
      cv::Mat canvas = *toonstyle::raster::NewCanvas(kWidth, kHeight, type);
      MeshRasterOptions o;
      o.num_threads = threads;
      const Stats draw = BestOf(runs, frames, [&](int f) {
        canvas.setTo(cv::Scalar::all(0));
        const auto a = Clock::now();
        (void)toonstyle::raster::RasterizeMesh(data, poses[f], {}, o, &canvas);
        return Ms(a, Clock::now());
      });
      o.clear = true;
      const Stats fused = BestOf(runs, frames, [&](int f) {
        const auto a = Clock::now();
        (void)toonstyle::raster::RasterizeMesh(data, poses[f], {}, o, &canvas);
        return Ms(a, Clock::now());
      });
      std::printf("  RasterizeMesh %s, %d thread%s: draw %5.2f / %5.2f (cpu %5.2f)   "
                  "with clear %5.2f / %5.2f (cpu %5.2f)\n",
                  type == CV_32FC4 ? "float" : "8-bit", threads, threads > 1 ? "s" : " ",
                  draw.median, draw.mean, draw.cpu, fused.median, fused.mean, fused.cpu);
      if (threads == 2) (type == CV_32FC4 ? draw_float : draw_bytes) = draw.median;
      if (type == CV_32FC4 && threads == 1) *float_canvas = canvas.clone();
    }
  }
  return {draw_float, draw_bytes};
}

// The baseline with OpenCV's own threads, then with one; returns the first
// median and leaves the last frame in *straight.
double BenchBaseline(const cv::Mat& texture, const Mesh& mesh,
                     const std::vector<Eigen::MatrixXd>& poses, int runs, cv::Mat* straight) {
  straight->create(kHeight, kWidth, CV_8UC4);
  const int cv_threads = cv::getNumThreads();
  double baseline_ms = 0;
  for (int t : {cv_threads, 1}) {
    cv::setNumThreads(t);
    const Stats warp = BestOf(runs, static_cast<int>(poses.size()), [&](int f) {
      const auto a = Clock::now();
      straight->setTo(cv::Scalar::all(0));
      WarpAffineBaseline(texture, mesh, poses[f], straight);
      return Ms(a, Clock::now());
    });
    std::printf("  baseline warpAffine + mask copy, OpenCV threads %d: %5.2f / %5.2f (cpu %5.2f)\n",
                t, warp.median, warp.mean, warp.cpu);
    if (t == cv_threads) baseline_ms = warp.median;
  }
  cv::setNumThreads(cv_threads);
  return baseline_ms;
}

void BenchComposite(const cv::Mat& canvas, int frames, int runs) {
  cv::Mat out;
  for (CompositeOutput kind : {CompositeOutput::kBgr, CompositeOutput::kBgra}) {
    for (int threads : {1, 2}) {
      CompositeOptions co;
      co.output = kind;
      co.num_threads = threads;
      const Stats comp = BestOf(runs, frames, [&](int) {
        const auto a = Clock::now();
        (void)CompositeCanvas(canvas, co, &out);
        return Ms(a, Clock::now());
      });
      std::printf("  CompositeCanvas float -> %s, %d thread%s: %5.2f / %5.2f (cpu %5.2f)\n",
                  kind == CompositeOutput::kBgr ? "BGR over white" : "straight BGRA", threads,
                  threads > 1 ? "s" : " ", comp.median, comp.mean, comp.cpu);
    }
  }
}

// Mean |ours - baseline| over white, BGR levels; writes ours to png_path if set.
void CompareWithBaseline(const cv::Mat& float_canvas, const cv::Mat& straight,
                         const std::string& png_path) {
  cv::Mat ours, theirs(kHeight, kWidth, CV_8UC3);
  (void)CompositeCanvas(float_canvas, CompositeOptions{}, &ours);
  for (int r = 0; r < kHeight; ++r) {
    for (int c = 0; c < kWidth; ++c) {
      const cv::Vec4b s = straight.at<cv::Vec4b>(r, c);
      for (int k = 0; k < 3; ++k) {
        theirs.at<cv::Vec3b>(r, c)[k] =
            cv::saturate_cast<uchar>((s[k] * s[3] + 255.0 * (255 - s[3])) / 255.0);
      }
    }
  }
  cv::Mat diff;
  cv::absdiff(ours, theirs, diff);
  const cv::Scalar mean_diff = cv::mean(diff);
  std::printf("  ours vs baseline, last frame over white: mean |diff| %.2f levels per channel\n",
              (mean_diff[0] + mean_diff[1] + mean_diff[2]) / 3);
  if (!png_path.empty()) cv::imwrite(png_path, ours);
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const int frames = std::max(1, absl::GetFlag(FLAGS_frames));
  const int runs = std::max(1, absl::GetFlag(FLAGS_runs));
  cv::Mat texture;
  std::string alpha_from;
  if (!LoadCharacter(absl::GetFlag(FLAGS_texture), &texture, &alpha_from)) return 1;
  // Cell size giving about --vertices vertices (vertex count falls with it).
  Mesh mesh;
  for (int step = 2; step < 64; ++step) {
    mesh = GridMeshFromAlpha(texture, step);
    if (mesh.uv.rows() <= absl::GetFlag(FLAGS_vertices)) break;
  }
  // The mesh's area a third of the frame (head and feet may leave it).
  const double scale = absl::GetFlag(FLAGS_scale) > 0
                           ? absl::GetFlag(FLAGS_scale)
                           : std::sqrt(kWidth * kHeight / 3.0 / MeshArea(mesh.uv, mesh.F));
  MeshRasterPrecomputation data;
  const auto t0 = Clock::now();
  if (absl::Status s = toonstyle::raster::MeshRasterPrecompute(texture, mesh.uv, mesh.F, &data);
      !s.ok()) {
    std::fprintf(stderr, "precompute: %s\n", std::string(s.message()).c_str());
    return 1;
  }
  const double precompute_ms = Ms(t0, Clock::now());
  std::vector<Eigen::MatrixXd> poses;
  for (int f = 0; f < frames; ++f) poses.push_back(Pose(mesh, texture.size(), scale, f));
  std::printf("mesh: %lld vertices, %lld triangles, %lld boundary edges, scale %.3f, "
              "mesh area %.1f%% of the %dx%d frame; precompute %.2f ms\n",
              static_cast<long long>(mesh.uv.rows()), static_cast<long long>(mesh.F.rows()),
              static_cast<long long>(data.boundary_edges.rows()), scale,
              100 * MeshArea(poses[0], mesh.F) / (kWidth * kHeight), kWidth, kHeight,
              precompute_ms);
  ReportCoverage(texture, mesh, data, poses[0]);
  std::printf("%d frames per run, best of %d runs; ms per frame (median / mean)\n", frames, runs);

  cv::Mat float_canvas, straight;
  const auto [draw_float, draw_bytes] = BenchRasterizer(data, poses, runs, &float_canvas);
  const double baseline_ms = BenchBaseline(texture, mesh, poses, runs, &straight);
  BenchComposite(float_canvas, frames, runs);
  CompareWithBaseline(float_canvas, straight, absl::GetFlag(FLAGS_png));

  const double best = std::min(draw_float, draw_bytes);
  std::printf("RESULT rasterize 1280x720, %lld vertices, 2 threads: %.2f ms per frame "
              "(float canvas %.2f, 8-bit %.2f; target < %.1f ms: %s), "
              "baseline warpAffine %.2f ms (%.1fx)\n",
              static_cast<long long>(mesh.uv.rows()), best, draw_float, draw_bytes, kTargetMs,
              std::max(draw_float, draw_bytes) < kTargetMs ? "met" : "NOT met", baseline_ms,
              baseline_ms / best);
  return 0;
}
