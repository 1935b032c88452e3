toonstyle_add_test(toonstyle_deform_test
  SOURCES cdt_test.cc mesh_test.cc mesh_real_test.cc mesh_checks.cc arap_test.cc
  DEPS toonstyle::deform)
toonstyle_add_test(toonstyle_deform_character_test
  SOURCES character_test.cc
  DEPS toonstyle::deform toonstyle::io toonstyle::sample)
# Per-frame depth order of the parts (source depth, user ranges).
toonstyle_add_test(toonstyle_deform_depth_test
  SOURCES depth_order_test.cc
  DEPS toonstyle::deform)
toonstyle_add_test(toonstyle_deform_limb_test
  SOURCES limb_model_test.cc subkeys_test.cc
  DEPS toonstyle::deform toonstyle::io)
