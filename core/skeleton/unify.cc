// Unifier: Eq. (4) W_char = A S A^-1 and its inverse (see unify.h).
#include "core/skeleton/unify.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/skeleton/strings_internal.h"

namespace toonstyle {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A: bone vectors (root "bone" = root position) -> positions, 34 by 34.
Eigen::MatrixXd BonesToPositions() {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kFeatureDim, kFeatureDim);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int b = j; b >= 0; b = kJointParents[b]) {
      a(2 * j, 2 * b) = 1;
      a(2 * j + 1, 2 * b + 1) = 1;
    }
  }
  return a;
}

// A^-1: e_j = p_j - p_parent(j), e_0 = p_0.
Eigen::MatrixXd PositionsToBones() {
  Eigen::MatrixXd a_inv = Eigen::MatrixXd::Identity(kFeatureDim, kFeatureDim);
  for (int j = 1; j < kNumJoints; ++j) {
    a_inv(2 * j, 2 * kJointParents[j]) = -1;
    a_inv(2 * j + 1, 2 * kJointParents[j] + 1) = -1;
  }
  return a_inv;
}

// Row-wise tree walk q_j = q_parent + s_j (p_j - p_parent), q_0 = p_0.
// Parents precede children (joints.h), so one pass suffices; NaN stays in the
// subtree of the missing point.
Eigen::MatrixXd ScaleBones(const Eigen::MatrixXd& x,
                           const std::array<double, kNumJoints>& s) {
  Eigen::MatrixXd q(x.rows(), kFeatureDim);
  for (Eigen::Index f = 0; f < x.rows(); ++f) {
    q(f, 0) = x(f, 0);
    q(f, 1) = x(f, 1);
    for (int j = 1; j < kNumJoints; ++j) {
      const int p = kJointParents[j];
      for (int c = 0; c < 2; ++c) {
        q(f, 2 * j + c) =
            q(f, 2 * p + c) + s[j] * (x(f, 2 * j + c) - x(f, 2 * p + c));
      }
    }
  }
  return q;
}

absl::Status CheckTemplatePoints(const Eigen::MatrixXd& pts,
                                 const Eigen::MatrixXd& root) {
  if (pts.cols() != kFeatureDim) {
    return absl::InvalidArgumentError(
        absl::StrCat("template points must be #frames by ", kFeatureDim,
                     ", got ", pts.rows(), " by ", pts.cols()));
  }
  if (root.rows() != pts.rows() || root.cols() != 2) {
    return absl::InvalidArgumentError(absl::StrCat("root must be ", pts.rows(),
                                                   " by 2, got ", root.rows(),
                                                   " by ", root.cols()));
  }
  for (Eigen::Index f = 0; f < pts.rows(); ++f) {
    for (int c = 0; c < kFeatureDim; ++c) {
      if (std::isinf(pts(f, c))) {
        return absl::InvalidArgumentError(
            absl::StrCat("template points: frame ", f, ", joint ",
                         internal::JointName(c / 2), " is infinite"));
      }
    }
    if (std::isinf(root(f, 0)) || std::isinf(root(f, 1))) {
      return absl::InvalidArgumentError(
          absl::StrCat("root: frame ", f, " is infinite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Unifier> Unifier::Create(const BodyProportion& character,
                                        const BodyProportion& templ) {
  if (auto s = ValidateProportion(character); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("character proportion: ", s.message()));
  }
  if (auto s = ValidateProportion(templ); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("template proportion: ", s.message()));
  }
  Unifier u;
  u.character_ = character;
  u.templ_ = templ;
  u.scale_[0] = 1;
  Eigen::VectorXd s(kFeatureDim), s_inv(kFeatureDim);
  s.head<2>().setOnes();
  for (int j = 1; j < kNumJoints; ++j) {
    u.scale_[j] = templ.bone_length[j] / character.bone_length[j];
    if (!std::isfinite(u.scale_[j]) || u.scale_[j] <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("bone ", internal::JointName(j),
                       ": length ratio template/character is not "
                       "a finite positive number"));
    }
    s(2 * j) = s(2 * j + 1) = u.scale_[j];
  }
  s_inv = s.cwiseInverse();
  const Eigen::MatrixXd a = BonesToPositions(), a_inv = PositionsToBones();
  u.w_ = a * s.asDiagonal() * a_inv;
  u.w_inv_ = a * s_inv.asDiagonal() * a_inv;
  return u;
}

Eigen::MatrixXd Unifier::Apply(const Eigen::MatrixXd& postures) const {
  return ScaleBones(postures, scale_);
}

Eigen::MatrixXd Unifier::ApplyInverse(
    const Eigen::MatrixXd& template_postures) const {
  std::array<double, kNumJoints> inv;
  for (int j = 0; j < kNumJoints; ++j) inv[j] = 1.0 / scale_[j];
  return ScaleBones(template_postures, inv);
}

absl::StatusOr<UnifiedSequence> Unifier::ToTemplate(
    const SkeletonSequence& seq) const {
  if (auto s = ValidateSequence(seq); !s.ok()) return s;
  if (seq.space == CoordinateSpace::kTemplate) {
    return absl::InvalidArgumentError("sequence is already in template space");
  }
  const int n = seq.num_frames();
  const double flip = seq.space == CoordinateSpace::kImage ? -1.0 : 1.0;
  UnifiedSequence out;
  out.original_space = seq.space;
  out.original_unit = seq.unit;
  out.image_width = seq.image_width;
  out.image_height = seq.image_height;
  out.root = seq.points.leftCols<2>();
  Eigen::MatrixXd rel(n, kFeatureDim);
  for (int f = 0; f < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      // A NaN root makes the whole row NaN: no frame of reference.
      rel(f, 2 * j) = seq.points(f, 2 * j) - out.root(f, 0);
      rel(f, 2 * j + 1) = flip * (seq.points(f, 2 * j + 1) - out.root(f, 1));
    }
  }
  SkeletonSequence& t = out.templ;
  t.character = seq.character;
  t.motion_class = seq.motion_class;
  t.fps = seq.fps;
  t.space = CoordinateSpace::kTemplate;
  t.unit = "template";
  t.points = Apply(rel);
  t.confidence = seq.confidence;
  for (int f = 0; f < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(t.points(f, 2 * j)) ||
          std::isnan(t.points(f, 2 * j + 1))) {
        t.points(f, 2 * j) = t.points(f, 2 * j + 1) = kNaN;
        t.confidence(f, j) = 0;
      }
    }
  }
  return out;
}

