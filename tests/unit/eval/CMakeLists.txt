toonstyle_add_test(toonstyle_eval_test
  SOURCES knn_test.cc lda_test.cc clip_features_test.cc judges_test.cc
  DEPS toonstyle::eval
       toonstyle::sample)  # the judges on generated walks, jumps and waves
