// PanelComposer (panels.h).
#include "core/raster/panels.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "core/deform/retarget.h"

namespace toonstyle::raster {
namespace {

// A renderer as a panel: SkeletonRenderer or CharacterRenderer.
template <class Renderer>
class RendererPanel final : public PanelSource {
 public:
  explicit RendererPanel(Renderer r) : r_(std::move(r)) {}
  int num_frames() const override { return r_.num_frames(); }
  absl::StatusOr<cv::Mat> Frame(int f) const override { return r_.RenderFrame(f); }

 private:
  Renderer r_;
};

std::string PanelName(size_t i) { return i == 0 ? std::string("sequence") : absl::StrCat("panels[", i - 1, "]"); }

}  // namespace

void DrawPanelTitle(const std::string& title, cv::Mat* panel) {
  if (title.empty() || panel->empty()) return;
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // Scale the text with the panel so 320 px and 1280 px panels both read;
  // shrink further if the title would not fit the width.
  double scale = std::max(0.4, panel->cols / 800.0);
  const int thickness = std::max(1, static_cast<int>(scale * 2));
  int baseline = 0;
  cv::Size size = cv::getTextSize(title, font, scale, thickness, &baseline);
  const int max_w = panel->cols - 8;
  if (size.width > max_w && size.width > 0) {
    scale *= static_cast<double>(max_w) / size.width;
    size = cv::getTextSize(title, font, scale, thickness, &baseline);
  }
  const int band = size.height + baseline + 10;
  cv::Mat roi = (*panel)(cv::Rect(0, 0, panel->cols, std::min(band, panel->rows)));
  cv::Mat white(roi.size(), roi.type(), cv::Scalar(245, 245, 245, 255));  // opaque band on BGRA too
  cv::addWeighted(roi, 0.3, white, 0.7, 0.0, roi);
  const cv::Point origin((panel->cols - size.width) / 2, size.height + 5);
  cv::putText(*panel, title, origin, font, scale, cv::Scalar(20, 20, 20, 255), thickness, cv::LINE_AA);
}

cv::Mat ConcatPanels(const std::vector<cv::Mat>& panels) {
  if (panels.empty()) return {};
  if (panels.size() == 1) return panels.front();
  cv::Mat out;
  cv::hconcat(panels, out);
  return out;
}

int HeldFrame(int f, int panel_frames) {
  if (panel_frames <= 0) return 0;
  return std::min(f, panel_frames - 1);
}

absl::StatusOr<PanelComposer> PanelComposer::Create(std::vector<std::unique_ptr<PanelSource>> panels,
                                                    std::vector<std::string> titles) {
  if (panels.empty()) return absl::InvalidArgumentError("nothing to render: no sequence");
  PanelComposer out;
  for (size_t i = 0; i < panels.size(); ++i) {
    if (panels[i] == nullptr || panels[i]->num_frames() == 0)
      return absl::InvalidArgumentError(absl::StrCat(PanelName(i), ": no frames"));
    out.num_frames_ = std::max(out.num_frames_, panels[i]->num_frames());
    out.panels_.push_back(std::move(panels[i]));
  }
  titles.resize(out.panels_.size());
  out.titles_ = std::move(titles);
  return out;
}

absl::StatusOr<PanelComposer> PanelComposer::Skeletons(const std::vector<SkeletonSequence>& sequences,
                                                       const SkeletonRenderOptions& options,
                                                       const std::vector<std::string>& titles,
                                                       const std::vector<std::string>& labels) {
  if (sequences.empty()) return absl::InvalidArgumentError("nothing to render: no sequence");
  double shared_span = 0;
  bool one_space = true;
  for (const auto& s : sequences) {
    one_space = one_space && s.space == sequences.front().space;
    shared_span = std::max(shared_span, SkeletonRenderer::DataSpan(s));
  }
  std::vector<std::unique_ptr<PanelSource>> panels;
  std::vector<std::string> out_titles;
  for (size_t i = 0; i < sequences.size(); ++i) {
    if (sequences[i].num_frames() == 0) return absl::InvalidArgumentError(absl::StrCat(PanelName(i), ": no frames"));
    SkeletonRenderOptions o = options;
    if (sequences.size() > 1 && one_space && o.shared_span <= 0 && !o.keep_image_coordinates)
      o.shared_span = shared_span;
    std::string title = i < titles.size() ? titles[i] : std::string();
    const std::string label = i < labels.size() ? labels[i] : std::string();
    // The title band covers the renderer's corner label, so a panel with a
    // title carries its label in the title instead.
    if (title.empty()) {
      o.label = label;
    } else {
      o.label.clear();
      if (!label.empty()) title = absl::StrCat(title, " - ", label);
    }
    absl::StatusOr<SkeletonRenderer> r = SkeletonRenderer::Create(sequences[i], o);
    if (!r.ok()) return absl::Status(r.status().code(), absl::StrCat(PanelName(i), ": ", r.status().message()));
    panels.push_back(std::make_unique<RendererPanel<SkeletonRenderer>>(*std::move(r)));
    out_titles.push_back(std::move(title));
  }
  return Create(std::move(panels), std::move(out_titles));
}

absl::StatusOr<PanelComposer> PanelComposer::Characters(std::shared_ptr<const deform::CharacterDeformer> deformer,
                                                        const std::vector<SkeletonSequence>& sequences,
                                                        const CharacterRenderOptions& options,
                                                        const std::vector<std::string>& titles,
                                                        const std::vector<std::vector<deform::PartRanks>>& depth_ranks) {
  if (deformer == nullptr) return absl::InvalidArgumentError("no character");
  if (sequences.empty()) return absl::InvalidArgumentError("nothing to render: no sequence");
  std::vector<Eigen::MatrixXd> kps;
  double scale = options.shared_scale;
  for (size_t i = 0; i < sequences.size(); ++i) {
    absl::StatusOr<Eigen::MatrixXd> kp = deform::RetargetToCharacter(sequences[i], deformer->character());
    if (!kp.ok()) return absl::Status(kp.status().code(), absl::StrCat(PanelName(i), ": ", kp.status().message()));
    if (options.shared_scale <= 0) {
      const double s = CharacterRenderer::FitScale(*deformer, *kp, options);
      scale = i == 0 ? s : std::min(scale, s);
    }
    kps.push_back(*std::move(kp));
  }
  std::vector<std::unique_ptr<PanelSource>> panels;
  for (size_t i = 0; i < sequences.size(); ++i) {
    CharacterRenderOptions o = options;
    o.shared_scale = scale;
    const std::vector<deform::PartRanks> none;
    absl::StatusOr<CharacterRenderer> r =
        CharacterRenderer::Create(deformer, std::move(kps[i]), o, i < depth_ranks.size() ? depth_ranks[i] : none);
    if (!r.ok()) return absl::Status(r.status().code(), absl::StrCat(PanelName(i), ": ", r.status().message()));
    panels.push_back(std::make_unique<RendererPanel<CharacterRenderer>>(*std::move(r)));
  }
  return Create(std::move(panels), titles);
}

absl::StatusOr<cv::Mat> PanelComposer::ComposeFrame(int f) const {
  std::vector<cv::Mat> images;
  images.reserve(panels_.size());
  for (size_t i = 0; i < panels_.size(); ++i) {
    absl::StatusOr<cv::Mat> img = panels_[i]->Frame(HeldFrame(f, panels_[i]->num_frames()));
    if (!img.ok()) return absl::Status(img.status().code(), absl::StrCat(PanelName(i), ": ", img.status().message()));
    cv::Mat panel = *img;  // BGR, or BGRA from a transparent character panel
    DrawPanelTitle(titles_[i], &panel);
    images.push_back(std::move(panel));
  }
  return ConcatPanels(images);
}

}  // namespace toonstyle::raster
