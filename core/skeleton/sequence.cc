// SkeletonSequence helpers and the invariant checks shared by every reader,
// importer and algorithm (see sequence.h for the contract).
#include "core/skeleton/sequence.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/skeleton/strings_internal.h"

namespace toonstyle {
namespace {

std::string Where(int f, int j) {
  return absl::StrCat("frame ", f, ", joint ", internal::JointName(j));
}

}  // namespace

void SkeletonSequence::Resize(int n) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  points.setConstant(n, kFeatureDim, nan);
  confidence.setZero(n, kNumJoints);
}

std::string_view CoordinateSpaceName(CoordinateSpace s) {
  switch (s) {
    case CoordinateSpace::kWorld:
      return "world";
    case CoordinateSpace::kImage:
      return "image";
    case CoordinateSpace::kTemplate:
      return "template";
  }
  return "unknown";
}

absl::Status ParseCoordinateSpace(std::string_view name, CoordinateSpace* out) {
  for (CoordinateSpace s : {CoordinateSpace::kWorld, CoordinateSpace::kImage,
                            CoordinateSpace::kTemplate}) {
    if (CoordinateSpaceName(s) == name) {
      *out = s;
      return absl::OkStatus();
    }
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown coordinate space \"", internal::ToAbsl(name),
                   "\" (expected world, image or template)"));
}

absl::Status ValidateSequence(const SkeletonSequence& seq) {
  const Eigen::Index n = seq.points.rows();
  if (n > kMaxSequenceFrames) {
    return absl::InvalidArgumentError(
        absl::StrCat("sequence has ", n, " frames, more than the limit ",
                     kMaxSequenceFrames));
  }
  if (seq.points.cols() != kFeatureDim) {
    return absl::InvalidArgumentError(absl::StrCat("points must be #frames by ",
                                                   kFeatureDim, ", got ", n,
                                                   " by ", seq.points.cols()));
  }
  if (seq.confidence.rows() != n || seq.confidence.cols() != kNumJoints) {
    return absl::InvalidArgumentError(
        absl::StrCat("confidence must be ", n, " by ", kNumJoints, ", got ",
                     seq.confidence.rows(), " by ", seq.confidence.cols()));
  }
  if (!std::isfinite(seq.fps) || seq.fps <= 0 || seq.fps > kMaxFps) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "fps must be finite, > 0 and <= %g, got %g", kMaxFps, seq.fps));
  }
  if (seq.image_width < 0 || seq.image_width > kMaxImageSide ||
      seq.image_height < 0 || seq.image_height > kMaxImageSide) {
    return absl::InvalidArgumentError(
        absl::StrCat("image size ", seq.image_width, "x", seq.image_height,
                     " outside [0, ", kMaxImageSide, "]"));
  }
  for (int f = 0; f < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double x = seq.points(f, 2 * j), y = seq.points(f, 2 * j + 1);
      const double c = seq.confidence(f, j);
      const bool x_nan = std::isnan(x), y_nan = std::isnan(y);
      if (x_nan != y_nan) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: one coordinate is NaN and the other is not (x=%g, y=%g)",
            Where(f, j), x, y));
      }
      if (!x_nan && (!std::isfinite(x) || !std::isfinite(y))) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: coordinate is infinite (x=%g, y=%g)", Where(f, j), x, y));
      }
      if (!(c >= 0.0 && c <= 1.0)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: confidence %g outside [0, 1]", Where(f, j), c));
      }
      if (x_nan && c != 0.0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: missing point has confidence %g, must be 0", Where(f, j), c));
      }
      if (!x_nan && c == 0.0) {
        return absl::InvalidArgumentError(
            absl::StrCat(Where(f, j),
                         ": present point has confidence 0 (a point below "
                         "threshold must be NaN)"));
      }
    }
  }
  return absl::OkStatus();
}

bool IsComplete(const SkeletonSequence& seq) {
  return !seq.points.array().isNaN().any();
}

SkeletonSequence ConcatenateFrames(const std::vector<const SkeletonSequence*>& seqs) {
  SkeletonSequence out = *seqs.front();
  Eigen::Index rows = 0;
  for (const auto* s : seqs) rows += s->points.rows();
  out.points.resize(rows, kFeatureDim);
  out.confidence.resize(rows, kNumJoints);
  Eigen::Index r = 0;
  for (const auto* s : seqs) {
    out.points.middleRows(r, s->points.rows()) = s->points;
    out.confidence.middleRows(r, s->points.rows()) = s->confidence;
    r += s->points.rows();
  }
  return out;
}

absl::Status RequireComplete(const SkeletonSequence& seq) {
  if (seq.points.cols() != kFeatureDim) {
    return absl::InvalidArgumentError(
        absl::StrCat("points must be #frames by ", kFeatureDim, ", got ",
                     seq.points.rows(), " by ", seq.points.cols()));
  }
  for (Eigen::Index f = 0; f < seq.points.rows(); ++f) {
    for (Eigen::Index c = 0; c < seq.points.cols(); ++c) {
      if (std::isnan(seq.points(f, c))) {
        return absl::InvalidArgumentError(
            absl::StrCat("sequence is incomplete: ",
                         Where(static_cast<int>(f), static_cast<int>(c / 2)),
                         " is missing"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace toonstyle
