// CharacterDeformer (deformer.h).
#include "core/deform/deformer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace toonstyle::deform {

std::array<int, kNumBodyParts> RestDepthOrder() {
  std::array<int, kNumBodyParts> rank{};
  const BodyPart back_to_front[] = {BodyPart::kLShin,     BodyPart::kLThigh,    BodyPart::kRShin,
                                    BodyPart::kRThigh,    BodyPart::kTorso,     BodyPart::kHead,
                                    BodyPart::kLUpperArm, BodyPart::kLForearm,  BodyPart::kRUpperArm,
                                    BodyPart::kRForearm};
  for (int i = 0; i < kNumBodyParts; ++i) rank[static_cast<int>(back_to_front[i])] = i;
  return rank;
}

absl::StatusOr<CharacterDeformer> CharacterDeformer::Create(const Character& character,
                                                            const DeformerOptions& options) {
  if (absl::Status s = ValidateCharacter(character); !s.ok()) return s;
  CharacterDeformer d;
  d.character_ = character;
  absl::StatusOr<Mesh> mesh = MeshFromMask(character.mask, options.mesh);
  if (!mesh.ok()) return absl::Status(mesh.status().code(), absl::StrCat(character.name, ": mesh: ", mesh.status().message()));
  d.mesh_ = *std::move(mesh);
  d.parts_ = LabelParts(d.mesh_.V, d.mesh_.F, character.rest);

  // Which piece each key point lands in (after snapping onto the mesh).
  std::vector<MeshPoint> kp;
  std::vector<int> snapped;
  if (absl::Status s = EmbedPoints(d.mesh_.V, d.mesh_.F, character.rest, options.arap.snap_distance, &kp, &snapped);
      !s.ok())
    return absl::InvalidArgumentError(absl::StrCat(character.name, ": key points: ", s.message()));
  const int pieces = d.mesh_.piece.size() > 0 ? d.mesh_.piece.maxCoeff() + 1 : 1;
  std::vector<std::vector<int>> kp_in(static_cast<size_t>(pieces));
  for (int j = 0; j < kNumJoints; ++j) {
    const int p = d.mesh_.piece.size() > 0 ? d.mesh_.piece(kp[j].triangle) : 0;
    kp_in[p].push_back(j);
  }
  // Anchors for pieces held by fewer than two key points.
  std::vector<Eigen::Vector2d> anchors;
  for (int p = 0; p < pieces; ++p) {
    if (kp_in[p].size() >= 2) continue;
    std::vector<int> verts;
    for (Eigen::Index f = 0; f < d.mesh_.F.rows(); ++f) {
      if (d.mesh_.piece(f) != p) continue;
      for (int m = 0; m < 3; ++m) verts.push_back(d.mesh_.F(f, m));
    }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    if (verts.empty()) continue;
    auto farthest_from = [&](const Eigen::Vector2d& x) {
      int best = verts[0];
      for (int v : verts) {
        if ((d.mesh_.V.row(v).transpose() - x).norm() > (d.mesh_.V.row(best).transpose() - x).norm()) best = v;
      }
      return Eigen::Vector2d(d.mesh_.V.row(best).transpose());
    };
    if (kp_in[p].size() == 1) {
      anchors.push_back(farthest_from(character.rest.row(kp_in[p][0]).transpose()));
    } else {
      const Eigen::Vector2d a = farthest_from(d.mesh_.V.row(verts[0]).transpose());
      anchors.push_back(a);
      anchors.push_back(farthest_from(a));
    }
  }
  d.anchor_rest_.resize(static_cast<Eigen::Index>(anchors.size()), 2);
  for (size_t i = 0; i < anchors.size(); ++i) {
    d.anchor_rest_.row(static_cast<Eigen::Index>(i)) = anchors[i].transpose();
    int best = 0;
    for (int j = 1; j < kNumJoints; ++j) {
      if ((character.rest.row(j).transpose() - anchors[i]).norm() <
          (character.rest.row(best).transpose() - anchors[i]).norm())
        best = j;
    }
    d.anchor_follow_.push_back(best);
  }
  if (options.subkeys.enabled) {
    absl::StatusOr<SubkeyRig> rig = MakeSubkeyRig(character, d.mesh_.V, options.subkeys);
    if (!rig.ok()) return absl::Status(rig.status().code(), absl::StrCat(character.name, ": ", rig.status().message()));
    d.subkeys_ = *std::move(rig);
  } else {
    d.subkeys_.rest_keypoints = character.rest;
  }
  const Eigen::Index na = static_cast<Eigen::Index>(anchors.size()), ns = d.num_subkeys();
  Eigen::MatrixXd handles(kNumJoints + na + ns, 2);
  handles.topRows(kNumJoints) = character.rest;
  if (na > 0) handles.middleRows(kNumJoints, na) = d.anchor_rest_;
  if (ns > 0) handles.bottomRows(ns) = d.subkeys_.RestPositions();
  if (absl::Status s = ArapPrecompute(d.mesh_.V, d.mesh_.F, handles, options.arap, &d.arap_); !s.ok())
    return absl::Status(s.code(), absl::StrCat(character.name, ": ", s.message()));
  return d;
}

