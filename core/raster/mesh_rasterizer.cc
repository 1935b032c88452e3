#include "core/raster/mesh_rasterizer.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <opencv2/core/check.hpp>

#include "absl/strings/str_format.h"
#include "core/raster/mesh_boundary.h"
#include "core/raster/parallel_tasks.h"
#include "core/raster/triangle_raster.h"

namespace toonstyle::raster {
namespace {

constexpr int kMaxThreads = 256;
// Triangles set up per task, and bands per thread (several, so that a thread
// finishing an empty band takes another one: the character rarely covers the
// canvas evenly).
constexpr int kSetupChunk = 256;
constexpr int kBandsPerThread = 6;

std::string TypeName(int type) { return cv::typeToString(type); }

absl::Status CheckMatrix(const Eigen::MatrixXd& m, const char* what, Eigen::Index rows) {
  if (m.cols() != 2 || (rows >= 0 && m.rows() != rows)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s is %d by %d, expected #V by 2 with #V = %d", what, m.rows(), m.cols(),
        rows >= 0 ? rows : m.rows()));
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (!std::isfinite(m(i, 0)) || !std::isfinite(m(i, 1))) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s of vertex %d is not finite: (%g, %g)", what, i, m(i, 0), m(i, 1)));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckPositions(const Eigen::MatrixXd& positions, int num_vertices) {
  if (absl::Status s = CheckMatrix(positions, "positions", num_vertices); !s.ok()) return s;
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    if (std::abs(positions(i, 0)) >= kMaxPositionMagnitude ||
        std::abs(positions(i, 1)) >= kMaxPositionMagnitude) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "positions of vertex %d, (%g, %g), is beyond +-%g pixels", i, positions(i, 0),
          positions(i, 1), kMaxPositionMagnitude));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckOrder(const std::vector<int>& order, int num_faces) {
  if (order.empty()) return absl::OkStatus();
  std::vector<int> seen(num_faces, -1);
  for (size_t i = 0; i < order.size(); ++i) {
    const int f = order[i];
    if (f < 0 || f >= num_faces) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "order[%d] = %d is outside [0, #F = %d)", i, f, num_faces));
    }
    if (seen[f] >= 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "order[%d] = %d repeats order[%d] (a triangle is drawn at most once)", i, f, seen[f]));
    }
    seen[f] = static_cast<int>(i);
  }
  return absl::OkStatus();
}

struct Scratch {
  std::vector<internal::TriangleSetup> setup;
  std::vector<std::pair<int, int>> rows;
  std::vector<internal::CoverageLine> lines;
};

}  // namespace

bool MeshRasterOptions::IsValid(std::string* error) const {
  std::string e;
  if (num_threads < 1 || num_threads > kMaxThreads) {
    e = absl::StrFormat("num_threads = %d is outside [1, %d]", num_threads, kMaxThreads);
  }
  if (error != nullptr) *error = e;
  return e.empty();
}

absl::Status ValidateCanvas(const cv::Mat& canvas, const char* what) {
  if (canvas.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s is empty (allocate it, e.g. with NewCanvas(width, height, CV_32FC4))", what));
  }
  if (canvas.type() != CV_32FC4 && canvas.type() != CV_8UC4) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s must be CV_32FC4 or CV_8UC4 (premultiplied BGRA), got %s", what,
        TypeName(canvas.type())));
  }
  if (canvas.dims != 2 || canvas.cols > kMaxCanvasSide || canvas.rows > kMaxCanvasSide ||
      int64_t{canvas.cols} * canvas.rows > kMaxCanvasPixels) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s is %d x %d pixels, more than %d per side or %d in all", what, canvas.cols,
        canvas.rows, kMaxCanvasSide, kMaxCanvasPixels));
  }
  return absl::OkStatus();
}

