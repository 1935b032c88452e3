// An 8-bit colour palette for GIF output: median cut over sample pixels
// (Heckbert 1982, "Color image quantization for frame buffer display"), and
// a lookup table that maps any BGR colour to its nearest palette entry.
//
// One palette for a whole animation (built from frames spread over it) keeps
// palette indices meaning the same colour in every frame, which GIF's
// frame-difference compression relies on.
//
// Thread-safety: plain values; Index is const and may run concurrently.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace toonstyle::raster {

class Palette {
 public:
  // Up to max_colors (2..256) entries from the pixels of `samples` (CV_8UC3
  // BGR; empty ones skipped). Cartoon frames with few colours get exactly
  // their colours (up to 5-bit precision per channel).
  static Palette MedianCut(const std::vector<cv::Mat>& samples, int max_colors = 256);

  // Entries as 0x00RRGGBB, at most 256.
  const std::vector<uint32_t>& colors() const { return colors_; }

  // CV_8UC1 indices of a CV_8UC3 BGR image.
  cv::Mat Index(const cv::Mat& bgr) const;

 private:
  std::vector<uint32_t> colors_;
  // Nearest entry for every 5-bit-per-channel colour (b >> 3, g >> 3, r >> 3).
  std::vector<uint8_t> lut_;
};

}  // namespace toonstyle::raster
