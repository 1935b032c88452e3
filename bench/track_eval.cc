// toonstyle-track-eval: the feature-extraction evaluation (evaluation.md
// "Feature extraction", issue 9). For each clip with ground truth and each
// keyframe spacing N (keyframes 0, N, 2N, ... and the last frame, taken from
// the ground truth as a user's clicks would be), runs the trackers and
// measures, over the frames that are not keyframes:
//   - per-joint error in pixels: mean and worst, also as a share of the
//     character's height (the largest vertical extent of the true key
//     points over the clip);
//   - frames to fix: the share of frames in which some key point is off by
//     more than 5% of that height (the paper's Fig. 4a measure);
//   - fps: frames tracked per second of wall time (Track on the whole clip,
//     2 threads for the contour tracker), and the contour tracker's feature
//     stage (ComputeFeatures, one thread) timed apart per clip.
// A spacing of n - 1 frames or more means keyframes on the first and the
// last frame only (what evaluation.md has a user annotate).
// Trackers: interpolate, lk, contour, contour without Eq. 1 (the sketch
// ribbon term) and contour without the color penalty (the ablation).
//
//   toonstyle-track-eval [--clips DIR] [--spacings 60,30,15,10] [--out DIR]
//
// Clips: every sub-folder of --clips with bones.json and frames/NNN.png;
// --clips/keypoints17_map.json maps the rig's bones to the 17 key points.
// Default: ../shared/data/clips (or $TOONSTYLE_SHARED_DIR/data/clips).
// Frames are read as BGR (cv::IMREAD_COLOR), as the service decodes video.
// Writes <out>/results.csv, <out>/errors_per_frame.png (spacing 15) and
// <out>/frames_to_fix.png, and prints the table.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/io/rig_clip.h"
#include "core/plot/plot.h"
#include "core/tracking/annotations.h"
#include "core/tracking/contour_image.h"
#include "core/tracking/contour_tracker.h"
#include "core/tracking/overlay.h"
#include "core/tracking/tracker.h"

ABSL_FLAG(std::string, clips, "", "folder of clip folders (default: shared data/clips)");
ABSL_FLAG(std::string, spacings, "60,30,15,10", "keyframe spacings N to evaluate");
ABSL_FLAG(std::string, out, "track_out", "where results.csv and the plots go");
ABSL_FLAG(std::string, trackers, "interpolate,lk,contour,contour_no_eq1,contour_no_color,contour_no_kinematic,contour_no_search,contour_no_rigid",
          "runs to compare");
ABSL_FLAG(bool, per_joint, false, "also print each run's mean error per key point");
ABSL_FLAG(bool, per_frame, false,
          "also print each frame to fix: the key points off by more than 5% of the height, their "
          "errors (px) and confidences");
ABSL_FLAG(int, contour_max_iterations, -1,
          "override ContourOptions.energy.max_iterations (-1: the default; 0: the initial guess only)");
ABSL_FLAG(std::vector<std::string>, contour_option, {},
          "NAME=VALUE settings of every contour run (comma separated; tracker option names as in "
          "`toonstyle extract --option`)");
ABSL_FLAG(std::string, overlay_frames, "7",
          "frames (comma separated) of which the contour run at --plot_spacing writes an overlay PNG "
          "(tracked curves and points; the true points as white dots)");
ABSL_FLAG(int, repeat, 1, "track each run this many times; fps from the fastest (the others' load varies)");
ABSL_FLAG(int, plot_spacing, 15, "keyframe spacing of the error-per-frame plot");

