toonstyle_add_test(toonstyle_style_test
  SOURCES style_model_test.cc
  DEPS toonstyle::style toonstyle::sample toonstyle::store)
