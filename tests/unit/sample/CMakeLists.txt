toonstyle_add_test(toonstyle_sample_test
  SOURCES motion_generator_test.cc style_traits_test.cc
  DEPS toonstyle::sample)
