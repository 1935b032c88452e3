// CSV format for SkeletonSequence (declared in sequence_io.h, described in
// core/skeleton/FORMATS.md): "# key: value" metadata lines, then the header
// row "frame,pelvis_x,pelvis_y,pelvis_c,...", then one row per frame with
// empty cells for missing points.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/skeleton/sequence_io.h"
#include "core/skeleton/strings_internal.h"

namespace toonstyle {
namespace {

constexpr int kCellsPerRow = 1 + 3 * kNumJoints;

// Metadata values live on one line, so newlines and backslashes are escaped.
std::string Escape(absl::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else
      out += c;
  }
  return out;
}

std::string Unescape(absl::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      const char n = s[i + 1];
      if (n == '\\' || n == 'n' || n == 'r') {
        out += n == 'n' ? '\n' : n == 'r' ? '\r' : '\\';
        ++i;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

void AppendDouble(double v, std::string* out) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  *out += buf;
}

std::string HeaderRow() {
  std::string h = "frame";
  for (std::string_view std_name : kJointNames) {
    const absl::string_view name = internal::ToAbsl(std_name);
    absl::StrAppend(&h, ",", name, "_x,", name, "_y,", name, "_c");
  }
  return h;
}

// Strict number: the whole cell, finite, no "nan"/"inf" literals.
bool ParseDouble(absl::string_view cell, double* v) {
  if (cell.empty()) return false;
  const char* end = cell.data() + cell.size();
  const auto r = std::from_chars(cell.data(), end, *v);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(*v);
}

bool ParseInt(absl::string_view cell, long long* v) {
  const char* end = cell.data() + cell.size();
  const auto r = std::from_chars(cell.data(), end, *v);
  return !cell.empty() && r.ec == std::errc() && r.ptr == end;
}

std::vector<absl::string_view> Split(absl::string_view s, char sep) {
  std::vector<absl::string_view> parts;
  size_t start = 0;
  while (true) {
    const size_t pos = s.find(sep, start);
    parts.push_back(s.substr(start, pos == s.npos ? s.npos : pos - start));
    if (pos == s.npos) break;
    start = pos + 1;
  }
  return parts;
}

absl::Status LineError(size_t line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("line ", line, ": ", what));
}

// Applies one "# key: value" line; unknown keys are ignored (forward compat).
absl::Status ApplyMeta(size_t line, absl::string_view key,
                       absl::string_view value, SkeletonSequence* seq,
                       bool* saw_fps, bool* saw_space) {
  long long i = 0;
  if (key == "format") {
    if (value != internal::ToAbsl(kSequenceFormatName)) {
      return LineError(
          line, absl::StrCat("format \"", value, "\", expected \"",
                             internal::ToAbsl(kSequenceFormatName), "\""));
    }
  } else if (key == "version") {
    if (!ParseInt(value, &i) || i != kSequenceFormatVersion) {
      return LineError(line,
                       absl::StrCat("unsupported version \"", value, "\""));
    }
  } else if (key == "character") {
    seq->character = Unescape(value);
  } else if (key == "motion_class") {
    seq->motion_class = Unescape(value);
  } else if (key == "unit") {
    seq->unit = Unescape(value);
  } else if (key == "fps") {
    if (!ParseDouble(value, &seq->fps)) {
      return LineError(
          line, absl::StrCat("fps \"", value, "\" is not a finite number"));
    }
    *saw_fps = true;
  } else if (key == "space") {
    if (auto s = ParseCoordinateSpace(internal::ToStd(value), &seq->space);
        !s.ok()) {
      return LineError(line, s.message());
    }
    *saw_space = true;
  } else if (key == "image_width" || key == "image_height") {
    if (!ParseInt(value, &i) || i < 0 || i > kMaxImageSide) {
      return LineError(
          line, absl::StrCat(key, " \"", value, "\" must be an integer in [0, ",
                             kMaxImageSide, "]"));
    }
    (key == "image_width" ? seq->image_width : seq->image_height) =
        static_cast<int>(i);
  }
  return absl::OkStatus();
}

absl::Status ParseRow(size_t line, int f, absl::string_view row,
                      SkeletonSequence* seq) {
  const std::vector<absl::string_view> cells = Split(row, ',');
  if (cells.size() != kCellsPerRow) {
    return LineError(
        line, absl::StrCat("frame ", f, ": expected ", kCellsPerRow,
                           " cells, got ", cells.size(), " (truncated row?)"));
  }
  long long index = -1;
  if (!ParseInt(cells[0], &index) || index != f) {
    return LineError(
        line, absl::StrCat("field frame: \"", cells[0], "\", expected ", f));
  }
  for (int j = 0; j < kNumJoints; ++j) {
    static constexpr const char* kSuffix[3] = {"_x", "_y", "_c"};
    absl::string_view c[3] = {cells[1 + 3 * j], cells[2 + 3 * j],
                              cells[3 + 3 * j]};
    if (c[0].empty() && c[1].empty() && c[2].empty()) continue;  // missing
    double v[3];
    for (int k = 0; k < 3; ++k) {
      if (!ParseDouble(c[k], &v[k])) {
        return LineError(
            line,
            absl::StrCat(
                "frame ", f, ", joint ", internal::JointName(j), ", field ",
                internal::JointName(j), kSuffix[k], ": \"", c[k],
                c[k].empty() ? "\" is empty while the point has other values"
                             : "\" is not a finite number"));
      }
    }
    seq->set(f, j, {v[0], v[1]});
    seq->confidence(f, j) = v[2];
  }
  return absl::OkStatus();
}

}  // namespace

