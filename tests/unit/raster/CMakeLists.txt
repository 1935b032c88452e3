toonstyle_add_test(toonstyle_raster_test
  SOURCES skeleton_renderer_test.cc rig_clip_render_test.cc video_test.cc panels_test.cc
    frame_prefetch_test.cc
  DEPS toonstyle::raster toonstyle::sample toonstyle::io)
# The mesh rasterizer and compositor (issue 8), on synthetic data only;
# goldens in golden/ (TOONSTYLE_UPDATE_GOLDEN=1 rewrites them).
toonstyle_add_test(toonstyle_mesh_raster_test
  SOURCES mesh_rasterizer_test.cc mesh_raster_antialias_test.cc mesh_rasterizer_errors_test.cc
    canvas_composite_test.cc mesh_raster_golden_test.cc
  DEPS toonstyle::raster)
target_compile_definitions(toonstyle_mesh_raster_test PRIVATE
  TOONSTYLE_RASTER_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
