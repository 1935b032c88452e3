#include "core/io/rig_clip.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/shared_data.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

std::string Map(const std::string& entry) {
  return R"({"c": )" + entry + "}";
}

// 17 names: bone "b<j>" for every key point except head (null).
std::string AllBones() {
  std::string s = "[";
  for (int j = 0; j < kNumJoints; ++j) {
    if (j) s += ",";
    s += j == Index(Joint::kHead) ? "null" : "\"b" + std::to_string(j) + "\"";
  }
  return s + "]";
}

TEST(RigClip, MapsBonesToKeyPointsAndKeepsMissingOnesMissing) {
  // Frame 0 has b0 and b1, frame 1 only b0.
  const std::string bones = R"([{"b0": [1, 2], "b1": [3.5, 4]}, {"b0": [5, 6]}])";
  auto s = ParseRigClip(bones, Map(AllBones()), "c", {.fps = 24, .character = "x"});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->num_frames(), 2);
  EXPECT_EQ(s->space, CoordinateSpace::kImage);
  EXPECT_EQ(s->fps, 24);
  EXPECT_EQ(s->character, "x");
  EXPECT_EQ(s->at(0, 1), Eigen::Vector2d(3.5, 4));
  EXPECT_EQ(s->at(1, 0), Eigen::Vector2d(5, 6));
  EXPECT_TRUE(std::isnan(s->at(1, 1).x()));
  EXPECT_EQ(s->confidence(1, 1), 0);
  EXPECT_EQ(s->confidence(0, Index(Joint::kHead)), 0);  // null in the map
}

TEST(RigClip, RejectsMalformedInputNamingWhatIsWrong) {
  const std::string ok_bones = R"([{"b0": [1, 2]}])";
  EXPECT_THAT(ParseRigClip("[{", Map(AllBones()), "c").status().message(),
              HasSubstr("bones.json"));
  EXPECT_EQ(ParseRigClip(ok_bones, Map(AllBones()), "other").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_THAT(ParseRigClip(ok_bones, Map("[\"b0\"]"), "c").status().message(),
              HasSubstr("expected 17"));
  EXPECT_THAT(ParseRigClip(R"([{"b0": [1]}])", Map(AllBones()), "c").status().message(),
              HasSubstr("frame 0, bone 'b0' (pelvis)"));
  EXPECT_THAT(ParseRigClip(R"([{"b0": ["x", 2]}])", Map(AllBones()), "c").status().message(),
              HasSubstr("expected [x, y]"));
  EXPECT_THAT(ParseRigClip("[]", Map(AllBones()), "c").status().message(),
              HasSubstr("non-empty"));
}

TEST(RigClip, ReadsTheRealClipsWithTheirImageSize) {
  const std::string clips = TOONSTYLE_SHARED_FILE("data/clips");
  int read = 0;
  for (const auto& e : std::filesystem::directory_iterator(clips)) {
    if (!e.is_directory()) continue;
    auto s = ReadRigClip(e.path(), std::filesystem::path(clips) / "keypoints17_map.json");
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_GT(s->num_frames(), 1);
    EXPECT_GT(s->image_width, 0);
    EXPECT_GT(s->image_height, 0);
    // The character stands inside the picture: every present key point of
    // the first frame lies within the image.
    int present = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      if (s->confidence(0, j) == 0) continue;
      ++present;
      EXPECT_GE(s->at(0, j).x(), 0) << kJointNames[j];
      EXPECT_LE(s->at(0, j).x(), s->image_width) << kJointNames[j];
      EXPECT_GE(s->at(0, j).y(), 0) << kJointNames[j];
      EXPECT_LE(s->at(0, j).y(), s->image_height) << kJointNames[j];
    }
    EXPECT_GE(present, kNumJoints / 2);
    ++read;
  }
  EXPECT_GE(read, 1);
}

}  // namespace
}  // namespace toonstyle::io
