# toonstyle::protocol: the style-translation evaluation (evaluation.md) over
# a BVH folder, and its report (table, CSV, plots).
toonstyle_add_library(protocol
  SOURCES translation_eval.cc methods.cc report.cc
  PUBLIC_DEPS toonstyle::eval toonstyle::io toonstyle::style Eigen3::Eigen absl::status absl::statusor
  PRIVATE_DEPS toonstyle::skeleton toonstyle::plot absl::strings absl::str_format Threads::Threads)
