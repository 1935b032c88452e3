# toonstyle::sample: procedural motion clips for the project's sample data.
toonstyle_add_library(sample
  SOURCES characters.cc motion_generator.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor
  PRIVATE_DEPS absl::strings absl::str_format)
