// Style translation (nnsf.md section 5): X~ = U_src V_tgt, mapped back into
// the target character's proportions.
#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/factorization/sparse_coding.h"
#include "core/style/factor_training.h"
#include "core/style/placement.h"
#include "core/style/style_model.h"
#include "core/skeleton/bones.h"

namespace toonstyle::style {
namespace {

struct Encoded {
  UnifiedSequence unified;
  EncodeResult codes;
  Eigen::MatrixXd features;  // the source's features
};

absl::StatusOr<Encoded> EncodeSequence(const StyleModel& model,
                                       const SkeletonSequence& seq, int c,
                                       int encode_iter, bool encode = true) {
  if (absl::Status st = ValidateSequence(seq); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("sequence: ", st.message()));
  }
  if (absl::Status st = RequireComplete(seq); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("sequence: ", st.message()));
  }
  if (seq.num_frames() == 0) {
    return absl::InvalidArgumentError("sequence: no frames");
  }
  if (seq.space == CoordinateSpace::kTemplate) {
    return absl::InvalidArgumentError(
        "sequence is already in template space; pass it in the character's "
        "own proportions");
  }
  absl::StatusOr<Unifier> unifier = Unifier::Create(model.proportions[c]);
  if (!unifier.ok()) return unifier.status();
  absl::StatusOr<UnifiedSequence> u = unifier->ToTemplate(seq);
  if (!u.ok()) return u.status();
  absl::StatusOr<Eigen::MatrixXd> X = ToFeatures(model.feature_map, u->templ);
  if (!X.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "sequence does not fit the model's feature box after unification to '",
        model.characters[c], "' (is it that character's motion?): ",
        X.status().message()));
  }
  Encoded out;
  if (encode) {
    nnsf::NnsfOptions opts = model.options;
    if (encode_iter > 0) opts.encode_iter = encode_iter;
    absl::StatusOr<nnsf::Summary> s =
        nnsf::EncodeFixedV(*X, model.factors.V[c], opts, &out.codes.codes);
    if (!s.ok()) return s.status();
    out.codes.objective = s->final_objective;
    out.codes.iterations = s->iterations;
  }
  out.unified = std::move(*u);
  out.features = *std::move(X);
  return out;
}

}  // namespace

absl::StatusOr<EncodeResult> Encode(const StyleModel& model,
                                    const SkeletonSequence& sequence,
                                    std::string_view character,
                                    int encode_iter) {
  absl::StatusOr<int> c = model.CharacterIndex(
      character.empty() ? std::string_view(sequence.character) : character);
  if (!c.ok()) return c.status();
  absl::StatusOr<Encoded> e = EncodeSequence(model, sequence, *c, encode_iter);
  if (!e.ok()) return e.status();
  return std::move(e->codes);
}

absl::StatusOr<TranslateResult> Translate(const StyleModel& model,
                                          const SkeletonSequence& source,
                                          std::string_view source_character,
                                          std::string_view target_character,
                                          const TranslateOptions& options) {
  absl::StatusOr<int> src = model.CharacterIndex(
      source_character.empty() ? std::string_view(source.character)
                               : source_character);
  if (!src.ok()) return src.status();
  absl::StatusOr<int> tgt = model.CharacterIndex(target_character);
  if (!tgt.ok()) return tgt.status();

  absl::StatusOr<Encoded> e =
      EncodeSequence(model, source, *src, options.encode_iter, /*encode=*/false);
  if (!e.ok()) return e.status();

  // X~ (options.transfer: U_src V_tgt or the residual form), optionally
  // warped in time, then the inverse affine map into template coordinates.
  nnsf::NnsfOptions topts = model.options;
  if (options.encode_iter > 0) topts.encode_iter = options.encode_iter;
  StyleStatistics stats = model.stats;
  if (stats.tempo.size() != static_cast<Eigen::Index>(model.characters.size()))
    stats.tempo = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.characters.size()));
  absl::StatusOr<TranslatedFeatures> tf = TranslateFeatures(
      model.factors, stats, model.feature_map, topts, e->features, *src, *tgt,
      source.fps > 0 ? source.fps : 30.0);
  if (!tf.ok()) return tf.status();
  const Eigen::MatrixXd raw = FromFeatures(model.feature_map, tf->X);

  // A body on the ground (placement.h): bones at most their template length,
  // the source's foot contacts kept. The root is handled in template units
  // (relative to frame 0, divided by the source's standing height, y up) and
  // mapped back with the target's height, so a taller target travels
  // farther.
  const double fps = source.fps > 0 ? source.fps : 30.0;
  const double flip = e->unified.original_space == CoordinateSpace::kImage ? -1.0 : 1.0;
  const Eigen::MatrixXd& src_root = e->unified.root;
  const Eigen::RowVector2d origin = src_root.row(0);
  const double h_src = StandingHeight(model.proportions[*src]);
  const double h_tgt = StandingHeight(model.proportions[*tgt]);
  Eigen::MatrixXd root_t = (src_root.rowwise() - origin) / h_src;
  root_t.col(1) *= flip;
  const PlacedClip placed = PlaceTranslation(raw, e->unified.templ.points, root_t, fps);
  const Eigen::MatrixXd& templ = placed.points;
  Eigen::MatrixXd root = placed.root * h_tgt;
  root.col(1) *= flip;
  root.rowwise() += origin;

  absl::StatusOr<Unifier> target = Unifier::Create(model.proportions[*tgt]);
  if (!target.ok()) return target.status();
  absl::StatusOr<SkeletonSequence> out =
      target->FromTemplatePoints(templ, root, e->unified.original_space);
  if (!out.ok()) return out.status();

  TranslateResult result;
  result.sequence = std::move(*out);
  result.sequence.character = model.characters[*tgt];
  result.sequence.motion_class = source.motion_class;
  result.sequence.fps = source.fps;
  result.sequence.unit = model.units[*tgt].empty() ? source.unit : model.units[*tgt];
  result.sequence.image_width = source.image_width;
  result.sequence.image_height = source.image_height;

  result.template_sequence = e->unified.templ;
  result.template_sequence.points = templ;
  result.time_scale = tf->time_scale;
  result.template_sequence.confidence.setOnes(templ.rows(), kNumJoints);
  result.template_sequence.character = model.characters[*tgt];
  result.encode_objective = tf->encode_objective;
  result.encode_iterations = tf->encode_iterations;
  return result;
}

}  // namespace toonstyle::style
