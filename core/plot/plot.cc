#include "core/plot/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <system_error>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::plot {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
// Fractional bits of the sub-pixel coordinates handed to OpenCV.
constexpr int kShift = 3;
constexpr double kShiftScale = 1 << kShift;
// Smallest plot area (pixels per side) left after margins.
constexpr int kMinPlotSide = 20;
// Drawing coordinates are clamped to this many pixels around the plot area.
constexpr double kMaxPixelCoord = 1e7;
// Padding of automatic ranges, as a fraction of the data span.
constexpr double kPadFraction = 0.05;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kTextColor(50, 50, 50);
const cv::Scalar kAxisColor(80, 80, 80);
const cv::Scalar kGridColor(230, 230, 230);
const cv::Scalar kLegendBorder(190, 190, 190);

// Tableau 10, then black and wine (BGR).
constexpr std::array<std::array<int, 3>, kPaletteSize> kPalette = {{
    {180, 119, 31},   // blue
    {14, 127, 255},   // orange
    {44, 160, 44},    // green
    {40, 39, 214},    // red
    {189, 103, 148},  // purple
    {75, 86, 140},    // brown
    {194, 119, 227},  // pink
    {127, 127, 127},  // grey
    {34, 189, 188},   // olive
    {207, 190, 23},   // cyan
    {0, 0, 0},        // black
    {80, 0, 128},     // wine
}};

enum class LineStyle { kSolid, kDashed, kDotted, kDashDot };
constexpr int kNumLineStyles = 4;
constexpr int kNumMarkers = 7;

LineStyle StyleOf(int index) {
  return static_cast<LineStyle>((index / kPaletteSize) % kNumLineStyles);
}
int MarkerOf(int index) { return index % kNumMarkers; }
int HatchOf(int index) { return (index / kPaletteSize) % 4; }

// ---------------------------------------------------------------------------
// Sizes and text.

// Font and stroke sizes for one image size.
struct Metrics {
  double font = 0.5;
  int thick = 1;
  double title_font = 0.65;
  int title_thick = 1;
  int text_h = 10;  // cap height of `font`
  int text_base = 4;
  int title_h = 13;
  int title_base = 5;
  int pad = 7;
  int tick_len = 5;
  int line_w = 2;
  int marker_r = 4;
};

Metrics MetricsFor(ImageSize s) {
  Metrics m;
  const double f = std::clamp(
      std::sqrt(static_cast<double>(s.width) * s.height) / 1500.0, 0.35, 1.6);
  m.font = f;
  m.thick = f >= 1.0 ? 2 : 1;
  m.title_font = 1.3 * f;
  m.title_thick = m.title_font >= 0.6 ? 2 : 1;
  int base = 0;
  cv::Size t = cv::getTextSize("Ag", kFont, m.font, m.thick, &base);
  m.text_h = t.height;
  m.text_base = base;
  t = cv::getTextSize("Ag", kFont, m.title_font, m.title_thick, &base);
  m.title_h = t.height;
  m.title_base = base;
  m.pad = std::max(3, static_cast<int>(std::lround(14 * f)));
  m.tick_len = std::max(3, static_cast<int>(std::lround(9 * f)));
  m.line_w = std::max(1, static_cast<int>(std::lround(3.6 * f)));
  m.marker_r = std::max(2, static_cast<int>(std::lround(7 * f)));
  return m;
}

// ASCII only (the Hershey font has nothing else): control characters become
// spaces, each non-ASCII UTF-8 sequence one '?'.
std::string Printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) {
      out.push_back(' ');
    } else if (c >= 0xc0) {
      out.push_back('?');
    } else if (c < 0x80) {
      out.push_back(ch);
    }  // else: a UTF-8 continuation byte, already shown as '?'
  }
  return out;
}

int TextWidth(const std::string& s, double font, int thick) {
  int base = 0;
  return cv::getTextSize(s, kFont, font, thick, &base).width;
}

// `s` (made printable), shortened with "..." to at most max_w pixels; empty
// when not even "..." fits.
std::string Abbreviate(std::string_view raw, int max_w, double font,
                       int thick) {
  std::string s = Printable(raw);
  if (TextWidth(s, font, thick) <= max_w) return s;
  while (!s.empty()) {
    s.pop_back();
    while (!s.empty() && s.back() == ' ') s.pop_back();
    const std::string c = s + "...";
    if (TextWidth(c, font, thick) <= max_w) return c;
  }
  return TextWidth("...", font, thick) <= max_w ? "..." : "";
}

enum class HAlign { kLeft, kCenter, kRight };

// Draws already printable text with the top of its capitals at y_top.
void DrawText(cv::Mat& img, const std::string& s, int x, int y_top, HAlign h,
              double font, int thick, const cv::Scalar& color) {
  if (s.empty()) return;
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, font, thick, &base);
  const int x0 = h == HAlign::kLeft     ? x
                 : h == HAlign::kCenter ? x - sz.width / 2
                                        : x - sz.width;
  cv::putText(img, s, cv::Point(x0, y_top + sz.height), kFont, font, color,
              thick, cv::LINE_AA);
}

// Size of the block DrawTextRotated fills: (line height, text width).
cv::Size RotatedTextSize(const std::string& s, double font, int thick) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, font, thick, &base);
  return cv::Size(sz.height + base + 2, sz.width + 2);
}

