#include "core/tracking/contour_tracker.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "core/skeleton/joints.h"
#include "core/tracking/bone_search.h"
#include "core/tracking/contour_image.h"
#include "core/tracking/contour_keypoints.h"
#include "core/tracking/contour_propagate.h"
#include "core/tracking/contour_spline.h"

namespace toonstyle::tracking {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The fit error given to a region carried rigidly with the torso (no fit of
// its own): that of a poor fit, FitQuality 0.5, so a direction that has the
// region and fits it well outweighs it.
constexpr double kFallbackRms = 0.1;
// The key points on no limb, tracked with the torso region; head separately.
// The limb each limb hangs from (LimbBones() order), -1 for the torso.
constexpr int kLimbParent[kNumLimbs] = {-1, 0, -1, 2, -1, 4, -1, 6};
constexpr int kTorsoJoints[] = {Index(Joint::kPelvis), Index(Joint::kSpine),
                                Index(Joint::kThorax), Index(Joint::kNeck)};

void ParallelFor(int n, int threads, const std::function<void(int)>& fn) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (int i = next++; i < n; i = next++) fn(i);
    });
  }
  for (auto& th : pool) th.join();
}

// Seconds per stage, added to from several threads.
class StageClock {
 public:
  template <typename Fn>
  auto Time(const char* stage, Fn&& fn) {
    const auto start = std::chrono::steady_clock::now();
    struct Done {
      StageClock* clock;
      const char* stage;
      std::chrono::steady_clock::time_point start;
      ~Done() {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::lock_guard<std::mutex> lock(clock->mu_);
        clock->seconds_[stage] += s;
      }
    } done{this, stage, start};
    return fn();
  }
  std::map<std::string, double> seconds() const {
    std::lock_guard<std::mutex> lock(mu_);
    return seconds_;
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, double> seconds_;
};

bool Finite(const Eigen::MatrixXd& points, int j) {
  return std::isfinite(points(j, 0)) && std::isfinite(points(j, 1));
}
Eigen::Vector2d Point(const Eigen::MatrixXd& points, int j) { return points.row(j).transpose(); }

// What a keyframe fixes for one limb.
struct KeyLimb {
  LimbCurves curves;
  std::array<double, 4> u{};  // calibration parameters: curve 0 prox, dist; curve 1 prox, dist
  std::array<JointWeights, 2> weights;  // proximal, distal joint
};

struct KeyState {
  int frame = 0;
  Eigen::MatrixXd points;  // 17 by 2
  cv::Mat mask;
  std::array<std::optional<KeyLimb>, kNumLimbs> limbs;
};

std::array<Eigen::Vector2d, 2> LimbJoints(const KeyLimb& key, const LimbCurves& curves) {
  std::array<Eigen::Vector2d, 2> out;
  for (int e = 0; e < 2; ++e) {
    const Eigen::Vector2d p1 = CurvePoint(curves.control[0], key.u[e]);
    const Eigen::Vector2d p2 = CurvePoint(curves.control[1], key.u[2 + e]);
    out[e] = ApplyJointWeights(p1, p2, key.weights[e]);
  }
  return out;
}

LimbCurves Transform(const LimbCurves& c, const Similarity& s) {
  LimbCurves out = c;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < c.control[k].rows(); ++i)
      out.control[k].row(i) = s.Apply(c.control[k].row(i).transpose()).transpose();
  return out;
}

LimbCurves Blend(const LimbCurves& a, const LimbCurves& b, double tau) {
  LimbCurves out;
  for (int k = 0; k < 2; ++k) out.control[k] = (1 - tau) * a.control[k] + tau * b.control[k];
  return out;
}

// Samples across the limb (between and slightly beyond its curves).
Eigen::MatrixXd LimbRegion(const SplineBasis& basis, const LimbCurves& c) {
  const Eigen::MatrixXd x0 = basis.B * c.control[0], x1 = basis.B * c.control[1];
  const double across[] = {-0.2, 0.0, 0.25, 0.5, 0.75, 1.0, 1.2};
  Eigen::MatrixXd pts(x0.rows() * 7, 2);
  int n = 0;
  for (int s = 0; s < x0.rows(); ++s)
    for (double u : across) pts.row(n++) = x0.row(s) + u * (x1.row(s) - x0.row(s));
  return pts;
}

// The weight of the backward propagation at tau: the time blend tau
// (forward 1 - tau) times each direction's fit quality, so a direction that
// lost the region hands over to the other.
double BlendWeight(double tau, double rms_fwd, double rms_bwd) {
  const double wf = (1 - tau) * FitQuality(rms_fwd), wb = tau * FitQuality(rms_bwd);
  return wf + wb > 0 ? wb / (wf + wb) : tau;
}

