# Multi-process tests: the real service binaries and the real CLI, started
# by ServiceCluster (cluster.h), whose binaries' paths every test gets.
function(toonstyle_add_integration_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  toonstyle_add_test(${name} SOURCES ${ARG_SOURCES} cluster.cc
    DEPS toonstyle::proto toonstyle::service_common ${ARG_DEPS})
  target_compile_definitions(${name} PRIVATE
    TOONSTYLE_EXTRACTOR_BIN="$<TARGET_FILE:toonstyle-extractor>"
    TOONSTYLE_MODEL_BIN="$<TARGET_FILE:toonstyle-model>"
    TOONSTYLE_RENDERER_BIN="$<TARGET_FILE:toonstyle-renderer>"
    TOONSTYLE_CLI_BIN="$<TARGET_FILE:toonstyle>")
  add_dependencies(${name} toonstyle-extractor toonstyle-model toonstyle-renderer toonstyle)
endfunction()

# The services end to end through the CLI and their RPCs.
toonstyle_add_integration_test(toonstyle_integration_test
  SOURCES services_test.cc
  DEPS toonstyle::io toonstyle::sample toonstyle::skeleton toonstyle::tracking ${OpenCV_LIBS})
target_include_directories(toonstyle_integration_test PRIVATE ${OpenCV_INCLUDE_DIRS})

# Issue 10: a corpus of malformed requests and bad names against the real
# services; each gets its code and a message naming the problem.
toonstyle_add_integration_test(toonstyle_malformed_integration_test
  SOURCES malformed_requests_test.cc
  DEPS toonstyle::sample toonstyle::skeleton)

# The evaluation command (bench/toonstyle-eval) on real data, --quick.
toonstyle_add_integration_test(toonstyle_eval_integration_test
  SOURCES eval_test.cc
  DEPS absl::strings)
target_compile_definitions(toonstyle_eval_integration_test PRIVATE
  TOONSTYLE_EVAL_BIN="$<TARGET_FILE:toonstyle-eval>")
add_dependencies(toonstyle_eval_integration_test toonstyle-eval)

# Issue 10, state that survives: jobs across kill -9 and restart, refused
# model versions, SIGTERM mid-work, the ports a server listens on.
toonstyle_add_integration_test(toonstyle_state_integration_test
  SOURCES state_test.cc
  DEPS toonstyle::sample toonstyle::skeleton)

# Issue 10, TLS: every service with --tls_cert/--tls_key and mTLS, the
# loopback rule, bad certificate files, the CLI's --tls_* flags
# (certificates made at test time with the openssl command).
toonstyle_add_integration_test(toonstyle_tls_integration_test
  SOURCES tls_test.cc)
