// StyleModel end to end on the project's generated sample motion: training,
// persistence through the model repository, translation and encoding.
#include "core/style/style_model.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/sample/motion_generator.h"
#include "core/skeleton/bones.h"
#include "core/store/model_repository.h"

namespace toonstyle::style {
namespace {

constexpr double kBitExact = 0.0;

std::vector<SkeletonSequence> Library() {
  sample::SampleOptions o;
  o.frames_per_clip = 60;
  auto lib = sample::GenerateSampleLibrary(o);
  EXPECT_TRUE(lib.ok()) << lib.status();
  return *lib;
}

nnsf::NnsfOptions FastOptions() {
  nnsf::NnsfOptions o;
  o.rank = 12;
  o.max_iter = 80;
  o.pooled_iter = 80;
  o.encode_iter = 80;
  return o;
}

TEST(StyleModel, TrainsOnSampleLibraryWithLabelsAndProportions) {
  const auto lib = Library();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->characters.size(), 3u);
  EXPECT_EQ(model->motion_classes.size(), 3u);
  ASSERT_EQ(model->factors.V.size(), 3u);
  EXPECT_EQ(model->factors.V[0].rows(), 12);
  EXPECT_EQ(model->factors.V[0].cols(), kFeatureDim);
  // Reconstruction in template units (height 1) must be well below a joint
  // spacing: the model explains the frames it was trained on.
  EXPECT_LT(model->training_summary["reconstruction_rmse"].get<double>(), 0.05);
}

TEST(StyleModel, RejectsUnlabelledAndIncompleteSequences) {
  auto lib = Library();
  lib[1].character.clear();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.status().message().find("sequence 1"), std::string::npos)
      << model.status();
  lib = Library();
  lib[2].points(3, 5) = std::numeric_limits<double>::quiet_NaN();
  lib[2].points(3, 4) = std::numeric_limits<double>::quiet_NaN();
  lib[2].confidence(3, 2) = 0;
  model = TrainStyleModel(lib, FastOptions());
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.status().message().find("sequence 2"), std::string::npos)
      << model.status();
}

TEST(StyleModel, RoundTripsThroughRepositoryBitExactly) {
  const auto lib = Library();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_TRUE(model.ok()) << model.status();
  const auto root = std::filesystem::temp_directory_path() /
                    ("toonstyle_style_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  auto repo = store::ModelRepository::Open(root);
  ASSERT_TRUE(repo.ok()) << repo.status();
  auto version = (*repo)->WriteVersion("m", ModelMeta(*model), ModelMatrices(*model));
  ASSERT_TRUE(version.ok()) << version.status();
  auto loaded = (*repo)->Load("m", *version);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  auto back = ModelFromVersion(*loaded);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->characters, model->characters);
  EXPECT_EQ(back->motion_classes, model->motion_classes);
  for (size_t c = 0; c < model->factors.V.size(); ++c) {
    EXPECT_LE((back->factors.V[c] - model->factors.V[c]).cwiseAbs().maxCoeff(), kBitExact);
    EXPECT_LE((back->factors.U[c] - model->factors.U[c]).cwiseAbs().maxCoeff(), kBitExact);
    EXPECT_EQ(back->labels[c], model->labels[c]);
  }
  // The same translation from the original and the reloaded model.
  auto a = Translate(*model, lib[0], "", model->characters[1]);
  auto b = Translate(*back, lib[0], "", model->characters[1]);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LE((a->sequence.points - b->sequence.points).cwiseAbs().maxCoeff(), kBitExact);
  std::filesystem::remove_all(root);
}

// Bone lengths of frame f.
std::array<double, kNumJoints> Bones(const SkeletonSequence& s, int f) {
  std::array<double, kNumJoints> b{};
  for (int j = 1; j < kNumJoints; ++j) b[j] = (s.at(f, j) - s.at(f, kJointParents[j])).norm();
  return b;
}