// Draws text rotated 90 degrees counter-clockwise (reading bottom to top)
// into the block of RotatedTextSize at top_left: rendered into a temporary
// white image, rotated and blended with a per-channel minimum, so it suits
// dark text on a light background.
void DrawTextRotated(cv::Mat& img, const std::string& s, cv::Point top_left,
                     double font, int thick, const cv::Scalar& color) {
  if (s.empty()) return;
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, font, thick, &base);
  cv::Mat tmp(sz.height + base + 2, sz.width + 2, CV_8UC3, kWhite);
  cv::putText(tmp, s, cv::Point(1, sz.height + 1), kFont, font, color, thick,
              cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(tmp, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect dst(top_left, rotated.size());
  const cv::Rect clip = dst & cv::Rect(0, 0, img.cols, img.rows);
  if (clip.empty()) return;
  cv::Mat src = rotated(cv::Rect(clip.tl() - dst.tl(), clip.size()));
  cv::Mat out = img(clip);
  cv::min(out, src, out);
}

// ---------------------------------------------------------------------------
// Ranges and ticks.

struct Range {
  double lo = 0, hi = 1;
};

// Half-width of the range given to a constant value v.
double ConstantHalfWidth(double v) {
  const double d = std::abs(v) * kPadFraction;
  return (d > 0 && v - d < v && v + d > v) ? d : 1.0;
}

// [mn, mx] padded by kPadFraction of its span on both sides.
Range Pad(double mn, double mx) {
  if (mx == mn) {
    const double d = ConstantHalfWidth(mn);
    return {mn - d, mx + d};
  }
  const double d = (mx - mn) * kPadFraction;
  return {mn - d, mx + d};
}

absl::Status CheckRange(const Range& r, std::string_view axis) {
  if (!(r.lo < r.hi) || !std::isfinite(r.hi - r.lo)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s values span a range that cannot be plotted ([%g, %g])", axis,
        r.lo, r.hi));
  }
  return absl::OkStatus();
}

// The y range from the finite data [mn, mx] and the optional fixed bounds.
// `include_zero`: bar charts, whose bars start at 0 (no padding past it).
absl::StatusOr<Range> ResolveY(double mn, double mx,
                               std::optional<double> y_min,
                               std::optional<double> y_max,
                               bool include_zero) {
  if (y_min && !std::isfinite(*y_min)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("y_min = %g is not finite", *y_min));
  }
  if (y_max && !std::isfinite(*y_max)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("y_max = %g is not finite", *y_max));
  }
  if (y_min && y_max && !(*y_min < *y_max)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "y_min = %g must be less than y_max = %g", *y_min, *y_max));
  }
  Range r;
  if (include_zero) {
    mn = std::min(mn, 0.0);
    mx = std::max(mx, 0.0);
    const double span = mx - mn;
    r = {mn, mx};
    if (span == 0) {
      r = {0, 1};
    } else {
      if (mn < 0) r.lo -= span * kPadFraction;
      if (mx > 0) r.hi += span * kPadFraction;
    }
  } else {
    r = Pad(mn, mx);
  }
  if (y_min) {
    r.lo = *y_min;
    if (!y_max && !(r.hi > r.lo)) r.hi = r.lo + 2 * ConstantHalfWidth(r.lo);
  }
  if (y_max) {
    r.hi = *y_max;
    if (!y_min && !(r.lo < r.hi)) r.lo = r.hi - 2 * ConstantHalfWidth(r.hi);
  }
  if (absl::Status s = CheckRange(r, "y"); !s.ok()) return s;
  return r;
}

struct Ticks {
  std::vector<double> values;  // data units
  std::vector<std::string> labels;
};

// 1, 2 or 5 times a power of ten, the one nearest to raw (Heckbert's
// rounding: mantissas below 1.5 give 1, below 3 give 2, below 7 give 5).
double NiceStep(double raw) {
  const double e = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / e;
  const double n = m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10;
  return n * e;
}

// Labels for evenly spaced ticks `step` apart.
std::vector<std::string> FormatLinear(const std::vector<double>& values,
                                      double step) {
  double max_abs = 0;
  for (const double v : values) max_abs = std::max(max_abs, std::abs(v));
  std::vector<std::string> out;
  out.reserve(values.size());
  if (max_abs < 1e9 && step >= 1e-5) {
    const int decimals =
        std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    for (const double v : values) out.push_back(absl::StrFormat("%.*f", decimals, v));
  } else {
    const int digits = std::clamp(
        static_cast<int>(std::floor(std::log10(std::max(max_abs, step))) -
                         std::floor(std::log10(step))) +
            1,
        1, 15);
    for (const double v : values) out.push_back(absl::StrFormat("%.*g", digits, v));
  }
  return out;
}

// Nice ticks inside [lo, hi], about `target` intervals.
Ticks LinearTicks(double lo, double hi, int target) {
  Ticks t;
  const double step = NiceStep((hi - lo) / std::max(target, 1));
  if (!(step > 0) || !std::isfinite(step)) return t;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (int k = 0; k < 200; ++k) {
    double v = first + k * step;
    if (v > hi + step * 1e-9) break;
    if (std::abs(v) < step * 1e-9) v = 0;
    t.values.push_back(v);
  }
  t.labels = FormatLinear(t.values, step);
  return t;
}

// Ticks of a log axis showing [10^u_lo, 10^u_hi]: decades (thinned to about
// `target`), else 1-2-5 multiples, else linear ticks.
Ticks LogTicks(double u_lo, double u_hi, int target) {
  Ticks t;
  target = std::max(target, 2);
  const int k0 = static_cast<int>(std::ceil(u_lo - 1e-9));
  const int k1 = static_cast<int>(std::floor(u_hi + 1e-9));
  if (k1 - k0 + 1 >= 2) {
    const int every = std::max(
        1, static_cast<int>(std::ceil((k1 - k0 + 1) / static_cast<double>(target))));
    for (int k = k0; k <= k1; k += every) t.values.push_back(std::pow(10.0, k));
  } else {
    const double lo = std::pow(10.0, u_lo), hi = std::pow(10.0, u_hi);
    for (int k = static_cast<int>(std::floor(u_lo)) - 1;
         k <= static_cast<int>(std::ceil(u_hi)); ++k) {
      for (const double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, k);
        if (v >= lo * (1 - 1e-12) && v <= hi * (1 + 1e-12)) t.values.push_back(v);
      }
    }
    if (t.values.size() < 2 || static_cast<int>(t.values.size()) > 2 * target) {
      return LinearTicks(lo, hi, target);
    }
  }
  for (const double v : t.values) t.labels.push_back(absl::StrFormat("%.6g", v));
  return t;
}

// ---------------------------------------------------------------------------
// Geometry helpers.

