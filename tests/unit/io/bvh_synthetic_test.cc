// The synthetic labelled BVH clips of tests/support/bvh_dataset.h, imported
// to 17 key points: every rig, content, frame rate and up axis gives an
// upright body with its feet on the ground that moves as its content says,
// styles differ in lean, arm amplitude and tempo, and the dataset writer
// names its files as io::ParseLabeledClipName reads them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

#include "core/io/bvh_import.h"
#include "tests/support/bvh_dataset.h"

namespace toonstyle::io {
namespace {

using ::toonstyle::testing::BuiltInStyles;
using ::toonstyle::testing::BvhWriteOptions;
using ::toonstyle::testing::CmuRig;
using ::toonstyle::testing::FourSpineRig;
using ::toonstyle::testing::Rig;
using ::toonstyle::testing::SyntheticClip;
using ::toonstyle::testing::SyntheticClipOptions;
using ::toonstyle::testing::SyntheticDataset;
using ::toonstyle::testing::SyntheticStyle;
using ::toonstyle::testing::SyntheticTake;
using ::toonstyle::testing::WriteSyntheticDataset;

// Tolerances as fractions of the frame-0 body height.
constexpr double kGroundTolerance = 0.01;  // lowest ankle's height range
constexpr double kSameSequence = 1e-6;     // Y-up vs Z-up file

SyntheticStyle Style(const std::string& name) { return BuiltInStyles({name}).front(); }

// Imports `clip` written on `rig` at `fps`, viewed as the evaluation views
// it (azimuth from the facing) unless `azimuth` says otherwise.
BvhImport Import(const Rig& rig, const SyntheticClip& clip, double fps, bool z_up,
                 double azimuth = 45) {
  absl::StatusOr<BvhWriteOptions> w = SyntheticClipOptions(rig, clip, fps, z_up);
  EXPECT_TRUE(w.ok()) << w.status();
  if (!w.ok()) return {};
  BvhImportOptions options;
  options.camera.azimuth_deg = azimuth;
  options.camera.relative_to_facing = true;
  absl::StatusOr<BvhImport> im = ImportBvh(rig.Clip(*w), options);
  EXPECT_TRUE(im.ok()) << im.status();
  return im.ok() ? *std::move(im) : BvhImport{};
}

double Y(const SkeletonSequence& s, int f, Joint j) { return s.at(f, Index(j)).y(); }
double X(const SkeletonSequence& s, int f, Joint j) { return s.at(f, Index(j)).x(); }

double Height(const SkeletonSequence& s) {
  return Y(s, 0, Joint::kHead) - std::min(Y(s, 0, Joint::kLAnkle), Y(s, 0, Joint::kRAnkle));
}

// max - min of f(frame) over the frames.
template <typename F>
double Range(const SkeletonSequence& s, F f) {
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < s.num_frames(); ++i) {
    lo = std::min(lo, f(i));
    hi = std::max(hi, f(i));
  }
  return hi - lo;
}

using Case = std::tuple<std::string, std::string, double>;  // rig, content, fps

class SyntheticClipImport : public ::testing::TestWithParam<Case> {};

TEST_P(SyntheticClipImport, IsUprightOnTheGroundAndMovesAsItsContent) {
  const auto& [rig_name, content, fps] = GetParam();
  const Rig rig = rig_name == "cmu" ? CmuRig() : FourSpineRig();
  SyntheticClip clip;
  clip.content = content;
  clip.style = Style("normal");
  clip.heading_deg = 15;
  const BvhImport y_up = Import(rig, clip, fps, /*z_up=*/false);
  const BvhImport z_up = Import(rig, clip, fps, /*z_up=*/true);
  const SkeletonSequence& s = y_up.sequence;
  ASSERT_EQ(s.num_frames(), std::lround(3 * fps));
  ASSERT_EQ(z_up.sequence.num_frames(), s.num_frames());
  EXPECT_NEAR(s.fps, fps, 1e-6 * fps);
  ASSERT_FALSE(s.points.hasNaN());
  const double h = Height(s);
  ASSERT_GT(h, 0);
  EXPECT_LT((z_up.sequence.points - s.points).cwiseAbs().maxCoeff(), kSameSequence * h)
      << "the Z-up file must give the Y-up file's sequence";

  for (int f = 0; f < s.num_frames(); ++f) {
    for (auto [upper, lower] :
         {std::pair{Joint::kHead, Joint::kNeck}, std::pair{Joint::kNeck, Joint::kThorax},
          std::pair{Joint::kThorax, Joint::kSpine}, std::pair{Joint::kSpine, Joint::kPelvis},
          std::pair{Joint::kPelvis, Joint::kLKnee}, std::pair{Joint::kLKnee, Joint::kLAnkle},
          std::pair{Joint::kPelvis, Joint::kRKnee}, std::pair{Joint::kRKnee, Joint::kRAnkle}}) {
      ASSERT_GT(Y(s, f, upper), Y(s, f, lower))
          << kJointNames[Index(upper)] << " above " << kJointNames[Index(lower)] << ", frame " << f;
    }
  }
  const double ground =
      Range(s, [&](int f) { return std::min(Y(s, f, Joint::kLAnkle), Y(s, f, Joint::kRAnkle)); });
  EXPECT_LT(ground, kGroundTolerance * h) << "the lower ankle leaves the ground";

  if (content == "walk") {
    // Forward travel (image +x at azimuth 45 from the facing), the legs
    // passing each other.
    EXPECT_GT(X(s, s.num_frames() - 1, Joint::kPelvis) - X(s, 0, Joint::kPelvis), 0.7 * h);
    EXPECT_GT(Range(s, [&](int f) { return X(s, f, Joint::kLAnkle) - X(s, f, Joint::kRAnkle); }),
              0.3 * h);
    EXPECT_GT(Range(s, [&](int f) { return X(s, f, Joint::kLWrist) - X(s, f, Joint::kPelvis); }),
              0.1 * h);
  } else if (content == "wave") {
    for (int f = 0; f < s.num_frames(); ++f) {
      ASSERT_GT(Y(s, f, Joint::kRWrist), Y(s, f, Joint::kHead)) << "raised hand, frame " << f;
      ASSERT_LT(Y(s, f, Joint::kLWrist), Y(s, f, Joint::kThorax)) << "hanging hand, frame " << f;
    }
    EXPECT_GT(Range(s, [&](int f) { return X(s, f, Joint::kRWrist); }),
              0.05 * h);  // the forearm, +-22 degrees
    EXPECT_LT(Range(s, [&](int f) { return X(s, f, Joint::kLAnkle); }), 0.01 * h) << "planted feet";
  } else {
    EXPECT_GT(Range(s, [&](int f) { return Y(s, f, Joint::kPelvis); }), 0.2 * h);
    EXPECT_GT(Range(s, [&](int f) { return Y(s, f, Joint::kLKnee) - Y(s, f, Joint::kLAnkle); }),
              0.05 * h);
    EXPECT_LT(Range(s, [&](int f) { return X(s, f, Joint::kLAnkle); }), 0.01 * h) << "planted feet";
    EXPECT_LT(Range(s, [&](int f) { return X(s, f, Joint::kRAnkle); }), 0.01 * h) << "planted feet";
  }
}

INSTANTIATE_TEST_SUITE_P(RigsContentsRates, SyntheticClipImport,
                         ::testing::Combine(::testing::Values("cmu", "four_spine"),
                                            ::testing::Values("walk", "wave", "squat"),
                                            ::testing::Values(30.0, 60.0, 120.0)),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::get<0>(p.param) + "_" + std::get<1>(p.param) + "_" +
                                  std::to_string(static_cast<int>(std::get<2>(p.param))) + "fps";
                         });

