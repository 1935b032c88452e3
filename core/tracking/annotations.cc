#include "core/tracking/annotations.h"

#include <cmath>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/skeleton/joints.h"

namespace toonstyle::tracking {
namespace {

using nlohmann::json;

constexpr std::string_view kFormat = "toonstyle.annotations";
constexpr int kVersion = 1;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

absl::Status Invalid(std::string_view where, std::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(std::string(where), ": ", std::string(what)));
}

bool IsKnownLimb(const std::string& name) {
  for (const auto& l : LimbNames()) {
    if (l == name) return true;
  }
  return false;
}

// An outline curve or calibration set: every point finite, 2 columns.
absl::Status ValidateCurve(const Eigen::MatrixXd& c, int min_points, const std::string& where) {
  if (c.cols() != 2 || c.rows() < min_points) {
    return Invalid(where, absl::StrFormat("is %d by %d; expected >= %d points of (x, y)", c.rows(),
                                          c.cols(), min_points));
  }
  for (int r = 0; r < c.rows(); ++r) {
    if (!std::isfinite(c(r, 0)) || !std::isfinite(c(r, 1))) {
      return Invalid(absl::StrFormat("%s[%d]", where, r),
                     absl::StrFormat("(%g, %g) is not a finite point", c(r, 0), c(r, 1)));
    }
  }
  return absl::OkStatus();
}

// [x, y] -> the point; `where` names the JSON position for errors.
absl::StatusOr<Eigen::Vector2d> ParsePoint(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) {
    return Invalid(where, absl::StrCat("expected [x, y] numbers, got ", j.dump()));
  }
  return Eigen::Vector2d(j[0].get<double>(), j[1].get<double>());
}

// [[x, y], ...] -> #points by 2.
absl::StatusOr<Eigen::MatrixXd> ParsePolyline(const json& j, const std::string& where) {
  if (!j.is_array()) return Invalid(where, "expected an array of [x, y] points");
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), 2);
  for (size_t i = 0; i < j.size(); ++i) {
    auto p = ParsePoint(j[i], absl::StrFormat("%s[%d]", where, i));
    if (!p.ok()) return p.status();
    m.row(static_cast<Eigen::Index>(i)) = p->transpose();
  }
  return m;
}

absl::StatusOr<LimbAnnotation> ParseLimb(const json& j, const std::string& where) {
  if (!j.is_object()) return Invalid(where, "expected an object with \"outline\"");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "outline" && it.key() != "calibration") {
      return Invalid(absl::StrCat(where, ".", it.key()),
                     "unknown field (expected \"outline\" or \"calibration\")");
    }
  }
  LimbAnnotation limb;
  const std::string outline_where = absl::StrCat(where, ".outline");
  if (!j.contains("outline")) return Invalid(outline_where, "missing");
  const json& outline = j["outline"];
  if (!outline.is_array() || outline.size() != 2) {
    return Invalid(outline_where, "expected two curves [[[x, y], ...], [[x, y], ...]]");
  }
  for (int k = 0; k < 2; ++k) {
    auto curve = ParsePolyline(outline[k], absl::StrFormat("%s[%d]", outline_where, k));
    if (!curve.ok()) return curve.status();
    limb.outline[k] = std::move(*curve);
  }
  if (j.contains("calibration") && !j["calibration"].is_null()) {
    const std::string cal_where = absl::StrCat(where, ".calibration");
    auto cal = ParsePolyline(j["calibration"], cal_where);
    if (!cal.ok()) return cal.status();
    if (cal->rows() != 4) {
      return Invalid(cal_where, absl::StrFormat("has %d points; expected 4", cal->rows()));
    }
    limb.calibration = Eigen::Matrix<double, 4, 2>(*cal);
  }
  return limb;
}

