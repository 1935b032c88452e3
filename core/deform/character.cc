// Character import, validation and body parts (character.h).
#include "core/deform/character.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/char_cfg.h"
#include "core/store/file_util.h"

namespace toonstyle::deform {
namespace {

absl::StatusOr<cv::Mat> Decode(std::string_view bytes, int flags, const char* what) {
  if (bytes.empty()) return absl::InvalidArgumentError(absl::StrCat(what, " is empty"));
  const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat img;
  try {
    img = cv::imdecode(buf, flags);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": cannot decode: ", e.what()));
  }
  if (img.empty()) return absl::InvalidArgumentError(absl::StrCat(what, ": not an image OpenCV can decode"));
  if (img.depth() != CV_8U) return absl::InvalidArgumentError(absl::StrCat(what, ": not 8 bits per channel"));
  return img;
}

// Distance from p to segment ab.
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

}  // namespace

absl::Status ValidateCharacter(const Character& c) {
  if (c.texture.empty()) return absl::InvalidArgumentError("character texture is empty");
  if (c.texture.type() != CV_8UC4) return absl::InvalidArgumentError("character texture must be 8-bit BGRA");
  if (c.mask.empty() || c.mask.type() != CV_8UC1) return absl::InvalidArgumentError("character mask must be 8-bit grey");
  if (c.texture.size() != c.mask.size())
    return absl::InvalidArgumentError(absl::StrFormat("texture is %dx%d but the mask %dx%d", c.texture.cols,
                                                      c.texture.rows, c.mask.cols, c.mask.rows));
  if (c.texture.cols > kMaxCharacterSide || c.texture.rows > kMaxCharacterSide)
    return absl::InvalidArgumentError(absl::StrFormat("character image %dx%d is larger than %d a side",
                                                      c.texture.cols, c.texture.rows, kMaxCharacterSide));
  if (cv::countNonZero(c.mask) == 0) return absl::InvalidArgumentError("character mask has no foreground pixels");
  if (c.rest.rows() != kNumJoints || c.rest.cols() != 2)
    return absl::InvalidArgumentError(absl::StrCat("rest pose must be 17 by 2, got ", c.rest.rows(), " by ", c.rest.cols()));
  for (int j = 0; j < kNumJoints; ++j) {
    const double x = c.rest(j, 0), y = c.rest(j, 1);
    if (!std::isfinite(x) || !std::isfinite(y))
      return absl::InvalidArgumentError(absl::StrCat("rest pose: ", std::string(kJointNames[j]), " is not finite"));
    if (x < 0 || y < 0 || x > c.texture.cols || y > c.texture.rows)
      return absl::InvalidArgumentError(absl::StrFormat("rest pose: %s at (%.1f, %.1f) is outside the %dx%d image",
                                                        std::string(kJointNames[j]), x, y, c.texture.cols, c.texture.rows));
  }
  return absl::OkStatus();
}

