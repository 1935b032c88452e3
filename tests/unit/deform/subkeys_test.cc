// Subkey points (core/deform/subkeys.h) and the deformer with subkey
// handles: a limb moved by a similarity carries its subkeys onto the moved
// spine, the frame-to-frame tracker agrees with the stateless update while
// omega is fixed, and on the real AnimatedDrawings characters (../shared,
// read in place) the deformed limbs keep their drawn width.
#include "core/deform/subkeys.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "core/deform/deformer.h"
#include "core/deform/mesh.h"
#include "core/deform/retarget.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"
#include "tests/support/shared_data.h"
#include "tests/unit/deform/limb_figure.h"

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;

constexpr double kExactTol = 1e-9;      // px, on a ~400 px figure
constexpr double kRigidMeshTol = 1e-4;  // px, soft ARAP handles
// Mean |log(w / w_rest)| over limbs and frames allowed with subkeys on the
// real characters doing jumping jacks (measured 0.006 - 0.144: char1's
// thick, short upper arms stretch where they meet the shoulders), and the
// share of key points alone's width change subkeys may keep at most
// (measured 0.19 - 0.91).
constexpr double kWidthChangeBound = 0.2;
constexpr double kSubkeyGainAtLeast = 0.95;

LimbOmegas BentOmegas() {
  LimbOmegas w = StraightOmegas();
  w[1] = {0.5, 0.2};
  w[6] = {0.42, -0.15};
  return w;
}

SubkeyOptions On(int n = 3) {
  SubkeyOptions o;
  o.enabled = true;
  o.points_per_bone = n;
  return o;
}

Eigen::Matrix2d Rot(double a) {
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

TEST(Subkeys, RigStartsAtMeshVerticesNearTheRestSpine) {
  const Character c = testing::DrawFigure(BentOmegas());
  absl::StatusOr<Mesh> mesh = MeshFromMask(c.mask, {});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  absl::StatusOr<SubkeyRig> rig = MakeSubkeyRig(c, mesh->V, On(4));
  ASSERT_TRUE(rig.ok()) << rig.status();
  EXPECT_EQ(rig->points.size(), static_cast<size_t>(4 * kNumLimbs)) << (rig->skipped.empty() ? "" : rig->skipped[0]);
  for (const SubkeyPoint& s : rig->points) {
    ASSERT_GE(s.vertex, 0);
    EXPECT_EQ(s.rest, Eigen::Vector2d(mesh->V.row(s.vertex).transpose()));  // nearest-vertex start
    const QuadBezier spine = LimbSpine(c.rest, s.limb, rig->omega[s.limb]);
    EXPECT_LT((s.rest - spine.At(s.t_nominal)).norm(), mesh->V.rows() > 0 ? 12.0 : 0.0);
    EXPECT_LT((spine.At(s.t_rest) + s.offset - s.rest).norm(), kExactTol);
  }
  // The fitted omega of the bent forearm is used (not straight).
  EXPECT_NEAR(rig->omega[1].w2, 0.2, 0.02);
  SubkeyOptions bad = On();
  bad.points_per_bone = 0;
  EXPECT_THAT(std::string(MakeSubkeyRig(c, mesh->V, bad).status().message()), HasSubstr("points_per_bone"));
  SubkeyOptions over = On();
  over.omega_override[2] = Omega{0.5, 0.3};
  absl::StatusOr<SubkeyRig> r2 = MakeSubkeyRig(c, mesh->V, over);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->omega[2].w2, 0.3);
  EXPECT_THAT(r2->fits[2].reason, HasSubstr("overridden"));
}

