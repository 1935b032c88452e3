// JSON format and file dispatch for SkeletonSequence (the CSV format is in
// sequence_csv.cc). Format description: core/skeleton/FORMATS.md.
#include "core/skeleton/sequence_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "core/skeleton/strings_internal.h"

namespace toonstyle {
namespace {

using nlohmann::json;

// Files larger than this are refused before reading (10M frames of JSON stay
// well below it; anything larger is not a sequence this project produces).
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{4} << 30;

absl::Status FieldError(absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("field \"", field, "\": ", what));
}

absl::Status GetString(const json& j, const char* key, bool required,
                       std::string* out) {
  const auto it = j.find(key);
  if (it == j.end()) {
    return required ? FieldError(key, "missing") : absl::OkStatus();
  }
  if (!it->is_string()) return FieldError(key, "must be a string");
  *out = it->get<std::string>();
  return absl::OkStatus();
}

absl::Status GetInt(const json& j, const char* key, int lo, int hi, int* out) {
  const auto it = j.find(key);
  if (it == j.end()) return absl::OkStatus();  // optional, keeps the default
  if (!it->is_number_integer()) return FieldError(key, "must be an integer");
  const auto v = it->get<std::int64_t>();
  if (v < lo || v > hi) {
    return FieldError(key, absl::StrCat(v, " outside [", lo, ", ", hi, "]"));
  }
  *out = static_cast<int>(v);
  return absl::OkStatus();
}

absl::Status ReadFrames(const json& frames, SkeletonSequence* seq) {
  if (!frames.is_array()) return FieldError("frames", "must be an array");
  if (frames.size() > static_cast<size_t>(kMaxSequenceFrames)) {
    return FieldError(
        "frames", absl::StrCat(frames.size(), " frames, more than the limit ",
                               kMaxSequenceFrames));
  }
  seq->Resize(static_cast<int>(frames.size()));
  for (int f = 0; f < seq->num_frames(); ++f) {
    const json& frame = frames[f];
    if (!frame.is_array() || frame.size() != kNumJoints) {
      return absl::InvalidArgumentError(absl::StrCat(
          "frame ", f, ": must be an array of ", kNumJoints, " points"));
    }
    for (int j = 0; j < kNumJoints; ++j) {
      const json& p = frame[j];
      if (p.is_null()) continue;  // missing: stays NaN, confidence 0
      const std::string where =
          absl::StrCat("frame ", f, ", joint ", internal::JointName(j));
      if (!p.is_array() || p.size() != 3) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": must be null or [x, y, conf]"));
      }
      double v[3];
      for (int k = 0; k < 3; ++k) {
        static constexpr const char* kNames[3] = {"x", "y", "conf"};
        if (!p[k].is_number()) {
          return absl::InvalidArgumentError(
              absl::StrCat(where, ": ", kNames[k], " is not a number"));
        }
        v[k] = p[k].get<double>();
        if (!std::isfinite(v[k])) {
          return absl::InvalidArgumentError(
              absl::StrCat(where, ": ", kNames[k], " is not finite"));
        }
      }
      seq->set(f, j, {v[0], v[1]});
      seq->confidence(f, j) = v[2];
    }
  }
  return absl::OkStatus();
}

bool EndsWithNoCase(std::string s, std::string_view suffix) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

json SequenceToJson(const SkeletonSequence& seq) {
  json frames = json::array();
  for (int f = 0; f < seq.num_frames(); ++f) {
    json frame = json::array();
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = seq.at(f, j);
      if (std::isnan(p.x()) || std::isnan(p.y())) {
        frame.push_back(nullptr);
      } else {
        frame.push_back({p.x(), p.y(), seq.confidence(f, j)});
      }
    }
    frames.push_back(std::move(frame));
  }
  json joints = json::array();
  for (std::string_view name : kJointNames) joints.push_back(name);
  return json{{"format", kSequenceFormatName},
              {"version", kSequenceFormatVersion},
              {"character", seq.character},
              {"motion_class", seq.motion_class},
              {"fps", seq.fps},
              {"space", CoordinateSpaceName(seq.space)},
              {"unit", seq.unit},
              {"image_width", seq.image_width},
              {"image_height", seq.image_height},
              {"joints", std::move(joints)},
              {"frames", std::move(frames)}};
}

