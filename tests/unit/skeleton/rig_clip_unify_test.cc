// Real data: the spineboy_walk rig (image pixels, y down) estimated, unified
// and mapped back. The clip is read into a kImage sequence by a small helper
// using keypoints17_map.json, which names the rig bone for each key point.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "core/io/rig_clip.h"
#include "core/skeleton/sequence_io.h"
#include "core/skeleton/unify.h"
#include "tests/support/shared_data.h"

namespace toonstyle {
namespace {

// Pixel coordinates are ~1e2..1e3, so 1e-9 px is far below any real change.
constexpr double kPixelTol = 1e-9;
constexpr double kTemplateTol = 1e-9;

class SpineboyWalk : public ::testing::Test {
 protected:
  // Loads the clip; returns false (test skipped/failed) if data is missing.
  void Load() {
    const std::string clips = TOONSTYLE_SHARED_FILE("data/clips");
    auto seq = io::ReadRigClip(std::filesystem::path(clips) / "spineboy_walk",
                               std::filesystem::path(clips) / "keypoints17_map.json");
    ASSERT_TRUE(seq.ok()) << seq.status();
    seq_ = *seq;
    loaded_ = true;
  }
  bool loaded_ = false;
  SkeletonSequence seq_;
};

double BoneLength(const SkeletonSequence& s, int f, int j) {
  return (s.at(f, j) - s.at(f, kJointParents[j])).norm();
}

TEST_F(SpineboyWalk,
       UnifiedBonesMatchTemplateAtReferenceFramesAndInverseRestoresPixels) {
  Load();
  if (!loaded_) return;
  ASSERT_TRUE(ValidateSequence(seq_).ok()) << ValidateSequence(seq_);
  ASSERT_EQ(seq_.num_frames(), 60);
  auto prop = EstimateProportion(seq_);
  ASSERT_TRUE(prop.ok()) << prop.status();
  auto u = Unifier::Create(*prop);
  ASSERT_TRUE(u.ok()) << u.status();
  auto unified = u->ToTemplate(seq_);
  ASSERT_TRUE(unified.ok()) << unified.status();
  const SkeletonSequence& t = unified->templ;

  // Pelvis-relative: the template pelvis is the origin, the root is the pelvis.
  EXPECT_TRUE((t.points.leftCols<2>().array() == 0).all());
  EXPECT_TRUE(unified->root.isApprox(seq_.points.leftCols<2>()));

  const BodyProportion templ = TemplateProportion();
  for (int j = 1; j < kNumJoints; ++j) {
    int reference_frames = 0;
    for (int f = 0; f < seq_.num_frames(); ++f) {
      const double l = BoneLength(seq_, f, j);
      // Every unified bone is the pixel bone scaled by one per-bone ratio.
      EXPECT_NEAR(BoneLength(t, f, j),
                  l * templ.bone_length[j] / prop->bone_length[j],
                  kTemplateTol);
      if (l != prop->bone_length[j]) continue;
      ++reference_frames;
      EXPECT_NEAR(BoneLength(t, f, j), templ.bone_length[j], kTemplateTol)
          << kJointNames[j] << " frame " << f;
    }
    EXPECT_GE(reference_frames, 1) << kJointNames[j];
  }
  // Image y down became template y up: the head is above the pelvis.
  EXPECT_GT(t.at(0, Index(Joint::kHead)).y(), 0);
  EXPECT_LT(t.at(0, Index(Joint::kRAnkle)).y(), 0);

  auto back = u->FromTemplate(*unified);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->space, CoordinateSpace::kImage);
  EXPECT_GT(seq_.image_width, 0);
  EXPECT_EQ(back->image_width, seq_.image_width);
  EXPECT_LT((back->points - seq_.points).cwiseAbs().maxCoeff(), kPixelTol);
}

TEST_F(SpineboyWalk, RealClipRoundTripsThroughJsonAndCsv) {
  Load();
  if (!loaded_) return;
  for (bool json : {true, false}) {
    auto back = json ? ReadSequenceJson(WriteSequenceJson(seq_))
                     : ReadSequenceCsv(WriteSequenceCsv(seq_));
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->points, seq_.points);
    EXPECT_EQ(back->confidence, seq_.confidence);
  }
}

}  // namespace
}  // namespace toonstyle
