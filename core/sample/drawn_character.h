// A procedural drawn character for the demo: the project's own stand-in for
// a user's drawing (issue 8), so that `scripts/demo.sh` needs no outside
// data. A front-facing cartoon figure with outlined limbs, a face and
// clothes coloured by the character, drawn from the character's proportions
// (characters.h), with its 17 rest key points where the drawing shows them.
//
// Thread-safety: a pure function.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/sample/characters.h"

namespace toonstyle::sample {

struct DrawnCharacter {
  cv::Mat texture;       // CV_8UC4 BGRA, alpha = mask
  cv::Mat mask;          // CV_8UC1, 255 inside
  Eigen::MatrixXd rest;  // 17 by 2 key points, image pixels (y down)
};

// `pixels_per_cm` sets the drawing's size (default ~ 500 px tall).
DrawnCharacter DrawCharacter(const SampleCharacterTraits& traits, int index, double pixels_per_cm = 2.6);

}  // namespace toonstyle::sample
