// core/tracking/annotations.h: the JSON format (round trip, every error
// naming its field) and keyframes from ground truth.
#include "core/tracking/annotations.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/skeleton/joints.h"

namespace toonstyle::tracking {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void ExpectInvalid(const absl::Status& st, const std::string& substr) {
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  EXPECT_THAT(std::string(st.message()), HasSubstr(substr));
}

Keyframe MakeKey(int frame, double base) {
  Keyframe k;
  k.frame = frame;
  k.points.resize(kNumJoints, 2);
  for (int j = 0; j < kNumJoints; ++j) k.points.row(j) << base + j, base + 2.5 * j;
  return k;
}

Annotations Sample() {
  Annotations a;
  a.keyframes.push_back(MakeKey(0, 10));
  Keyframe k = MakeKey(12, 40.25);
  k.points.row(9).setConstant(kNaN);  // neck occluded
  LimbAnnotation limb;
  limb.outline[0].resize(3, 2);
  limb.outline[0] << 1, 2, 3, 4, 5.5, 6;
  limb.outline[1].resize(2, 2);
  limb.outline[1] << 7, 8, 9, 10;
  Eigen::Matrix<double, 4, 2> cal;
  cal << 1, 2, 5.5, 6, 7, 8, 9, 10;
  limb.calibration = cal;
  k.limbs["r_forearm"] = limb;
  LimbAnnotation shin;
  shin.outline[0] = limb.outline[1];
  shin.outline[1] = limb.outline[0];
  k.limbs["l_shin"] = shin;
  a.keyframes.push_back(k);
  return a;
}

TEST(Annotations, JsonRoundTripKeepsEveryValue) {
  const Annotations a = Sample();
  ASSERT_TRUE(ValidateAnnotations(a).ok());
  const std::string text = AnnotationsToJson(a);
  EXPECT_THAT(text, HasSubstr("\"toonstyle.annotations\""));
  auto back = ParseAnnotationsJson(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->keyframes.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const Keyframe& x = a.keyframes[i];
    const Keyframe& y = back->keyframes[i];
    EXPECT_EQ(x.frame, y.frame);
    for (int j = 0; j < kNumJoints; ++j) {
      for (int c = 0; c < 2; ++c) {
        if (std::isnan(x.points(j, c))) {
          EXPECT_TRUE(std::isnan(y.points(j, c))) << i << " " << j;
        } else {
          EXPECT_EQ(x.points(j, c), y.points(j, c)) << i << " " << j;
        }
      }
    }
    ASSERT_EQ(x.limbs.size(), y.limbs.size());
    for (const auto& [name, limb] : x.limbs) {
      ASSERT_EQ(y.limbs.count(name), 1u) << name;
      const LimbAnnotation& l = y.limbs.at(name);
      EXPECT_EQ(limb.outline[0], l.outline[0]);
      EXPECT_EQ(limb.outline[1], l.outline[1]);
      ASSERT_EQ(limb.calibration.has_value(), l.calibration.has_value());
      if (limb.calibration) {
        EXPECT_EQ(*limb.calibration, *l.calibration);
      }
    }
  }
  EXPECT_EQ(AnnotationsToJson(*back), text);
}

TEST(Annotations, MinimalDocumentWithoutFormatOrLimbsParses) {
  std::string points = "[";
  for (int j = 0; j < kNumJoints; ++j) points += (j ? "," : "") + std::string(j == 3 ? "null" : "[1,2]");
  points += "]";
  auto a = ParseAnnotationsJson(R"({"keyframes": [{"frame": 4, "points": )" + points + "}]}");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->keyframes[0].frame, 4);
  EXPECT_TRUE(std::isnan(a->keyframes[0].points(3, 0)));
  EXPECT_EQ(a->keyframes[0].points(16, 1), 2.0);
}

