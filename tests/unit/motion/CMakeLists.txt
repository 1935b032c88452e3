toonstyle_add_test(toonstyle_motion_test
  SOURCES dtw_test.cc resample_test.cc
  DEPS toonstyle::motion)