namespace {

using namespace toonstyle;
namespace fs = std::filesystem;

std::string DefaultClips() {
  const char* env = std::getenv("TOONSTYLE_SHARED_DIR");
  return (fs::path(env != nullptr && *env ? env : "../shared") / "data" / "clips").string();
}

// A run is a tracker name, or contour_no_<part> for the contour tracker
// with one part switched off (ablations); --contour_option settings apply
// to every contour run.
absl::StatusOr<std::unique_ptr<tracking::Tracker>> MakeRun(const std::string& name) {
  static const std::map<std::string, std::string> kAblations = {
      {"contour_no_eq1", "sketch"},          {"contour_no_color", "color_penalty"},
      {"contour_no_kinematic", "kinematic_prior"}, {"contour_no_search", "bone_search"},
      {"contour_no_rigid", "rigid_fallback"}};
  const auto ablation = kAblations.find(name);
  if (name != "contour" && ablation == kAblations.end()) return tracking::MakeTracker(name);
  tracking::TrackerSettings settings;
  for (const std::string& kv : absl::GetFlag(FLAGS_contour_option)) {
    const std::vector<std::string> parts = absl::StrSplit(kv, absl::MaxSplits('=', 1));
    double v = 0;
    if (parts.size() != 2 || !absl::SimpleAtod(parts[1], &v)) {
      return absl::InvalidArgumentError("--contour_option wants NAME=VALUE, got '" + kv + "'");
    }
    settings[parts[0]] = v;
  }
  if (absl::GetFlag(FLAGS_contour_max_iterations) >= 0) {
    settings["max_iterations"] = absl::GetFlag(FLAGS_contour_max_iterations);
  }
  if (ablation != kAblations.end()) settings[ablation->second] = 0;
  return tracking::MakeTracker("contour", settings);
}

struct Score {
  double mean_px = 0, worst_px = 0, frames_to_fix = 0, fps = 0;
  std::vector<double> per_frame;  // mean error per frame (NaN on keyframes)
  std::vector<double> per_joint;  // mean error per key point
  std::vector<std::string> fix_detail;  // per frame to fix: "frame: joint px, ..."
};

double Height(const Eigen::MatrixXd& truth) {
  double h = 0;
  for (int f = 0; f < truth.rows(); ++f) {
    double lo = 1e300, hi = -1e300;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(truth(f, 2 * j + 1))) continue;
      lo = std::min(lo, truth(f, 2 * j + 1));
      hi = std::max(hi, truth(f, 2 * j + 1));
    }
    h = std::max(h, hi - lo);
  }
  return h;
}

