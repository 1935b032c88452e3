# toonstyle::io: importers from BVH, COCO/OpenPose keypoints and
# AnimatedDrawings char_cfg.yaml and 2D rig ground-truth clips to
# SkeletonSequence.
toonstyle_add_library(io
  SOURCES
    bvh.cc
    bvh_import.cc
    char_cfg.cc
    keypoints.cc
    rig_clip.cc
  PUBLIC_DEPS
    toonstyle::skeleton
    Eigen3::Eigen
    absl::status
    absl::statusor
    absl::strings
  PRIVATE_DEPS
    nlohmann_json::nlohmann_json
    yaml-cpp)
