#include "core/tracking/tracker.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/tracking/contour_tracker.h"
#include "core/tracking/interpolate_tracker.h"
#include "core/tracking/lk_tracker.h"

namespace toonstyle::tracking {
namespace {

// The registry: name -> factory, in the order KnownTrackers reports.
struct Entry {
  const char* name;
  std::unique_ptr<Tracker> (*make)();
};

const std::vector<Entry>& Registry() {
  static const auto* entries = new std::vector<Entry>{
      {"interpolate", [] { return std::unique_ptr<Tracker>(new InterpolateTracker()); }},
      {"lk", [] { return std::unique_ptr<Tracker>(new LkTracker()); }},
      {"contour", [] { return MakeContourTracker(); }},
  };
  return *entries;
}

}  // namespace

absl::Status ValidateClip(const Clip& clip) {
  if (clip.frames.empty()) return absl::InvalidArgumentError("clip: no frames");
  if (!std::isfinite(clip.fps) || clip.fps <= 0) {
    return absl::InvalidArgumentError(absl::StrFormat("clip.fps: %g is not > 0", clip.fps));
  }
  const cv::Mat& first = clip.frames.front();
  for (size_t f = 0; f < clip.frames.size(); ++f) {
    const cv::Mat& m = clip.frames[f];
    if (m.empty() || m.cols <= 0 || m.rows <= 0) {
      return absl::InvalidArgumentError(absl::StrFormat("clip frame %d: empty", f));
    }
    if (m.type() != CV_8UC3) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "clip frame %d: type %d; expected CV_8UC3 (BGR)", f, m.type()));
    }
    if (m.size() != first.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "clip frame %d is %d x %d but frame 0 is %d x %d", f, m.cols, m.rows, first.cols,
          first.rows));
    }
  }
  return absl::OkStatus();
}

std::vector<std::string> KnownTrackers() {
  std::vector<std::string> names;
  for (const Entry& e : Registry()) names.emplace_back(e.name);
  return names;
}

absl::StatusOr<std::unique_ptr<Tracker>> MakeTracker(std::string_view name) {
  for (const Entry& e : Registry()) {
    if (name == e.name) return e.make();
  }
  return absl::NotFoundError(absl::StrCat("tracker '", std::string(name), "' is unknown; known trackers: ",
                                          absl::StrJoin(KnownTrackers(), ", ")));
}

