toonstyle_add_test(toonstyle_raster_test
  SOURCES skeleton_renderer_test.cc spineboy_render_test.cc video_test.cc
  DEPS toonstyle::raster toonstyle::sample toonstyle::io)
