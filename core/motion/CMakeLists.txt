# toonstyle::motion: operations on clips over time that the product and the
# evaluation share (DTW, resampling, smoothing, ground contacts).
toonstyle_add_library(motion
  SOURCES dtw.cc resample.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor
  PRIVATE_DEPS absl::strings absl::str_format)