Score Measure(const SkeletonSequence& seq, const Eigen::MatrixXd& truth,
              const tracking::Annotations& a, double height) {
  Score s;
  std::vector<bool> key(truth.rows(), false);
  for (const auto& k : a.keyframes) key[k.frame] = true;
  int count = 0, frames = 0, bad = 0;
  s.per_frame.assign(truth.rows(), std::nan(""));
  s.per_joint.assign(kNumJoints, 0.0);
  std::vector<int> joint_count(kNumJoints, 0);
  for (int f = 0; f < truth.rows(); ++f) {
    if (key[f]) continue;
    ++frames;
    bool off = false;
    std::string detail;
    double sum = 0;
    int n = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::isnan(truth(f, 2 * j))) continue;
      double d = (seq.at(f, j) - Eigen::Vector2d(truth(f, 2 * j), truth(f, 2 * j + 1))).norm();
      if (!std::isfinite(d)) d = height;  // a lost point counts as off by the height
      s.mean_px += d;
      s.worst_px = std::max(s.worst_px, d);
      if (d > 0.05 * height) {
        off = true;
        absl::StrAppendFormat(&detail, " %s %.1f (c %.2f)", kJointNames[j], d, seq.confidence(f, j));
      }
      sum += d;
      s.per_joint[j] += d;
      ++joint_count[j];
      ++n;
      ++count;
    }
    s.per_frame[f] = n > 0 ? sum / n : std::nan("");
    bad += off;
    if (off) s.fix_detail.push_back(absl::StrFormat("%d:%s", f, detail));
  }
  s.mean_px /= std::max(count, 1);
  for (int j = 0; j < kNumJoints; ++j) s.per_joint[j] /= std::max(joint_count[j], 1);
  s.frames_to_fix = static_cast<double>(bad) / std::max(frames, 1);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);
  const fs::path clips_dir = absl::GetFlag(FLAGS_clips).empty() ? DefaultClips()
                                                                 : absl::GetFlag(FLAGS_clips);
  const fs::path out_dir = absl::GetFlag(FLAGS_out);
  std::vector<int> spacings;
  for (absl::string_view s : absl::StrSplit(absl::GetFlag(FLAGS_spacings), ',', absl::SkipEmpty())) {
    int v = 0;
    if (!absl::SimpleAtoi(s, &v) || v < 1) {
      std::fprintf(stderr, "--spacings: '%s' is not a positive integer\n", std::string(s).c_str());
      return 2;
    }
    spacings.push_back(v);
  }
  const std::vector<std::string> runs = absl::StrSplit(absl::GetFlag(FLAGS_trackers), ',', absl::SkipEmpty());
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  std::vector<fs::path> clip_dirs;
  for (const auto& e : fs::directory_iterator(clips_dir, ec)) {
    if (e.is_directory() && fs::exists(e.path() / "bones.json")) clip_dirs.push_back(e.path());
  }
  std::sort(clip_dirs.begin(), clip_dirs.end());
  if (clip_dirs.empty()) {
    std::fprintf(stderr, "--clips %s: no clip folders with bones.json\n", clips_dir.c_str());
    return 1;
  }
  std::ofstream csv(out_dir / "results.csv");
  csv << "clip,frames,width,height_px,spacing,tracker,mean_px,worst_px,mean_pct_height,"
         "worst_pct_height,frames_to_fix_pct,fps\n";
  std::printf("%-14s %4s %-17s %8s %8s %7s %7s %8s %7s\n", "clip", "N", "tracker", "mean px",
              "worst px", "mean %", "worst %", "to fix %", "fps");
  std::vector<plot::LinePlot> error_panels, fix_panels;
  for (const fs::path& dir : clip_dirs) {
    const std::string clip_name = dir.filename().string();
    auto truth = io::ReadRigClip(dir, clips_dir / "keypoints17_map.json");
    if (!truth.ok()) {
      std::fprintf(stderr, "%s: %s\n", clip_name.c_str(), std::string(truth.status().message()).c_str());
      return 1;
    }
    tracking::Clip clip;
    clip.fps = truth->fps;
    for (int f = 0; f < truth->num_frames(); ++f) {
      const fs::path p = dir / "frames" / absl::StrFormat("%03d.png", f);
      cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (img.empty()) {
        std::fprintf(stderr, "%s: cannot read\n", p.c_str());
        return 1;
      }
      clip.frames.push_back(img);
    }
    const int n = static_cast<int>(clip.frames.size());
    const double height = Height(truth->points);
    // The contour tracker's feature stage alone (per frame).
    // (Second pass over 10 frames into a reused buffer, as the tracker does.)
    tracking::FrameFeatures scratch;
    double feature_ms = 0;
    for (int pass = 0; pass < 2; ++pass) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int f = 0; f < std::min(n, 10); ++f) tracking::ComputeFeaturesInto(clip.frames[f], &scratch);
      feature_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
                   std::min(n, 10);
    }
    const Eigen::Vector3d bg = tracking::EstimateBackground(clip.frames[0]);
    std::printf("%s: %d frames %dx%d, character height %.1f px, background BGR (%.0f %.0f %.0f), "
                "features %.1f ms/frame (one thread)\n",
                clip_name.c_str(), n, clip.frames[0].cols, clip.frames[0].rows, height, bg(0), bg(1),
                bg(2), feature_ms);
    plot::LinePlot errors{clip_name + ": error per frame, keyframes every " +
                              std::to_string(absl::GetFlag(FLAGS_plot_spacing)),
                          "frame", "mean joint error (px)", {}, false, 0.0, std::nullopt};
    plot::LinePlot fix{clip_name + ": frames to fix", "keyframe spacing", "frames to fix (%)", {}, false,
                       0.0, std::nullopt};
    std::map<std::string, plot::Series> fix_series;
    for (int spacing : spacings) {
      // Spacings of n - 1 and more all mean "first and last frame only"
      // (evaluation.md's user annotation); a clip of 2 frames has nothing
      // to track.
      if (n < 3) continue;
      const tracking::Annotations a = tracking::KeyframesFromTruth(truth->points, spacing);
      for (const std::string& run : runs) {
        auto tracker = MakeRun(run);
        if (!tracker.ok()) {
          std::fprintf(stderr, "%s\n", std::string(tracker.status().message()).c_str());
          return 1;
        }
        absl::StatusOr<tracking::TrackResult> result;
        double sec = 1e300;
        for (int r = 0; r < std::max(1, absl::GetFlag(FLAGS_repeat)); ++r) {
          const auto start = std::chrono::steady_clock::now();
          result = (*tracker)->Track(clip, a);
          sec = std::min(sec, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        }
        if (!result.ok()) {
          std::fprintf(stderr, "%s N=%d %s: %s\n", clip_name.c_str(), spacing, run.c_str(),
                       std::string(result.status().message()).c_str());
          return 1;
        }
        Score s = Measure(result->sequence, truth->points, a, height);
        s.fps = n / std::max(sec, 1e-9);
        std::printf("%-14s %4d %-17s %8.2f %8.2f %7.2f %7.2f %8.1f %7.1f\n", clip_name.c_str(), spacing,
                    run.c_str(), s.mean_px, s.worst_px, 100 * s.mean_px / height,
                    100 * s.worst_px / height, 100 * s.frames_to_fix, s.fps);
        csv << absl::StrFormat("%s,%d,%d,%.2f,%d,%s,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f\n", clip_name, n,
                               clip.frames[0].cols, height, spacing, run, s.mean_px, s.worst_px,
                               100 * s.mean_px / height, 100 * s.worst_px / height,
                               100 * s.frames_to_fix, s.fps);
        if (!result->stage_seconds.empty() && run == "contour") {
          // The last repeat's stages, ms per frame summed over the threads.
          std::printf("    stages (ms/frame, thread time):");
          for (const auto& [stage, seconds] : result->stage_seconds) {
            std::printf(" %s %.2f;", stage.c_str(), 1e3 * seconds / n);
          }
          std::printf("\n");
        }
        if (absl::GetFlag(FLAGS_per_joint)) {
          std::printf("    per joint:");
          for (int j = 0; j < kNumJoints; ++j)
            std::printf(" %s %.1f", std::string(kJointNames[j]).c_str(), s.per_joint[j]);
          std::printf("\n");
        }
        if (absl::GetFlag(FLAGS_per_frame)) {
          for (const std::string& d : s.fix_detail) std::printf("    fix %s\n", d.c_str());
        }
        std::fflush(stdout);
        if (spacing == absl::GetFlag(FLAGS_plot_spacing) && run == "contour") {
          for (absl::string_view fv : absl::StrSplit(absl::GetFlag(FLAGS_overlay_frames), ',', absl::SkipEmpty())) {
            int f = 0;
            if (!absl::SimpleAtoi(fv, &f) || f < 0 || f >= n) continue;
            cv::Mat img = tracking::DrawTrackOverlay(clip.frames[f], result->sequence, f, &result->curves[f], false);
            for (int j = 0; j < kNumJoints; ++j) {
              if (std::isnan(truth->points(f, 2 * j))) continue;
              cv::circle(img, cv::Point2d(truth->points(f, 2 * j), truth->points(f, 2 * j + 1)), 2,
                         cv::Scalar(255, 255, 255), cv::FILLED);
              cv::circle(img, cv::Point2d(truth->points(f, 2 * j), truth->points(f, 2 * j + 1)), 3,
                         cv::Scalar(0, 0, 0), 1);
            }
            (void)plot::WritePng(img, (out_dir / absl::StrFormat("overlay_%s_%03d.png", clip_name, f)).string());
          }
        }
        if (spacing == absl::GetFlag(FLAGS_plot_spacing)) {
          plot::Series se{run, {}, s.per_frame};
          for (int f = 0; f < n; ++f) se.x.push_back(f);
          errors.series.push_back(std::move(se));
        }
        plot::Series& fs_ = fix_series[run];
        fs_.name = run;
        fs_.x.push_back(spacing);
        fs_.y.push_back(100 * s.frames_to_fix);
      }
    }
    for (const std::string& run : runs)
      if (fix_series.count(run)) fix.series.push_back(fix_series[run]);
    if (!errors.series.empty()) error_panels.push_back(std::move(errors));
    if (!fix.series.empty()) fix_panels.push_back(std::move(fix));
  }
  if (!error_panels.empty()) {
    auto img = plot::RenderGrid(error_panels, 1, {1100, 420});
    if (img.ok()) (void)plot::WritePng(*img, (out_dir / "errors_per_frame.png").string());
  }
  if (!fix_panels.empty()) {
    auto img = plot::RenderGrid(fix_panels, static_cast<int>(fix_panels.size()), {560, 420});
    if (img.ok()) (void)plot::WritePng(*img, (out_dir / "frames_to_fix.png").string());
  }
  std::printf("wrote %s/results.csv, errors_per_frame.png, frames_to_fix.png\n", out_dir.c_str());
  return 0;
}
