// BVH parser and forward kinematics (conventions in bvh.h).
//
// The HIERARCHY is read token by token; MOTION rows are read line by line
// with std::from_chars, which keeps parsing all 174 Bandai-1 clips well
// under a second.
#include "core/io/bvh.h"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "core/io/str_util.h"

namespace toonstyle::io {
using internal::Cat;

namespace {

constexpr std::string_view kChannelNames[] = {
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation",
    "Zrotation"};

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' ||
         c == '\v';
}

// Parses a whole token as a double. Returns false when it is not numeric;
// sets *finite to false for nan/inf.
bool ParseNumber(std::string_view tok, double* out, bool* finite) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  auto [ptr, ec] = std::from_chars(tok.data(), end, *out);
  if (ec != std::errc() || ptr != end || tok.empty()) return false;
  *finite = std::isfinite(*out);
  return true;
}

// Token reader for the HIERARCHY section, tracking line numbers.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  // The next whitespace-delimited token, or "" at end of input.
  std::string_view Next() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  int line() const { return line_; }
  size_t pos() const { return pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
};

class Parser {
 public:
  Parser(std::string_view text, std::string_view file)
      : text_(text), file_(file), lex_(text) {}

  absl::StatusOr<BvhClip> Run() {
    BvhClip clip;
    clip.name = std::string(file_);
    if (lex_.Next() != "HIERARCHY") {
      return Error(lex_.line(), "expected 'HIERARCHY' at the start");
    }
    std::string_view tok = lex_.Next();
    while (tok == "ROOT") {
      if (absl::Status s = ParseJoint(-1, &clip.skeleton); !s.ok()) return s;
      tok = lex_.Next();
    }
    if (clip.skeleton.num_joints() == 0) {
      return Error(lex_.line(), "expected 'ROOT', found '", tok, "'");
    }
    if (tok == "}") return Error(lex_.line(), "unbalanced braces: extra '}'");
    if (tok != "MOTION") {
      return Error(lex_.line(), tok.empty() ? "missing MOTION section"
                                            : Cat("unknown token '",
                                                           tok, "'"));
    }
    skeleton_ = &clip.skeleton;
    if (absl::Status s = ParseMotion(clip.skeleton.num_channels, &clip.motion);
        !s.ok()) {
      return s;
    }
    return clip;
  }

 private:
  template <typename... Args>
  absl::Status Error(int line, const Args&... args) const {
    return absl::InvalidArgumentError(
        Cat(file_, ":", line, ": ", args...));
  }

  absl::Status ReadVector(std::string_view what, Eigen::Vector3d* v) {
    for (int i = 0; i < 3; ++i) {
      const std::string_view tok = lex_.Next();
      bool finite = true;
      if (!ParseNumber(tok, &(*v)[i], &finite)) {
        return Error(lex_.line(), what, ": non-numeric value '", tok, "'");
      }
      if (!finite) return Error(lex_.line(), what, ": non-finite value");
      if (std::abs((*v)[i]) > kMaxBvhValue) {
        return Error(lex_.line(), what, ": value '", tok, "' is out of range (|v| <= ",
                     kMaxBvhValue, ")");
      }
    }
    return absl::OkStatus();
  }

  // Reads "<name> { ... }" after ROOT/JOINT (or "Site { OFFSET }" for an
  // end site) and appends the joint and its subtree to `sk`.
  absl::Status ParseJoint(int parent, BvhSkeleton* sk, bool end_site = false) {
    const int open_line = lex_.line();
    std::string name(lex_.Next());
    if (end_site) {
      if (name != "Site") return Error(open_line, "expected 'End Site'");
      const std::string base = sk->names[parent] + "_End";
      name = base;
      for (int k = 2; sk->Find(name).has_value(); ++k) {
        name = Cat(base, k);
      }
    }
    if (name.empty() || name == "{") {
      return Error(open_line, "joint without a name");
    }
    if (sk->num_joints() >= kMaxBvhJoints) {
      return Error(open_line, "more than ", kMaxBvhJoints, " joints");
    }
    if (lex_.Next() != "{") {
      return Error(lex_.line(), "expected '{' after joint '", name, "'");
    }
    const int j = sk->num_joints();
    sk->names.push_back(name);
    sk->parents.push_back(parent);
    sk->offsets.push_back(Eigen::Vector3d::Zero());
    sk->channels.emplace_back();
    sk->first_channel.push_back(sk->num_channels);
    sk->is_end_site.push_back(end_site);
    bool has_offset = false;
    for (;;) {
      const std::string_view tok = lex_.Next();
      const int line = lex_.line();
      if (tok == "}") break;
      if (tok.empty() || tok == "MOTION") {
        return Error(line, "unbalanced braces: joint '", name,
                     "' opened at line ", open_line, " is not closed");
      }
      if (tok == "OFFSET") {
        if (has_offset) return Error(line, "joint '", name, "': two OFFSETs");
        has_offset = true;
        Eigen::Vector3d v;
        if (absl::Status s = ReadVector(Cat("OFFSET of '", name, "'"),
                                        &v);
            !s.ok()) {
          return s;
        }
        sk->offsets[j] = v;
      } else if (tok == "CHANNELS" && !end_site) {
        if (absl::Status s = ParseChannels(name, sk, j); !s.ok()) return s;
      } else if ((tok == "JOINT" || tok == "End") && !end_site) {
        if (absl::Status s = ParseJoint(j, sk, tok == "End"); !s.ok()) {
          return s;
        }
      } else {
        return Error(line, "unknown token '", tok, "' in joint '", name, "'");
      }
    }
    if (!has_offset) {
      return Error(lex_.line(), "joint '", name, "' has no OFFSET");
    }
    return absl::OkStatus();
  }

