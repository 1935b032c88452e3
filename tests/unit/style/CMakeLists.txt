toonstyle_add_test(toonstyle_style_test
  SOURCES style_model_test.cc
  DEPS toonstyle::style toonstyle::sample toonstyle::store)
toonstyle_add_test(toonstyle_style_training_test
  SOURCES factor_training_test.cc
  DEPS toonstyle::style)
toonstyle_add_test(toonstyle_style_placement_test
  SOURCES placement_test.cc
  DEPS toonstyle::style toonstyle::sample)