absl::StatusOr<SkeletonSequence> Unifier::FromTemplatePoints(
    const Eigen::MatrixXd& template_points, const Eigen::MatrixXd& root,
    CoordinateSpace space) const {
  if (space == CoordinateSpace::kTemplate) {
    return absl::InvalidArgumentError(
        "FromTemplatePoints: target space must be world or image");
  }
  if (auto s = CheckTemplatePoints(template_points, root); !s.ok()) return s;
  const double flip = space == CoordinateSpace::kImage ? -1.0 : 1.0;
  const Eigen::MatrixXd rel = ApplyInverse(template_points);
  SkeletonSequence out;
  out.space = space;
  out.Resize(static_cast<int>(rel.rows()));
  for (Eigen::Index f = 0; f < rel.rows(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double x = rel(f, 2 * j) + root(f, 0);
      const double y = flip * rel(f, 2 * j + 1) + root(f, 1);
      if (std::isnan(x) || std::isnan(y)) continue;  // stays missing
      out.points(f, 2 * j) = x;
      out.points(f, 2 * j + 1) = y;
      out.confidence(f, j) = 1;
    }
  }
  return out;
}

absl::StatusOr<SkeletonSequence> Unifier::FromTemplate(
    const UnifiedSequence& unified) const {
  const SkeletonSequence& t = unified.templ;
  if (t.space != CoordinateSpace::kTemplate) {
    return absl::InvalidArgumentError(
        "FromTemplate: templ must be in template space");
  }
  if (auto s = ValidateSequence(t); !s.ok()) return s;
  absl::StatusOr<SkeletonSequence> out =
      FromTemplatePoints(t.points, unified.root, unified.original_space);
  if (!out.ok()) return out.status();
  out->character = t.character;
  out->motion_class = t.motion_class;
  out->fps = t.fps;
  out->unit = unified.original_unit;
  out->image_width = unified.image_width;
  out->image_height = unified.image_height;
  for (int f = 0; f < out->num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      // Keep the source confidence where the point survived the round trip.
      if (out->confidence(f, j) > 0) out->confidence(f, j) = t.confidence(f, j);
    }
  }
  return out;
}

}  // namespace toonstyle
