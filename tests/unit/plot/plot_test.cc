// Tests for core/plot/plot.h: where line and bar pixels land, gaps, log axes,
// legends, grids, every error case and the PNG round trip.
#include "core/plot/plot.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace toonstyle::plot {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool Near(const cv::Vec3b& px, const cv::Scalar& c, int tol = 12) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(px[k] - static_cast<int>(c[k])) > tol) return false;
  }
  return true;
}

// Pixels of colour c in the rectangle r (clipped to the image).
int CountColor(const cv::Mat& img, cv::Rect r, const cv::Scalar& c, int tol = 12) {
  r &= cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) n += Near(img.at<cv::Vec3b>(y, x), c, tol);
  }
  return n;
}

// Whether colour c occurs within `radius` pixels of p.
bool ColorNear(const cv::Mat& img, cv::Point2d p, const cv::Scalar& c,
               int radius = 3) {
  const cv::Point q(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  return CountColor(img, cv::Rect(q.x - radius, q.y - radius, 2 * radius + 1, 2 * radius + 1),
                    c) > 0;
}

bool IsWhite(const cv::Mat& img, int x, int y) {
  return img.at<cv::Vec3b>(y, x) == cv::Vec3b(255, 255, 255);
}

LinePlot Diagonal() {
  LinePlot p;
  p.title = "diagonal";
  p.x_label = "x";
  p.y_label = "y";
  p.series.push_back({"red", {0.0, 1.0}, {0.0, 1.0}});
  return p;
}

TEST(PlotTest, PaletteColoursAreDistinct) {
  for (int i = 0; i < kPaletteSize; ++i) {
    for (int j = i + 1; j < kPaletteSize; ++j) {
      const cv::Scalar a = SeriesColor(i), b = SeriesColor(j);
      EXPECT_GT(std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]), 60)
          << i << " vs " << j;
    }
  }
  EXPECT_EQ(SeriesColor(kPaletteSize), SeriesColor(0));
}

TEST(PlotTest, LineFollowsDiagonalInsidePlotArea) {
  const LinePlot p = Diagonal();
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok()) << img.status();
  ASSERT_EQ(img->type(), CV_8UC3);
  EXPECT_EQ(img->cols, 1000);
  EXPECT_EQ(img->rows, 600);
  absl::StatusOr<PlotArea> area = LayoutLinePlot(p);
  ASSERT_TRUE(area.ok()) << area.status();
  const cv::Rect r = area->rect;
  EXPECT_GT(r.x, 0);
  EXPECT_GT(r.y, 0);
  EXPECT_LT(r.x + r.width, 1000);
  EXPECT_LT(r.y + r.height, 600);
  // Padding: the data range is strictly inside the shown range.
  EXPECT_LT(area->x_lo, 0.0);
  EXPECT_GT(area->x_hi, 1.0);
  EXPECT_LT(area->y_lo, 0.0);
  EXPECT_GT(area->y_hi, 1.0);

  const cv::Scalar c = SeriesColor(0);
  for (const double t : {0.1, 0.25, 0.5, 0.75, 0.9}) {
    const cv::Point2d q = area->ToPixel(t, t);
    EXPECT_TRUE(r.contains(cv::Point(static_cast<int>(q.x), static_cast<int>(q.y))));
    EXPECT_TRUE(ColorNear(*img, q, c)) << "t = " << t;
  }
  // Nothing of the series on the other diagonal.
  for (const double t : {0.2, 0.35, 0.65, 0.8}) {
    EXPECT_FALSE(ColorNear(*img, area->ToPixel(t, 1 - t), c, 5)) << "t = " << t;
  }
  // The line goes up to the right: its lower-left end is lower-left.
  EXPECT_GT(area->ToPixel(0, 0).y, area->ToPixel(1, 1).y);
  EXPECT_LT(area->ToPixel(0, 0).x, area->ToPixel(1, 1).x);
  EXPECT_TRUE(IsWhite(*img, 1, 1));
  EXPECT_TRUE(IsWhite(*img, img->cols - 2, img->rows - 2));
  // Dark axis/text pixels exist below the plot area (tick labels).
  EXPECT_GT(CountColor(*img, cv::Rect(r.x, r.y + r.height + 2, r.width, 600), cv::Scalar(50, 50, 50), 60),
            0);
}