  absl::Status ParseChannels(const std::string& name, BvhSkeleton* sk, int j) {
    if (!sk->channels[j].empty()) {
      return Error(lex_.line(), "joint '", name, "': two CHANNELS lines");
    }
    const std::string_view count_tok = lex_.Next();
    int n = -1;
    auto [ptr, ec] = std::from_chars(
        count_tok.data(), count_tok.data() + count_tok.size(), n);
    if (ec != std::errc() || ptr != count_tok.data() + count_tok.size() ||
        n < 0 || n > 6) {
      return Error(lex_.line(), "joint '", name, "': channel count '",
                   count_tok, "' is not in 0..6");
    }
    const int line = lex_.line();
    for (int i = 0; i < n; ++i) {
      const std::string_view tok = lex_.Next();
      int found = -1;
      for (int c = 0; c < 6; ++c) {
        if (tok == kChannelNames[c]) found = c;
      }
      if (found < 0) {
        const bool structural = tok == "JOINT" || tok == "End" ||
                                tok == "}" || tok == "OFFSET" || tok.empty();
        return structural
                   ? Error(line, "joint '", name, "': CHANNELS ", n,
                           " lists only ", i, " channel names")
                   : Error(lex_.line(), "joint '", name,
                           "': unknown channel name '", tok, "'");
      }
      for (BvhChannel c : sk->channels[j]) {
        if (static_cast<int>(c) == found) {
          return Error(lex_.line(), "joint '", name, "': channel '", tok,
                       "' listed twice");
        }
      }
      sk->channels[j].push_back(static_cast<BvhChannel>(found));
    }
    // Columns are assigned in file order, which is depth-first like the
    // joints, so first_channel is the running total when CHANNELS is read.
    sk->first_channel[j] = sk->num_channels;
    sk->num_channels += n;
    return absl::OkStatus();
  }

  absl::Status ParseMotion(int num_channels, BvhMotion* motion) {
    std::string_view tok = lex_.Next();
    if (tok == "Frames") tok = lex_.Next() == ":" ? "Frames:" : "";
    if (tok != "Frames:") return Error(lex_.line(), "expected 'Frames:'");
    tok = lex_.Next();
    long long frames = -1;
    auto [ptr, ec] =
        std::from_chars(tok.data(), tok.data() + tok.size(), frames);
    if (ec != std::errc() || ptr != tok.data() + tok.size() || frames < 0) {
      return Error(lex_.line(), "Frames: '", tok,
                   "' is not a non-negative integer");
    }
    if (frames > kMaxBvhFrames) {
      return Error(lex_.line(), "Frames: ", frames, " exceeds the limit of ",
                   kMaxBvhFrames);
    }
    if (lex_.Next() != "Frame" || lex_.Next() != "Time:") {
      return Error(lex_.line(), "expected 'Frame Time:'");
    }
    tok = lex_.Next();
    bool finite = true;
    if (!ParseNumber(tok, &motion->frame_time, &finite) || !finite ||
        motion->frame_time <= 0) {
      return Error(lex_.line(), "Frame Time: '", tok,
                   "' is not a positive number");
    }
    // Each value takes at least one character and one separator, so a
    // declared size the remaining text cannot hold is truncated: reject it
    // before allocating.
    const long long values = frames * num_channels;
    const long long remaining = static_cast<long long>(text_.size() - lex_.pos());
    if (values > kMaxBvhValues || values > (remaining + 1) / 2) {
      return Error(lex_.line(), "truncated motion: Frames: ", frames, " x ",
                   num_channels, " channels declared but only ", remaining,
                   " bytes follow");
    }
    return ParseRows(static_cast<int>(frames), num_channels, motion);
  }

