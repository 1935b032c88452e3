// The demo's drawn character (drawn_character.h).
#include "core/sample/drawn_character.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/skeleton/joints.h"

namespace toonstyle::sample {
namespace {

cv::Point2d P(const Eigen::MatrixXd& rest, Joint j) { return {rest(Index(j), 0), rest(Index(j), 1)}; }

}  // namespace

DrawnCharacter DrawCharacter(const SampleCharacterTraits& t, int index, double k) {
  // Front view: widths of the drawing (not the side-view offsets).
  const double hip_half = 9 * k, shoulder_half = 17 * k, head_r = 11 * k;
  const double limb = 9 * k, outline = std::max(2.0, 1.2 * k);
  const double height = (t.thigh + t.shin + t.spine + t.chest + t.neck + t.head) * k + head_r;
  const int W = static_cast<int>(std::ceil(2 * (shoulder_half + t.upper_arm * k * 0.6 + t.forearm * k * 0.6) + 40));
  const int H = static_cast<int>(std::ceil(height + 40 + head_r));
  Eigen::MatrixXd r(kNumJoints, 2);
  auto set = [&](Joint j, double x, double y) { r.row(Index(j)) << x, y; };
  const double cx = W / 2.0, ground = H - 20.0;
  const double pelvis_y = ground - (t.thigh + t.shin) * k * 0.97;
  set(Joint::kPelvis, cx, pelvis_y);
  for (int s : {-1, 1}) {  // s = -1: the character's right (image left)
    const bool right = s < 0;
    const double hx = cx + s * hip_half, kx = hx + s * 2 * k, ax = kx + s * 2 * k;
    set(right ? Joint::kRHip : Joint::kLHip, hx, pelvis_y + 2 * k);
    set(right ? Joint::kRKnee : Joint::kLKnee, kx, pelvis_y + t.thigh * k);
    set(right ? Joint::kRAnkle : Joint::kLAnkle, ax, pelvis_y + (t.thigh + t.shin) * k * 0.97);
  }
  const double spine_y = pelvis_y - t.spine * k, thorax_y = spine_y - t.chest * k;
  set(Joint::kSpine, cx, spine_y);
  set(Joint::kThorax, cx, thorax_y);
  set(Joint::kNeck, cx, thorax_y - t.neck * k);
  set(Joint::kHead, cx, thorax_y - (t.neck + t.head) * k);
  for (int s : {-1, 1}) {
    const bool right = s < 0;
    const double sx = cx + s * shoulder_half, sy = thorax_y + 3 * k;
    // Arms hang out at ~35 degrees, as AnimatedDrawings' characters are drawn.
    const double ux = std::sin(0.6), uy = std::cos(0.6);
    set(right ? Joint::kRShoulder : Joint::kLShoulder, sx, sy);
    set(right ? Joint::kRElbow : Joint::kLElbow, sx + s * ux * t.upper_arm * k, sy + uy * t.upper_arm * k);
    set(right ? Joint::kRWrist : Joint::kLWrist, sx + s * ux * (t.upper_arm + t.forearm) * k,
        sy + uy * (t.upper_arm + t.forearm) * k);
  }
  const cv::Scalar shirts[] = {{40, 140, 240}, {90, 170, 60}, {200, 120, 50}, {150, 80, 170}};
  const cv::Scalar shirt = shirts[index % 4], trousers(90, 60, 40), skin(170, 200, 240), ink(40, 30, 30);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255)), mask = cv::Mat::zeros(H, W, CV_8UC1);
  const int lt = cv::LINE_AA;
  auto limbs = [&](double width, const cv::Scalar& c, bool arms, bool legs, cv::Mat* dst) {
    const Joint chains[4][3] = {{Joint::kRShoulder, Joint::kRElbow, Joint::kRWrist},
                                {Joint::kLShoulder, Joint::kLElbow, Joint::kLWrist},
                                {Joint::kRHip, Joint::kRKnee, Joint::kRAnkle},
                                {Joint::kLHip, Joint::kLKnee, Joint::kLAnkle}};
    for (int ch = 0; ch < 4; ++ch) {
      if ((ch < 2 && !arms) || (ch >= 2 && !legs)) continue;
      for (int b = 0; b < 2; ++b)
        cv::line(*dst, P(r, chains[ch][b]), P(r, chains[ch][b + 1]), c, static_cast<int>(width), lt);
    }
  };
  std::vector<cv::Point> torso = {P(r, Joint::kRShoulder), P(r, Joint::kLShoulder),
                                  cv::Point2d(cx + hip_half + limb * 0.7, pelvis_y + 6 * k),
                                  cv::Point2d(cx - hip_half - limb * 0.7, pelvis_y + 6 * k)};
  // Silhouette: every part, outline included.
  for (cv::Mat* dst : {&mask}) {
    limbs(limb + 2 * outline, cv::Scalar(255), true, true, dst);
    cv::fillConvexPoly(*dst, torso, cv::Scalar(255), lt);
    cv::polylines(*dst, std::vector<std::vector<cv::Point>>{torso}, true, cv::Scalar(255), static_cast<int>(2 * outline), lt);
    cv::circle(*dst, P(r, Joint::kHead), static_cast<int>(head_r + outline), cv::Scalar(255), cv::FILLED, lt);
    cv::line(*dst, P(r, Joint::kThorax), P(r, Joint::kHead), cv::Scalar(255), static_cast<int>(7 * k), lt);
  }
  // Ink outlines, then fills: legs, torso, arms, head.
  limbs(limb + 2 * outline, ink, false, true, &img);
  limbs(limb, trousers, false, true, &img);
  cv::line(img, P(r, Joint::kThorax), P(r, Joint::kHead), ink, static_cast<int>(7 * k), lt);
  cv::line(img, P(r, Joint::kThorax), P(r, Joint::kHead), skin, static_cast<int>(7 * k - 2 * outline), lt);
  cv::fillConvexPoly(img, torso, shirt, lt);
  cv::polylines(img, std::vector<std::vector<cv::Point>>{torso}, true, ink, static_cast<int>(outline), lt);
  limbs(limb + 2 * outline, ink, true, false, &img);
  limbs(limb, shirt, true, false, &img);
  for (Joint w : {Joint::kRWrist, Joint::kLWrist}) cv::circle(img, P(r, w), static_cast<int>(limb * 0.55), skin, cv::FILLED, lt);
  cv::circle(img, P(r, Joint::kHead), static_cast<int>(head_r + outline), ink, cv::FILLED, lt);
  cv::circle(img, P(r, Joint::kHead), static_cast<int>(head_r), skin, cv::FILLED, lt);
  const cv::Point2d h = P(r, Joint::kHead);
  for (int s : {-1, 1}) cv::circle(img, h + cv::Point2d(s * 0.35 * head_r, -0.15 * head_r), std::max(1, static_cast<int>(0.12 * head_r)), ink, cv::FILLED, lt);
  cv::ellipse(img, h + cv::Point2d(0, 0.25 * head_r), cv::Size(static_cast<int>(0.4 * head_r), static_cast<int>(0.25 * head_r)), 0, 10, 170, ink, std::max(1, static_cast<int>(outline * 0.8)), lt);
  DrawnCharacter out;
  cv::threshold(mask, out.mask, 127, 255, cv::THRESH_BINARY);
  std::vector<cv::Mat> ch;
  cv::split(img, ch);
  ch.push_back(out.mask);
  cv::merge(ch, out.texture);
  out.rest = r;
  return out;
}

}  // namespace toonstyle::sample
