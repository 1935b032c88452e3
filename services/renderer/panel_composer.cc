#include "services/renderer/panel_composer.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace toonstyle::service {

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
  cv::Mat white(roi.size(), roi.type(), cv::Scalar(245, 245, 245));
  cv::addWeighted(roi, 0.3, white, 0.7, 0.0, roi);
  const cv::Point origin((panel->cols - size.width) / 2, size.height + 5);
  cv::putText(*panel, title, origin, font, scale, cv::Scalar(20, 20, 20),
              thickness, cv::LINE_AA);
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

absl::StatusOr<PanelComposer> PanelComposer::Create(
    const std::vector<SkeletonSequence>& sequences,
    const raster::SkeletonRenderOptions& options,
    const std::vector<std::string>& titles,
    const std::vector<std::string>& labels) {
  if (sequences.empty()) {
    return absl::InvalidArgumentError("nothing to render: no sequence");
  }
  PanelComposer out;
  // Panels in one coordinate space share one scale, so that body sizes
  // compare across them (e.g. a translation in the target's proportions
  // next to the source); each panel stays centred on its own motion.
  double shared_span = 0;
  bool one_space = true;
  for (const auto& s : sequences) {
    one_space = one_space && s.space == sequences.front().space;
    shared_span = std::max(shared_span, raster::SkeletonRenderer::DataSpan(s));
  }
  for (size_t i = 0; i < sequences.size(); ++i) {
    const std::string name =
        i == 0 ? std::string("sequence") : absl::StrCat("panels[", i - 1, "]");
    if (sequences[i].num_frames() == 0) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": no frames"));
    }
    raster::SkeletonRenderOptions o = options;
    if (sequences.size() > 1 && one_space && o.shared_span <= 0 &&
        !o.keep_image_coordinates) {
      o.shared_span = shared_span;
    }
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
    auto renderer = raster::SkeletonRenderer::Create(sequences[i], o);
    if (!renderer.ok()) {
      return absl::Status(renderer.status().code(),
                          absl::StrCat(name, ": ", renderer.status().message()));
    }
    out.num_frames_ = std::max(out.num_frames_, renderer->num_frames());
    out.renderers_.push_back(std::move(*renderer));
    out.titles_.push_back(std::move(title));
  }
  return out;
}

cv::Mat PanelComposer::ComposeFrame(int f) const {
  std::vector<cv::Mat> panels;
  panels.reserve(renderers_.size());
  for (size_t i = 0; i < renderers_.size(); ++i) {
    cv::Mat img = renderers_[i].RenderFrame(HeldFrame(f, renderers_[i].num_frames()));
    DrawPanelTitle(titles_[i], &img);
    panels.push_back(std::move(img));
  }
  return ConcatPanels(panels);
}

}  // namespace toonstyle::service
