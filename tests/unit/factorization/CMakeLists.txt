toonstyle_add_test(toonstyle_factorization_test
  SOURCES sparse_coding_test.cc step_search_test.cc nnsf_test.cc extended_test.cc
  DEPS toonstyle::factorization)
