// `toonstyle extract`: a cartoon clip (a video file or a folder of frames)
// and keyframe annotations in, a tracked skeleton sequence out, through the
// extractor's ExtractClip; optionally an overlay video of the result drawn
// here, on the client (core/tracking/overlay.h), for the user to check.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/interrupt.h"
#include "core/raster/video.h"
#include "core/tracking/annotations.h"
#include "core/tracking/overlay.h"
#include "core/tracking/video_clip.h"
#include "services/common/convert.h"

namespace toonstyle::cli {
namespace {

namespace fs = std::filesystem;

constexpr char kExtractUsage[] =
    "usage: toonstyle extract CLIP.mp4|FRAMES_DIR --annotations A.json -o OUT.json\n"
    "                         [--tracker contour|lk|interpolate] [--overlay OVERLAY.mp4]\n"
    "                         [--character C] [--class M] [--fps F]\n"
    "Tracks the 17 key points through a cartoon clip from keyframe annotations\n"
    "(core/tracking/README.md gives the JSON format) and writes the sequence\n"
    "(image pixels, with confidence), ready for `dataset add` and `translate`.\n"
    "  CLIP.mp4        a video file (MP4, MOV, MKV, WebM, AVI), uploaded in chunks\n"
    "  FRAMES_DIR      a folder of PNG/JPEG frames, in file name order\n"
    "  --annotations   the keyframe annotations (JSON)\n"
    "  --tracker T     contour (default: the paper's tracker), lk (Lucas-Kanade\n"
    "                  baseline) or interpolate (linear between keyframes)\n"
    "  --option K=V    a tracker option over its default, repeatable (names:\n"
    "                  core/tracking/README.md; e.g. sketch=0 turns Eq. 1 off,\n"
    "                  window_size=31 for lk)\n"
    "  --overlay F     also write F (.mp4 or .gif): the clip with the tracked key\n"
    "                  points (green = confident ... red = not), bones and limb\n"
    "                  outlines drawn over it; keyframes ringed\n"
    "  --character C   label of the sequence (who moves)\n"
    "  --class M       label of the sequence (what motion)\n"
    "  --fps F         frame rate (default: the video's, 30 for frames)\n";

constexpr size_t kVideoChunkBytes = 1 << 20;

// The frame files of a folder, sorted by name.
absl::StatusOr<std::vector<fs::path>> FrameFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string ext = absl::AsciiStrToLower(e.path().extension().string());
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg")) {
      files.push_back(e.path());
    }
  }
  if (ec) return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": ", ec.message()));
  if (files.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": no .png/.jpg frames"));
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Produces the chunks of one upload in order: header, clip, annotations.
class ChunkSource {
 public:
  ChunkSource(v1::ClipHeader header, std::string clip_path, std::vector<fs::path> frames,
              std::string annotations_json)
      : header_(std::move(header)), clip_path_(std::move(clip_path)), frames_(std::move(frames)),
        annotations_(std::move(annotations_json)) {}

  bool Next(v1::ClipChunk* chunk, absl::Status* error) {
    switch (state_) {
      case State::kHeader:
        *chunk->mutable_header() = header_;
        state_ = State::kClip;
        return true;
      case State::kClip:
        if (NextClipChunk(chunk, error)) return true;
        if (!error->ok()) return false;
        chunk->set_annotations_json(annotations_);
        state_ = State::kDone;
        return true;
      case State::kDone: return false;
    }
    return false;
  }
  int64_t bytes_sent() const { return bytes_; }

 private:
  enum class State { kHeader, kClip, kDone };

