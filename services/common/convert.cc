#include "services/common/convert.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::service {
namespace {

absl::Status Bad(absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", what));
}

std::string JointLabel(int j) {
  return absl::StrFormat("%s (%d)", std::string(kJointNames[j]), j);
}

}  // namespace

CoordinateSpace FromProto(v1::CoordinateSpace space) {
  switch (space) {
    case v1::COORDINATE_SPACE_IMAGE: return CoordinateSpace::kImage;
    case v1::COORDINATE_SPACE_TEMPLATE: return CoordinateSpace::kTemplate;
    default: return CoordinateSpace::kWorld;
  }
}

v1::CoordinateSpace ToProto(CoordinateSpace space) {
  switch (space) {
    case CoordinateSpace::kImage: return v1::COORDINATE_SPACE_IMAGE;
    case CoordinateSpace::kTemplate: return v1::COORDINATE_SPACE_TEMPLATE;
    case CoordinateSpace::kWorld: break;
  }
  return v1::COORDINATE_SPACE_WORLD;
}

void ToProto(const SkeletonSequence& in, v1::SkeletonSequence* out) {
  out->Clear();
  out->set_character(in.character);
  out->set_motion_class(in.motion_class);
  out->set_fps(in.fps);
  out->set_space(ToProto(in.space));
  out->set_unit(in.unit);
  out->set_image_width(in.image_width);
  out->set_image_height(in.image_height);
  const int n = in.num_frames();
  out->set_num_frames(n);
  out->mutable_points()->Reserve(n * kFeatureDim);
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < kFeatureDim; ++c) out->add_points(in.points(f, c));
  }
  if (in.confidence.rows() == n && in.confidence.cols() == kNumJoints) {
    out->mutable_confidence()->Reserve(n * kNumJoints);
    for (int f = 0; f < n; ++f) {
      for (int j = 0; j < kNumJoints; ++j) {
        out->add_confidence(in.confidence(f, j));
      }
    }
  }
}

v1::SkeletonSequence ToProto(const SkeletonSequence& in) {
  v1::SkeletonSequence out;
  ToProto(in, &out);
  return out;
}