TEST(Subkeys, ARigidlyMovedLimbLandsOnTheMovedSpine) {
  const Character c = testing::DrawFigure(BentOmegas());
  absl::StatusOr<Mesh> mesh = MeshFromMask(c.mask, {});
  ASSERT_TRUE(mesh.ok());
  absl::StatusOr<SubkeyRig> rig = MakeSubkeyRig(c, mesh->V, On());
  ASSERT_TRUE(rig.ok()) << rig.status();
  const Eigen::MatrixXd rest = rig->RestPositions();
  Eigen::MatrixXd targets;
  ASSERT_TRUE(SubkeyTargets(*rig, c.rest, rig->omega, &targets).ok());
  EXPECT_LT((targets - rest).cwiseAbs().maxCoeff(), kExactTol);  // the rest pose: the rest handles
  // The whole figure by a similarity.
  const Eigen::Matrix2d m = 1.3 * Rot(0.6);
  const Eigen::RowVector2d t(40, -25);
  ASSERT_TRUE(SubkeyTargets(*rig, (c.rest * m.transpose()).rowwise() + t, rig->omega, &targets).ok());
  EXPECT_LT((targets - ((rest * m.transpose()).rowwise() + t)).cwiseAbs().maxCoeff(), kExactTol);
  // The left forearm swung about the elbow (its wrist only moves).
  Eigen::MatrixXd pose = c.rest;
  const int elbow = Index(Joint::kLElbow), wrist = Index(Joint::kLWrist);
  const Eigen::Matrix2d r = Rot(-1.1);
  const Eigen::Vector2d e = c.rest.row(elbow).transpose();
  pose.row(wrist) = (e + r * (c.rest.row(wrist).transpose() - e)).transpose();
  Eigen::VectorXd params;
  ASSERT_TRUE(SubkeyTargets(*rig, pose, rig->omega, &targets, &params).ok());
  const QuadBezier moved = LimbSpine(pose, 1, rig->omega[1]);
  for (size_t i = 0; i < rig->points.size(); ++i) {
    const SubkeyPoint& s = rig->points[i];
    const Eigen::Vector2d got = targets.row(static_cast<Eigen::Index>(i)).transpose();
    if (s.limb == 1) {
      double d = 0;
      ClosestParameter(moved, got - r * s.offset, &d);
      EXPECT_LT(d, kExactTol) << "subkey " << i << " is off the moved spine";
      EXPECT_NEAR(params(static_cast<Eigen::Index>(i)), s.t_rest, kExactTol);
      EXPECT_LT((got - (e + r * (s.rest - e))).norm(), kExactTol);
    } else {
      EXPECT_LT((got - s.rest).norm(), kExactTol) << "limb " << LimbName(s.limb) << " did not move";
    }
  }
  Eigen::MatrixXd bad = pose;
  bad.row(wrist) = bad.row(elbow);
  EXPECT_THAT(std::string(SubkeyTargets(*rig, bad, rig->omega, &targets).message()), HasSubstr("l_wrist"));
}

// A seeded random walk of the limbs: the tracker (frame f from f-1) and the
// stateless update (from the rest pose) agree while omega is fixed; with
// keyed omega both keep every subkey on its frame's spine.
TEST(SubkeyTracker, AgreesWithTheStatelessUpdateAndFollowsKeyedOmega) {
  const Character c = testing::DrawFigure(BentOmegas());
  absl::StatusOr<Mesh> mesh = MeshFromMask(c.mask, {});
  ASSERT_TRUE(mesh.ok());
  absl::StatusOr<SubkeyRig> rig = MakeSubkeyRig(c, mesh->V, On());
  ASSERT_TRUE(rig.ok());
  std::mt19937 rng(8);
  std::normal_distribution<double> step(0, 4);
  std::vector<Eigen::MatrixXd> poses;
  Eigen::MatrixXd pose = c.rest;
  for (int f = 0; f < 60; ++f) {
    for (int j = 0; j < kNumJoints; ++j) pose.row(j) += Eigen::RowVector2d(step(rng), step(rng));
    poses.push_back(pose);
  }
  SubkeyTracker tracker(*rig);
  for (const Eigen::MatrixXd& p : poses) {
    Eigen::MatrixXd a, b;
    ASSERT_TRUE(tracker.Update(p, rig->omega, &a).ok());
    ASSERT_TRUE(SubkeyTargets(*rig, p, rig->omega, &b).ok());
    ASSERT_LT((a - b).cwiseAbs().maxCoeff(), kExactTol);
  }
  LimbOmegaKeys keys;
  keys.keys[1][0] = rig->omega[1];
  keys.keys[1][59] = Omega{0.35, -0.25};
  tracker.Reset();
  double moved_param = 0;
  for (int f = 0; f < 60; ++f) {
    const LimbOmegas w = keys.At(f, rig->omega);
    Eigen::MatrixXd a, b;
    Eigen::VectorXd pb;
    ASSERT_TRUE(tracker.Update(poses[f], w, &a).ok());
    ASSERT_TRUE(SubkeyTargets(*rig, poses[f], w, &b, &pb).ok());
    for (size_t i = 0; i < rig->points.size(); ++i) {
      const SubkeyPoint& s = rig->points[i];
      const QuadBezier spine = LimbSpine(poses[f], s.limb, w[s.limb]);
      const Eigen::Vector2d d0 = rig->rest_keypoints.row(kJointParents[kLimbJoints[s.limb]]).transpose();
      const Eigen::Vector2d d2 = rig->rest_keypoints.row(kLimbJoints[s.limb]).transpose();
      const Eigen::Vector2d e0 = spine.p0, e2 = spine.p2;
      // The offset's similarity, rest bone -> this bone.
      const std::complex<double> z = std::complex<double>((e2 - e0).x(), (e2 - e0).y()) /
                                     std::complex<double>((d2 - d0).x(), (d2 - d0).y());
      const std::complex<double> off = z * std::complex<double>(s.offset.x(), s.offset.y());
      for (const Eigen::MatrixXd* m : {&a, &b}) {
        double dist = 0;
        ClosestParameter(spine, m->row(static_cast<Eigen::Index>(i)).transpose() - Eigen::Vector2d(off.real(), off.imag()),
                         &dist);
        ASSERT_LT(dist, kExactTol) << "frame " << f << " subkey " << i;
      }
    }
    if (f == 59) moved_param = (tracker.params() - pb).cwiseAbs().maxCoeff();
  }
  // The bend changed along the way: the path-dependent tracker and the
  // stateless update need not pick the same parameters, only spine points.
  std::printf("keyed omega: largest tracker - stateless parameter gap at the last frame %.4f\n", moved_param);
  tracker.Reset();
  EXPECT_NEAR(tracker.params()(0), rig->points[0].t_rest, 0);
}

