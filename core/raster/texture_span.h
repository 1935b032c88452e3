// Internal to the mesh rasterizer (triangle_raster.cc): sampling the
// premultiplied texture and blending into the canvas, pixel by pixel
// (Sample + Blend, for pixels with partial coverage or near the texture's
// border) or a whole fully covered span at once (ShadeFullSpan, the hot
// loop). Not a public API.
//
// Texture coordinates are relative to texel centres (texel (x, y) at
// (x, y)); outside the texture everything is transparent. The span loop
// interpolates with 7-bit weights in 16-bit integers (SSE2); the
// per-pixel path in float; both round to within one 8-bit level.
//
// Thread-safety: pure functions; each writes only the pixels it is given.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

#include "core/raster/simd4.h"

namespace toonstyle::raster::internal {

// Bilinear sample of the premultiplied texture at (u, v), relative to texel
// centres, into *out ([0, 255]); texels outside the texture are
// transparent. False (and *out untouched) when all four texels are
// transparent: premultiplied, they add nothing.
inline bool Sample(const cv::Mat& tex, float u, float v, F4* out) {
  const int w = tex.cols, h = tex.rows;
  // Shifted to >= 0, so that truncation is floor.
  u = std::clamp(u, -2.0f, static_cast<float>(w) + 1.0f) + 2.0f;
  v = std::clamp(v, -2.0f, static_cast<float>(h) + 1.0f) + 2.0f;
  const int iu = static_cast<int>(u), iv = static_cast<int>(v);
  const float au = u - static_cast<float>(iu), av = v - static_cast<float>(iv);
  const int x = iu - 2, y = iv - 2;
  const size_t stride = tex.step[0];
  uint32_t t00, t01, t10, t11;  // texels (x, y), (x+1, y), (x, y+1), (x+1, y+1)
  if (static_cast<unsigned>(x) < static_cast<unsigned>(w - 1) &&
      static_cast<unsigned>(y) < static_cast<unsigned>(h - 1)) {
    const uint8_t* p = tex.data + y * stride + x * 4;
    t00 = LoadWord(p);
    t01 = LoadWord(p + 4);
    t10 = LoadWord(p + stride);
    t11 = LoadWord(p + stride + 4);
  } else {
    auto texel = [&](int tx, int ty) -> uint32_t {
      if (tx < 0 || ty < 0 || tx >= w || ty >= h) return 0;
      return LoadWord(tex.data + ty * stride + tx * 4);
    };
    t00 = texel(x, y);
    t01 = texel(x + 1, y);
    t10 = texel(x, y + 1);
    t11 = texel(x + 1, y + 1);
  }
  if (((t00 | t01 | t10 | t11) & kAlphaMask) == 0) return false;
  const F4 f00 = WordToFloats(t00), f01 = WordToFloats(t01);
  const F4 f10 = WordToFloats(t10), f11 = WordToFloats(t11);
  const F4 top = f00 + (f01 - f00) * au;
  const F4 bottom = f10 + (f11 - f10) * au;
  *out = top + (bottom - top) * av;
  return true;
}

// src over dst for one pixel; s is premultiplied in [0, 255] times coverage.
inline void Blend(F4 s, float* d) {
  s *= 1.0f / 255.0f;
  StoreFloats(s + LoadFloats(d) * (1.0f - s[3]), d);
}

inline void Blend(F4 s, uint8_t* d) {
  StoreBytes(s + LoadBytes(d) * (1.0f - s[3] * (1.0f / 255.0f)), d);
}

#if defined(__SSE2__)
// Bilinear weights of the integer path, in 1/128 texel (pixman's 7 bits):
// the 16-bit products (texel difference times weight) cannot overflow.
constexpr int kWeightBits = 7;

// src over dst with s = four 16-bit premultiplied channels in [0, 255]
// (low half of the register); 8-bit canvas: d (1 - a/255) rounded exactly.
inline void BlendInteger(__m128i s, uint8_t* d) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i dv = _mm_unpacklo_epi8(_mm_cvtsi32_si128(static_cast<int>(LoadWord(d))), zero);
  const __m128i keep = _mm_sub_epi16(_mm_set1_epi16(255), _mm_shufflelo_epi16(s, 0xFF));
  __m128i x = _mm_add_epi16(_mm_mullo_epi16(dv, keep), _mm_set1_epi16(128));  // <= 65153
  x = _mm_srli_epi16(_mm_add_epi16(x, _mm_srli_epi16(x, 8)), 8);              // x / 255
  const __m128i out = _mm_add_epi16(s, x);
  const int word = _mm_cvtsi128_si32(_mm_packus_epi16(out, out));
  std::memcpy(d, &word, 4);
}

inline void BlendInteger(__m128i s, float* d) {
  Blend(reinterpret_cast<F4>(_mm_cvtepi32_ps(_mm_unpacklo_epi16(s, _mm_setzero_si128()))), d);
}
#endif

// Texture coordinates along a row in 16.16 fixed point: at column c,
// u = (u_row + du c) / 2^16 texels (relative to texel centres), the same for
// v; integer and linear, so a span's ends bound all of it exactly.
struct RowCoords {
  int64_t u_row, du, v_row, dv;
  float U(int c) const { return static_cast<float>(static_cast<double>(u_row + du * c) * kInvFixed); }
  float V(int c) const { return static_cast<float>(static_cast<double>(v_row + dv * c) * kInvFixed); }
  static constexpr double kFixed = 65536.0, kInvFixed = 1.0 / kFixed;
};

