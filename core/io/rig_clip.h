// Ground-truth 2D rig clips: a folder with `bones.json` (per frame, every rig
// bone's position in image pixels, y down) and a `keypoints17_map.json` that
// names, per clip, the bone used for each of the 17 key points (null where
// the rig has none). This is the format of shared/data/clips/*, used to test
// unification and rendering on real data and, later, to score the tracker.
//
// Thread-safety: pure functions.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::io {

struct RigClipOptions {
  double fps = 30;        // bones.json carries no frame rate
  std::string character;  // label; empty = the clip name
  int image_width = 0;    // 0 = unknown (ReadRigClip reads it from a frame)
  int image_height = 0;
};

// bones.json and keypoints17_map.json texts -> a kImage sequence of clip
// `clip_name` (a key of the map). A key point whose bone is null, or absent
// in a frame, is missing (NaN, confidence 0). Errors name the frame, the key
// point and the bone.
absl::StatusOr<SkeletonSequence> ParseRigClip(std::string_view bones_json,
                                              std::string_view map_json,
                                              std::string_view clip_name,
                                              const RigClipOptions& options = {});

// Reads <clip_dir>/bones.json with the map's entry named after clip_dir; the
// image size comes from the first PNG in <clip_dir>/frames/ when the options
// leave it 0 (it stays 0 when there is none).
absl::StatusOr<SkeletonSequence> ReadRigClip(const std::filesystem::path& clip_dir,
                                             const std::filesystem::path& map_file,
                                             const RigClipOptions& options = {});

}  // namespace toonstyle::io
