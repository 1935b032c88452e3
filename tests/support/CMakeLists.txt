add_library(toonstyle_test_support STATIC shared_data.cc)
add_library(toonstyle::test_support ALIAS toonstyle_test_support)
target_include_directories(toonstyle_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(toonstyle_test_support PRIVATE
  TOONSTYLE_DEFAULT_SHARED_DIR="${TOONSTYLE_DEFAULT_SHARED_DIR}")
target_link_libraries(toonstyle_test_support PUBLIC GTest::gtest
  PRIVATE toonstyle::warnings)

# toonstyle::test_bvh: BVH rigs (bvh_rig.h) and labelled synthetic BVH
# datasets (bvh_dataset.h) that tests write themselves. Separate from
# test_support because it links core/io.
add_library(toonstyle_test_bvh STATIC bvh_rig.cc bvh_dataset.cc)
add_library(toonstyle::test_bvh ALIAS toonstyle_test_bvh)
target_link_libraries(toonstyle_test_bvh
  PUBLIC toonstyle::test_support toonstyle::io Eigen3::Eigen absl::status absl::statusor
  PRIVATE absl::strings absl::str_format toonstyle::warnings toonstyle::sanitizers)
