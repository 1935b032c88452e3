# toonstyle::style: the product's trained style model (what the model
# service serves). Depends on no evaluation code.
toonstyle_add_library(style
  SOURCES style_model.cc translate.cc factor_training.cc style_statistics.cc placement.cc
  PUBLIC_DEPS toonstyle::skeleton toonstyle::factorization toonstyle::store toonstyle::motion
              Eigen3::Eigen absl::status absl::statusor nlohmann_json::nlohmann_json
  PRIVATE_DEPS absl::strings absl::str_format)
