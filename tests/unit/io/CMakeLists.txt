toonstyle_add_test(toonstyle_io_test
  SOURCES
    bvh_test.cc
  DEPS
    toonstyle::io)
