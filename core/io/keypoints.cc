// COCO and OpenPose keypoints -> 17 key points (derivations in keypoints.h).
#include "core/io/keypoints.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <sstream>
#include <tuple>

#include "absl/status/status.h"
#include "core/io/str_util.h"

namespace toonstyle::io {
using internal::Cat;

namespace {

using nlohmann::json;

// The source points we use, whatever the format.
enum Src {
  kNose, kLEar, kREar, kLSho, kRSho, kLElb, kRElb, kLWri, kRWri, kLHip, kRHip,
  kLKnee, kRKnee, kLAnk, kRAnk, kOpNeck, kOpMidHip, kNumSrc
};

struct Point {
  double x = 0, y = 0, c = 0;  // c = 0: missing
};
using Sources = std::array<Point, kNumSrc>;

// COCO keypoint order -> Src.
constexpr std::array<int, 17> kCocoToSrc = {
    kNose, -1, -1, kLEar, kREar, kLSho, kRSho, kLElb, kRElb,
    kLWri, kRWri, kLHip, kRHip, kLKnee, kRKnee, kLAnk, kRAnk};
// BODY_25 order -> Src (eyes, toes and heels unused).
constexpr std::array<int, 25> kBody25ToSrc = {
    kNose, kOpNeck, kRSho, kRElb, kRWri, kLSho, kLElb, kLWri, kOpMidHip,
    kRHip, kRKnee, kRAnk, kLHip, kLKnee, kLAnk, -1, -1, kREar, kLEar,
    -1, -1, -1, -1, -1, -1};

Point Mid(const Point& a, const Point& b) {
  if (a.c <= 0 || b.c <= 0) return {};
  return {0.5 * (a.x + b.x), 0.5 * (a.y + b.y), std::min(a.c, b.c)};
}
Point Either(const Point& a, const Point& fallback) {
  return a.c > 0 ? a : fallback;
}

void SetFrame(const Sources& s, int f, SkeletonSequence* seq) {
  std::array<Point, kNumJoints> k;
  k[Index(Joint::kPelvis)] = Either(Mid(s[kLHip], s[kRHip]), s[kOpMidHip]);
  k[Index(Joint::kThorax)] = Either(Mid(s[kLSho], s[kRSho]), s[kOpNeck]);
  k[Index(Joint::kSpine)] =
      Mid(k[Index(Joint::kPelvis)], k[Index(Joint::kThorax)]);
  k[Index(Joint::kHead)] = Either(Mid(s[kLEar], s[kREar]), s[kNose]);
  k[Index(Joint::kNeck)] =
      Mid(k[Index(Joint::kThorax)], k[Index(Joint::kHead)]);
  const std::pair<Joint, Src> direct[] = {
      {Joint::kRHip, kRHip}, {Joint::kRKnee, kRKnee}, {Joint::kRAnkle, kRAnk},
      {Joint::kLHip, kLHip}, {Joint::kLKnee, kLKnee}, {Joint::kLAnkle, kLAnk},
      {Joint::kLShoulder, kLSho}, {Joint::kLElbow, kLElb},
      {Joint::kLWrist, kLWri}, {Joint::kRShoulder, kRSho},
      {Joint::kRElbow, kRElb}, {Joint::kRWrist, kRWri}};
  for (auto [j, src] : direct) k[Index(j)] = s[src];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int j = 0; j < kNumJoints; ++j) {
    const bool present = k[j].c > 0;
    seq->set(f, j, present ? Eigen::Vector2d(k[j].x, k[j].y)
                           : Eigen::Vector2d(nan, nan));
    seq->confidence(f, j) = present ? std::min(k[j].c, 1.0) : 0.0;
  }
}

void InitImageSequence(int frames, double fps, SkeletonSequence* seq) {
  seq->fps = fps;
  seq->space = CoordinateSpace::kImage;
  seq->unit = "px";
  seq->points = Eigen::MatrixXd::Constant(
      frames, kFeatureDim, std::numeric_limits<double>::quiet_NaN());
  seq->confidence = Eigen::MatrixXd::Zero(frames, kNumJoints);
}

absl::StatusOr<json> ParseJson(std::string_view text, std::string_view file) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    // Turn the byte offset into a line for the message.
    const size_t byte = std::min<size_t>(e.byte, text.size());
    const int line = 1 + static_cast<int>(std::count(
                             text.begin(), text.begin() + byte, '\n'));
    return absl::InvalidArgumentError(Cat(
        file, ":", line, ": malformed JSON at byte ", e.byte, ": ", e.what()));
  }
}

