// Palette (palette.h).
#include "core/raster/palette.h"

#include <algorithm>
#include <limits>

namespace toonstyle::raster {
namespace {

constexpr int kBits = 5;
constexpr int kCells = 1 << (3 * kBits);

int Cell(int b, int g, int r) { return ((b >> 3) << (2 * kBits)) | ((g >> 3) << kBits) | (r >> 3); }

// A box of histogram cells (5-bit colours with their pixel counts).
struct Box {
  std::vector<std::pair<int, uint32_t>> cells;  // (cell, count)
  uint64_t pixels = 0;
  int widest_channel = 0, width = 0;

  void Measure() {
    int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
    pixels = 0;
    for (const auto& [cell, count] : cells) {
      const int c[3] = {cell >> (2 * kBits), (cell >> kBits) & 31, cell & 31};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k]);
        hi[k] = std::max(hi[k], c[k]);
      }
      pixels += count;
    }
    width = -1;
    for (int k = 0; k < 3; ++k) {
      if (hi[k] - lo[k] > width) {
        width = hi[k] - lo[k];
        widest_channel = k;
      }
    }
  }
};

int Channel(int cell, int k) { return k == 0 ? cell >> (2 * kBits) : k == 1 ? (cell >> kBits) & 31 : cell & 31; }

}  // namespace

Palette Palette::MedianCut(const std::vector<cv::Mat>& samples, int max_colors) {
  max_colors = std::clamp(max_colors, 2, 256);
  std::vector<uint32_t> histogram(kCells, 0);
  for (const cv::Mat& m : samples) {
    if (m.empty() || m.type() != CV_8UC3) continue;
    for (int y = 0; y < m.rows; ++y) {
      const cv::Vec3b* row = m.ptr<cv::Vec3b>(y);
      for (int x = 0; x < m.cols; ++x) ++histogram[Cell(row[x][0], row[x][1], row[x][2])];
    }
  }
  std::vector<Box> boxes(1);
  for (int c = 0; c < kCells; ++c) {
    if (histogram[c] > 0) boxes[0].cells.emplace_back(c, histogram[c]);
  }
  if (boxes[0].cells.empty()) boxes[0].cells.emplace_back(Cell(255, 255, 255), 1);
  boxes[0].Measure();
  // Split the most populous box that still has width, at its pixel median.
  while (static_cast<int>(boxes.size()) < max_colors) {
    int best = -1;
    for (int i = 0; i < static_cast<int>(boxes.size()); ++i) {
      if (boxes[i].cells.size() < 2 || boxes[i].width == 0) continue;
      if (best < 0 || boxes[i].pixels > boxes[best].pixels) best = i;
    }
    if (best < 0) break;
    Box& box = boxes[best];
    const int k = box.widest_channel;
    std::sort(box.cells.begin(), box.cells.end(),
              [k](const auto& a, const auto& b) { return Channel(a.first, k) < Channel(b.first, k); });
    uint64_t seen = 0;
    size_t cut = 1;
    for (; cut < box.cells.size(); ++cut) {
      seen += box.cells[cut - 1].second;
      if (seen * 2 >= box.pixels) break;
    }
    cut = std::clamp<size_t>(cut, 1, box.cells.size() - 1);
    Box upper;
    upper.cells.assign(box.cells.begin() + static_cast<long>(cut), box.cells.end());
    box.cells.resize(cut);
    box.Measure();
    upper.Measure();
    boxes.push_back(std::move(upper));
  }
  Palette p;
  for (const Box& box : boxes) {
    double sum[3] = {0, 0, 0};
    for (const auto& [cell, count] : box.cells) {
      for (int k = 0; k < 3; ++k) sum[k] += (Channel(cell, k) * 8 + 4) * static_cast<double>(count);
    }
    int bgr[3];
    for (int k = 0; k < 3; ++k) bgr[k] = std::clamp(static_cast<int>(sum[k] / box.pixels + 0.5), 0, 255);
    p.colors_.push_back((static_cast<uint32_t>(bgr[2]) << 16) | (static_cast<uint32_t>(bgr[1]) << 8) |
                        static_cast<uint32_t>(bgr[0]));
  }
  p.lut_.resize(kCells);
  for (int c = 0; c < kCells; ++c) {
    const int b = Channel(c, 0) * 8 + 4, g = Channel(c, 1) * 8 + 4, r = Channel(c, 2) * 8 + 4;
    int best = 0, best_d = std::numeric_limits<int>::max();
    for (int i = 0; i < static_cast<int>(p.colors_.size()); ++i) {
      const int pr = static_cast<int>(p.colors_[i] >> 16) & 255, pg = static_cast<int>(p.colors_[i] >> 8) & 255,
                pb = static_cast<int>(p.colors_[i]) & 255;
      const int d = (pr - r) * (pr - r) + (pg - g) * (pg - g) + (pb - b) * (pb - b);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    p.lut_[c] = static_cast<uint8_t>(best);
  }
  return p;
}

cv::Mat Palette::Index(const cv::Mat& bgr) const {
  cv::Mat out(bgr.rows, bgr.cols, CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) o[x] = lut_[Cell(row[x][0], row[x][1], row[x][2])];
  }
  return out;
}

}  // namespace toonstyle::raster
