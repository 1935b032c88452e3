// Turns a premultiplied BGRA canvas (mesh_rasterizer.h) into a frame for
// an encoder: BGR over a background colour or image (MP4, GIF), or
// straight-alpha BGRA (PNG with alpha), optionally over a background image.
// Sizes and frame rates are the caller's: the background must already have
// the canvas size.
//
//   BGR:  out = canvas + (1 - canvas.a) * background
//   BGRA: out = canvas over background (if any), un-premultiplied
//
// Thread-safety: reentrant; with num_threads > 1 each call starts and joins
// its own threads (row bands; results identical for any thread count).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "absl/status/status.h"

namespace toonstyle::raster {

enum class CompositeOutput {
  kBgr,   // CV_8UC3, opaque
  kBgra,  // CV_8UC4, straight alpha
};

struct CompositeOptions {
  // What *out becomes.
  CompositeOutput output = CompositeOutput::kBgr;
  // BGR fill under everything for kBgr (under `background` too when that
  // has alpha); unused for kBgra.
  cv::Scalar background_color = cv::Scalar(255, 255, 255);
  // Optional image under the canvas, the canvas's size: CV_8UC3 (BGR) or
  // CV_8UC4 (BGRA, straight alpha). Empty: background_color (kBgr) or
  // transparent (kBgra).
  cv::Mat background;
  // Threads, 1..256; 1 works on the calling thread only.
  int num_threads = 1;

  // True when every field is in range; otherwise fills *error (if non-null)
  // with the name of the offending field and why.
  bool IsValid(std::string* error) const;
};

// Composites `canvas` (CV_32FC4 or CV_8UC4, premultiplied BGRA) into *out,
// which is (re)allocated to the canvas size; an existing *out of the right
// size and type is reused, so a frame loop allocates nothing.
absl::Status CompositeCanvas(const cv::Mat& canvas, const CompositeOptions& options,
                             cv::Mat* out);

}  // namespace toonstyle::raster
