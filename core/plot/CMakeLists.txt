# toonstyle::plot: line plots, grouped bar charts and grids of them as PNG.
toonstyle_add_library(plot
  SOURCES plot.cc
  PUBLIC_DEPS absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS absl::strings absl::str_format)
target_include_directories(toonstyle_plot PUBLIC ${OpenCV_INCLUDE_DIRS})
