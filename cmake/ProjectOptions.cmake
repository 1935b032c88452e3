# Interface targets that carry warnings and sanitizers; link them PRIVATE.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TOONSTYLE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(TOONSTYLE_SANITIZERS "Build with AddressSanitizer and UBSan" OFF)

add_library(toonstyle_warnings INTERFACE)
add_library(toonstyle::warnings ALIAS toonstyle_warnings)
target_compile_options(toonstyle_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference
  $<$<BOOL:${TOONSTYLE_WARNINGS_AS_ERRORS}>:-Werror>)

add_library(toonstyle_sanitizers INTERFACE)
add_library(toonstyle::sanitizers ALIAS toonstyle_sanitizers)
if(TOONSTYLE_SANITIZERS)
  target_compile_options(toonstyle_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(toonstyle_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

# toonstyle_add_library(<area> SOURCES ... DEPS ...): one library per core area,
# exported as toonstyle::<area>, headers included as "core/<area>/x.h".
function(toonstyle_add_library area)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(toonstyle_${area} ${ARG_SOURCES})
  add_library(toonstyle::${area} ALIAS toonstyle_${area})
  target_include_directories(toonstyle_${area} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(toonstyle_${area}
    PUBLIC ${ARG_PUBLIC_DEPS}
    PRIVATE toonstyle::warnings toonstyle::sanitizers ${ARG_PRIVATE_DEPS})
endfunction()

# toonstyle_add_test(<name> SOURCES ... DEPS ...): a GoogleTest binary whose
# tests are registered with CTest one by one.
function(toonstyle_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} toonstyle::test_support
    GTest::gmock GTest::gtest_main toonstyle::warnings toonstyle::sanitizers)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "TOONSTYLE_BUILD_DIR=${PROJECT_BINARY_DIR}")
endfunction()
