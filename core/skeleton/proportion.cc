// Body proportions (declared in unify.h): the fixed template, estimation of a
// character's reference bone lengths from its frames, and JSON I/O.
#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/skeleton/strings_internal.h"
#include "core/skeleton/unify.h"

namespace toonstyle {
namespace {

// Rejects near-zero references relative to the longest bone, so the check is
// independent of the unit (px, cm, template).
absl::Status CheckLengths(const BodyProportion& p, double min_relative,
                          absl::string_view source) {
  double longest = 0;
  for (int j = 1; j < kNumJoints; ++j) {
    const double l = p.bone_length[j];
    if (!std::isfinite(l)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: bone %s -> %s has non-finite length %g", source,
          internal::JointName(j), internal::JointName(kJointParents[j]), l));
    }
    longest = std::max(longest, l);
  }
  for (int j = 1; j < kNumJoints; ++j) {
    if (p.bone_length[j] <= 0 || p.bone_length[j] < min_relative * longest) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: bone %s -> %s has length ~0 (%g, longest bone %g)", source,
          internal::JointName(j), internal::JointName(kJointParents[j]),
          p.bone_length[j], longest));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateProportion(const BodyProportion& p) {
  for (int j = 1; j < kNumJoints; ++j) {
    const double l = p.bone_length[j];
    if (!std::isfinite(l) || l <= 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "bone %s -> %s: length %g must be finite and > 0",
          internal::JointName(j), internal::JointName(kJointParents[j]), l));
    }
  }
  return absl::OkStatus();
}

BodyProportion TemplateProportion() {
  // Millimetres, then divided by the standing height (see unify.h).
  constexpr double kHip = 132.9, kThigh = 442.9, kShin = 454.2;
  constexpr double kSpine = 233.4, kThorax = 257.1, kNeck = 121.1;
  constexpr double kHead = 115.0, kShoulder = 151.0, kUpperArm = 278.9;
  constexpr double kForearm = 251.7;
  // Human3.6M hangs the head off the neck; if joints.h hangs it off the
  // thorax, that bone spans neck + head (straight), so the height is the same.
  constexpr bool kHeadOnNeck =
      kJointParents[Index(Joint::kHead)] == Index(Joint::kNeck);
  constexpr double kHeadBone = kHeadOnNeck ? kHead : kNeck + kHead;
  constexpr double kHeight = kThigh + kShin + kSpine + kThorax + kNeck + kHead;
  BodyProportion p;
  auto set = [&p](Joint j, double mm) {
    p.bone_length[Index(j)] = mm / kHeight;
  };
  set(Joint::kRHip, kHip);
  set(Joint::kLHip, kHip);
  set(Joint::kRKnee, kThigh);
  set(Joint::kLKnee, kThigh);
  set(Joint::kRAnkle, kShin);
  set(Joint::kLAnkle, kShin);
  set(Joint::kSpine, kSpine);
  set(Joint::kThorax, kThorax);
  set(Joint::kNeck, kNeck);
  set(Joint::kHead, kHeadBone);
  set(Joint::kLShoulder, kShoulder);
  set(Joint::kRShoulder, kShoulder);
  set(Joint::kLElbow, kUpperArm);
  set(Joint::kRElbow, kUpperArm);
  set(Joint::kLWrist, kForearm);
  set(Joint::kRWrist, kForearm);
  return p;
}

absl::StatusOr<BodyProportion> EstimateProportion(const SkeletonSequence& seq) {
  return EstimateProportion(seq, ProportionOptions{});
}

absl::StatusOr<BodyProportion> EstimateProportion(
    const SkeletonSequence& seq, const ProportionOptions& options) {
  if (!(options.percentile > 0 && options.percentile <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("percentile %g must be in (0, 1]", options.percentile));
  }
  if (auto s = ValidateSequence(seq); !s.ok()) return s;
  BodyProportion p;
  std::vector<double> lengths;
  lengths.reserve(seq.num_frames());
  for (int j = 1; j < kNumJoints; ++j) {
    lengths.clear();
    for (int f = 0; f < seq.num_frames(); ++f) {
      const double l = (seq.at(f, j) - seq.at(f, kJointParents[j])).norm();
      if (std::isfinite(l)) lengths.push_back(l);
    }
    if (lengths.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("bone ", internal::JointName(j), " -> ",
                       internal::JointName(kJointParents[j]),
                       " is never observed (no frame has both ends)"));
    }
    // Nearest rank: the smallest length with at least `percentile` of the
    // observations at or below it, so it is the length on a real frame.
    const auto n = static_cast<double>(lengths.size());
    const size_t rank = static_cast<size_t>(
        std::clamp(std::ceil(options.percentile * n) - 1.0, 0.0, n - 1.0));
    std::nth_element(lengths.begin(), lengths.begin() + rank, lengths.end());
    p.bone_length[j] = lengths[rank];
  }
  if (auto s =
          CheckLengths(p, options.min_relative_length, "estimated proportion");
      !s.ok()) {
    return s;
  }
  return p;
}

absl::StatusOr<BodyProportion> ProportionFromPose(const SkeletonSequence& seq,
                                                  int frame) {
  if (auto s = ValidateSequence(seq); !s.ok()) return s;
  if (frame < 0 || frame >= seq.num_frames()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "rest frame ", frame, " outside [0, ", seq.num_frames(), ")"));
  }
  BodyProportion p;
  for (int j = 0; j < kNumJoints; ++j) {
    if (std::isnan(seq.points(frame, 2 * j))) {
      return absl::InvalidArgumentError(
          absl::StrCat("rest pose frame ", frame, ", joint ",
                       internal::JointName(j), " is missing"));
    }
    if (j > 0) {
      p.bone_length[j] =
          (seq.at(frame, j) - seq.at(frame, kJointParents[j])).norm();
    }
  }
  if (auto s = CheckLengths(p, ProportionOptions{}.min_relative_length,
                            absl::StrCat("rest pose frame ", frame));
      !s.ok()) {
    return s;
  }
  return p;
}

nlohmann::json BodyProportionToJson(const BodyProportion& p) {
  nlohmann::json bones = nlohmann::json::object();
  for (int j = 1; j < kNumJoints; ++j) {
    bones[std::string(internal::JointName(j))] = p.bone_length[j];
  }
  return {{"bone_length", std::move(bones)}};
}

absl::StatusOr<BodyProportion> BodyProportionFromJson(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("bone_length") ||
      !j["bone_length"].is_object()) {
    return absl::InvalidArgumentError(
        "body proportion: field \"bone_length\" must be an object");
  }
  const nlohmann::json& bones = j["bone_length"];
  BodyProportion p;
  for (int k = 1; k < kNumJoints; ++k) {
    const std::string name(internal::JointName(k));
    const auto it = bones.find(name);
    if (it == bones.end() || !it->is_number()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "body proportion: bone_length.", name, " missing or not a number"));
    }
    p.bone_length[k] = it->get<double>();
  }
  for (const auto& item : bones.items()) {
    const auto idx = JointIndex(item.key());
    if (!idx.has_value() || *idx == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "body proportion: bone_length.", item.key(), " is not a bone"));
    }
  }
  if (auto s = ValidateProportion(p); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("body proportion: ", s.message()));
  }
  return p;
}

}  // namespace toonstyle