cv::Point Fixed(cv::Point2d p) {
  return cv::Point(static_cast<int>(std::lround(p.x * kShiftScale)),
                   static_cast<int>(std::lround(p.y * kShiftScale)));
}

cv::Point2d ClampPoint(cv::Point2d p) {
  return {std::clamp(p.x, -kMaxPixelCoord, kMaxPixelCoord),
          std::clamp(p.y, -kMaxPixelCoord, kMaxPixelCoord)};
}

// Liang-Barsky: the part [t0, t1] of a + t (b - a) inside the box.
bool ClipSegment(cv::Point2d a, cv::Point2d b, double x_min, double x_max,
                 double y_min, double y_max, double* t0, double* t1) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  double lo = 0, hi = 1;
  auto edge = [&](double p, double q) {
    if (p == 0) return q >= 0;
    const double r = q / p;
    if (p < 0) {
      if (r > hi) return false;
      lo = std::max(lo, r);
    } else {
      if (r < lo) return false;
      hi = std::min(hi, r);
    }
    return true;
  };
  if (!edge(-dx, a.x - x_min) || !edge(dx, x_max - a.x) ||
      !edge(-dy, a.y - y_min) || !edge(dy, y_max - a.y)) {
    return false;
  }
  *t0 = lo;
  *t1 = hi;
  return lo <= hi;
}

// On/off lengths in pixels; empty = solid.
std::vector<double> DashPattern(LineStyle style, int lw) {
  const double w = std::max(lw, 1);
  switch (style) {
    case LineStyle::kSolid: return {};
    case LineStyle::kDashed: return {5 * w, 3.5 * w};
    case LineStyle::kDotted: return {0.5 * w, 2.5 * w};
    case LineStyle::kDashDot: return {5 * w, 2.5 * w, 0.5 * w, 2.5 * w};
  }
  return {};
}

void Segment(cv::Mat& img, cv::Point2d a, cv::Point2d b,
             const cv::Scalar& color, int lw) {
  cv::line(img, Fixed(a), Fixed(b), color, lw, cv::LINE_AA, kShift);
}

// A polyline in img coordinates, clipped to img (plus a stroke margin), with
// the dash pattern running on across the vertices.
void DrawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& pts,
                  const cv::Scalar& color, int lw, LineStyle style) {
  const std::vector<double> pattern = DashPattern(style, lw);
  double period = 0;
  for (const double p : pattern) period += p;
  const double margin = lw + 2;
  double phase = 0;  // distance drawn so far along the polyline
  for (size_t k = 1; k < pts.size(); ++k) {
    const cv::Point2d a = pts[k - 1], b = pts[k];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    double t0 = 0, t1 = 0;
    if (!ClipSegment(a, b, -margin, img.cols - 1 + margin, -margin,
                     img.rows - 1 + margin, &t0, &t1)) {
      phase += len;
      continue;
    }
    const cv::Point2d d = b - a;
    if (pattern.empty() || len == 0) {
      Segment(img, a + t0 * d, a + t1 * d, color, lw);
      phase += len;
      continue;
    }
    const cv::Point2d dir = d * (1.0 / len);
    double s = t0 * len;
    const double s_end = t1 * len;
    while (s < s_end) {
      const double pos = std::fmod(phase + s, period);
      size_t e = 0;
      double acc = 0;
      while (e + 1 < pattern.size() && acc + pattern[e] <= pos) acc += pattern[e++];
      const double remain = std::max(acc + pattern[e] - pos, 1e-3);
      const double next = std::min(s_end, s + remain);
      if (e % 2 == 0) Segment(img, a + s * dir, a + next * dir, color, lw);
      s = next;
    }
    phase += len;
  }
}

void DrawMarker(cv::Mat& img, cv::Point2d c, int shape, int r,
                const cv::Scalar& color) {
  if (c.x < -2 * r || c.y < -2 * r || c.x > img.cols + 2 * r ||
      c.y > img.rows + 2 * r) {
    return;
  }
  auto poly = [&](std::initializer_list<cv::Point2d> offsets) {
    std::vector<cv::Point> p;
    for (const cv::Point2d& o : offsets) p.push_back(Fixed(c + o * r));
    cv::fillConvexPoly(img, p, color, cv::LINE_AA, kShift);
  };
  const int stroke = std::max(2, r / 2);
  switch (shape) {
    case 0:
      cv::circle(img, Fixed(c), static_cast<int>(r * kShiftScale), color,
                 cv::FILLED, cv::LINE_AA, kShift);
      break;
    case 1: poly({{-0.9, -0.9}, {0.9, -0.9}, {0.9, 0.9}, {-0.9, 0.9}}); break;
    case 2: poly({{0, -1.2}, {1.1, 0.8}, {-1.1, 0.8}}); break;
    case 3: poly({{0, -1.3}, {1.1, 0}, {0, 1.3}, {-1.1, 0}}); break;
    case 4: poly({{0, 1.2}, {1.1, -0.8}, {-1.1, -0.8}}); break;
    case 5:
      Segment(img, c + cv::Point2d(-1.2 * r, 0), c + cv::Point2d(1.2 * r, 0), color, stroke);
      Segment(img, c + cv::Point2d(0, -1.2 * r), c + cv::Point2d(0, 1.2 * r), color, stroke);
      break;
    default:
      Segment(img, c + cv::Point2d(-r, -r), c + cv::Point2d(r, r), color, stroke);
      Segment(img, c + cv::Point2d(-r, r), c + cv::Point2d(r, -r), color, stroke);
      break;
  }
}

