// AnimatedDrawings char_cfg.yaml: the four shared characters import, and
// malformed configs are rejected naming the line or the joint.
#include "core/io/char_cfg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tests/support/shared_data.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

TEST(CharCfg, SharedCharactersImportWithPlausibleAnatomy) {
  for (int c = 1; c <= 4; ++c) {
    const std::string file = TOONSTYLE_SHARED_FILE(
        "data/animated_drawings/characters/char" + std::to_string(c) +
        "/char_cfg.yaml");
    absl::StatusOr<CharCfg> cfg = ReadCharCfgFile(file);
    ASSERT_TRUE(cfg.ok()) << cfg.status();
    EXPECT_EQ(cfg->joints.size(), 16u) << file;
    EXPECT_GT(cfg->width, 0);
    absl::StatusOr<CharCfgImport> im = CharCfgToSequence(*cfg, "char");
    ASSERT_TRUE(im.ok()) << im.status();
    const SkeletonSequence& s = im->sequence;
    ASSERT_EQ(s.num_frames(), 1);
    EXPECT_FALSE(s.points.hasNaN());
    EXPECT_EQ(s.space, CoordinateSpace::kImage);
    EXPECT_EQ(s.image_width, cfg->width);
    auto y = [&](Joint j) { return s.at(0, Index(j)).y(); };
    // Image y points down: the head is above (smaller y) the pelvis.
    EXPECT_LT(y(Joint::kHead), y(Joint::kNeck)) << file;
    EXPECT_LT(y(Joint::kNeck), y(Joint::kThorax)) << file;
    EXPECT_LT(y(Joint::kThorax), y(Joint::kSpine)) << file;
    EXPECT_LT(y(Joint::kSpine), y(Joint::kPelvis)) << file;
    EXPECT_LT(y(Joint::kPelvis), y(Joint::kLAnkle)) << file;
    EXPECT_EQ(im->mapping.at("thorax"), "torso");
    EXPECT_EQ(im->warnings.size(), 2u);  // neck and spine derived
  }
}

constexpr char kGood[] =
    "width: 10\nheight: 20\nskeleton:\n"
    "- {name: root, loc: [1, 2], parent: null}\n"
    "- {name: hip, loc: [1, 2], parent: root}\n";

TEST(CharCfg, MalformedConfigsAreRejected) {
  ASSERT_TRUE(ParseCharCfg(kGood, "c.yaml").ok());
  struct Case { std::string text, message; };
  const Case cases[] = {
      {"width: 10\nheight: [20\nskeleton: []\n", "c.yaml:"},
      {"height: 20\nskeleton: []\n", "missing field 'width'"},
      {"width: 10\nheight: 20\n", "missing field 'skeleton'"},
      {"width: ten\nheight: 20\nskeleton: []\n", "'width' is not a positive"},
      {std::string(kGood) + "- {name: hip, loc: [3, 4], parent: root}\n",
       "c.yaml:6: skeleton[2] ('hip'): duplicate joint name"},
      {std::string(kGood) + "- {name: knee, loc: [3, 4], parent: thigh}\n",
       "joint 'knee': unknown parent 'thigh'"},
      {std::string(kGood) + "- {name: knee, loc: [3], parent: hip}\n",
       "'loc' is not [x, y]"},
      {std::string(kGood) + "- {name: knee, loc: [3, x], parent: hip}\n",
       "'loc' is not two finite numbers"},
      {std::string(kGood) + "- {loc: [3, 4], parent: hip}\n",
       "skeleton[2]: missing field 'name'"},
      {std::string(kGood) + "- {name: knee, loc: [3, 4]}\n",
       "missing field 'parent'"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<CharCfg> cfg = ParseCharCfg(c.text, "c.yaml");
    ASSERT_FALSE(cfg.ok()) << c.text;
    EXPECT_THAT(std::string(cfg.status().message()), HasSubstr(c.message))
        << c.text;
  }
  absl::StatusOr<CharCfg> syntax =
      ParseCharCfg("width: 10\nheight: [20\nskeleton: []\n", "c.yaml");
  EXPECT_THAT(std::string(syntax.status().message()),
              HasSubstr("YAML syntax error"));
}

TEST(CharCfg, MissingLimbJointIsAnError) {
  absl::StatusOr<CharCfg> cfg = ParseCharCfg(kGood, "c.yaml");
  ASSERT_TRUE(cfg.ok());
  absl::StatusOr<CharCfgImport> im = CharCfgToSequence(*cfg);
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()), HasSubstr("no joint 'torso'"));
}

}  // namespace
}  // namespace toonstyle::io
