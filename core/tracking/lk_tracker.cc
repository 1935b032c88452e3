#include "core/tracking/lk_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "absl/strings/str_format.h"
#include "core/tracking/interpolate_tracker.h"

namespace toonstyle::tracking {
namespace {

// One direction's tracks: for every frame and key point, where the chain
// that covers it put the point, whether it was still tracked (not lost)
// there, and its confidence.
struct DirectionTracks {
  Eigen::MatrixXd pos;    // #frames by 34
  Eigen::MatrixXd conf;   // #frames by 17, 0 where lost or not covered
  explicit DirectionTracks(int n)
      : pos(Eigen::MatrixXd::Constant(n, kFeatureDim, std::numeric_limits<double>::quiet_NaN())),
        conf(Eigen::MatrixXd::Zero(n, kNumJoints)) {}
};

// Counts tracking steps against the total for progress and cancellation.
class StepProgress {
 public:
  StepProgress(const TrackProgress& progress, long total_steps, int num_frames)
      : progress_(progress), total_steps_(std::max(total_steps, 1L)), num_frames_(num_frames) {}
  // False when the caller cancelled.
  bool Step(std::string_view stage) {
    ++done_;
    if (!progress_) return true;
    const int frames = static_cast<int>(std::min<long>(num_frames_, done_ * num_frames_ / total_steps_));
    return progress_(frames, num_frames_, stage);
  }
  bool Finish() { return !progress_ || progress_(num_frames_, num_frames_, "lk done"); }

 private:
  const TrackProgress& progress_;
  const long total_steps_;
  const int num_frames_;
  long done_ = 0;
};

cv::Mat Gray(const cv::Mat& bgr) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// Per key point, the frames where it is annotated, ascending; and the
// annotated position by frame.
struct KnownPoints {
  std::vector<std::vector<int>> frames;  // [joint] -> frames
  Eigen::MatrixXd points;                // #frames by 34, NaN = not annotated
};

KnownPoints CollectKnown(const Annotations& a, int num_frames) {
  KnownPoints k;
  k.frames.resize(kNumJoints);
  k.points = Eigen::MatrixXd::Constant(num_frames, kFeatureDim,
                                       std::numeric_limits<double>::quiet_NaN());
  for (const Keyframe& key : a.keyframes) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(key.points(j, 0))) continue;
      k.frames[j].push_back(key.frame);
      k.points(key.frame, 2 * j) = key.points(j, 0);
      k.points(key.frame, 2 * j + 1) = key.points(j, 1);
    }
  }
  return k;
}

// The frame where the chain of joint j started at `start` (an annotated
// frame) ends in direction `dir` (+1 forward, -1 backward): the next
// annotated frame of j that way, or the clip's end.
int ChainStop(const std::vector<int>& known, int start, int dir, int num_frames) {
  if (dir > 0) {
    auto it = std::upper_bound(known.begin(), known.end(), start);
    return it == known.end() ? num_frames - 1 : *it;
  }
  auto it = std::lower_bound(known.begin(), known.end(), start);
  return it == known.begin() ? 0 : *std::prev(it);
}

class LkPass {
 public:
  LkPass(const Clip& clip, const LkOptions& o, const KnownPoints& known)
      : clip_(clip), o_(o), known_(known), n_(static_cast<int>(clip.frames.size())),
        criteria_(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.max_iterations, o.epsilon),
        win_(o.window_size, o.window_size) {}

  // Tracking steps of all chains in direction dir.
  long CountSteps(const Annotations& a, int dir) const {
    long steps = 0;
    for (const Keyframe& key : a.keyframes) {
      int reach = key.frame;
      for (int j = 0; j < kNumJoints; ++j) {
        if (std::isnan(key.points(j, 0))) continue;
        const int stop = ChainStop(known_.frames[j], key.frame, dir, n_);
        reach = dir > 0 ? std::max(reach, stop) : std::min(reach, stop);
      }
      steps += std::abs(reach - key.frame);
    }
    return steps;
  }