// A filled bar, clipped to `clip`, hatched in white for repeated colours.
void DrawBar(cv::Mat& img, cv::Rect r, const cv::Rect& clip,
             const cv::Scalar& color, int hatch) {
  r &= clip;
  if (r.empty()) return;
  cv::rectangle(img, r, color, cv::FILLED);
  if (hatch == 0) return;
  cv::Mat sub = img(r);
  constexpr int kStep = 6;
  if (hatch == 1 || hatch == 3) {
    for (int k = -sub.rows; k < sub.cols; k += kStep) {
      cv::line(sub, {k, sub.rows}, {k + sub.rows, 0}, kWhite, 1, cv::LINE_AA);
    }
  }
  if (hatch == 3) {
    for (int k = -sub.rows; k < sub.cols; k += kStep) {
      cv::line(sub, {k, 0}, {k + sub.rows, sub.rows}, kWhite, 1, cv::LINE_AA);
    }
  }
  if (hatch == 2) {
    for (int y = kStep / 2; y < sub.rows; y += kStep) {
      cv::line(sub, {0, y}, {sub.cols, y}, kWhite, 1);
    }
  }
}

// ---------------------------------------------------------------------------
// Validation.

absl::Status ValidateSize(int64_t w, int64_t h, std::string_view what) {
  if (w <= 0 || h <= 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s size %dx%d: width and height must be positive", what, w, h));
  }
  if (w > kMaxImageSide || h > kMaxImageSide) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s size %dx%d: width and height must be at most %d px",
                        what, w, h, kMaxImageSide));
  }
  if (w * h > kMaxImagePixels) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s size %dx%d: more than %d pixels", what, w, h,
                        kMaxImagePixels));
  }
  return absl::OkStatus();
}

std::string SeriesLabel(size_t i, const Series& s) {
  return s.name.empty() ? absl::StrFormat("series %d", i)
                        : absl::StrFormat("series %d (\"%s\")", i, s.name);
}

// ---------------------------------------------------------------------------
// Legend.

struct Legend {
  bool shown = false;
  cv::Rect box;
  int rows = 0, cols = 0, col_w = 0, col_gap = 0, row_h = 0, swatch_w = 0,
      gap = 0, inner = 0;
  std::vector<std::string> names;
};

// A legend box at the right edge of the image, top at `top`, at most 30% of
// the width, in several columns when the entries do not fit the height.
Legend LayoutLegend(const std::vector<Series>& series, const Metrics& m,
                    ImageSize size, int top) {
  Legend l;
  const bool any_name = std::any_of(series.begin(), series.end(),
                                    [](const Series& s) { return !s.name.empty(); });
  if (!any_name) return l;
  const int n = static_cast<int>(series.size());
  l.shown = true;
  l.inner = std::max(3, m.pad / 2 + 1);
  l.gap = std::max(3, m.pad / 2 + 1);
  l.col_gap = m.pad;
  l.row_h = std::max(m.text_h + m.text_base, 2 * m.marker_r + 2) + std::max(2, m.pad / 2);
  l.swatch_w = std::max(20, 4 * m.text_h);
  const int avail_h = size.height - top - m.pad;
  l.rows = std::clamp((avail_h - 2 * l.inner) / l.row_h, 1, n);
  l.cols = (n + l.rows - 1) / l.rows;
  l.rows = (n + l.cols - 1) / l.cols;
  int natural = 0;
  for (const Series& s : series) {
    natural = std::max(natural, TextWidth(Printable(s.name), m.font, m.thick));
  }
  const int max_total = static_cast<int>(size.width * 0.3);
  const int budget = (max_total - 2 * l.inner - (l.cols - 1) * l.col_gap) / l.cols -
                     l.swatch_w - l.gap;
  const int name_w = std::max(0, std::min(natural, budget));
  for (const Series& s : series) {
    l.names.push_back(Abbreviate(s.name, name_w, m.font, m.thick));
  }
  l.col_w = l.swatch_w + l.gap + name_w;
  const int w = 2 * l.inner + l.cols * l.col_w + (l.cols - 1) * l.col_gap;
  const int h = 2 * l.inner + l.rows * l.row_h;
  l.box = cv::Rect(size.width - m.pad - w, top, w, h);
  return l;
}

// Draws the legend; `swatch(img, i, left_mid, width)` draws series i's sample.
template <typename Swatch>
void DrawLegend(cv::Mat& img, const Legend& l, const Metrics& m,
                const Swatch& swatch) {
  if (!l.shown) return;
  cv::rectangle(img, l.box, kLegendBorder, 1);
  for (size_t i = 0; i < l.names.size(); ++i) {
    const int col = static_cast<int>(i) / l.rows, row = static_cast<int>(i) % l.rows;
    const int x0 = l.box.x + l.inner + col * (l.col_w + l.col_gap);
    const int yc = l.box.y + l.inner + row * l.row_h + l.row_h / 2;
    swatch(img, static_cast<int>(i), cv::Point(x0, yc), l.swatch_w);
    DrawText(img, l.names[i], x0 + l.swatch_w + l.gap, yc - m.text_h / 2,
             HAlign::kLeft, m.font, m.thick, kTextColor);
  }
}

// ---------------------------------------------------------------------------
// Shared frame: layout of margins, ticks and labels around the plot area.

struct Frame {
  Metrics m;
  PlotArea area;
  Ticks x_ticks, y_ticks;  // x_ticks empty for bar charts
  Legend legend;
  // Bar charts: category labels.
  std::vector<std::string> cat_labels;
  bool cat_rotated = false;
  int cat_every = 1;
};

int TopMargin(const Metrics& m, const std::string& title) {
  const int t = title.empty() ? m.pad : m.pad + m.title_h + m.title_base + m.pad;
  return std::max(t, m.pad + m.text_h);  // room for the top y tick label
}

// y ticks for an estimated plot height, and the left margin they need.
int YTicksAndLeft(const Range& y, int est_h, const std::string& y_label,
                  Frame* f) {
  const Metrics& m = f->m;
  const int target = std::clamp(
      static_cast<int>(est_h / (3.5 * (m.text_h + m.text_base))), 2, 12);
  f->y_ticks = LinearTicks(y.lo, y.hi, target);
  int label_w = 0;
  for (const std::string& s : f->y_ticks.labels) {
    label_w = std::max(label_w, TextWidth(s, m.font, m.thick));
  }
  return m.pad + (y_label.empty() ? 0 : m.text_h + m.text_base + 2 + m.pad) +
         label_w + m.pad / 2 + m.tick_len;
}