absl::StatusOr<cv::Mat> TextureWithMask(const cv::Mat& texture, const cv::Mat& mask) {
  if (texture.empty() || (texture.type() != CV_8UC3 && texture.type() != CV_8UC4)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "texture must be a non-empty CV_8UC3 or CV_8UC4 image, got %s",
        texture.empty() ? std::string("an empty one") : TypeName(texture.type())));
  }
  if (mask.type() != CV_8UC1 || mask.size() != texture.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "mask must be CV_8UC1 of the texture's size %d x %d, got %s of %d x %d", texture.cols,
        texture.rows, TypeName(mask.type()), mask.cols, mask.rows));
  }
  cv::Mat out(texture.rows, texture.cols, CV_8UC4);
  const int channels = texture.channels();
  for (int r = 0; r < texture.rows; ++r) {
    const uint8_t* s = texture.ptr<uint8_t>(r);
    const uint8_t* m = mask.ptr<uint8_t>(r);
    uint8_t* d = out.ptr<uint8_t>(r);
    for (int c = 0; c < texture.cols; ++c, s += channels, d += 4) {
      const int a = channels == 4 ? s[3] : 255;
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
      d[3] = static_cast<uint8_t>((a * m[c] + 127) / 255);
    }
  }
  return out;
}

absl::StatusOr<cv::Mat> NewCanvas(int width, int height, int type) {
  if (width < 1 || height < 1 || width > kMaxCanvasSide || height > kMaxCanvasSide ||
      int64_t{width} * height > kMaxCanvasPixels) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "canvas size %d x %d is outside 1..%d per side and %d pixels in all", width, height,
        kMaxCanvasSide, kMaxCanvasPixels));
  }
  if (type != CV_32FC4 && type != CV_8UC4) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "canvas type must be CV_32FC4 or CV_8UC4, got %s", TypeName(type)));
  }
  return cv::Mat(height, width, type, cv::Scalar::all(0));
}

absl::Status MeshRasterPrecompute(const cv::Mat& texture, const Eigen::MatrixXd& uv,
                                  const Eigen::MatrixXi& F, MeshRasterPrecomputation* data) {
  if (data == nullptr) return absl::InvalidArgumentError("data is null");
  if (texture.empty()) return absl::InvalidArgumentError("texture is empty");
  if (texture.type() != CV_8UC4) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "texture must be CV_8UC4 (BGRA, straight alpha), got %s", TypeName(texture.type())));
  }
  if (uv.rows() == 0) return absl::InvalidArgumentError("uv has no vertices");
  if (absl::Status s = CheckMatrix(uv, "uv", -1); !s.ok()) return s;
  if (F.cols() != 3 || F.rows() == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "F is %d by %d, expected #F by 3 with #F >= 1", F.rows(), F.cols()));
  }
  const int nv = static_cast<int>(uv.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (F(f, k) < 0 || F(f, k) >= nv) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "F(%d, %d) = %d is outside [0, #V = %d) (#V from uv)", f, k, F(f, k), nv));
      }
    }
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 2) == F(f, 0)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "F row %d (%d, %d, %d) repeats a vertex", f, F(f, 0), F(f, 1), F(f, 2)));
    }
  }
  MeshRasterPrecomputation out;
  out.num_vertices = nv;
  out.F = F;
  out.uv = uv;
  internal::FindBoundary(&out);
  // Premultiplied once, so bilinear sampling never mixes in the colour of
  // transparent texels.
  out.premultiplied.create(texture.rows, texture.cols, CV_8UC4);
  for (int r = 0; r < texture.rows; ++r) {
    const uint8_t* s = texture.ptr<uint8_t>(r);
    uint8_t* d = out.premultiplied.ptr<uint8_t>(r);
    for (int c = 0; c < texture.cols; ++c, s += 4, d += 4) {
      const int a = s[3];
      for (int k = 0; k < 3; ++k) d[k] = static_cast<uint8_t>((s[k] * a + 127) / 255);
      d[3] = static_cast<uint8_t>(a);
    }
  }
  *data = std::move(out);
  return absl::OkStatus();
}

