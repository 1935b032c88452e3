#include "services/extractor/motion_import.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "core/io/bvh.h"
#include "core/io/bvh_import.h"
#include "core/skeleton/sequence_io.h"
#include "services/common/convert.h"
#include "services/common/limits.h"
#include "services/extractor/keypoint_import.h"

namespace toonstyle::service {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Importer errors are the client's input errors: keep the message, make the
// code InvalidArgument, prefix the file name when the importer did not.
absl::Status AsInputError(const absl::Status& st, absl::string_view file) {
  std::string msg(st.message());
  if (!file.empty() && msg.rfind(std::string(file), 0) != 0) {
    msg = absl::StrCat(file, ": ", msg);
  }
  return absl::InvalidArgumentError(msg);
}

absl::StatusOr<SkeletonSequence> ImportBvhBytes(
    const v1::ImportMotionRequest& req, const ImportLimits& limits,
    std::vector<std::string>* warnings, Eigen::MatrixXd* depth) {
  const std::string name = req.file_name().empty() ? "motion.bvh"
                                                   : req.file_name();
  auto clip = io::ParseBvh(req.content(), name);
  if (!clip.ok()) return clip.status();
  // Before forward kinematics, the work that grows with frames x joints.
  if (clip->motion.num_frames() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": Frames: 0, the BVH has no motion to import"));
  }
  for (absl::Status st : {CheckLimit(absl::StrCat("content: ", name), clip->motion.num_frames(),
                                     limits.max_frames, "max_frames", "frames"),
                          CheckLimit(absl::StrCat("content: ", name),
                                     clip->skeleton.num_joints(), limits.max_bvh_joints,
                                     "max_bvh_joints", "BVH joints")}) {
    if (!st.ok()) return st;
  }
  io::BvhImportOptions opts;
  opts.camera.azimuth_deg = req.camera().azimuth_deg();
  opts.camera.elevation_deg = req.camera().elevation_deg();
  opts.joint_map.insert(req.joint_map().begin(), req.joint_map().end());
  opts.character = req.character();
  opts.motion_class = req.motion_class();
  if (opts.character.empty() && opts.motion_class.empty() &&
      !req.file_name().empty()) {
    const std::string stem = std::filesystem::path(req.file_name()).stem();
    if (auto labels = io::ParseLabeledClipName(stem); labels.ok()) {
      opts.character = labels->style;
      opts.motion_class = labels->content;
    }
  }
  auto imported = io::ImportBvh(*clip, opts);
  if (!imported.ok()) return imported.status();
  warnings->insert(warnings->end(), imported->warnings.begin(),
                   imported->warnings.end());
  *depth = std::move(imported->depth);
  return std::move(imported->sequence);
}

}  // namespace

absl::StatusOr<v1::MotionFormat> InferMotionFormat(absl::string_view file_name,
                                                   absl::string_view content) {
  const std::string ext =
      Lower(std::filesystem::path(std::string(file_name)).extension().string());
  if (ext == ".bvh") return v1::MOTION_FORMAT_BVH;
  if (ext == ".csv") return v1::MOTION_FORMAT_SEQUENCE_CSV;
  if (ext == ".yaml" || ext == ".yml") return v1::MOTION_FORMAT_CHAR_CFG;
  if (ext == ".json") {
    const auto doc =
        nlohmann::json::parse(content.begin(), content.end(), nullptr, false);
    if (doc.is_object()) {
      if (doc.contains("format")) return v1::MOTION_FORMAT_SEQUENCE_JSON;
      if (doc.contains("annotations")) return v1::MOTION_FORMAT_COCO;
      if (doc.contains("people")) return v1::MOTION_FORMAT_OPENPOSE;
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "format: cannot tell what '", file_name,
        "' is (not a toonstyle sequence, COCO or OpenPose JSON document); "
        "set the format"));
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "format: unspecified and '", file_name,
      "' has no known extension (.bvh, .json, .csv, .yaml); set the format"));
}

absl::StatusOr<v1::ImportMotionResponse> ImportMotion(
    const v1::ImportMotionRequest& request, const ImportLimits& limits) {
  if (absl::Status st = CheckLimit("content", static_cast<int64_t>(request.content().size()),
                                   limits.max_bytes, "max_import_mb", "bytes");
      !st.ok()) {
    return st;
  }
  v1::MotionFormat format = request.format();
  if (format == v1::MOTION_FORMAT_UNSPECIFIED) {
    auto inferred = InferMotionFormat(request.file_name(), request.content());
    if (!inferred.ok()) return inferred.status();
    format = *inferred;
  }
  if (request.content().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("content: empty file '", request.file_name(), "'"));
  }
  std::vector<std::string> warnings;
  Eigen::MatrixXd depth;  // BVH only: key point depth toward the viewer
  absl::StatusOr<SkeletonSequence> seq =
      absl::InvalidArgumentError(absl::StrCat("format: unknown value ", format));
  switch (format) {
    case v1::MOTION_FORMAT_BVH:
      seq = ImportBvhBytes(request, limits, &warnings, &depth);
      break;
    case v1::MOTION_FORMAT_SEQUENCE_JSON:
      seq = ReadSequenceJson(request.content());
      break;
    case v1::MOTION_FORMAT_SEQUENCE_CSV:
      seq = ReadSequenceCsv(request.content());
      break;
    case v1::MOTION_FORMAT_COCO:
    case v1::MOTION_FORMAT_OPENPOSE:
    case v1::MOTION_FORMAT_CHAR_CFG:
      seq = ImportKeypointFormats(request, format, &warnings);
      break;
    default:
      break;
  }
  if (!seq.ok()) {
    if (seq.status().code() == absl::StatusCode::kResourceExhausted) return seq.status();
    return AsInputError(seq.status(), request.file_name());
  }
  if (seq->num_frames() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("content: '", request.file_name(), "' has no frames"));
  }
  if (absl::Status st = CheckLimit("content", seq->num_frames(), limits.max_frames,
                                   "max_frames", "frames");
      !st.ok()) {
    return st;
  }
  if (!request.character().empty()) seq->character = request.character();
  if (!request.motion_class().empty()) {
    seq->motion_class = request.motion_class();
  }
  if (auto st = ValidateSequence(*seq); !st.ok()) {
    return AsInputError(st, request.file_name());
  }
  v1::ImportMotionResponse response;
  ToProto(*seq, response.mutable_sequence());
  // The request edge's rules too (coordinates within kMaxCoordinate), so an
  // import never hands a client what AddSequences would refuse.
  if (auto st = ValidateProtoSequence(response.sequence(), "content"); !st.ok()) {
    return AsInputError(st, request.file_name());
  }
  if (depth.rows() == seq->num_frames() && depth.cols() == kNumJoints && depth.allFinite()) {
    for (int f = 0; f < depth.rows(); ++f)
      for (int j = 0; j < kNumJoints; ++j) response.mutable_sequence()->add_depth(depth(f, j));
  }
  for (auto& w : warnings) response.add_warnings(std::move(w));
  return response;
}

}  // namespace toonstyle::service
