#include "core/io/rig_clip.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "absl/status/status.h"
#include "core/io/str_util.h"

namespace toonstyle::io {
namespace {

using internal::Cat;

absl::StatusOr<std::string> ReadText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return absl::NotFoundError(Cat("cannot open ", p.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Width and height from a PNG's IHDR chunk (bytes 16..23, big endian).
bool PngSize(const std::filesystem::path& p, int* w, int* h) {
  std::ifstream in(p, std::ios::binary);
  unsigned char b[24];
  if (!in.read(reinterpret_cast<char*>(b), sizeof(b))) return false;
  static const unsigned char kMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(kMagic, kMagic + 8, b) || std::string(b + 12, b + 16) != "IHDR") return false;
  auto be = [&](int at) {
    return (b[at] << 24) | (b[at + 1] << 16) | (b[at + 2] << 8) | b[at + 3];
  };
  *w = be(16);
  *h = be(20);
  return *w > 0 && *h > 0;
}

}  // namespace

absl::StatusOr<SkeletonSequence> ParseRigClip(std::string_view bones_json,
                                              std::string_view map_json,
                                              std::string_view clip_name,
                                              const RigClipOptions& options) {
  nlohmann::json bones, map;
  try {
    bones = nlohmann::json::parse(bones_json);
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(Cat("bones.json: ", e.what()));
  }
  try {
    map = nlohmann::json::parse(map_json);
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(Cat("keypoints17_map.json: ", e.what()));
  }
  if (!map.is_object() || !map.contains(std::string(clip_name))) {
    return absl::NotFoundError(Cat("keypoints17_map.json has no entry '", clip_name, "'"));
  }
  const nlohmann::json& names = map.at(std::string(clip_name));
  if (!names.is_array() || names.size() != static_cast<size_t>(kNumJoints)) {
    return absl::InvalidArgumentError(Cat("keypoints17_map.json '", clip_name, "': expected ",
                                          kNumJoints, " bone names (or null)"));
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (!names[j].is_null() && !names[j].is_string()) {
      return absl::InvalidArgumentError(Cat("keypoints17_map.json '", clip_name, "', ",
                                            kJointNames[j], ": not a bone name or null"));
    }
  }
  if (!bones.is_array() || bones.empty()) {
    return absl::InvalidArgumentError("bones.json: expected a non-empty list of frames");
  }
  if (bones.size() > static_cast<size_t>(kMaxSequenceFrames)) {
    return absl::InvalidArgumentError(Cat("bones.json: ", bones.size(), " frames is too many"));
  }
  SkeletonSequence s;
  s.character = options.character.empty() ? std::string(clip_name) : options.character;
  s.fps = options.fps;
  s.space = CoordinateSpace::kImage;
  s.unit = "px";
  s.image_width = options.image_width;
  s.image_height = options.image_height;
  s.Resize(static_cast<int>(bones.size()));
  for (int f = 0; f < s.num_frames(); ++f) {
    if (!bones[f].is_object()) {
      return absl::InvalidArgumentError(Cat("bones.json frame ", f, ": not an object"));
    }
    for (int j = 0; j < kNumJoints; ++j) {
      if (names[j].is_null()) continue;
      const std::string bone = names[j].get<std::string>();
      if (!bones[f].contains(bone)) continue;  // absent this frame: missing
      const nlohmann::json& xy = bones[f].at(bone);
      if (!xy.is_array() || xy.size() != 2 || !xy[0].is_number() || !xy[1].is_number()) {
        return absl::InvalidArgumentError(Cat("bones.json frame ", f, ", bone '", bone,
                                              "' (", kJointNames[j], "): expected [x, y]"));
      }
      const Eigen::Vector2d p(xy[0].get<double>(), xy[1].get<double>());
      if (!p.allFinite()) {
        return absl::InvalidArgumentError(Cat("bones.json frame ", f, ", bone '", bone,
                                              "': non-finite position"));
      }
      s.set(f, j, p);
      s.confidence(f, j) = 1;
    }
  }
  if (absl::Status st = ValidateSequence(s); !st.ok()) return st;
  return s;
}

absl::StatusOr<SkeletonSequence> ReadRigClip(const std::filesystem::path& clip_dir,
                                             const std::filesystem::path& map_file,
                                             const RigClipOptions& options) {
  absl::StatusOr<std::string> bones = ReadText(clip_dir / "bones.json");
  if (!bones.ok()) return bones.status();
  absl::StatusOr<std::string> map = ReadText(map_file);
  if (!map.ok()) return map.status();
  RigClipOptions o = options;
  if (o.image_width <= 0 || o.image_height <= 0) {
    std::vector<std::filesystem::path> pngs;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(clip_dir / "frames", ec)) {
      if (e.path().extension() == ".png") pngs.push_back(e.path());
    }
    std::sort(pngs.begin(), pngs.end());
    int w = 0, h = 0;
    if (!pngs.empty() && PngSize(pngs.front(), &w, &h)) {
      o.image_width = w;
      o.image_height = h;
    }
  }
  auto seq = ParseRigClip(*bones, *map, clip_dir.filename().string(), o);
  if (!seq.ok()) {
    return absl::Status(seq.status().code(),
                        Cat(clip_dir.string(), ": ", seq.status().message()));
  }
  return seq;
}

}  // namespace toonstyle::io