absl::Status CheckArea(const cv::Rect& r, ImageSize size) {
  if (r.width < kMinPlotSide || r.height < kMinPlotSide) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "image size %dx%d is too small for this chart: the plot area would be "
        "%dx%d px (at least %d px per side needed)",
        size.width, size.height, r.width, r.height, kMinPlotSide));
  }
  return absl::OkStatus();
}

void DrawTitle(cv::Mat& img, const Frame& f, const std::string& title) {
  const Metrics& m = f.m;
  const std::string t =
      Abbreviate(title, img.cols - 2 * m.pad, m.title_font, m.title_thick);
  const int w = TextWidth(t, m.title_font, m.title_thick);
  const int cx = std::clamp(f.area.rect.x + f.area.rect.width / 2, m.pad + w / 2,
                            img.cols - m.pad - w / 2);
  DrawText(img, t, cx, m.pad, HAlign::kCenter, m.title_font, m.title_thick,
           kTextColor);
}

void DrawYLabel(cv::Mat& img, const Frame& f, const std::string& label) {
  if (label.empty()) return;
  const Metrics& m = f.m;
  const cv::Rect& r = f.area.rect;
  const std::string t = Abbreviate(label, r.height, m.font, m.thick);
  const cv::Size block = RotatedTextSize(t, m.font, m.thick);
  DrawTextRotated(img, t, cv::Point(m.pad, r.y + r.height / 2 - block.height / 2),
                  m.font, m.thick, kTextColor);
}

// Horizontal grid lines at the y ticks (before the data).
void DrawYGrid(cv::Mat& img, const Frame& f) {
  const cv::Rect& r = f.area.rect;
  for (const double v : f.y_ticks.values) {
    const int py = static_cast<int>(std::lround(f.area.ToPixel(f.area.x_lo, v).y));
    if (py <= r.y || py >= r.y + r.height - 1) continue;
    cv::line(img, {r.x + 1, py}, {r.x + r.width - 2, py}, kGridColor, 1);
  }
}

void DrawXGrid(cv::Mat& img, const Frame& f) {
  const cv::Rect& r = f.area.rect;
  for (const double v : f.x_ticks.values) {
    const int px = static_cast<int>(std::lround(f.area.ToPixel(v, f.area.y_lo).x));
    if (px <= r.x || px >= r.x + r.width - 1) continue;
    cv::line(img, {px, r.y + 1}, {px, r.y + r.height - 2}, kGridColor, 1);
  }
}

// Frame rectangle, y ticks and their labels (after the data).
void DrawYAxis(cv::Mat& img, const Frame& f) {
  const Metrics& m = f.m;
  const cv::Rect& r = f.area.rect;
  cv::rectangle(img, r, kAxisColor, 1);
  for (size_t i = 0; i < f.y_ticks.values.size(); ++i) {
    const int py = static_cast<int>(
        std::lround(f.area.ToPixel(f.area.x_lo, f.y_ticks.values[i]).y));
    if (py < r.y - 1 || py > r.y + r.height) continue;
    cv::line(img, {r.x - m.tick_len, py}, {r.x, py}, kAxisColor, 1);
    DrawText(img, f.y_ticks.labels[i], r.x - m.tick_len - m.pad / 2,
             py - m.text_h / 2, HAlign::kRight, m.font, m.thick, kTextColor);
  }
}

// ---------------------------------------------------------------------------
// Line plots.

struct LineData {
  Range x;  // data units (positive when log_x)
  Range y;
};

absl::StatusOr<LineData> ScanLinePlot(const LinePlot& p) {
  if (p.series.empty()) {
    return absl::InvalidArgumentError("line plot has no series");
  }
  double x_mn = std::numeric_limits<double>::infinity(), x_mx = -x_mn;
  double y_mn = x_mn, y_mx = -x_mn;
  int64_t finite = 0;
  for (size_t i = 0; i < p.series.size(); ++i) {
    const Series& s = p.series[i];
    if (s.x.size() != s.y.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "line plot %s: x has %d values but y has %d", SeriesLabel(i, s),
          s.x.size(), s.y.size()));
    }
    for (size_t j = 0; j < s.x.size(); ++j) {
      const double x = s.x[j], y = s.y[j];
      if (p.log_x && std::isfinite(x) && x <= 0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "line plot %s: x[%d] = %g is not positive, but log_x is set",
            SeriesLabel(i, s), j, x));
      }
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      ++finite;
      x_mn = std::min(x_mn, x);
      x_mx = std::max(x_mx, x);
      y_mn = std::min(y_mn, y);
      y_mx = std::max(y_mx, y);
    }
  }
  if (finite == 0) {
    return absl::InvalidArgumentError(
        "line plot has no finite (x, y) point: every value is NaN or infinite "
        "(or every series is empty)");
  }
  LineData d;
  if (p.log_x) {
    const double u_mn = std::log10(x_mn), u_mx = std::log10(x_mx);
    Range u = u_mn == u_mx ? Range{u_mn - 0.5, u_mx + 0.5} : Pad(u_mn, u_mx);
    // Keep the padded ends representable as doubles.
    u.lo = std::max(u.lo, std::min(u_mn, -307.0));
    u.hi = std::min(u.hi, std::max(u_mx, 308.0));
    d.x = {std::pow(10.0, u.lo), std::pow(10.0, u.hi)};
    if (!(d.x.lo > 0) || !std::isfinite(d.x.hi)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "x values span a range that cannot be plotted on a log axis ([%g, %g])",
          x_mn, x_mx));
    }
  } else {
    d.x = Pad(x_mn, x_mx);
  }
  if (absl::Status s = CheckRange(d.x, "x"); !s.ok()) return s;
  absl::StatusOr<Range> y = ResolveY(y_mn, y_mx, p.y_min, p.y_max, false);
  if (!y.ok()) return y.status();
  d.y = *y;
  return d;
}

