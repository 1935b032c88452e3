cmake_minimum_required(VERSION 3.25)
project(toonstyle VERSION 0.1.0 LANGUAGES CXX)

# Targets only: no global flags or include directories (see house style).
include(cmake/ProjectOptions.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

# Where tests and benchmarks find ../shared when TOONSTYLE_SHARED_DIR is unset.
set(TOONSTYLE_DEFAULT_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared"
    CACHE PATH "Default location of the read-only shared/ folder")

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(services)
add_subdirectory(client)
add_subdirectory(bench)

if(PROJECT_IS_TOP_LEVEL)
  include(CTest)
  if(BUILD_TESTING)
    find_package(GTest REQUIRED)
    include(GoogleTest)
    add_subdirectory(tests)
  endif()
endif()

# The Python client: stubs generated at build time, its pytest run a CTest test.
add_subdirectory(clients/python)
