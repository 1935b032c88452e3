# toonstyle::factorization: NNSF (nnsf.md sections 2-5). Eigen and absl only.
toonstyle_add_library(factorization
  SOURCES
    nnsf_options.cc
    init.cc
    row_pass.cc
    row_pass_generic.cc
    row_pass_avx2.cc
    row_pass_avx512.cc
    step_search.cc
    sparse_coding.cc
    extended.cc
    nnsf.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor absl::function_ref
  PRIVATE_DEPS absl::strings absl::str_format Threads::Threads)
# Training is dominated by the row pass; -O3 lets GCC vectorize and unroll it.
target_compile_options(toonstyle_factorization PRIVATE -O3)
# A second copy of the kernel for AVX2+FMA CPUs, chosen at run time
# (row_pass.cc), so the library itself still runs on any x86-64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(row_pass_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  # And a register-blocked 8-wide one for AVX-512F CPUs (row_pass_avx512.cc).
  set_source_files_properties(row_pass_avx512.cc PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma")
  # The baseline copy uses the same 32-byte vector type internally (split into
  # SSE2 halves); its functions have internal linkage, so no ABI is exposed.
  set_source_files_properties(row_pass_generic.cc PROPERTIES COMPILE_OPTIONS "-Wno-psabi")
endif()
