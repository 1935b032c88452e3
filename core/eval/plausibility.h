// The plausibility gate of the style-translation evaluation (evaluation.md):
// is a translated clip still a body on the ground? A translation that fails
// it counts as unrecognized in every style and content score.
//
// Measured on a clip in template space (postures #frames by 34,
// pelvis-relative, standing height 1) with its #frames by 2 root (template
// units, y up):
//   - stretch: the share of frames in which some bone is longer than
//     stretch_limit x its reference length (the target character's, i.e. the
//     template's in template space): an orthographic projection only shortens
//     a bone, so a longer one tears the drawing a renderer deforms from it;
//   - skating: the horizontal speed (template units / s) of the ankles
//     while they are on the ground, as in the foot-skate measure of motion
//     synthesis (e.g. Zhang, Starke, Komura & Saito 2018): each ankle's
//     speed from frame t-1 to t weighted by 2 - 2^(h / skate_height) where
//     its height h above the clip's ground level (both frames' larger) is
//     below skate_height, and 0 above; summed over ankles and frames, divided
//     by the number of frame steps. By height only, so a sliding foot still
//     counts as on the ground;
//   - drift: how far the ground the feet touch moves up or down over the
//     clip: the range of the lowest ankle height's per-window minimum over
//     windows of drift_window_s seconds (0 for a clip shorter than one).
// Each is judged against the source clip's own value (the same measures), so
// a clip is not failed for what the source already does:
//   pass = stretch <= source stretch + stretch_margin
//      and skating <= skate_factor x source skating + skate_margin
//      and drift <= source drift + drift_margin.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <string>

#include <Eigen/Core>

#include "core/skeleton/contacts.h"
#include "core/skeleton/unify.h"

namespace toonstyle::eval {

struct PlausibilityOptions {
  double stretch_limit = 1.02;   // x reference bone length
  double stretch_margin = 0.02;  // share of frames beyond the source's
  double skate_height = 0.02;    // standing heights above the ground level
  double skate_factor = 1.5;     // x the source's skating
  double skate_margin = 0.05;    // standing heights per second beyond that
  double drift_window_s = 1.0;
  double drift_margin = 0.03;    // standing heights
  ContactOptions contacts;
};

struct Plausibility {
  double stretch = 0;  // share of frames, [0, 1]
  double skating = 0;  // template units / s
  double drift = 0;    // template units
};

// The measures of one clip. reference: bone lengths in the clip's space
// (TemplateProportion() for template postures). fps > 0.
Plausibility MeasurePlausibility(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                                 double fps, const BodyProportion& reference,
                                 const PlausibilityOptions& options = {});

// The gate (see header comment); *why (may be null) names the failed
// measures with their values.
bool PassesGate(const Plausibility& clip, const Plausibility& source,
                const PlausibilityOptions& options = {}, std::string* why = nullptr);

}  // namespace toonstyle::eval