TEST(PlotTest, NanAndInfinityBreakTheLine) {
  LinePlot p;
  p.series.push_back({"gap", {0, 1, 2, 3, 4}, {0, 1, kNaN, 1, kInf}});
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok()) << img.status();
  absl::StatusOr<PlotArea> a = LayoutLinePlot(p);
  ASSERT_TRUE(a.ok());
  // Infinity is skipped for the range too.
  EXPECT_LT(a->x_hi, 4.0);
  EXPECT_LT(a->y_hi, 2.0);
  const cv::Scalar c = SeriesColor(0);
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(0.5, 0.5), c));
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(3, 1), c));  // isolated point: a marker
  EXPECT_FALSE(ColorNear(*img, a->ToPixel(2, 1), c, 4));  // no line across the gap
}

TEST(PlotTest, ConstantSeriesRendersWithPaddedRange) {
  LinePlot p;
  p.series.push_back({"flat", {1, 2, 3}, {3, 3, 3}});
  absl::StatusOr<PlotArea> a = LayoutLinePlot(p);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_LT(a->y_lo, 3.0);
  EXPECT_GT(a->y_hi, 3.0);
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok()) << img.status();
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(2.5, 3), SeriesColor(0)));

  LinePlot one;
  one.series.push_back({"", {5}, {0}});  // a single point at 0, no legend
  EXPECT_TRUE(RenderLinePlot(one).ok());
}

TEST(PlotTest, FixedYRangeIsUsedAndDataClipped) {
  LinePlot p = Diagonal();
  p.y_min = 0.25;
  p.y_max = 0.75;
  absl::StatusOr<PlotArea> a = LayoutLinePlot(p);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->y_lo, 0.25);
  EXPECT_EQ(a->y_hi, 0.75);
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok());
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(0.5, 0.5), SeriesColor(0)));
  // Above the plot area (in the title band) there is no series colour.
  EXPECT_EQ(CountColor(*img, cv::Rect(a->rect.x, 0, a->rect.width, a->rect.y - 1), SeriesColor(0)),
            0);
  // Only one bound: the other still comes from the data.
  LinePlot q = Diagonal();
  q.y_min = 0.0;
  a = LayoutLinePlot(q);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->y_lo, 0.0);
  EXPECT_GT(a->y_hi, 1.0);
}

TEST(PlotTest, LogXPlacesDecadesEvenly) {
  LinePlot p;
  p.log_x = true;
  p.series.push_back({"log", {1, 10, 100}, {0, 1, 2}});
  absl::StatusOr<PlotArea> a = LayoutLinePlot(p);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_TRUE(a->log_x);
  const double x1 = a->ToPixel(1, 0).x, x10 = a->ToPixel(10, 0).x,
               x100 = a->ToPixel(100, 0).x;
  EXPECT_NEAR(x10 - x1, x100 - x10, 1e-6);
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok()) << img.status();
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(10, 1), SeriesColor(0)));
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(std::sqrt(10.0), 0.5), SeriesColor(0)));
}

TEST(PlotTest, LegendShowsTwelveSeriesAndStylesCycle) {
  LinePlot p;
  p.title = "metric vs rank";
  for (int i = 0; i < 14; ++i) {
    Series s{"method number " + std::to_string(i), {}, {}};
    for (int r = 1; r <= 10; ++r) {
      s.x.push_back(r);
      s.y.push_back(i + 0.1 * r);
    }
    p.series.push_back(s);
  }
  absl::StatusOr<cv::Mat> img = RenderLinePlot(p);
  ASSERT_TRUE(img.ok()) << img.status();
  absl::StatusOr<PlotArea> a = LayoutLinePlot(p);
  ASSERT_TRUE(a.ok());
  // The legend sits right of the plot area; every palette colour shows there.
  const cv::Rect legend(a->rect.x + a->rect.width + 1, 0,
                        img->cols - a->rect.x - a->rect.width - 1, img->rows);
  ASSERT_GT(legend.width, 50);
  for (int i = 0; i < kPaletteSize; ++i) {
    EXPECT_GT(CountColor(*img, legend, SeriesColor(i), 8), 10) << "series " << i;
  }
}

TEST(PlotTest, BarHeightsFollowValues) {
  BarChart b;
  b.title = "bars";
  b.y_label = "score";
  b.categories = {"first", "second"};
  b.series.push_back({"s", {}, {1.0, 0.5}});
  absl::StatusOr<cv::Mat> img = RenderBarChart(b);
  ASSERT_TRUE(img.ok()) << img.status();
  absl::StatusOr<PlotArea> a = LayoutBarChart(b);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->y_lo, 0.0);  // bars start at 0, no padding below
  EXPECT_GT(a->y_hi, 1.0);
  const cv::Rect& r = a->rect;
  const double slot = a->ToPixel(1, 0).x - a->ToPixel(0, 0).x;
  auto column = [&](int j) {
    const int cx = static_cast<int>(std::lround(a->ToPixel(j, 0).x));
    const int half = static_cast<int>(slot / 4);
    return cv::Rect(cx - half, r.y, 2 * half, r.height);
  };
  const cv::Scalar c = SeriesColor(0);
  const int n0 = CountColor(*img, column(0), c), n1 = CountColor(*img, column(1), c);
  EXPECT_GT(n1, 0);
  EXPECT_NEAR(static_cast<double>(n0) / n1, 2.0, 0.1);
  // The top of bar 0 is at value 1.
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(0, 0.98), c, 2));
  EXPECT_FALSE(ColorNear(*img, a->ToPixel(0, 1.03), c, 2));
  EXPECT_TRUE(IsWhite(*img, 1, 1));
}

