// Tests of MeshFromMask (core/deform/mesh.h) on masks the test draws: a
// disc, a ring, two blobs, a C with a narrow slit, four squares touching only
// at corners, specks, colour masks, seeded random masks and bad inputs.
#include "core/deform/mesh.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/unit/deform/mesh_checks.h"

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;
using testing::Binary;
using testing::CheckMesh;
using testing::ExpectQuality;
using testing::MeshFacts;

// Auto spacing meets the vertex target within this fraction.
constexpr double kTargetTol = 0.10;

cv::Mat Disc() {
  cv::Mat m(240, 240, CV_8UC1, cv::Scalar(0));
  cv::circle(m, {120, 120}, 90, 255, cv::FILLED);
  return m;
}

cv::Mat Ring() {
  cv::Mat m = Disc();
  cv::circle(m, {120, 120}, 40, 0, cv::FILLED);
  return m;
}

cv::Mat TwoBlobs() {
  cv::Mat m(200, 320, CV_8UC1, cv::Scalar(0));
  cv::ellipse(m, {90, 100}, {60, 80}, 20, 0, 360, 255, cv::FILLED);
  cv::circle(m, {250, 90}, 45, 255, cv::FILLED);
  return m;
}

// A thick C whose opening is a slit 3 px wide and 70 px deep.
cv::Mat CShape() {
  cv::Mat m(260, 260, CV_8UC1, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(30, 30, 200, 200), 255, cv::FILLED);
  cv::rectangle(m, cv::Rect(90, 90, 80, 80), 0, cv::FILLED);
  cv::rectangle(m, cv::Rect(170, 129, 60, 3), 0, cv::FILLED);
  return m;
}

// Four 50 px squares of a 3 x 3 checkerboard, cells (0,0), (1,1), (2,0) and
// (2,2): the middle one touches each other one at a single pixel corner.
cv::Mat Checker() {
  cv::Mat m(190, 190, CV_8UC1, cv::Scalar(0));
  for (const auto& [c, r] : {std::pair{0, 0}, {1, 1}, {2, 0}, {2, 2}}) {
    cv::rectangle(m, cv::Rect(20 + 50 * c, 20 + 50 * r, 50, 50), 255, cv::FILLED);
  }
  return m;
}

struct Case {
  std::string name;
  cv::Mat mask;
  int pieces;
  int holes;
};

std::vector<Case> Cases() {
  return {{"disc", Disc(), 1, 0},        {"ring", Ring(), 1, 1},
          {"two blobs", TwoBlobs(), 2, 0}, {"C shape", CShape(), 1, 0},
          {"checker", Checker(), 4, 0}};
}

int SignedLoops(const Mesh& mesh, int sign) {
  int n = 0;
  for (const auto& loop : mesh.boundary) {
    double a = 0;
    for (size_t k = 0; k < loop.size(); ++k) {
      const Eigen::Vector2d p = mesh.V.row(loop[k]), q = mesh.V.row(loop[(k + 1) % loop.size()]);
      a += p.x() * q.y() - p.y() * q.x();
    }
    n += (a > 0) == (sign > 0);
  }
  return n;
}

TEST(MeshFromMask, SyntheticMasksGiveValidQualityMeshes) {
  for (const Case& c : Cases()) {
    for (int target : {300, 1500, 4000}) {
      MeshOptions o;
      o.target_vertices = target;
      MeshSummary sum;
      absl::StatusOr<Mesh> mesh = MeshFromMask(c.mask, o, &sum);
      ASSERT_TRUE(mesh.ok()) << c.name << ": " << mesh.status();
      const std::string what = c.name + " target " + std::to_string(target);
      const cv::Mat fg = Binary(c.mask);
      const MeshFacts facts = CheckMesh(*mesh, fg, sum.spacing, what);
      ExpectQuality(facts, fg, what);
      EXPECT_EQ(facts.pieces, c.pieces) << what;
      EXPECT_EQ(sum.num_pieces, c.pieces) << what;
      EXPECT_EQ(SignedLoops(*mesh, +1), c.pieces) << what << ": outer loops";
      EXPECT_EQ(SignedLoops(*mesh, -1), c.holes) << what << ": hole loops";
      EXPECT_NEAR(mesh->V.rows(), target, kTargetTol * target) << what;
      EXPECT_NEAR(sum.mesh_area, facts.area, 1e-6 * facts.area) << what;
      EXPECT_EQ(sum.dropped_pieces, 0) << what;
      std::printf("[ mesh     ] %s: s %.2f px, #V %d, #F %d, min angle %.1f deg, below 20 deg %.2f%%, "
                  "min area %.3f s^2, area/pixels %.4f\n",
                  what.c_str(), sum.spacing, static_cast<int>(mesh->V.rows()),
                  static_cast<int>(mesh->F.rows()), facts.min_angle, 100 * facts.fraction_below_20,
                  facts.min_area_over_s2, facts.area / cv::countNonZero(fg));
    }
  }
}

