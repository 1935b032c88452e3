toonstyle_add_test(toonstyle_services_test
  SOURCES
    common_test.cc
    server_test.cc
    extractor_test.cc
    extract_clip_test.cc
    renderer_test.cc
    render_formats_test.cc
    renderer_characters_test.cc
    client_args_test.cc
    limits_test.cc
  DEPS
    toonstyle::service_common
    toonstyle_extractor_lib
    toonstyle_renderer_lib
    toonstyle_client_args
    toonstyle::sample)

# The model service library: the job queue on a real SQLite job store, the
# cache of loaded and refused model versions; the shutdown flag; the request
# limits (ModelLimits).
toonstyle_add_test(toonstyle_model_service_test
  SOURCES training_jobs_test.cc model_cache_test.cc shutdown_test.cc model_limits_test.cc
  DEPS toonstyle_model_lib toonstyle::store toonstyle::sample)