// Fractions along x of the ticks, for spacing checks.
double XFraction(const PlotArea& a, double v) {
  if (a.log_x) {
    return (std::log10(v) - std::log10(a.x_lo)) /
           (std::log10(a.x_hi) - std::log10(a.x_lo));
  }
  return (v - a.x_lo) / (a.x_hi - a.x_lo);
}

absl::StatusOr<Frame> LayoutLine(const LinePlot& p, ImageSize size) {
  if (absl::Status s = ValidateSize(size.width, size.height, "image"); !s.ok()) {
    return s;
  }
  absl::StatusOr<LineData> data = ScanLinePlot(p);
  if (!data.ok()) return data.status();
  Frame f;
  f.m = MetricsFor(size);
  const Metrics& m = f.m;
  f.area.x_lo = data->x.lo;
  f.area.x_hi = data->x.hi;
  f.area.y_lo = data->y.lo;
  f.area.y_hi = data->y.hi;
  f.area.log_x = p.log_x;

  const int top = TopMargin(m, p.title);
  const int line = m.text_h + m.text_base;
  const int bottom = m.tick_len + m.pad / 2 + line +
                     (p.x_label.empty() ? 0 : m.pad / 2 + line) + m.pad;
  const int left = YTicksAndLeft(data->y, size.height - top - bottom, p.y_label, &f);
  f.legend = LayoutLegend(p.series, m, size, top);
  const int legend_w = f.legend.shown ? f.legend.box.width + m.pad : 0;

  // x ticks: fewer until neighbouring labels keep a gap of two text heights.
  const int est_w = size.width - left - legend_w - m.pad;
  int target = std::clamp(est_w / (8 * m.text_h), 2, 12);
  for (int attempt = 0; attempt < 8; ++attempt) {
    f.x_ticks = p.log_x ? LogTicks(std::log10(f.area.x_lo), std::log10(f.area.x_hi), target)
                        : LinearTicks(f.area.x_lo, f.area.x_hi, target);
    bool fits = true;
    for (size_t i = 1; i < f.x_ticks.values.size() && fits; ++i) {
      const double gap_px = (XFraction(f.area, f.x_ticks.values[i]) -
                             XFraction(f.area, f.x_ticks.values[i - 1])) * est_w;
      const int need = (TextWidth(f.x_ticks.labels[i], m.font, m.thick) +
                        TextWidth(f.x_ticks.labels[i - 1], m.font, m.thick)) / 2 +
                       2 * m.text_h;
      fits = gap_px >= need;
    }
    if (fits || target <= 1) break;
    target = std::max(1, target * 2 / 3);
  }
  const int last_half = f.x_ticks.labels.empty()
                            ? 0
                            : TextWidth(f.x_ticks.labels.back(), m.font, m.thick) / 2 + 2;
  const int right = legend_w + std::max(m.pad, last_half);
  f.area.rect = cv::Rect(left, top, size.width - left - right, size.height - top - bottom);
  if (absl::Status s = CheckArea(f.area.rect, size); !s.ok()) return s;
  return f;
}

void DrawLineSwatch(cv::Mat& img, int i, cv::Point left_mid, int w, const Metrics& m) {
  const cv::Scalar color = SeriesColor(i);
  const cv::Point2d a(left_mid.x, left_mid.y), b(left_mid.x + w, left_mid.y);
  DrawPolyline(img, {a, b}, color, m.line_w, StyleOf(i));
  DrawMarker(img, (a + b) * 0.5, MarkerOf(i), m.marker_r, color);
}

void DrawLineSeries(cv::Mat& roi, const PlotArea& a, const Series& s, int index,
                    const Metrics& m) {
  const cv::Scalar color = SeriesColor(index);
  const cv::Point2d origin(a.rect.x, a.rect.y);
  std::vector<std::vector<cv::Point2d>> runs(1);
  int64_t finite = 0;
  for (size_t j = 0; j < s.x.size(); ++j) {
    const double x = s.x[j], y = s.y[j];
    cv::Point2d p(kNaN, kNaN);
    if (std::isfinite(x) && std::isfinite(y)) p = a.ToPixel(x, y) - origin;
    if (std::isfinite(p.x) && std::isfinite(p.y)) {
      runs.back().push_back(ClampPoint(p));
      ++finite;
    } else if (!runs.back().empty()) {
      runs.emplace_back();
    }
  }
  for (const auto& run : runs) DrawPolyline(roi, run, color, m.line_w, StyleOf(index));
  const bool all_markers = finite <= std::max(1, roi.cols / (4 * m.marker_r));
  for (const auto& run : runs) {
    if (!all_markers && run.size() != 1) continue;
    for (const cv::Point2d& p : run) DrawMarker(roi, p, MarkerOf(index), m.marker_r, color);
  }
}

absl::StatusOr<cv::Mat> RenderLine(const LinePlot& p, ImageSize size) {
  absl::StatusOr<Frame> frame = LayoutLine(p, size);
  if (!frame.ok()) return frame.status();
  const Frame& f = *frame;
  const Metrics& m = f.m;
  const cv::Rect& r = f.area.rect;
  cv::Mat img(size.height, size.width, CV_8UC3, kWhite);
  DrawYGrid(img, f);
  DrawXGrid(img, f);
  cv::Mat roi = img(r);
  for (size_t i = 0; i < p.series.size(); ++i) {
    DrawLineSeries(roi, f.area, p.series[i], static_cast<int>(i), m);
  }
  DrawYAxis(img, f);
  const int label_top = r.y + r.height + m.tick_len + m.pad / 2;
  for (size_t i = 0; i < f.x_ticks.values.size(); ++i) {
    const int px = static_cast<int>(
        std::lround(f.area.ToPixel(f.x_ticks.values[i], f.area.y_lo).x));
    if (px < r.x - 1 || px > r.x + r.width) continue;
    cv::line(img, {px, r.y + r.height - 1}, {px, r.y + r.height - 1 + m.tick_len},
             kAxisColor, 1);
    DrawText(img, f.x_ticks.labels[i], px, label_top, HAlign::kCenter, m.font,
             m.thick, kTextColor);
  }
  if (!p.x_label.empty()) {
    const std::string t = Abbreviate(p.x_label, r.width, m.font, m.thick);
    DrawText(img, t, r.x + r.width / 2,
             label_top + m.text_h + m.text_base + m.pad / 2, HAlign::kCenter,
             m.font, m.thick, kTextColor);
  }
  DrawYLabel(img, f, p.y_label);
  DrawTitle(img, f, p.title);
  DrawLegend(img, f.legend, m, [&](cv::Mat& im, int i, cv::Point lm, int w) {
    DrawLineSwatch(im, i, lm, w, m);
  });
  return img;
}

