# toonstyle::eval: judges and metrics of the evaluations (classifiers, clip
# descriptors, bone-angle comparisons, the plausibility gate, Frechet
# distance). Never linked by the services.
toonstyle_add_library(eval
  SOURCES knn.cc lda.cc clip_features.cc bone_angles.cc dynamics_features.cc plausibility.cc
  PUBLIC_DEPS toonstyle::skeleton toonstyle::motion Eigen3::Eigen absl::status absl::statusor
  PRIVATE_DEPS absl::strings absl::str_format)
