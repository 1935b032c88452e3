toonstyle_add_test(toonstyle_protocol_test
  SOURCES protocol_test.cc
  DEPS toonstyle::protocol)
