// The quadratic Bezier limb model of Liang, Xiao & Zhuang 2012, Section 5.1
// (issue 8): each of the 8 limb bones (upper arms, forearms, thighs, shins),
// from its parent key point P0 to its child key point P2, carries a spine
//
//   B(t) = (1-t)^2 P0 + 2t(1-t) P1 + t^2 P2,   t in [0, 1]         (Eq. 9)
//
// whose control point is held in coordinates relative to the bone,
//
//   P1 = P0 + w1 (P2 - P0) + w2 R90 (P2 - P0),   omega = (w1, w2)  (Eq. 10)
//
// (R90 (x, y) = (-y, x)), so a similarity transform of the bone moves the
// spine with it. omega = (0.5, 0) is the straight bone.
//
// Here: the spine and its closest point (Eq. 13-14: d/dt |B(t) - q|^2 = 0 is
// a cubic, solved in closed form), FitLimbOmega (omega from the drawing's
// mask: the midpoints of the limb's cross-sections perpendicular to the
// spine, least squares), omega keyframes with interpolation over a
// sequence, and limb width profiles (the mask's, or a deformed mesh's, width
// perpendicular to the spine at samples t). Subkey points on these spines:
// subkeys.h.
//
// Coordinates: image pixels, x right, y down (core/deform/mesh.h).
// Thread-safety: plain values and pure functions; safe from any thread.
#pragma once

#include <array>
#include <map>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/deform/character.h"
#include "core/skeleton/joints.h"

namespace toonstyle::deform {

// The limb bones, each named by its child joint (the bone runs from
// kJointParents[joint] to joint). Limb l is body part kLimbParts[l].
inline constexpr int kNumLimbs = 8;
inline constexpr std::array<int, kNumLimbs> kLimbJoints = {
    Index(Joint::kLElbow), Index(Joint::kLWrist), Index(Joint::kRElbow), Index(Joint::kRWrist),
    Index(Joint::kLKnee),  Index(Joint::kLAnkle), Index(Joint::kRKnee),  Index(Joint::kRAnkle)};
inline constexpr std::array<BodyPart, kNumLimbs> kLimbParts = {
    BodyPart::kLUpperArm, BodyPart::kLForearm, BodyPart::kRUpperArm, BodyPart::kRForearm,
    BodyPart::kLThigh,    BodyPart::kLShin,    BodyPart::kRThigh,    BodyPart::kRShin};

// Limb l's name: its child joint's (e.g. "l_elbow" for the left upper arm).
inline std::string LimbName(int limb) { return std::string(kJointNames[kLimbJoints[limb]]); }

// Relative control point (Eq. 10); (0.5, 0) is a straight limb.
struct Omega {
  double w1 = 0.5;
  double w2 = 0.0;
};
using LimbOmegas = std::array<Omega, kNumLimbs>;
inline LimbOmegas StraightOmegas() { return LimbOmegas{}; }

// A quadratic Bezier curve (Eq. 9).
struct QuadBezier {
  Eigen::Vector2d p0 = Eigen::Vector2d::Zero(), p1 = Eigen::Vector2d::Zero(), p2 = Eigen::Vector2d::Zero();
  Eigen::Vector2d At(double t) const { return (1 - t) * (1 - t) * p0 + 2 * t * (1 - t) * p1 + t * t * p2; }
  Eigen::Vector2d Tangent(double t) const { return 2 * (1 - t) * (p1 - p0) + 2 * t * (p2 - p1); }
};

// The spine of a bone from p0 to p2 with relative control point omega (Eq. 10).
QuadBezier SpineOf(const Eigen::Vector2d& p0, const Eigen::Vector2d& p2, const Omega& omega);
// Limb l's spine in a pose (keypoints: 17 by 2).
QuadBezier LimbSpine(const Eigen::MatrixXd& keypoints, int limb, const Omega& omega);

// Real roots of c3 t^3 + c2 t^2 + c1 t + c0 = 0 in closed form (Cardano,
// or the trigonometric form for three real roots), each polished by Newton
// steps. A leading coefficient that is negligible against the others (a
// straight limb's cubic) drops the degree: quadratic, then linear. Writes
// up to 3 roots into roots[] and returns their count (0 for a constant
// polynomial, which has no isolated roots).
int SolveCubic(double c3, double c2, double c1, double c0, double roots[3]);

// Closest point of b (t in [0, 1]) to q (Eq. 13-14): the admissible roots of
// the cubic d/dt |B(t) - q|^2 / 2 = |a|^2 t^3 + 3 a.b t^2 + (2|b|^2 + a.c) t
// + b.c (a = p0 - 2 p1 + p2, b = p1 - p0, c = p0 - q) and both end points are
// compared. Returns t; *distance (optional) is |B(t) - q|.
double ClosestParameter(const QuadBezier& b, const Eigen::Vector2d& q, double* distance = nullptr);

// --- omega from the drawing -------------------------------------------------

struct LimbFitOptions {
  int sections = 17;           // cross-sections per limb, spread over [t_min, t_max]
  double t_min = 0.15;         // away from the joints, where limbs merge
  double t_max = 0.85;
  int min_sections = 6;        // fewer measurable sections: straight fallback
  double max_reach = 0.6;      // a section looks this far (x bone length) each side
  double max_abs_w2 = 0.5;     // bends beyond this are refused (fallback)
  double w1_prior = 0.05;      // pull of w1 toward 0.5 (w1 is unidentifiable on straight limbs)
  int iterations = 4;          // re-section perpendicular to the current spine
  double min_bone_length = 8;  // px; shorter bones are not measured