TEST(StyleModel, TranslationTakesTargetProportionsAndKeepsSourceContent) {
  const auto lib = Library();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_TRUE(model.ok()) << model.status();
  const SkeletonSequence& src = lib[0];
  const std::string target =
      model->characters[0] == src.character ? model->characters[1] : model->characters[0];
  auto out = Translate(*model, src, src.character, target);
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_EQ(out->sequence.num_frames(), src.num_frames());
  EXPECT_EQ(out->sequence.character, target);
  EXPECT_EQ(out->sequence.motion_class, src.motion_class);
  // Translating into the source's own style reproduces the source closely.
  auto self = Translate(*model, src, src.character, src.character);
  ASSERT_TRUE(self.ok()) << self.status();
  const double self_err = (self->sequence.points - src.points).cwiseAbs().mean();
  const double cross_err = (out->sequence.points - src.points).cwiseAbs().mean();
  EXPECT_LT(self_err, cross_err);
  // The thigh of the translated clip is closer to the target's reference
  // than to the source's (proportions follow the target).
  const int tc = *model->CharacterIndex(target);
  const int sc = *model->CharacterIndex(src.character);
  const double t_thigh = model->proportions[tc].bone_length[Index(Joint::kRKnee)];
  const double s_thigh = model->proportions[sc].bone_length[Index(Joint::kRKnee)];
  if (std::abs(t_thigh - s_thigh) > 0.05 * s_thigh) {
    double mean = 0;
    for (int f = 0; f < out->sequence.num_frames(); ++f) mean += Bones(out->sequence, f)[Index(Joint::kRKnee)];
    mean /= out->sequence.num_frames();
    EXPECT_LT(std::abs(mean - t_thigh), std::abs(mean - s_thigh));
  }
}

// Whatever the mode and transfer, the service's translation is a body: no
// bone longer than the target's reference length (in its own proportions)
// or the template's (in template space).
TEST(StyleModel, EveryTranslationIsASkeletonOnTheTargetsBones) {
  const auto lib = Library();
  for (const char* mode : {"paper", "aligned"}) {
    for (const char* transfer : {"codes", "moments", "residual_moments", "angles"}) {
      nnsf::NnsfOptions o = DefaultTranslationOptions();
      o.rank = 8;
      o.max_iter = o.pooled_iter = o.encode_iter = 40;
      o.mode = mode;
      o.transfer = transfer;
      auto model = TrainStyleModel(lib, o);
      ASSERT_TRUE(model.ok()) << model.status();
      for (const SkeletonSequence& src : {lib[0], lib[7]}) {
        for (const std::string& target : model->characters) {
          auto out = Translate(*model, src, src.character, target);
          ASSERT_TRUE(out.ok()) << mode << "/" << transfer << ": " << out.status();
          const int t = *model->CharacterIndex(target);
          Eigen::MatrixXd rel = out->sequence.points;
          for (int j = kNumJoints - 1; j >= 0; --j) rel.middleCols(2 * j, 2) -= out->sequence.points.leftCols(2);
          const Eigen::VectorXd stretch = MaxBoneStretch(rel, model->proportions[t]);
          EXPECT_LE(stretch.maxCoeff(), 1 + 1e-9) << mode << "/" << transfer << " into " << target;
          EXPECT_LE(MaxBoneStretch(out->template_sequence.points, TemplateProportion()).maxCoeff(), 1 + 1e-9);
        }
      }
    }
  }
}

TEST(StyleModel, UnknownCharactersAreNotFound) {
  const auto lib = Library();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_TRUE(model.ok());
  auto out = Translate(*model, lib[0], "", "nobody");
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(out.status().message().find("nobody"), std::string::npos);
  auto enc = Encode(*model, lib[0], "ghost");
  EXPECT_EQ(enc.status().code(), absl::StatusCode::kNotFound);
}

TEST(StyleModel, EncodeGivesUnitRowsOfRankK) {
  const auto lib = Library();
  auto model = TrainStyleModel(lib, FastOptions());
  ASSERT_TRUE(model.ok());
  auto enc = Encode(*model, lib[3], lib[3].character);
  ASSERT_TRUE(enc.ok()) << enc.status();
  EXPECT_EQ(enc->codes.rows(), lib[3].num_frames());
  EXPECT_EQ(enc->codes.cols(), 12);
  for (Eigen::Index r = 0; r < enc->codes.rows(); ++r) {
    EXPECT_NEAR(enc->codes.row(r).norm(), 1.0, 1e-9);
  }
  EXPECT_GE(enc->codes.minCoeff(), 0.0);
}

}  // namespace
}  // namespace toonstyle::style