// ---------------------------------------------------------------------------
// Bar charts.

absl::StatusOr<Range> ScanBarChart(const BarChart& c) {
  if (c.categories.empty()) {
    return absl::InvalidArgumentError("bar chart has no categories");
  }
  if (c.series.empty()) return absl::InvalidArgumentError("bar chart has no series");
  double mn = std::numeric_limits<double>::infinity(), mx = -mn;
  int64_t finite = 0;
  for (size_t i = 0; i < c.series.size(); ++i) {
    const Series& s = c.series[i];
    if (s.y.size() != c.categories.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "bar chart %s: y has %d values but there are %d categories",
          SeriesLabel(i, s), s.y.size(), c.categories.size()));
    }
    for (const double v : s.y) {
      if (!std::isfinite(v)) continue;
      ++finite;
      mn = std::min(mn, v);
      mx = std::max(mx, v);
    }
  }
  if (finite == 0) {
    return absl::InvalidArgumentError(
        "bar chart has no finite value: every value is NaN or infinite");
  }
  return ResolveY(mn, mx, c.y_min, c.y_max, true);
}

absl::StatusOr<Frame> LayoutBar(const BarChart& c, ImageSize size) {
  if (absl::Status s = ValidateSize(size.width, size.height, "image"); !s.ok()) {
    return s;
  }
  absl::StatusOr<Range> y = ScanBarChart(c);
  if (!y.ok()) return y.status();
  Frame f;
  f.m = MetricsFor(size);
  const Metrics& m = f.m;
  const int n = static_cast<int>(c.categories.size());
  f.area.x_lo = -0.5;
  f.area.x_hi = n - 0.5;
  f.area.y_lo = y->lo;
  f.area.y_hi = y->hi;

  const int top = TopMargin(m, c.title);
  const int line = m.text_h + m.text_base;
  const int left = YTicksAndLeft(
      *y, size.height - top - (m.tick_len + m.pad / 2 + line + m.pad), c.y_label, &f);
  f.legend = LayoutLegend(c.series, m, size, top);
  const int right = (f.legend.shown ? f.legend.box.width + m.pad : 0) + m.pad;
  const int width = size.width - left - right;

  // Category labels: horizontal when they fit their slot, else rotated (and
  // abbreviated to 28% of the height), every k-th when even that overlaps.
  const double slot = std::max(1.0, static_cast<double>(width) / n);
  int natural = 0;
  for (const std::string& s : c.categories) {
    natural = std::max(natural, TextWidth(Printable(s), m.font, m.thick));
  }
  int block_h = line;
  if (natural + m.text_h / 2 <= slot) {
    for (const std::string& s : c.categories) f.cat_labels.push_back(Printable(s));
  } else {
    f.cat_rotated = true;
    const int max_len = std::max(3 * m.text_h, static_cast<int>(size.height * 0.28));
    for (const std::string& s : c.categories) {
      f.cat_labels.push_back(Abbreviate(s, max_len, m.font, m.thick));
    }
    block_h = std::min(natural, max_len) + 2;
    f.cat_every = std::max(1, static_cast<int>(std::ceil((line + 4) / slot)));
  }
  const int bottom = m.tick_len + m.pad / 2 + block_h + m.pad;
  f.area.rect = cv::Rect(left, top, width, size.height - top - bottom);
  if (absl::Status s = CheckArea(f.area.rect, size); !s.ok()) return s;
  return f;
}

absl::StatusOr<cv::Mat> RenderBar(const BarChart& c, ImageSize size) {
  absl::StatusOr<Frame> frame = LayoutBar(c, size);
  if (!frame.ok()) return frame.status();
  const Frame& f = *frame;
  const Metrics& m = f.m;
  const cv::Rect& r = f.area.rect;
  const PlotArea& a = f.area;
  cv::Mat img(size.height, size.width, CV_8UC3, kWhite);
  DrawYGrid(img, f);

  const int n = static_cast<int>(c.categories.size());
  const int ns = static_cast<int>(c.series.size());
  const double slot = (r.width - 1.0) / n;
  const double group = 0.8 * slot;
  const double bar_w = group / ns;
  const double base_v = std::clamp(0.0, a.y_lo, a.y_hi);
  const double y_clamp_lo = r.y - 2.0, y_clamp_hi = r.y + r.height + 1.0;
  const cv::Rect inside(r.x + 1, r.y + 1, r.width - 2, r.height - 2);
  const double base_px = std::clamp(a.ToPixel(0, base_v).y, y_clamp_lo, y_clamp_hi);
  for (int j = 0; j < n; ++j) {
    const double cx = a.ToPixel(j, 0).x;
    for (int i = 0; i < ns; ++i) {
      const double v = c.series[i].y[j];
      if (!std::isfinite(v)) continue;
      const double xl = cx - group / 2 + i * bar_w;
      const int x0 = static_cast<int>(std::lround(xl));
      int x1 = static_cast<int>(std::lround(xl + bar_w));
      if (bar_w >= 4) --x1;  // a pixel between neighbouring bars
      x1 = std::max(x1, x0 + 1);
      const double v_px = std::clamp(a.ToPixel(0, v).y, y_clamp_lo, y_clamp_hi);
      const int y0 = static_cast<int>(std::lround(std::min(v_px, base_px)));
      const int y1 = static_cast<int>(std::lround(std::max(v_px, base_px)));
      DrawBar(img, cv::Rect(x0, y0, x1 - x0, std::max(1, y1 - y0 + 1)), inside,
              SeriesColor(i), HatchOf(i));
    }
  }
  if (a.y_lo < 0 && a.y_hi > 0) {
    const int py = static_cast<int>(std::lround(base_px));
    cv::line(img, {r.x, py}, {r.x + r.width - 1, py}, kAxisColor, 1);
  }
  DrawYAxis(img, f);

  const int label_top = r.y + r.height + m.tick_len + m.pad / 2;
  for (int j = 0; j < n; ++j) {
    const int cx = static_cast<int>(std::lround(a.ToPixel(j, 0).x));
    cv::line(img, {cx, r.y + r.height - 1}, {cx, r.y + r.height - 1 + m.tick_len},
             kAxisColor, 1);
    if (j % f.cat_every != 0) continue;
    const std::string& t = f.cat_labels[j];
    if (f.cat_rotated) {
      const cv::Size block = RotatedTextSize(t, m.font, m.thick);
      DrawTextRotated(img, t, cv::Point(cx - block.width / 2, label_top), m.font,
                      m.thick, kTextColor);
    } else {
      DrawText(img, t, cx, label_top, HAlign::kCenter, m.font, m.thick, kTextColor);
    }
  }
  DrawYLabel(img, f, c.y_label);
  DrawTitle(img, f, c.title);
  DrawLegend(img, f.legend, m, [&](cv::Mat& im, int i, cv::Point lm, int w) {
    const int h = m.text_h + 2;
    const int sw = std::max(8, w * 2 / 3);
    const cv::Rect sr(lm.x + (w - sw) / 2, lm.y - h / 2, sw, h);
    DrawBar(im, sr, cv::Rect(0, 0, im.cols, im.rows), SeriesColor(i), HatchOf(i));
  });
  return img;
}

}  // namespace

