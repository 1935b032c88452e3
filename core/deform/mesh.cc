#include "core/deform/mesh.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <opencv2/core/check.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/deform/cdt.h"
#include "core/deform/mask_contours.h"

namespace toonstyle::deform {
namespace {

using internal::IPoint;

constexpr double kSqrt3 = 1.7320508075688772;
constexpr double kMinSpacing = 1.0;

// Hex lattice plus resampled contours: about 2A / (sqrt(3) s^2) + P / s.
double EstimateVertices(double area, double perimeter, double s) {
  return 2 * area / (kSqrt3 * s * s) + perimeter / s;
}

struct Points {
  std::vector<std::vector<IPoint>> loops;
  std::vector<IPoint> lattice;
  int count() const {
    int n = static_cast<int>(lattice.size());
    for (const auto& l : loops) n += static_cast<int>(l.size());
    return n;
  }
};

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - a - t * d).norm();
}

// Contour points at spacing s and the lattice points at least margin * s
// from every chord (found through a grid of cell size s over the chords).
Points MakePoints(const cv::Mat& fg, const std::vector<internal::Loop>& loops, double s,
                  double margin) {
  Points pts;
  pts.loops = internal::ResampleLoops(loops, s);
  const cv::Rect box = cv::boundingRect(fg);
  const int gw = static_cast<int>(std::ceil((box.width + 2) / s)) + 1;
  const int gh = static_cast<int>(std::ceil((box.height + 2) / s)) + 1;
  std::vector<std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> grid(
      static_cast<size_t>(gw) * gh);
  auto cell_of = [&](double v, double lo, int n) {
    return std::clamp(static_cast<int>(std::floor((v - lo) / s)), 0, n - 1);
  };
  const double ox = box.x - 1.0, oy = box.y - 1.0;
  for (const auto& loop : pts.loops) {
    for (size_t k = 0; k < loop.size(); ++k) {
      const Eigen::Vector2d a = internal::Unsnap(loop[k]);
      const Eigen::Vector2d b = internal::Unsnap(loop[(k + 1) % loop.size()]);
      for (int y = cell_of(std::min(a.y(), b.y()), oy, gh); y <= cell_of(std::max(a.y(), b.y()), oy, gh); ++y) {
        for (int x = cell_of(std::min(a.x(), b.x()), ox, gw); x <= cell_of(std::max(a.x(), b.x()), ox, gw); ++x) {
          grid[static_cast<size_t>(y) * gw + x].push_back({a, b});
        }
      }
    }
  }
  const double keep = margin * s;
  const double row = s * kSqrt3 / 2;
  for (int j = 0; box.y + j * row < box.y + box.height; ++j) {
    const double y = box.y + j * row;
    for (double x = box.x + (j % 2) * s / 2; x < box.x + box.width; x += s) {
      const int px = static_cast<int>(std::lround(x)), py = static_cast<int>(std::lround(y));
      if (px >= fg.cols || py >= fg.rows || !fg.at<uchar>(py, px)) continue;
      const Eigen::Vector2d p(x, y);
      const int cx = cell_of(x, ox, gw), cy = cell_of(y, oy, gh);
      bool near = false;
      for (int yy = std::max(cy - 1, 0); yy <= std::min(cy + 1, gh - 1) && !near; ++yy) {
        for (int xx = std::max(cx - 1, 0); xx <= std::min(cx + 1, gw - 1) && !near; ++xx) {
          for (const auto& [a, b] : grid[static_cast<size_t>(yy) * gw + xx]) {
            if (SegmentDistance(p, a, b) < keep) {
              near = true;
              break;
            }
          }
        }
      }
      if (!near) pts.lattice.push_back(internal::Snap(p));
    }
  }
  return pts;
}

