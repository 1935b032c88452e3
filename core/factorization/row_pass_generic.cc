// The chunk kernel of row_pass.h for the baseline instruction set (SSE2).
#include "core/factorization/row_pass.h"

namespace toonstyle::nnsf::internal {
namespace generic_kernel {
namespace {
constexpr int kMaxRankForKernel = 4 * 256;
#include "core/factorization/row_pass_kernel.inc"
}  // namespace
ChunkKernelFn Get() { return &ChunkKernel; }
}  // namespace generic_kernel
}  // namespace toonstyle::nnsf::internal
