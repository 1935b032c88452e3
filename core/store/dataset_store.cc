// Implementation-independent parts of the dataset store.
#include "core/store/dataset_store.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/skeleton/joints.h"
#include "core/store/strings.h"

namespace toonstyle::store {

absl::Status ValidateSequenceForStore(const SkeletonSequence& seq, int index) {
  auto bad = [&](std::string_view what) {
    return absl::InvalidArgumentError(
        absl::StrCat("sequence ", index, " (character '", seq.character,
                     "', motion_class '", seq.motion_class, "'): ", Sv(what)));
  };
  // NNSF learns one V per character and one-hot Y per class (nnsf.md
  // section 2); an unlabelled sequence cannot be trained on.
  if (seq.character.empty()) return bad("character is empty");
  if (seq.motion_class.empty()) return bad("motion_class is empty");
  if (!std::isfinite(seq.fps) || seq.fps <= 0) {
    return bad(absl::StrCat("fps ", seq.fps, " is not a positive number"));
  }
  const int space = static_cast<int>(seq.space);
  if (space < 0 || space > 2) return bad(absl::StrCat("space ", space, " is unknown"));
  if (seq.points.cols() != kFeatureDim) {
    return bad(absl::StrCat("points is ", seq.points.rows(), " by ",
                            seq.points.cols(), ", expected #frames by ",
                            kFeatureDim));
  }
  const bool conf_empty = seq.confidence.size() == 0;
  if (!conf_empty && (seq.confidence.rows() != seq.points.rows() ||
                      seq.confidence.cols() != kNumJoints)) {
    return bad(absl::StrCat("confidence is ", seq.confidence.rows(), " by ",
                            seq.confidence.cols(), ", expected ",
                            seq.points.rows(), " by ", kNumJoints,
                            " (or empty)"));
  }
  if (seq.image_width < 0 || seq.image_height < 0) {
    return bad("image_width/height is negative");
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::store
