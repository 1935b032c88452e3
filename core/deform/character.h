// A drawn character: its image, silhouette and rest pose (issue 8; paper
// Section 5), and its body parts.
//
// Images are in the drawing's own pixels, x right, y down. The rest pose is
// the 17 key points (core/skeleton/joints.h) where the drawing shows them.
// Importers: AnimatedDrawings character folders (texture.png, mask.png,
// char_cfg.yaml, whose 16 joints map to the 17 key points as
// core/io/char_cfg.h describes), or images plus explicit rest points.
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/skeleton/joints.h"
#include "core/skeleton/unify.h"

namespace toonstyle::deform {

struct Character {
  std::string name;
  cv::Mat texture;       // CV_8UC4 BGRA, straight alpha, zero outside the mask
  cv::Mat mask;          // CV_8UC1, 255 inside the silhouette, 0 outside
  Eigen::MatrixXd rest;  // 17 by 2 key points in image pixels
};

// Largest texture side accepted (a drawing, not a poster).
inline constexpr int kMaxCharacterSide = 8192;

// OK when texture and mask have one size (1..kMaxCharacterSide), the mask
// has foreground, and every rest key point is finite and inside the image;
// errors name the field (and the joint).
absl::Status ValidateCharacter(const Character& c);

// From encoded images (PNG or anything OpenCV reads): texture (BGR or BGRA;
// its alpha becomes alpha x mask, so the mask is the silhouette), mask (grey or colour: > 127 is
// inside), and a rest pose from either 34 numbers (x, y per key point) or a
// char_cfg.yaml text (when rest_points is empty).
absl::StatusOr<Character> CharacterFromImages(std::string name, std::string_view texture_bytes,
                                              std::string_view mask_bytes,
                                              const std::vector<double>& rest_points,
                                              std::string_view char_cfg_yaml);

// An AnimatedDrawings character folder: texture.png, mask.png, char_cfg.yaml.
absl::StatusOr<Character> ReadAnimatedDrawingsCharacter(const std::string& dir, std::string name = "");

// The rest pose's bone lengths (pixels).
absl::StatusOr<BodyProportion> RestProportion(const Character& c);

// Body parts of the drawing, each a chain of bones; triangles are labelled
// by the part whose bones are nearest (LabelParts).
enum class BodyPart : int {
  kTorso = 0, kHead, kLUpperArm, kLForearm, kRUpperArm, kRForearm, kLThigh, kLShin, kRThigh, kRShin,
};
inline constexpr int kNumBodyParts = 10;
inline constexpr std::array<std::string_view, kNumBodyParts> kBodyPartNames = {
    "torso", "head", "l_upper_arm", "l_forearm", "r_upper_arm", "r_forearm",
    "l_thigh", "l_shin", "r_thigh", "r_shin"};

// The part a bone (named by its child joint, 1..16) belongs to.
BodyPart PartOfBone(int bone);

// Per triangle (F: #F by 3 into V: #V by 2, image pixels) the body part of
// the bone segment of `rest` (17 by 2) nearest to its centroid.
Eigen::VectorXi LabelParts(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& rest);

}  // namespace toonstyle::deform
