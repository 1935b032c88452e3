# toonstyle-renderer: toonstyle.v1.Renderer (skeleton videos, side-by-side
# panels, drawn characters sent or stored by name). The render logic is a
# library so that unit tests can use it.
add_library(toonstyle_renderer_lib render_job.cc
  renderer_service.cc character_cache.cc character_library.cc)
target_link_libraries(toonstyle_renderer_lib
  PUBLIC toonstyle::service_common toonstyle::raster toonstyle::deform toonstyle::store ${OpenCV_LIBS}
  PRIVATE toonstyle::warnings toonstyle::sanitizers)
target_include_directories(toonstyle_renderer_lib PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(toonstyle-renderer main.cc)
target_link_libraries(toonstyle-renderer PRIVATE toonstyle_renderer_lib
  toonstyle::warnings toonstyle::sanitizers)
