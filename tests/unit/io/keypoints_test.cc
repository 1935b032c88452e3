// COCO and OpenPose keypoint importers: counts, missing points, errors.
#include "core/io/keypoints.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/support/shared_data.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

bool Missing(const SkeletonSequence& s, int f, Joint j) {
  const Eigen::Vector2d p = s.at(f, Index(j));
  return std::isnan(p.x()) && std::isnan(p.y()) &&
         s.confidence(f, Index(j)) == 0.0;
}

TEST(Keypoints, CocoSampleGivesOneFramePerAnnotationSorted) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/keypoints/coco17_sample.json");
  absl::StatusOr<CocoImport> im = ReadCocoKeypointsFile(file);
  ASSERT_TRUE(im.ok()) << im.status();
  const SkeletonSequence& s = im->sequence;
  ASSERT_EQ(s.num_frames(), 14);
  ASSERT_EQ(im->image_ids.size(), 14u);
  EXPECT_EQ(s.space, CoordinateSpace::kImage);
  EXPECT_EQ(s.unit, "px");
  for (int f = 1; f < s.num_frames(); ++f) {
    EXPECT_LE(im->image_ids[f - 1], im->image_ids[f]);
    if (im->image_ids[f - 1] == im->image_ids[f]) {
      EXPECT_LT(im->annotation_ids[f - 1], im->annotation_ids[f]);
    }
  }
  // No zero stands in for a missing point: present points are non-zero
  // image positions, the rest NaN with confidence 0.
  int missing = 0;
  for (int f = 0; f < s.num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (Missing(s, f, static_cast<Joint>(j))) {
        ++missing;
      } else {
        EXPECT_EQ(s.confidence(f, j), 1.0);
        EXPECT_FALSE(s.at(f, j).isZero());
      }
    }
  }
  EXPECT_GT(missing, 0);  // the sample has annotations with 0 keypoints
}

TEST(Keypoints, CocoImageFilterKeepsOnlyThatImage) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/keypoints/coco17_sample.json");
  CocoImportOptions options;
  options.image_ids = {785};
  absl::StatusOr<CocoImport> im = ReadCocoKeypointsFile(file, options);
  ASSERT_TRUE(im.ok()) << im.status();
  ASSERT_EQ(im->sequence.num_frames(), 1);
  EXPECT_EQ(im->annotation_ids[0], 442619);
  EXPECT_GT(im->sequence.image_width, 0);
  // 17 labeled keypoints: every one of our 17 points is present.
  EXPECT_EQ(im->sequence.confidence.minCoeff(), 1.0);
  const SkeletonSequence& s = im->sequence;
  const Eigen::Vector2d mid_hips =
      0.5 * (s.at(0, Index(Joint::kLHip)) + s.at(0, Index(Joint::kRHip)));
  EXPECT_TRUE(s.at(0, Index(Joint::kPelvis)).isApprox(mid_hips));
  options.category_id = 2;
  im = ReadCocoKeypointsFile(file, options);
  ASSERT_TRUE(im.ok());
  EXPECT_EQ(im->sequence.num_frames(), 0);
}

std::string CocoWith(int values) {
  std::string kp;
  for (int i = 0; i < values; ++i) kp += (i ? "," : "") + std::to_string(i + 1);
  return R"({"annotations": [{"id": 7, "image_id": 1, "keypoints": [)" + kp +
         "]}]}";
}

TEST(Keypoints, CocoWrongCountAndBadValuesAreRejected) {
  ASSERT_TRUE(ParseCocoKeypoints(CocoWith(51), "c.json").ok());
  absl::StatusOr<CocoImport> im = ParseCocoKeypoints(CocoWith(48), "c.json");
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("c.json: annotation 0 (id 7): 48 keypoint values, "
                        "expected 51"));
  std::string text = CocoWith(51);
  text.replace(text.find("[1,") + 1, 1, "\"a\"");
  im = ParseCocoKeypoints(text, "c.json");
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("keypoint value 0 (point 0) is not a finite number"));
  im = ParseCocoKeypoints("{\"annotations\": [\n{\"id\": 1,,}]}", "c.json");
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("c.json:2: malformed JSON"));
  EXPECT_FALSE(ParseCocoKeypoints("{\"images\": []}", "c.json").ok());
}

TEST(Keypoints, OpenPoseSampleZerosBecomeMissing) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/keypoints/openpose_body25_sample.json");
  absl::StatusOr<OpenPoseImport> im = ReadOpenPoseFiles({file, file});
  ASSERT_TRUE(im.ok()) << im.status();
  const SkeletonSequence& s = im->sequence;
  ASSERT_EQ(s.num_frames(), 2);
  // BODY_25 point 4 (RWrist) is 0,0,0 in the sample.
  EXPECT_TRUE(Missing(s, 0, Joint::kRWrist));
  EXPECT_TRUE(Missing(s, 1, Joint::kRWrist));
  EXPECT_FALSE(Missing(s, 0, Joint::kLWrist));
  EXPECT_NEAR(s.at(0, Index(Joint::kLWrist)).x(), 407.995, 1e-9);
  EXPECT_NEAR(s.confidence(0, Index(Joint::kLWrist)), 0.768397, 1e-9);
  // REar is missing too, so head falls back to the nose.
  EXPECT_NEAR(s.at(0, Index(Joint::kHead)).x(), 398.212, 1e-9);
  int present = 0;
  for (int j = 0; j < kNumJoints; ++j) present += s.confidence(0, j) > 0;
  EXPECT_EQ(present, 16);
  // A derived point takes its inputs' minimum confidence.
  // (RShoulder 0.643742, LShoulder 0.830988).
  EXPECT_NEAR(s.confidence(0, Index(Joint::kThorax)), 0.643742, 1e-9);
}

TEST(Keypoints, OpenPoseThresholdAndPersonIndex) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/keypoints/openpose_body25_sample.json");
  OpenPoseImportOptions options;
  options.min_confidence = 0.7;
  absl::StatusOr<OpenPoseImport> im = ReadOpenPoseFiles({file}, options);
  ASSERT_TRUE(im.ok());
  // RShoulder (0.644) goes, LShoulder (0.831) stays; the thorax then falls
  // back to OpenPose's Neck point (441.259, 0.757).
  EXPECT_TRUE(Missing(im->sequence, 0, Joint::kRShoulder));
  EXPECT_FALSE(Missing(im->sequence, 0, Joint::kLShoulder));
  EXPECT_NEAR(im->sequence.at(0, Index(Joint::kThorax)).x(), 441.259, 1e-9);
  EXPECT_NEAR(im->sequence.confidence(0, Index(Joint::kThorax)), 0.757115,
              1e-9);
  options = {};
  options.person_index = 3;
  im = ReadOpenPoseFiles({file}, options);
  ASSERT_TRUE(im.ok());
  EXPECT_EQ(im->sequence.confidence.maxCoeff(), 0.0);
  EXPECT_EQ(im->warnings.size(), 1u);
}

TEST(Keypoints, OpenPoseWrongCountIsRejected) {
  absl::StatusOr<OpenPoseImport> im = ParseOpenPose(
      R"({"people": [{"pose_keypoints_2d": [1, 2, 0.5, 3, 4, 0.5]}]})",
      "f.json");
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("f.json: person 0 (BODY_25): 6 keypoint values, "
                        "expected 75"));
  EXPECT_FALSE(ParseOpenPose("{\"people\": 3}", "f.json").ok());
  EXPECT_FALSE(ParseOpenPose("not json", "f.json").ok());
}

}  // namespace
}  // namespace toonstyle::io