// Mean trunk lean (degrees forward, side view), range of the wrist's
// forward swing relative to the pelvis, and the number of times the legs
// pass each other, of a 3 s walk.
struct Gait {
  double lean = 0, swing = 0;
  int crossings = 0;
};
Gait Measure(const std::string& style) {
  SyntheticClip clip;
  clip.style = Style(style);
  const SkeletonSequence s = Import(CmuRig(), clip, 60, false, /*azimuth=*/90).sequence;
  Gait g;
  double prev = 0;
  for (int f = 0; f < s.num_frames(); ++f) {
    g.lean += std::atan2(X(s, f, Joint::kThorax) - X(s, f, Joint::kPelvis),
                         Y(s, f, Joint::kThorax) - Y(s, f, Joint::kPelvis)) *
              180 / std::numbers::pi / s.num_frames();
    const double d = X(s, f, Joint::kLAnkle) - X(s, f, Joint::kRAnkle);
    if (f > 0 && (d > 0) != (prev > 0)) ++g.crossings;
    prev = d;
  }
  g.swing = Range(s, [&](int f) { return X(s, f, Joint::kLWrist) - X(s, f, Joint::kPelvis); }) /
            Height(s);
  return g;
}

TEST(SyntheticStyles, DifferInLeanArmSwingAndTempo) {
  const Gait tired = Measure("tired"), proud = Measure("proud"), happy = Measure("happy");
  EXPECT_GT(tired.lean, proud.lean + 15);  // 15 vs -8 degrees
  EXPECT_GT(happy.swing, 2 * tired.swing);
  EXPECT_GT(happy.crossings, tired.crossings + 2);  // 1.3 vs 0.7 x 0.9 Hz
}