absl::Status ValidateProtoSequence(const v1::SkeletonSequence& in,
                                   absl::string_view field) {
  const int64_t n = in.num_frames();
  if (n < 0) {
    return Bad(absl::StrCat(field, ".num_frames"),
               absl::StrCat("negative (", n, ")"));
  }
  if (in.points_size() != n * kFeatureDim) {
    return Bad(absl::StrCat(field, ".points"),
               absl::StrFormat("has %d values but num_frames %d needs %d "
                               "(num_frames * 34)",
                               in.points_size(), n, n * kFeatureDim));
  }
  if (in.confidence_size() != 0 && in.confidence_size() != n * kNumJoints) {
    return Bad(absl::StrCat(field, ".confidence"),
               absl::StrFormat("has %d values; expected 0 or %d "
                               "(num_frames * 17)",
                               in.confidence_size(), n * kNumJoints));
  }
  if (!std::isfinite(in.fps()) || in.fps() < 0) {
    return Bad(absl::StrCat(field, ".fps"),
               absl::StrCat("must be a finite number >= 0, got ", in.fps()));
  }
  if (!v1::CoordinateSpace_IsValid(in.space())) {
    return Bad(absl::StrCat(field, ".space"),
               absl::StrCat("unknown coordinate space ", in.space()));
  }
  if (in.image_width() < 0 || in.image_height() < 0 ||
      in.image_width() > kMaxImageSide || in.image_height() > kMaxImageSide) {
    return Bad(field, absl::StrFormat("image_width/image_height must be in [0, %d], got %d x %d",
                                      kMaxImageSide, in.image_width(), in.image_height()));
  }
  if (n > kMaxSequenceFrames) {
    return Bad(absl::StrCat(field, ".num_frames"),
               absl::StrFormat("%d is more than %d", n, kMaxSequenceFrames));
  }
  if (in.fps() > kMaxFps) {
    return Bad(absl::StrCat(field, ".fps"),
               absl::StrFormat("%g is more than %g", in.fps(), kMaxFps));
  }
  for (int64_t f = 0; f < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double x = in.points(f * kFeatureDim + 2 * j);
      const double y = in.points(f * kFeatureDim + 2 * j + 1);
      if (std::isnan(x) != std::isnan(y)) {
        return Bad(absl::StrCat(field, ".points"),
                   absl::StrFormat("frame %d joint %s has x %g but y %g; a "
                                   "missing key point is NaN in both",
                                   f, JointLabel(j), x, y));
      }
      if (std::isinf(x) || std::isinf(y)) {
        return Bad(absl::StrCat(field, ".points"),
                   absl::StrFormat("frame %d joint %s is infinite", f,
                                   JointLabel(j)));
      }
      if (std::abs(x) > kMaxCoordinate || std::abs(y) > kMaxCoordinate) {
        return Bad(absl::StrCat(field, ".points"),
                   absl::StrFormat("frame %d joint %s is out of range (x %g, y %g; "
                                   "|x|, |y| <= %g)",
                                   f, JointLabel(j), x, y, kMaxCoordinate));
      }
      if (in.confidence_size() != 0) {
        const double c = in.confidence(f * kNumJoints + j);
        if (!(c >= 0.0 && c <= 1.0)) {
          return Bad(absl::StrCat(field, ".confidence"),
                     absl::StrFormat("frame %d joint %s is %g, not in [0, 1]",
                                     f, JointLabel(j), c));
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<SkeletonSequence> FromProto(const v1::SkeletonSequence& in,
                                           absl::string_view field) {
  if (auto st = ValidateProtoSequence(in, field); !st.ok()) return st;
  SkeletonSequence out;
  out.character = in.character();
  out.motion_class = in.motion_class();
  out.fps = in.fps() > 0 ? in.fps() : 30.0;
  out.space = FromProto(in.space());
  out.unit = in.unit();
  out.image_width = in.image_width();
  out.image_height = in.image_height();
  const int n = in.num_frames();
  out.points.resize(n, kFeatureDim);
  out.confidence.resize(n, kNumJoints);
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < kFeatureDim; ++c) {
      out.points(f, c) = in.points(f * kFeatureDim + c);
    }
    for (int j = 0; j < kNumJoints; ++j) {
      const bool missing = std::isnan(out.points(f, 2 * j));
      if (missing) {
        out.confidence(f, j) = 0.0;
      } else if (in.confidence_size() == 0) {
        out.confidence(f, j) = 1.0;
      } else {
        out.confidence(f, j) = in.confidence(f * kNumJoints + j);
      }
    }
  }
  return out;
}

absl::StatusOr<Eigen::RowVectorXd> RestPointsFromProto(
    const v1::Character& character, absl::string_view field) {
  const int n = character.rest_points_size();
  if (n == 0) return Eigen::RowVectorXd();
  if (n != kFeatureDim) {
    return Bad(absl::StrCat(field, ".rest_points"),
               absl::StrFormat("has %d values; expected 0 or 34", n));
  }
  Eigen::RowVectorXd rest(kFeatureDim);
  for (int c = 0; c < kFeatureDim; ++c) {
    rest(c) = character.rest_points(c);
    if (!std::isfinite(rest(c))) {
      return Bad(absl::StrCat(field, ".rest_points"),
                 absl::StrFormat("joint %s is not finite", JointLabel(c / 2)));
    }
  }
  return rest;
}

v1::Character MakeCharacterProto(const std::string& name,
                                 const Eigen::RowVectorXd& rest) {
  v1::Character out;
  out.set_name(name);
  if (rest.size() == kFeatureDim) {
    for (int c = 0; c < kFeatureDim; ++c) out.add_rest_points(rest(c));
  }
  return out;
}

}  // namespace toonstyle::service
