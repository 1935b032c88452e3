# toonstyle::deform: drawn characters posed by a mesh and two-step ARAP
# (issue 8): the character rig and its import, the mesh of its mask, ARAP,
# retargeting a skeleton sequence onto the drawing.
toonstyle_add_library(deform
  SOURCES cdt.cc mask_contours.cc mesh.cc arap.cc character.cc retarget.cc limb_model.cc subkeys.cc deformer.cc depth_order.cc
  PUBLIC_DEPS toonstyle::skeleton Eigen3::Eigen absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS toonstyle::io toonstyle::store absl::strings absl::str_format)
target_include_directories(toonstyle_deform PUBLIC ${OpenCV_INCLUDE_DIRS})
