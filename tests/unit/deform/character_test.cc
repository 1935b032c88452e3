// Characters, retargeting and the deformer on the real AnimatedDrawings
// characters and motions of ../shared (read in place, never copied) and on
// the project's procedural drawn character.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/deform/character.h"
#include "core/deform/deformer.h"
#include "core/deform/retarget.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"
#include "core/sample/drawn_character.h"
#include "core/skeleton/bones.h"
#include "tests/support/shared_data.h"

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;

constexpr double kPixelTol = 1e-6;

Character Sample() {
  const sample::DrawnCharacter d = sample::DrawCharacter(sample::SampleCharacter(0, 7), 0);
  Character c;
  c.name = "sample";
  c.texture = d.texture;
  c.mask = d.mask;
  c.rest = d.rest;
  return c;
}

TEST(Character, AnimatedDrawingsFoldersImportAndValidate) {
  for (const char* name : {"char1", "char2", "char3", "char4"}) {
    const std::string dir = TOONSTYLE_SHARED_FILE(std::string("data/animated_drawings/characters/") + name);
    absl::StatusOr<Character> c = ReadAnimatedDrawingsCharacter(dir);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->name, name);
    EXPECT_EQ(c->texture.type(), CV_8UC4);
    EXPECT_EQ(c->texture.size(), c->mask.size());
    // The rest pose reads as a body: head above the pelvis above the ankles.
    EXPECT_LT(c->rest(Index(Joint::kHead), 1), c->rest(Index(Joint::kPelvis), 1)) << name;
    EXPECT_LT(c->rest(Index(Joint::kPelvis), 1), c->rest(Index(Joint::kLAnkle), 1)) << name;
    EXPECT_TRUE(RestProportion(*c).ok()) << name;
  }
}

TEST(Character, BadInputsAreClearErrors) {
  Character c = Sample();
  ASSERT_TRUE(ValidateCharacter(c).ok());
  Character small = c;
  small.mask = small.mask(cv::Rect(0, 0, 10, 10)).clone();
  EXPECT_THAT(std::string(ValidateCharacter(small).message()), HasSubstr("mask"));
  Character empty = c;
  empty.mask = cv::Mat(c.mask.size(), CV_8UC1, cv::Scalar(0));  // a new buffer: copies share pixels
  EXPECT_THAT(std::string(ValidateCharacter(empty).message()), HasSubstr("no foreground"));
  Character outside = c;
  outside.rest(Index(Joint::kLWrist), 0) = -50;
  EXPECT_THAT(std::string(ValidateCharacter(outside).message()), HasSubstr("l_wrist"));
  Character nan = c;
  nan.rest(Index(Joint::kHead), 1) = std::nan("");
  EXPECT_THAT(std::string(ValidateCharacter(nan).message()), HasSubstr("head"));
  EXPECT_FALSE(CharacterFromImages("x", "not a png", "also not", {}, "").ok());
}

TEST(CharacterDeformer, RestKeyPointsGiveTheRestMeshAndARigidMoveMovesItRigidly) {
  absl::StatusOr<CharacterDeformer> d = CharacterDeformer::Create(Sample());
  ASSERT_TRUE(d.ok()) << d.status();
  Eigen::MatrixXd v;
  ArapSolveInfo info;
  ASSERT_TRUE(d->Deform(d->character().rest, &v, &info).ok());
  EXPECT_LT((v - d->mesh().V).cwiseAbs().maxCoeff(), kPixelTol);
  const double a = 0.4;
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  const Eigen::RowVector2d t(30, -12);
  const Eigen::MatrixXd moved = (d->character().rest * r.transpose()).rowwise() + t;
  ASSERT_TRUE(d->Deform(moved, &v, &info).ok());
  const Eigen::MatrixXd want = (d->mesh().V * r.transpose()).rowwise() + t;
  EXPECT_LT((v - want).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(d->parts().size(), d->mesh().F.rows());
  EXPECT_EQ(d->DrawOrder(RestDepthOrder()).size(), static_cast<size_t>(d->mesh().F.rows()));
}

// zombie.bvh on char1, the AnimatedDrawings example: every frame keeps the
// drawing's bone lengths, the feet reach the drawing's ground line, and the
// deformed handles land where the key points are.
TEST(RetargetToCharacter, AMotionCaptureClipKeepsTheDrawingsBonesAndGround) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/characters/char1");
  const std::string bvh = TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/zombie.bvh");
  absl::StatusOr<Character> c = ReadAnimatedDrawingsCharacter(dir);
  ASSERT_TRUE(c.ok()) << c.status();
  absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(bvh);
  ASSERT_TRUE(clip.ok()) << clip.status();
  io::BvhImportOptions o;
  absl::StatusOr<io::BvhImport> imp = io::ImportBvh(*clip, o);
  ASSERT_TRUE(imp.ok()) << imp.status();
  absl::StatusOr<Eigen::MatrixXd> kp = RetargetToCharacter(imp->sequence, *c);
  ASSERT_TRUE(kp.ok()) << kp.status();
  ASSERT_EQ(kp->rows(), imp->sequence.num_frames());
  absl::StatusOr<BodyProportion> body = RestProportion(*c);
  ASSERT_TRUE(body.ok());
  const Eigen::MatrixXd len = BoneLengths(*kp);
  for (Eigen::Index f = 0; f < kp->rows(); f += 7) {
    for (int j = 1; j < kNumJoints; ++j) ASSERT_NEAR(len(f, j), body->bone_length[j], 1e-6) << "frame " << f;
  }
  const double ground = std::max(c->rest(Index(Joint::kRAnkle), 1), c->rest(Index(Joint::kLAnkle), 1));
  double lowest = -1e9;
  for (Eigen::Index f = 0; f < kp->rows(); ++f)
    lowest = std::max({lowest, (*kp)(f, 2 * Index(Joint::kRAnkle) + 1), (*kp)(f, 2 * Index(Joint::kLAnkle) + 1)});
  EXPECT_NEAR(lowest, ground, 0.1 * StandingHeight(*body));
  absl::StatusOr<CharacterDeformer> d = CharacterDeformer::Create(*c);
  ASSERT_TRUE(d.ok()) << d.status();
  double worst = 0, solve_ms = 0;
  for (Eigen::Index f = 0; f < kp->rows(); f += 13) {
    Eigen::MatrixXd pose(kNumJoints, 2), v;
    for (int j = 0; j < kNumJoints; ++j) pose.row(j) << (*kp)(f, 2 * j), (*kp)(f, 2 * j + 1);
    ArapSolveInfo info;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(d->Deform(pose, &v, &info).ok());
    solve_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(v.allFinite());
    worst = std::max(worst, info.handle_error);
  }
  // Handles are soft (weight 1000): met to a fraction of a pixel on a
  // ~500 px drawing.
  EXPECT_LT(worst, 2.0);
  std::printf("char1 x zombie: %d vertices, %d triangles, worst handle error %.3f px, mean solve %.3f ms\n",
              static_cast<int>(d->mesh().V.rows()), static_cast<int>(d->mesh().F.rows()), worst,
              solve_ms / static_cast<double>((kp->rows() + 12) / 13));
}

}  // namespace
}  // namespace toonstyle::deform
