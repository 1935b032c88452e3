// MeshFromMask on the four hand-drawn AnimatedDrawings characters in
// ../shared (read in place): the same checks as the synthetic masks, and a
// log line per character with #V, #F, min angle and time.
#include <chrono>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/deform/mesh.h"
#include "tests/support/shared_data.h"
#include "tests/unit/deform/mesh_checks.h"

namespace toonstyle::deform {
namespace {

using testing::Binary;
using testing::CheckMesh;
using testing::ExpectQuality;

// Auto spacing meets the vertex target within this fraction.
constexpr double kTargetTol = 0.10;

class RealCharacter : public ::testing::TestWithParam<std::string> {};

TEST_P(RealCharacter, MeshIsValidCoversTheMaskAndHasNoSlivers) {
  const std::string path = TOONSTYLE_SHARED_FILE(
      "data/animated_drawings/characters/" + GetParam() + "/mask.png");
  const cv::Mat mask = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(mask.empty()) << path;
  for (int target : {500, 1500, 3000}) {
    MeshOptions o;
    o.target_vertices = target;
    MeshSummary sum;
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<Mesh> mesh = MeshFromMask(mask, o, &sum);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    const std::string what = GetParam() + " target " + std::to_string(target);
    // The mesher's own foreground after specks: recompute from the mask the
    // same way (specks dropped are reported, and there are none here).
    const cv::Mat fg = Binary(mask);
    EXPECT_EQ(sum.dropped_pieces, 0) << what;
    const testing::MeshFacts facts = CheckMesh(*mesh, fg, sum.spacing, what);
    ExpectQuality(facts, fg, what);
    EXPECT_NEAR(mesh->V.rows(), target, kTargetTol * target) << what;
    std::printf(
        "[ mesh     ] %s %dx%d: s %.2f px, #V %d, #F %d, pieces %d, loops %zu, min angle %.1f deg, "
        "below 20 deg %.2f%%, min area %.3f s^2, area/pixels %.4f, %.1f ms\n",
        what.c_str(), mask.cols, mask.rows, sum.spacing, static_cast<int>(mesh->V.rows()),
        static_cast<int>(mesh->F.rows()), sum.num_pieces, mesh->boundary.size(),
        sum.min_angle_degrees, 100 * sum.fraction_below_20_degrees, sum.min_area_over_spacing2,
        facts.area / sum.mask_pixels, ms);
  }
}

INSTANTIATE_TEST_SUITE_P(Characters, RealCharacter,
                         ::testing::Values("char1", "char2", "char3", "char4"));

}  // namespace
}  // namespace toonstyle::deform
