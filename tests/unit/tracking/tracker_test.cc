// core/tracking/tracker.h (registry, clip checks) and the interpolate
// tracker.
#include "core/tracking/tracker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/tracking/interpolate_tracker.h"
#include "core/tracking/lk_tracker.h"

namespace toonstyle::tracking {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Keyframe Key(int frame, double v) {
  Keyframe k;
  k.frame = frame;
  k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, v);
  return k;
}

Clip BlankClip(int n, int w = 32, int h = 24) {
  Clip c;
  for (int i = 0; i < n; ++i) c.frames.emplace_back(h, w, CV_8UC3, cv::Scalar(10, 20, 30));
  c.fps = 12;
  return c;
}

TEST(TrackerRegistry, KnownNamesMakeTrackersOthersAreNotFound) {
  const auto names = KnownTrackers();
  ASSERT_GE(names.size(), 2u);
  EXPECT_EQ(names[0], "interpolate");
  EXPECT_EQ(names[1], "lk");
  for (const auto& n : names) {
    auto t = MakeTracker(n);
    ASSERT_TRUE(t.ok()) << n << ": " << t.status();
    EXPECT_EQ((*t)->name(), n);
  }
  auto bad = MakeTracker("optical");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("'optical'"));
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("interpolate, lk"));
}

TEST(TrackerRegistry, SettingsReachTheOptionsAndBadOnesAreNamed) {
  auto lk = MakeTracker("lk", {{"window_size", 31}, {"max_fb_error", 3.5}});
  ASSERT_TRUE(lk.ok()) << lk.status();
  const auto* lk_tracker = dynamic_cast<const LkTracker*>(lk->get());
  ASSERT_NE(lk_tracker, nullptr);
  EXPECT_EQ(lk_tracker->options().window_size, 31);
  EXPECT_EQ(lk_tracker->options().max_fb_error, 3.5);
  EXPECT_TRUE(MakeTracker("contour", {{"sketch", 0}, {"kinematic_prior", 1}}).ok());
  auto msg = [](std::string_view name, const TrackerSettings& s) {
    return std::string(MakeTracker(name, s).status().message());
  };
  EXPECT_THAT(msg("lk", {{"window", 31}}), HasSubstr("tracker option 'window' is unknown for lk"));
  EXPECT_THAT(msg("lk", {{"window_size", 30.5}}), HasSubstr("whole number"));
  EXPECT_THAT(msg("lk", {{"window_size", 4}}), HasSubstr("window_size"));  // IsValid: odd, >= 3
  EXPECT_THAT(msg("contour", {{"sketch", 2}}), HasSubstr("0 or 1"));
  EXPECT_THAT(msg("contour", {{"control_points", 1}}), HasSubstr("control_points"));
  EXPECT_THAT(msg("contour", {{"edge_weight", NAN}}), HasSubstr("finite"));
  EXPECT_THAT(msg("interpolate", {{"x", 1}}), HasSubstr("its options: none"));
  EXPECT_EQ(MakeTracker("optical", {}).status().code(), absl::StatusCode::kNotFound);
  auto names = TrackerOptionNames("contour");
  ASSERT_TRUE(names.ok());
  EXPECT_THAT(*names, ::testing::Contains("sketch"));
  EXPECT_TRUE(TrackerOptionNames("interpolate")->empty());
}

TEST(ValidateClip, NamesTheBadFrame) {
  EXPECT_TRUE(ValidateClip(BlankClip(3)).ok());
  EXPECT_THAT(std::string(ValidateClip(Clip{}).message()), HasSubstr("no frames"));
  Clip sizes = BlankClip(3);
  sizes.frames[2] = cv::Mat(24, 30, CV_8UC3);
  EXPECT_THAT(std::string(ValidateClip(sizes).message()), HasSubstr("frame 2 is 30 x 24"));
  Clip gray = BlankClip(2);
  gray.frames[1] = cv::Mat(24, 32, CV_8UC1);
  EXPECT_THAT(std::string(ValidateClip(gray).message()), HasSubstr("frame 1: type"));
  Clip fps = BlankClip(2);
  fps.fps = 0;
  EXPECT_THAT(std::string(ValidateClip(fps).message()), HasSubstr("clip.fps"));
}

