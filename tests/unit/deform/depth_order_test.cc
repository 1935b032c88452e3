// Per-frame depth order: rest order without depth, source depth reorders
// only clear cases, user ranges reassign the listed parts' places and win
// in request order, bad input named.
#include "core/deform/depth_order.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/deform/deformer.h"
#include "core/skeleton/joints.h"

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;

int R(const PartRanks& r, BodyPart p) { return r[static_cast<int>(p)]; }

// A standing figure 100 units tall (y down), every joint at depth 0.
Eigen::MatrixXd Standing(int frames) {
  Eigen::MatrixXd p(frames, 34);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      p(f, 2 * j) = j;
      p(f, 2 * j + 1) = j == Index(Joint::kHead) ? 0 : j == Index(Joint::kLAnkle) ? 100 : 50;
    }
  return p;
}

TEST(DepthOrder, WithoutDepthEveryFrameHasTheRestOrder) {
  auto ranks = FrameDepthRanks(5, {}, {}, {});
  ASSERT_TRUE(ranks.ok()) << ranks.status();
  ASSERT_EQ(ranks->size(), 5u);
  for (const PartRanks& r : *ranks) EXPECT_EQ(r, RestDepthOrder());
}

TEST(DepthOrder, AnArmBehindTheBodyIsDrawnBehindTheTorso) {
  Eigen::MatrixXd depth = Eigen::MatrixXd::Zero(3, kNumJoints);
  // Frame 1: the right arm reaches back (away from the viewer) by 30 units.
  for (Joint j : {Joint::kRElbow, Joint::kRWrist}) depth(1, Index(j)) = -30;
  // Frame 2: only 1 unit back: a tie, the rest order stays.
  for (Joint j : {Joint::kRElbow, Joint::kRWrist}) depth(2, Index(j)) = -1;
  auto ranks = FrameDepthRanks(3, Standing(3), depth, {});
  ASSERT_TRUE(ranks.ok()) << ranks.status();
  EXPECT_GT(R((*ranks)[0], BodyPart::kRForearm), R((*ranks)[0], BodyPart::kTorso));
  EXPECT_LT(R((*ranks)[1], BodyPart::kRForearm), R((*ranks)[1], BodyPart::kTorso));
  EXPECT_LT(R((*ranks)[1], BodyPart::kRUpperArm), R((*ranks)[1], BodyPart::kTorso));
  EXPECT_EQ((*ranks)[2], RestDepthOrder());
  // Still a permutation.
  PartRanks sorted = (*ranks)[1];
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < kNumBodyParts; ++i) EXPECT_EQ(sorted[i], i);
}

TEST(DepthOrder, RangesReassignTheListedPlacesAndTheLaterWins) {
  std::vector<DepthOrderRange> ranges = {
      {2, 4, {BodyPart::kLForearm, BodyPart::kTorso}},   // left forearm behind the torso
      {4, -1, {BodyPart::kTorso, BodyPart::kLForearm}},  // and back in front from 4 on
  };
  auto ranks = FrameDepthRanks(8, {}, {}, ranges);
  ASSERT_TRUE(ranks.ok()) << ranks.status();
  const PartRanks rest = RestDepthOrder();
  EXPECT_EQ((*ranks)[1], rest);
  const PartRanks& r2 = (*ranks)[2];
  EXPECT_LT(R(r2, BodyPart::kLForearm), R(r2, BodyPart::kTorso));
  // Unlisted parts keep their places; the two listed swap theirs.
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (p == static_cast<int>(BodyPart::kLForearm) || p == static_cast<int>(BodyPart::kTorso)) continue;
    EXPECT_EQ(r2[p], rest[p]) << kBodyPartNames[p];
  }
  EXPECT_EQ(R(r2, BodyPart::kLForearm), R(rest, BodyPart::kTorso));
  EXPECT_EQ((*ranks)[4], rest);  // the later range wins at frame 4
  EXPECT_EQ((*ranks)[7], rest);
}

TEST(DepthOrder, BadInputIsNamed) {
  auto msg = [](const absl::StatusOr<std::vector<PartRanks>>& r) { return std::string(r.status().message()); };
  EXPECT_THAT(msg(FrameDepthRanks(5, {}, {}, {{7, -1, {BodyPart::kHead, BodyPart::kTorso}}})),
              HasSubstr("depth_order[0].first_frame 7"));
  EXPECT_THAT(msg(FrameDepthRanks(5, {}, {}, {{3, 1, {BodyPart::kHead, BodyPart::kTorso}}})),
              HasSubstr("last_frame"));
  EXPECT_THAT(msg(FrameDepthRanks(5, {}, {}, {{0, -1, {BodyPart::kHead}}})), HasSubstr("two or more"));
  EXPECT_THAT(msg(FrameDepthRanks(5, {}, {}, {{0, -1, {BodyPart::kHead, BodyPart::kHead}}})),
              HasSubstr("'head' listed twice"));
  EXPECT_THAT(msg(FrameDepthRanks(5, Standing(5), Eigen::MatrixXd::Zero(4, 17), {})), HasSubstr("depth must be 5 by 17"));
  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(5, 17);
  nan(2, 3) = NAN;
  EXPECT_THAT(msg(FrameDepthRanks(5, Standing(5), nan, {})), HasSubstr("non-finite"));
  EXPECT_THAT(std::string(ParseBodyPart("tail").status().message()), HasSubstr("unknown body part 'tail'"));
  EXPECT_EQ(*ParseBodyPart("r_shin"), BodyPart::kRShin);
}

}  // namespace
}  // namespace toonstyle::deform