// Nearest integer of x * 2^16, x clamped far beyond any texture.
inline int64_t ToFixed16(double x) {
  const double f = std::clamp(x, -1e9, 1e9) * RowCoords::kFixed;
  return static_cast<int64_t>(f < 0 ? f - 0.5 : f + 0.5);
}

// Full-coverage pixels [lo, hi) of one row. When the whole span samples
// inside the texture the loop needs neither clamps nor border tests (and
// with SSE2 interpolates in 16-bit integers); otherwise it takes Sample.
template <typename Px>
void ShadeFullSpan(const cv::Mat& tex, const RowCoords& rc, int lo, int hi, Px* row) {
  if (lo >= hi) return;
  const int64_t u_a = rc.u_row + rc.du * lo, u_b = rc.u_row + rc.du * (hi - 1);
  const int64_t v_a = rc.v_row + rc.dv * lo, v_b = rc.v_row + rc.dv * (hi - 1);
  if (tex.cols >= 32767 || tex.rows >= 32767 || std::abs(rc.du) >= (int64_t{1} << 30) ||
      std::abs(rc.dv) >= (int64_t{1} << 30) || std::min(u_a, u_b) < 0 ||
      std::min(v_a, v_b) < 0 || std::max(u_a, u_b) >= (int64_t{tex.cols} - 1) << 16 ||
      std::max(v_a, v_b) >= (int64_t{tex.rows} - 1) << 16) {
    for (int c = lo; c < hi; ++c) {
      F4 s;
      if (Sample(tex, rc.U(c), rc.V(c), &s)) Blend(s, row + 4 * c);
    }
    return;
  }
  // Every step now stays within [0, size - 1) texels and in int32.
  const uint8_t* data = tex.data;
  const size_t stride = tex.step[0];
  int32_t uf = static_cast<int32_t>(u_a), vf = static_cast<int32_t>(v_a);
  const int32_t duf = static_cast<int32_t>(rc.du), dvf = static_cast<int32_t>(rc.dv);
#if defined(__SSE2__)
  constexpr uint64_t kAlphaMask2 = (uint64_t{kAlphaMask} << 32) | kAlphaMask;
  constexpr int kDrop = 16 - kWeightBits;
  constexpr int kWeightMask = (1 << kWeightBits) - 1;
  const __m128i zero = _mm_setzero_si128(), round = _mm_set1_epi16(1 << (kWeightBits - 1));
  for (int c = lo; c < hi; ++c, uf += duf, vf += dvf) {
    const uint8_t* p = data + static_cast<size_t>(vf >> 16) * stride +
                       static_cast<size_t>(uf >> 16) * 4;
    uint64_t top_pair, bottom_pair;  // texels (x, y), (x+1, y) and (x, y+1), (x+1, y+1)
    std::memcpy(&top_pair, p, 8);
    std::memcpy(&bottom_pair, p + stride, 8);
    if (((top_pair | bottom_pair) & kAlphaMask2) == 0) continue;
    const __m128i top = _mm_unpacklo_epi8(_mm_cvtsi64_si128(static_cast<int64_t>(top_pair)), zero);
    const __m128i bottom =
        _mm_unpacklo_epi8(_mm_cvtsi64_si128(static_cast<int64_t>(bottom_pair)), zero);
    const __m128i wv = _mm_set1_epi16(static_cast<int16_t>((vf >> kDrop) & kWeightMask));
    const __m128i wu = _mm_set1_epi16(static_cast<int16_t>((uf >> kDrop) & kWeightMask));
    // Down first (both columns at once), then across; rounded to nearest.
    const __m128i mid = _mm_add_epi16(
        top, _mm_srai_epi16(_mm_add_epi16(_mm_mullo_epi16(_mm_sub_epi16(bottom, top), wv), round),
                            kWeightBits));
    const __m128i right = _mm_unpackhi_epi64(mid, mid);
    const __m128i px = _mm_add_epi16(
        mid, _mm_srai_epi16(_mm_add_epi16(_mm_mullo_epi16(_mm_sub_epi16(right, mid), wu), round),
                            kWeightBits));
    BlendInteger(px, row + 4 * c);
  }
#else
  for (int c = lo; c < hi; ++c, uf += duf, vf += dvf) {
    const uint8_t* p = data + static_cast<size_t>(vf >> 16) * stride +
                       static_cast<size_t>(uf >> 16) * 4;
    const uint32_t t00 = LoadWord(p), t01 = LoadWord(p + 4);
    const uint32_t t10 = LoadWord(p + stride), t11 = LoadWord(p + stride + 4);
    if (((t00 | t01 | t10 | t11) & kAlphaMask) == 0) continue;
    const float au = static_cast<float>(uf & 0xFFFF) * (1.0f / 65536);
    const float av = static_cast<float>(vf & 0xFFFF) * (1.0f / 65536);
    const F4 f00 = WordToFloats(t00), f10 = WordToFloats(t10);
    const F4 top = f00 + (WordToFloats(t01) - f00) * au;
    const F4 bottom = f10 + (WordToFloats(t11) - f10) * au;
    Blend(top + (bottom - top) * av, row + 4 * c);
  }
#endif
}

}  // namespace toonstyle::raster::internal