// Reads n_points [x, y, c] triples from `values` into `sources` via `map`.
// `where` prefixes errors, e.g. "annotation 3 (id 442619)".
absl::Status ReadTriples(const json& values, size_t n_points,
                         const int* map, double min_conf,
                         const std::string& where, Sources* sources) {
  if (!values.is_array()) {
    return absl::InvalidArgumentError(
        Cat(where, ": keypoints are not an array"));
  }
  if (values.size() != 3 * n_points) {
    return absl::InvalidArgumentError(
        Cat(where, ": ", values.size(), " keypoint values, expected ",
                     3 * n_points));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!values[i].is_number() || !std::isfinite(values[i].get<double>())) {
      return absl::InvalidArgumentError(Cat(
          where, ": keypoint value ", i, " (point ", i / 3,
          ") is not a finite number: ", values[i].dump()));
    }
  }
  for (size_t p = 0; p < n_points; ++p) {
    if (map[p] < 0) continue;
    const double c = values[3 * p + 2].get<double>();
    if (c <= 0 || c <= min_conf) continue;
    (*sources)[map[p]] = {values[3 * p].get<double>(),
                          values[3 * p + 1].get<double>(), c};
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(Cat("cannot open ", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int64_t IdOf(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number_integer() ? it->get<int64_t>() : -1;
}

absl::StatusOr<CocoImport> ParseCocoImpl(const json& doc, std::string_view file,
                                         const CocoImportOptions& options) {
  if (!doc.is_object() || !doc.contains("annotations") ||
      !doc["annotations"].is_array()) {
    return absl::InvalidArgumentError(
        Cat(file, ": no \"annotations\" array"));
  }
  const json& anns = doc["annotations"];
  struct Kept { int64_t image, id; size_t index; };
  std::vector<Kept> kept;
  for (size_t i = 0; i < anns.size(); ++i) {
    const json& a = anns[i];
    const std::string where =
        Cat(file, ": annotation ", i, " (id ", IdOf(a, "id"), ")");
    if (!a.is_object() || !a.contains("keypoints")) {
      return absl::InvalidArgumentError(
          Cat(where, ": no \"keypoints\" field"));
    }
    if (IdOf(a, "image_id") < 0) {
      return absl::InvalidArgumentError(
          Cat(where, ": no integer \"image_id\""));
    }
    const int64_t image = IdOf(a, "image_id");
    if (options.category_id >= 0 && IdOf(a, "category_id") != options.category_id)
      continue;
    if (options.skip_crowd && IdOf(a, "iscrowd") == 1) continue;
    if (!options.image_ids.empty() &&
        std::find(options.image_ids.begin(), options.image_ids.end(), image) ==
            options.image_ids.end())
      continue;
    kept.push_back({image, IdOf(a, "id"), i});
  }
  std::sort(kept.begin(), kept.end(), [](const Kept& x, const Kept& y) {
    return std::tie(x.image, x.id) < std::tie(y.image, y.id);
  });
  CocoImport out;
  InitImageSequence(static_cast<int>(kept.size()), options.fps, &out.sequence);
  for (size_t f = 0; f < kept.size(); ++f) {
    const json& a = anns[kept[f].index];
    Sources s;
    if (absl::Status st = ReadTriples(
            a["keypoints"], 17, kCocoToSrc.data(), 0.0,
            Cat(file, ": annotation ", kept[f].index, " (id ",
                         kept[f].id, ")"),
            &s);
        !st.ok()) {
      return st;
    }
    for (Point& p : s) p.c = p.c > 0 ? 1.0 : 0.0;  // v is a flag, not a score
    SetFrame(s, static_cast<int>(f), &out.sequence);
    out.image_ids.push_back(kept[f].image);
    out.annotation_ids.push_back(kept[f].id);
  }
  // Image size, when all kept frames share one.
  std::map<int64_t, std::pair<int, int>> sizes;
  if (doc.contains("images") && doc["images"].is_array()) {
    for (const json& im : doc["images"]) {
      if (im.is_object() && im.contains("width") && im.contains("height") &&
          im["width"].is_number_integer() && im["height"].is_number_integer()) {
        sizes[IdOf(im, "id")] = {im["width"].get<int>(), im["height"].get<int>()};
      }
    }
  }
  std::optional<std::pair<int, int>> common;
  bool uniform = !kept.empty();
  for (const Kept& k : kept) {
    const auto it = sizes.find(k.image);
    if (it == sizes.end() || (common && *common != it->second)) {
      uniform = false;
      break;
    }
    common = it->second;
  }
  if (uniform) {
    out.sequence.image_width = common->first;
    out.sequence.image_height = common->second;
  }
  if (kept.empty()) out.warnings.push_back(Cat(file, ": no annotations kept"));
  return out;
}

absl::Status ReadOpenPoseFrame(const json& doc, std::string_view file,
                               const OpenPoseImportOptions& options, int f,
                               OpenPoseImport* out) {
  if (!doc.is_object() || !doc.contains("people") || !doc["people"].is_array()) {
    return absl::InvalidArgumentError(
        Cat(file, ": no \"people\" array"));
  }
  const json& people = doc["people"];
  if (options.person_index < 0 ||
      static_cast<size_t>(options.person_index) >= people.size()) {
    out->warnings.push_back(Cat(file, ": no person ",
                                         options.person_index, " (",
                                         people.size(), " people); frame ", f,
                                         " is all missing"));
    return absl::OkStatus();
  }
  const json& person = people[options.person_index];
  const std::string where =
      Cat(file, ": person ", options.person_index);
  if (!person.is_object() || !person.contains("pose_keypoints_2d")) {
    return absl::InvalidArgumentError(
        Cat(where, ": no \"pose_keypoints_2d\""));
  }
  Sources s;
  if (absl::Status st = ReadTriples(person["pose_keypoints_2d"], 25,
                                    kBody25ToSrc.data(), options.min_confidence,
                                    where + " (BODY_25)", &s);
      !st.ok()) {
    return st;
  }
  SetFrame(s, f, &out->sequence);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CocoImport> ParseCocoKeypoints(
    std::string_view json_text, std::string_view file_name_for_messages,
    const CocoImportOptions& options) {
  absl::StatusOr<json> doc = ParseJson(json_text, file_name_for_messages);
  if (!doc.ok()) return doc.status();
  try {
    return ParseCocoImpl(*doc, file_name_for_messages, options);
  } catch (const json::exception& e) {  // a type we did not check for
    return absl::InvalidArgumentError(
        Cat(file_name_for_messages, ": ", e.what()));
  }
}

absl::StatusOr<CocoImport> ReadCocoKeypointsFile(
    const std::string& path, const CocoImportOptions& options) {
  absl::StatusOr<std::string> text = ReadText(path);
  if (!text.ok()) return text.status();
  return ParseCocoKeypoints(*text, path, options);
}

absl::StatusOr<OpenPoseImport> ParseOpenPose(
    std::string_view json_text, std::string_view file_name_for_messages,
    const OpenPoseImportOptions& options) {
  absl::StatusOr<json> doc = ParseJson(json_text, file_name_for_messages);
  if (!doc.ok()) return doc.status();
  OpenPoseImport out;
  InitImageSequence(1, options.fps, &out.sequence);
  try {
    if (absl::Status s = ReadOpenPoseFrame(*doc, file_name_for_messages,
                                           options, 0, &out);
        !s.ok()) {
      return s;
    }
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(
        Cat(file_name_for_messages, ": ", e.what()));
  }
  return out;
}

absl::StatusOr<OpenPoseImport> ReadOpenPoseFiles(
    const std::vector<std::string>& paths,
    const OpenPoseImportOptions& options) {
  OpenPoseImport out;
  InitImageSequence(static_cast<int>(paths.size()), options.fps, &out.sequence);
  for (size_t f = 0; f < paths.size(); ++f) {
    absl::StatusOr<std::string> text = ReadText(paths[f]);
    if (!text.ok()) return text.status();
    absl::StatusOr<json> doc = ParseJson(*text, paths[f]);
    if (!doc.ok()) return doc.status();
    try {
      if (absl::Status s = ReadOpenPoseFrame(*doc, paths[f], options,
                                             static_cast<int>(f), &out);
          !s.ok()) {
        return s;
      }
    } catch (const json::exception& e) {
      return absl::InvalidArgumentError(Cat(paths[f], ": ", e.what()));
    }
  }
  return out;
}

}  // namespace toonstyle::io
