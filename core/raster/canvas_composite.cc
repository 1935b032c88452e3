#include "core/raster/canvas_composite.h"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include <opencv2/core/check.hpp>

#include "absl/strings/str_format.h"
#include "core/raster/mesh_rasterizer.h"
#include "core/raster/parallel_tasks.h"
#include "core/raster/simd4.h"

namespace toonstyle::raster {
namespace {

using internal::F4;

constexpr int kMaxThreads = 256;
constexpr int kBandsPerThread = 4;

// One canvas pixel, premultiplied, in [0, 255].
inline F4 CanvasPixel(const float* p) { return internal::LoadFloats(p) * 255.0f; }
inline F4 CanvasPixel(const uint8_t* p) { return internal::LoadBytes(p); }

// Rows [row0, row1) of the composite for one canvas pixel type; all values
// premultiplied in [0, 255] until the store.
template <typename Px>
void CompositeRows(const cv::Mat& canvas, const CompositeOptions& o, int row0, int row1,
                   cv::Mat* out) {
  const bool bgr = o.output == CompositeOutput::kBgr;
  const F4 fill = bgr ? F4{static_cast<float>(o.background_color[0]),
                           static_cast<float>(o.background_color[1]),
                           static_cast<float>(o.background_color[2]), 255.0f}
                      : F4{0, 0, 0, 0};
  const int bg_channels = o.background.empty() ? 0 : o.background.channels();
  uint8_t fill_px[4];
  internal::StoreBytes(fill, fill_px);
  for (int r = row0; r < row1; ++r) {
    const Px* src = canvas.ptr<Px>(r);
    const uint8_t* bg = bg_channels ? o.background.ptr<uint8_t>(r) : nullptr;
    uint8_t* dst = out->ptr<uint8_t>(r);
    for (int c = 0; c < canvas.cols; ++c, src += 4) {
      if constexpr (std::is_same_v<Px, uint8_t>) {
        // Fast paths, bit-identical to the general one: nothing drawn over
        // a plain colour, or an opaque pixel.
        if (bg_channels == 0 && (src[3] == 0 || src[3] == 255)) {
          if (bgr) {
            if (src[3] == 0) {
              std::memcpy(dst, fill_px, 3);
            } else {
              std::memcpy(dst, src, 3);
            }
            dst += 3;
          } else {
            if (src[3] == 0) {
              std::memset(dst, 0, 4);
            } else {
              std::memcpy(dst, src, 4);
            }
            dst += 4;
          }
          if (bg != nullptr) bg += bg_channels;
          continue;
        }
      }
      F4 under = fill;
      if (bg_channels == 3) {
        const uint8_t px[4] = {bg[0], bg[1], bg[2], 255};
        under = internal::LoadBytes(px);
        bg += 3;
      } else if (bg_channels == 4) {
        const uint8_t px[4] = {bg[0], bg[1], bg[2], 255};
        const float a = bg[3] * (1.0f / 255.0f);
        under = internal::LoadBytes(px) * a + fill * (1.0f - a);
        bg += 4;
      }
      const F4 s = CanvasPixel(src);
      F4 v = s + under * (1.0f - s[3] * (1.0f / 255.0f));
      uint8_t px[4];
      if (bgr) {
        internal::StoreBytes(v, px);
        std::memcpy(dst, px, 3);
        dst += 3;
      } else {
        const float a = v[3];
        v *= a > 0 ? 255.0f / a : 0.0f;  // straight colour
        v[3] = a;
        internal::StoreBytes(v, dst);
        dst += 4;
      }
    }
  }
}

}  // namespace

bool CompositeOptions::IsValid(std::string* error) const {
  std::string e;
  if (num_threads < 1 || num_threads > kMaxThreads) {
    e = absl::StrFormat("num_threads = %d is outside [1, %d]", num_threads, kMaxThreads);
  } else if (!background.empty() && background.type() != CV_8UC3 &&
             background.type() != CV_8UC4) {
    e = absl::StrFormat("background must be CV_8UC3 or CV_8UC4, got %s",
                        cv::typeToString(background.type()));
  } else {
    for (int k = 0; k < 3; ++k) {
      if (!(background_color[k] >= 0 && background_color[k] <= 255)) {
        e = absl::StrFormat("background_color[%d] = %g is outside [0, 255]", k,
                            background_color[k]);
        break;
      }
    }
  }
  if (error != nullptr) *error = e;
  return e.empty();
}

absl::Status CompositeCanvas(const cv::Mat& canvas, const CompositeOptions& options,
                             cv::Mat* out) {
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError("options: " + error);
  if (out == nullptr) return absl::InvalidArgumentError("out is null");
  if (absl::Status s = ValidateCanvas(canvas); !s.ok()) return s;
  if (!options.background.empty() && options.background.size() != canvas.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "background is %d x %d but the canvas is %d x %d (scale it first)",
        options.background.cols, options.background.rows, canvas.cols, canvas.rows));
  }
  if (out->data == canvas.data) return absl::InvalidArgumentError("out is the canvas");
  out->create(canvas.rows, canvas.cols,
              options.output == CompositeOutput::kBgr ? CV_8UC3 : CV_8UC4);
  const int threads = std::min(options.num_threads, canvas.rows);
  const int bands = threads == 1 ? 1 : std::min(canvas.rows, threads * kBandsPerThread);
  auto band = [&](int b) {
    const int row0 = static_cast<int>(int64_t{canvas.rows} * b / bands);
    const int row1 = static_cast<int>(int64_t{canvas.rows} * (b + 1) / bands);
    if (canvas.depth() == CV_32F) {
      CompositeRows<float>(canvas, options, row0, row1, out);
    } else {
      CompositeRows<uint8_t>(canvas, options, row0, row1, out);
    }
  };
  internal::RunTaskPhases(threads, {{bands, band}});
  return absl::OkStatus();
}

}  // namespace toonstyle::raster
