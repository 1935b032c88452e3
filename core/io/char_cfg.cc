// AnimatedDrawings char_cfg.yaml reader and its 17-key-point mapping.
#include "core/io/char_cfg.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "absl/status/status.h"
#include "core/io/str_util.h"

namespace toonstyle::io {
using internal::Cat;

namespace {

class CfgParser {
 public:
  CfgParser(std::string_view text, std::string_view file)
      : text_(text), file_(file) {}

  absl::StatusOr<CharCfg> Run() {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text_));
    } catch (const YAML::ParserException& e) {
      return absl::InvalidArgumentError(Cat(
          file_, ":", e.mark.line + 1, ": YAML syntax error: ", e.msg));
    } catch (const YAML::Exception& e) {
      return absl::InvalidArgumentError(
          Cat(file_, ": YAML error: ", e.what()));
    }
    try {
      return Convert(root);
    } catch (const YAML::Exception& e) {  // a conversion we did not check
      return absl::InvalidArgumentError(
          Cat(file_, ":", e.mark.line + 1, ": ", e.msg));
    }
  }

 private:
  absl::Status Error(const YAML::Node& at, std::string_view what) const {
    const int line = at.IsDefined() ? at.Mark().line + 1 : 0;
    return absl::InvalidArgumentError(
        line > 0 ? Cat(file_, ":", line, ": ", what)
                 : Cat(file_, ": ", what));
  }

  absl::StatusOr<int> PositiveInt(const YAML::Node& root, const char* key) {
    const YAML::Node n = root[key];
    int v = 0;
    if (!n.IsDefined() || !n.IsScalar()) {
      return Error(root, Cat("missing field '", key, "'"));
    }
    if (!YAML::convert<int>::decode(n, v) || v <= 0) {
      return Error(n, Cat("'", key, "' is not a positive integer"));
    }
    return v;
  }

  absl::StatusOr<CharCfg> Convert(const YAML::Node& root) {
    if (!root.IsMap()) return Error(root, "top level is not a mapping");
    CharCfg cfg;
    absl::StatusOr<int> w = PositiveInt(root, "width");
    if (!w.ok()) return w.status();
    absl::StatusOr<int> h = PositiveInt(root, "height");
    if (!h.ok()) return h.status();
    cfg.width = *w;
    cfg.height = *h;
    const YAML::Node skel = root["skeleton"];
    if (!skel.IsDefined()) return Error(root, "missing field 'skeleton'");
    if (!skel.IsSequence()) return Error(skel, "'skeleton' is not a list");
    std::set<std::string> names;
    for (size_t i = 0; i < skel.size(); ++i) {
      const YAML::Node j = skel[i];
      const std::string where = Cat("skeleton[", i, "]");
      if (!j.IsMap()) return Error(j, where + " is not a mapping");
      CharJoint joint;
      if (!j["name"].IsDefined() || !j["name"].IsScalar() ||
          j["name"].Scalar().empty()) {
        return Error(j, where + ": missing field 'name'");
      }
      joint.name = j["name"].Scalar();
      const std::string jw = Cat(where, " ('", joint.name, "')");
      const YAML::Node loc = j["loc"];
      if (!loc.IsDefined()) return Error(j, jw + ": missing field 'loc'");
      if (!loc.IsSequence() || loc.size() != 2) {
        return Error(loc, jw + ": 'loc' is not [x, y]");
      }
      for (int k = 0; k < 2; ++k) {
        double v = 0;
        if (!loc[k].IsScalar() || !YAML::convert<double>::decode(loc[k], v) ||
            !std::isfinite(v)) {
          return Error(loc, jw + ": 'loc' is not two finite numbers");
        }
        joint.loc[k] = v;
      }
      const YAML::Node parent = j["parent"];
      if (!parent.IsDefined()) return Error(j, jw + ": missing field 'parent'");
      if (!parent.IsNull()) {
        if (!parent.IsScalar()) return Error(parent, jw + ": bad 'parent'");
        joint.parent = parent.Scalar();
      }
      if (!names.insert(joint.name).second) {
        return Error(j, Cat(jw, ": duplicate joint name"));
      }
      cfg.joints.push_back(std::move(joint));
    }
    int roots = 0;
    for (size_t i = 0; i < cfg.joints.size(); ++i) {
      const CharJoint& j = cfg.joints[i];
      if (j.parent.empty()) {
        ++roots;
      } else if (!names.count(j.parent) || j.parent == j.name) {
        return Error(skel[i], Cat("joint '", j.name,
                                           "': unknown parent '", j.parent,
                                           "'"));
      }
    }
    if (roots != 1) {
      return Error(skel, Cat("skeleton has ", roots,
                                      " roots (parent: null), expected 1"));
    }
    return cfg;
  }

  std::string_view text_;
  std::string_view file_;
};

}  // namespace

