// Bone vectors, lengths and the bone-length projection (bones.h).
#include "core/skeleton/bones.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace toonstyle {

Eigen::MatrixXd BoneLengths(const Eigen::MatrixXd& postures) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(postures.rows(), kNumJoints);
  for (Eigen::Index f = 0; f < postures.rows(); ++f) {
    for (int j = 1; j < kNumJoints; ++j) {
      const int p = kJointParents[j];
      out(f, j) = std::hypot(postures(f, 2 * j) - postures(f, 2 * p),
                             postures(f, 2 * j + 1) - postures(f, 2 * p + 1));
    }
  }
  return out;
}

Eigen::MatrixXd BoneVectors(const Eigen::MatrixXd& postures) {
  Eigen::MatrixXd out = postures;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kJointParents[j];
    out.col(2 * j) -= postures.col(2 * p);
    out.col(2 * j + 1) -= postures.col(2 * p + 1);
  }
  return out;
}

Eigen::MatrixXd PosturesFromBones(const Eigen::MatrixXd& bones) {
  Eigen::MatrixXd out = bones;
  // Parents precede children (joints.h): one pass adds each parent's final
  // position.
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kJointParents[j];
    out.col(2 * j) += out.col(2 * p);
    out.col(2 * j + 1) += out.col(2 * p + 1);
  }
  return out;
}

Eigen::MatrixXd ClampBoneLengths(const Eigen::MatrixXd& postures,
                                 const BodyProportion& max_length) {
  // Each joint moves by its parent's shift plus the change of its own bone,
  // added to the input only where non-zero: summing bone vectors back would
  // round every coordinate, so a posture within the limits would not come
  // back bit-identical (nor would the joints outside a shortened subtree).
  Eigen::MatrixXd out = postures;
  const double nan = std::nan("");
  for (Eigen::Index f = 0; f < postures.rows(); ++f) {
    std::array<double, kFeatureDim> shift{};
    for (int j = 1; j < kNumJoints; ++j) {
      const int p = kJointParents[j];
      const double dx = postures(f, 2 * j) - postures(f, 2 * p);
      const double dy = postures(f, 2 * j + 1) - postures(f, 2 * p + 1);
      const double len = std::hypot(dx, dy);
      double sx = shift[2 * p], sy = shift[2 * p + 1];
      if (std::isnan(len)) {
        sx = sy = nan;  // a missing point takes its subtree with it
      } else if (len > max_length.bone_length[j]) {
        const double s = max_length.bone_length[j] / len;
        sx += (s - 1) * dx;
        sy += (s - 1) * dy;
      }
      shift[2 * j] = sx;
      shift[2 * j + 1] = sy;
      if (sx != 0 || sy != 0) {
        out(f, 2 * j) += sx;
        out(f, 2 * j + 1) += sy;
      }
    }
  }
  return out;
}

Eigen::VectorXd MaxBoneStretch(const Eigen::MatrixXd& postures,
                               const BodyProportion& reference) {
  const Eigen::MatrixXd len = BoneLengths(postures);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(postures.rows());
  for (Eigen::Index f = 0; f < len.rows(); ++f) {
    for (int j = 1; j < kNumJoints; ++j) {
      out(f) = std::max(out(f), len(f, j) / reference.bone_length[j]);
    }
  }
  return out;
}

int ReferenceBone(int b) {
  const int spine = Index(Joint::kSpine);
  if (b <= 0 || b == spine) return -1;
  const int parent = kJointParents[b];
  return parent == 0 ? spine : parent;
}

Eigen::MatrixXd JointAngles(const Eigen::MatrixXd& postures) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(postures.rows(), kNumJoints);
  auto angle = [&](Eigen::Index f, int b) {
    const int p = kJointParents[b];
    const double dx = postures(f, 2 * b) - postures(f, 2 * p);
    const double dy = postures(f, 2 * b + 1) - postures(f, 2 * p + 1);
    return dx == 0 && dy == 0 ? 0.0 : std::atan2(dy, dx);
  };
  for (Eigen::Index f = 0; f < postures.rows(); ++f) {
    for (int b = 1; b < kNumJoints; ++b) {
      const int r = ReferenceBone(b);
      const double a = r < 0 ? angle(f, b) : angle(f, b) - angle(f, r);
      out(f, b) = std::remainder(a, 2 * M_PI);
      if (out(f, b) <= -M_PI) out(f, b) += 2 * M_PI;
    }
  }
  return out;
}

Eigen::MatrixXd PosturesFromJointAngles(const Eigen::MatrixXd& angles,
                                        const Eigen::MatrixXd& lengths) {
  const int spine = Index(Joint::kSpine);
  Eigen::MatrixXd bones = Eigen::MatrixXd::Zero(angles.rows(), kFeatureDim);
  std::array<double, kNumJoints> absolute{};
  for (Eigen::Index f = 0; f < angles.rows(); ++f) {
    // The spine first: the pelvis bones refer to it; every other reference
    // bone ends at a parent joint, which precedes its child (joints.h).
    absolute[spine] = angles(f, spine);
    for (int b = 1; b < kNumJoints; ++b) {
      if (b != spine) absolute[b] = absolute[ReferenceBone(b)] + angles(f, b);
    }
    for (int b = 1; b < kNumJoints; ++b) {
      bones(f, 2 * b) = lengths(f, b) * std::cos(absolute[b]);
      bones(f, 2 * b + 1) = lengths(f, b) * std::sin(absolute[b]);
    }
  }
  return PosturesFromBones(bones);
}

double StandingHeight(const BodyProportion& p) {
  const auto& b = p.bone_length;
  return 0.5 * (b[Index(Joint::kRKnee)] + b[Index(Joint::kLKnee)] +
                b[Index(Joint::kRAnkle)] + b[Index(Joint::kLAnkle)]) +
         b[Index(Joint::kSpine)] + b[Index(Joint::kThorax)] +
         b[Index(Joint::kNeck)] + b[Index(Joint::kHead)];
}

}  // namespace toonstyle