TEST(PlotTest, GroupedBarsAndNegativeValues) {
  BarChart b;
  b.categories = {"a", "b", "c"};
  b.series.push_back({"up", {}, {1, 2, 3}});
  b.series.push_back({"down", {}, {-1, kNaN, -3}});
  absl::StatusOr<PlotArea> a = LayoutBarChart(b);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_LT(a->y_lo, -3.0);
  EXPECT_GT(a->y_hi, 3.0);
  absl::StatusOr<cv::Mat> img = RenderBarChart(b);
  ASSERT_TRUE(img.ok()) << img.status();
  const double slot = a->ToPixel(1, 0).x - a->ToPixel(0, 0).x;
  // Series 0 left of the category centre, above 0; series 1 right, below 0.
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(2, 1.5) - cv::Point2d(slot * 0.2, 0), SeriesColor(0), 1));
  EXPECT_TRUE(ColorNear(*img, a->ToPixel(2, -1.5) + cv::Point2d(slot * 0.2, 0), SeriesColor(1), 1));
  EXPECT_FALSE(ColorNear(*img, a->ToPixel(1, -0.5) + cv::Point2d(slot * 0.2, 0), SeriesColor(1), 2));
}

TEST(PlotTest, LongCategoryLabelsAreRotated) {
  BarChart shorter, longer;
  for (int j = 0; j < 14; ++j) {
    shorter.categories.push_back(std::to_string(j));
    longer.categories.push_back("a rather long style name " + std::to_string(j));
  }
  Series s{"score", {}, std::vector<double>(14, 1.0)};
  for (int j = 0; j < 14; ++j) s.y[j] = 0.5 + 0.03 * j;
  shorter.series = {s};
  longer.series = {s};
  absl::StatusOr<PlotArea> a = LayoutBarChart(shorter), b = LayoutBarChart(longer);
  ASSERT_TRUE(a.ok() && b.ok());
  // Rotated labels take more height below the plot area than a single line.
  EXPECT_LT(b->rect.height, a->rect.height - 50);
  absl::StatusOr<cv::Mat> img = RenderBarChart(longer);
  ASSERT_TRUE(img.ok()) << img.status();
  // Text below the plot area reaches well down (vertical labels).
  const cv::Rect below(b->rect.x, b->rect.y + b->rect.height + 60, b->rect.width, 20);
  EXPECT_GT(CountColor(*img, below, cv::Scalar(50, 50, 50), 80), 0);
}

TEST(PlotTest, GridPlacesPanels) {
  std::vector<LinePlot> panels(3, Diagonal());
  absl::StatusOr<cv::Mat> img = RenderGrid(panels, 2, {300, 200});
  ASSERT_TRUE(img.ok()) << img.status();
  EXPECT_EQ(img->cols, 600);
  EXPECT_EQ(img->rows, 400);
  // Panels 0..2 hold the line; the fourth cell is empty.
  EXPECT_GT(CountColor(*img, cv::Rect(0, 0, 300, 200), SeriesColor(0)), 20);
  EXPECT_GT(CountColor(*img, cv::Rect(300, 0, 300, 200), SeriesColor(0)), 20);
  EXPECT_GT(CountColor(*img, cv::Rect(0, 200, 300, 200), SeriesColor(0)), 20);
  EXPECT_EQ(cv::countNonZero(255 - img->operator()(cv::Rect(300, 200, 300, 200)).reshape(1)), 0);

  absl::StatusOr<cv::Mat> row = RenderGrid(panels, 10, {300, 200});
  ASSERT_TRUE(row.ok());
  EXPECT_EQ(row->cols, 900);  // cols reduced to the number of panels
  EXPECT_EQ(row->rows, 200);
}

void ExpectInvalid(const absl::Status& s, const std::string& part) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(part));
}

