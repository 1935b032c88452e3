#include "services/extractor/keypoint_import.h"

#include "absl/strings/str_cat.h"

namespace toonstyle::service {

absl::StatusOr<SkeletonSequence> ImportKeypointFormats(
    const v1::ImportMotionRequest& request, v1::MotionFormat format,
    std::vector<std::string>* warnings) {
  (void)request;
  (void)warnings;
  return absl::UnimplementedError(
      absl::StrCat("format ", v1::MotionFormat_Name(format),
                   " is not available in this build"));
}

}  // namespace toonstyle::service
