toonstyle_add_test(toonstyle_tracking_test
  SOURCES annotations_test.cc tracker_test.cc lk_tracker_test.cc
  DEPS toonstyle::tracking toonstyle::io)
# Video decoding (clips encoded by core/raster) and the overlay.
toonstyle_add_test(toonstyle_tracking_video_test
  SOURCES video_overlay_test.cc
  DEPS toonstyle::tracking toonstyle::raster)
# The contour tracker: spline, energy terms, Eq. 2-3, proposal, bone search, synthetic clip.
toonstyle_add_test(toonstyle_tracking_contour_test
  SOURCES contour_test.cc bone_search_test.cc
  DEPS toonstyle::tracking)