  // Runs every chain of direction dir into `out`; false when cancelled.
  bool Run(const Annotations& a, int dir, DirectionTracks* out, StepProgress* progress) const {
    for (const Keyframe& key : a.keyframes) {
      if (!RunChain(key, dir, out, progress)) return false;
    }
    return true;
  }

 private:
  struct Active {
    int joint;
    int stop;
    cv::Point2f p;
    double error_sum = 0;
    bool lost = false;
  };

  std::vector<cv::Mat> Pyramid(int f) const {
    std::vector<cv::Mat> pyr;
    cv::buildOpticalFlowPyramid(Gray(clip_.frames[f]), pyr, win_, o_.pyramid_levels, true);
    return pyr;
  }

  bool RunChain(const Keyframe& key, int dir, DirectionTracks* out, StepProgress* progress) const {
    std::vector<Active> active;
    int reach = key.frame;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(key.points(j, 0))) continue;
      const int stop = ChainStop(known_.frames[j], key.frame, dir, n_);
      if (stop == key.frame) continue;
      active.push_back({j, stop, cv::Point2f(static_cast<float>(key.points(j, 0)),
                                             static_cast<float>(key.points(j, 1)))});
      reach = dir > 0 ? std::max(reach, stop) : std::min(reach, stop);
    }
    if (active.empty()) return true;
    const std::string_view stage = dir > 0 ? "lk forward" : "lk backward";
    const float w = static_cast<float>(clip_.frames[0].cols);
    const float h = static_cast<float>(clip_.frames[0].rows);
    std::vector<cv::Mat> prev = Pyramid(key.frame);
    for (int f = key.frame; f != reach; f += dir) {
      const int g = f + dir;
      std::vector<cv::Mat> next = Pyramid(g);
      std::vector<cv::Point2f> from, to, back;
      std::vector<int> which;
      for (int i = 0; i < static_cast<int>(active.size()); ++i) {
        if (active[i].lost || (g - active[i].stop) * dir > 0) continue;
        from.push_back(active[i].p);
        which.push_back(i);
      }
      if (!from.empty()) {
        std::vector<uchar> ok_fwd, ok_back;
        std::vector<float> err;
        cv::calcOpticalFlowPyrLK(prev, next, from, to, ok_fwd, err, win_, o_.pyramid_levels,
                                 criteria_, 0, o_.min_eigen_threshold);
        cv::calcOpticalFlowPyrLK(next, prev, to, back, ok_back, err, win_, o_.pyramid_levels,
                                 criteria_, 0, o_.min_eigen_threshold);
        for (size_t t = 0; t < which.size(); ++t) {
          Active& s = active[which[t]];
          const double fb = std::hypot(back[t].x - from[t].x, back[t].y - from[t].y);
          const bool inside = to[t].x >= 0 && to[t].y >= 0 && to[t].x <= w - 1 && to[t].y <= h - 1;
          if (!ok_fwd[t] || !ok_back[t] || !(fb <= o_.max_fb_error) || !inside) {
            s.lost = true;
          } else {
            s.p = to[t];
            s.error_sum += fb;
          }
        }
      }
      for (const Active& s : active) {
        if ((g - s.stop) * dir > 0) continue;  // this joint's chain has ended
        out->pos(g, 2 * s.joint) = s.p.x;
        out->pos(g, 2 * s.joint + 1) = s.p.y;
        out->conf(g, s.joint) = s.lost ? 0.0 : std::exp(-s.error_sum / o_.fb_confidence_scale);
      }
      prev = std::move(next);
      if (!progress->Step(stage)) return false;
    }
    return true;
  }

  const Clip& clip_;
  const LkOptions& o_;
  const KnownPoints& known_;
  const int n_;
  const cv::TermCriteria criteria_;
  const cv::Size win_;
};

}  // namespace

bool LkOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window_size < 3 || window_size % 2 == 0) return fail("window_size must be odd and >= 3");
  if (pyramid_levels < 0 || pyramid_levels > 8) return fail("pyramid_levels must be in [0, 8]");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(epsilon > 0)) return fail("epsilon must be > 0");
  if (!(min_eigen_threshold >= 0)) return fail("min_eigen_threshold must be >= 0");
  if (!(max_fb_error > 0)) return fail("max_fb_error must be > 0");
  if (!(fb_confidence_scale > 0)) return fail("fb_confidence_scale must be > 0");
  if (!(min_confidence > 0 && min_confidence <= 1)) return fail("min_confidence must be in (0, 1]");
  return true;
}

