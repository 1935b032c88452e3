// 2D detector/annotation keypoints -> the 17 key points (nnsf.md sec. 1).
//
// Sources: COCO person keypoints JSON (17 points as [x, y, v] triples,
// v = 0: not labeled) and OpenPose --write_json BODY_25 ([x, y, c] triples,
// c = 0 or below min_confidence: not detected). Output is kImage (pixels,
// y down, unit "px"). Our points the sources lack are derived:
//   pelvis = mid(l_hip, r_hip)          (OpenPose: its MidHip if a hip lacks)
//   thorax = mid(l_shoulder, r_shoulder) (OpenPose: its Neck if one lacks)
//   spine  = mid(pelvis, thorax)
//   head   = mid(l_ear, r_ear) if both ears are present, else the nose
//   neck   = mid(thorax, head)
// A derived point is missing when an input is; its confidence is the
// minimum of its inputs'. Missing points are NaN with confidence 0, never 0.
//
// Thread-safety: pure functions over their arguments.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::io {

struct CocoImportOptions {
  std::vector<int64_t> image_ids;  // keep only these images; empty = all
  int64_t category_id = -1;        // keep only this category; -1 = all
  bool skip_crowd = true;          // drop annotations with iscrowd = 1
  double fps = 30.0;               // written to the sequence
};

struct CocoImport {
  // One frame per annotation, sorted by image id then annotation id.
  SkeletonSequence sequence;
  std::vector<int64_t> image_ids;       // per frame
  std::vector<int64_t> annotation_ids;  // per frame
  std::vector<std::string> warnings;
};

// Parses a COCO keypoints JSON text. Present points (v > 0) get
// confidence 1. image_width/height are set when every frame comes from
// images of one size listed in "images".
absl::StatusOr<CocoImport> ParseCocoKeypoints(
    std::string_view json_text, std::string_view file_name_for_messages,
    const CocoImportOptions& options = {});
absl::StatusOr<CocoImport> ReadCocoKeypointsFile(
    const std::string& path, const CocoImportOptions& options = {});

struct OpenPoseImportOptions {
  int person_index = 0;         // which entry of "people" to take
  double min_confidence = 0.0;  // c <= this (or c = 0) counts as missing
  double fps = 30.0;            // written to the sequence
};

struct OpenPoseImport {
  SkeletonSequence sequence;  // one frame per file
  std::vector<std::string> warnings;  // e.g. frames without that person
};

// One OpenPose JSON (one frame). A file without the requested person gives
// an all-missing frame and a warning, not an error.
absl::StatusOr<OpenPoseImport> ParseOpenPose(
    std::string_view json_text, std::string_view file_name_for_messages,
    const OpenPoseImportOptions& options = {});

// Many OpenPose files (in the given order) as the frames of one sequence.
absl::StatusOr<OpenPoseImport> ReadOpenPoseFiles(
    const std::vector<std::string>& paths,
    const OpenPoseImportOptions& options = {});

}  // namespace toonstyle::io