TEST(CharacterDeformer, WithSubkeysRestIsRestAndARigidMoveIsRigid) {
  DeformerOptions o;
  o.subkeys = On();
  absl::StatusOr<CharacterDeformer> d = CharacterDeformer::Create(testing::DrawFigure(BentOmegas()), o);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->num_subkeys(), 3 * kNumLimbs);
  EXPECT_EQ(d->arap().handles.size(), static_cast<size_t>(kNumJoints + d->num_anchors() + d->num_subkeys()));
  Eigen::MatrixXd v;
  ArapSolveInfo info;
  ASSERT_TRUE(d->Deform(d->character().rest, &v, &info).ok());
  EXPECT_LT((v - d->mesh().V).cwiseAbs().maxCoeff(), 1e-6);
  const Eigen::Matrix2d r = Rot(0.4);
  const Eigen::RowVector2d t(30, -12);
  ASSERT_TRUE(d->Deform((d->character().rest * r.transpose()).rowwise() + t, &v, &info).ok());
  EXPECT_LT((v - ((d->mesh().V * r.transpose()).rowwise() + t)).cwiseAbs().maxCoeff(), kRigidMeshTol);
  EXPECT_THAT(std::string(d->DeformWithSubkeys(d->character().rest, Eigen::MatrixXd(2, 2), &v).message()),
              HasSubstr("subkey targets"));
}

// The renderer deforms frames on worker threads in any order: Deform keeps
// no per-sequence state, so frames in reverse on two threads give the
// sequential results bit for bit.
TEST(CharacterDeformer, WithSubkeysFramesInAnyOrderOnThreadsMatchSequential) {
  DeformerOptions o;
  o.subkeys = On();
  absl::StatusOr<CharacterDeformer> d = CharacterDeformer::Create(testing::DrawFigure(BentOmegas()), o);
  ASSERT_TRUE(d.ok()) << d.status();
  std::mt19937 rng(3);
  std::normal_distribution<double> step(0, 5);
  std::vector<Eigen::MatrixXd> poses(16, d->character().rest), seq(16), par(16);
  for (size_t f = 1; f < poses.size(); ++f) {
    poses[f] = poses[f - 1];
    for (int j = 0; j < kNumJoints; ++j) poses[f].row(j) += Eigen::RowVector2d(step(rng), step(rng));
  }
  for (size_t f = 0; f < poses.size(); ++f) ASSERT_TRUE(d->Deform(poses[f], &seq[f]).ok());
  auto worker = [&](int start) {
    for (int f = static_cast<int>(poses.size()) - 1 - start; f >= 0; f -= 2) (void)d->Deform(poses[f], &par[f]);
  };
  std::thread a(worker, 0), b(worker, 1);
  a.join();
  b.join();
  for (size_t f = 0; f < poses.size(); ++f) EXPECT_EQ(par[f], seq[f]) << "frame " << f;
}

