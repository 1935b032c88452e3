// Per-frame image data of the contour tracker (issue 9): a smoothed colour
// image and an edge-strength image, both sampled bilinearly with their
// spatial gradient (what Levenberg-Marquardt needs), the background colour
// estimated from the frame border and the foreground mask.
//
// Thread-safety: FrameFeatures is immutable after ComputeFeatures; sampling
// is const and may run from several threads at once.
#pragma once

#include <array>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace toonstyle::tracking {

struct FrameFeatures {
  // CV_32FC3, BGR in [0, 1], Gaussian-smoothed (sigma options below).
  cv::Mat color;
  // CV_32F in [0, 1]: colour gradient magnitude, smoothed and divided by a
  // high percentile of the frame (so the scale does not depend on contrast).
  cv::Mat edge;
  // Coarser copies of `color` for region fits with large motion: level l
  // (l = 1, 2) is 2^l times smaller; sample at (x, y) / 2^l.
  std::array<cv::Mat, 2> coarse;
};

struct FeatureOptions {
  double color_sigma = 1.0;  // px, smoothing before sampling colours
  double edge_sigma = 1.5;   // px, widens the edge term's basin
  double edge_percentile = 0.98;  // of the non-zero edge values, maps to 1
};

// bgr: CV_8UC3.
FrameFeatures ComputeFeatures(const cv::Mat& bgr, const FeatureOptions& options = {});
// The same into `out`, reusing its buffers when they have the right size
// (what a tracker does with the features of frames it is done with).
void ComputeFeaturesInto(const cv::Mat& bgr, FrameFeatures* out,
                         const FeatureOptions& options = {});

// Bilinear colour at (x, y) (clamped to the image) and its derivatives;
// dx, dy may be null.
void SampleColor(const FrameFeatures& f, double x, double y, Eigen::Vector3d* c,
                 Eigen::Vector3d* dx, Eigen::Vector3d* dy);
// The same on a CV_32FC3 image `color` (e.g. a coarse level, with x and y
// in that level's pixels).
void SampleColorImage(const cv::Mat& color, double x, double y, Eigen::Vector3d* c,
                      Eigen::Vector3d* dx, Eigen::Vector3d* dy);
// Bilinear edge strength at (x, y) and its derivatives.
double SampleEdge(const FrameFeatures& f, double x, double y, double* dx, double* dy);

// The background colour (BGR, 0-255): per-channel median of a band of
// `band` pixels along the frame border.
Eigen::Vector3d EstimateBackground(const cv::Mat& bgr, int band = 4);

// CV_8U mask, 255 where the pixel's colour differs from `background` by more
// than `threshold` (Euclidean, 0-255 units), cleaned by a 3x3 opening and
// closing.
cv::Mat ForegroundMask(const cv::Mat& bgr, const Eigen::Vector3d& background,
                       double threshold = 40.0);

}  // namespace toonstyle::tracking
