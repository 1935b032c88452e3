toonstyle_add_test(toonstyle_tracking_test
  SOURCES annotations_test.cc tracker_test.cc lk_tracker_test.cc
  DEPS toonstyle::tracking toonstyle::io)