// Mean of the finite key points `joints` of `b` minus that of `a` (NaN when
// either has none).
Eigen::Vector2d Shift(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                      const std::vector<int>& joints) {
  Eigen::Vector2d sa = Eigen::Vector2d::Zero(), sb = Eigen::Vector2d::Zero();
  int n = 0;
  for (int j : joints) {
    if (!Finite(a, j) || !Finite(b, j)) continue;
    sa += Point(a, j);
    sb += Point(b, j);
    ++n;
  }
  if (n == 0) return Eigen::Vector2d::Constant(kNaN);
  return (sb - sa) / n;
}

// Image regions tracked by a similarity, each carrying some key points: the
// torso (a quarter of the pelvis-neck chain's length around it) with the
// limb roots, the head (0.6 of the neck-head length around the head's
// segment), and each hand and foot (0.35 of its forearm or shin around the
// wrist or ankle: the limb's end seen as a whole, which outlives occlusion
// of the limb by the body better than the outlines do).
struct RegionGroup {
  std::vector<int> chain;      // polyline of key points
  double radius;               // share of the chain's length
  bool end_only;               // region around the chain's last point only
  std::vector<int> estimates;  // key points carried
  bool body = false;           // the torso: tracked first, searched when lost
};

const std::vector<RegionGroup>& RegionGroups() {
  static const auto* groups = new std::vector<RegionGroup>{
      {{std::begin(kTorsoJoints), std::end(kTorsoJoints)}, 0.25, false,
       {Index(Joint::kPelvis), Index(Joint::kSpine), Index(Joint::kThorax), Index(Joint::kNeck),
        Index(Joint::kRHip), Index(Joint::kLHip), Index(Joint::kLShoulder), Index(Joint::kRShoulder)},
       true},
      {{Index(Joint::kNeck), Index(Joint::kHead)}, 0.6, false, {Index(Joint::kHead)}},
      {{Index(Joint::kLElbow), Index(Joint::kLWrist)}, 0.35, true, {Index(Joint::kLWrist)}},
      {{Index(Joint::kRElbow), Index(Joint::kRWrist)}, 0.35, true, {Index(Joint::kRWrist)}},
      {{Index(Joint::kLKnee), Index(Joint::kLAnkle)}, 0.35, true, {Index(Joint::kLAnkle)}},
      {{Index(Joint::kRKnee), Index(Joint::kRAnkle)}, 0.35, true, {Index(Joint::kRAnkle)}},
  };
  return *groups;
}

// The pixels whose motion defines a limb's: the samples across it and the
// foreground within a fifth of the bone length of the bone (more texture
// than the strip between the curves; the Cauchy weights of the fit discount
// what belongs to other parts).
Eigen::MatrixXd LimbTemplatePoints(const SplineBasis& basis, const LimbCurves& c,
                                   const KeyState& key, const LimbBone& bone) {
  const Eigen::MatrixXd across = LimbRegion(basis, c);
  Eigen::MatrixXd bone_line(2, 2);
  bone_line.row(0) = key.points.row(bone.proximal);
  bone_line.row(1) = key.points.row(bone.distal);
  const double radius = std::max(3.0, 0.2 * (bone_line.row(1) - bone_line.row(0)).norm());
  const Eigen::MatrixXd around = RegionAround(key.mask, bone_line, radius, 2);
  Eigen::MatrixXd all(across.rows() + around.rows(), 2);
  all << across, around;
  return all;
}

class ContourTracker : public Tracker {
 public:
  explicit ContourTracker(const ContourOptions& options)
      : options_(options),
        basis_(MakeCatmullRomBasis(options.control_points, options.samples)) {}

  std::string_view name() const override { return "contour"; }

  absl::StatusOr<TrackResult> Track(const Clip& clip, const Annotations& annotations,
                                    const TrackProgress& progress) const override;

 private:
  absl::StatusOr<KeyState> MakeKeyState(const Clip& clip, const Keyframe& key) const;
  // The initial guess of limb l over an interval of T + 1 frames by the
  // articulated search (bone_search.h): its proximal joint per frame from
  // the torso's anchors (anchor_fwd / anchor_bwd, blended by time) or from
  // the searched distal joint of its parent limb (parent_distal), its length
  // interpolated between the keyframes. Fills fwd / bwd with the keyframes'
  // curves carried onto the searched bone, distal with its distal joint per
  // frame, spread with a forward-backward distance standing for the match
  // cost (0.1 h times the cost, so a cost of 0.5 weighs as a 5% h
  // disagreement). False (nothing filled) when a proximal joint is unknown.
  bool SearchLimb(int l, int T, const std::vector<const FrameFeatures*>& frames, const KeyState* ka,
                  const KeyState* kb, const std::vector<Eigen::Vector2d>& anchor_fwd,
                  const std::vector<Eigen::Vector2d>& anchor_bwd,
                  const std::vector<Eigen::Vector2d>* parent_distal, double height,
                  std::vector<LimbCurves>* fwd, std::vector<LimbCurves>* bwd,
                  std::vector<Eigen::Vector2d>* distal,
                  std::vector<std::array<double, 2>>* spread) const;

