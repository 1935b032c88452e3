// AnimatedDrawings character configs (char_cfg.yaml) -> 17 key points.
//
// A char_cfg.yaml holds the drawing's `width`, `height` and a `skeleton`
// list of {name, loc: [x, y], parent} in image pixels (y down). Its 16
// joints come from a COCO pose (AnimatedDrawings' image_to_annotations):
// hip = mid hips, torso = mid shoulders, and "neck" = the COCO nose. So we
// map (see core/io/README.md):
//   pelvis = hip (else root), thorax = torso, head = neck (the nose),
//   neck = mid(torso, neck), spine = mid(pelvis, thorax),
//   limbs: left_/right_ shoulder, elbow, hand (wrist), hip, knee, foot.
// Each derived point is listed in the warnings.
//
// Thread-safety: pure functions over their arguments.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::io {

struct CharJoint {
  std::string name;
  Eigen::Vector2d loc = Eigen::Vector2d::Zero();  // pixels, y down
  std::string parent;                             // empty for the root
};

struct CharCfg {
  int width = 0;   // image size in pixels
  int height = 0;
  std::vector<CharJoint> joints;  // in file order
};

// Parses char_cfg.yaml text. Errors name the file, the line (for YAML
// syntax errors) and the joint/field: missing width/height/skeleton/name/
// loc, a loc that is not two numbers, duplicate names, unknown parents.
absl::StatusOr<CharCfg> ParseCharCfg(std::string_view yaml_text,
                                     std::string_view file_name_for_messages);
absl::StatusOr<CharCfg> ReadCharCfgFile(const std::string& path);

struct CharCfgImport {
  SkeletonSequence sequence;  // one frame, kImage, "px", image size set
  std::map<std::string, std::string> mapping;  // key point -> source
  std::vector<std::string> warnings;           // derived points
};

// One-frame sequence of the 17 key points. Errors if a joint the mapping
// needs (hip or root, torso, neck, the 12 limb joints) is absent.
absl::StatusOr<CharCfgImport> CharCfgToSequence(const CharCfg& cfg,
                                                const std::string& character = "");

}  // namespace toonstyle::io
