#include "core/raster/skeleton_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

namespace toonstyle::raster {
namespace {

constexpr int kMinSize = 16;
constexpr int kMaxSize = 4096;
// Sub-pixel bits for cv::line / cv::circle, so strokes do not snap to the
// integer grid (visible jitter in videos otherwise).
constexpr int kShift = 4;
constexpr double kShiftScale = 1 << kShift;
// Head circle radius as a fraction of the neck-head bone length: the head
// key point sits near the skull centre, so the skull reaches about that far.
constexpr double kHeadRadiusPerBone = 0.6;

cv::Point Fixed(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x() * kShiftScale)),
          static_cast<int>(std::lround(p.y() * kShiftScale))};
}

bool Present(const Eigen::Vector2d& p) { return std::isfinite(p.x()); }

// The backdrop: background_color, with options.background scaled to fit
// (aspect ratio kept, centred) and alpha-composited when it has alpha.
cv::Mat MakeBackdrop(const SkeletonRenderOptions& o) {
  cv::Mat out(o.height, o.width, CV_8UC3, o.background_color);
  if (o.background.empty()) return out;
  const cv::Mat& bg = o.background;
  const double s = std::min(static_cast<double>(o.width) / bg.cols,
                            static_cast<double>(o.height) / bg.rows);
  const int w = std::max(1, static_cast<int>(std::lround(bg.cols * s)));
  const int h = std::max(1, static_cast<int>(std::lround(bg.rows * s)));
  cv::Mat scaled;
  cv::resize(bg, scaled, cv::Size(w, h), 0, 0,
             s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::Mat roi = out(cv::Rect((o.width - w) / 2, (o.height - h) / 2, w, h));
  if (scaled.channels() == 1) {
    cv::cvtColor(scaled, roi, cv::COLOR_GRAY2BGR);
  } else if (scaled.channels() == 3) {
    scaled.copyTo(roi);
  } else {
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const cv::Vec4b px = scaled.at<cv::Vec4b>(r, c);
        cv::Vec3b& dst = roi.at<cv::Vec3b>(r, c);
        const double a = px[3] / 255.0;
        for (int k = 0; k < 3; ++k) {
          dst[k] = cv::saturate_cast<uchar>(a * px[k] + (1 - a) * dst[k]);
        }
      }
    }
  }
  return out;
}

absl::Status ValidateForRendering(const SkeletonSequence& seq) {
  if (seq.num_frames() == 0) {
    return absl::InvalidArgumentError("skeleton sequence has no frames");
  }
  if (seq.points.cols() != kFeatureDim) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "points must be #frames by %d, got %d by %d", kFeatureDim,
        seq.points.rows(), seq.points.cols()));
  }
  if (seq.confidence.size() != 0 &&
      (seq.confidence.rows() != seq.points.rows() ||
       seq.confidence.cols() != kNumJoints)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "confidence must be empty or #frames by %d (%d by %d), got %d by %d",
        kNumJoints, seq.points.rows(), kNumJoints, seq.confidence.rows(),
        seq.confidence.cols()));
  }
  bool any = false;
  for (int f = 0; f < seq.num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = seq.at(f, j);
      const bool nx = std::isnan(p.x()), ny = std::isnan(p.y());
      if (nx && ny) continue;
      if (nx != ny || !std::isfinite(p.x()) || !std::isfinite(p.y())) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "frame %d, joint %s: non-finite coordinate (%g, %g); a missing "
            "point must be NaN in both coordinates",
            f, kJointNames[j], p.x(), p.y()));
      }
      any = true;
    }
  }
  if (!any) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "all key points of all %d frames are missing; nothing to draw",
        seq.num_frames()));
  }
  return absl::OkStatus();
}

// Median neck-head distance over the frames where both are present, or a
// fraction of the figure size when the head is never seen with the neck.
double HeadBoneLength(const SkeletonSequence& seq, double figure_size) {
  std::vector<double> lengths;
  for (int f = 0; f < seq.num_frames(); ++f) {
    const Eigen::Vector2d n = seq.at(f, Index(Joint::kNeck));
    const Eigen::Vector2d h = seq.at(f, Index(Joint::kHead));
    if (Present(n) && Present(h)) lengths.push_back((h - n).norm());
  }
  if (lengths.empty()) return 0.07 * figure_size;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2,
                   lengths.end());
  return lengths[lengths.size() / 2];
}

}  // namespace