absl::StatusOr<Keyframe> ParseKeyframe(const json& j, const std::string& where) {
  if (!j.is_object()) return Invalid(where, "expected an object {\"frame\", \"points\"}");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "frame" && it.key() != "points" && it.key() != "limbs") {
      return Invalid(absl::StrCat(where, ".", it.key()),
                     "unknown field (expected \"frame\", \"points\" or \"limbs\")");
    }
  }
  Keyframe key;
  if (!j.contains("frame")) return Invalid(absl::StrCat(where, ".frame"), "missing");
  const json& frame = j["frame"];
  if (!frame.is_number_integer()) {
    return Invalid(absl::StrCat(where, ".frame"),
                   absl::StrCat("expected an integer frame index, got ", frame.dump()));
  }
  const auto index = frame.get<int64_t>();
  if (index < 0 || index > std::numeric_limits<int>::max()) {
    return Invalid(absl::StrCat(where, ".frame"), absl::StrCat(index, " is out of range"));
  }
  key.frame = static_cast<int>(index);

  const std::string points_where = absl::StrCat(where, ".points");
  if (!j.contains("points")) return Invalid(points_where, "missing");
  const json& points = j["points"];
  if (!points.is_array() || points.size() != kNumJoints) {
    return Invalid(points_where,
                   absl::StrFormat("expected %d entries ([x, y] or null, in the key point "
                                   "order), got %s",
                                   kNumJoints,
                                   points.is_array() ? absl::StrCat(points.size()) : points.dump()));
  }
  key.points = Eigen::MatrixXd::Constant(kNumJoints, 2, kNaN);
  for (int p = 0; p < kNumJoints; ++p) {
    if (points[p].is_null()) continue;
    auto pt = ParsePoint(points[p], absl::StrFormat("%s[%d] (%s)", points_where, p,
                                                    std::string(kJointNames[p])));
    if (!pt.ok()) return pt.status();
    key.points.row(p) = pt->transpose();
  }

  if (j.contains("limbs") && !j["limbs"].is_null()) {
    const json& limbs = j["limbs"];
    if (!limbs.is_object()) return Invalid(absl::StrCat(where, ".limbs"), "expected an object");
    for (auto it = limbs.begin(); it != limbs.end(); ++it) {
      auto limb = ParseLimb(it.value(), absl::StrCat(where, ".limbs.", it.key()));
      if (!limb.ok()) return limb.status();
      key.limbs.emplace(it.key(), std::move(*limb));
    }
  }
  return key;
}

json PointJson(double x, double y) {
  if (std::isnan(x) || std::isnan(y)) return nullptr;
  return json::array({x, y});
}

json PolylineJson(const Eigen::MatrixXd& m) {
  json out = json::array();
  for (int r = 0; r < m.rows(); ++r) out.push_back(json::array({m(r, 0), m(r, 1)}));
  return out;
}

}  // namespace

const std::vector<std::string>& LimbNames() {
  static const auto* names = new std::vector<std::string>{
      "l_upper_arm", "l_forearm", "r_upper_arm", "r_forearm",
      "l_thigh",     "l_shin",    "r_thigh",     "r_shin"};
  return *names;
}