absl::StatusOr<TrackResult> LkTracker::Track(const Clip& clip, const Annotations& annotations,
                                             const TrackProgress& progress) const {
  std::string error;
  if (!options_.IsValid(&error)) return absl::InvalidArgumentError("lk options: " + error);
  if (auto st = ValidateClip(clip); !st.ok()) return st;
  const int n = static_cast<int>(clip.frames.size());
  if (auto st = ValidateAnnotations(annotations, n); !st.ok()) return st;

  // Where both directions lose a point, the keyframes interpolated.
  auto fallback = InterpolateKeyframes(annotations, n);
  if (!fallback.ok()) return fallback.status();

  const KnownPoints known = CollectKnown(annotations, n);
  LkPass pass(clip, options_, known);
  StepProgress steps(progress, pass.CountSteps(annotations, +1) + pass.CountSteps(annotations, -1),
                     n);
  DirectionTracks fwd(n), bwd(n);
  if (!pass.Run(annotations, +1, &fwd, &steps) || !pass.Run(annotations, -1, &bwd, &steps)) {
    return absl::CancelledError("lk tracking cancelled");
  }

  SkeletonSequence seq;
  seq.space = CoordinateSpace::kImage;
  seq.unit = "px";
  seq.fps = clip.fps;
  seq.image_width = clip.frames[0].cols;
  seq.image_height = clip.frames[0].rows;
  seq.Resize(n);
  for (int j = 0; j < kNumJoints; ++j) {
    const std::vector<int>& kf = known.frames[j];
    if (kf.empty()) continue;
    size_t next = 0;  // first annotated frame >= f
    for (int f = 0; f < n; ++f) {
      while (next < kf.size() && kf[next] < f) ++next;
      if (next < kf.size() && kf[next] == f) {
        seq.set(f, j, Eigen::Vector2d(known.points(f, 2 * j), known.points(f, 2 * j + 1)));
        seq.confidence(f, j) = 1.0;
        continue;
      }
      const bool has_a = next > 0, has_b = next < kf.size();
      // Temporal weights: each keyframe counts more the nearer it is.
      double ta = has_a ? 1.0 : 0.0, tb = has_b ? 1.0 : 0.0;
      if (has_a && has_b) {
        const int a = kf[next - 1], b = kf[next];
        ta = static_cast<double>(b - f) / (b - a);
        tb = 1.0 - ta;
      }
      const double ca = fwd.conf(f, j), cb = bwd.conf(f, j);
      const double wa = ta * ca, wb = tb * cb;
      if (wa + wb > 0) {
        const Eigen::Vector2d pa(fwd.pos(f, 2 * j), fwd.pos(f, 2 * j + 1));
        const Eigen::Vector2d pb(bwd.pos(f, 2 * j), bwd.pos(f, 2 * j + 1));
        Eigen::Vector2d p = Eigen::Vector2d::Zero();
        if (wa > 0) p += wa * pa;
        if (wb > 0) p += wb * pb;
        seq.set(f, j, p / (wa + wb));
        seq.confidence(f, j) = std::max(options_.min_confidence, wa + wb);
      } else if (has_a && has_b) {
        seq.set(f, j, fallback->at(f, j));
        seq.confidence(f, j) = options_.min_confidence;
      } else {
        // One direction only and it lost the point: its last position.
        const DirectionTracks& d = has_a ? fwd : bwd;
        seq.set(f, j, Eigen::Vector2d(d.pos(f, 2 * j), d.pos(f, 2 * j + 1)));
        seq.confidence(f, j) = options_.min_confidence;
      }
    }
  }
  if (!steps.Finish()) return absl::CancelledError("lk tracking cancelled");
  TrackResult result;
  result.sequence = std::move(seq);
  return result;
}

}  // namespace toonstyle::tracking