bool SkeletonRenderOptions::IsValid(std::string* error) const {
  auto fail = [error](std::string msg) {
    if (error != nullptr) *error = std::move(msg);
    return false;
  };
  if (width < kMinSize || width > kMaxSize || height < kMinSize ||
      height > kMaxSize) {
    return fail(absl::StrFormat("width/height must be in %d..%d, got %dx%d",
                                kMinSize, kMaxSize, width, height));
  }
  if (for_video && (width % 2 != 0 || height % 2 != 0)) {
    return fail(absl::StrFormat(
        "width/height must be even for video (yuv420p), got %dx%d", width,
        height));
  }
  if (!std::isfinite(stroke_width) || stroke_width < 0 ||
      stroke_width > 0.25 * std::min(width, height)) {
    return fail(absl::StrFormat(
        "stroke_width must be 0 (auto) or in (0, %g], got %g",
        0.25 * std::min(width, height), stroke_width));
  }
  if (!std::isfinite(joint_radius) || joint_radius < 0 ||
      joint_radius > 0.25 * std::min(width, height)) {
    return fail(absl::StrFormat(
        "joint_radius must be 0 (auto) or in (0, %g], got %g",
        0.25 * std::min(width, height), joint_radius));
  }
  if (!std::isfinite(margin) || margin < 0 || margin > 0.45) {
    return fail(absl::StrFormat("margin must be in [0, 0.45], got %g", margin));
  }
  if (!background.empty() &&
      (background.depth() != CV_8U || background.dims != 2 ||
       (background.channels() != 1 && background.channels() != 3 &&
        background.channels() != 4))) {
    return fail(absl::StrFormat(
        "background must be 8-bit with 1, 3 (BGR) or 4 (BGRA) channels, got "
        "depth %d with %d channels",
        background.depth(), background.channels()));
  }
  return true;
}

BoneSide SideOfBone(int child_joint) {
  const std::string_view name = kJointNames[child_joint];
  if (name.starts_with("l_")) return BoneSide::kLeft;
  if (name.starts_with("r_")) return BoneSide::kRight;
  return BoneSide::kCenter;
}

absl::StatusOr<SkeletonRenderer> SkeletonRenderer::Create(
    const SkeletonSequence& sequence, const SkeletonRenderOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) {
    return absl::InvalidArgumentError("render options: " + error);
  }
  if (absl::Status s = ValidateForRendering(sequence); !s.ok()) return s;

  SkeletonRenderer r;
  r.options_ = options;
  r.backdrop_ = MakeBackdrop(options);
  const double short_side = std::min(options.width, options.height);
  r.stroke_ = options.stroke_width > 0 ? options.stroke_width
                                       : std::max(2.0, short_side / 90.0);
  r.joint_radius_ =
      options.joint_radius > 0 ? options.joint_radius : 0.65 * r.stroke_;

  // Bounds over every present point of every frame: one camera for the clip.
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector2d lo(inf, inf), hi(-inf, -inf);
  for (int f = 0; f < sequence.num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = sequence.at(f, j);
      if (!Present(p)) continue;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  const double figure = std::max((hi - lo).maxCoeff(), 1e-9);
  // The head circle reaches past the head point; include it in the bounds.
  const double head_data = kHeadRadiusPerBone * HeadBoneLength(sequence, figure);
  lo.array() -= head_data;
  hi.array() += head_data;
  Eigen::Vector2d span = (hi - lo).cwiseMax(1e-9);
  if (options.shared_span > 0) span = Eigen::Vector2d::Constant(options.shared_span);

  // Everything drawn stays at most `pad` pixels beyond a key point (or the
  // head circle), so shrinking the box by it keeps strokes inside the frame.
  const double pad = std::max(r.stroke_ / 2, 1.6 * r.joint_radius_) + 1.0;
  const double avail_w =
      std::max(1.0, options.width * (1 - 2 * options.margin) - 2 * pad);
  const double avail_h =
      std::max(1.0, options.height * (1 - 2 * options.margin) - 2 * pad);
  double scale = std::min(avail_w / span.x(), avail_h / span.y());
  Eigen::Vector2d centre = 0.5 * (lo + hi);
  const bool y_down = sequence.space == CoordinateSpace::kImage;
  const double cx = 0.5 * options.width, cy = 0.5 * options.height;
  if (options.keep_image_coordinates) {
    if (!y_down || sequence.image_width <= 0 || sequence.image_height <= 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keep_image_coordinates needs a kImage sequence with a known image "
          "size; got space %d, image %dx%d",
          static_cast<int>(sequence.space), sequence.image_width,
          sequence.image_height));
    }
    // Same letterboxing as MakeBackdrop applies to a source-sized backdrop.
    scale = std::min(static_cast<double>(options.width) / sequence.image_width,
                     static_cast<double>(options.height) / sequence.image_height);
    centre = 0.5 * Eigen::Vector2d(sequence.image_width, sequence.image_height);
  }
  r.head_radius_ = std::max(1.6 * r.joint_radius_, head_data * scale);

  r.pixels_.resize(sequence.num_frames());
  for (int f = 0; f < sequence.num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = sequence.at(f, j);
      if (!Present(p)) {
        r.pixels_[f].row(j).setConstant(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      const double dy = (p.y() - centre.y()) * scale;
      r.pixels_[f](j, 0) = cx + (p.x() - centre.x()) * scale;
      r.pixels_[f](j, 1) = y_down ? cy + dy : cy - dy;
    }
  }
  return r;
}

