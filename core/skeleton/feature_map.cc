// The fixed non-negative affine feature map (see feature_map.h).
#include "core/skeleton/feature_map.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/skeleton/strings_internal.h"

namespace toonstyle {

absl::Status FeatureMap::Validate() const {
  if (!std::isfinite(offset) || !std::isfinite(scale) ||
      !std::isfinite(max_value) || scale <= 0 || max_value <= 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "feature map: offset, scale and max_value must be finite with scale > "
        "0 and max_value > 0 (offset %g, scale %g, max_value %g)",
        offset, scale, max_value));
  }
  return absl::OkStatus();
}

nlohmann::json FeatureMap::ToJson() const {
  return {{"offset", offset}, {"scale", scale}, {"max_value", max_value}};
}

absl::StatusOr<FeatureMap> FeatureMap::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) {
    return absl::InvalidArgumentError("feature map: must be a JSON object");
  }
  FeatureMap m;
  for (auto [key, field] :
       {std::pair{"offset", &m.offset}, std::pair{"scale", &m.scale},
        std::pair{"max_value", &m.max_value}}) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "feature map: field \"", key, "\" missing or not a number"));
    }
    *field = it->get<double>();
  }
  if (auto s = m.Validate(); !s.ok()) return s;
  return m;
}

absl::StatusOr<Eigen::MatrixXd> ToFeatures(const FeatureMap& map,
                                           const SkeletonSequence& templ) {
  if (auto s = map.Validate(); !s.ok()) return s;
  if (templ.space != CoordinateSpace::kTemplate) {
    return absl::InvalidArgumentError(
        absl::StrCat("ToFeatures: sequence is in ",
                     internal::ToAbsl(CoordinateSpaceName(templ.space)),
                     " space, expected template (unify it first, Eq. 4)"));
  }
  if (auto s = ValidateSequence(templ); !s.ok()) return s;
  Eigen::MatrixXd x(templ.num_frames(), kFeatureDim);
  for (int f = 0; f < templ.num_frames(); ++f) {
    for (int c = 0; c < kFeatureDim; ++c) {
      const double p = templ.points(f, c);
      const char* axis = c % 2 == 0 ? "x" : "y";
      if (std::isnan(p)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "ToFeatures: frame ", f, ", joint ", internal::JointName(c / 2),
            " is missing (NNSF needs complete postures)"));
      }
      const double v = map.scale * (p + map.offset);
      if (!(v >= 0 && v <= map.max_value)) {
        return absl::OutOfRangeError(absl::StrFormat(
            "ToFeatures: frame %d, joint %s, %s = %g (template units) maps to "
            "%g, outside [0, %g]",
            f, internal::JointName(c / 2), axis, p, v, map.max_value));
      }
      x(f, c) = v;
    }
  }
  return x;
}

Eigen::MatrixXd FromFeatures(const FeatureMap& map,
                             const Eigen::MatrixXd& features) {
  return (features.array() / map.scale - map.offset).matrix();
}

}  // namespace toonstyle
