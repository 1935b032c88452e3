add_library(toonstyle_test_support STATIC shared_data.cc)
add_library(toonstyle::test_support ALIAS toonstyle_test_support)
target_include_directories(toonstyle_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(toonstyle_test_support PRIVATE
  TOONSTYLE_DEFAULT_SHARED_DIR="${TOONSTYLE_DEFAULT_SHARED_DIR}")
target_link_libraries(toonstyle_test_support PUBLIC GTest::gtest
  PRIVATE toonstyle::warnings)