  absl::Status ParseRows(int frames, int channels, BvhMotion* motion) {
    motion->values.resize(frames, channels);
    size_t pos = lex_.pos();
    int line = lex_.line();
    // The rest of the "Frame Time" line must be empty.
    auto line_end = [&](size_t p) {
      const size_t e = text_.find('\n', p);
      return e == std::string_view::npos ? text_.size() : e;
    };
    int frame = -1;  // -1: still on the Frame Time line
    while (pos <= text_.size() && frame < frames) {
      const size_t end = line_end(pos);
      int count = 0;
      size_t p = pos;
      while (p < end) {
        while (p < end && IsSpace(text_[p])) ++p;
        if (p >= end) break;
        size_t q = p;
        while (q < end && !IsSpace(text_[q])) ++q;
        const std::string_view tok = text_.substr(p, q - p);
        if (frame < 0) return Error(line, "unexpected '", tok, "'");
        double v = 0;
        bool finite = true;
        if (!ParseNumber(tok, &v, &finite)) {
          return Error(line, "frame ", frame, ": non-numeric value '", tok,
                       "' in column ", count);
        }
        if (!finite) {
          return Error(line, "frame ", frame, ": non-finite value '", tok,
                       "' in column ", count);
        }
        if (count >= channels) {
          return Error(line, "frame ", frame, ": more than ", channels,
                       " values");
        }
        if (std::abs(v) > kMaxBvhValue) {
          return Error(line, "frame ", frame, ": value '", tok, "' in column ", count,
                       ChannelLabel(count), " is out of range (|v| <= ", kMaxBvhValue, ")");
        }
        motion->values(frame, count++) = v;
        p = q;
      }
      if (frame >= 0 && count > 0 && count != channels) {
        return Error(line, "frame ", frame, ": ", count,
                     " values, expected ", channels);
      }
      if (frame < 0 || count > 0 || channels == 0) ++frame;
      pos = end + 1;
      ++line;
    }
    if (frame < frames) {
      return Error(line - 1, "truncated motion: Frames: ", frames,
                   " declared but only ", std::max(frame, 0), " rows");
    }
    for (size_t p = pos; p < text_.size(); ++p) {
      if (!IsSpace(text_[p])) {
        return Error(line, "more motion rows than Frames: ", frames);
      }
    }
    return absl::OkStatus();
  }

  // " (joint 'Hips' Xrotation)" for a motion column, from the hierarchy.
  std::string ChannelLabel(int column) const {
    static constexpr const char* kNames[] = {"Xposition", "Yposition", "Zposition",
                                             "Xrotation", "Yrotation", "Zrotation"};
    if (skeleton_ == nullptr) return "";
    for (int j = 0; j < skeleton_->num_joints(); ++j) {
      const int k = column - skeleton_->first_channel[j];
      if (k >= 0 && k < static_cast<int>(skeleton_->channels[j].size())) {
        return Cat(" (joint '", skeleton_->names[j], "' ",
                   kNames[static_cast<int>(skeleton_->channels[j][k])], ")");
      }
    }
    return "";
  }

  std::string_view text_;
  std::string_view file_;
  Lexer lex_;
  const BvhSkeleton* skeleton_ = nullptr;  // set once the hierarchy is read
};

Eigen::Matrix3d AxisRotation(int axis, double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0,
                           Eigen::Vector3d::Unit(axis))
      .toRotationMatrix();
}

}  // namespace

std::optional<int> BvhSkeleton::Find(std::string_view name) const {
  for (int j = 0; j < num_joints(); ++j) {
    if (names[j] == name) return j;
  }
  return std::nullopt;
}

std::string_view BvhChannelName(BvhChannel c) {
  return kChannelNames[static_cast<int>(c)];
}

absl::StatusOr<BvhClip> ParseBvh(std::string_view text,
                                 std::string_view file_name_for_messages) {
  return Parser(text, file_name_for_messages).Run();
}

absl::StatusOr<BvhClip> ReadBvhFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(Cat("cannot open ", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  absl::StatusOr<BvhClip> clip = ParseBvh(ss.str(), path);
  if (clip.ok()) clip->name = std::filesystem::path(path).stem().string();
  return clip;
}

Eigen::Matrix3Xd ForwardKinematics(const BvhClip& clip, int frame) {
  const BvhSkeleton& sk = clip.skeleton;
  const int n = sk.num_joints();
  Eigen::Matrix3Xd world(3, n);
  std::vector<Eigen::Matrix3d> rot(n);
  const bool rest = frame < 0 || frame >= clip.motion.num_frames();
  for (int j = 0; j < n; ++j) {
    Eigen::Vector3d t = sk.offsets[j];
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    if (!rest) {
      for (size_t c = 0; c < sk.channels[j].size(); ++c) {
        const int kind = static_cast<int>(sk.channels[j][c]);
        const double v = clip.motion.values(frame, sk.first_channel[j] + c);
        if (kind < 3) {
          t[kind] = v;  // position channels replace the OFFSET component
        } else {
          r = r * AxisRotation(kind - 3, v);  // listed order, left to right
        }
      }
    }
    const int p = sk.parents[j];
    if (p < 0) {
      rot[j] = r;
      world.col(j) = t;
    } else {
      rot[j] = rot[p] * r;
      world.col(j) = world.col(p) + rot[p] * t;
    }
  }
  return world;
}

}  // namespace toonstyle::io
