#include "tests/unit/deform/mesh_checks.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace toonstyle::deform::testing {
namespace {

// Pixel centres are tested with this offset so that a centre lying exactly
// on a shared edge counts for one triangle only.
constexpr double kJitterX = 1.3e-4, kJitterY = 0.7e-4;

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Distance (px) from a point to the nearest foreground pixel centre, read
// from the distance transform of the background at the nearest pixel.
double DistanceToFg(const cv::Mat& dist_out, const Eigen::Vector2d& p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, dist_out.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, dist_out.rows - 1);
  const double outside = std::max({-p.x(), -p.y(), p.x() - (dist_out.cols - 1.0),
                                   p.y() - (dist_out.rows - 1.0), 0.0});
  return dist_out.at<float>(y, x) + outside;
}

}  // namespace

double OutsideTolerance(double spacing) { return 0.36 * spacing + 1.0; }

cv::Mat Binary(const cv::Mat& mask) { return (mask > 0) / 255; }

MeshFacts CheckMesh(const Mesh& mesh, const cv::Mat& fg, double s, const std::string& what) {
  MeshFacts facts;
  const int nv = static_cast<int>(mesh.V.rows()), nf = static_cast<int>(mesh.F.rows());
  EXPECT_EQ(mesh.V.cols(), 2) << what;
  EXPECT_EQ(mesh.F.cols(), 3) << what;
  EXPECT_EQ(mesh.piece.size(), nf) << what;
  if (nf == 0 || mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= nv || mesh.piece.size() != nf) {
    ADD_FAILURE() << what << ": bad indices";
    return facts;
  }
  cv::Mat dist_out;
  cv::distanceTransform(1 - fg, dist_out, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const double tol = OutsideTolerance(s);

  std::map<std::pair<int, int>, int> directed;  // edge -> count
  std::vector<char> used(nv, 0);
  int outside_points = 0;
  double min_area = 1e300;
  int below = 0;
  for (int f = 0; f < nf; ++f) {
    Eigen::Vector2d p[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = mesh.V.row(mesh.F(f, k)).transpose();
      used[mesh.F(f, k)] = 1;
      ++directed[{mesh.F(f, k), mesh.F(f, (k + 1) % 3)}];
    }
    const double a = 0.5 * Cross(p[1] - p[0], p[2] - p[0]);
    EXPECT_GT(a, 0) << what << ": triangle " << f << " not positively oriented";
    facts.area += a;
    min_area = std::min(min_area, a);
    double smallest = 180;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
      smallest = std::min(smallest, std::atan2(std::abs(Cross(u, v)), u.dot(v)) * 180 / M_PI);
      outside_points += DistanceToFg(dist_out, (p[k] + p[(k + 1) % 3]) / 2) > tol;
    }
    outside_points += DistanceToFg(dist_out, (p[0] + p[1] + p[2]) / 3) > tol;
    facts.min_angle = std::min(facts.min_angle, smallest);
    below += smallest < 20;
  }
  EXPECT_EQ(outside_points, 0) << what << ": centroids / edge midpoints outside the mask";
  facts.fraction_below_20 = static_cast<double>(below) / nf;
  facts.min_area_over_s2 = min_area / (s * s);
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << what << ": unused vertices";

  // Manifold, consistently oriented; one-triangle edges == loop edges.
  std::set<std::pair<int, int>> open;
  for (const auto& [e, count] : directed) {
    EXPECT_EQ(count, 1) << what << ": directed edge " << e.first << "-" << e.second;
    if (!directed.count({e.second, e.first})) open.insert(e);
  }
  std::set<std::pair<int, int>> loop_edges;
  for (const auto& loop : mesh.boundary) {
    EXPECT_GE(loop.size(), 3u) << what;
    for (size_t k = 0; k < loop.size(); ++k) loop_edges.insert({loop[k], loop[(k + 1) % loop.size()]});
  }
  EXPECT_TRUE(open == loop_edges) << what << ": " << open.size() << " open edges vs "
                                  << loop_edges.size() << " loop edges";

  // Coverage raster: which triangle holds each pixel centre.
  cv::Mat cover(fg.size(), CV_32S, cv::Scalar(0));
  std::map<int, std::set<int>> piece_labels;
  cv::Mat labels;
  cv::connectedComponents(fg, labels, 4, CV_32S);
  for (int f = 0; f < nf; ++f) {
    Eigen::Vector2d p[3];
    for (int k = 0; k < 3; ++k) p[k] = mesh.V.row(mesh.F(f, k)).transpose();
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
    const int x1 = std::min(fg.cols - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
    const int y1 = std::min(fg.rows - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d q(x + kJitterX, y + kJitterY);
        if (Cross(p[1] - p[0], q - p[0]) < 0 || Cross(p[2] - p[1], q - p[1]) < 0 ||
            Cross(p[0] - p[2], q - p[2]) < 0) {
          continue;
        }
        facts.doubly_covered_pixels += cover.at<int>(y, x) > 0;
        cover.at<int>(y, x) += 1;
        if (fg.at<uchar>(y, x)) piece_labels[mesh.piece(f)].insert(labels.at<int>(y, x));
        facts.far_background_covered += !fg.at<uchar>(y, x) && dist_out.at<float>(y, x) > tol;
      }
    }
  }
  // Distance to the background, the outside of the image included.
  cv::Mat padded, dist_in;
  cv::copyMakeBorder(fg, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(padded, dist_in, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  dist_in = dist_in(cv::Rect(1, 1, fg.cols, fg.rows));
  for (int y = 0; y < fg.rows; ++y) {
    for (int x = 0; x < fg.cols; ++x) {
      facts.uncovered_deep_pixels += dist_in.at<float>(y, x) > s && cover.at<int>(y, x) == 0;
    }
  }
  // Pieces: one label per component, each component in one piece.
  std::set<int> pieces(mesh.piece.data(), mesh.piece.data() + nf);
  facts.pieces = static_cast<int>(pieces.size());
  EXPECT_EQ(*pieces.rbegin() + 1, facts.pieces) << what << ": piece labels not 0..n-1";
  std::set<int> seen_components;
  for (const auto& [piece, comps] : piece_labels) {
    EXPECT_EQ(comps.size(), 1u) << what << ": piece " << piece << " spans components";
    for (int c : comps) {
      EXPECT_TRUE(seen_components.insert(c).second) << what << ": component " << c << " split";
    }
  }
  EXPECT_EQ(facts.pieces, cv::connectedComponents(fg, labels, 4) - 1) << what;
  return facts;
}

void ExpectQuality(const MeshFacts& facts, const cv::Mat& fg, const std::string& what) {
  const double pixels = cv::countNonZero(fg);
  EXPECT_LE(facts.fraction_below_20, 0.01) << what;
  EXPECT_GE(facts.min_area_over_s2, 0.02) << what;
  EXPECT_NEAR(facts.area / pixels, 1.0, 0.03) << what << ": area " << facts.area << " vs "
                                              << pixels << " pixels";
  EXPECT_EQ(facts.uncovered_deep_pixels, 0) << what;
  EXPECT_EQ(facts.doubly_covered_pixels, 0) << what;
  EXPECT_EQ(facts.far_background_covered, 0) << what;
}

}  // namespace toonstyle::deform::testing
