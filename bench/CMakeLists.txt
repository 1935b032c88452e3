# Benchmarks, built by default: nnsf_bench times Algorithm 1 on 385,000 x 34.
add_executable(nnsf_bench nnsf_bench.cc)
target_link_libraries(nnsf_bench PRIVATE toonstyle::factorization Threads::Threads
  toonstyle::warnings)
target_compile_options(nnsf_bench PRIVATE -O3)

# toonstyle-eval: the style-translation evaluation (evaluation.md, issue 3).
add_executable(toonstyle-eval toonstyle_eval.cc)
target_link_libraries(toonstyle-eval PRIVATE toonstyle::harness toonstyle::store absl::strings absl::str_format
  absl::flags absl::flags_parse
  toonstyle::warnings)
