// The chunk kernel of row_pass.h compiled with -mavx512f (see
// CMakeLists.txt); RunRowPass only calls it when the CPU (and OS) report
// AVX-512F. For k = 8, 16, 32 it runs a register-blocked kernel on 8-wide
// vectors; any other k falls back to the kernel of row_pass_kernel.inc,
// compiled here with the same flags.
//
// Why blocked: per row the pass is ~1,500 FMAs (g = u VV^T - x V^T: k^2 + kd;
// A^T += x^T u': kd; B += u'^T u': ~k^2/2), i.e. compute-bound. Taking R rows
// at once keeps R x k/8 gradient accumulators in zmm registers (16 for k = 16,
// enough independent chains to hide the FMA latency on two pipes), so each
// load of a row of V V^T, V^T, A^T or B feeds R FMAs instead of two, and the
// scalars of x and u enter the FMAs as broadcast memory operands.
//
// The sums are taken in row order inside a chunk, as in every kernel, so the
// result does not depend on the thread count.
#include "core/factorization/row_pass.h"

#include <algorithm>
#include <cstdint>

#if defined(__AVX512F__)  // CMakeLists.txt adds -mavx512f on x86-64 only
#include <immintrin.h>
#endif

namespace toonstyle::nnsf::internal {
namespace avx512_kernel {
namespace {
constexpr int kMaxRankForKernel = 4 * 256;
constexpr int kMaxD = 256;  // widest X the blocked kernel takes (its tail buffer is on the stack)
#include "core/factorization/row_pass_kernel.inc"

#if defined(__AVX512F__)
typedef double V8 __attribute__((vector_size(64)));

inline V8 Load8(const double* p) {
  V8 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
inline void Store8(double* p, V8 v) { __builtin_memcpy(p, &v, sizeof(v)); }
// Stores of the new codes bypass the cache (non-temporal): U' is n by k, far
// larger than the caches, and only read again by the next pass. This spares
// the read-for-ownership of every destination line, about a fifth of the
// bytes a pass moves (X read, U read, U' written), and the pass is
// memory-bound once the arithmetic is blocked. Eigen only guarantees 16-byte
// alignment, hence the 128-bit form; the write-combining buffers merge
// consecutive ones into full lines.
enum class StoreKind { kPlain, kStream16, kStream64 };

template <StoreKind S>
inline void StoreOut(double* p, V8 v) {
  if constexpr (S == StoreKind::kStream64) {
    _mm512_stream_pd(p, reinterpret_cast<__m512d>(v));
  } else if constexpr (S == StoreKind::kStream16) {
#pragma GCC unroll 4
    for (int h = 0; h < 4; ++h) _mm_stream_pd(p + 2 * h, __m128d{v[2 * h], v[2 * h + 1]});
  } else {
    Store8(p, v);
  }
}

inline V8 Splat8(double s) { return V8{s, s, s, s, s, s, s, s}; }
inline double Sum8(V8 v) {
  return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
}

// Rows x[0..R), u[0..R) (row-major, k = 8 NV columns) of one block: lines
// 1-3 into u_out (first `rows` rows only), then A^T += x^T u', B += u'^T u'
// (upper block triangle). Rows past `rows` must be zero in x and u, so they
// add nothing.
template <int NV, int R, StoreKind S>
inline void Block(const RowPassArgs& a, const double* x, const double* u, double* u_out,
                  int rows, double* at, double* b) {
  constexpr int k = 8 * NV;
  const int d = a.d;
  V8 n[R][NV];
#pragma GCC unroll 32
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) n[r][v] = Load8(u + r * k + 8 * v);
  if (a.xi >= 0) {
    V8 g[R][NV];
#pragma GCC unroll 32
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) g[r][v] = Splat8(0);
    for (int j = 0; j < k; ++j) {  // line 1: u (V V^T)
      V8 m[NV];
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) m[v] = Load8(a.m + j * k + 8 * v);
#pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        const V8 c = Splat8(u[r * k + j]);
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) g[r][v] += c * m[v];
      }
    }
    for (int j = 0; j < d; ++j) {  // line 1: - x V^T
      V8 m[NV];
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) m[v] = Load8(a.vt + j * k + 8 * v);
#pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        const V8 c = Splat8(x[r * d + j]);
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) g[r][v] -= c * m[v];
      }
    }
    const V8 zero = Splat8(0), xi = Splat8(a.xi);
#pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {  // lines 2-3
      V8 s = zero;
      V8 p[NV];
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) {
        p[v] = n[r][v] - xi * g[r][v];
        p[v] = p[v] > zero ? p[v] : zero;
        s += p[v] * p[v];
      }
      const double q = Sum8(s);
      // A row the step would zero out keeps its previous code.
      if (q > 0) {
        const V8 inv = Splat8(1.0 / __builtin_sqrt(q));
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) n[r][v] = p[v] * inv;
      }
      if (r < rows)
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) StoreOut<S>(u_out + r * k + 8 * v, n[r][v]);
    }
  }
  alignas(64) double nb[R * k];  // the new codes again, for scalar broadcasts
#pragma GCC unroll 32
  for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) Store8(nb + r * k + 8 * v, n[r][v]);
  for (int j = 0; j < d; ++j) {  // A^T += x^T u'
    double* aj = at + j * k;
    V8 acc[NV];
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) acc[v] = Load8(aj + 8 * v);
#pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      const V8 c = Splat8(x[r * d + j]);
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) acc[v] += c * n[r][v];
    }
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) Store8(aj + 8 * v, acc[v]);
  }
  for (int j = 0; j < k; ++j) {  // B += u'^T u', upper block triangle (RunRowPass mirrors it)
    double* bj = b + j * k;
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) {
      if (v < j / 8) continue;
      V8 acc = Load8(bj + 8 * v);
#pragma GCC unroll 32
      for (int r = 0; r < R; ++r) acc += Splat8(nb[r * k + j]) * n[r][v];
      Store8(bj + 8 * v, acc);
    }
  }
}

template <int NV, int R, StoreKind S>
void BlockedRows(const RowPassArgs& a, int64_t begin, int64_t end, double* at, double* b) {
  constexpr int k = 8 * NV;
  const int d = a.d;
  auto out = [&](int64_t row) { return a.xi >= 0 ? a.u_out + row * k : nullptr; };
  int64_t r = begin;
  for (; r + R <= end; r += R) Block<NV, R, S>(a, a.x + r * d, a.u + r * k, out(r), R, at, b);
  if (r < end) {  // the last rows of the chunk, zero-padded to a full block
    const int rows = static_cast<int>(end - r);
    double xs[R * kMaxD] = {}, us[R * k] = {};
    std::copy(a.x + r * d, a.x + end * d, xs);
    std::copy(a.u + r * k, a.u + end * k, us);
    Block<NV, R, S>(a, xs, us, out(r), rows, at, b);
  }
  if constexpr (S != StoreKind::kPlain) _mm_sfence();  // order the streamed codes before the join
}

template <int NV, int R>
void BlockedKernel(const RowPassArgs& a, int64_t begin, int64_t end, double* at, double* b) {
  constexpr int k = 8 * NV;
  std::fill(at, at + static_cast<int64_t>(a.d) * k, 0.0);
  std::fill(b, b + k * k, 0.0);
  const auto address = reinterpret_cast<std::uintptr_t>(a.u_out);
  if (a.xi < 0 || address % 16 != 0)
    BlockedRows<NV, R, StoreKind::kPlain>(a, begin, end, at, b);
  else if (address % 64 == 0)
    BlockedRows<NV, R, StoreKind::kStream64>(a, begin, end, at, b);
  else
    BlockedRows<NV, R, StoreKind::kStream16>(a, begin, end, at, b);
}

void ChunkKernelAvx512(const RowPassArgs& a, int64_t begin, int64_t end, double* at,
                       double* b) {
  if (a.d <= kMaxD) {
    switch (a.k) {
      case 8: BlockedKernel<1, 8>(a, begin, end, at, b); return;
      case 16: BlockedKernel<2, 8>(a, begin, end, at, b); return;
      case 32: BlockedKernel<4, 4>(a, begin, end, at, b); return;
      default: break;
    }
  }
  ChunkKernel(a, begin, end, at, b);
}

}  // namespace
ChunkKernelFn Get() { return &ChunkKernelAvx512; }
#else
}  // namespace
// Not compiled for AVX-512 (another architecture): never selected at run
// time, but keep the symbol valid.
ChunkKernelFn Get() { return &ChunkKernel; }
#endif
}  // namespace avx512_kernel
}  // namespace toonstyle::nnsf::internal
