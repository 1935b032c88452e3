# Shared by the three services: flags, server lifecycle, status and proto
# conversions. Not a core area, so it is defined here rather than through
# toonstyle_add_library.
find_package(OpenSSL REQUIRED)  # tls.cc checks the key matches the certificate
add_library(toonstyle_service_common
  convert.cc
  limits.cc
  server.cc
  server_options.cc
  status.cc
  tls.cc)
add_library(toonstyle::service_common ALIAS toonstyle_service_common)
target_include_directories(toonstyle_service_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(toonstyle_service_common
  PUBLIC toonstyle::proto toonstyle::skeleton toonstyle::store gRPC::grpc++
         gRPC::grpc++_reflection absl::status absl::statusor absl::strings
         absl::str_format spdlog::spdlog Eigen3::Eigen Threads::Threads
  PRIVATE OpenSSL::Crypto toonstyle::warnings toonstyle::sanitizers)
