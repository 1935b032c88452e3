// Subkey points (subkeys.h).
#include "core/deform/subkeys.h"

#include <cmath>
#include <complex>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::deform {
namespace {

using Complex = std::complex<double>;

Complex C(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
Eigen::Vector2d V2(const Complex& z) { return {z.real(), z.imag()}; }

// Limb l's bone (P0, P2) in a pose as complex numbers.
void Bone(const Eigen::MatrixXd& kp, int limb, Complex* p0, Complex* p2) {
  const int j = kLimbJoints[limb];
  *p0 = Complex(kp(kJointParents[j], 0), kp(kJointParents[j], 1));
  *p2 = Complex(kp(j, 0), kp(j, 1));
}

absl::Status CheckPose(const Eigen::MatrixXd& kp) {
  if (kp.rows() != kNumJoints || kp.cols() != 2)
    return absl::InvalidArgumentError(
        absl::StrCat("subkeys: key points must be 17 by 2, got ", kp.rows(), " by ", kp.cols()));
  for (int j = 0; j < kNumJoints; ++j) {
    if (!kp.row(j).allFinite()) return absl::InvalidArgumentError(absl::StrCat("subkeys: key point ", std::string(kJointNames[j]), " is not finite"));
  }
  for (int l = 0; l < kNumLimbs; ++l) {
    Complex p0, p2;
    Bone(kp, l, &p0, &p2);
    if (std::abs(p2 - p0) < 1e-9)
      return absl::InvalidArgumentError(absl::StrCat("subkeys: limb bone ", LimbName(l), " has zero length"));
  }
  return absl::OkStatus();
}

// Eq. 12-14 for every subkey: the spine points at params `t_from` of pose
// `from` (omega_from) carried by each bone's similarity to pose `to`, then
// projected onto `to`'s spines (omega_to). The target adds the rest offset
// carried by the rest -> `to` similarity.
void Carry(const SubkeyRig& rig, const Eigen::MatrixXd& from, const LimbOmegas& omega_from,
           const Eigen::VectorXd& t_from, const Eigen::MatrixXd& to, const LimbOmegas& omega_to,
           Eigen::MatrixXd* targets, Eigen::VectorXd* t_to) {
  const Eigen::Index n = static_cast<Eigen::Index>(rig.points.size());
  targets->resize(n, 2);
  t_to->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const SubkeyPoint& s = rig.points[static_cast<size_t>(i)];
    Complex a0, a2, b0, b2, r0, r2;
    Bone(from, s.limb, &a0, &a2);
    Bone(to, s.limb, &b0, &b2);
    Bone(rig.rest_keypoints, s.limb, &r0, &r2);
    const QuadBezier spine_from = SpineOf(V2(a0), V2(a2), omega_from[s.limb]);
    const QuadBezier spine_to = SpineOf(V2(b0), V2(b2), omega_to[s.limb]);
    const Complex carried = b0 + (b2 - b0) / (a2 - a0) * (C(spine_from.At(t_from(i))) - a0);  // Eq. 12
    const double t = ClosestParameter(spine_to, V2(carried));                                 // Eq. 13-14
    (*t_to)(i) = t;
    const Complex offset = (b2 - b0) / (r2 - r0) * C(s.offset);
    targets->row(i) = (spine_to.At(t) + V2(offset)).transpose();
  }
}

}  // namespace

bool SubkeyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (points_per_bone < 1 || points_per_bone > 32) return fail("subkeys.points_per_bone must be in [1, 32]");
  if (!(max_vertex_distance > 0)) return fail("subkeys.max_vertex_distance must be positive");
  for (int l = 0; l < kNumLimbs; ++l) {
    if (omega_override[l] && (!std::isfinite(omega_override[l]->w1) || !std::isfinite(omega_override[l]->w2)))
      return fail(absl::StrCat("subkeys.omega_override of limb ", LimbName(l), " is not finite"));
  }
  std::string e;
  if (!fit.IsValid(&e)) return fail(absl::StrCat("subkeys.fit: ", e));
  return true;
}

Eigen::MatrixXd SubkeyRig::RestPositions() const {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(points.size()), 2);
  for (size_t i = 0; i < points.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = points[i].rest.transpose();
  return out;
}