  // The next frame file, or the next piece of the video; false at the end.
  bool NextClipChunk(v1::ClipChunk* chunk, absl::Status* error) {
    if (!frames_.empty()) {
      if (next_frame_ >= frames_.size()) return false;
      auto bytes = ReadFileBytes(frames_[next_frame_++].string());
      if (!bytes.ok()) {
        *error = bytes.status();
        return false;
      }
      bytes_ += static_cast<int64_t>(bytes->size());
      chunk->set_frame(std::move(*bytes));
      return true;
    }
    if (!video_.is_open()) {
      if (opened_) return false;
      opened_ = true;
      video_.open(clip_path_, std::ios::binary);
      if (!video_) {
        *error = absl::NotFoundError(absl::StrCat(clip_path_, ": cannot open"));
        return false;
      }
    }
    std::string buf(kVideoChunkBytes, '\0');
    video_.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    buf.resize(static_cast<size_t>(video_.gcount()));
    if (buf.empty()) {
      video_.close();
      return false;
    }
    bytes_ += static_cast<int64_t>(buf.size());
    chunk->set_video_chunk(std::move(buf));
    return true;
  }

  v1::ClipHeader header_;
  std::string clip_path_;
  std::vector<fs::path> frames_;
  std::string annotations_;
  State state_ = State::kHeader;
  size_t next_frame_ = 0;
  std::ifstream video_;
  bool opened_ = false;
  int64_t bytes_ = 0;
};

// Draws the overlay over the local copy of the clip and encodes it.
absl::Status WriteOverlay(const std::string& out, const std::string& clip_path,
                          const std::vector<fs::path>& frames, const v1::ExtractProgress& last,
                          const tracking::Annotations& annotations) {
  tracking::Clip clip;
  if (frames.empty()) {
    auto decoded = tracking::ReadVideoClip(clip_path);
    if (!decoded.ok()) return decoded.status();
    clip = std::move(*decoded);
  } else {
    for (const auto& f : frames) {
      cv::Mat img = cv::imread(f.string(), cv::IMREAD_COLOR);
      if (img.empty()) return absl::InvalidArgumentError(absl::StrCat(f.string(), ": not an image"));
      clip.frames.push_back(std::move(img));
    }
  }
  auto seq = service::FromProto(last.sequence());
  if (!seq.ok()) return seq.status();
  if (static_cast<int>(clip.frames.size()) != seq->num_frames()) {
    return absl::InternalError(absl::StrFormat("overlay: the clip has %d frames, the sequence %d",
                                               clip.frames.size(), seq->num_frames()));
  }
  std::set<int> keys;
  for (const auto& k : annotations.keyframes) keys.insert(k.frame);
  const int n = seq->num_frames();
  auto frame = [&](int f) {
    std::vector<Eigen::MatrixXd> curves;
    if (f < last.curves_size()) {
      for (const auto& line : last.curves(f).curves()) {
        Eigen::MatrixXd c(line.xy_size() / 2, 2);
        for (int i = 0; i < c.rows(); ++i) c.row(i) << line.xy(2 * i), line.xy(2 * i + 1);
        curves.push_back(std::move(c));
      }
    }
    cv::Mat img = tracking::DrawTrackOverlay(clip.frames[f], *seq, f, &curves, keys.count(f) > 0);
    // H.264 wants even sides: pad by one pixel where odd.
    cv::Mat even;
    cv::copyMakeBorder(img, even, 0, img.rows % 2, 0, img.cols % 2, cv::BORDER_REPLICATE);
    return even;
  };
  const bool gif = absl::AsciiStrToLower(fs::path(out).extension().string()) == ".gif";
  auto bytes = gif ? raster::EncodeGif(n, frame, seq->fps) : raster::EncodeMp4(n, frame, seq->fps);
  if (!bytes.ok()) return bytes.status();
  return WriteFileBytes(out, *bytes);
}

}  // namespace