  ContourOptions options_;
  SplineBasis basis_;
};

absl::StatusOr<KeyState> ContourTracker::MakeKeyState(const Clip& clip, const Keyframe& key) const {
  KeyState state;
  state.frame = key.frame;
  state.points = key.points;
  const cv::Mat& frame = clip.frames[key.frame];
  state.mask = ForegroundMask(frame, EstimateBackground(frame),
                              options_.proposal.background_threshold);
  for (int l = 0; l < kNumLimbs; ++l) {
    const LimbBone& bone = LimbBones()[l];
    if (!Finite(key.points, bone.proximal) || !Finite(key.points, bone.distal)) continue;
    const Eigen::Vector2d a = Point(key.points, bone.proximal), b = Point(key.points, bone.distal);
    if ((b - a).norm() < 2.0) continue;  // a collapsed bone has no outline to follow
    KeyLimb limb;
    const auto annotated = key.limbs.find(bone.name);
    if (annotated != key.limbs.end()) {
      limb.curves = CurvesFromOutline(annotated->second, a, b, basis_);
    } else {
      absl::StatusOr<LimbCurves> proposed =
          ProposeLimbCurves(frame, state.mask, a, b, basis_, options_.proposal);
      if (!proposed.ok()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "keyframe at frame %d, limb %s: %s", key.frame, bone.name, proposed.status().message()));
      }
      limb.curves = *std::move(proposed);
    }
    limb.u = {0.0, 1.0, 0.0, 1.0};
    if (annotated != key.limbs.end() && annotated->second.calibration) {
      // Each calibration point on its nearest curve; proximal or distal by
      // its parameter there.
      const auto& cal = *annotated->second.calibration;
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector2d p = cal.row(i).transpose();
        double best = std::numeric_limits<double>::infinity();
        int best_curve = 0;
        double best_u = 0;
        for (int c = 0; c < 2; ++c) {
          const double u = NearestParameter(basis_, limb.curves.control[c], p);
          const double d = (CurvePoint(limb.curves.control[c], u) - p).norm();
          if (d < best) {
            best = d;
            best_curve = c;
            best_u = u;
          }
        }
        limb.u[2 * best_curve + (best_u < 0.5 ? 0 : 1)] = best_u;
      }
    }
    for (int e = 0; e < 2; ++e) {
      const Eigen::Vector2d p1 = CurvePoint(limb.curves.control[0], limb.u[e]);
      const Eigen::Vector2d p2 = CurvePoint(limb.curves.control[1], limb.u[2 + e]);
      limb.weights[e] = SolveJointWeights(p1, p2, e == 0 ? a : b);
    }
    state.limbs[l] = std::move(limb);
  }
  return state;
}

// The similarity that maps the bone p0 -> d0 onto p1 -> d1.
Similarity BoneSimilarity(const Eigen::Vector2d& p0, const Eigen::Vector2d& d0,
                          const Eigen::Vector2d& p1, const Eigen::Vector2d& d1) {
  const Eigen::Vector2d u = d0 - p0, v = d1 - p1;
  const double n = u.squaredNorm();
  Similarity s;
  s.a = (u.x() * v.x() + u.y() * v.y()) / n;
  s.b = (u.x() * v.y() - u.y() * v.x()) / n;
  s.center = p0;
  s.t = p1 - p0;
  return s;
}

