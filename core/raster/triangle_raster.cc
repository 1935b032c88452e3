#include "core/raster/triangle_raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "core/raster/simd4.h"
#include "core/raster/texture_span.h"

namespace toonstyle::raster::internal {
namespace {

// Box-filter reach of a soft edge stays below sqrt(2)/2 pixel; the bounding
// box gets this margin so that every pixel within reach is visited.
constexpr int kBoxMargin = 2;
constexpr int64_t kHalf = kSubpixel / 2;

// 1 / step (0 when step is 0), to estimate span ends without dividing.
inline double Inverse(int64_t step) { return step != 0 ? 1.0 / static_cast<double>(step) : 0.0; }

// Narrows the column span [*lo, *hi) to the c where
// f0 + step (c - c0) > threshold, exactly: the crossing is estimated in
// floating point (inv = 1 / step) and settled by integer tests, which
// replaces an int64 division per row and edge.
inline void Keep(int64_t f0, int64_t step, double inv, int64_t threshold, int c0, int* lo,
                 int* hi) {
  if (*lo >= *hi) return;
  if (step == 0) {
    if (f0 <= threshold) *hi = *lo;
    return;
  }
  auto ok = [&](int c) { return f0 + step * (c - c0) > threshold; };
  const double q = std::clamp(static_cast<double>(threshold - f0) * inv, -1e9, 1e9);
  int64_t k = static_cast<int64_t>(q);  // truncated; the tests below settle it
  int c = static_cast<int>(std::clamp<int64_t>(c0 + k + 1, *lo, *hi));
  if (step > 0) {  // false ... false true ... true: the first true
    while (c > *lo && ok(c - 1)) --c;
    while (c < *hi && !ok(c)) ++c;
    *lo = c;
  } else {  // true ... true false ... false: the first false
    while (c > *lo && !ok(c - 1)) --c;
    while (c < *hi && ok(c)) ++c;
    *hi = c;
  }
}

inline int64_t FloorDiv(int64_t a, int64_t b) {  // b > 0
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// The span of one edge's inside test, walked down the rows exactly: the
// columns c where f(c) = f0 + step (c - c0) > threshold, f0 growing by
// row_step per row. With N = threshold - f0 and d = |step| the bound is
// c0 + floor(N / d) + 1 (step > 0, a lower bound) or c0 - floor(N / d)
// (step < 0, an upper bound); floor(N / d) is stepped as quotient and
// remainder, so each row costs a few additions instead of a division.
class SpanWalker {
 public:
  SpanWalker(int64_t f0, int64_t step, int64_t row_step, int64_t threshold)
      : n_(threshold - f0), d_(step > 0 ? step : -step), rising_(step > 0), a_(row_step) {
    if (d_ == 0) return;
    q_ = FloorDiv(n_, d_);
    rem_ = n_ - q_ * d_;
    dq_ = FloorDiv(-row_step, d_);
    dr_ = -row_step - dq_ * d_;
  }
  // Narrows [*lo, *hi) (columns) for the current row.
  void Clip(int c0, int* lo, int* hi) const {
    if (d_ == 0) {
      if (n_ >= 0) *hi = *lo;
    } else if (rising_) {
      *lo = static_cast<int>(std::clamp<int64_t>(c0 + q_ + 1, *lo, std::max(*lo, *hi)));
    } else {
      *hi = static_cast<int>(std::clamp<int64_t>(c0 - q_, std::min(*lo, *hi), *hi));
    }
  }
  void NextRow() {
    if (d_ == 0) {
      n_ -= a_;
      return;
    }
    q_ += dq_;
    rem_ += dr_;
    if (rem_ >= d_) {
      rem_ -= d_;
      ++q_;
    }
  }

 private:
  int64_t n_, d_;
  bool rising_;
  int64_t a_;
  int64_t q_ = 0, rem_ = 0, dq_ = 0, dr_ = 0;
};

constexpr int kMaxLines = kMaxCoverageLines;

// One coverage line evaluated along the current row: value at column x0 of
// the triangle's box and step per column, for E and both split functions.
struct RowLine {
  int64_t e0, es, g0[2], gs[2], half_width;
  bool ge[2];
  double inv_len, u, v;
  double inv_es, inv_gs[2];  // 1 / es, 1 / gs

  bool InRegion(int64_t k) const {
    for (int m = 0; m < 2; ++m) {
      const int64_t g = g0[m] + gs[m] * k;
      if (ge[m] ? g < 0 : g >= 0) return false;
    }
    return true;
  }
};

// The walker of edge e's inside test (E + tie > 0) from row r on.
inline SpanWalker Walker(const EdgeSetup& e, int64_t x_first, int r) {
  const int64_t y = r * kSubpixel + kHalf;
  return SpanWalker(e.dx * (y - e.y0) - e.dy * (x_first - e.x0), -e.dy * kSubpixel,
                    e.dx * kSubpixel, -e.tie);
}

// Rows of one triangle for one canvas pixel type.
template <typename Px>
void DrawRows(const TriangleSetup& t, const LineSet& set, const cv::Mat& tex, int row0, int row1,
              cv::Mat* canvas) {
  const int r_begin = std::max(t.y0, row0), r_end = std::min(t.y1, row1);
  const int64_t x_first = t.x0 * kSubpixel + kHalf;
  const int num_lines = std::min(set.count, kMaxLines);
  int fringe[3];  // index among the set's lines of edge k's own line, or -1
  for (int k = 0; k < 3; ++k) {
    fringe[k] = -1;
    for (int j = 0; j < num_lines; ++j) {
      if (t.e[k].line >= 0 && set.ids[j] == t.e[k].line) fringe[k] = j;
    }
  }
  RowLine rl[kMaxLines];
  for (int j = 0; j < num_lines; ++j) {  // what stays the same from row to row
    const CoverageLine& l = set.lines[set.ids[j]];
    RowLine& o = rl[j];
    o.es = -l.dy * kSubpixel;
    o.inv_es = Inverse(o.es);
    for (int m = 0; m < 2; ++m) {
      o.gs[m] = l.tx[m] * kSubpixel;
      o.inv_gs[m] = Inverse(o.gs[m]);
      o.ge[m] = l.ge[m];
    }
    o.half_width = l.half_width;
    o.inv_len = l.inv_len;
    o.u = l.u;
    o.v = l.v;
  }
  int64_t es[3];  // step of E per column
  double inv_es[3];
  for (int k = 0; k < 3; ++k) {
    es[k] = -t.e[k].dy * kSubpixel;
    inv_es[k] = Inverse(es[k]);
  }
  // The texture steps per column; |du|, |dv| < 2^37, so du c stays exact.
  const int64_t du = std::clamp<int64_t>(ToFixed16(t.ux), -(int64_t{1} << 36), int64_t{1} << 36);
  const int64_t dv = std::clamp<int64_t>(ToFixed16(t.vx), -(int64_t{1} << 36), int64_t{1} << 36);
  // Pixel centres inside the triangle (top-left rule on every edge), row by row.
  SpanWalker inside[3] = {
      Walker(t.e[0], x_first, r_begin), Walker(t.e[1], x_first, r_begin),
      Walker(t.e[2], x_first, r_begin)};
  for (int r = r_begin; r < r_end; ++r) {
    Px* row = canvas->ptr<Px>(r);
    const int64_t y = r * kSubpixel + kHalf;
    for (int j = 0; j < num_lines; ++j) {
      const CoverageLine& l = set.lines[set.ids[j]];
      RowLine& o = rl[j];
      o.e0 = l.dx * (y - l.y0) - l.dy * (x_first - l.x0);
      for (int m = 0; m < 2; ++m) {
        o.g0[m] = l.tx[m] * (x_first - l.px[m]) + l.ty[m] * (y - l.py[m]);
      }
    }
    const RowCoords rc{ToFixed16(t.u0 + t.uy * r), du, ToFixed16(t.v0 + t.vy * r), dv};
    auto shade = [&](int c, float coverage) {
      F4 s;
      if (Sample(tex, rc.U(c), rc.V(c), &s)) {
        Blend(s * coverage, row + 4 * c);
      }
    };
    // Pixels within reach of a line, weighed by the lines that speak for them.
    auto shade_partial = [&](int lo, int hi) {
      for (int c = lo; c < hi; ++c) {
        const int64_t k = c - t.x0;
        double coverage = 1;
        for (int j = 0; j < num_lines; ++j) {
          const RowLine& l = rl[j];
          const int64_t e = l.e0 + l.es * k;
          if (e >= l.half_width || e <= -l.half_width || !l.InRegion(k)) continue;
          coverage *= BoxCoverage(static_cast<double>(e) * l.inv_len, l.u, l.v);
        }
        if (coverage > 0) shade(c, static_cast<float>(coverage));
      }
    };
    int lo = t.x0, hi = t.x1;
    for (int k = 0; k < 3; ++k) {
      inside[k].Clip(t.x0, &lo, &hi);
      inside[k].NextRow();
    }
    if (num_lines == 0) {
      ShadeFullSpan(tex, rc, lo, hi, row);
      continue;
    }
    int64_t e0[3];  // E at column x0 of this row
    for (int k = 0; k < 3; ++k) {
      const EdgeSetup& e = t.e[k];
      e0[k] = e.dx * (y - e.y0) - e.dy * (x_first - e.x0);
    }
    // Of those, the ones out of reach of every line need no coverage.
    int full_lo = lo, full_hi = hi;
    for (int j = 0; j < num_lines; ++j) {
      Keep(rl[j].e0, rl[j].es, rl[j].inv_es, rl[j].half_width - 1, t.x0, &full_lo, &full_hi);
    }
    if (full_lo >= full_hi) {
      shade_partial(lo, hi);
    } else {
      shade_partial(lo, full_lo);
      ShadeFullSpan(tex, rc, full_lo, full_hi, row);
      shade_partial(full_hi, hi);
    }
    // The outer fringe of each own boundary edge: centres outside it, within
    // reach, in its region (the other edges weigh in through the coverage).
    for (int k = 0; k < 3; ++k) {
      if (fringe[k] < 0) continue;
      const RowLine& l = rl[fringe[k]];
      int s_lo = t.x0, s_hi = t.x1;
      Keep(-e0[k], -es[k], -inv_es[k], t.e[k].tie - 1, t.x0, &s_lo, &s_hi);  // E + tie <= 0
      Keep(l.e0, l.es, l.inv_es, -l.half_width, t.x0, &s_lo, &s_hi);
      for (int m = 0; m < 2; ++m) {
        if (l.ge[m]) {
          Keep(l.g0[m], l.gs[m], l.inv_gs[m], -1, t.x0, &s_lo, &s_hi);  // G >= 0
        } else {
          Keep(-l.g0[m], -l.gs[m], -l.inv_gs[m], 0, t.x0, &s_lo, &s_hi);  // G < 0
        }
      }
      shade_partial(s_lo, s_hi);
    }
  }
}

}  // namespace

double BoxCoverage(double d, double u, double v) {
  // The square's projection onto the normal has a trapezoidal density:
  // 1/u on [-a, a], falling linearly to 0 at +-b.
  const double a = 0.5 * (u - v), b = 0.5 * (u + v);
  const double t = std::abs(d);
  double outside;  // coverage of a pixel whose centre is t outside the edge
  if (t >= b) {
    outside = 0;
  } else if (t <= a) {
    outside = 0.5 - t / u;
  } else {
    outside = (b - t) * (b - t) / (2 * u * v);
  }
  return d >= 0 ? 1 - outside : outside;
}

void SetupTriangle(const TriangleInput& in, int width, int height, TriangleSetup* t) {
  *t = TriangleSetup{};
  int64_t x[3], y[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = ToFixed(in.p[k][0]);
    y[k] = ToFixed(in.p[k][1]);
  }
  const int64_t area2 = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
  if (area2 == 0) return;
  // Mirrored triangles are walked 0, 2, 1, so that E > 0 inside.
  const int idx[3] = {0, area2 > 0 ? 1 : 2, area2 > 0 ? 2 : 1};
  // Pixel box: columns and rows whose centres may be within reach.
  const double lo_x = std::min({in.p[0][0], in.p[1][0], in.p[2][0]});
  const double hi_x = std::max({in.p[0][0], in.p[1][0], in.p[2][0]});
  const double lo_y = std::min({in.p[0][1], in.p[1][1], in.p[2][1]});
  const double hi_y = std::max({in.p[0][1], in.p[1][1], in.p[2][1]});
  // Centres c + 0.5 in [lo, hi] (one pixel more each side for the snapping),
  // or within the box filter's reach of an edge near the boundary.
  const double margin = in.near_boundary ? kBoxMargin : 1;
  const double w = width, h = height;
  t->x0 = static_cast<int>(std::clamp(std::floor(lo_x - 0.5) - margin + 1, 0.0, w));
  t->x1 = static_cast<int>(std::clamp(std::floor(hi_x - 0.5) + margin + 1, 0.0, w));
  t->y0 = static_cast<int>(std::clamp(std::floor(lo_y - 0.5) - margin + 1, 0.0, h));
  t->y1 = static_cast<int>(std::clamp(std::floor(hi_y - 0.5) + margin + 1, 0.0, h));
  if (t->x0 >= t->x1 || t->y0 >= t->y1) {
    t->y1 = t->y0;
    return;
  }
  for (int k = 0; k < 3; ++k) {
    const int i = idx[k], j = idx[(k + 1) % 3];
    EdgeSetup& e = t->e[k];
    e.x0 = x[i];
    e.y0 = y[i];
    e.dx = x[j] - x[i];
    e.dy = y[j] - y[i];
    e.tie = (e.dy < 0 || (e.dy == 0 && e.dx > 0)) ? 1 : 0;
    // The mesh's edge i -> j, or j -> i walked backwards.
    e.line = in.line[j == (i + 1) % 3 ? i : j];
  }
  // Affine texture map from the snapped positions (continuous pixels).
  double px[3], py[3];
  for (int k = 0; k < 3; ++k) {
    px[k] = static_cast<double>(x[k]) / kSubpixel;
    py[k] = static_cast<double>(y[k]) / kSubpixel;
  }
  const double x1 = px[1] - px[0], y1 = py[1] - py[0], x2 = px[2] - px[0], y2 = py[2] - py[0];
  const double det = x1 * y2 - x2 * y1;
  auto solve = [&](int channel, double* c0, double* cx, double* cy) {
    const double w0 = in.uv[0][channel];
    const double w1 = in.uv[1][channel] - w0, w2 = in.uv[2][channel] - w0;
    *cx = (w1 * y2 - w2 * y1) / det;
    *cy = (w2 * x1 - w1 * x2) / det;
    // At the centre of pixel (c, r), relative to texel centres.
    *c0 = w0 - *cx * px[0] - *cy * py[0] + 0.5 * (*cx + *cy) - 0.5;
  };
  solve(0, &t->u0, &t->ux, &t->uy);
  solve(1, &t->v0, &t->vx, &t->vy);
}

void DrawTriangleRows(const TriangleSetup& t, const LineSet& coverage, const cv::Mat& texture,
                      int row0, int row1, cv::Mat* canvas) {
  if (t.y0 >= t.y1) return;
  if (canvas->depth() == CV_32F) {
    DrawRows<float>(t, coverage, texture, row0, row1, canvas);
  } else {
    DrawRows<uint8_t>(t, coverage, texture, row0, row1, canvas);
  }
}

}  // namespace toonstyle::raster::internal
