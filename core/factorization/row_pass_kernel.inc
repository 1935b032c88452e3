// Body of the chunk kernel of row_pass.h, included once per instruction set
// by row_pass_generic.cc and row_pass_avx2.cc inside their own namespace.
// Deliberately free of Eigen and other inline templates: the two copies are
// compiled with different -m flags and must not share (ODR-merge) code.
//
// Rows are taken in pairs so each load of V^T, V V^T or A^T feeds two FMAs;
// with K known at compile time the codes and gradients of both rows stay in
// registers.

static inline double MaxZero(double v) { return v > 0 ? v : 0; }

template <int K>
static void KernelImpl(const RowPassArgs& a, int64_t begin, int64_t end, double* at,
                       double* b) {
  constexpr int kCap = K > 0 ? K : kMaxRankForKernel;
  const int k = K > 0 ? K : a.k;
  const int d = a.d;
  for (int i = 0; i < d * k; ++i) at[i] = 0;
  for (int i = 0; i < k * k; ++i) b[i] = 0;
  const bool update = a.xi >= 0;
  alignas(64) double g0[kCap], g1[kCap], n0[kCap], n1[kCap];
  for (int64_t r = begin; r < end; r += 2) {
    const bool pair = r + 1 < end;
    const double* x0 = a.x + r * d;
    const double* x1 = pair ? x0 + d : x0;
    const double* u0 = a.u + r * k;
    const double* u1 = pair ? u0 + k : u0;
    const double w1 = pair ? 1.0 : 0.0;  // the odd last row pairs with itself, weight 0
    if (update) {
      // Line 1: g = u (V V^T) - x V^T.
      for (int l = 0; l < k; ++l) { g0[l] = 0; g1[l] = 0; }
      for (int j = 0; j < k; ++j) {
        const double* mj = a.m + j * k;
        const double c0 = u0[j], c1 = u1[j];
        for (int l = 0; l < k; ++l) { g0[l] += c0 * mj[l]; g1[l] += c1 * mj[l]; }
      }
      for (int j = 0; j < d; ++j) {
        const double* vj = a.vt + j * k;
        const double c0 = x0[j], c1 = x1[j];
        for (int l = 0; l < k; ++l) { g0[l] -= c0 * vj[l]; g1[l] -= c1 * vj[l]; }
      }
      // Lines 2-3: clamp at 0 and rescale to unit norm. A row the step
      // would zero out keeps its previous (unit) code: no direction is left.
      double s0 = 0, s1 = 0;
      for (int l = 0; l < k; ++l) {
        n0[l] = MaxZero(u0[l] - a.xi * g0[l]);
        n1[l] = MaxZero(u1[l] - a.xi * g1[l]);
        s0 += n0[l] * n0[l];
        s1 += n1[l] * n1[l];
      }
      const double i0 = s0 > 0 ? 1.0 / __builtin_sqrt(s0) : 0.0;
      const double i1 = s1 > 0 ? 1.0 / __builtin_sqrt(s1) : 0.0;
      for (int l = 0; l < k; ++l) {
        n0[l] = s0 > 0 ? n0[l] * i0 : u0[l];
        n1[l] = s1 > 0 ? n1[l] * i1 : u1[l];
      }
      double* o0 = a.u_out + r * k;
      for (int l = 0; l < k; ++l) o0[l] = n0[l];
      if (pair) {
        double* o1 = o0 + k;
        for (int l = 0; l < k; ++l) o1[l] = n1[l];
      }
    } else {
      for (int l = 0; l < k; ++l) { n0[l] = u0[l]; n1[l] = u1[l]; }
    }
    for (int l = 0; l < k; ++l) n1[l] *= w1;
    // Accumulate A^T += x^T u' and B += u'^T u' for line 4 and the objective.
    for (int j = 0; j < d; ++j) {
      double* aj = at + j * k;
      const double c0 = x0[j], c1 = x1[j];
      for (int l = 0; l < k; ++l) aj[l] += c0 * n0[l] + c1 * n1[l];
    }
    for (int j = 0; j < k; ++j) {
      double* bj = b + j * k;
      const double c0 = n0[j], c1 = n1[j];
      for (int l = 0; l < k; ++l) bj[l] += c0 * n0[l] + c1 * n1[l];
    }
  }
}

// The same pass for k = 4 * NV with explicit 4-wide vectors (GCC/Clang
// vector extensions: one ymm register under -mavx2, two xmm under SSE2), so
// the gradients of both rows stay in registers across the j loops.
typedef double V4 __attribute__((vector_size(32)));

