// Rival style-translation methods for the evaluation (evaluation.md "Style
// translation", issue 3): the baselines NNSF is measured against.
//
// A clip is a #frames by 34 matrix of template-space key points, rows
// [x^1, y^1, ..., x^17, y^17] (core/skeleton/joints.h), labelled with a
// style (the "character") and a content (the motion class).
//
// Methods:
// - copy: the source unchanged (SRA 0 / CRA 1 by construction).
// - mean offset: source + mean pose of the target style - mean pose of the
//   source style, each mean over all training frames of that style.
// - affine (Hsu, Pulli & Popovic 2005, "Style translation for human motion",
//   reduced to a static per-frame map): for a (source style, target style)
//   pair, every training clip of one style is DTW-aligned (dtw.h) to every
//   clip of the same content in the other; a map x_t = A x_s + b (34 x 34 +
//   34) is fitted by ridge least squares on the aligned frame pairs. Pairs of
//   styles sharing no content fall back to mean offset (see notes()).
// - bilinear (Tenenbaum & Freeman 2000, "Separating style and content with
//   bilinear models", asymmetric model, their eq. 2-3): each (style,
//   content) cell is the mean of its clips resampled to T frames, vectorized
//   y_sc (34 T); y_sc = A_s b_c with A_s 34T by J, b_c of length J, fitted by
//   alternating ridge least squares over the observed cells only, starting
//   from the SVD of the matrix with missing cells filled by the style's mean.
//   Translation estimates b from the source with A_source and returns
//   A_target b, resampled back to the source's frame count.
//
// Thread-safety: Train mutates and must not overlap any other call. After
// Train, Translate and notes() are const and may be called from many threads
// at once (the affine method guards its lazily fitted maps with a mutex).
#pragma once

#include <limits>

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::harness {

// Number of columns of a posture clip: 17 key points, x and y.
inline constexpr int kClipColumns = 34;

struct LabeledClip {
  // #frames by 34 template-space key points.
  Eigen::MatrixXd frames;
  // Style label in [0, num_styles).
  int style = 0;
  // Content (motion class) label in [0, num_contents).
  int content = 0;
  // Frames per second (> 0); kept for methods that care about timing.
  double fps = 30;
  // Optional #frames by 2 root (pelvis) trajectory in template units,
  // relative to frame 0; empty when unknown. Methods translate the posture
  // only; the evaluation carries the source's root along (as the model
  // service does), resampled when a method changes the clip's length.
  Eigen::MatrixXd root;
};

// What a method returns: the translated postures and, for methods that move
// the body over the ground themselves (the product's contact-keeping root),
// its root trajectory.
struct TranslatedClip {
  // #frames by 34 template-space postures.
  Eigen::MatrixXd frames;
  // #frames by 2 root in template units, or empty: the source's root
  // (resampled to frames.rows() when the method changed the timing).
  Eigen::MatrixXd root;
};

class TranslationMethod {
 public:
  virtual ~TranslationMethod() = default;

  // Short name for tables: "copy", "mean_offset", "affine", "bilinear".
  virtual std::string name() const = 0;

  // Learns from labelled clips. Errors (kInvalidArgument) name the clip,
  // frame and column: no clips, an empty clip, a column count other than 34,
  // a non-finite entry, a style or content out of range, fps <= 0, or a bad
  // method option. A failed Train leaves the method untrained.
  virtual absl::Status Train(const std::vector<LabeledClip>& clips,
                             int num_styles, int num_contents) = 0;

  // The source clip (its style and content set) rendered in target_style:
  // #frames by 34 postures (and maybe a root), as many frames as the source unless the method also
  // changes timing (the NNSF `timing` option). Errors: not trained (kFailedPrecondition), a bad
  // source clip or target style (kInvalidArgument), or a style the training
  // data never showed (kFailedPrecondition).
  virtual absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                                   int target_style) const = 0;

  // Human-readable remarks gathered so far (e.g. "affine 3->5: no shared
  // content, used mean offset"), in the order they arose.
  virtual std::vector<std::string> notes() const { return {}; }

  // Reconstruction RMSE of the training frames in template units, for
  // methods that reconstruct them through a model (NaN otherwise).
  virtual double training_rmse() const {
    return std::numeric_limits<double>::quiet_NaN();
  }

  // Seconds the last Train spent fitting, when the method knows better than
  // the caller's clock (e.g. a model shared with an identical earlier
  // training); NaN = use the measured wall time.
  virtual double train_seconds() const {
    return std::numeric_limits<double>::quiet_NaN();
  }

  // Per-frame codes (#frames by #components) of a clip of a style the method
  // was trained on, for the class-separability metric. Methods without
  // codes return kUnimplemented.
  virtual absl::StatusOr<Eigen::MatrixXd> Codes(const LabeledClip& clip) const {
    (void)clip;
    return absl::UnimplementedError(name() + " has no codes");
  }
};

// The source unchanged.
std::unique_ptr<TranslationMethod> MakeCopy();

// Source + (mean pose of target style) - (mean pose of source style).
std::unique_ptr<TranslationMethod> MakeMeanOffset();

// Per style pair affine map on DTW-aligned frame pairs. `ridge` (>= 0) is
// relative to the mean per-coordinate variance of the aligned source frames
// and shrinks A towards the identity (so poorly determined directions behave
// like mean offset rather than collapsing to the target's mean pose).
std::unique_ptr<TranslationMethod> MakeAffine(double ridge = 1e-3);

// Asymmetric bilinear model with `dim` (>= 1; capped at the number of
// contents seen) content dimensions on clips resampled to `time_samples`
// (>= 2) frames.
std::unique_ptr<TranslationMethod> MakeBilinear(int dim = 8,
                                                int time_samples = 32);

// Checks one clip: non-empty, 34 columns, finite, fps > 0, labels in range.
// `what` names the clip in messages (e.g. "training clip 4").
absl::Status ValidateLabeledClip(const LabeledClip& clip, int num_styles,
                                 int num_contents, const std::string& what);

}  // namespace toonstyle::harness
