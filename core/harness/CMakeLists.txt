# toonstyle::harness: the evaluation harness behind bench/ commands: the
# style-translation protocol over a BVH folder (evaluation.md), the methods
# it compares (rivals and NNSF adapters), and its report (table, CSV, plots).
toonstyle_add_library(harness
  SOURCES dataset.cc judges.cc export.cc translation_eval.cc methods.cc report.cc rivals.cc nnsf_methods.cc
  PUBLIC_DEPS toonstyle::eval toonstyle::io toonstyle::style toonstyle::motion toonstyle::store Eigen3::Eigen
              absl::status absl::statusor
  PRIVATE_DEPS toonstyle::skeleton toonstyle::plot absl::strings absl::str_format Threads::Threads)
