#include "services/extractor/keypoint_import.h"

#include "absl/strings/str_cat.h"
#include "core/io/char_cfg.h"
#include "core/io/keypoints.h"

namespace toonstyle::service {
namespace {

double FpsOr30(double fps) { return fps > 0 ? fps : 30.0; }

void Append(std::vector<std::string>* out, std::vector<std::string>& in) {
  for (auto& w : in) out->push_back(std::move(w));
}

}  // namespace

absl::StatusOr<SkeletonSequence> ImportKeypointFormats(
    const v1::ImportMotionRequest& request, v1::MotionFormat format,
    std::vector<std::string>* warnings) {
  const std::string& text = request.content();
  const std::string name = request.file_name();
  if (!(request.min_confidence() >= 0.0 && request.min_confidence() <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "min_confidence: must be in [0, 1], got ", request.min_confidence()));
  }
  if (!(request.fps() >= 0.0 && request.fps() <= kMaxFps)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "fps: must be in [0, ", kMaxFps, "] (0 = 30), got ", request.fps()));
  }
  switch (format) {
    case v1::MOTION_FORMAT_COCO: {
      io::CocoImportOptions opts;
      if (request.image_id() != 0) opts.image_ids.push_back(request.image_id());
      opts.fps = FpsOr30(request.fps());
      auto coco = io::ParseCocoKeypoints(text, name, opts);
      if (!coco.ok()) return coco.status();
      Append(warnings, coco->warnings);
      return std::move(coco->sequence);
    }
    case v1::MOTION_FORMAT_OPENPOSE: {
      if (request.person_index() < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("person_index: must be >= 0, got ", request.person_index()));
      }
      io::OpenPoseImportOptions opts;
      opts.person_index = request.person_index();
      opts.min_confidence = request.min_confidence();
      opts.fps = FpsOr30(request.fps());
      auto pose = io::ParseOpenPose(text, name, opts);
      if (!pose.ok()) return pose.status();
      Append(warnings, pose->warnings);
      return std::move(pose->sequence);
    }
    case v1::MOTION_FORMAT_CHAR_CFG: {
      auto cfg = io::ParseCharCfg(text, name);
      if (!cfg.ok()) return cfg.status();
      auto imported = io::CharCfgToSequence(*cfg, request.character());
      if (!imported.ok()) return imported.status();
      Append(warnings, imported->warnings);
      return std::move(imported->sequence);
    }
    default:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("format ", v1::MotionFormat_Name(format),
                   " is not a keypoint format"));
}

}  // namespace toonstyle::service
