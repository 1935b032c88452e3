// Bone vectors, lengths and the bone-length projection (bones.h).
#include "core/skeleton/bones.h"

#include <algorithm>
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
  Eigen::MatrixXd bones = BoneVectors(postures);
  for (Eigen::Index f = 0; f < bones.rows(); ++f) {
    for (int j = 1; j < kNumJoints; ++j) {
      const double len = std::hypot(bones(f, 2 * j), bones(f, 2 * j + 1));
      if (len > max_length.bone_length[j]) {
        const double s = max_length.bone_length[j] / len;
        bones(f, 2 * j) *= s;
        bones(f, 2 * j + 1) *= s;
      }
    }
  }
  return PosturesFromBones(bones);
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

double StandingHeight(const BodyProportion& p) {
  const auto& b = p.bone_length;
  return 0.5 * (b[Index(Joint::kRKnee)] + b[Index(Joint::kLKnee)] +
                b[Index(Joint::kRAnkle)] + b[Index(Joint::kLAnkle)]) +
         b[Index(Joint::kSpine)] + b[Index(Joint::kThorax)] +
         b[Index(Joint::kNeck)] + b[Index(Joint::kHead)];
}

}  // namespace toonstyle
