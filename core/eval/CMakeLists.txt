toonstyle_add_library(eval
  SOURCES dtw.cc knn.cc lda.cc clip_features.cc rivals.cc
  PUBLIC_DEPS toonstyle::skeleton Eigen3::Eigen absl::status absl::statusor
  PRIVATE_DEPS absl::strings absl::str_format)
