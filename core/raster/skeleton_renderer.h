// Draws a SkeletonSequence as a stick figure, one BGR image per frame.
//
// The renderer fits the whole sequence into the image once (bounds over all
// frames, aspect ratio kept, a margin around it), so a character that walks
// or jumps moves inside a fixed camera instead of being re-centred on every
// frame. kWorld and kTemplate sequences are y up and get flipped to image
// rows; kImage sequences are already y down and are only scaled/shifted.
//
// Drawing: limbs are thick anti-aliased strokes with round caps; the left
// side, the right side and the torso/head have their own colors (left is
// drawn first, so in side views the rear limbs sit behind); joints are filled
// circles and the head a larger circle. Missing key points (NaN) and the
// bones touching them are skipped.
//
// Thread-safety: Create() is a pure function. A SkeletonRenderer is
// immutable after Create(); RenderFrame() is const and may be called from
// several threads at once (each call allocates its own image).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::raster {

struct SkeletonRenderOptions {
  // Output image width in pixels, 16..4096.
  int width = 640;
  // Output image height in pixels, 16..4096.
  int height = 640;
  // Limb stroke width in pixels; 0 picks one from the image size.
  double stroke_width = 0;
  // Joint dot radius in pixels; 0 picks one from the stroke width.
  double joint_radius = 0;
  // Optional backdrop, CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA, composited
  // over background_color); scaled to fit the image, aspect ratio kept.
  cv::Mat background;
  // Fill color (BGR) where there is no backdrop.
  cv::Scalar background_color = cv::Scalar(255, 255, 255);
  // Empty border on each side, as a fraction of the image size, in [0, 0.45].
  double margin = 0.08;
  // kImage sequences with a known image size only: map the source image
  // rectangle onto the output the way `background` is mapped (scale to fit,
  // centred) instead of fitting the key points' bounds, so the skeleton
  // lines up with the source frame used as backdrop.
  bool keep_image_coordinates = false;
  // Draws the pelvis path of all frames up to the current one.
  bool draw_trail = false;
  // When > 0: the data extent (largest of width and height, in the
  // sequence's units, head circle included) that fills the frame, instead of
  // this clip's own; panels given the same span share one scale, so body
  // sizes compare across them. Each clip stays centred on its own bounds.
  double shared_span = 0;
  // Text drawn in the top-left corner (e.g. character and motion class).
  std::string label;
  // Requires even width and height (H.264 / yuv420p cannot encode odd ones).
  bool for_video = false;
  // Stroke color (BGR) of the left limbs.
  cv::Scalar left_color = cv::Scalar(205, 120, 30);
  // Stroke color (BGR) of the right limbs.
  cv::Scalar right_color = cv::Scalar(40, 70, 225);
  // Stroke color (BGR) of the torso, neck and head.
  cv::Scalar center_color = cv::Scalar(70, 70, 70);
  // Fill color (BGR) of the joint dots.
  cv::Scalar joint_color = cv::Scalar(30, 30, 30);

  // True when every field is in range; otherwise fills *error (if non-null)
  // with the name of the offending field and why.
  bool IsValid(std::string* error) const;
};

// Which color group a bone belongs to (decided by its child joint).
enum class BoneSide { kLeft, kRight, kCenter };
BoneSide SideOfBone(int child_joint);

class SkeletonRenderer {
 public:
  // Validates options and sequence (InvalidArgument naming the frame/joint or
  // field on failure) and computes the fit transform for all frames.
  static absl::StatusOr<SkeletonRenderer> Create(
      const SkeletonSequence& sequence, const SkeletonRenderOptions& options);

  // The extent Create fits (largest of width and height over all frames,
  // head circle included), for a shared_span across panels; 0 when no point
  // is present.
  static double DataSpan(const SkeletonSequence& sequence);

  // Frame f as a CV_8UC3 BGR image of options.width x options.height.
  // A frame index outside [0, num_frames()) yields the background alone.
  cv::Mat RenderFrame(int f) const;

  int num_frames() const { return static_cast<int>(pixels_.size()); }
  // Image position (x right, y down, pixels) of joint j in frame f; NaN when
  // the point is missing. Exposed so callers/tests can locate limbs.
  Eigen::Vector2d PixelAt(int f, int j) const;
  double stroke_width() const { return stroke_; }
  double joint_radius() const { return joint_radius_; }
  double head_radius() const { return head_radius_; }

 private:
  SkeletonRenderer() = default;

  SkeletonRenderOptions options_;
  cv::Mat backdrop_;  // CV_8UC3, width x height, ready to copy
  // pixels_[f] is 17 by 2: image positions of the joints of frame f.
  std::vector<Eigen::Matrix<double, kNumJoints, 2>> pixels_;
  double stroke_ = 0;
  double joint_radius_ = 0;
  double head_radius_ = 0;
};

}  // namespace toonstyle::raster