TEST(SyntheticTakes, AreSeededAndDiffer) {
  SyntheticDataset spec;
  const SyntheticClip a = SyntheticTake(spec, 1, 0, 0), again = SyntheticTake(spec, 1, 0, 0);
  const SyntheticClip b = SyntheticTake(spec, 1, 0, 1);
  EXPECT_EQ(a.phase, again.phase);
  EXPECT_EQ(a.style.tempo, again.style.tempo);
  EXPECT_NE(a.phase, b.phase);
  EXPECT_NE(a.heading_deg, b.heading_deg);
  EXPECT_EQ(a.style.name, "proud");
  EXPECT_EQ(a.content, "walk");
  for (const SyntheticClip& c : {a, b}) {
    EXPECT_GE(c.seconds, 2.0);
    EXPECT_LE(c.seconds, 4.0);
  }
  spec.seed = 2;
  EXPECT_NE(SyntheticTake(spec, 1, 0, 0).phase, a.phase);
}

TEST(SyntheticDatasetWriter, NamesFilesByContentStyleAndTake) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("toonstyle_synthetic_names_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  SyntheticDataset spec;
  spec.rig = FourSpineRig();
  spec.styles = BuiltInStyles({"happy", "tired"});
  spec.contents = {"squat"};
  spec.takes = 2;
  spec.prefix = "my_set";
  absl::StatusOr<std::vector<std::string>> paths = WriteSyntheticDataset(dir.string(), spec);
  ASSERT_TRUE(paths.ok()) << paths.status();
  ASSERT_EQ(paths->size(), 4u);
  EXPECT_EQ(std::filesystem::path((*paths)[1]).filename(), "my_set_squat_happy_002.bvh");
  for (const std::string& p : *paths) {
    absl::StatusOr<ClipLabels> l = ParseLabeledClipName(std::filesystem::path(p).stem().string());
    ASSERT_TRUE(l.ok()) << l.status();
    EXPECT_EQ(l->prefix, "my_set");
    EXPECT_EQ(l->content, "squat");
    absl::StatusOr<BvhClip> clip = ReadBvhFile(p);
    ASSERT_TRUE(clip.ok()) << clip.status();
    EXPECT_NEAR(1 / clip->motion.frame_time, 30, 1e-6);
  }
  spec.contents = {"jump_rope"};
  EXPECT_EQ(WriteSyntheticDataset(dir.string(), spec).status().code(),
            absl::StatusCode::kInvalidArgument);
  spec.contents = {"jump"};
  const absl::Status unknown = WriteSyntheticDataset(dir.string(), spec).status();
  EXPECT_EQ(unknown.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.message().find("unknown content 'jump'"), std::string::npos) << unknown;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace toonstyle::io