// The JSON of Sample() with one substring replaced.
std::string Broken(const std::string& from, const std::string& to) {
  std::string text = AnnotationsToJson(Sample());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(Annotations, ParseErrorsNameTheField) {
  ExpectInvalid(ParseAnnotationsJson("{oops").status(), "not valid JSON");
  ExpectInvalid(ParseAnnotationsJson("[1]").status(), "JSON object");
  ExpectInvalid(ParseAnnotationsJson(Broken("toonstyle.annotations", "toonstyle.sequence")).status(),
                "format");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"version\": 1", "\"version\": 2")).status(), "version");
  ExpectInvalid(ParseAnnotationsJson(R"({"format": "toonstyle.annotations"})").status(),
                "keyframes: missing");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": {}})").status(), "keyframes: expected an array");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": []})").status(), "keyframes: empty");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [3]})").status(), "keyframes[0]");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"frame\": 12", "\"frame\": 1.5")).status(),
                "keyframes[1].frame");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"frame\": 12", "\"frame\": -3")).status(),
                "keyframes[1].frame");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"frame\": 12", "\"frame\": 0")).status(),
                "keyframes[1].frame: 0 follows frame 0");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"frame\": 12", "\"frames\": 12")).status(),
                "keyframes[1].frames: unknown field");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"points\"", "\"pts\"")).status(),
                "keyframes[0].pts: unknown field");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0}]})").status(),
                "keyframes[0].points: missing");
  // Missing points: 16 entries instead of 17.
  ExpectInvalid(ParseAnnotationsJson(Broken("null,", "")).status(),
                "keyframes[1].points: expected 17 entries");
  ExpectInvalid(ParseAnnotationsJson(Broken("null", "[1, \"a\"]")).status(),
                "keyframes[1].points[9] (neck)");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"r_forearm\"", "\"tail\"")).status(),
                "keyframes[1].limbs.tail: unknown limb");
  std::string points = "[";
  for (int j = 0; j < kNumJoints; ++j) points += (j ? "," : "") + std::string("[1,2]");
  points += "]";
  ExpectInvalid(
      ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "limbs": 3, "points": )" + points + "}]}")
          .status(),
      "keyframes[0].limbs: expected an object");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"points": )" + points + "}]}").status(),
                "keyframes[0].frame: missing");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": 5}]})").status(),
                "keyframes[0].points: expected 17 entries");
  ExpectInvalid(ParseAnnotationsJson(Broken("null", "[1, 2, 3]")).status(),
                "keyframes[1].points[9] (neck): expected [x, y] numbers");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": )" + points +
                                     R"(, "limbs": {"l_shin": 7}}]})")
                    .status(),
                "keyframes[0].limbs.l_shin: expected an object");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": )" + points +
                                     R"(, "limbs": {"l_shin": {}}}]})")
                    .status(),
                "keyframes[0].limbs.l_shin.outline: missing");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": )" + points +
                                     R"(, "limbs": {"l_shin": {"outline": [[[0,0]], [[1,1],[2,2]]]}}}]})")
                    .status(),
                "keyframes[0].limbs.l_shin.outline[0]: is 1 by 2; expected >= 2 points");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"calibration\"", "\"calib\"")).status(),
                "keyframes[1].limbs.r_forearm.calib: unknown field");
  ExpectInvalid(ParseAnnotationsJson(Broken("\"outline\"", "\"outlines\"")).status(),
                "keyframes[1].limbs.l_shin.outlines: unknown field");
}