absl::StatusOr<SubkeyRig> MakeSubkeyRig(const Character& character, const Eigen::MatrixXd& V,
                                        const SubkeyOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) return absl::InvalidArgumentError(err);
  if (V.rows() == 0 || V.cols() != 2)
    return absl::InvalidArgumentError(absl::StrCat("subkeys: mesh vertices must be #V by 2, got ", V.rows(), " by ", V.cols()));
  absl::StatusOr<std::array<LimbFit, kNumLimbs>> fits = FitLimbOmega(character, options.fit);
  if (!fits.ok()) return fits.status();
  SubkeyRig rig;
  rig.rest_keypoints = character.rest;
  rig.fits = *fits;
  for (int l = 0; l < kNumLimbs; ++l) {
    if (options.omega_override[l]) {
      rig.omega[l] = *options.omega_override[l];
      rig.fits[l].measured = false;
      rig.fits[l].reason = "overridden by the caller";
    } else {
      rig.omega[l] = rig.fits[l].omega;
    }
  }
  const int n = options.points_per_bone;
  for (int l = 0; l < kNumLimbs; ++l) {
    const QuadBezier spine = LimbSpine(character.rest, l, rig.omega[l]);
    int last_vertex = -1;
    for (int i = 1; i <= n; ++i) {
      SubkeyPoint s;
      s.limb = l;
      s.t_nominal = static_cast<double>(i) / (n + 1);  // Eq. 11
      const Eigen::Vector2d x = spine.At(s.t_nominal);
      Eigen::Index v = 0;
      const double d = std::sqrt((V.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&v));
      if (d > options.max_vertex_distance) {
        rig.skipped.push_back(absl::StrFormat("%s t=%.3f: nearest vertex %.1f px from the spine (max %.1f)",
                                              LimbName(l), s.t_nominal, d,
                                              options.max_vertex_distance));
        continue;
      }
      if (static_cast<int>(v) == last_vertex) {
        rig.skipped.push_back(absl::StrFormat("%s t=%.3f: same vertex as the previous subkey",
                                              LimbName(l), s.t_nominal));
        continue;
      }
      last_vertex = static_cast<int>(v);
      s.vertex = static_cast<int>(v);
      s.rest = V.row(v).transpose();
      s.t_rest = ClosestParameter(spine, s.rest);
      s.offset = s.rest - spine.At(s.t_rest);
      rig.points.push_back(s);
    }
  }
  return rig;
}

absl::Status SubkeyTargets(const SubkeyRig& rig, const Eigen::MatrixXd& keypoints, const LimbOmegas& omega,
                           Eigen::MatrixXd* targets, Eigen::VectorXd* params) {
  if (absl::Status s = CheckPose(keypoints); !s.ok()) return s;
  Eigen::VectorXd t_rest(static_cast<Eigen::Index>(rig.points.size())), t;
  for (size_t i = 0; i < rig.points.size(); ++i) t_rest(static_cast<Eigen::Index>(i)) = rig.points[i].t_rest;
  Carry(rig, rig.rest_keypoints, rig.omega, t_rest, keypoints, omega, targets, &t);
  if (params != nullptr) *params = t;
  return absl::OkStatus();
}

SubkeyTracker::SubkeyTracker(SubkeyRig rig) : rig_(std::move(rig)) { Reset(); }

void SubkeyTracker::Reset() {
  prev_keypoints_ = rig_.rest_keypoints;
  prev_omega_ = rig_.omega;
  params_.resize(static_cast<Eigen::Index>(rig_.points.size()));
  for (size_t i = 0; i < rig_.points.size(); ++i) params_(static_cast<Eigen::Index>(i)) = rig_.points[i].t_rest;
}

absl::Status SubkeyTracker::Update(const Eigen::MatrixXd& keypoints, const LimbOmegas& omega,
                                   Eigen::MatrixXd* targets) {
  if (absl::Status s = CheckPose(keypoints); !s.ok()) return s;
  Eigen::VectorXd t;
  Carry(rig_, prev_keypoints_, prev_omega_, params_, keypoints, omega, targets, &t);
  prev_keypoints_ = keypoints;
  prev_omega_ = omega;
  params_ = t;
  return absl::OkStatus();
}

}  // namespace toonstyle::deform
