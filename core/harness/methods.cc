// Method registry of the evaluation (methods.h).
#include "core/harness/methods.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "core/harness/rivals.h"
#include "core/harness/nnsf_methods.h"
#include "core/style/style_model.h"

namespace toonstyle::harness {

std::vector<std::string> AllMethodNames() {
  return {"copy",          "mean_offset",   "affine",      "bilinear",
          "nmf",           "nnsf_paper",    "nnsf_coupled", "nnsf_proximal",
          "nnsf_aligned",  "nnsf_timing",   "nnsf_residual", "nnsf_best",
          "ablation_moments"};
}

absl::StatusOr<nnsf::NnsfOptions> NnsfOptionsFor(const std::string& name,
                                                    const nnsf::NnsfOptions& base) {
  nnsf::NnsfOptions o = base;
  o.transfer = "codes";
  o.timing = false;
  o.smooth_seconds = 0;
  if (name == "nnsf_paper" || name == "nmf") {
    o.mode = "paper";
  } else if (name == "nnsf_coupled") {
    o.mode = "coupled";
  } else if (name == "nnsf_proximal") {
    o.mode = "proximal";
  } else if (name == "nnsf_aligned") {
    o.mode = "aligned";
  } else if (name == "nnsf_timing") {
    o.mode = "paper";
    o.timing = true;
  } else if (name == "nnsf_residual") {
    o.mode = "paper";
    o.transfer = "residual";
  } else if (name == "nnsf_best") {
    const nnsf::NnsfOptions best = style::DefaultTranslationOptions();
    o.mode = best.mode;
    o.transfer = best.transfer;
    o.timing = best.timing;
    o.smooth_seconds = best.smooth_seconds;
  } else if (name == "ablation_moments") {
    // The default without what the factorization adds: its moment transfer
    // alone (which reads no codes).
    o.mode = style::DefaultTranslationOptions().mode;
    o.transfer = "moments";
  } else if (absl::StartsWith(name, "nnsf:")) {
    // nnsf:<mode>[+residual][+codes][+timing][+smooth=S][+gamma=G][+beta=B][+stride=N]
    std::vector<std::string> parts = absl::StrSplit(name.substr(5), '+', absl::SkipEmpty());
    if (parts.empty()) return absl::InvalidArgumentError(absl::StrCat("'", name, "': no mode"));
    o.mode = parts[0];
    for (size_t i = 1; i < parts.size(); ++i) {
      const std::string& p = parts[i];
      const size_t eq = p.find('=');
      const std::string key = p.substr(0, eq);
      const std::string value = eq == std::string::npos ? "" : p.substr(eq + 1);
      double x = 0;
      const bool num = absl::SimpleAtod(value, &x);
      bool transfer = false;
      for (const char* t : nnsf::kTransfers) transfer = transfer || key == t;
      if (transfer) {
        o.transfer = key;
      } else if (key == "timing") {
        o.timing = true;
      } else if (key == "smooth" && num) {
        o.smooth_seconds = x;
      } else if (key == "gamma" && num) {
        o.gamma = x;
      } else if (key == "beta" && num) {
        o.beta = x;
      } else if (key == "alpha" && num) {
        o.alpha = x;
      } else if (key == "stride" && num) {
        o.align_stride = static_cast<int>(x);
      } else {
        return absl::InvalidArgumentError(absl::StrCat("'", name, "': unknown option '", p,
                                                       "' (a transfer: ", absl::StrJoin(nnsf::kTransfers, ", "), "; timing, smooth=S, "
                                                       "gamma=G, beta=B, alpha=A, stride=N)"));
      }
    }
    std::string error;
    if (!o.IsValid(&error)) return absl::InvalidArgumentError(absl::StrCat("'", name, "': ", error));
  } else {
    return absl::InvalidArgumentError(absl::StrCat("'", name, "' is not an NNSF method"));
  }
  return o;
}

absl::StatusOr<std::vector<MethodSpec>> MakeMethods(const std::vector<std::string>& names,
                                                    const MethodParams& params) {
  std::vector<MethodSpec> out;
  for (const std::string& n : names) {
    MethodSpec spec;
    spec.name = n;
    if (n == "copy") {
      spec.make = [](int) { return MakeCopy(); };
    } else if (n == "mean_offset") {
      spec.make = [](int) { return MakeMeanOffset(); };
    } else if (n == "affine") {
      const double ridge = params.affine_ridge;
      spec.make = [ridge](int) { return MakeAffine(ridge); };
    } else if (n == "bilinear") {
      spec.rank_dependent = true;
      const int t = params.bilinear_time_samples;
      spec.make = [t](int k) { return MakeBilinear(k, t); };
    } else {
      absl::StatusOr<nnsf::NnsfOptions> o = NnsfOptionsFor(n, params.nnsf);
      if (!o.ok()) {
        if (absl::StartsWith(n, "nnsf:")) return o.status();
        return absl::InvalidArgumentError(absl::StrCat("unknown method '", n, "' (known: ",
                                                       absl::StrJoin(AllMethodNames(), ", "),
                                                       ", or nnsf:<mode>+<option>...)"));
      }
      spec.rank_dependent = true;
      const nnsf::NnsfOptions opts = *o;
      const bool independent = n == "nmf";
      spec.make = [opts, independent, n](int k) {
        NnsfMethodOptions mo;
        mo.name = n;
        mo.nnsf = opts;
        mo.nnsf.rank = k;
        mo.nnsf.num_threads = 1;
        mo.independent = independent;
        return MakeNnsfMethod(mo);
      };
    }
    out.push_back(std::move(spec));
  }
  return out;
}

}  // namespace toonstyle::harness