absl::Status ValidateAnnotations(const Annotations& a, int num_frames) {
  if (a.keyframes.empty()) {
    return Invalid("keyframes", "empty; at least one annotated keyframe is needed");
  }
  for (size_t i = 0; i < a.keyframes.size(); ++i) {
    const Keyframe& k = a.keyframes[i];
    const std::string where = absl::StrFormat("keyframes[%d]", i);
    if (k.frame < 0) {
      return Invalid(where + ".frame", absl::StrFormat("%d is negative", k.frame));
    }
    if (num_frames > 0 && k.frame >= num_frames) {
      return Invalid(where + ".frame",
                     absl::StrFormat("%d is outside the clip's frames [0, %d)", k.frame,
                                     num_frames));
    }
    if (i > 0 && k.frame <= a.keyframes[i - 1].frame) {
      return Invalid(where + ".frame",
                     absl::StrFormat("%d follows frame %d; keyframes must be sorted by frame "
                                     "with no frame twice",
                                     k.frame, a.keyframes[i - 1].frame));
    }
    if (k.points.rows() != kNumJoints || k.points.cols() != 2) {
      return Invalid(where + ".points",
                     absl::StrFormat("is %d by %d; expected %d by 2 (one row per key point)",
                                     k.points.rows(), k.points.cols(), kNumJoints));
    }
    for (int p = 0; p < kNumJoints; ++p) {
      const double x = k.points(p, 0), y = k.points(p, 1);
      const bool missing = std::isnan(x) && std::isnan(y);
      if (!missing && !(std::isfinite(x) && std::isfinite(y))) {
        return Invalid(absl::StrFormat("%s.points[%d] (%s)", where, p,
                                       std::string(kJointNames[p])),
                       absl::StrFormat("(%g, %g) is neither a finite point nor missing", x, y));
      }
    }
    for (const auto& [name, limb] : k.limbs) {
      const std::string lw = absl::StrCat(where, ".limbs.", name);
      if (!IsKnownLimb(name)) {
        return Invalid(lw, absl::StrCat("unknown limb; known: ", absl::StrJoin(LimbNames(), ", ")));
      }
      for (int c = 0; c < 2; ++c) {
        if (auto st = ValidateCurve(limb.outline[c], 2, absl::StrFormat("%s.outline[%d]", lw, c));
            !st.ok()) {
          return st;
        }
      }
      if (limb.calibration) {
        if (auto st = ValidateCurve(*limb.calibration, 4, lw + ".calibration"); !st.ok()) return st;
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Annotations> ParseAnnotationsJson(std::string_view text) {
  json doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Invalid("annotations", "not valid JSON");
  if (!doc.is_object()) return Invalid("annotations", "expected a JSON object");
  if (doc.contains("format") &&
      (!doc["format"].is_string() || doc["format"].get<std::string>() != kFormat)) {
    return Invalid("format", absl::StrCat("expected \"", std::string(kFormat), "\", got ", doc["format"].dump()));
  }
  if (doc.contains("version") &&
      (!doc["version"].is_number_integer() || doc["version"].get<int64_t>() != kVersion)) {
    return Invalid("version", absl::StrCat("expected ", kVersion, ", got ", doc["version"].dump(),
                                           " (this build reads version 1)"));
  }
  if (!doc.contains("keyframes")) return Invalid("keyframes", "missing");
  const json& keys = doc["keyframes"];
  if (!keys.is_array()) return Invalid("keyframes", "expected an array");
  Annotations a;
  for (size_t i = 0; i < keys.size(); ++i) {
    auto k = ParseKeyframe(keys[i], absl::StrFormat("keyframes[%d]", i));
    if (!k.ok()) return k.status();
    a.keyframes.push_back(std::move(*k));
  }
  if (auto st = ValidateAnnotations(a); !st.ok()) return st;
  return a;
}

std::string AnnotationsToJson(const Annotations& a) {
  json keys = json::array();
  for (const Keyframe& k : a.keyframes) {
    json points = json::array();
    for (int p = 0; p < k.points.rows(); ++p) points.push_back(PointJson(k.points(p, 0), k.points(p, 1)));
    json key = {{"frame", k.frame}, {"points", std::move(points)}};
    if (!k.limbs.empty()) {
      json limbs = json::object();
      for (const auto& [name, limb] : k.limbs) {
        json l = {{"outline", json::array({PolylineJson(limb.outline[0]),
                                           PolylineJson(limb.outline[1])})}};
        if (limb.calibration) l["calibration"] = PolylineJson(*limb.calibration);
        limbs[name] = std::move(l);
      }
      key["limbs"] = std::move(limbs);
    }
    keys.push_back(std::move(key));
  }
  json doc = {{"format", kFormat}, {"version", kVersion}, {"keyframes", std::move(keys)}};
  return doc.dump(1) + "\n";
}

Annotations KeyframesFromTruth(const Eigen::MatrixXd& points, int spacing) {
  Annotations a;
  const int n = static_cast<int>(points.rows());
  if (n == 0 || points.cols() != kFeatureDim) return a;
  spacing = std::max(spacing, 1);
  std::vector<int> frames;
  for (int f = 0; f < n - 1; f += spacing) frames.push_back(f);
  frames.push_back(n - 1);
  for (int f : frames) {
    Keyframe k;
    k.frame = f;
    k.points.resize(kNumJoints, 2);
    for (int j = 0; j < kNumJoints; ++j) {
      const double x = points(f, 2 * j), y = points(f, 2 * j + 1);
      const bool ok = std::isfinite(x) && std::isfinite(y);
      k.points(j, 0) = ok ? x : kNaN;
      k.points(j, 1) = ok ? y : kNaN;
    }
    a.keyframes.push_back(std::move(k));
  }
  return a;
}

}  // namespace toonstyle::tracking
