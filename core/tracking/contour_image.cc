#include "core/tracking/contour_image.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace toonstyle::tracking {
namespace {

// Integer cell and fractions for bilinear sampling, clamped inside.
struct Cell {
  int x0, y0, x1, y1;
  double fx, fy;
};

Cell MakeCell(int cols, int rows, double x, double y) {
  x = std::clamp(x, 0.0, cols - 1.0);
  y = std::clamp(y, 0.0, rows - 1.0);
  Cell c;
  c.x0 = std::min(static_cast<int>(x), cols - 2 < 0 ? 0 : cols - 2);
  c.y0 = std::min(static_cast<int>(y), rows - 2 < 0 ? 0 : rows - 2);
  c.x1 = std::min(c.x0 + 1, cols - 1);
  c.y1 = std::min(c.y0 + 1, rows - 1);
  c.fx = x - c.x0;
  c.fy = y - c.y0;
  return c;
}

}  // namespace

FrameFeatures ComputeFeatures(const cv::Mat& bgr, const FeatureOptions& options) {
  FrameFeatures f;
  ComputeFeaturesInto(bgr, &f, options);
  return f;
}

void ComputeFeaturesInto(const cv::Mat& bgr, FrameFeatures* out, const FeatureOptions& options) {
  FrameFeatures& f = *out;
  // Scratch buffers kept per thread: fresh large allocations are mapped
  // and faulted in page by page, which cost more than the filters here.
  thread_local cv::Mat fl, gx, gy, mag;
  bgr.convertTo(fl, CV_32FC3, 1.0 / 255.0);
  if (options.color_sigma > 0) {
    cv::GaussianBlur(fl, f.color, cv::Size(0, 0), options.color_sigma);
  } else {
    f.color = fl;
  }
  cv::Sobel(f.color, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(f.color, gy, CV_32F, 0, 1, 3, 0.125);
  // Colour gradient magnitude, one pass (OpenCV's mul/split/sqrt
  // expressions took 35 ms on a 640 x 640 frame).
  mag.create(f.color.size(), CV_32F);
  for (int y = 0; y < mag.rows; ++y) {
    const cv::Vec3f* ax = gx.ptr<cv::Vec3f>(y);
    const cv::Vec3f* ay = gy.ptr<cv::Vec3f>(y);
    float* row_out = mag.ptr<float>(y);
    for (int x = 0; x < mag.cols; ++x) {
      row_out[x] = std::sqrt(ax[x].dot(ax[x]) + ay[x].dot(ay[x]));
    }
  }
  if (options.edge_sigma > 0) cv::GaussianBlur(mag, mag, cv::Size(0, 0), options.edge_sigma);
  // Percentile of the clearly non-zero values (the character's edges).
  thread_local std::vector<float> v;
  v.clear();
  for (int y = 0; y < mag.rows; ++y) {
    const float* row = mag.ptr<float>(y);
    for (int x = 0; x < mag.cols; ++x)
      if (row[x] > 1e-3f) v.push_back(row[x]);
  }
  double scale = 1.0;
  if (!v.empty()) {
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(options.edge_percentile * v.size()));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    scale = std::max(1e-3f, v[k]);
  }
  mag.convertTo(mag, CV_32F, 1.0 / scale);
  cv::min(mag, 1.0, f.edge);
  cv::pyrDown(f.color, f.coarse[0]);
  cv::pyrDown(f.coarse[0], f.coarse[1]);
}

void SampleColor(const FrameFeatures& f, double x, double y, Eigen::Vector3d* c,
                 Eigen::Vector3d* dx, Eigen::Vector3d* dy) {
  SampleColorImage(f.color, x, y, c, dx, dy);
}

void SampleColorImage(const cv::Mat& color, double x, double y, Eigen::Vector3d* c,
                      Eigen::Vector3d* dx, Eigen::Vector3d* dy) {
  const Cell k = MakeCell(color.cols, color.rows, x, y);
  const auto& p00 = color.at<cv::Vec3f>(k.y0, k.x0);
  const auto& p01 = color.at<cv::Vec3f>(k.y0, k.x1);
  const auto& p10 = color.at<cv::Vec3f>(k.y1, k.x0);
  const auto& p11 = color.at<cv::Vec3f>(k.y1, k.x1);
  for (int i = 0; i < 3; ++i) {
    const double top = (1 - k.fx) * p00[i] + k.fx * p01[i];
    const double bot = (1 - k.fx) * p10[i] + k.fx * p11[i];
    (*c)(i) = (1 - k.fy) * top + k.fy * bot;
    if (dx) (*dx)(i) = (1 - k.fy) * (p01[i] - p00[i]) + k.fy * (p11[i] - p10[i]);
    if (dy) (*dy)(i) = bot - top;
  }
}

double SampleEdge(const FrameFeatures& f, double x, double y, double* dx, double* dy) {
  const Cell k = MakeCell(f.edge.cols, f.edge.rows, x, y);
  const float p00 = f.edge.at<float>(k.y0, k.x0), p01 = f.edge.at<float>(k.y0, k.x1);
  const float p10 = f.edge.at<float>(k.y1, k.x0), p11 = f.edge.at<float>(k.y1, k.x1);
  const double top = (1 - k.fx) * p00 + k.fx * p01;
  const double bot = (1 - k.fx) * p10 + k.fx * p11;
  if (dx) *dx = (1 - k.fy) * (p01 - p00) + k.fy * (p11 - p10);
  if (dy) *dy = bot - top;
  return (1 - k.fy) * top + k.fy * bot;
}

Eigen::Vector3d EstimateBackground(const cv::Mat& bgr, int band) {
  std::vector<unsigned char> ch[3];
  band = std::max(1, std::min(band, std::min(bgr.rows, bgr.cols) / 2));
  for (int y = 0; y < bgr.rows; ++y) {
    const bool edge_row = y < band || y >= bgr.rows - band;
    for (int x = 0; x < bgr.cols; ++x) {
      if (!edge_row && x >= band && x < bgr.cols - band) continue;
      const auto& p = bgr.at<cv::Vec3b>(y, x);
      for (int i = 0; i < 3; ++i) ch[i].push_back(p[i]);
    }
  }
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    auto mid = ch[i].begin() + ch[i].size() / 2;
    std::nth_element(ch[i].begin(), mid, ch[i].end());
    out(i) = *mid;
  }
  return out;
}

cv::Mat ForegroundMask(const cv::Mat& bgr, const Eigen::Vector3d& background, double threshold) {
  cv::Mat mask(bgr.size(), CV_8U);
  const double t2 = threshold * threshold;
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* row = bgr.ptr<cv::Vec3b>(y);
    auto* out = mask.ptr<unsigned char>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      double d2 = 0;
      for (int i = 0; i < 3; ++i) {
        const double d = row[x][i] - background(i);
        d2 += d * d;
      }
      out[x] = d2 > t2 ? 255 : 0;
    }
  }
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k);
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k);
  return mask;
}

}  // namespace toonstyle::tracking
