# toonstyle::sample: procedural motion clips and a drawn character for the
# project's sample data.
toonstyle_add_library(sample
  SOURCES characters.cc motion_generator.cc drawn_character.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS absl::strings absl::str_format)
target_include_directories(toonstyle_sample PUBLIC ${OpenCV_INCLUDE_DIRS})
