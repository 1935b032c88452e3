// core/tracking/lk_tracker.h: a textured shape translated by a known amount
// is tracked to it; points on flat background lose confidence; spineboy_walk
// with keyframes every 15 frames from ground truth stays within a bound.
#include "core/tracking/lk_tracker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/io/rig_clip.h"
#include "core/tracking/interpolate_tracker.h"
#include "tests/support/shared_data.h"

namespace toonstyle::tracking {
namespace {

using ::testing::HasSubstr;

// A disc of smooth texture (sums of sinusoids, so sub-pixel motion needs no
// resampling) centred at `centre`, on a flat background.
cv::Mat TexturedDisc(int w, int h, const Eigen::Vector2d& centre, double radius) {
  cv::Mat img(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = x - centre.x(), v = y - centre.y();
      const double r = std::hypot(u, v);
      const double inside = std::clamp(radius - r + 0.5, 0.0, 1.0);  // 1 px soft edge
      const double tex = 128 + 45 * std::sin(0.31 * u + 0.17 * v) * std::cos(0.23 * v - 0.11 * u) +
                         30 * std::sin(0.07 * u * u / (1 + 0.01 * r * r) + 0.4 * v);
      const double g = inside * tex + (1 - inside) * 40.0;
      const auto c = static_cast<uchar>(std::clamp(g, 0.0, 255.0));
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(c, static_cast<uchar>(255 - c), c);
    }
  }
  return img;
}

struct Synthetic {
  Clip clip;
  Eigen::MatrixXd truth;  // #frames by 34
};

// n frames of the disc moving by `step` px per frame; the 17 key points sit
// inside it on a ring, except key point 16, on the flat background.
Synthetic MovingDisc(int n, const Eigen::Vector2d& step) {
  Synthetic s;
  const Eigen::Vector2d start(70, 80);
  s.truth.resize(n, kFeatureDim);
  for (int f = 0; f < n; ++f) {
    const Eigen::Vector2d c = start + f * step;
    s.clip.frames.push_back(TexturedDisc(240, 180, c, 55));
    for (int j = 0; j < kNumJoints; ++j) {
      const double a = 2 * M_PI * j / 16.0, r = 12 + 2.0 * j;
      Eigen::Vector2d p = c + r * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (j == 16) p = Eigen::Vector2d(225, 12);  // background, never moves
      s.truth(f, 2 * j) = p.x();
      s.truth(f, 2 * j + 1) = p.y();
    }
  }
  s.clip.fps = 24;
  return s;
}

TEST(LkTracker, TranslatedTexturedShapeIsTrackedWithinHalfAPixel) {
  const int n = 21;
  const Synthetic s = MovingDisc(n, Eigen::Vector2d(2.3, 1.1));
  const Annotations a = KeyframesFromTruth(s.truth, n - 1);  // frames 0 and 20
  ASSERT_EQ(a.keyframes.size(), 2u);
  auto r = LkTracker().Track(s.clip, a);
  ASSERT_TRUE(r.ok()) << r.status();
  const SkeletonSequence& seq = r->sequence;
  ASSERT_TRUE(ValidateSequence(seq).ok());
  double worst = 0;
  for (int f = 0; f < n; ++f) {
    for (int j = 0; j < 16; ++j) {
      const double e = (seq.at(f, j) - Eigen::Vector2d(s.truth(f, 2 * j), s.truth(f, 2 * j + 1))).norm();
      worst = std::max(worst, e);
      EXPECT_GT(seq.confidence(f, j), 0.5) << f << " " << j;
    }
  }
  EXPECT_LT(worst, 0.5);
  // The interpolate tracker is exact here too (constant velocity), so check
  // a clip where the shape stops halfway: interpolation is off, LK is not.
  Synthetic stop = MovingDisc(n, Eigen::Vector2d(2.3, 1.1));
  for (int f = 10; f < n; ++f) {
    stop.clip.frames[f] = stop.clip.frames[10];
    stop.truth.row(f) = stop.truth.row(10);
  }
  const Annotations b = KeyframesFromTruth(stop.truth, n - 1);
  auto lk = LkTracker().Track(stop.clip, b);
  auto interp = InterpolateTracker().Track(stop.clip, b);
  ASSERT_TRUE(lk.ok() && interp.ok());
  const Eigen::Vector2d truth10(stop.truth(10, 0), stop.truth(10, 1));
  EXPECT_LT((lk->sequence.at(10, 0) - truth10).norm(), 0.5);
  EXPECT_GT((interp->sequence.at(10, 0) - truth10).norm(), 5.0);
}

TEST(LkTracker, ForwardOnlyAfterTheLastKeyframe) {
  const Synthetic s = MovingDisc(12, Eigen::Vector2d(-1.7, 0.6));
  Annotations a = KeyframesFromTruth(s.truth.topRows(1), 1);  // frame 0 only
  auto r = LkTracker().Track(s.clip, a);
  ASSERT_TRUE(r.ok()) << r.status();
  for (int j = 0; j < 16; ++j) {
    const Eigen::Vector2d t(s.truth(11, 2 * j), s.truth(11, 2 * j + 1));
    EXPECT_LT((r->sequence.at(11, j) - t).norm(), 0.5) << j;
  }
}

TEST(LkTracker, FlatBackgroundPointLosesConfidenceButKeepsKeyframes) {
  const Synthetic s = MovingDisc(9, Eigen::Vector2d(1.0, 1.0));
  const Annotations a = KeyframesFromTruth(s.truth, 8);
  const LkOptions options;
  auto r = LkTracker(options).Track(s.clip, a);
  ASSERT_TRUE(r.ok()) << r.status();
  const SkeletonSequence& seq = r->sequence;
  EXPECT_EQ(seq.confidence(0, 16), 1.0);  // annotated
  EXPECT_EQ(seq.confidence(8, 16), 1.0);
  for (int f = 1; f < 8; ++f) {
    EXPECT_DOUBLE_EQ(seq.confidence(f, 16), options.min_confidence) << f;
    EXPECT_NEAR(seq.points(f, 32), 225, 1e-9);  // lost: the keyframes interpolated
  }
}

TEST(LkTracker, ProgressStagesCancelAndBadOptions) {
  const Synthetic s = MovingDisc(6, Eigen::Vector2d(1.0, 0.0));
  const Annotations a = KeyframesFromTruth(s.truth, 5);
  std::vector<std::string> stages;
  int last_done = 0;
  auto r = LkTracker().Track(s.clip, a, [&](int done, int total, std::string_view stage) {
    EXPECT_EQ(total, 6);
    EXPECT_GE(done, last_done);
    last_done = done;
    if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
    return true;
  });
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(last_done, 6);
  EXPECT_EQ(stages, (std::vector<std::string>{"lk forward", "lk backward", "lk done"}));

  int calls = 0;
  auto cancelled = LkTracker().Track(s.clip, a, [&](int, int, std::string_view) { return ++calls < 2; });
  EXPECT_EQ(cancelled.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 2);

  LkOptions even;
  even.window_size = 20;
  std::string error;
  EXPECT_FALSE(even.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("window_size"));
  EXPECT_THAT(std::string(LkTracker(even).Track(s.clip, a).status().message()),
              HasSubstr("window_size"));
  Annotations outside = a;
  outside.keyframes.back().frame = 6;
  EXPECT_THAT(std::string(LkTracker().Track(s.clip, outside).status().message()),
              HasSubstr("keyframes[1].frame: 6 is outside"));
}

// Per-joint error of `seq` against `truth` over frames that are not
// keyframes: mean, worst, and the share of frames with some point off by
// more than 5% of the character's height.
struct Errors {
  double mean = 0, worst = 0, frames_to_fix = 0, height = 0;
};

Errors Measure(const SkeletonSequence& seq, const Eigen::MatrixXd& truth, const Annotations& a) {
  Errors e;
  for (int f = 0; f < truth.rows(); ++f) {
    double lo = 1e300, hi = -1e300;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(truth(f, 2 * j + 1))) continue;
      lo = std::min(lo, truth(f, 2 * j + 1));
      hi = std::max(hi, truth(f, 2 * j + 1));
    }
    e.height = std::max(e.height, hi - lo);
  }
  std::vector<bool> key(truth.rows(), false);
  for (const auto& k : a.keyframes) key[k.frame] = true;
  int count = 0, frames = 0, bad = 0;
  for (int f = 0; f < truth.rows(); ++f) {
    if (key[f]) continue;
    ++frames;
    bool off = false;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(truth(f, 2 * j))) continue;
      const double d = (seq.at(f, j) - Eigen::Vector2d(truth(f, 2 * j), truth(f, 2 * j + 1))).norm();
      e.mean += d;
      e.worst = std::max(e.worst, d);
      off = off || d > 0.05 * e.height;
      ++count;
    }
    bad += off;
  }
  e.mean /= std::max(count, 1);
  e.frames_to_fix = static_cast<double>(bad) / std::max(frames, 1);
  return e;
}

