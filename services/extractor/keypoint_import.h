// The 2D keypoint importers behind ImportMotion: COCO person keypoints,
// OpenPose --write_json (BODY_25) and AnimatedDrawings char_cfg.yaml, each a
// call into core/io with the request's options (min_confidence,
// person_index, image_id, fps).
//
// Thread-safety: stateless; safe from any thread.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::service {

// `format` is COCO, OPENPOSE or CHAR_CFG; importer warnings are appended.
absl::StatusOr<SkeletonSequence> ImportKeypointFormats(
    const v1::ImportMotionRequest& request, v1::MotionFormat format,
    std::vector<std::string>* warnings);

}  // namespace toonstyle::service