// options.spacing, or the spacing whose point count is closest to the
// target: start from the estimate, then correct by sqrt(count / target)
// (counts scale as 1 / s^2 in the interior) a few times.
absl::StatusOr<std::pair<double, Points>> ChoosePoints(const cv::Mat& fg,
                                                       const std::vector<internal::Loop>& loops,
                                                       const MeshOptions& options) {
  const double area = cv::countNonZero(fg);
  double perimeter = 0;
  for (const auto& l : loops) perimeter += internal::Perimeter(l);
  if (options.spacing > 0) {
    const double n = EstimateVertices(area, perimeter, options.spacing);
    if (n > options.max_vertices) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "spacing %g px would give about %.0f vertices for %.0f mask pixels, more than "
          "max_vertices %d; use a larger spacing",
          options.spacing, n, area, options.max_vertices));
    }
    return std::pair{options.spacing, MakePoints(fg, loops, options.spacing, options.boundary_margin)};
  }
  // Solve 2A/sqrt(3) u^2 + P u - N = 0 for u = 1 / s.
  const double qa = 2 * area / kSqrt3, qb = perimeter, n = options.target_vertices;
  double s = 2 * qa / (-qb + std::sqrt(qb * qb + 4 * qa * n));
  s = std::max(s, kMinSpacing);
  double best_s = s;
  Points best;
  int best_err = -1;
  for (int iter = 0; iter < 5; ++iter) {
    Points pts = MakePoints(fg, loops, s, options.boundary_margin);
    const int count = pts.count();
    const int err = std::abs(count - options.target_vertices);
    if (best_err < 0 || err < best_err) {
      best_err = err;
      best_s = s;
      best = std::move(pts);
    }
    if (best_err <= options.target_vertices / 100 || (s == kMinSpacing && count < n)) break;
    s = std::max(kMinSpacing, s * std::sqrt(count / n));
  }
  return std::pair{best_s, std::move(best)};
}

absl::Status CheckMask(const cv::Mat& mask) {
  if (mask.empty()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("mask is empty (%d by %d pixels)", mask.cols, mask.rows));
  }
  if (mask.dims != 2 || mask.cols > kMaxMaskSide || mask.rows > kMaxMaskSide) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "mask is %d by %d pixels; at most %d a side", mask.cols, mask.rows, kMaxMaskSide));
  }
  const int t = mask.type();
  if (t != CV_8UC1 && t != CV_8UC3 && t != CV_8UC4) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "mask type %s is not supported (want CV_8UC1, CV_8UC3 or CV_8UC4)", cv::typeToString(t)));
  }
  return absl::OkStatus();
}

void Summarize(const Mesh& mesh, double s, MeshSummary* summary) {
  summary->num_pieces = mesh.piece.size() ? mesh.piece.maxCoeff() + 1 : 0;
  summary->boundary_vertices = 0;
  for (const auto& l : mesh.boundary) summary->boundary_vertices += static_cast<int>(l.size());
  double area = 0, min_angle = 180, min_area = 1e300;
  int below = 0;
  for (int f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector2d p[3] = {mesh.V.row(mesh.F(f, 0)), mesh.V.row(mesh.F(f, 1)),
                                  mesh.V.row(mesh.F(f, 2))};
    const Eigen::Vector2d e1 = p[1] - p[0], e2 = p[2] - p[0];
    const double a = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    area += a;
    min_area = std::min(min_area, a);
    double smallest = 180;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
      smallest = std::min(smallest, std::atan2(std::abs(u.x() * v.y() - u.y() * v.x()), u.dot(v)) * 180 / M_PI);
    }
    min_angle = std::min(min_angle, smallest);
    below += smallest < 20;
  }
  summary->mesh_area = area;
  summary->min_angle_degrees = mesh.F.rows() ? min_angle : 0;
  summary->fraction_below_20_degrees = mesh.F.rows() ? static_cast<double>(below) / mesh.F.rows() : 0;
  summary->min_area_over_spacing2 = mesh.F.rows() ? min_area / (s * s) : 0;
}

}  // namespace

bool MeshOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string message) {
    if (error) *error = std::move(message);
    return false;
  };
  if (!std::isfinite(spacing) || spacing < 0 || (spacing > 0 && spacing < kMinSpacing)) {
    return fail(absl::StrFormat("spacing %g must be 0 (automatic) or at least %g px", spacing,
                                kMinSpacing));
  }
  if (max_vertices < 3) return fail(absl::StrFormat("max_vertices %d must be at least 3", max_vertices));
  if (target_vertices < 3 || target_vertices > max_vertices) {
    return fail(absl::StrFormat("target_vertices %d must be in [3, max_vertices %d]",
                                target_vertices, max_vertices));
  }
  if (min_piece_area < 1) return fail(absl::StrFormat("min_piece_area %d must be at least 1", min_piece_area));
  if (!(boundary_margin >= 0.25 && boundary_margin <= 1.0)) {
    return fail(absl::StrFormat("boundary_margin %g must be in [0.25, 1]", boundary_margin));
  }
  return true;
}

