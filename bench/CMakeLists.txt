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

# raster_bench: the CPU mesh rasterizer on a real character at 1280x720 (issue 8),
# against per-triangle cv::warpAffine; reads ../shared (or $TOONSTYLE_SHARED_DIR).
add_executable(raster_bench raster_bench.cc)
target_link_libraries(raster_bench PRIVATE toonstyle::raster absl::flags absl::flags_parse
  toonstyle::warnings)
target_compile_definitions(raster_bench PRIVATE
  TOONSTYLE_DEFAULT_SHARED_DIR="${TOONSTYLE_DEFAULT_SHARED_DIR}")
target_compile_options(raster_bench PRIVATE -O3)

# toonstyle-deform-eval: every drawn character doing every motion (evaluation.md
# "Character deformation"): distortion, handle error, stage timings, contact sheets.
add_executable(toonstyle-deform-eval deform_eval.cc)
target_link_libraries(toonstyle-deform-eval PRIVATE toonstyle::raster toonstyle::deform toonstyle::io
  absl::flags absl::flags_parse absl::strings absl::str_format toonstyle::warnings)

# arap_bench: per-frame two-step ARAP on a real character vs re-factorizing each frame.
add_executable(arap_bench arap_bench.cc)
target_link_libraries(arap_bench PRIVATE toonstyle::deform toonstyle::io absl::flags absl::flags_parse
  toonstyle::warnings)
target_compile_options(arap_bench PRIVATE -O3)

# render_bench: the AnimatedDrawings example job through RunRender (request to
# MP4) against the earlier sequential x264-medium design, in one run.
add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE toonstyle_renderer_lib toonstyle::io absl::flags absl::flags_parse
  toonstyle::warnings)
target_compile_definitions(render_bench PRIVATE
  TOONSTYLE_DEFAULT_SHARED_DIR="${TOONSTYLE_DEFAULT_SHARED_DIR}")

# toonstyle-track-eval: the trackers on the ground-truth clips with keyframes
# every N frames (evaluation.md "Feature extraction", issue 9): error, frames
# to fix, fps, the Eq. 1 / color penalty ablation, plots.
add_executable(toonstyle-track-eval track_eval.cc)
target_link_libraries(toonstyle-track-eval PRIVATE toonstyle::tracking toonstyle::io toonstyle::plot
  absl::flags absl::flags_parse absl::strings absl::str_format toonstyle::warnings)
target_compile_options(toonstyle-track-eval PRIVATE -O3)

# Every program here is built like the libraries it links: with the
# sanitizers of a sanitizer build (TOONSTYLE_SANITIZERS). A binary mixing
# instrumented and plain objects frees Eigen's aligned blocks through the
# wrong allocator (toonstyle-eval aborted with AddressSanitizer bad-free in
# io::ImportBvh; issue 10).
get_property(toonstyle_bench_targets DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
foreach(target IN LISTS toonstyle_bench_targets)
  target_link_libraries(${target} PRIVATE toonstyle::sanitizers)
endforeach()
