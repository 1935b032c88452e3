// Options, progress records and summaries shared by Algorithm 1
// (sparse_coding.h) and the multi-character training (nnsf.h).
//
// The model and every shape are written out in shared/docs/nnsf.md; equation
// numbers below are the paper's (Liang, Xiao & Zhuang 2012). Ceres-style:
// an Options struct with in-class defaults and IsValid(), a Summary with a
// termination type instead of exceptions.
//
// Thread-safety: plain value types; no internal synchronization.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"

namespace toonstyle::nnsf {

// How the projected-gradient step xi of Algorithm 1 line 1 is chosen, in
// every mode (one implementation: step_search.h).
enum class StepRule {
  kAdaptive,   // Hoyer 2002: grow by step_growth after a first-try decrease (capped, see step_cap_fraction), halve and retry after an increase
  kLipschitz,  // xi = 1 / ||V V^T||_2 each iteration (still halved and retried on an increase)
};

// How U and V are initialized when the caller does not supply them.
enum class InitMethod {
  kRandom,  // seeded uniform U (rows normalized) and V, V scaled to the data (the paper)
  kNndsvd,  // non-negative double SVD (Boutsidis & Gallopoulos 2008); beyond the paper
};

// The mode names NnsfOptions::mode accepts, and the transfer names.
inline constexpr const char* kModes[] = {"paper", "coupled", "proximal", "aligned"};
inline constexpr const char* kTransfers[] = {"codes", "residual", "moments", "residual_moments", "angles", "code_moments"};

struct NnsfOptions {
  // Which reading to run (nnsf.md sections 2-5, and section 5's options):
  //   "paper"    pooled init, Algorithm 1 per character, class term after;
  //   "coupled"  the beta class term enters line 1 (W, P refreshed every
  //              class_refresh iterations), so class structure shapes U;
  //   "proximal" line 4 also minimizes gamma/2 ||V_c - V_pooled||^2;
  //   "aligned"  coupled dictionaries: frames of one motion class aligned in
  //              time across characters (NnsfData::aligned) share one code,
  //              all V_c learned jointly on the stacked, masked rows.
  // kModes lists them; IsValid rejects any other name.
  std::string mode = "paper";
  // "aligned": use every align_stride-th frame of each pivot clip as a row
  // (neighbouring frames at 30 fps are nearly equal; 1 = every frame).
  int align_stride = 2;
  // Weight of the proximity term ("proximal").
  double gamma = 1.0;
  // Iterations between re-solving P and W ("coupled").
  int class_refresh = 10;
  // How a translation uses the codes (style_model.h Translate):
  //   "codes"     X~ = U_src V_tgt (the paper, section 5);
  //   "residual"  X~ = X_src + U_src (V_tgt - V_src): the source keeps what
  //               the codes do not explain, only the style difference moves;
  //   "moments"   per-feature mean and spread moved by the characters'
  //               offsets (core/style/factor_training.h);
  //   "residual_moments"  moments plus the mean-free residual delta;
  //   "angles"    per-joint-angle mean and spread moved by the characters'
  //               offsets; bones keep their lengths (style_statistics.h);
  //   "code_moments"  the codes' per-component mean and spread moved by the
  //               characters' offsets (AdaIN on the factorization, after
  //               Aberman et al. 2020), X~ = X_src + U' V_tgt - U V_src.
  std::string transfer = "codes";
  // Warp time by the tempo model (per character log-duration offsets fitted
  // on clips of shared motion classes): style lives partly in tempo.
  bool timing = false;
  // Translation: codes are smoothed over time with a Gaussian of this
  // standard deviation in seconds before decoding (0 = off). Encoding is
  // per frame, so codes jitter where neighbouring postures are ambiguous;
  // style is slower than that.
  double smooth_seconds = 0.0;
  // k, the number of code components (rows of V). nnsf.md allows k != d.
  int rank = 16;
  // Sparsity weight on sum(V) (line 4 denominator, Hoyer's lambda). Small
  // relative to the data: for entries in [0, 3] and d = 34 a row's gradient
  // scale is ~O(10), so 0.01 sparsifies V without visibly raising the error.
  double alpha = 0.01;
  // Weight of the class term of Eq. 5. In paper mode it only scales the
  // reported objective; W is solved by Eq. 8 after U and V (nnsf.md sec. 4).
  double beta = 1.0;
  // Iteration limit of Algorithm 1 (per character, and for the pooled run
  // see pooled_iter).
  int max_iter = 300;
  // Stop when the relative decrease of C in one iteration is below tol.
  double tol = 1e-6;
  // Step rule for line 1.
  StepRule step_rule = StepRule::kAdaptive;
  // First xi of the adaptive rule; 0 means 1 / ||V V^T||_2 of the initial V,
  // which is scale-free (the step is relative to the curvature in U).
  double initial_step = 0.0;
  // Factor the adaptive step grows by after a step accepted at the first try.
  double step_growth = 1.2;
  // Adaptive rule: once a step raised C, growth stops at this fraction of the
  // last such step (each rejection costs a whole extra pass over X); 0 = plain Hoyer.
  double step_cap_fraction = 0.8;
  // ...and that cap rises by this factor per first-try accept, so xi can follow a flatter C.
  double step_cap_relax = 1.01;
  // At most this many halvings per iteration before U is left unchanged.
  int max_step_halvings = 40;
  // Seed of every random draw (initialization), so runs are reproducible.
  uint64_t seed = 42;
  // Initialization when the caller passes empty factors.
  InitMethod init = InitMethod::kRandom;
  // eps of Eq. 8: U~ has rank <= r < k, so U~^T U~ needs a ridge.
  double ridge = 1e-6;
  // Eq. 6 weights psi_1..psi_r; empty means all 1 (P is a projector).
  std::vector<double> psi;
  // Iterations of the pooled factorization that initializes every V_c (sec. 5).
  int pooled_iter = 200;
  // Iterations of lines 1-3 with V fixed when encoding a new clip.
  int encode_iter = 200;
  // Worker threads for the row passes; 1 = the single-threaded path. Results
  // do not depend on it (fixed row chunks reduced in a fixed order).
  int num_threads = 1;