bool ContourTracker::SearchLimb(int l, int T, const std::vector<const FrameFeatures*>& frames,
                                const KeyState* ka, const KeyState* kb,
                                const std::vector<Eigen::Vector2d>& anchor_fwd,
                                const std::vector<Eigen::Vector2d>& anchor_bwd,
                                const std::vector<Eigen::Vector2d>* parent_distal, double height,
                                std::vector<LimbCurves>* fwd, std::vector<LimbCurves>* bwd,
                                std::vector<Eigen::Vector2d>* distal,
                                std::vector<std::array<double, 2>>* spread) const {
  const LimbBone& bone = LimbBones()[l];
  const KeyLimb* la = ka && ka->limbs[l] ? &*ka->limbs[l] : nullptr;
  const KeyLimb* lb = kb && kb->limbs[l] ? &*kb->limbs[l] : nullptr;
  if ((!la && !lb) || T < 1) return false;
  std::vector<Eigen::Vector2d> prox(T + 1, Eigen::Vector2d::Constant(kNaN));
  for (int f = 0; f <= T; ++f) {
    const double tau = static_cast<double>(f) / T;
    if (kLimbParent[l] >= 0) {
      if (parent_distal != nullptr && parent_distal->size() == static_cast<size_t>(T + 1)) {
        prox[f] = (*parent_distal)[f];
      }
    } else if (anchor_fwd[f].allFinite() && anchor_bwd[f].allFinite()) {
      prox[f] = (1 - tau) * anchor_fwd[f] + tau * anchor_bwd[f];
    } else {
      prox[f] = anchor_fwd[f].allFinite() ? anchor_fwd[f] : anchor_bwd[f];
    }
  }
  Eigen::Vector2d pa, da, pb, db;
  if (la) prox[0] = pa = Point(ka->points, bone.proximal), da = Point(ka->points, bone.distal);
  if (lb) prox[T] = pb = Point(kb->points, bone.proximal), db = Point(kb->points, bone.distal);
  for (const Eigen::Vector2d& p : prox) {
    if (!p.allFinite()) return false;
  }
  std::vector<double> length(T + 1);
  for (int f = 0; f <= T; ++f) {
    const double tau = static_cast<double>(f) / T;
    length[f] = la && lb ? (1 - tau) * (da - pa).norm() + tau * (db - pb).norm()
                         : (la ? (da - pa).norm() : (db - pb).norm());
  }
  BoneTemplate ta, tb;
  std::vector<const BoneTemplate*> templates;
  if (la) {
    ta = MakeBoneTemplate(*frames[0], LimbRegion(basis_, la->curves), pa, da);
    templates.push_back(&ta);
  }
  if (lb) {
    tb = MakeBoneTemplate(*frames[T], LimbRegion(basis_, lb->curves), pb, db);
    templates.push_back(&tb);
  }
  const double first = la ? std::atan2(da.y() - pa.y(), da.x() - pa.x()) : kNaN;
  const double last = lb ? std::atan2(db.y() - pb.y(), db.x() - pb.x()) : kNaN;
  const BonePath path = SearchBonePath(frames, prox, length, templates, first, last, options_.bone);
  distal->assign(T + 1, Eigen::Vector2d::Zero());
  spread->assign(T + 1, {0.0, 0.0});
  fwd->assign(T + 1, LimbCurves{});
  bwd->assign(T + 1, LimbCurves{});
  for (int f = 0; f <= T; ++f) {
    const Eigen::Vector2d d =
        prox[f] + length[f] * Eigen::Vector2d(std::cos(path.angle[f]), std::sin(path.angle[f]));
    (*distal)[f] = d;
    if (la) (*fwd)[f] = Transform(la->curves, BoneSimilarity(pa, da, prox[f], d));
    if (lb) (*bwd)[f] = Transform(lb->curves, BoneSimilarity(pb, db, prox[f], d));
    const double s = 0.1 * height * path.cost[f];
    (*spread)[f] = {s, s};
  }
  if (la) (*distal)[0] = da;
  if (lb) (*distal)[T] = db;
  return true;
}

// Accumulates estimates of each key point per frame, each weighted by how
// well its forward and backward propagations agree: 1 / (1 + (d / scale)^2).
struct PointSums {
  PointSums(int n, double distance_scale)
      : scale(distance_scale), sum(n, Eigen::MatrixXd::Zero(kNumJoints, 2)),
        weight(n, Eigen::VectorXd::Zero(kNumJoints)), spread(n, Eigen::VectorXd::Zero(kNumJoints)) {}
  void Add(int f, int j, const Eigen::Vector2d& p, double fb_distance) {
    if (!p.allFinite()) return;
    const double d = fb_distance / scale;
    const double w = 1.0 / (1.0 + d * d);
    sum[f].row(j) += w * p.transpose();
    weight[f](j) += w;
    spread[f](j) += w * fb_distance;
  }
  double scale;
  std::vector<Eigen::MatrixXd> sum;
  std::vector<Eigen::VectorXd> weight, spread;
};

