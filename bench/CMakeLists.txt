# Benchmarks, built by default: nnsf_bench times Algorithm 1 on 385,000 x 34.
add_executable(nnsf_bench nnsf_bench.cc)
target_link_libraries(nnsf_bench PRIVATE toonstyle::factorization Threads::Threads
  toonstyle::warnings)
target_compile_options(nnsf_bench PRIVATE -O3)