  // True if the options are usable; otherwise *error says which field.
  bool IsValid(std::string* error) const;
};

// One iteration of Algorithm 1 (iteration 0 is never recorded; see
// Summary::initial_objective).
struct IterationRecord {
  int iteration = 0;
  double objective = 0;       // C restricted to this matrix: reconstruction + sparsity
  double reconstruction = 0;  // 1/2 ||X - U V||_F^2
  double sparsity = 0;        // alpha * sum(V)
  double step = 0;            // the xi that was accepted (0 if U was left unchanged)
  int passes = 0;             // row passes over X this iteration (1 + rejected trial steps)
};

enum class TerminationType { kConverged, kMaxIterations, kCancelled, kFailed };

struct Summary {
  TerminationType termination = TerminationType::kFailed;
  std::string message;
  int iterations = 0;
  std::vector<IterationRecord> history;  // one record per iteration, in order
  double initial_objective = 0;
  double final_objective = 0;
  double seconds = 0;
  std::string BriefReport() const;
};

// Called once per iteration; stage is e.g. "pooled", "character 3",
// "encode", "class term". Returning false cancels (kCancelled).
using ProgressCallback =
    std::function<bool(std::string_view stage, const IterationRecord&)>;

std::string_view TerminationTypeName(TerminationType t);

// Input checks shared by the entry points. `what` names the matrix in the
// message, e.g. "X of character 2"; errors name the row and column.
absl::Status CheckFiniteNonNegative(const Eigen::MatrixXd& m, std::string_view what);

}  // namespace toonstyle::nnsf
