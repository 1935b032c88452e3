toonstyle_add_test(toonstyle_io_test
  SOURCES
    bvh_test.cc
    bvh_import_test.cc
    keypoints_test.cc
    char_cfg_test.cc
  DEPS
    toonstyle::io)