TEST(InterpolateTracker, LinearBetweenKeyframesAndHeldOutside) {
  Annotations a;
  a.keyframes = {Key(2, 10.0), Key(6, 30.0)};
  auto r = InterpolateTracker().Track(BlankClip(9), a);
  ASSERT_TRUE(r.ok()) << r.status();
  const SkeletonSequence& seq = r->sequence;
  ASSERT_EQ(seq.num_frames(), 9);
  EXPECT_DOUBLE_EQ(seq.points(0, 0), 10.0);  // held before the first
  EXPECT_DOUBLE_EQ(seq.points(2, 5), 10.0);
  EXPECT_DOUBLE_EQ(seq.points(4, 7), 20.0);  // halfway
  EXPECT_DOUBLE_EQ(seq.points(5, 33), 25.0);
  EXPECT_DOUBLE_EQ(seq.points(8, 0), 30.0);  // held after the last
  EXPECT_EQ(seq.confidence(4, 3), 1.0);
  EXPECT_EQ(seq.space, CoordinateSpace::kImage);
  EXPECT_EQ(seq.fps, 12);
  EXPECT_EQ(seq.image_width, 32);
  EXPECT_EQ(seq.image_height, 24);
  EXPECT_TRUE(r->curves.empty());
  EXPECT_TRUE(ValidateSequence(seq).ok());
}

TEST(InterpolateTracker, PointMissingInAKeyframeSkipsThatKeyframe) {
  Annotations a;
  a.keyframes = {Key(0, 0.0), Key(5, 50.0), Key(10, 100.0), Key(12, kNaN)};
  a.keyframes[1].points.row(13).setConstant(kNaN);  // l_wrist unknown at frame 5
  auto seq = InterpolateKeyframes(a, 13);
  ASSERT_TRUE(seq.ok()) << seq.status();
  EXPECT_DOUBLE_EQ(seq->points(5, 2 * 13), 50.0);  // 0 -> 100 over 0..10
  EXPECT_DOUBLE_EQ(seq->points(3, 2 * 13), 30.0);
  EXPECT_DOUBLE_EQ(seq->points(5, 0), 50.0);
  EXPECT_DOUBLE_EQ(seq->points(12, 0), 100.0);  // key 12 is all NaN: held
}

TEST(InterpolateTracker, PointNeverAnnotatedStaysMissing) {
  Annotations a;
  a.keyframes = {Key(1, 3.0)};
  a.keyframes[0].points.row(16).setConstant(kNaN);
  auto seq = InterpolateKeyframes(a, 4);
  ASSERT_TRUE(seq.ok());
  EXPECT_TRUE(std::isnan(seq->points(2, 2 * 16)));
  EXPECT_EQ(seq->confidence(2, 16), 0.0);
  EXPECT_DOUBLE_EQ(seq->points(3, 0), 3.0);
  EXPECT_TRUE(ValidateSequence(*seq).ok());
}

TEST(InterpolateTracker, RejectsBadKeysAndHonoursCancel) {
  EXPECT_EQ(InterpolateKeyframes(Annotations{}, 5).status().code(),
            absl::StatusCode::kInvalidArgument);
  Annotations late;
  late.keyframes = {Key(5, 1.0)};
  EXPECT_THAT(std::string(InterpolateTracker().Track(BlankClip(5), late).status().message()),
              HasSubstr("keyframes[0].frame: 5 is outside the clip's frames [0, 5)"));
  Annotations ok;
  ok.keyframes = {Key(0, 1.0)};
  std::vector<std::string> stages;
  auto cancelled = InterpolateKeyframes(ok, 100, [&](int done, int total, std::string_view stage) {
    stages.emplace_back(stage);
    EXPECT_EQ(total, 100);
    return done < 3;
  });
  EXPECT_EQ(cancelled.status().code(), absl::StatusCode::kCancelled);
  EXPECT_THAT(stages, ElementsAre("interpolate", "interpolate", "interpolate"));
}

}  // namespace
}  // namespace toonstyle::tracking