TEST(Annotations, ValidateNamesKeyframeAndField) {
  Annotations a = Sample();
  EXPECT_TRUE(ValidateAnnotations(a, 13).ok());
  ExpectInvalid(ValidateAnnotations(a, 12), "keyframes[1].frame: 12 is outside the clip's frames [0, 12)");
  ExpectInvalid(ValidateAnnotations(Annotations{}), "keyframes: empty");

  Annotations unsorted = Sample();
  std::swap(unsorted.keyframes[0], unsorted.keyframes[1]);
  ExpectInvalid(ValidateAnnotations(unsorted), "keyframes[1].frame: 0 follows frame 12");

  Annotations rows = Sample();
  rows.keyframes[0].points.conservativeResize(16, 2);
  ExpectInvalid(ValidateAnnotations(rows), "keyframes[0].points: is 16 by 2");

  Annotations half = Sample();
  half.keyframes[0].points(5, 1) = kNaN;
  ExpectInvalid(ValidateAnnotations(half), "keyframes[0].points[5] (l_knee)");

  Annotations inf = Sample();
  inf.keyframes[1].points(0, 0) = std::numeric_limits<double>::infinity();
  ExpectInvalid(ValidateAnnotations(inf), "keyframes[1].points[0]");

  Annotations limb = Sample();
  limb.keyframes[1].limbs["r_forearm"].outline[1].conservativeResize(1, 2);
  ExpectInvalid(ValidateAnnotations(limb), "keyframes[1].limbs.r_forearm.outline[1]");

  Annotations curve = Sample();
  curve.keyframes[1].limbs["l_shin"].outline[0](1, 1) = kNaN;
  ExpectInvalid(ValidateAnnotations(curve), "keyframes[1].limbs.l_shin.outline[0][1]");

  Annotations cal = Sample();
  (*cal.keyframes[1].limbs["r_forearm"].calibration)(2, 0) = kNaN;
  ExpectInvalid(ValidateAnnotations(cal), "keyframes[1].limbs.r_forearm.calibration[2]");

  Annotations name = Sample();
  name.keyframes[0].limbs["wing"] = Sample().keyframes[1].limbs["l_shin"];
  ExpectInvalid(ValidateAnnotations(name), "keyframes[0].limbs.wing: unknown limb");

  std::string points = "[";
  for (int j = 0; j < kNumJoints; ++j) points += (j ? "," : "") + std::string("[1,2]");
  points += "]";
  const std::string limb_json =
      R"("limbs": {"l_thigh": {"outline": [[[0,0],[1,1]], [[2,2],[3,3]]], "calibration": )";
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": )" + points + ", " +
                                     limb_json + "[[0,0],[1,1],[2,2]]}}}]}")
                    .status(),
                "keyframes[0].limbs.l_thigh.calibration: has 3 points; expected 4");
  ExpectInvalid(ParseAnnotationsJson(R"({"keyframes": [{"frame": 0, "points": )" + points + ", " +
                                     R"("limbs": {"l_thigh": {"outline": [[[0,0],[1,1]]]}}}]})")
                    .status(),
                "keyframes[0].limbs.l_thigh.outline: expected two curves");
}

TEST(Annotations, KeyframesFromTruthEverySpacingAndTheLastFrame) {
  Eigen::MatrixXd truth(31, kFeatureDim);
  for (int f = 0; f < 31; ++f) truth.row(f).setConstant(f);
  truth(15, 2 * 4) = kNaN;  // l_hip missing at frame 15
  const Annotations a = KeyframesFromTruth(truth, 15);
  ASSERT_EQ(a.keyframes.size(), 3u);
  EXPECT_EQ(a.keyframes[0].frame, 0);
  EXPECT_EQ(a.keyframes[1].frame, 15);
  EXPECT_EQ(a.keyframes[2].frame, 30);
  EXPECT_EQ(a.keyframes[2].points(16, 1), 30.0);
  EXPECT_TRUE(std::isnan(a.keyframes[1].points(4, 0)));
  EXPECT_TRUE(std::isnan(a.keyframes[1].points(4, 1)));  // both coordinates
  EXPECT_TRUE(ValidateAnnotations(a, 31).ok());

  const Annotations b = KeyframesFromTruth(truth.topRows(32 - 2), 10);  // 30 frames
  ASSERT_EQ(b.keyframes.size(), 4u);  // 0, 10, 20, 29
  EXPECT_EQ(b.keyframes[3].frame, 29);
  EXPECT_EQ(KeyframesFromTruth(truth.topRows(1), 15).keyframes.size(), 1u);
}

TEST(Annotations, LimbNamesAreTheEightLimbBones) {
  EXPECT_EQ(LimbNames().size(), 8u);
  EXPECT_EQ(LimbNames().front(), "l_upper_arm");
  EXPECT_EQ(LimbNames().back(), "r_shin");
}

}  // namespace
}  // namespace toonstyle::tracking
