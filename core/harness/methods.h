// The methods of the style-translation table by name (evaluation.md): the
// rivals of core/harness/rivals.h, plain NMF, and NNSF in every mode, transfer
// and timing option (core/harness/nnsf_methods.h), built with shared
// parameters so the CLI, the tests and the README use the same names.
//
//   copy            the source unchanged
//   mean_offset     + mean pose(target) - mean pose(source)
//   affine          per style pair ridge map on DTW-aligned pairs (Hsu 2005)
//   bilinear        asymmetric bilinear model (Tenenbaum & Freeman 2000), dim = rank
//   nmf             plain NMF per style, own initialization, U_src V_tgt
//   nnsf_paper      mode paper, transfer codes (the paper as read in nnsf.md)
//   nnsf_coupled    mode coupled (class term in line 1)
//   nnsf_proximal   mode proximal (gamma ||V_c - V_pooled||^2)
//   nnsf_aligned    mode aligned (coupled dictionaries on DTW-aligned frames)
//   nnsf_timing     mode paper + timing (tempo model)
//   nnsf_residual   mode paper + residual transfer
//   nnsf:<mode>+<option>...  any other combination, e.g.
//                   nnsf:aligned+residual_moments+smooth=1
//   nnsf_best       the project's default (style::DefaultTranslationOptions:
//                   mode aligned, transfer residual_moments, smooth 0.1 s)
//   ablation_moments  the default without the factorization's part: the
//                   moment transfer alone (it reads no codes)
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/factorization/nnsf_options.h"
#include "core/harness/translation_eval.h"

namespace toonstyle::harness {

struct MethodParams {
  nnsf::NnsfOptions nnsf;  // shared NNSF parameters (alpha, beta, gamma, iterations, seed)
  double affine_ridge = 1e-3;
  int bilinear_time_samples = 32;
};

// Every method name above, in table order.
std::vector<std::string> AllMethodNames();

// The named methods (unknown names: kInvalidArgument listing the known ones).
absl::StatusOr<std::vector<MethodSpec>> MakeMethods(const std::vector<std::string>& names,
                                                    const MethodParams& params);

// The NNSF options of a named NNSF method (e.g. "nnsf_best") on top of base.
absl::StatusOr<nnsf::NnsfOptions> NnsfOptionsFor(const std::string& name,
                                                    const nnsf::NnsfOptions& base);

}  // namespace toonstyle::harness
