// Depth order per frame (depth_order.h).
#include "core/deform/depth_order.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/deform/deformer.h"
#include "core/skeleton/joints.h"

namespace toonstyle::deform {

absl::StatusOr<BodyPart> ParseBodyPart(std::string_view name) {
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (kBodyPartNames[p] == name) return static_cast<BodyPart>(p);
  }
  std::string names;
  for (std::string_view n : kBodyPartNames) names += (names.empty() ? "" : ", ") + std::string(n);
  return absl::InvalidArgumentError(absl::StrCat("unknown body part '", std::string(name), "' (one of ", names, ")"));
}

PartRanks RanksFromDepth(const Eigen::VectorXd& joint_depth, const PartRanks& base, double tie) {
  // Part depth: mean of its bones' midpoints.
  std::array<double, kNumBodyParts> sum{}, count{};
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = static_cast<int>(PartOfBone(j));
    sum[p] += 0.5 * (joint_depth(j) + joint_depth(kJointParents[j]));
    count[p] += 1;
  }
  std::array<int, kNumBodyParts> order{};  // back to front
  for (int p = 0; p < kNumBodyParts; ++p) order[base[p]] = p;
  auto depth = [&](int p) { return sum[p] / std::max(1.0, count[p]); };
  // Bubble passes from the base order: a part moves behind its neighbour only
  // when it is clearly farther, so ties keep the base order.
  for (int pass = 0; pass < kNumBodyParts; ++pass) {
    bool swapped = false;
    for (int i = 0; i + 1 < kNumBodyParts; ++i) {
      if (depth(order[i]) > depth(order[i + 1]) + tie) {  // the earlier is nearer: draw it later
        std::swap(order[i], order[i + 1]);
        swapped = true;
      }
    }
    if (!swapped) break;
  }
  PartRanks ranks{};
  for (int i = 0; i < kNumBodyParts; ++i) ranks[order[i]] = i;
  return ranks;
}

PartRanks ApplyOrder(const PartRanks& ranks, const std::vector<BodyPart>& back_to_front) {
  std::vector<int> places;
  for (BodyPart p : back_to_front) places.push_back(ranks[static_cast<int>(p)]);
  std::sort(places.begin(), places.end());
  PartRanks out = ranks;
  for (size_t i = 0; i < back_to_front.size(); ++i) out[static_cast<int>(back_to_front[i])] = places[i];
  return out;
}

absl::StatusOr<std::vector<PartRanks>> FrameDepthRanks(int num_frames, const Eigen::MatrixXd& points,
                                                       const Eigen::MatrixXd& depth,
                                                       const std::vector<DepthOrderRange>& ranges,
                                                       const DepthOrderOptions& options) {
  if (num_frames < 1) return absl::InvalidArgumentError(absl::StrCat("num_frames must be >= 1, got ", num_frames));
  if (!(options.tie >= 0) || !std::isfinite(options.tie))
    return absl::InvalidArgumentError(absl::StrCat("tie must be finite and >= 0, got ", options.tie));
  if (depth.size() > 0) {
    if (depth.rows() != num_frames || depth.cols() != kNumJoints)
      return absl::InvalidArgumentError(absl::StrCat("depth must be ", num_frames, " by ", kNumJoints, " (frames by key points), got ",
                                                     depth.rows(), " by ", depth.cols()));
    if (!depth.allFinite()) return absl::InvalidArgumentError("depth has a non-finite value");
    if (points.rows() != num_frames || points.cols() != 2 * kNumJoints)
      return absl::InvalidArgumentError(absl::StrCat("points must be ", num_frames, " by ", 2 * kNumJoints, ", got ",
                                                     points.rows(), " by ", points.cols()));
  }
  std::vector<std::pair<int, int>> spans;
  for (size_t r = 0; r < ranges.size(); ++r) {
    const DepthOrderRange& range = ranges[r];
    const std::string field = absl::StrCat("depth_order[", r, "]");
    const int last = range.last_frame < 0 ? num_frames - 1 : range.last_frame;
    if (range.first_frame < 0 || range.first_frame >= num_frames)
      return absl::InvalidArgumentError(absl::StrCat(field, ".first_frame ", range.first_frame,
                                                     " is outside the clip's frames 0..", num_frames - 1));
    if (range.last_frame < -1 || last < range.first_frame || last >= num_frames)
      return absl::InvalidArgumentError(absl::StrCat(field, ".last_frame ", range.last_frame, " must be -1 or in ",
                                                     range.first_frame, "..", num_frames - 1));
    if (range.back_to_front.size() < 2)
      return absl::InvalidArgumentError(absl::StrCat(field, ": an order needs two or more parts, got ",
                                                     range.back_to_front.size()));
    std::array<bool, kNumBodyParts> seen{};
    for (BodyPart p : range.back_to_front) {
      const int i = static_cast<int>(p);
      if (i < 0 || i >= kNumBodyParts) return absl::InvalidArgumentError(absl::StrCat(field, ": bad body part ", i));
      if (seen[i])
        return absl::InvalidArgumentError(absl::StrCat(field, ": part '", std::string(kBodyPartNames[i]), "' listed twice"));
      seen[i] = true;
    }
    spans.emplace_back(range.first_frame, last);
  }
  const PartRanks rest = RestDepthOrder();
  std::vector<PartRanks> out(static_cast<size_t>(num_frames), rest);
  for (int f = 0; f < num_frames; ++f) {
    if (depth.size() > 0) {
      double lo = INFINITY, hi = -INFINITY;
      for (int j = 0; j < kNumJoints; ++j) {
        const double y = points(f, 2 * j + 1);
        if (std::isfinite(y)) {
          lo = std::min(lo, y);
          hi = std::max(hi, y);
        }
      }
      const double height = hi > lo ? hi - lo : 0.0;
      out[f] = RanksFromDepth(depth.row(f).transpose(), rest, options.tie * height);
    }
    for (size_t r = 0; r < ranges.size(); ++r) {
      if (f >= spans[r].first && f <= spans[r].second) out[f] = ApplyOrder(out[f], ranges[r].back_to_front);
    }
  }
  return out;
}

}  // namespace toonstyle::deform