namespace {

// One settable option: writes `value` into the options struct or says why not.
template <typename Options>
struct Setting {
  const char* name;
  enum Kind { kDouble, kInt, kBool } kind;
  void (*set)(Options& o, double v);
};

template <typename Options>
absl::Status Apply(const std::vector<Setting<Options>>& table, const TrackerSettings& settings,
                   std::string_view tracker, Options* options) {
  for (const auto& [key, value] : settings) {
    const Setting<Options>* found = nullptr;
    for (const auto& s : table) {
      if (key == s.name) found = &s;
    }
    if (found == nullptr) {
      std::vector<std::string> names;
      for (const auto& s : table) names.emplace_back(s.name);
      return absl::InvalidArgumentError(absl::StrCat("tracker option '", key, "' is unknown for ",
                                                     std::string(tracker), "; its options: ",
                                                     names.empty() ? "none" : absl::StrJoin(names, ", ")));
    }
    if (!std::isfinite(value)) {
      return absl::InvalidArgumentError(absl::StrCat("tracker option '", key, "' must be finite"));
    }
    if (found->kind == Setting<Options>::kInt && (value != std::floor(value) || std::abs(value) > 1e6)) {
      return absl::InvalidArgumentError(absl::StrCat("tracker option '", key, "' must be a whole number, got ", value));
    }
    if (found->kind == Setting<Options>::kBool && value != 0 && value != 1) {
      return absl::InvalidArgumentError(absl::StrCat("tracker option '", key, "' is a switch: 0 or 1, got ", value));
    }
    found->set(*options, value);
  }
  std::string error;
  if (!options->IsValid(&error)) {
    return absl::InvalidArgumentError(absl::StrCat("tracker options for ", std::string(tracker), ": ", error));
  }
  return absl::OkStatus();
}

#define TS_D(S, F) {#F, Setting<S>::kDouble, [](S& o, double v) { o.F = v; }}
#define TS_I(S, F) {#F, Setting<S>::kInt, [](S& o, double v) { o.F = static_cast<int>(v); }}
#define TS_B(S, F) {#F, Setting<S>::kBool, [](S& o, double v) { o.F = v != 0; }}
#define TS_ED(F) {#F, Setting<ContourOptions>::kDouble, [](ContourOptions& o, double v) { o.energy.F = v; }}
#define TS_EI(F) {#F, Setting<ContourOptions>::kInt, [](ContourOptions& o, double v) { o.energy.F = static_cast<int>(v); }}
#define TS_EB(F) {#F, Setting<ContourOptions>::kBool, [](ContourOptions& o, double v) { o.energy.F = v != 0; }}
#define TS_BD(F) {"bone_" #F, Setting<ContourOptions>::kDouble, [](ContourOptions& o, double v) { o.bone.F = v; }}

const std::vector<Setting<LkOptions>>& LkSettings() {
  static const auto* t = new std::vector<Setting<LkOptions>>{
      TS_I(LkOptions, window_size),         TS_I(LkOptions, pyramid_levels), TS_I(LkOptions, max_iterations),
      TS_D(LkOptions, epsilon),             TS_D(LkOptions, min_eigen_threshold), TS_D(LkOptions, max_fb_error),
      TS_D(LkOptions, fb_confidence_scale), TS_D(LkOptions, min_confidence)};
  return *t;
}

const std::vector<Setting<ContourOptions>>& ContourSettings() {
  static const auto* t = new std::vector<Setting<ContourOptions>>{
      TS_I(ContourOptions, control_points), TS_I(ContourOptions, samples),   TS_I(ContourOptions, threads),
      TS_B(ContourOptions, kinematic_prior), TS_B(ContourOptions, rigid_fallback),
      TS_B(ContourOptions, bone_search), TS_BD(truncation), TS_BD(smoothness), TS_BD(step_scale), TS_BD(max_step),
      {"bone_bins", Setting<ContourOptions>::kInt, [](ContourOptions& o, double v) { o.bone.bins = static_cast<int>(v); }},
      TS_ED(shape_weight),  TS_ED(keyframe_shape_weight), TS_ED(edge_weight), TS_ED(appearance_weight),
      TS_ED(sketch_weight), TS_ED(color_weight),          TS_EB(sketch),      TS_EB(color_penalty),
      TS_EI(max_iterations), TS_EI(coarse_levels)};
  return *t;
}

#undef TS_D
#undef TS_BD
#undef TS_I
#undef TS_B
#undef TS_ED
#undef TS_EI
#undef TS_EB

template <typename Options>
std::vector<std::string> Names(const std::vector<Setting<Options>>& table) {
  std::vector<std::string> out;
  for (const auto& s : table) out.emplace_back(s.name);
  return out;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Tracker>> MakeTracker(std::string_view name, const TrackerSettings& settings) {
  if (name == "lk") {
    LkOptions o;
    if (absl::Status s = Apply(LkSettings(), settings, name, &o); !s.ok()) return s;
    return std::unique_ptr<Tracker>(new LkTracker(o));
  }
  if (name == "contour") {
    ContourOptions o;
    if (absl::Status s = Apply(ContourSettings(), settings, name, &o); !s.ok()) return s;
    return MakeContourTracker(o);
  }
  absl::StatusOr<std::unique_ptr<Tracker>> plain = MakeTracker(name);
  if (!plain.ok()) return plain.status();
  if (!settings.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("tracker option '", settings.begin()->first, "' is unknown for ",
                                                   std::string(name), "; its options: none"));
  }
  return plain;
}

absl::StatusOr<std::vector<std::string>> TrackerOptionNames(std::string_view name) {
  if (name == "lk") return Names(LkSettings());
  if (name == "contour") return Names(ContourSettings());
  if (absl::StatusOr<std::unique_ptr<Tracker>> t = MakeTracker(name); !t.ok()) return t.status();
  return std::vector<std::string>{};
}

}  // namespace toonstyle::tracking
