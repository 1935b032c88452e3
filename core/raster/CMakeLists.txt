# toonstyle::raster: draws skeleton sequences and encodes PNG / MP4.
toonstyle_add_library(raster
  SOURCES skeleton_renderer.cc video.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS absl::strings absl::str_format)
target_include_directories(toonstyle_raster PUBLIC ${OpenCV_INCLUDE_DIRS})