absl::StatusOr<Mesh> MeshFromMask(const cv::Mat& mask, const MeshOptions& options,
                                  MeshSummary* summary) {
  if (std::string error; !options.IsValid(&error)) {
    return absl::InvalidArgumentError("MeshOptions: " + error);
  }
  if (absl::Status s = CheckMask(mask); !s.ok()) return s;
  cv::Mat fg = internal::Foreground(mask);
  if (cv::countNonZero(fg) == 0) return absl::InvalidArgumentError("mask has no foreground pixels");
  MeshSummary local;
  MeshSummary* sum = summary ? summary : &local;
  *sum = MeshSummary{};
  internal::RemoveSpecks(options.min_piece_area, &fg, &sum->dropped_pieces, &sum->filled_holes);
  sum->mask_pixels = cv::countNonZero(fg);
  if (sum->mask_pixels == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "mask has no piece of at least min_piece_area %d pixels (%d smaller pieces dropped)",
        options.min_piece_area, sum->dropped_pieces));
  }
  const std::vector<internal::Loop> loops = internal::TraceLoops(fg);
  absl::StatusOr<std::pair<double, Points>> chosen = ChoosePoints(fg, loops, options);
  if (!chosen.ok()) return chosen.status();
  const auto& [s, pts] = *chosen;
  sum->spacing = s;

  // Contour points first (their indices are the loops), then the lattice.
  using internal::kCdtScale;
  internal::Cdt cdt(-kCdtScale, -kCdtScale, (fg.cols + 1) * kCdtScale, (fg.rows + 1) * kCdtScale);
  std::vector<std::vector<int>> loop_ids;
  for (const auto& loop : pts.loops) {
    auto& ids = loop_ids.emplace_back();
    for (const IPoint& p : loop) ids.push_back(cdt.InsertPoint(p));
  }
  for (const IPoint& p : pts.lattice) cdt.InsertPoint(p);
  if (cdt.num_points() != pts.count()) {
    return absl::InternalError("mesh triangulation failed: coincident points");
  }
  for (const auto& ids : loop_ids) {
    for (size_t k = 0; k < ids.size(); ++k) {
      if (absl::Status st = cdt.InsertConstraint(ids[k], ids[(k + 1) % ids.size()]); !st.ok()) {
        return absl::InternalError(absl::StrCat("mesh triangulation failed: ", st.message()));
      }
    }
  }
  std::vector<std::array<int, 3>> tris;
  std::vector<int> piece;
  cdt.InsideTriangles(&tris, &piece);

  // Keep the vertices the inside triangles use (lattice points that fell
  // outside a contour chord are not), in insertion order.
  std::vector<int> remap(cdt.num_points(), -1);
  for (const auto& t : tris) {
    for (int v : t) remap[v] = 0;
  }
  std::vector<IPoint> all;
  for (const auto& loop : pts.loops) all.insert(all.end(), loop.begin(), loop.end());
  all.insert(all.end(), pts.lattice.begin(), pts.lattice.end());
  Mesh mesh;
  int nv = 0;
  for (int& r : remap) r = r == 0 ? nv++ : -1;
  mesh.V.resize(nv, 2);
  for (size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] >= 0) mesh.V.row(remap[v]) = internal::Unsnap(all[v]).transpose();
  }
  // Pieces by decreasing area.
  const int np = piece.empty() ? 0 : *std::max_element(piece.begin(), piece.end()) + 1;
  std::vector<double> piece_area(np, 0);
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) {
    for (int k = 0; k < 3; ++k) mesh.F(f, k) = remap[tris[f][k]];
    const Eigen::Vector2d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    piece_area[piece[f]] += 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  }
  std::vector<int> order(np), rank(np);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return piece_area[x] > piece_area[y]; });
  for (int r = 0; r < np; ++r) rank[order[r]] = r;
  mesh.piece.resize(static_cast<Eigen::Index>(tris.size()));
  for (size_t f = 0; f < tris.size(); ++f) mesh.piece(f) = rank[piece[f]];
  for (const auto& ids : loop_ids) {
    auto& out = mesh.boundary.emplace_back();
    for (int v : ids) out.push_back(remap[v]);
  }
  Summarize(mesh, s, sum);
  return mesh;
}

}  // namespace toonstyle::deform