absl::StatusOr<SkeletonSequence> SequenceFromJson(const json& j) {
  if (!j.is_object()) {
    return absl::InvalidArgumentError("sequence JSON must be an object");
  }
  std::string format;
  if (auto s = GetString(j, "format", true, &format); !s.ok()) return s;
  if (format != kSequenceFormatName) {
    return FieldError(
        "format", absl::StrCat("\"", format, "\", expected \"",
                               internal::ToAbsl(kSequenceFormatName), "\""));
  }
  int version = -1;
  if (!j.contains("version")) return FieldError("version", "missing");
  if (auto s = GetInt(j, "version", 0, 1 << 30, &version); !s.ok()) return s;
  if (version != kSequenceFormatVersion) {
    return FieldError("version", absl::StrCat("unsupported version ", version));
  }
  SkeletonSequence seq;
  std::string space;
  for (auto s :
       {GetString(j, "character", false, &seq.character),
        GetString(j, "motion_class", false, &seq.motion_class),
        GetString(j, "unit", false, &seq.unit),
        GetString(j, "space", true, &space),
        GetInt(j, "image_width", 0, kMaxImageSide, &seq.image_width),
        GetInt(j, "image_height", 0, kMaxImageSide, &seq.image_height)}) {
    if (!s.ok()) return s;
  }
  if (auto s = ParseCoordinateSpace(space, &seq.space); !s.ok()) {
    return FieldError("space", s.message());
  }
  const auto fps = j.find("fps");
  if (fps == j.end()) return FieldError("fps", "missing");
  if (!fps->is_number()) return FieldError("fps", "must be a number");
  seq.fps = fps->get<double>();

  const auto joints = j.find("joints");
  if (joints == j.end()) return FieldError("joints", "missing");
  if (!joints->is_array() || joints->size() != kNumJoints) {
    return FieldError("joints",
                      absl::StrCat("must list the ", kNumJoints, " joints"));
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const json& name = (*joints)[k];
    if (!name.is_string() ||
        name.get<std::string>() != internal::JointName(k)) {
      return FieldError("joints", absl::StrCat("entry ", k, " must be \"",
                                               internal::JointName(k),
                                               "\", got ", name.dump()));
    }
  }
  const auto frames = j.find("frames");
  if (frames == j.end()) return FieldError("frames", "missing");
  if (auto s = ReadFrames(*frames, &seq); !s.ok()) return s;
  if (auto s = ValidateSequence(seq); !s.ok()) return s;
  return seq;
}

std::string WriteSequenceJson(const SkeletonSequence& seq) {
  // nlohmann writes doubles in shortest round-trip form, so this is exact.
  return SequenceToJson(seq).dump() + "\n";
}

absl::StatusOr<SkeletonSequence> ReadSequenceJson(std::string_view text) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("invalid JSON: ", e.what()));
  }
  return SequenceFromJson(j);
}

absl::StatusOr<SkeletonSequence> ReadSequenceFile(
    const std::filesystem::path& path) {
  const std::string name = path.string();
  const bool is_json = EndsWithNoCase(name, ".json");
  if (!is_json && !EndsWithNoCase(name, ".csv")) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": unknown extension (expected .json or .csv)"));
  }
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    return absl::NotFoundError(absl::StrCat(name, ": ", ec.message()));
  }
  if (size > kMaxFileBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": file of ", size, " bytes is too large"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) {
    return absl::NotFoundError(absl::StrCat(name, ": cannot open"));
  }
  std::ostringstream buf;
  buf << in.rdbuf();
  if (!in && !in.eof()) {
    return absl::InternalError(absl::StrCat(name, ": read failed"));
  }
  const std::string text = buf.str();
  absl::StatusOr<SkeletonSequence> seq =
      is_json ? ReadSequenceJson(text) : ReadSequenceCsv(text);
  if (!seq.ok()) {
    return absl::Status(seq.status().code(),
                        absl::StrCat(name, ": ", seq.status().message()));
  }
  return seq;
}

absl::Status WriteSequenceFile(const std::filesystem::path& path,
                               const SkeletonSequence& seq) {
  const std::string name = path.string();
  const bool is_json = EndsWithNoCase(name, ".json");
  if (!is_json && !EndsWithNoCase(name, ".csv")) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": unknown extension (expected .json or .csv)"));
  }
  if (auto s = ValidateSequence(seq); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": not written, ", s.message()));
  }
  const std::string text =
      is_json ? WriteSequenceJson(seq) : WriteSequenceCsv(seq);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
      return absl::InternalError(absl::StrCat(tmp.string(), ": write failed"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    return absl::InternalError(absl::StrCat(name, ": rename failed: ", why));
  }
  return absl::OkStatus();
}

}  // namespace toonstyle
