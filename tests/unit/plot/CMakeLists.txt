toonstyle_add_test(toonstyle_plot_test
  SOURCES plot_test.cc
  DEPS toonstyle::plot)