std::string WriteSequenceCsv(const SkeletonSequence& seq) {
  std::string out =
      absl::StrCat("# format: ", internal::ToAbsl(kSequenceFormatName), "\n",
                   "# version: ", kSequenceFormatVersion, "\n",
                   "# character: ", Escape(seq.character), "\n",
                   "# motion_class: ", Escape(seq.motion_class), "\n# fps: ");
  AppendDouble(seq.fps, &out);
  absl::StrAppend(
      &out, "\n# space: ", internal::ToAbsl(CoordinateSpaceName(seq.space)),
      "\n# unit: ", Escape(seq.unit), "\n# image_width: ", seq.image_width,
      "\n# image_height: ", seq.image_height, "\n", HeaderRow(), "\n");
  for (int f = 0; f < seq.num_frames(); ++f) {
    absl::StrAppend(&out, f);
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = seq.at(f, j);
      if (std::isnan(p.x()) || std::isnan(p.y())) {
        out += ",,,";
        continue;
      }
      for (double v : {p.x(), p.y(), seq.confidence(f, j)}) {
        out += ',';
        AppendDouble(v, &out);
      }
    }
    out += '\n';
  }
  return out;
}

absl::StatusOr<SkeletonSequence> ReadSequenceCsv(std::string_view std_text) {
  const absl::string_view text = internal::ToAbsl(std_text);
  std::vector<absl::string_view> lines = Split(text, '\n');
  SkeletonSequence seq;
  bool saw_fps = false, saw_space = false, saw_header = false;
  std::vector<std::pair<size_t, absl::string_view>> rows;  // (line, text)
  for (size_t i = 0; i < lines.size(); ++i) {
    absl::string_view l = lines[i];
    const size_t line = i + 1;
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    if (l.empty()) continue;
    if (!saw_header && l.front() == '#') {
      l.remove_prefix(1);
      if (!l.empty() && l.front() == ' ') l.remove_prefix(1);
      const size_t colon = l.find(':');
      if (colon == l.npos) {
        return LineError(line, "metadata line must be \"# key: value\"");
      }
      absl::string_view value = l.substr(colon + 1);
      if (!value.empty() && value.front() == ' ') value.remove_prefix(1);
      if (auto s = ApplyMeta(line, l.substr(0, colon), value, &seq, &saw_fps,
                             &saw_space);
          !s.ok()) {
        return s;
      }
    } else if (!saw_header) {
      if (l != HeaderRow()) {
        return LineError(
            line,
            absl::StrCat(
                "header row must be \"frame,pelvis_x,pelvis_y,pelvis_c,...\" "
                "with the ",
                kNumJoints, " joints in order"));
      }
      saw_header = true;
    } else {
      if (rows.size() >= static_cast<size_t>(kMaxSequenceFrames)) {
        return LineError(
            line, absl::StrCat("more than ", kMaxSequenceFrames, " frames"));
      }
      rows.emplace_back(line, l);
    }
  }
  if (!saw_fps) return absl::InvalidArgumentError("missing \"# fps:\" line");
  if (!saw_space)
    return absl::InvalidArgumentError("missing \"# space:\" line");
  if (!saw_header) return absl::InvalidArgumentError("missing header row");
  seq.Resize(static_cast<int>(rows.size()));
  for (int f = 0; f < static_cast<int>(rows.size()); ++f) {
    if (auto s = ParseRow(rows[f].first, f, rows[f].second, &seq); !s.ok()) {
      return s;
    }
  }
  if (auto s = ValidateSequence(seq); !s.ok()) return s;
  return seq;
}

}  // namespace toonstyle
