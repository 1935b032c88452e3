// Threading, chunking and kernel dispatch of the row pass (row_pass.h).
#include "core/factorization/row_pass.h"

#include <algorithm>
#include <atomic>
#include <string_view>
#include <thread>

namespace toonstyle::nnsf::internal {
namespace generic_kernel { ChunkKernelFn Get(); }
namespace avx2_kernel { ChunkKernelFn Get(); }
namespace avx512_kernel { ChunkKernelFn Get(); }

namespace {

// Rows per chunk: fixed (not derived from the thread count) so the order of
// the floating-point sums, hence the result, is the same for any threads.
// 2048 rows keep a chunk's partial sums (k*d + k*k doubles) negligible next
// to its data.
constexpr int64_t kChunkRows = 2048;

struct Kernel {
  ChunkKernelFn fn;
  const char* name;
};

Kernel SelectKernel() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  // GCC's check includes the OS enabling the zmm state (XCR0).
  if (__builtin_cpu_supports("avx512f")) return {avx512_kernel::Get(), "avx512f"};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return {avx2_kernel::Get(), "avx2+fma"};
#endif
  return {generic_kernel::Get(), "generic"};
}

const Kernel& TheKernel() {
  static const Kernel kernel = SelectKernel();
  return kernel;
}

bool force_generic = false;
const Kernel* forced = nullptr;  // tests only: ForceKernelForTesting

}  // namespace

const char* RowPassKernelName() {
  return force_generic ? "generic" : forced != nullptr ? forced->name : TheKernel().name;
}

void ForceGenericKernelForTesting(bool force) { force_generic = force; }

bool ForceKernelForTesting(std::string_view name) {
  static const Kernel kGeneric{generic_kernel::Get(), "generic"};
  static const Kernel kAvx2{avx2_kernel::Get(), "avx2+fma"};
  static const Kernel kAvx512{avx512_kernel::Get(), "avx512f"};
  forced = nullptr;
  if (name.empty()) return true;
  const Kernel* k = name == kGeneric.name ? &kGeneric
                    : name == kAvx2.name  ? &kAvx2
                    : name == kAvx512.name ? &kAvx512
                                           : nullptr;
  if (k == nullptr) return false;
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  if (k == &kAvx2 && !(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")))
    return false;
  if (k == &kAvx512 && !__builtin_cpu_supports("avx512f")) return false;
#else
  if (k != &kGeneric) return false;
#endif
  forced = k;
  return true;
}

void RunRowPass(const RowPassArgs& args, int num_threads, RowPassResult* out) {
  const int k = args.k, d = args.d;
  const int64_t chunks = std::max<int64_t>(1, (args.n + kChunkRows - 1) / kChunkRows);
  const int64_t per_chunk = static_cast<int64_t>(d) * k + static_cast<int64_t>(k) * k;
  // Kept across passes: a fresh ~1 MB buffer per pass costs page faults.
  std::vector<double>& partial = out->scratch;
  partial.resize(static_cast<size_t>(chunks * per_chunk));  // every element is overwritten
  const ChunkKernelFn fn = force_generic       ? generic_kernel::Get()
                           : forced != nullptr ? forced->fn
                                               : TheKernel().fn;
  // Chunks are handed out one at a time, so a thread that the (shared)
  // machine holds back does not hold up the pass; which thread runs a chunk
  // does not change its partial sums, so results stay bit-identical.
  std::atomic<int64_t> next{0};
  auto work = [&] {
    for (int64_t c; (c = next.fetch_add(1, std::memory_order_relaxed)) < chunks;) {
      double* at = partial.data() + c * per_chunk;
      fn(args, c * kChunkRows, std::min(args.n, (c + 1) * kChunkRows), at,
         at + static_cast<int64_t>(d) * k);
    }
  };
  const int threads = static_cast<int>(std::min<int64_t>(std::max(1, num_threads), chunks));
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
  }
  // Reduce in chunk order; A comes out transposed from the kernel.
  out->a.assign(static_cast<size_t>(k) * d, 0.0);
  out->b.assign(static_cast<size_t>(k) * k, 0.0);
  for (int64_t c = 0; c < chunks; ++c) {
    const double* at = partial.data() + c * per_chunk;
    const double* b = at + static_cast<int64_t>(d) * k;
    for (int j = 0; j < d; ++j)
      for (int l = 0; l < k; ++l) out->a[l * d + j] += at[j * k + l];
    for (int i = 0; i < k * k; ++i) out->b[i] += b[i];
  }
  for (int j = 0; j < k; ++j)  // B is symmetric; the kernels fill the upper part
    for (int l = 0; l < j; ++l) out->b[j * k + l] = out->b[l * k + j];
}

}  // namespace toonstyle::nnsf::internal
