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

}  // namespace toonstyle::tracking
