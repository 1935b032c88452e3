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
// Thread-safety: stateless; safe to call from many threads at once.
#pragma once

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "toonstyle/v1/extractor.pb.h"

namespace toonstyle::service {

// The format for `file_name` / `content` when the request leaves it
// UNSPECIFIED; InvalidArgument listing the known extensions otherwise.
absl::StatusOr<v1::MotionFormat> InferMotionFormat(absl::string_view file_name,
                                                   absl::string_view content);

// Runs the importer; see the header comment.
absl::StatusOr<v1::ImportMotionResponse> ImportMotion(
    const v1::ImportMotionRequest& request);

}  // namespace toonstyle::service
