# toonstyle-model: toonstyle.v1.ModelService (datasets, training jobs, models,
# translation). The handler logic is a library so that tests can use it.
add_library(toonstyle_model_lib model_cache.cc model_core.cc model_service.cc
  training_jobs.cc)
target_link_libraries(toonstyle_model_lib
  PUBLIC toonstyle::service_common toonstyle::style toonstyle::store
  PRIVATE toonstyle::warnings toonstyle::sanitizers)

add_executable(toonstyle-model main.cc)
target_link_libraries(toonstyle-model PRIVATE toonstyle_model_lib
  toonstyle::warnings toonstyle::sanitizers)