cv::Point2d PlotArea::ToPixel(double x, double y) const {
  double fx;
  if (log_x) {
    if (!(x > 0)) return {kNaN, kNaN};
    const double lo = std::log10(x_lo);
    fx = (std::log10(x) - lo) / (std::log10(x_hi) - lo);
  } else {
    fx = (x - x_lo) / (x_hi - x_lo);
  }
  const double fy = (y_hi - y) / (y_hi - y_lo);
  return {rect.x + fx * (rect.width - 1), rect.y + fy * (rect.height - 1)};
}

cv::Scalar SeriesColor(int index) {
  const int i = ((index % kPaletteSize) + kPaletteSize) % kPaletteSize;
  return cv::Scalar(kPalette[i][0], kPalette[i][1], kPalette[i][2]);
}

absl::StatusOr<cv::Mat> RenderLinePlot(const LinePlot& plot, ImageSize size) {
  return RenderLine(plot, size);
}

absl::StatusOr<PlotArea> LayoutLinePlot(const LinePlot& plot, ImageSize size) {
  absl::StatusOr<Frame> f = LayoutLine(plot, size);
  if (!f.ok()) return f.status();
  return f->area;
}

absl::StatusOr<cv::Mat> RenderBarChart(const BarChart& chart, ImageSize size) {
  return RenderBar(chart, size);
}

absl::StatusOr<PlotArea> LayoutBarChart(const BarChart& chart, ImageSize size) {
  absl::StatusOr<Frame> f = LayoutBar(chart, size);
  if (!f.ok()) return f.status();
  return f->area;
}

absl::StatusOr<cv::Mat> RenderGrid(const std::vector<LinePlot>& panels, int cols,
                                   ImageSize panel) {
  if (panels.empty()) return absl::InvalidArgumentError("grid has no panels");
  if (cols < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("grid cols = %d must be at least 1", cols));
  }
  if (absl::Status s = ValidateSize(panel.width, panel.height, "panel"); !s.ok()) {
    return s;
  }
  const int64_t n = static_cast<int64_t>(panels.size());
  const int64_t c = std::min<int64_t>(cols, n);
  const int64_t rows = (n + c - 1) / c;
  if (absl::Status s = ValidateSize(c * panel.width, rows * panel.height, "grid image");
      !s.ok()) {
    return s;
  }
  cv::Mat img(static_cast<int>(rows * panel.height), static_cast<int>(c * panel.width),
              CV_8UC3, kWhite);
  for (int64_t i = 0; i < n; ++i) {
    absl::StatusOr<cv::Mat> p = RenderLinePlot(panels[i], panel);
    if (!p.ok()) {
      return absl::Status(p.status().code(),
                          absl::StrCat("panel ", i, ": ", p.status().message()));
    }
    const cv::Rect dst(static_cast<int>((i % c) * panel.width),
                       static_cast<int>((i / c) * panel.height), panel.width,
                       panel.height);
    p->copyTo(img(dst));
  }
  return img;
}

absl::Status WritePng(const cv::Mat& image, const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError("WritePng: path is empty");
  if (image.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("WritePng(", path, "): image is empty"));
  }
  if (image.dims != 2 || (image.depth() != CV_8U && image.depth() != CV_16U) ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "WritePng(%s): expected an 8- or 16-bit 2-D image with 1, 3 or 4 "
        "channels, got depth %d with %d channels",
        path, image.depth(), image.channels()));
  }
  std::vector<uchar> buf;
  try {
    if (!cv::imencode(".png", image, buf)) {
      return absl::InternalError(absl::StrCat("could not encode PNG for ", path));
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(
        absl::StrCat("could not encode PNG for ", path, ": ", e.what()));
  }
  const fs::path p(path);
  std::error_code ec;
  if (!p.parent_path().empty() && !fs::is_directory(p.parent_path(), ec)) {
    return absl::NotFoundError(absl::StrCat("cannot write ", path, ": directory ",
                                            p.parent_path().string(),
                                            " does not exist"));
  }
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  if (!out) return absl::InternalError(absl::StrCat("cannot open ", path, " for writing"));
  out.write(reinterpret_cast<const char*>(buf.data()),
            static_cast<std::streamsize>(buf.size()));
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("could not write ", path));
  return absl::OkStatus();
}

}  // namespace toonstyle::plot
