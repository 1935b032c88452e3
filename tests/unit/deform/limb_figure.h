// A synthetic drawn figure for the limb-model tests: a stick figure whose
// bones are thick strokes, each limb drawn along its quadratic Bezier spine
// with a known omega (core/deform/limb_model.h), so a fit must recover it.
#pragma once

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "core/deform/character.h"
#include "core/deform/limb_model.h"

namespace toonstyle::deform::testing {

inline constexpr int kFigureLimbStroke = 18;  // px, the limbs' drawn width

// Rest key points of a 440 by 480 figure, arms out, legs apart.
inline Eigen::MatrixXd FigureRest() {
  Eigen::MatrixXd r(kNumJoints, 2);
  r << 220, 250,  // pelvis
      190, 255, 182, 345, 178, 440,  // r_hip, r_knee, r_ankle
      250, 255, 258, 345, 262, 440,  // l_hip, l_knee, l_ankle
      220, 205, 220, 150, 220, 128, 220, 95,  // spine, thorax, neck, head
      258, 150, 320, 160, 408, 158,  // l_shoulder, l_elbow, l_wrist
      182, 150, 120, 160, 32, 158;   // r_shoulder, r_elbow, r_wrist
  return r;
}

// The figure with each limb drawn along its spine with `omega`.
inline Character DrawFigure(const LimbOmegas& omega, int skip_limb = -1) {
  Character c;
  c.name = "figure";
  c.rest = FigureRest();
  c.mask = cv::Mat(480, 440, CV_8UC1, cv::Scalar(0));
  auto pt = [&](int j) { return cv::Point(static_cast<int>(c.rest(j, 0)), static_cast<int>(c.rest(j, 1))); };
  cv::line(c.mask, pt(Index(Joint::kPelvis)), pt(Index(Joint::kThorax)), cv::Scalar(255), 44);
  cv::circle(c.mask, pt(Index(Joint::kHead)), 26, cv::Scalar(255), cv::FILLED);
  cv::line(c.mask, pt(Index(Joint::kThorax)), pt(Index(Joint::kHead)), cv::Scalar(255), 16);
  for (Joint j : {Joint::kLShoulder, Joint::kRShoulder, Joint::kLHip, Joint::kRHip})
    cv::line(c.mask, pt(kJointParents[Index(j)]), pt(Index(j)), cv::Scalar(255), kFigureLimbStroke);
  for (int l = 0; l < kNumLimbs; ++l) {
    if (l == skip_limb) continue;
    const QuadBezier b = LimbSpine(c.rest, l, omega[l]);
    std::vector<cv::Point> poly;
    for (int k = 0; k <= 200; ++k) {
      const Eigen::Vector2d x = b.At(k / 200.0) * 16;  // 4 bits of sub-pixel precision
      poly.emplace_back(static_cast<int>(std::lround(x.x())), static_cast<int>(std::lround(x.y())));
    }
    cv::polylines(c.mask, poly, false, cv::Scalar(255), kFigureLimbStroke, cv::LINE_8, 4);
  }
  c.texture = cv::Mat(c.mask.size(), CV_8UC4, cv::Scalar(40, 90, 200, 255));
  c.texture.setTo(cv::Scalar(0, 0, 0, 0), c.mask == 0);
  return c;
}

}  // namespace toonstyle::deform::testing