absl::StatusOr<TrackResult> ContourTracker::Track(const Clip& clip, const Annotations& annotations,
                                                  const TrackProgress& progress) const {
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  const int n = static_cast<int>(clip.frames.size());
  if (absl::Status s = ValidateAnnotations(annotations, n); !s.ok()) return s;
  if (annotations.keyframes.empty()) {
    return absl::InvalidArgumentError("annotations.keyframes: the contour tracker needs at least one");
  }
  std::string why;
  if (!options_.IsValid(&why)) return absl::InvalidArgumentError("ContourOptions: " + why);

  // Character height from the keyframes (for confidences).
  double height = 0;
  for (const Keyframe& k : annotations.keyframes) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int j = 0; j < kNumJoints; ++j) {
      if (!Finite(k.points, j)) continue;
      lo = std::min(lo, k.points(j, 1));
      hi = std::max(hi, k.points(j, 1));
    }
    if (hi > lo) height = std::max(height, hi - lo);
  }
  if (height <= 0) height = 0.5 * clip.frames[0].rows;

  // Features on demand, dropped once no later interval needs them.
  // Buffers of released frames are reused (fresh large allocations are
  // slow to fault in).
  StageClock clock;
  std::vector<std::unique_ptr<FrameFeatures>> features(n), pool;
  auto ensure = [&](int lo, int hi) {
    std::vector<int> todo;
    for (int f = lo; f <= hi; ++f) {
      if (features[f]) continue;
      todo.push_back(f);
      if (!pool.empty()) {
        features[f] = std::move(pool.back());
        pool.pop_back();
      } else {
        features[f] = std::make_unique<FrameFeatures>();
      }
    }
    ParallelFor(static_cast<int>(todo.size()), options_.threads, [&](int i) {
      clock.Time("features", [&] { ComputeFeaturesInto(clip.frames[todo[i]], features[todo[i]].get()); });
    });
  };
  std::vector<const FrameFeatures*> view(n, nullptr);
  auto refresh_view = [&] {
    for (int f = 0; f < n; ++f) view[f] = features[f].get();
  };

  TrackResult result;
  result.sequence.Resize(n);
  result.sequence.fps = clip.fps;
  result.sequence.space = CoordinateSpace::kImage;
  result.sequence.unit = "px";
  result.sequence.image_width = clip.frames[0].cols;
  result.sequence.image_height = clip.frames[0].rows;
  result.curves.assign(n, std::vector<Eigen::MatrixXd>(2 * kNumLimbs, Eigen::MatrixXd(0, 2)));
  PointSums sums(n, 0.05 * height);

  const int nk = static_cast<int>(annotations.keyframes.size());
  std::vector<KeyState> keys;
  for (const Keyframe& k : annotations.keyframes) {
    ensure(k.frame, k.frame);
    absl::StatusOr<KeyState> state = MakeKeyState(clip, k);
    if (!state.ok()) return state.status();
    keys.push_back(*std::move(state));
  }

  // Segments: (from key, to key); a missing side (-1) means a one-sided
  // propagation before the first or after the last keyframe.
  struct Segment {
    int a, b;  // key indices or -1
    int lo, hi;  // frames
  };
  std::vector<Segment> segments;
  if (keys.front().frame > 0) segments.push_back({-1, 0, 0, keys.front().frame});
  for (int i = 0; i + 1 < nk; ++i) segments.push_back({i, i + 1, keys[i].frame, keys[i + 1].frame});
  if (keys.back().frame < n - 1) segments.push_back({nk - 1, -1, keys.back().frame, n - 1});

  for (const Segment& seg : segments) {
    ensure(seg.lo, seg.hi);
    refresh_view();
    const int T = seg.hi - seg.lo;
    std::vector<const FrameFeatures*> frames(view.begin() + seg.lo, view.begin() + seg.hi + 1);
    const KeyState* ka = seg.a >= 0 ? &keys[seg.a] : nullptr;
    const KeyState* kb = seg.b >= 0 ? &keys[seg.b] : nullptr;
    std::mutex mu;
    // Tasks: the limbs, then the regions of RegionGroups(). The torso goes
    // first, alone: the others take its motion as a candidate.
    std::vector<Similarity> body_fwd, body_bwd;
    std::array<std::vector<LimbCurves>, kNumLimbs> limb_fwd, limb_bwd;  // initial guesses
    // With options_.bone_search: each limb's distal joint per frame as the
    // search placed it (the anchor of the limb below it); empty otherwise.
    std::array<std::vector<Eigen::Vector2d>, kNumLimbs> searched_distal;
    auto run = [&](int task) {
      if (task < kNumLimbs) {
        const int l = task;
        const KeyLimb* la = ka && ka->limbs[l] ? &*ka->limbs[l] : nullptr;
        const KeyLimb* lb = kb && kb->limbs[l] ? &*kb->limbs[l] : nullptr;
        if (!la && !lb) return;
        std::vector<double> rms_fwd(T + 1, 0.0), rms_bwd(T + 1, 0.0);
        std::vector<LimbCurves>& fwd = limb_fwd[l];
        std::vector<LimbCurves>& bwd = limb_bwd[l];
        fwd.assign(T + 1, LimbCurves{});
        bwd.assign(T + 1, LimbCurves{});
        // The proximal joint per frame as the parent (torso or upper limb)
        // carried it, forward and backward.
        const int parent = kLimbParent[l];
        const int joint = LimbBones()[l].proximal;
        std::vector<Eigen::Vector2d> anchor_fwd(T + 1, Eigen::Vector2d::Constant(kNaN)), anchor_bwd = anchor_fwd;
        for (int f = 0; f <= T; ++f) {
          if (parent < 0) {
            if (la && !body_fwd.empty() && Finite(ka->points, joint)) anchor_fwd[f] = body_fwd[f].Apply(Point(ka->points, joint));
            if (lb && !body_bwd.empty() && Finite(kb->points, joint)) anchor_bwd[f] = body_bwd[f].Apply(Point(kb->points, joint));
          } else {
            const KeyLimb* pa = ka && ka->limbs[parent] ? &*ka->limbs[parent] : nullptr;
            const KeyLimb* pb = kb && kb->limbs[parent] ? &*kb->limbs[parent] : nullptr;
            if (pa && limb_fwd[parent].size() == static_cast<size_t>(T + 1)) anchor_fwd[f] = LimbJoints(*pa, limb_fwd[parent][f])[1];
            if (pb && limb_bwd[parent].size() == static_cast<size_t>(T + 1)) anchor_bwd[f] = LimbJoints(*pb, limb_bwd[parent][f])[1];
          }
        }
        if (la) {
          const RegionTemplate r = MakeTemplate(*frames[0], LimbTemplatePoints(basis_, la->curves, *ka, LimbBones()[l]));
          PropagationHints hints;
          if (kb) hints.end_shift = Shift(ka->points, kb->points, {LimbBones()[l].proximal, LimbBones()[l].distal});
          hints.body = &body_fwd;
          hints.anchors = &anchor_fwd;
          const std::vector<Similarity> s =
              clock.Time("limb propagation", [&] { return PropagateRegion(r, frames, 0, T, hints, &rms_fwd); });
          for (int f = 0; f <= T; ++f) fwd[f] = Transform(la->curves, s[f]);
        }
        if (lb) {
          const RegionTemplate r = MakeTemplate(*frames[T], LimbTemplatePoints(basis_, lb->curves, *kb, LimbBones()[l]));
          PropagationHints hints;
          if (ka) hints.end_shift = Shift(kb->points, ka->points, {LimbBones()[l].proximal, LimbBones()[l].distal});
          hints.body = &body_bwd;
          hints.anchors = &anchor_bwd;
          const std::vector<Similarity> s =
              clock.Time("limb propagation", [&] { return PropagateRegion(r, frames, T, 0, hints, &rms_bwd); });
          for (int f = 0; f <= T; ++f) bwd[f] = Transform(lb->curves, s[f]);
        }
        std::vector<LimbCurves> solved(T + 1);
        std::vector<std::array<double, 2>> spread(T + 1, {0.0, 0.0});
        bool from_search = false;
        if (la && lb) {
          // Levenberg-Marquardt from the propagation's guess and, with
          // bone_search, from the articulated search's; the lower final
          // energy wins (two starts of one objective).
          auto solve = [&](const std::vector<LimbCurves>& gf, const std::vector<LimbCurves>& gb,
                           bool time_blend, IntervalProblem* problem) {
            problem->basis = &basis_;
            problem->frames = frames;
            problem->curves.resize(T + 1);
            for (int f = 0; f <= T; ++f) {
              const double tau = static_cast<double>(f) / T;
              const double w = time_blend ? tau : BlendWeight(tau, rms_fwd[f], rms_bwd[f]);
              problem->curves[f] = Blend(gf[f], gb[f], w);
            }
            problem->curves[0] = la->curves;
            problem->curves[T] = lb->curves;
            return clock.Time("solve", [&] { return SolveInterval(options_.energy, problem).final_cost; });
          };
          IntervalProblem problem;
          const double cost = solve(fwd, bwd, false, &problem);
          for (int f = 0; f <= T; ++f) {
            const auto jf = LimbJoints(*la, fwd[f]), jb = LimbJoints(*lb, bwd[f]);
            spread[f] = {(jf[0] - jb[0]).norm(), (jf[1] - jb[1]).norm()};
          }
          std::vector<LimbCurves> sf, sb;
          std::vector<Eigen::Vector2d> distal;
          std::vector<std::array<double, 2>> search_spread;
          if (options_.bone_search && clock.Time("bone search", [&] {
                return SearchLimb(l, T, frames, ka, kb, anchor_fwd, anchor_bwd,
                                  parent >= 0 ? &searched_distal[parent] : nullptr, height, &sf, &sb,
                                  &distal, &search_spread);
              })) {
            // Where the two guesses agree (every joint within 2% of the
            // height) they lead to the same minimum: one solve is enough.
            double apart = 0;
            for (int f = 1; f < T; ++f) {
              const double tau = static_cast<double>(f) / T;
              const auto jp = LimbJoints(*la, Blend(fwd[f], bwd[f], BlendWeight(tau, rms_fwd[f], rms_bwd[f])));
              const auto js = LimbJoints(*la, Blend(sf[f], sb[f], tau));
              apart = std::max({apart, (jp[0] - js[0]).norm(), (jp[1] - js[1]).norm()});
            }
            IntervalProblem alternative;
            const double alt_cost = apart > 0.02 * height ? solve(sf, sb, true, &alternative) : -1;
            if (apart > 0.02 * height && alt_cost < cost) {
              problem = std::move(alternative);
              fwd = std::move(sf);
              bwd = std::move(sb);
              spread = std::move(search_spread);
              from_search = true;
            }
          }
          solved = std::move(problem.curves);
          // The limb below hangs from this one's solved distal joint.
          searched_distal[l].resize(T + 1);
          for (int f = 0; f <= T; ++f) {
            const double tau = static_cast<double>(f) / T;
            searched_distal[l][f] = (1 - tau) * LimbJoints(*la, solved[f])[1] + tau * LimbJoints(*lb, solved[f])[1];
          }
        } else {
          solved = la ? fwd : bwd;
        }
        std::lock_guard<std::mutex> lock(mu);
        const LimbBone& bone = LimbBones()[l];
        for (int f = 0; f <= T; ++f) {
          const int frame = seg.lo + f;
          for (int c = 0; c < 2; ++c) result.curves[frame][2 * l + c] = basis_.B * solved[f].control[c];
          const double tau = static_cast<double>(f) / T;
          std::array<Eigen::Vector2d, 2> joints;
          if (la && lb) {
            const auto ja = LimbJoints(*la, solved[f]), jb = LimbJoints(*lb, solved[f]);
            for (int e = 0; e < 2; ++e) joints[e] = (1 - tau) * ja[e] + tau * jb[e];
          } else {
            joints = LimbJoints(la ? *la : *lb, solved[f]);
          }
          // A searched limb's proximal joint is where its parent put it:
          // no evidence of its own.
          if (!from_search) sums.Add(frame, bone.proximal, joints[0], spread[f][0]);
          sums.Add(frame, bone.distal, joints[1], spread[f][1]);
        }
        return;
      }
      // Region tasks: torso, head, then the four limb ends (hands, feet).
      const RegionGroup& group = RegionGroups()[task - kNumLimbs];
      const std::vector<int>& joints = group.estimates;
      auto region_of = [&](const KeyState& k) -> std::optional<RegionTemplate> {
        Eigen::MatrixXd poly(0, 2);
        for (int j : group.chain) {
          if (!Finite(k.points, j)) continue;
          poly.conservativeResize(poly.rows() + 1, 2);
          poly.row(poly.rows() - 1) = k.points.row(j);
        }
        if (poly.rows() < 2) return std::nullopt;
        double length = 0;
        for (int i = 0; i + 1 < poly.rows(); ++i) length += (poly.row(i + 1) - poly.row(i)).norm();
        // A limb end: the region around the end point only.
        if (group.end_only) poly = poly.bottomRows(1).eval();
        const double radius = std::max(4.0, group.radius * length);
        const Eigen::MatrixXd pts = RegionAround(k.mask, poly, radius, group.end_only ? 2 : 3);
        if (pts.rows() < 8) return std::nullopt;
        return MakeTemplate(*view[k.frame], pts);
      };
      std::optional<RegionTemplate> ra = ka ? region_of(*ka) : std::nullopt;
      std::optional<RegionTemplate> rb = kb ? region_of(*kb) : std::nullopt;
      std::vector<Similarity> sa, sb;
      std::vector<double> rms_fwd(T + 1, 0.0), rms_bwd(T + 1, 0.0);
      if (ra) {
        PropagationHints hints;
        if (kb) hints.end_shift = Shift(ka->points, kb->points, group.chain);
        hints.search = group.body;
        hints.body = group.body ? nullptr : &body_fwd;
        sa = clock.Time("regions", [&] { return PropagateRegion(*ra, frames, 0, T, hints, &rms_fwd); });
        if (group.body) body_fwd = sa;
      }
      if (rb) {
        PropagationHints hints;
        if (ka) hints.end_shift = Shift(kb->points, ka->points, group.chain);
        hints.search = group.body;
        hints.body = group.body ? nullptr : &body_bwd;
        sb = clock.Time("regions", [&] { return PropagateRegion(*rb, frames, T, 0, hints, &rms_bwd); });
        if (group.body) body_bwd = sb;
      }
      // A keyframe whose region has no pixels (the head outside the frame)
      // still has the point: it moves with the torso from there, so that
      // the direction that has the region is checked against something.
      if (options_.rigid_fallback && !group.body) {
        if (!ra && ka && rb && body_fwd.size() == static_cast<size_t>(T + 1)) {
          sa = body_fwd;
          rms_fwd = std::vector<double>(T + 1, kFallbackRms);
        }
        if (!rb && kb && ra && body_bwd.size() == static_cast<size_t>(T + 1)) {
          sb = body_bwd;
          rms_bwd = std::vector<double>(T + 1, kFallbackRms);
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      for (int f = 0; f <= T; ++f) {
        const double tau = T > 0 ? static_cast<double>(f) / T : 0.0;
        for (int j : joints) {
          const bool has_a = !sa.empty() && Finite(ka->points, j), has_b = !sb.empty() && Finite(kb->points, j);
          if (!has_a && !has_b) continue;
          const Eigen::Vector2d pa = has_a ? sa[f].Apply(Point(ka->points, j)) : Eigen::Vector2d();
          const Eigen::Vector2d pb = has_b ? sb[f].Apply(Point(kb->points, j)) : Eigen::Vector2d();
          if (has_a && has_b) {
            const double w = BlendWeight(tau, rms_fwd[f], rms_bwd[f]);
            sums.Add(seg.lo + f, j, (1 - w) * pa + w * pb, (pa - pb).norm());
          } else {
            sums.Add(seg.lo + f, j, has_a ? pa : pb, 0.0);
          }
        }
      }
    };
    // Down the kinematic chain: the torso, then the upper limbs (and the
    // head), then the lower limbs (and the hands and feet).
    run(kNumLimbs);  // RegionGroups()[0], the torso
    std::vector<int> upper = {kNumLimbs + 1}, lower;
    for (int l = 0; l < kNumLimbs; ++l) (kLimbParent[l] < 0 ? upper : lower).push_back(l);
    for (int t = kNumLimbs + 2; t < kNumLimbs + static_cast<int>(RegionGroups().size()); ++t) lower.push_back(t);
    for (const std::vector<int>* phase : {&upper, &lower}) {
      ParallelFor(static_cast<int>(phase->size()), options_.threads, [&](int i) { run((*phase)[i]); });
    }
    // A frame shared by two segments (a keyframe) is summed twice; that is
    // an average of equal-weight estimates, and annotated points override it.
    for (int f = 0; f < seg.hi; ++f) {  // seg.hi starts the next segment
      if (features[f]) pool.push_back(std::move(features[f]));
    }
    if (progress && !progress(seg.hi + 1, n, "contour")) {
      return absl::CancelledError("contour tracking cancelled");
    }
  }

  const double scale = 0.05 * height;
  for (int f = 0; f < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (sums.weight[f](j) <= 0) continue;
      const Eigen::Vector2d p = sums.sum[f].row(j).transpose() / sums.weight[f](j);
      result.sequence.set(f, j, p);
      const double d = sums.spread[f](j) / sums.weight[f](j) / scale;
      result.sequence.confidence(f, j) = std::max(0.05, 1.0 / (1.0 + d * d));
    }
  }
  for (const KeyState& k : keys) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (!Finite(k.points, j)) continue;
      result.sequence.set(k.frame, j, Point(k.points, j));
      result.sequence.confidence(k.frame, j) = 1.0;
    }
  }
  if (options_.kinematic_prior) {
    // Between consecutive keyframes: bone lengths and joint angles from the
    // keyframes where the tracked points are unsure (contour_keypoints.h).
    for (int i = 0; i + 1 < nk; ++i) {
      const int lo = keys[i].frame, T = keys[i + 1].frame - lo;
      std::vector<Eigen::MatrixXd> pts(T + 1, Eigen::MatrixXd(kNumJoints, 2));
      std::vector<Eigen::VectorXd> conf(T + 1, Eigen::VectorXd(kNumJoints));
      for (int f = 0; f <= T; ++f) {
        for (int j = 0; j < kNumJoints; ++j) {
          pts[f].row(j) = result.sequence.at(lo + f, j).transpose();
          conf[f](j) = result.sequence.confidence(lo + f, j);
        }
      }
      clock.Time("key points", [&] {
        ApplyKinematicPrior(keys[i].points, keys[i + 1].points, conf, &pts,
                            Eigen::Vector2d(clip.frames[0].cols, clip.frames[0].rows));
      });
      for (int f = 1; f < T; ++f)
        for (int j = 0; j < kNumJoints; ++j) result.sequence.set(lo + f, j, Point(pts[f], j));
    }
  }
  result.stage_seconds = clock.seconds();
  return result;
}

}  // namespace

