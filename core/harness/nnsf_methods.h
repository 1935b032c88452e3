// NNSF-based translation methods for the evaluation (evaluation.md "Style
// translation"), on the same footing as the rivals of core/harness/rivals.h:
// template-space clips in, template-space clips out.
//
// A clip's template points p become features (p + offset) * scale with the
// model's fixed FeatureMap (negatives, which a non-human pose could produce,
// are clipped to 0 and counted in notes()); styles play the characters and
// contents the motion classes of TrainFactors (factor_training.h).
//
// Methods:
//   - NNSF in any mode/transfer/timing of nnsf::NnsfOptions;
//   - plain NMF ("independent"): Algorithm 1 on each style alone from its
//     own seeded initialization, no pooled start, no class term; translation
//     U_src V_tgt. It shows what NNSF's shared start buys: without it the
//     components of different V_c need not mean the same thing.
//
// Thread-safety: as TranslationMethod (Train mutates; after it, const calls
// may run concurrently).
#pragma once

#include <memory>
#include <string>

#include "core/harness/rivals.h"
#include "core/factorization/nnsf_options.h"
#include "core/skeleton/feature_map.h"

namespace toonstyle::harness {

struct NnsfMethodOptions {
  std::string name = "nnsf";  // table name
  nnsf::NnsfOptions nnsf;
  bool independent = false;   // plain NMF per style (see header comment)
  // Place the translation as the model service does (style::PlaceTranslation:
  // bones at most their template length, the source's contacts kept);
  // false returns the transfer's raw postures with the source's root.
  bool place = true;
  FeatureMap feature_map;
};

std::unique_ptr<TranslationMethod> MakeNnsfMethod(const NnsfMethodOptions& options);

}  // namespace toonstyle::harness