TEST(MeshFromMask, HoleAndSlitStayUncovered) {
  MeshOptions o;
  o.spacing = 8;
  absl::StatusOr<Mesh> ring = MeshFromMask(Ring(), o);
  ASSERT_TRUE(ring.ok()) << ring.status();
  absl::StatusOr<Mesh> c = MeshFromMask(CShape(), o);
  ASSERT_TRUE(c.ok()) << c.status();
  auto covers = [](const Mesh& m, Eigen::Vector2d q) {
    for (int f = 0; f < m.F.rows(); ++f) {
      bool in = true;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d a = m.V.row(m.F(f, k)), b = m.V.row(m.F(f, (k + 1) % 3));
        in &= (b - a).x() * (q - a).y() - (b - a).y() * (q - a).x() >= 0;
      }
      if (in) return true;
    }
    return false;
  };
  EXPECT_FALSE(covers(*ring, {120, 120}));  // hole centre
  EXPECT_FALSE(covers(*ring, {120, 82}));   // 2 px inside the hole's edge
  EXPECT_TRUE(covers(*ring, {120, 50}));    // the ring itself
  for (double x = 172; x < 228; x += 4) {   // along the slit
    EXPECT_FALSE(covers(*c, {x, 130})) << x;
  }
  EXPECT_TRUE(covers(*c, {200, 120}));
  EXPECT_TRUE(covers(*c, {200, 140}));
}

TEST(MeshFromMask, ExplicitSpacingIsUsed) {
  MeshOptions o;
  o.spacing = 6;
  MeshSummary sum;
  absl::StatusOr<Mesh> mesh = MeshFromMask(Disc(), o, &sum);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(sum.spacing, 6);
  // Contour edges about one spacing long.
  for (size_t k = 0; k < mesh->boundary[0].size(); ++k) {
    const auto& l = mesh->boundary[0];
    const double len = (mesh->V.row(l[k]) - mesh->V.row(l[(k + 1) % l.size()])).norm();
    EXPECT_NEAR(len, 6, 1.0) << k;
  }
}

TEST(MeshFromMask, SpecksAreDroppedAndCounted) {
  cv::Mat m = Disc();
  cv::rectangle(m, cv::Rect(5, 5, 3, 3), 255, cv::FILLED);      // 9 px speck
  cv::rectangle(m, cv::Rect(230, 5, 2, 5), 255, cv::FILLED);    // 10 px speck
  cv::rectangle(m, cv::Rect(120, 120, 2, 2), 0, cv::FILLED);    // 4 px hole
  cv::rectangle(m, cv::Rect(5, 220, 5, 5), 255, cv::FILLED);    // 25 px: a piece
  MeshSummary sum;
  absl::StatusOr<Mesh> mesh = MeshFromMask(m, MeshOptions{}, &sum);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(sum.dropped_pieces, 2);
  EXPECT_EQ(sum.filled_holes, 1);
  EXPECT_EQ(sum.num_pieces, 2);
  EXPECT_EQ(mesh->boundary.size(), 2u);
  EXPECT_EQ(sum.mask_pixels, cv::countNonZero(Disc()) + 25);
}

TEST(MeshFromMask, TinyAndThinPiecesAreNotLost) {
  cv::Mat m(60, 80, CV_8UC1, cv::Scalar(0));
  m.at<uchar>(5, 5) = 255;                                   // one pixel
  cv::line(m, {10, 40}, {70, 52}, 255, 1, cv::LINE_4);        // a 1 px slanted stroke
  cv::rectangle(m, cv::Rect(40, 5, 2, 2), 255, cv::FILLED);   // 2 x 2
  cv::rectangle(m, cv::Rect(0, 0, 80, 60), 255, 1);           // frame along the border
  MeshOptions o;
  o.min_piece_area = 1;
  MeshSummary sum;
  absl::StatusOr<Mesh> mesh = MeshFromMask(m, o, &sum);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const MeshFacts f = CheckMesh(*mesh, Binary(m), sum.spacing, "tiny pieces");
  EXPECT_EQ(f.pieces, 4);
  EXPECT_EQ(f.doubly_covered_pixels, 0);
  EXPECT_NEAR(f.area / cv::countNonZero(m), 1.0, 0.35);  // thin strokes lose their corners
}

TEST(MeshFromMask, ColourMasksFollowTheDocumentedRule) {
  const cv::Mat grey = TwoBlobs();
  absl::StatusOr<Mesh> ref = MeshFromMask(grey, MeshOptions{});
  ASSERT_TRUE(ref.ok());
  cv::Mat bgr, bgra, cutout;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);  // opaque alpha: colour decides
  bgra.copyTo(cutout);
  for (int y = 0; y < cutout.rows; ++y) {          // cut-out: alpha decides, colour black
    for (int x = 0; x < cutout.cols; ++x) cutout.at<cv::Vec4b>(y, x) = {0, 0, 0, grey.at<uchar>(y, x)};
  }
  for (const cv::Mat& m : {bgr, bgra, cutout}) {
    absl::StatusOr<Mesh> mesh = MeshFromMask(m, MeshOptions{});
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(mesh->V, ref->V);
    EXPECT_EQ(mesh->F, ref->F);
  }
}