bool ContourOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (control_points < 3 || control_points > 32) return fail("control_points must be in [3, 32]");
  if (samples < control_points) return fail("samples must be >= control_points");
  if (threads < 1) return fail("threads must be >= 1");
  const EnergyOptions& e = energy;
  for (double w : {e.shape_weight, e.keyframe_shape_weight, e.edge_weight, e.appearance_weight,
                   e.sketch_weight, e.color_weight}) {
    if (!(w >= 0) || !std::isfinite(w)) return fail("energy weights must be finite and >= 0");
  }
  if (e.max_iterations < 0) return fail("energy.max_iterations must be >= 0");
  if (bone.bins < 8 || bone.bins > 3600) return fail("bone.bins must be in [8, 3600]");
  for (double v : {bone.truncation, bone.step_scale, bone.max_step}) {
    if (!(v > 0) || !std::isfinite(v)) return fail("bone.truncation, step_scale and max_step must be finite and > 0");
  }
  if (!(bone.smoothness >= 0) || !std::isfinite(bone.smoothness)) return fail("bone.smoothness must be finite and >= 0");
  if (proposal.stations < 2) return fail("proposal.stations must be >= 2");
  if (!(proposal.start >= 0 && proposal.start < proposal.end && proposal.end <= 1)) {
    return fail("proposal.start and end must satisfy 0 <= start < end <= 1");
  }
  return true;
}

std::unique_ptr<Tracker> MakeContourTracker(const ContourOptions& options) {
  return std::make_unique<ContourTracker>(options);
}

}  // namespace toonstyle::tracking
