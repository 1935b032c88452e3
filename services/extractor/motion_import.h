// ImportMotion without gRPC: one motion file's bytes -> a SkeletonSequence,
// dispatching on the format to the core/io and core/skeleton importers.
//
// Format: the request's, or when UNSPECIFIED inferred from file_name's
// extension (.bvh, .csv, .yaml/.yml; .json by its content: a "format":
// "toonstyle.sequence" document, COCO's "annotations" or OpenPose's
// "people"). Labels: the request's character / motion_class win; when both
// are empty and the file is a BVH named "<prefix>_<content>_<style>_<take>"
// (Bandai-1), content becomes motion_class and style character. Every
// importer error is InvalidArgument carrying the importer's message.
//
// Limits (ImportLimits): content bytes, frames and BVH joints; over one is
// ResourceExhausted naming the flag (services/common/limits.h). A file with
// no frames (BVH "Frames: 0") is InvalidArgument.
//
// Thread-safety: stateless; safe to call from many threads at once.
#pragma once

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::service {

// Per-request limits of ImportMotion (flags of the extractor).
struct ImportLimits {
  // Bytes of the file's content (--max_import_mb; the message limit, 64 MiB
  // by default, applies first).
  int64_t max_bytes = int64_t{64} << 20;
  // Frames of the imported motion (--max_frames, shared with ClipLimits).
  int max_frames = 100'000;
  // Joints of a BVH hierarchy, end sites included (--max_bvh_joints).
  int max_bvh_joints = 500;
};

// The format for `file_name` / `content` when the request leaves it
// UNSPECIFIED; InvalidArgument listing the known extensions otherwise.
absl::StatusOr<v1::MotionFormat> InferMotionFormat(absl::string_view file_name,
                                                   absl::string_view content);

// Runs the importer; see the header comment.
absl::StatusOr<v1::ImportMotionResponse> ImportMotion(
    const v1::ImportMotionRequest& request, const ImportLimits& limits = {});

}  // namespace toonstyle::service
