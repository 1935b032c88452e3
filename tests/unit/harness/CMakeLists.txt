toonstyle_add_test(toonstyle_harness_test
  SOURCES protocol_test.cc rivals_test.cc nnsf_methods_test.cc
  DEPS toonstyle::harness toonstyle::sample)

# The evaluation end to end on synthetic BVH folders of other rigs, rates and
# up axes (tests/support/bvh_dataset.h).
toonstyle_add_test(toonstyle_harness_datasets_test
  SOURCES bvh_datasets_test.cc
  DEPS toonstyle::harness toonstyle::test_bvh)
