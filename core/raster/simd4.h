// Internal to core/raster: one BGRA pixel as four floats in one SSE register
// (GCC/Clang vector extension), with the 8-bit loads and stores the
// rasterizer and the compositor need. SSE2 (every x86-64 CPU) when
// available, portable scalar code otherwise; both give the same results.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace toonstyle::raster::internal {

using F4 = float __attribute__((vector_size(16)));

// The alpha byte (the fourth in memory) of a pixel read as one 32-bit word.
inline constexpr uint32_t kAlphaMask =
    std::endian::native == std::endian::little ? 0xFF000000u : 0x000000FFu;

// A pixel's four bytes (b, g, r, a in memory order) read as one word.
inline uint32_t LoadWord(const uint8_t* p) {
  uint32_t w;
  std::memcpy(&w, p, 4);
  return w;
}

// The four bytes of a word (memory order) as floats in [0, 255].
inline F4 WordToFloats(uint32_t word) {
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i w = _mm_unpacklo_epi16(
      _mm_unpacklo_epi8(_mm_cvtsi32_si128(static_cast<int32_t>(word)), zero), zero);
  return reinterpret_cast<F4>(_mm_cvtepi32_ps(w));
#else
  uint8_t p[4];
  std::memcpy(p, &word, 4);
  return F4{static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]),
            static_cast<float>(p[3])};
#endif
}

// Four bytes b, g, r, a as floats in [0, 255].
inline F4 LoadBytes(const uint8_t* p) { return WordToFloats(LoadWord(p)); }

// Rounds v (nominally [0, 255]) to the nearest byte, saturating, into p[0..3].
inline void StoreBytes(F4 v, uint8_t* p) {
#if defined(__SSE2__)
  const __m128i i = _mm_cvtps_epi32(reinterpret_cast<__m128>(v));  // round to nearest even
  const __m128i w = _mm_packs_epi32(i, i);
  const int32_t word = _mm_cvtsi128_si32(_mm_packus_epi16(w, w));
  std::memcpy(p, &word, 4);
#else
  for (int k = 0; k < 4; ++k) {
    p[k] = static_cast<uint8_t>(std::clamp(std::nearbyint(v[k]), 0.0f, 255.0f));
  }
#endif
}

inline F4 LoadFloats(const float* p) {
  F4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

inline void StoreFloats(F4 v, float* p) { std::memcpy(p, &v, sizeof(v)); }

// All four lanes set to x.
inline F4 Splat(float x) { return F4{x, x, x, x}; }

}  // namespace toonstyle::raster::internal
