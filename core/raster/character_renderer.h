// Frames of a drawn character following a motion (issue 8): per frame the
// deformer's ARAP solve (core/deform/deformer.h), then the textured mesh
// rasterized (mesh_rasterizer.h) in the parts' depth order and composited
// over the background (canvas_composite.h).
//
// Camera: fixed for the whole clip, fitted once (like SkeletonRenderer): the
// key points of every frame, padded by how far the drawing reaches beyond
// its skeleton in the rest pose, fill the frame minus `margin`, aspect kept.
// `shared_scale` lets side-by-side panels share one scale.
//
// Coordinates: the deformer works in the drawing's pixels with pixel
// centres at integers (core/deform/mesh.h); the rasterizer puts centres at
// +0.5 (mesh_rasterizer.h); the conversion happens here.
//
// Thread-safety: immutable after Create; RenderFrame (const) may run from
// several threads at once (each call has its own canvas).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/deform/deformer.h"
#include "core/deform/depth_order.h"
#include "core/deform/limb_model.h"
#include "core/raster/mesh_rasterizer.h"

namespace toonstyle::raster {

struct CharacterRenderOptions {
  int width = 640;   // output size, 16..4096
  int height = 640;
  double margin = 0.08;  // empty border, fraction of the frame, [0, 0.45]
  cv::Scalar background_color = cv::Scalar(255, 255, 255);
  cv::Mat background;    // optional BGR/BGRA image, scaled to fill the frame
  bool transparent = false;  // BGRA frames with alpha (PNG), else BGR
  bool for_video = false;    // requires even width and height
  // > 0: output pixels per drawing pixel, instead of fitting this clip.
  double shared_scale = 0;
  int num_threads = 1;       // rasterizer threads, 1..256
  std::string label;         // drawn in the top-left corner
  // The limbs' Bezier bend (omega, deform/limb_model.h) keyed by frame and
  // interpolated; limbs without keys keep the drawing's fitted omega.
  deform::LimbOmegaKeys limb_keys;

  bool IsValid(std::string* error) const;
};

// Milliseconds of the stages of one frame.
struct FrameTimings {
  double solve_ms = 0, raster_ms = 0, composite_ms = 0;
};

class CharacterRenderer {
 public:
  // keypoints: #frames by 34 in the drawing's pixels (deform::RetargetToCharacter).
  // depth_ranks: the parts' depth order per frame (deform/depth_order.h), one
  // entry per frame, or empty for the rest order throughout.
  static absl::StatusOr<CharacterRenderer> Create(std::shared_ptr<const deform::CharacterDeformer> deformer,
                                                  Eigen::MatrixXd keypoints, const CharacterRenderOptions& options,
                                                  const std::vector<deform::PartRanks>& depth_ranks = {});

  // The scale a clip fits at (output px per drawing px), for shared_scale.
  static double FitScale(const deform::CharacterDeformer& deformer, const Eigen::MatrixXd& keypoints,
                         const CharacterRenderOptions& options);

  int num_frames() const { return static_cast<int>(keypoints_.rows()); }
  double scale() const { return scale_; }

  // Frame f: CV_8UC3 BGR (CV_8UC4 BGRA with transparent).
  absl::StatusOr<cv::Mat> RenderFrame(int f, FrameTimings* timings = nullptr) const;
  // The deformed mesh of frame f in output pixels (rasterizer convention).
  absl::StatusOr<Eigen::MatrixXd> FrameVertices(int f, deform::ArapSolveInfo* info = nullptr) const;

 private:
  CharacterRenderer() = default;
  std::shared_ptr<const deform::CharacterDeformer> deformer_;
  Eigen::MatrixXd keypoints_;
  CharacterRenderOptions options_;
  std::shared_ptr<const MeshRasterPrecomputation> raster_;
  // Triangle draw orders, one per distinct depth order of the clip, and the
  // one each frame uses.
  std::vector<std::vector<int>> orders_;
  std::vector<int> frame_order_;
  cv::Mat background_;  // scaled to the frame, or empty
  double scale_ = 1;
  Eigen::RowVector2d offset_ = Eigen::RowVector2d::Zero();  // output = drawing * scale + offset
};

}  // namespace toonstyle::raster