TEST(PlotTest, LinePlotErrors) {
  ExpectInvalid(RenderLinePlot(LinePlot{}).status(), "no series");

  LinePlot sizes;
  sizes.series.push_back({"bad", {0, 1, 2}, {0, 1}});
  ExpectInvalid(RenderLinePlot(sizes).status(), "\"bad\"");

  LinePlot log;
  log.log_x = true;
  log.series.push_back({"lg", {0, 1}, {1, 2}});
  ExpectInvalid(RenderLinePlot(log).status(), "log_x");

  LinePlot nan;
  nan.series.push_back({"n", {0, 1}, {kNaN, kNaN}});
  nan.series.push_back({"i", {0, 1}, {kInf, -kInf}});
  ExpectInvalid(RenderLinePlot(nan).status(), "finite");

  LinePlot empty;
  empty.series.push_back({"e", {}, {}});
  ExpectInvalid(RenderLinePlot(empty).status(), "finite");

  LinePlot bounds = Diagonal();
  bounds.y_min = 1;
  bounds.y_max = 1;
  ExpectInvalid(RenderLinePlot(bounds).status(), "y_min");
  bounds.y_max = kNaN;
  ExpectInvalid(RenderLinePlot(bounds).status(), "y_max");

  for (const ImageSize s : {ImageSize{0, 600}, ImageSize{1000, -1}, ImageSize{20001, 600},
                            ImageSize{600, 20001}}) {
    ExpectInvalid(RenderLinePlot(Diagonal(), s).status(), "size");
    ExpectInvalid(LayoutLinePlot(Diagonal(), s).status(), "size");
  }
  ExpectInvalid(RenderLinePlot(Diagonal(), {20000, 20000}).status(), "pixels");
  ExpectInvalid(RenderLinePlot(Diagonal(), {30, 20}).status(), "too small");
}

TEST(PlotTest, BarChartErrors) {
  BarChart none;
  none.categories = {"a"};
  ExpectInvalid(RenderBarChart(none).status(), "no series");

  BarChart cats;
  cats.series.push_back({"s", {}, {}});
  ExpectInvalid(RenderBarChart(cats).status(), "no categories");

  BarChart sizes;
  sizes.categories = {"a", "b"};
  sizes.series.push_back({"short", {}, {1}});
  ExpectInvalid(RenderBarChart(sizes).status(), "\"short\"");

  BarChart nan;
  nan.categories = {"a", "b"};
  nan.series.push_back({"s", {}, {kNaN, kInf}});
  ExpectInvalid(RenderBarChart(nan).status(), "finite");

  BarChart ok;
  ok.categories = {"a"};
  ok.series.push_back({"s", {}, {1}});
  ExpectInvalid(RenderBarChart(ok, {0, 0}).status(), "size");
  ExpectInvalid(RenderBarChart(ok, {100, 30000}).status(), "size");
  EXPECT_TRUE(RenderBarChart(ok, {200, 150}).ok());
}

TEST(PlotTest, GridErrors) {
  ExpectInvalid(RenderGrid({}, 2).status(), "no panels");
  ExpectInvalid(RenderGrid({Diagonal()}, 0).status(), "cols");
  ExpectInvalid(RenderGrid({Diagonal()}, 1, {-5, 100}).status(), "size");
  ExpectInvalid(RenderGrid(std::vector<LinePlot>(3, Diagonal()), 3, {8000, 600}).status(),
                "grid image");
  ExpectInvalid(RenderGrid({Diagonal(), LinePlot{}}, 2, {300, 200}).status(), "panel 1");
}

TEST(PlotTest, WritePngRoundTrip) {
  const fs::path dir = fs::path(::testing::TempDir()) / "toonstyle_plot_png";
  fs::remove_all(dir);
  fs::create_directories(dir);
  absl::StatusOr<cv::Mat> img = RenderLinePlot(Diagonal(), {400, 300});
  ASSERT_TRUE(img.ok()) << img.status();
  const std::string path = (dir / "diagonal.png").string();
  ASSERT_TRUE(WritePng(*img, path).ok());
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.size(), img->size());
  EXPECT_EQ(cv::norm(back, *img, cv::NORM_INF), 0.0);  // PNG is lossless
  fs::remove_all(dir);
}

TEST(PlotTest, WritePngErrorsNameThePath) {
  const std::string path =
      (fs::path(::testing::TempDir()) / "toonstyle_no_such_dir_xyz" / "a.png").string();
  const cv::Mat img(10, 10, CV_8UC3, cv::Scalar(255, 255, 255));
  const absl::Status s = WritePng(img, path);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(std::string(s.message()), HasSubstr(path));
  ExpectInvalid(WritePng(cv::Mat(), "x.png"), "x.png");
  ExpectInvalid(WritePng(img, ""), "path");
  ExpectInvalid(WritePng(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0)), "f.png"), "f.png");
}

}  // namespace
}  // namespace toonstyle::plot