int RunExtract(const Endpoints& ep, const ArgList& argv) {
  const std::string cmd = "extract";
  ArgSpec spec;
  spec.value_flags = {"annotations", "out", "tracker", "overlay", "character", "class", "fps", "option"};
  int code = 0;
  auto args = ParseOrExit(cmd, argv, spec, kExtractUsage, &code);
  if (!args) return code;
  if (args->positional().size() != 1) {
    return UsageError(cmd, absl::InvalidArgumentError("expected one CLIP or FRAMES_DIR"),
                      kExtractUsage);
  }
  if (!args->Has("annotations") || !args->Has("out")) {
    return UsageError(cmd, absl::InvalidArgumentError("--annotations and -o are required"),
                      kExtractUsage);
  }
  auto fps = args->GetDouble("fps", 0);
  if (!fps.ok()) return UsageError(cmd, fps.status(), kExtractUsage);

  const std::string clip_path = args->positional()[0];
  std::vector<fs::path> frames;
  if (fs::is_directory(clip_path)) {
    auto files = FrameFiles(clip_path);
    if (!files.ok()) return Fail(cmd, files.status());
    frames = std::move(*files);
  } else if (!fs::is_regular_file(clip_path)) {
    return Fail(cmd, absl::NotFoundError(absl::StrCat(clip_path, ": no such file or folder")));
  }
  auto text = ReadFileBytes(*args->Get("annotations"));
  if (!text.ok()) return Fail(cmd, text.status());
  // Checked here too, so a typo is reported before the upload.
  auto annotations = tracking::ParseAnnotationsJson(*text);
  if (!annotations.ok()) {
    return Fail(cmd, absl::InvalidArgumentError(
                         absl::StrCat(*args->Get("annotations"), ": ", annotations.status().message())));
  }

  v1::ClipHeader header;
  header.set_character(args->GetOr("character", ""));
  header.set_motion_class(args->GetOr("class", ""));
  header.set_fps(*fps);
  header.set_tracker(args->GetOr("tracker", "contour"));
  for (const std::string& kv : args->GetAll("option")) {
    const size_t eq = kv.find('=');
    double value = 0;
    if (eq == std::string::npos || eq == 0 || !absl::SimpleAtod(kv.substr(eq + 1), &value)) {
      return UsageError(cmd, absl::InvalidArgumentError("--option '" + kv + "': expected NAME=NUMBER"), kExtractUsage);
    }
    (*header.mutable_tracker_options())[kv.substr(0, eq)] = value;
  }
  ChunkSource source(header, clip_path, frames, *text);

  ExtractorClient extractor(ep.extractor, ep.timeout_s, ep.security);
  CancelHandle handle;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  absl::StatusOr<v1::ExtractProgress> last;
  bool interrupted = false;
  {
    InterruptWatcher watcher(&handle);
    std::string stage;
    last = extractor.ExtractClip(
        [&](v1::ClipChunk* c, absl::Status* e) { return source.Next(c, e); },
        [&](const v1::ExtractProgress& p) {
          const bool new_stage = p.stage() != stage;
          if (new_stage && tty && !stage.empty()) std::fprintf(stderr, "\n");
          stage = p.stage();
          if (tty) {
            std::fprintf(stderr, "\r%s %d/%d", p.stage().c_str(), p.frames_done(),
                         p.frames_total());
          } else if (new_stage) {
            std::fprintf(stderr, "%s\n", p.stage().c_str());
          }
          std::fflush(stderr);
        },
        &handle);
    interrupted = watcher.interrupted();
  }
  if (tty) std::fprintf(stderr, "\n");
  if (interrupted) return Fail(cmd, absl::CancelledError("interrupted"));
  if (!last.ok()) return Fail(cmd, last.status());
  if (auto st = SaveSequenceProto(*args->Get("out"), last->sequence()); !st.ok()) {
    return Fail(cmd, st);
  }
  std::printf("%s: %d frames (%s tracker, %lld bytes uploaded)\n", args->Get("out")->c_str(),
              last->sequence().num_frames(), header.tracker().c_str(),
              static_cast<long long>(source.bytes_sent()));
  if (auto overlay = args->Get("overlay")) {
    if (auto st = WriteOverlay(*overlay, clip_path, frames, *last, *annotations); !st.ok()) {
      return Fail(cmd, st);
    }
    std::printf("%s: overlay%s\n", overlay->c_str(),
                last->curves_omitted() ? " (key points only: the service left the outline curves "
                                         "out, too large for one message)"
                                       : "");
  }
  return 0;
}

}  // namespace toonstyle::cli