  bool IsValid(std::string* error) const;
};

struct LimbFit {
  Omega omega;          // fitted, or (0.5, 0) when !measured
  bool measured = false;
  std::string reason;   // why the straight fallback was used (empty when measured)
  int sections = 0;     // cross-sections that found the limb
  double rms_px = 0;    // rms distance of their midpoints to the fitted spine
};

// Per limb: omega fitted to the drawing. Pixels of the mask are assigned to
// the nearest rest bone (as LabelParts does for triangles), so a section
// of an arm lying on the torso measures the arm only; each section (a line
// perpendicular to the current spine at t) keeps the run of the limb's
// pixels containing or nearest the spine point and contributes the run's
// midpoint; omega is the least-squares fit of the spine to the midpoints
// (linear in omega for fixed parameters, which are re-assigned by closest
// point), repeated options.iterations times. Not measurable (too short, too
// few sections, a bend beyond max_abs_w2): straight omega and a reason.
// Error only for invalid options or an invalid character.
absl::StatusOr<std::array<LimbFit, kNumLimbs>> FitLimbOmega(const Character& character,
                                                            const LimbFitOptions& options = {});

// --- omega over a sequence ----------------------------------------------------

// Keyframed omega per limb: frame -> omega. Between keys linear, before the
// first and after the last key held; a limb without keys uses `base`.
struct LimbOmegaKeys {
  std::array<std::map<int, Omega>, kNumLimbs> keys;

  // Errors name the limb and frame: negative frames, non-finite omega.
  absl::Status Validate() const;
  Omega At(int limb, double frame, const Omega& base) const;
  LimbOmegas At(double frame, const LimbOmegas& base) const;
};

// --- widths ---------------------------------------------------------------------

// The mask's width (px) perpendicular to `spine` at each t (#T): along the
// normal through B(t), the run of foreground pixels (> 127) containing B(t),
// or the nearest run within max_reach px; NaN where there is none. Sampled
// every 0.25 px, each run end refined on the bilinear mask to 0.5.
Eigen::VectorXd MaskWidthProfile(const cv::Mat& mask, const QuadBezier& spine, const Eigen::VectorXd& t,
                                 double max_reach);

// The same on a triangle mesh (V: #V by 2, F: #F by 3), restricted to the
// triangles with part(f) == part (part: #F, e.g. CharacterDeformer::parts()):
// the union of those triangles along the normal line, the interval
// containing (or nearest) B(t) within max_reach. Works on deformed meshes
// (overlapping triangles are merged). NaN where the line misses them.
Eigen::VectorXd MeshWidthProfile(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::VectorXi& part,
                                 int part_id, const QuadBezier& spine, const Eigen::VectorXd& t, double max_reach);

}  // namespace toonstyle::deform
