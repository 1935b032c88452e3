// Small PNG chart writer: line plots, grouped bar charts and grids of line
// plots drawn with OpenCV, for evaluation reports (metric vs rank, score per
// style, ...). No fonts beyond OpenCV's Hershey font, no other dependencies.
//
// Conventions:
// - Images are CV_8UC3 BGR on a white background. Axes get "nice" ticks
//   (steps 1, 2 or 5 times a power of ten; decades on a log x axis) with
//   numeric labels and light grid lines; the title sits above the plot area,
//   the y label is drawn rotated along the left edge, the legend (colour
//   swatch + name, several columns when it is taller than the image) right of
//   the plot area. A legend is drawn when at least one series has a name.
// - Series i uses SeriesColor(i) from a fixed palette of kPaletteSize
//   distinguishable colours. When colours repeat (i >= kPaletteSize) line
//   plots switch the line style (solid, dashed, dotted, dash-dot) and bar
//   charts the hatching. Line plots also mark the points with a marker shape
//   cycling with i (circle, square, triangle, diamond, ...); markers are left
//   out for dense series (more points than about one per 4 marker radii of
//   plot width) except for isolated points.
// - A NaN or infinite y (or x) is a gap: the point is skipped and the line
//   broken there. Ranges come from the finite data with 5% padding on each
//   side (bar charts always include 0 and do not pad past it); a constant
//   series gets a small range around its value. y_min / y_max override the
//   automatic bounds; data outside is clipped to the plot area.
// - Text is ASCII (Hershey font); other characters are drawn as '?'. Long
//   names, titles and category labels are abbreviated with "...". Category
//   labels that do not fit horizontally are drawn rotated by 90 degrees
//   (reading bottom to top); if even rotated labels would overlap, only every
//   k-th is drawn.
// - Errors are kInvalidArgument naming what is wrong: no series, sizes that
//   do not match, log_x with an x <= 0, no finite value at all, y_min >=
//   y_max, an image side outside [1, kMaxImageSide] or more than
//   kMaxImagePixels pixels, or an image too small for its labels (plot area
//   under 20 x 20 px).
//
// Thread-safety: all functions are pure (no shared state) and may be called
// from several threads at once; each call allocates its own image.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::plot {

// Largest accepted image width or height in pixels (also for a whole grid).
inline constexpr int kMaxImageSide = 20000;
// Largest accepted image area (width * height) in pixels (300 MB as BGR).
inline constexpr int64_t kMaxImagePixels = 100'000'000;
// Number of distinct colours before SeriesColor repeats.
inline constexpr int kPaletteSize = 12;

struct Series {
  std::string name;
  // Line plots: x[i], y[i] is one point (same sizes). Bar charts: x is
  // ignored and y[j] is the value in category j. NaN / infinite = gap.
  std::vector<double> x;
  std::vector<double> y;
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  // Logarithmic x axis (base 10); every finite x must then be > 0.
  bool log_x = false;
  // Fixed y bounds; default: from the data with 5% padding.
  std::optional<double> y_min, y_max;
};

struct BarChart {
  std::string title, y_label;
  // Groups along x (e.g. the style names).
  std::vector<std::string> categories;
  // series[i].y[j] = value of series i in category j (x ignored); the bars
  // of one category are drawn side by side in series order.
  std::vector<Series> series;
  // Fixed y bounds; default: from the data and 0, 5% padding away from 0.
  std::optional<double> y_min, y_max;
};

struct ImageSize {
  int width = 1000;
  int height = 600;
};

// Where data lands in a rendered chart, for callers that annotate the image
// (and for tests). Pixel x grows to the right, y downwards.
struct PlotArea {
  // The plot area (the axes frame) in image pixels.
  cv::Rect rect;
  // Shown data range: x_lo maps to the left column of rect, x_hi to the
  // right one, y_hi to the top row and y_lo to the bottom row. For bar
  // charts x is in category units: category j is centred at x = j.
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  bool log_x = false;

  // Sub-pixel image position of the data point (x, y); NaN when x <= 0 on a
  // log axis.
  cv::Point2d ToPixel(double x, double y) const;
};

// Colour (BGR) of series `index` (>= 0), cycling through the palette.
cv::Scalar SeriesColor(int index);

// A line plot as a CV_8UC3 image of size.width x size.height.
absl::StatusOr<cv::Mat> RenderLinePlot(const LinePlot& plot,
                                       ImageSize size = {});
// The plot area RenderLinePlot(plot, size) uses (same validation).
absl::StatusOr<PlotArea> LayoutLinePlot(const LinePlot& plot,
                                        ImageSize size = {});

// A grouped bar chart as a CV_8UC3 image of size.width x size.height.
absl::StatusOr<cv::Mat> RenderBarChart(const BarChart& chart,
                                       ImageSize size = {});
// The plot area RenderBarChart(chart, size) uses (same validation).
absl::StatusOr<PlotArea> LayoutBarChart(const BarChart& chart,
                                        ImageSize size = {});

// Several line plots as panels of a grid, row by row: cols panels per row
// (reduced to panels.size() when larger), ceil(panels.size() / cols) rows,
// each panel rendered by RenderLinePlot at `panel` size; unused cells stay
// white. Errors: no panels, cols < 1, a grid over kMaxImageSide /
// kMaxImagePixels, or a panel's error prefixed with "panel <i>: ".
absl::StatusOr<cv::Mat> RenderGrid(const std::vector<LinePlot>& panels,
                                   int cols, ImageSize panel = {});

// Encodes `image` (8- or 16-bit, 1, 3 or 4 channels) as PNG and writes it to
// `path` (whatever its extension). kInvalidArgument for an empty path or an
// unsupported image, kNotFound when the directory does not exist, kInternal
// when encoding or writing fails; the messages name the path.
absl::Status WritePng(const cv::Mat& image, const std::string& path);

}  // namespace toonstyle::plot