TEST(LkTracker, SpineboyWalkKeyframesEvery15WithinBound) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/clips/spineboy_walk");
  const std::filesystem::path clip_dir(dir);
  auto truth = io::ReadRigClip(clip_dir, clip_dir.parent_path() / "keypoints17_map.json");
  ASSERT_TRUE(truth.ok()) << truth.status();
  Clip clip;
  for (int f = 0; f < truth->num_frames(); ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "frames/%03d.png", f);
    cv::Mat img = cv::imread((clip_dir / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    clip.frames.push_back(img);
  }
  const Annotations a = KeyframesFromTruth(truth->points, 15);
  auto lk = LkTracker().Track(clip, a);
  auto interp = InterpolateTracker().Track(clip, a);
  ASSERT_TRUE(lk.ok()) << lk.status();
  ASSERT_TRUE(interp.ok()) << interp.status();
  ASSERT_TRUE(ValidateSequence(lk->sequence).ok());
  const Errors e = Measure(lk->sequence, truth->points, a);
  const Errors i = Measure(interp->sequence, truth->points, a);
  std::printf("spineboy_walk every 15: height %.1f px; lk mean %.2f px worst %.2f px, %.0f%% of "
              "frames to fix; interpolate mean %.2f px worst %.2f px, %.0f%%\n",
              e.height, e.mean, e.worst, 100 * e.frames_to_fix, i.mean, i.worst,
              100 * i.frames_to_fix);
  // Measured 2026-12-15: lk mean 4.90 px (worst 83 px, 56% of frames to
  // fix), interpolate 10.27 px (98%), character height 215 px. The bound
  // leaves about 30% margin; the baseline must beat interpolation.
  constexpr double kMeanBoundPx = 6.5;
  EXPECT_LT(e.mean, kMeanBoundPx);
  EXPECT_LT(e.mean, 0.75 * i.mean);
  EXPECT_LT(e.frames_to_fix, i.frames_to_fix);
}

}  // namespace
}  // namespace toonstyle::tracking