// Every shared character doing jumping jacks (arms and legs swing wide):
// with subkeys the limbs keep their drawn width within kWidthChangeBound,
// and better than with key points alone.
TEST(CharacterDeformer, SubkeysKeepLimbWidthOnTheRealCharacters) {
  const std::string bvh = TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/jumping_jacks.bvh");
  absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(bvh);
  ASSERT_TRUE(clip.ok()) << clip.status();
  io::BvhImportOptions io_opts;
  io_opts.camera.relative_to_facing = true;
  absl::StatusOr<io::BvhImport> imp = io::ImportBvh(*clip, io_opts);
  ASSERT_TRUE(imp.ok()) << imp.status();
  const Eigen::VectorXd ts = Eigen::VectorXd::LinSpaced(7, 0.2, 0.8);
  for (const char* name : {"char1", "char2", "char3", "char4"}) {
    SCOPED_TRACE(name);
    const std::string dir = TOONSTYLE_SHARED_FILE(std::string("data/animated_drawings/characters/") + name);
    absl::StatusOr<Character> c = ReadAnimatedDrawingsCharacter(dir);
    ASSERT_TRUE(c.ok()) << c.status();
    absl::StatusOr<Eigen::MatrixXd> kp = RetargetToCharacter(imp->sequence, *c);
    ASSERT_TRUE(kp.ok()) << kp.status();
    DeformerOptions with, without;
    with.subkeys = On();
    without.subkeys.enabled = false;
    absl::StatusOr<CharacterDeformer> plain = CharacterDeformer::Create(*c, without);
    absl::StatusOr<CharacterDeformer> sub = CharacterDeformer::Create(*c, with);
    ASSERT_TRUE(plain.ok()) << plain.status();
    ASSERT_TRUE(sub.ok()) << sub.status();
    ASSERT_GT(sub->num_subkeys(), 0);
    ASSERT_EQ(plain->num_subkeys(), 0);
    double sum_plain = 0, sum_sub = 0, worst_handle = 0;
    int n = 0;
    for (Eigen::Index f = 0; f < kp->rows(); f += 5) {
      Eigen::MatrixXd pose(kNumJoints, 2), vp, vs;
      for (int j = 0; j < kNumJoints; ++j) pose.row(j) << (*kp)(f, 2 * j), (*kp)(f, 2 * j + 1);
      ArapSolveInfo info;
      ASSERT_TRUE(plain->Deform(pose, &vp).ok());
      ASSERT_TRUE(sub->Deform(pose, &vs, &info).ok());
      worst_handle = std::max(worst_handle, info.handle_error);
      // Both measured along the same spines (the fitted omega).
      const Eigen::VectorXd wp = LimbWidthChange(*sub, pose, sub->subkeys().omega, vp, ts);
      const Eigen::VectorXd ws = LimbWidthChange(*sub, pose, sub->subkeys().omega, vs, ts);
      for (int l = 0; l < kNumLimbs; ++l) {
        if (!std::isfinite(wp(l)) || !std::isfinite(ws(l))) continue;
        sum_plain += wp(l);
        sum_sub += ws(l);
        ++n;
      }
    }
    ASSERT_GT(n, 0);
    std::printf("%s x jumping_jacks: mean |log width ratio| key points %.4f, + subkeys %.4f (%d subkeys), worst handle %.3f px\n",
                name, sum_plain / n, sum_sub / n, sub->num_subkeys(), worst_handle);
    EXPECT_LT(sum_sub / n, kWidthChangeBound);
    EXPECT_LE(sum_sub, sum_plain * kSubkeyGainAtLeast);
    EXPECT_LT(worst_handle, 2.0);
  }
}

}  // namespace
}  // namespace toonstyle::deform
