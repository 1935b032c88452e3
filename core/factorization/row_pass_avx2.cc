// The chunk kernel of row_pass.h compiled with -mavx2 -mfma (see
// CMakeLists.txt); RunRowPass only calls it when the CPU reports both.
#include "core/factorization/row_pass.h"

namespace toonstyle::nnsf::internal {
namespace avx2_kernel {
namespace {
constexpr int kMaxRankForKernel = 4 * 256;
#include "core/factorization/row_pass_kernel.inc"
}  // namespace
ChunkKernelFn Get() { return &ChunkKernel; }
}  // namespace avx2_kernel
}  // namespace toonstyle::nnsf::internal
