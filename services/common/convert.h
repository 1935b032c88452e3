// Conversions between the core types and toonstyle.v1 messages.
//
// FromProto validates everything a client can get wrong and names the field:
// `points` must hold num_frames * 34 values (#frames by 34, row-major),
// `confidence` is empty or num_frames * 17 values in [0, 1], a key point is
// missing only as a NaN pair (x and y both NaN), no value is infinite or
// beyond kMaxCoordinate, fps is in [0, kMaxFps] (0 means 30), the image size
// in [0, kMaxImageSide]. Errors are InvalidArgument with the field path given by
// the caller, e.g. "panels[2].points: frame 4 joint l_wrist (13) has x NaN
// but y 12.5".
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "toonstyle/v1/common.pb.h"

namespace toonstyle::service {

// Fills `out` (cleared first). Confidence is written when it is #frames by 17.
void ToProto(const SkeletonSequence& in, v1::SkeletonSequence* out);
v1::SkeletonSequence ToProto(const SkeletonSequence& in);

// Validates and converts; `field` prefixes error messages ("sequence").
absl::StatusOr<SkeletonSequence> FromProto(const v1::SkeletonSequence& in,
                                           absl::string_view field = "sequence");

// Checks the shape of a message without converting it (same rules).
absl::Status ValidateProtoSequence(const v1::SkeletonSequence& in,
                                   absl::string_view field = "sequence");

CoordinateSpace FromProto(v1::CoordinateSpace space);
v1::CoordinateSpace ToProto(CoordinateSpace space);

// Rest pose of a Character message as a 1 by 34 row (image pixels); empty
// (0 columns) when the message has none. InvalidArgument unless it has 0 or
// 34 finite values.
absl::StatusOr<Eigen::RowVectorXd> RestPointsFromProto(
    const v1::Character& character, absl::string_view field = "character");

// A Character message with `name` and, if `rest` has 34 values, the rest pose.
v1::Character MakeCharacterProto(const std::string& name,
                                 const Eigen::RowVectorXd& rest = {});

}  // namespace toonstyle::service