absl::Status CharacterDeformer::Deform(const Eigen::MatrixXd& keypoints, Eigen::MatrixXd* vertices,
                                       ArapSolveInfo* info) const {
  return Deform(keypoints, subkeys_.omega, vertices, info);
}

absl::Status CharacterDeformer::Deform(const Eigen::MatrixXd& keypoints, const LimbOmegas& omega,
                                       Eigen::MatrixXd* vertices, ArapSolveInfo* info) const {
  if (keypoints.rows() != kNumJoints || keypoints.cols() != 2)
    return absl::InvalidArgumentError(
        absl::StrCat("key points must be 17 by 2, got ", keypoints.rows(), " by ", keypoints.cols()));
  Eigen::MatrixXd subkey_targets(0, 2);
  if (num_subkeys() > 0) {
    if (absl::Status s = SubkeyTargets(subkeys_, keypoints, omega, &subkey_targets); !s.ok()) return s;
  }
  return DeformWithSubkeys(keypoints, subkey_targets, vertices, info);
}

absl::Status CharacterDeformer::DeformWithSubkeys(const Eigen::MatrixXd& keypoints,
                                                  const Eigen::MatrixXd& subkey_targets, Eigen::MatrixXd* vertices,
                                                  ArapSolveInfo* info) const {
  if (keypoints.rows() != kNumJoints || keypoints.cols() != 2)
    return absl::InvalidArgumentError(
        absl::StrCat("key points must be 17 by 2, got ", keypoints.rows(), " by ", keypoints.cols()));
  const Eigen::Index na = anchor_rest_.rows(), ns = num_subkeys();
  if (subkey_targets.rows() != ns || (ns > 0 && subkey_targets.cols() != 2))
    return absl::InvalidArgumentError(absl::StrCat("subkey targets must be ", ns, " by 2, got ",
                                                   subkey_targets.rows(), " by ", subkey_targets.cols()));
  Eigen::MatrixXd targets(kNumJoints + na + ns, 2);
  targets.topRows(kNumJoints) = keypoints;
  for (Eigen::Index a = 0; a < na; ++a) {
    const int j = anchor_follow_[a];
    targets.row(kNumJoints + a) = anchor_rest_.row(a) + keypoints.row(j) - character_.rest.row(j);
  }
  if (ns > 0) targets.bottomRows(ns) = subkey_targets;
  return ArapSolve(arap_, targets, vertices, info);
}

Eigen::VectorXd LimbWidthChange(const CharacterDeformer& deformer, const Eigen::MatrixXd& keypoints,
                                const LimbOmegas& omega, const Eigen::MatrixXd& vertices, const Eigen::VectorXd& t) {
  Eigen::VectorXd out = Eigen::VectorXd::Constant(kNumLimbs, std::numeric_limits<double>::quiet_NaN());
  const Mesh& m = deformer.mesh();
  const Eigen::MatrixXd& rest = deformer.character().rest;
  for (int l = 0; l < kNumLimbs; ++l) {
    const QuadBezier rs = LimbSpine(rest, l, deformer.subkeys().omega[l]);
    const QuadBezier ds = LimbSpine(keypoints, l, omega[l]);
    // A section looks as far as the bone is long: limbs are narrower than that.
    const double reach_rest = (rs.p2 - rs.p0).norm(), reach = (ds.p2 - ds.p0).norm();
    const int part = static_cast<int>(kLimbParts[l]);
    const Eigen::VectorXd wr = MeshWidthProfile(m.V, m.F, deformer.parts(), part, rs, t, reach_rest);
    const Eigen::VectorXd wd = MeshWidthProfile(vertices, m.F, deformer.parts(), part, ds, t, reach);
    double sum = 0;
    int n = 0;
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      if (std::isfinite(wr(i)) && std::isfinite(wd(i)) && wr(i) > 0 && wd(i) > 0) {
        sum += std::abs(std::log(wd(i) / wr(i)));
        ++n;
      }
    }
    if (n > 0) out(l) = sum / n;
  }
  return out;
}

std::vector<int> CharacterDeformer::DrawOrder(const std::array<int, kNumBodyParts>& rank) const {
  std::vector<int> order(static_cast<size_t>(mesh_.F.rows()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return rank[parts_(a)] < rank[parts_(b)]; });
  return order;
}

}  // namespace toonstyle::deform