TEST(MeshFromMask, SeededRandomMasksAlwaysGiveValidMeshes) {
  for (int trial = 0; trial < 40; ++trial) {
    std::mt19937 rng(700 + trial);
    std::uniform_int_distribution<int> pos(0, 199), rad(2, 40), thick(1, 6);
    cv::Mat m(200, 200, CV_8UC1, cv::Scalar(0));
    for (int k = 0; k < 12; ++k) {
      const int kind = static_cast<int>(rng() % 4);
      const cv::Point p(pos(rng), pos(rng)), q(pos(rng), pos(rng));
      const uchar colour = k % 4 == 3 ? 0 : 255;  // some strokes cut holes
      if (kind == 0) cv::circle(m, p, rad(rng), colour, cv::FILLED);
      if (kind == 1) cv::line(m, p, q, colour, thick(rng));
      if (kind == 2) cv::ellipse(m, p, {rad(rng), rad(rng)}, rng() % 180, 0, 360, colour, cv::FILLED);
      if (kind == 3) cv::rectangle(m, cv::Rect(p, q), colour, cv::FILLED);
    }
    MeshOptions o;
    o.target_vertices = 200 + 100 * (trial % 10);
    MeshSummary sum;
    absl::StatusOr<Mesh> mesh = MeshFromMask(m, o, &sum);
    if (!mesh.ok()) {
      EXPECT_THAT(std::string(mesh.status().message()), HasSubstr("no")) << trial;
      continue;
    }
    cv::Mat fg = Binary(m);
    // The same specks the mesher drops, so pieces compare one to one.
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 4);
    for (int c = 1; c < n; ++c) {
      if (stats.at<int>(c, cv::CC_STAT_AREA) < o.min_piece_area) fg.setTo(0, labels == c);
    }
    const MeshFacts f = CheckMesh(*mesh, fg, sum.spacing, "trial " + std::to_string(trial));
    EXPECT_EQ(f.doubly_covered_pixels, 0) << trial;
    EXPECT_EQ(f.far_background_covered, 0) << trial;
    EXPECT_EQ(f.uncovered_deep_pixels, 0) << trial;
    EXPECT_NEAR(f.area / sum.mask_pixels, 1.0, 0.05) << trial;
  }
}

void ExpectInvalid(const absl::Status& s, const std::string& part) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(part)) << s;
}

TEST(MeshFromMask, BadInputsAreRefusedWithClearErrors) {
  const MeshOptions o;
  ExpectInvalid(MeshFromMask(cv::Mat(), o).status(), "mask is empty");
  ExpectInvalid(MeshFromMask(cv::Mat(50, 50, CV_8UC1, cv::Scalar(0)), o).status(),
                "mask has no foreground pixels");
  ExpectInvalid(MeshFromMask(cv::Mat(50, 50, CV_32FC1, cv::Scalar(1)), o).status(),
                "mask type CV_32FC1 is not supported");
  ExpectInvalid(MeshFromMask(cv::Mat(50, 50, CV_16UC1, cv::Scalar(1)), o).status(), "CV_16UC1");
  ExpectInvalid(MeshFromMask(cv::Mat(kMaxMaskSide + 1, 2, CV_8UC1, cv::Scalar(255)), o).status(),
                "at most 16384 a side");
  cv::Mat specks(60, 60, CV_8UC1, cv::Scalar(0));
  cv::rectangle(specks, cv::Rect(10, 10, 3, 3), 255, cv::FILLED);
  ExpectInvalid(MeshFromMask(specks, o).status(), "no piece of at least min_piece_area 16");

  MeshOptions fine;
  fine.spacing = 1;
  ExpectInvalid(MeshFromMask(cv::Mat(2000, 2000, CV_8UC1, cv::Scalar(255)), fine).status(),
                "more than max_vertices 200000");

  auto invalid = [](auto edit, const std::string& part) {
    MeshOptions bad;
    edit(bad);
    std::string error;
    EXPECT_FALSE(bad.IsValid(&error));
    EXPECT_THAT(error, HasSubstr(part));
    ExpectInvalid(MeshFromMask(Disc(), bad).status(), "MeshOptions: " + part);
  };
  invalid([](MeshOptions& b) { b.spacing = -2; }, "spacing -2");
  invalid([](MeshOptions& b) { b.spacing = 0.5; }, "spacing 0.5");
  invalid([](MeshOptions& b) { b.spacing = std::nan(""); }, "spacing nan");
  invalid([](MeshOptions& b) { b.target_vertices = 0; }, "target_vertices 0");
  invalid([](MeshOptions& b) { b.target_vertices = 300000; }, "target_vertices 300000");
  invalid([](MeshOptions& b) { b.min_piece_area = 0; }, "min_piece_area 0");
  invalid([](MeshOptions& b) { b.boundary_margin = 2; }, "boundary_margin 2");
  std::string error;
  EXPECT_TRUE(MeshOptions{}.IsValid(&error)) << error;
}

}  // namespace
}  // namespace toonstyle::deform
