# toonstyle: the command-line client (one wrapper per service in clients.cc,
# one file per command group).
add_executable(toonstyle
  main.cc
  args.cc
  clients.cc
  common.cc
  interrupt.cc
  cmd_dataset.cc
  cmd_extract.cc
  cmd_train.cc
  cmd_models.cc
  cmd_render.cc
  cmd_character.cc
  cmd_demo.cc)
target_link_libraries(toonstyle PRIVATE
  toonstyle::proto toonstyle::skeleton toonstyle::sample toonstyle::tracking toonstyle::raster
  toonstyle::service_common nlohmann_json::nlohmann_json Threads::Threads
  toonstyle::warnings toonstyle::sanitizers)
target_include_directories(toonstyle PRIVATE ${PROJECT_SOURCE_DIR})

# The parser alone, for unit tests.
add_library(toonstyle_client_args args.cc)
target_include_directories(toonstyle_client_args PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(toonstyle_client_args PUBLIC absl::statusor absl::strings
  PRIVATE toonstyle::warnings)