absl::StatusOr<Character> CharacterFromImages(std::string name, std::string_view texture_bytes,
                                              std::string_view mask_bytes,
                                              const std::vector<double>& rest_points,
                                              std::string_view char_cfg_yaml) {
  Character c;
  c.name = std::move(name);
  absl::StatusOr<cv::Mat> tex = Decode(texture_bytes, cv::IMREAD_UNCHANGED, "texture");
  if (!tex.ok()) return tex.status();
  absl::StatusOr<cv::Mat> mask = Decode(mask_bytes, cv::IMREAD_GRAYSCALE, "mask");
  if (!mask.ok()) return mask.status();
  cv::threshold(*mask, c.mask, 127, 255, cv::THRESH_BINARY);
  switch (tex->channels()) {
    case 4: {
      // The silhouette is the mask's, whatever the texture's alpha says
      // (AnimatedDrawings' texture.png is opaque everywhere).
      if (tex->size() != c.mask.size())
        return absl::InvalidArgumentError(absl::StrFormat("texture is %dx%d but the mask %dx%d", tex->cols, tex->rows,
                                                          c.mask.cols, c.mask.rows));
      std::vector<cv::Mat> ch;
      cv::split(*tex, ch);
      cv::multiply(ch[3], c.mask, ch[3], 1.0 / 255.0);
      cv::merge(ch, c.texture);
      break;
    }
    case 3:
    case 1: {
      cv::Mat bgr;
      if (tex->channels() == 1) cv::cvtColor(*tex, bgr, cv::COLOR_GRAY2BGR); else bgr = *tex;
      if (bgr.size() != c.mask.size())
        return absl::InvalidArgumentError(absl::StrFormat("texture is %dx%d but the mask %dx%d", bgr.cols, bgr.rows,
                                                          c.mask.cols, c.mask.rows));
      std::vector<cv::Mat> ch;
      cv::split(bgr, ch);
      ch.push_back(c.mask);
      cv::merge(ch, c.texture);
      break;
    }
    default:
      return absl::InvalidArgumentError(absl::StrCat("texture has ", tex->channels(), " channels"));
  }
  c.rest.resize(kNumJoints, 2);
  if (!rest_points.empty()) {
    if (rest_points.size() != static_cast<size_t>(2 * kNumJoints))
      return absl::InvalidArgumentError(absl::StrCat("rest points: ", rest_points.size(), " numbers, expected 34"));
    for (int j = 0; j < kNumJoints; ++j) c.rest.row(j) << rest_points[2 * j], rest_points[2 * j + 1];
  } else {
    if (char_cfg_yaml.empty())
      return absl::InvalidArgumentError("character needs rest points or a char_cfg.yaml");
    absl::StatusOr<io::CharCfg> cfg = io::ParseCharCfg(char_cfg_yaml, "char_cfg.yaml");
    if (!cfg.ok()) return cfg.status();
    absl::StatusOr<io::CharCfgImport> imp = io::CharCfgToSequence(*cfg, c.name);
    if (!imp.ok()) return imp.status();
    if (cfg->width != c.texture.cols || cfg->height != c.texture.rows)
      return absl::InvalidArgumentError(absl::StrFormat("char_cfg.yaml says %dx%d but the texture is %dx%d",
                                                        cfg->width, cfg->height, c.texture.cols, c.texture.rows));
    for (int j = 0; j < kNumJoints; ++j) c.rest.row(j) = imp->sequence.at(0, j).transpose();
  }
  if (absl::Status s = ValidateCharacter(c); !s.ok()) return s;
  return c;
}

absl::StatusOr<Character> ReadAnimatedDrawingsCharacter(const std::string& dir, std::string name) {
  namespace fs = std::filesystem;
  if (name.empty()) name = fs::path(dir).filename().string();
  absl::StatusOr<std::string> tex = store::ReadWholeFile(fs::path(dir) / "texture.png");
  if (!tex.ok()) return tex.status();
  absl::StatusOr<std::string> mask = store::ReadWholeFile(fs::path(dir) / "mask.png");
  if (!mask.ok()) return mask.status();
  absl::StatusOr<std::string> cfg = store::ReadWholeFile(fs::path(dir) / "char_cfg.yaml");
  if (!cfg.ok()) return cfg.status();
  absl::StatusOr<Character> c = CharacterFromImages(std::move(name), *tex, *mask, {}, *cfg);
  if (!c.ok()) return absl::Status(c.status().code(), absl::StrCat(dir, ": ", c.status().message()));
  return c;
}

absl::StatusOr<BodyProportion> RestProportion(const Character& c) {
  BodyProportion p;
  for (int j = 1; j < kNumJoints; ++j) {
    p.bone_length[j] = (c.rest.row(j) - c.rest.row(kJointParents[j])).norm();
  }
  if (absl::Status s = ValidateProportion(p); !s.ok())
    return absl::InvalidArgumentError(absl::StrCat(c.name, ": rest pose: ", s.message()));
  return p;
}

BodyPart PartOfBone(int bone) {
  switch (static_cast<Joint>(bone)) {
    case Joint::kLElbow: return BodyPart::kLUpperArm;
    case Joint::kLWrist: return BodyPart::kLForearm;
    case Joint::kRElbow: return BodyPart::kRUpperArm;
    case Joint::kRWrist: return BodyPart::kRForearm;
    case Joint::kLKnee: return BodyPart::kLThigh;
    case Joint::kLAnkle: return BodyPart::kLShin;
    case Joint::kRKnee: return BodyPart::kRThigh;
    case Joint::kRAnkle: return BodyPart::kRShin;
    case Joint::kHead: return BodyPart::kHead;
    default: return BodyPart::kTorso;  // pelvis-hip, spine, thorax, neck, shoulders
  }
}

Eigen::VectorXi LabelParts(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& rest) {
  Eigen::VectorXi out(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector2d c = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).transpose() / 3;
    double best = std::numeric_limits<double>::infinity();
    int part = 0;
    for (int b = 1; b < kNumJoints; ++b) {
      const double d = SegmentDistance(c, rest.row(kJointParents[b]).transpose(), rest.row(b).transpose());
      if (d < best) {
        best = d;
        part = static_cast<int>(PartOfBone(b));
      }
    }
    out(f) = part;
  }
  return out;
}

}  // namespace toonstyle::deform