Eigen::Vector2d SkeletonRenderer::PixelAt(int f, int j) const {
  if (f < 0 || f >= num_frames() || j < 0 || j >= kNumJoints) {
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return pixels_[f].row(j).transpose();
}

cv::Mat SkeletonRenderer::RenderFrame(int f) const {
  cv::Mat img = backdrop_.clone();
  if (f < 0 || f >= num_frames()) return img;
  const auto& px = pixels_[f];
  const int thickness = std::max(1, static_cast<int>(std::lround(stroke_)));

  if (options_.draw_trail) {
    std::vector<cv::Point> trail;
    for (int g = 0; g <= f; ++g) {
      const Eigen::Vector2d p = pixels_[g].row(Index(Joint::kPelvis));
      if (Present(p)) trail.push_back(Fixed(p));
    }
    if (trail.size() >= 2) {
      cv::polylines(img, trail, false, cv::Scalar(190, 190, 190),
                    std::max(1, thickness / 3), cv::LINE_AA, kShift);
    }
  }

  // Rear (left) side first, then torso and head, then the front (right).
  for (BoneSide side : {BoneSide::kLeft, BoneSide::kCenter, BoneSide::kRight}) {
    const cv::Scalar color = side == BoneSide::kLeft    ? options_.left_color
                             : side == BoneSide::kRight ? options_.right_color
                                                        : options_.center_color;
    for (int j = 1; j < kNumJoints; ++j) {
      if (SideOfBone(j) != side) continue;
      const Eigen::Vector2d a = px.row(j), b = px.row(kJointParents[j]);
      if (!Present(a) || !Present(b)) continue;
      // LINE_AA thick lines get round caps, so chains join without gaps.
      cv::line(img, Fixed(a), Fixed(b), color, thickness, cv::LINE_AA, kShift);
    }
    for (int j = 0; j < kNumJoints; ++j) {
      if (SideOfBone(j) != side) continue;
      const Eigen::Vector2d p = px.row(j);
      if (!Present(p)) continue;
      if (j == Index(Joint::kHead)) {
        cv::circle(img, Fixed(p), static_cast<int>(head_radius_ * kShiftScale),
                   color, cv::FILLED, cv::LINE_AA, kShift);
      } else {
        cv::circle(img, Fixed(p), static_cast<int>(joint_radius_ * kShiftScale),
                   options_.joint_color, cv::FILLED, cv::LINE_AA, kShift);
      }
    }
  }

  if (!options_.label.empty()) {
    const double font = std::max(0.3, 0.6 * std::min(img.cols, img.rows) / 640);
    int baseline = 0;
    const cv::Size ts = cv::getTextSize(options_.label, cv::FONT_HERSHEY_SIMPLEX,
                                        font, 1, &baseline);
    cv::putText(img, options_.label, cv::Point(6, 6 + ts.height),
                cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  }
  return img;
}

double SkeletonRenderer::DataSpan(const SkeletonSequence& sequence) {
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector2d lo(inf, inf), hi(-inf, -inf);
  bool any = false;
  for (int f = 0; f < sequence.num_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = sequence.at(f, j);
      if (!Present(p)) continue;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      any = true;
    }
  }
  if (!any) return 0;
  const double figure = std::max((hi - lo).maxCoeff(), 1e-9);
  const double head_data = kHeadRadiusPerBone * HeadBoneLength(sequence, figure);
  return (hi - lo).maxCoeff() + 2 * head_data;
}

}  // namespace toonstyle::raster
