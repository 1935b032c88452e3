// Side-by-side panels for comparison videos (source | translated | example):
// each panel draws its own frames (a skeleton, or a drawn character), all at
// one size; the composed frame is the panels left to right. The video lasts
// as long as the longest panel; a shorter panel holds its last frame. A
// title is drawn centred in the panel's top margin on a light band so that
// it reads over any background.
//
// Thread-safety: a PanelComposer is immutable after Create; ComposeFrame is
// const and may be called from several threads.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/deform/deformer.h"
#include "core/raster/character_renderer.h"
#include "core/raster/skeleton_renderer.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::raster {

// One panel's frames: BGR images of one size.
class PanelSource {
 public:
  virtual ~PanelSource() = default;
  virtual int num_frames() const = 0;
  virtual absl::StatusOr<cv::Mat> Frame(int f) const = 0;
};

// Draws `title` centred at the top of `panel` (BGR, modified in place).
void DrawPanelTitle(const std::string& title, cv::Mat* panel);

// Places equally tall BGR images left to right.
cv::Mat ConcatPanels(const std::vector<cv::Mat>& panels);

// Frame index of a panel with `panel_frames` frames at composed frame `f`:
// f itself, or the last frame once the panel has ended.
int HeldFrame(int f, int panel_frames);

class PanelComposer {
 public:
  // Panels as given; titles[i] on panel i (missing = none).
  static absl::StatusOr<PanelComposer> Create(std::vector<std::unique_ptr<PanelSource>> panels,
                                              std::vector<std::string> titles);

  // One skeleton per sequence with `options`; sequences in one coordinate
  // space share one scale (body sizes compare across panels), each centred
  // on its own motion. labels[i] goes into panel i's corner, or into its
  // title when it has one. Errors name the panel: "panels[1]: ...".
  static absl::StatusOr<PanelComposer> Skeletons(const std::vector<SkeletonSequence>& sequences,
                                                 const SkeletonRenderOptions& options,
                                                 const std::vector<std::string>& titles,
                                                 const std::vector<std::string>& labels);

  // The drawn character doing each sequence (deform::RetargetToCharacter),
  // all panels at one scale. depth_ranks: per panel, the parts' depth order
  // per frame of its sequence (deform::FrameDepthRanks), or empty (for all
  // panels, or for one) for the rest order. With options.transparent the
  // frames are BGRA.
  static absl::StatusOr<PanelComposer> Characters(std::shared_ptr<const deform::CharacterDeformer> deformer,
                                                  const std::vector<SkeletonSequence>& sequences,
                                                  const CharacterRenderOptions& options,
                                                  const std::vector<std::string>& titles,
                                                  const std::vector<std::vector<deform::PartRanks>>& depth_ranks = {});

  int num_frames() const { return num_frames_; }
  int num_panels() const { return static_cast<int>(panels_.size()); }
  // Composed frame f: (num_panels * width) x height, CV_8UC3 (CV_8UC4 when
  // the panels draw with alpha).
  absl::StatusOr<cv::Mat> ComposeFrame(int f) const;

 private:
  PanelComposer() = default;
  std::vector<std::shared_ptr<const PanelSource>> panels_;
  std::vector<std::string> titles_;
  int num_frames_ = 0;
};

}  // namespace toonstyle::raster
