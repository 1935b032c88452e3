// The one streaming pass over X that every iteration of Algorithm 1 makes
// (internal to toonstyle::factorization; sparse_coding.cc is the caller).
//
// For each row x_i of X (frames) with code u_i it computes lines 1-3,
//   g_i  = u_i (V V^T) - x_i V^T          (the gradient (U V - X) V^T, row i)
//   u_i' = normalize(max(0, u_i - xi g_i))
// writes u_i' and accumulates A = U'^T X (k by d) and B = U'^T U' (k by k).
// Line 4 and the objective, via
//   ||X - U V||^2 = ||X||^2 - 2 <U^T X, V> + <U^T U, V V^T>,
// then need only A and B, so one pass over X serves the whole iteration.
// With `xi` < 0 the pass only evaluates (u_i' = u_i, nothing written).
//
// Rows are cut into fixed chunks whose partial A, B are summed in chunk
// order, so the result is bit-identical for any number of threads (threads
// take chunks dynamically; that only changes who computes a chunk).
//
// Thread-safety: RunRowPass is reentrant; the buffers must not be shared
// between concurrent calls.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace toonstyle::nnsf::internal {

struct RowPassArgs {
  const double* x = nullptr;   // n by d, row-major
  const double* u = nullptr;   // n by k, row-major, current codes
  double* u_out = nullptr;     // n by k, row-major, new codes (unused if xi < 0)
  const double* vt = nullptr;  // d by k, row-major (V transposed)
  const double* m = nullptr;   // k by k, row-major, V V^T
  int64_t n = 0;
  int d = 0;
  int k = 0;
  double xi = -1;  // step of line 1; < 0 = evaluate only
};

// Sums of one pass, row-major: a = U'^T X (k by d), b = U'^T U' (k by k).
struct RowPassResult {
  std::vector<double> a;
  std::vector<double> b;
  std::vector<double> scratch;  // per-chunk partial sums, reused by the next pass
};

// Processes rows [begin, end) of one chunk; at[d*k] receives (U'^T X)^T,
// b[k*k] receives U'^T U' (at least its upper triangle; RunRowPass
// mirrors it); both are overwritten. One instance per
// instruction set (row_pass_generic.cc, row_pass_avx2.cc).
using ChunkKernelFn = void (*)(const RowPassArgs&, int64_t begin, int64_t end, double* at,
                               double* b);

// Runs the pass on num_threads threads (1 = calling thread only).
void RunRowPass(const RowPassArgs& args, int num_threads, RowPassResult* out);

// "avx2+fma" or "generic": which kernel RunRowPass uses on this CPU.
const char* RowPassKernelName();

// Tests only: makes RunRowPass use the generic kernel (true) or the one
// selected for this CPU (false). Not synchronized with running passes.
void ForceGenericKernelForTesting(bool force);

// Tests only: makes RunRowPass use the named kernel ("generic", "avx2+fma",
// "avx512f"; "" = the selected one again). False, and no change, if the name
// is unknown or this CPU cannot run it. ForceGenericKernelForTesting wins.
bool ForceKernelForTesting(std::string_view name);

}  // namespace toonstyle::nnsf::internal
