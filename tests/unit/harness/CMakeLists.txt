toonstyle_add_test(toonstyle_harness_test
  SOURCES protocol_test.cc rivals_test.cc nnsf_methods_test.cc
  DEPS toonstyle::harness toonstyle::sample)
