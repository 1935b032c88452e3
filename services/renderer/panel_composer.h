// Side-by-side panels for comparison videos (source | translated | example).
//
// Every panel is a SkeletonRenderer of one sequence at the same width x
// height; the composed frame is the panels left to right, `n * width` wide.
// The video lasts as long as the longest panel; a shorter panel holds its
// last frame. A title is drawn centred in the panel's top margin on a light
// band so that it reads over any background.
//
// Thread-safety: a PanelComposer is immutable after Create(); ComposeFrame
// is const and may be called from several threads.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/raster/skeleton_renderer.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::service {

// Draws `title` centred at the top of `panel` (BGR, modified in place).
void DrawPanelTitle(const std::string& title, cv::Mat* panel);

// Places equally tall BGR images left to right.
cv::Mat ConcatPanels(const std::vector<cv::Mat>& panels);

// Frame index of a panel with `panel_frames` frames at composed frame `f`:
// f itself, or the last frame once the panel has ended.
int HeldFrame(int f, int panel_frames);

class PanelComposer {
 public:
  // One renderer per sequence with `options` (same size for all); titles[i]
  // goes on panel i (missing = none), labels[i] into its corner (missing =
  // none). Errors name the panel: "panels[1]: ...".
  static absl::StatusOr<PanelComposer> Create(
      const std::vector<SkeletonSequence>& sequences,
      const raster::SkeletonRenderOptions& options,
      const std::vector<std::string>& titles,
      const std::vector<std::string>& labels);

  // Frames of the longest panel.
  int num_frames() const { return num_frames_; }
  int num_panels() const { return static_cast<int>(renderers_.size()); }
  // Composed frame f: CV_8UC3, (num_panels * width) x height.
  cv::Mat ComposeFrame(int f) const;

 private:
  PanelComposer() = default;

  std::vector<raster::SkeletonRenderer> renderers_;
  std::vector<std::string> titles_;
  int num_frames_ = 0;
};

}  // namespace toonstyle::service
