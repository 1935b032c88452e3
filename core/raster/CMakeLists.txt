# toonstyle::raster: draws skeleton sequences and textured triangle meshes
# (mesh_rasterizer, canvas_composite), encodes PNG / MP4 / GIF (FFmpeg's
# libraries directly, av_encoder.h: OpenCV's VideoWriter cannot set the x264
# preset nor write GIF).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
toonstyle_add_library(raster
  SOURCES skeleton_renderer.cc video.cc mesh_rasterizer.cc mesh_boundary.cc
    triangle_raster.cc canvas_composite.cc character_renderer.cc panels.cc frame_prefetch.cc
    av_encoder.cc palette.cc
  PUBLIC_DEPS toonstyle::deform toonstyle::skeleton Eigen3::Eigen absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS absl::strings absl::str_format Threads::Threads PkgConfig::LIBAV)
target_include_directories(toonstyle_raster PUBLIC ${OpenCV_INCLUDE_DIRS})
