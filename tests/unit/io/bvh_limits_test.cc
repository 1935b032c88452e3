// core/io: BVH numbers out of range and camera angles that are not finite
// are refused with a message naming where (issue 10: a value of 1e308 or a
// NaN elevation used to surface as "missing point has confidence 1").
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/io/bvh.h"
#include "core/io/bvh_import.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

std::string OneJoint(const std::string& offset, const std::string& row) {
  return "HIERARCHY\nROOT Hips\n{\n OFFSET " + offset +
         "\n CHANNELS 3 Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
         "MOTION\nFrames: 1\nFrame Time: 0.1\n" + row + "\n";
}

void ExpectRefused(const absl::Status& st, const std::string& part) {
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  EXPECT_THAT(std::string(st.message()), HasSubstr(part));
}

TEST(BvhLimits, HugeMotionValueNamesFrameColumnJointAndChannel) {
  ExpectRefused(ParseBvh(OneJoint("0 0 0", "0 1e308 0"), "big.bvh").status(),
                "big.bvh:14: frame 0: value '1e308' in column 1 (joint 'Hips' Xrotation) is "
                "out of range");
  ExpectRefused(ParseBvh(OneJoint("0 0 0", "0 0 -2e7"), "big.bvh").status(),
                "(joint 'Hips' Yrotation)");
  // The bound itself is a value, not an error.
  EXPECT_TRUE(ParseBvh(OneJoint("0 0 0", "0 1e7 -1e7"), "ok.bvh").ok());
}

TEST(BvhLimits, HugeOffsetIsRefused) {
  ExpectRefused(ParseBvh(OneJoint("0 1e308 0", "0 0 0"), "big.bvh").status(),
                "OFFSET of 'Hips': value '1e308' is out of range");
}

TEST(BvhLimits, CameraAnglesMustBeFiniteAndWithinAFullTurn) {
  absl::StatusOr<BvhClip> clip = ParseBvh(OneJoint("0 0 0", "0 0 0"), "cam.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(), 361.0, -1e300}) {
    BvhImportOptions options;
    options.camera.elevation_deg = bad;
    ExpectRefused(ImportBvh(*clip, options).status(), "camera.elevation_deg");
    options.camera.elevation_deg = 0;
    options.camera.azimuth_deg = bad;
    ExpectRefused(ImportBvh(*clip, options).status(), "camera.azimuth_deg");
  }
}

}  // namespace
}  // namespace toonstyle::io