absl::StatusOr<CharCfg> ParseCharCfg(std::string_view yaml_text,
                                     std::string_view file_name_for_messages) {
  return CfgParser(yaml_text, file_name_for_messages).Run();
}

absl::StatusOr<CharCfg> ReadCharCfgFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(Cat("cannot open ", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseCharCfg(ss.str(), path);
}

absl::StatusOr<CharCfgImport> CharCfgToSequence(const CharCfg& cfg,
                                                const std::string& character) {
  auto find = [&](std::string_view name) -> const CharJoint* {
    for (const CharJoint& j : cfg.joints) {
      if (j.name == name) return &j;
    }
    return nullptr;
  };
  CharCfgImport out;
  SkeletonSequence& seq = out.sequence;
  seq.character = character;
  seq.space = CoordinateSpace::kImage;
  seq.unit = "px";
  seq.image_width = cfg.width;
  seq.image_height = cfg.height;
  seq.points = Eigen::MatrixXd::Constant(
      1, kFeatureDim, std::numeric_limits<double>::quiet_NaN());
  seq.confidence = Eigen::MatrixXd::Ones(1, kNumJoints);

  // Key point <- joint name (and a fallback name, AnimatedDrawings writes
  // both root and hip at the mid hips).
  struct Direct {
    Joint kp;
    std::string_view name, fallback;
  };
  const Direct table[] = {
      {Joint::kPelvis, "hip", "root"},  {Joint::kThorax, "torso", ""},
      {Joint::kHead, "neck", ""},        {Joint::kRHip, "right_hip", ""},
      {Joint::kRKnee, "right_knee", ""}, {Joint::kRAnkle, "right_foot", ""},
      {Joint::kLHip, "left_hip", ""},    {Joint::kLKnee, "left_knee", ""},
      {Joint::kLAnkle, "left_foot", ""}, {Joint::kLShoulder, "left_shoulder", ""},
      {Joint::kLElbow, "left_elbow", ""}, {Joint::kLWrist, "left_hand", ""},
      {Joint::kRShoulder, "right_shoulder", ""},
      {Joint::kRElbow, "right_elbow", ""}, {Joint::kRWrist, "right_hand", ""}};
  for (const Direct& d : table) {
    const CharJoint* j = find(d.name);
    if (j == nullptr && !d.fallback.empty()) j = find(d.fallback);
    if (j == nullptr) {
      return absl::InvalidArgumentError(
          Cat("char_cfg: no joint '", d.name, "' for key point '",
              kJointNames[Index(d.kp)], "'"));
    }
    seq.set(0, Index(d.kp), j->loc);
    out.mapping[std::string(kJointNames[Index(d.kp)])] = j->name;
  }
  auto mid = [&](Joint kp, Joint a, Joint b) {
    seq.set(0, Index(kp), 0.5 * (seq.at(0, Index(a)) + seq.at(0, Index(b))));
    const std::string desc = Cat("midpoint(", kJointNames[Index(a)],
                                          ", ", kJointNames[Index(b)], ")");
    out.mapping[std::string(kJointNames[Index(kp)])] = desc;
    out.warnings.push_back(
        Cat("char_cfg: ", kJointNames[Index(kp)], " = ", desc));
  };
  // AnimatedDrawings' "neck" is the nose, so our neck lies below it.
  mid(Joint::kNeck, Joint::kThorax, Joint::kHead);
  mid(Joint::kSpine, Joint::kPelvis, Joint::kThorax);
  return out;
}

}  // namespace toonstyle::io
