// ValidateSequence, IsComplete and RequireComplete.
#include "core/skeleton/sequence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "tests/unit/skeleton/test_util.h"

namespace toonstyle {
namespace {

using ::testing::HasSubstr;

SkeletonSequence Valid() {
  std::mt19937 rng(1);
  return testing::RandomPoses(&rng, testing::RandomProportion(&rng, 10), 5,
                              CoordinateSpace::kWorld);
}

std::string Message(const SkeletonSequence& s) {
  return std::string(ValidateSequence(s).message());
}

TEST(SkeletonSequence, ResizeMakesEveryPointMissing) {
  SkeletonSequence s;
  s.Resize(3);
  EXPECT_EQ(s.points.rows(), 3);
  EXPECT_EQ(s.confidence.cols(), kNumJoints);
  EXPECT_TRUE(s.points.array().isNaN().all());
  EXPECT_TRUE((s.confidence.array() == 0).all());
  EXPECT_TRUE(ValidateSequence(s).ok());
  EXPECT_FALSE(IsComplete(s));
}

TEST(SkeletonSequence, CoordinateSpaceNamesRoundTrip) {
  for (auto space : {CoordinateSpace::kWorld, CoordinateSpace::kImage,
                     CoordinateSpace::kTemplate}) {
    CoordinateSpace parsed = CoordinateSpace::kWorld;
    ASSERT_TRUE(ParseCoordinateSpace(CoordinateSpaceName(space), &parsed).ok());
    EXPECT_EQ(parsed, space);
  }
  CoordinateSpace parsed;
  EXPECT_FALSE(ParseCoordinateSpace("screen", &parsed).ok());
}

TEST(SkeletonSequence, ValidateAcceptsValidAndRejectsEachViolation) {
  EXPECT_TRUE(ValidateSequence(Valid()).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();

  SkeletonSequence s = Valid();
  s.points.conservativeResize(5, 33);
  EXPECT_THAT(Message(s), HasSubstr("#frames by 34"));

  s = Valid();
  s.confidence.conservativeResize(4, kNumJoints);
  EXPECT_THAT(Message(s), HasSubstr("confidence must be 5 by 17"));

  for (double fps : {0.0, -1.0, 1001.0, nan}) {
    s = Valid();
    s.fps = fps;
    EXPECT_THAT(Message(s), HasSubstr("fps")) << fps;
  }

  s = Valid();
  s.points(2, 2 * Index(Joint::kRKnee)) = nan;  // x only
  EXPECT_THAT(Message(s), HasSubstr("frame 2, joint r_knee"));

  s = Valid();
  s.points(3, 2 * Index(Joint::kHead) + 1) =
      std::numeric_limits<double>::infinity();
  EXPECT_THAT(Message(s),
              HasSubstr("frame 3, joint head: coordinate is infinite"));

  s = Valid();
  s.confidence(1, Index(Joint::kNeck)) = 1.5;
  EXPECT_THAT(Message(s), HasSubstr("frame 1, joint neck: confidence 1.5"));

  s = Valid();
  s.set(4, Index(Joint::kLWrist), {nan, nan});  // confidence left > 0
  EXPECT_THAT(Message(s), HasSubstr("frame 4, joint l_wrist: missing point"));

  s = Valid();
  s.confidence(0, Index(Joint::kPelvis)) = 0;
  EXPECT_THAT(Message(s), HasSubstr("frame 0, joint pelvis: present point"));

  s = Valid();
  s.image_width = -1;
  EXPECT_THAT(Message(s), HasSubstr("image size"));
}

TEST(SkeletonSequence, RequireCompleteNamesFirstMissingPoint) {
  SkeletonSequence s = Valid();
  EXPECT_TRUE(IsComplete(s));
  EXPECT_TRUE(RequireComplete(s).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.set(3, Index(Joint::kLElbow), {nan, nan});
  s.set(4, Index(Joint::kPelvis), {nan, nan});
  EXPECT_FALSE(IsComplete(s));
  EXPECT_THAT(std::string(RequireComplete(s).message()),
              HasSubstr("frame 3, joint l_elbow is missing"));
}

}  // namespace
}  // namespace toonstyle