absl::Status RasterizeMesh(const MeshRasterPrecomputation& data,
                           const Eigen::MatrixXd& positions, const std::vector<int>& order,
                           const MeshRasterOptions& options, cv::Mat* canvas) {
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError("options: " + error);
  if (canvas == nullptr) return absl::InvalidArgumentError("canvas is null");
  if (absl::Status s = ValidateCanvas(*canvas); !s.ok()) return s;
  const int nf = static_cast<int>(data.F.rows());
  if (nf == 0 || data.premultiplied.empty()) {
    return absl::InvalidArgumentError("data is not filled (call MeshRasterPrecompute first)");
  }
  if (absl::Status s = CheckPositions(positions, data.num_vertices); !s.ok()) return s;
  if (absl::Status s = CheckOrder(order, nf); !s.ok()) return s;

  const int width = canvas->cols, height = canvas->rows;
  // Per-frame buffers, kept by the calling thread from call to call, so a
  // frame loop neither allocates nor page-faults them again.
  thread_local Scratch scratch;
  std::vector<internal::CoverageLine>& lines = scratch.lines;
  if (options.antialias) internal::BoundaryLines(data, positions, &lines);
  std::vector<internal::TriangleSetup>& setup = scratch.setup;
  setup.resize(nf);
  // Rows of each triangle, apart from the rest: every band scans them all.
  std::vector<std::pair<int, int>>& rows = scratch.rows;
  rows.resize(nf);
  auto setup_chunk = [&](int chunk) {
    const int end = std::min(nf, (chunk + 1) * kSetupChunk);
    for (int f = chunk * kSetupChunk; f < end; ++f) {
      internal::TriangleInput in;
      for (int k = 0; k < 3; ++k) {
        const int v = data.F(f, k);
        in.p[k][0] = positions(v, 0);
        in.p[k][1] = positions(v, 1);
        in.uv[k][0] = data.uv(v, 0);
        in.uv[k][1] = data.uv(v, 1);
        if (options.antialias) in.line[k] = data.face_boundary_edge(f, k);
      }
      in.near_boundary = options.antialias && data.coverage_offsets[f + 1] > data.coverage_offsets[f];
      internal::SetupTriangle(in, width, height, &setup[f]);
      rows[f] = {setup[f].y0, setup[f].y1};
    }
  };
  const int threads = std::min(options.num_threads, height);
  const int bands = threads == 1 ? 1 : std::min(height, threads * kBandsPerThread);
  const int num_drawn = order.empty() ? nf : static_cast<int>(order.size());
  auto draw_band = [&](int band) {
    const int row0 = static_cast<int>(int64_t{height} * band / bands);
    const int row1 = static_cast<int>(int64_t{height} * (band + 1) / bands);
    if (options.clear) {
      canvas->rowRange(row0, row1).setTo(cv::Scalar::all(0));
    }
    for (int i = 0; i < num_drawn; ++i) {
      const int f = order.empty() ? i : order[i];
      if (rows[f].second <= row0 || rows[f].first >= row1) continue;
      const internal::TriangleSetup& t = setup[f];
      internal::LineSet coverage;
      if (options.antialias) {
        coverage.lines = lines.data();
        coverage.ids = data.coverage_edges.data() + data.coverage_offsets[f];
        coverage.count = data.coverage_offsets[f + 1] - data.coverage_offsets[f];
      }
      internal::DrawTriangleRows(t, coverage, data.premultiplied, row0, row1, canvas);
    }
  };
  internal::RunTaskPhases(threads, {{(nf + kSetupChunk - 1) / kSetupChunk, setup_chunk},
                                    {bands, draw_band}});
  return absl::OkStatus();
}

absl::Status RasterizeMesh(const cv::Mat& texture, const Eigen::MatrixXd& uv,
                           const Eigen::MatrixXd& positions, const Eigen::MatrixXi& F,
                           const std::vector<int>& order, const MeshRasterOptions& options,
                           cv::Mat* canvas) {
  MeshRasterPrecomputation data;
  if (absl::Status s = MeshRasterPrecompute(texture, uv, F, &data); !s.ok()) return s;
  return RasterizeMesh(data, positions, order, options, canvas);
}

}  // namespace toonstyle::raster