static inline V4 Load(const double* p) {
  V4 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
static inline void Store(double* p, V4 v) { __builtin_memcpy(p, &v, sizeof(v)); }
static inline V4 Splat(double s) { return V4{s, s, s, s}; }
static inline double Sum(V4 v) { return (v[0] + v[1]) + (v[2] + v[3]); }

template <int NV>
static void VectorKernel(const RowPassArgs& a, int64_t begin, int64_t end, double* at,
                         double* b) {
  constexpr int k = 4 * NV;
  const int d = a.d;
  for (int i = 0; i < d * k; ++i) at[i] = 0;
  for (int i = 0; i < k * k; ++i) b[i] = 0;
  const bool update = a.xi >= 0;
  const V4 zero = Splat(0), xi = Splat(a.xi);
  for (int64_t r = begin; r < end; r += 2) {
    const bool pair = r + 1 < end;
    const double* x0 = a.x + r * d;
    const double* x1 = pair ? x0 + d : x0;
    const double* u0 = a.u + r * k;
    const double* u1 = pair ? u0 + k : u0;
    V4 n0[NV], n1[NV];
    for (int v = 0; v < NV; ++v) { n0[v] = Load(u0 + 4 * v); n1[v] = Load(u1 + 4 * v); }
    if (update) {
      V4 g0[NV], g1[NV];
      for (int v = 0; v < NV; ++v) { g0[v] = zero; g1[v] = zero; }
      for (int j = 0; j < k; ++j) {  // line 1: u (V V^T)
        const double* mj = a.m + j * k;
        const V4 c0 = Splat(u0[j]), c1 = Splat(u1[j]);
        for (int v = 0; v < NV; ++v) {
          const V4 m = Load(mj + 4 * v);
          g0[v] += c0 * m;
          g1[v] += c1 * m;
        }
      }
      for (int j = 0; j < d; ++j) {  // line 1: - x V^T
        const double* vj = a.vt + j * k;
        const V4 c0 = Splat(x0[j]), c1 = Splat(x1[j]);
        for (int v = 0; v < NV; ++v) {
          const V4 m = Load(vj + 4 * v);
          g0[v] -= c0 * m;
          g1[v] -= c1 * m;
        }
      }
      V4 s0 = zero, s1 = zero;
      V4 p0[NV], p1[NV];
      for (int v = 0; v < NV; ++v) {  // line 2
        p0[v] = n0[v] - xi * g0[v];
        p1[v] = n1[v] - xi * g1[v];
        p0[v] = p0[v] > zero ? p0[v] : zero;
        p1[v] = p1[v] > zero ? p1[v] : zero;
        s0 += p0[v] * p0[v];
        s1 += p1[v] * p1[v];
      }
      const double q0 = Sum(s0), q1 = Sum(s1);
      // Line 3; a row the step would zero out keeps its previous code.
      if (q0 > 0) {
        const V4 i0 = Splat(1.0 / __builtin_sqrt(q0));
        for (int v = 0; v < NV; ++v) n0[v] = p0[v] * i0;
      }
      if (q1 > 0) {
        const V4 i1 = Splat(1.0 / __builtin_sqrt(q1));
        for (int v = 0; v < NV; ++v) n1[v] = p1[v] * i1;
      }
      double* o0 = a.u_out + r * k;
      for (int v = 0; v < NV; ++v) Store(o0 + 4 * v, n0[v]);
      if (pair)
        for (int v = 0; v < NV; ++v) Store(o0 + k + 4 * v, n1[v]);
    }
    if (!pair)
      for (int v = 0; v < NV; ++v) n1[v] = zero;  // the odd last row pairs with nothing
    for (int j = 0; j < d; ++j) {  // A^T += x^T u'
      double* aj = at + j * k;
      const V4 c0 = Splat(x0[j]), c1 = Splat(x1[j]);
      for (int v = 0; v < NV; ++v) Store(aj + 4 * v, Load(aj + 4 * v) + c0 * n0[v] + c1 * n1[v]);
    }
    for (int j = 0; j < k; ++j) {  // B += u'^T u', upper block triangle (RunRowPass mirrors it)
      double* bj = b + j * k;
      const V4 c0 = Splat(n0[j / 4][j % 4]), c1 = Splat(n1[j / 4][j % 4]);
      for (int v = j / 4; v < NV; ++v)
        Store(bj + 4 * v, Load(bj + 4 * v) + c0 * n0[v] + c1 * n1[v]);
    }
  }
}

static void ChunkKernel(const RowPassArgs& a, int64_t begin, int64_t end, double* at,
                        double* b) {
  switch (a.k) {
    case 8: VectorKernel<2>(a, begin, end, at, b); return;
    case 16: VectorKernel<4>(a, begin, end, at, b); return;
    case 32: VectorKernel<8>(a, begin, end, at, b); return;
    default: KernelImpl<0>(a, begin, end, at, b); return;
  }
}
