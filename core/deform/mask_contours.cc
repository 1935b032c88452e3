#include "core/deform/mask_contours.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

namespace toonstyle::deform::internal {
namespace {

// Labels of `bin` (0/1) with areas; drops (sets to `fill`) components below
// min_area, skipping those touching the border when `keep_border`.
int DropSmallComponents(const cv::Mat& bin, int connectivity, int min_area, bool keep_border,
                        uchar fill, cv::Mat* target) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, connectivity,
                                                 CV_32S);
  std::vector<uchar> drop(n, 0);
  int dropped = 0;
  for (int c = 1; c < n; ++c) {
    const int x = stats.at<int>(c, cv::CC_STAT_LEFT), y = stats.at<int>(c, cv::CC_STAT_TOP);
    const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    const bool border = x == 0 || y == 0 || x + w == bin.cols || y + h == bin.rows;
    if (stats.at<int>(c, cv::CC_STAT_AREA) < min_area && !(keep_border && border)) {
      drop[c] = 1;
      ++dropped;
    }
  }
  if (dropped == 0) return 0;
  for (int y = 0; y < bin.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* t = target->ptr<uchar>(y);
    for (int x = 0; x < bin.cols; ++x) {
      if (drop[l[x]]) t[x] = fill;
    }
  }
  return dropped;
}

// Crossing ids: 2 * cell index for the horizontal edge right of padded pixel
// (i, j), + 1 for the vertical edge below it.
Eigen::Vector2d CrossingPoint(int64_t id, int stride) {
  const int64_t cell = id / 2;
  const double i = static_cast<double>(cell % stride), j = static_cast<double>(cell / stride);
  // Padded (i, j) is pixel (i - 1, j - 1).
  return id % 2 == 0 ? Eigen::Vector2d(i - 0.5, j - 1.0) : Eigen::Vector2d(i - 1.0, j - 0.5);
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

cv::Mat Foreground(const cv::Mat& mask) {
  cv::Mat fg;
  if (mask.channels() == 1) {
    fg = mask > 0;
  } else {
    std::vector<cv::Mat> ch;
    cv::split(mask, ch);
    double alpha_min = 255;
    if (ch.size() == 4) cv::minMaxLoc(ch[3], &alpha_min);
    if (ch.size() == 4 && alpha_min < 255) {
      fg = ch[3] > 0;
    } else {
      fg = (ch[0] > 0) | (ch[1] > 0) | (ch[2] > 0);
    }
  }
  return fg / 255;
}

void RemoveSpecks(int min_area, cv::Mat* fg, int* dropped_pieces, int* filled_holes) {
  *dropped_pieces = DropSmallComponents(*fg, 4, min_area, false, 0, fg);
  const cv::Mat background = 1 - *fg;
  *filled_holes = DropSmallComponents(background, 8, min_area, true, 1, fg);
}

std::vector<Loop> TraceLoops(const cv::Mat& fg) {
  cv::Mat pad;
  cv::copyMakeBorder(fg, pad, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  const int stride = pad.cols;
  std::unordered_map<int64_t, int64_t> next;
  std::vector<int64_t> starts;
  for (int j = 0; j + 1 < pad.rows; ++j) {
    const uchar* r0 = pad.ptr<uchar>(j);
    const uchar* r1 = pad.ptr<uchar>(j + 1);
    for (int i = 0; i + 1 < pad.cols; ++i) {
      // Corners in turn order TL, TR, BR, BL; edge m joins corner m and m+1.
      const int v[4] = {r0[i], r0[i + 1], r1[i + 1], r1[i]};
      const int sum = v[0] + v[1] + v[2] + v[3];
      if (sum == 0 || sum == 4) continue;
      const int64_t c = int64_t{j} * stride + i;
      const int64_t edge[4] = {2 * c, 2 * (c + 1) + 1, 2 * (c + stride), 2 * c + 1};
      const Eigen::Vector2d corner[4] = {{i - 1.0, j - 1.0}, {i + 0.0, j - 1.0},
                                         {i + 0.0, j + 0.0}, {i - 1.0, j + 0.0}};
      // Each run of foreground corners (in turn order) gets its own segment,
      // which keeps diagonal foreground pixels apart.
      for (int m = 0; m < 4; ++m) {
        if (!(v[m] == 0 && v[(m + 1) % 4] == 1)) continue;
        int e = (m + 1) % 4;
        while (v[(e + 1) % 4] == 1) e = (e + 1) % 4;
        int64_t from = edge[m], to = edge[e];
        const Eigen::Vector2d a = CrossingPoint(from, stride), b = CrossingPoint(to, stride);
        if (Cross(b - a, corner[(m + 1) % 4] - a) < 0) std::swap(from, to);
        next[from] = to;
        starts.push_back(from);
      }
    }
  }
  std::vector<Loop> loops;
  for (int64_t s : starts) {
    if (!next.count(s)) continue;
    Loop loop;
    for (int64_t id = s; next.count(id);) {
      loop.push_back(CrossingPoint(id, stride));
      const int64_t to = next[id];
      next.erase(id);
      id = to;
    }
    // Merge collinear runs (exact: coordinates are multiples of 1/2).
    Loop merged;
    const size_t n = loop.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& p = loop[(k + n - 1) % n];
      const Eigen::Vector2d& q = loop[(k + 1) % n];
      if (Cross(loop[k] - p, q - loop[k]) != 0) merged.push_back(loop[k]);
    }
    loops.push_back(std::move(merged));
  }
  return loops;
}

double Perimeter(const Loop& loop) {
  double length = 0;
  for (size_t k = 0; k < loop.size(); ++k) length += (loop[(k + 1) % loop.size()] - loop[k]).norm();
  return length;
}

IPoint Snap(const Eigen::Vector2d& p) {
  return {std::llround(p.x() * kCdtScale), std::llround(p.y() * kCdtScale)};
}

Eigen::Vector2d Unsnap(const IPoint& p) {
  return {static_cast<double>(p.x) / kCdtScale, static_cast<double>(p.y) / kCdtScale};
}

namespace {

// A loop as arc-length positions on its original polyline.
struct ArcLoop {
  const Loop* loop;
  std::vector<double> cum;   // cum[k]: arc length at vertex k; back() = perimeter
  std::vector<double> pos;   // chosen positions, increasing, in [0, perimeter)
  std::vector<IPoint> snapped;

  IPoint At(double t) const {
    const size_t m = loop->size();
    size_t k = std::upper_bound(cum.begin(), cum.end(), t) - cum.begin() - 1;
    k = std::min(k, m - 1);
    const double len = cum[k + 1] - cum[k];
    const double f = len > 0 ? (t - cum[k]) / len : 0;
    return Snap((1 - f) * (*loop)[k] + f * (*loop)[(k + 1) % m]);
  }
  void Resnap() {
    snapped.clear();
    for (double t : pos) snapped.push_back(At(t));
  }
  // Inserts the original vertex nearest the middle of chord k; false if the
  // chord lies within one original edge (then it cannot be split usefully).
  bool Split(size_t k) {
    const double lo = pos[k], hi = k + 1 < pos.size() ? pos[k + 1] : cum.back();
    const double mid = (lo + hi) / 2;
    const IPoint a = snapped[k], b = snapped[(k + 1) % snapped.size()];
    int best = -1;
    for (size_t v = 1; v + 1 < cum.size(); ++v) {  // vertex 0 is at position 0
      if (cum[v] <= lo || cum[v] >= hi) continue;
      const IPoint p = Snap((*loop)[v]);
      if (p == a || p == b) continue;
      if (best < 0 || std::abs(cum[v] - mid) < std::abs(cum[best] - mid)) best = static_cast<int>(v);
    }
    if (best < 0) return false;
    pos.insert(pos.begin() + static_cast<std::ptrdiff_t>(k) + 1, cum[best]);
    return true;
  }
};

struct Chord {
  int loop;
  int index;
  IPoint a, b;
};

// Closed chords that touch or cross; chords of one loop sharing an end
// only count when they overlap (fold back onto each other).
bool ChordsClash(const Chord& c, const Chord& d) {
  const bool shared = c.a == d.a || c.a == d.b || c.b == d.a || c.b == d.b;
  if (!shared) return SegmentsIntersect(c.a, c.b, d.a, d.b);
  if ((c.a == d.a && c.b == d.b) || (c.a == d.b && c.b == d.a)) return true;
  const IPoint x = (c.a == d.a || c.a == d.b) ? c.a : c.b;
  const IPoint p = x == c.a ? c.b : c.a;
  const IPoint q = x == d.a ? d.b : d.a;
  return Orient(x, p, q) == 0 && (p.x - x.x) * (q.x - x.x) + (p.y - x.y) * (q.y - x.y) > 0;
}

}  // namespace

std::vector<std::vector<IPoint>> ResampleLoops(const std::vector<Loop>& loops, double spacing) {
  std::vector<ArcLoop> arcs(loops.size());
  for (size_t l = 0; l < loops.size(); ++l) {
    ArcLoop& a = arcs[l];
    a.loop = &loops[l];
    a.cum = {0};
    for (size_t k = 0; k < loops[l].size(); ++k) {
      a.cum.push_back(a.cum.back() + (loops[l][(k + 1) % loops[l].size()] - loops[l][k]).norm());
    }
    const int n = std::max(3, static_cast<int>(std::lround(a.cum.back() / spacing)));
    for (int k = 0; k < n; ++k) a.pos.push_back(a.cum.back() * k / n);
    a.Resnap();
  }
  const double cell = spacing * kCdtScale;
  for (;;) {
    // Bucket chords by the grid cells their boxes cover; test within cells.
    std::vector<Chord> chords;
    for (size_t l = 0; l < arcs.size(); ++l) {
      const auto& s = arcs[l].snapped;
      for (size_t k = 0; k < s.size(); ++k) {
        chords.push_back({static_cast<int>(l), static_cast<int>(k), s[k], s[(k + 1) % s.size()]});
      }
    }
    std::unordered_map<int64_t, std::vector<int>> buckets;
    for (size_t c = 0; c < chords.size(); ++c) {
      const Chord& ch = chords[c];
      const int64_t x0 = static_cast<int64_t>(std::floor(std::min(ch.a.x, ch.b.x) / cell));
      const int64_t x1 = static_cast<int64_t>(std::floor(std::max(ch.a.x, ch.b.x) / cell));
      const int64_t y0 = static_cast<int64_t>(std::floor(std::min(ch.a.y, ch.b.y) / cell));
      const int64_t y1 = static_cast<int64_t>(std::floor(std::max(ch.a.y, ch.b.y) / cell));
      for (int64_t y = y0; y <= y1; ++y) {
        for (int64_t x = x0; x <= x1; ++x) buckets[(y << 32) ^ (x & 0xffffffff)].push_back(static_cast<int>(c));
      }
    }
    std::vector<std::vector<char>> split(arcs.size());
    for (size_t l = 0; l < arcs.size(); ++l) split[l].assign(arcs[l].pos.size(), 0);
    bool any = false;
    for (const auto& [key, ids] : buckets) {
      for (size_t i = 0; i < ids.size(); ++i) {
        for (size_t j = i + 1; j < ids.size(); ++j) {
          const Chord& c = chords[ids[i]];
          const Chord& d = chords[ids[j]];
          if (!ChordsClash(c, d)) continue;
          split[c.loop][c.index] = split[d.loop][d.index] = 1;
          any = true;
        }
      }
    }
    if (!any) break;
    bool progressed = false;
    for (size_t l = 0; l < arcs.size(); ++l) {
      bool changed = false;
      for (size_t k = arcs[l].pos.size(); k-- > 0;) {  // back to front: indices stay valid
        if (split[l][k] && arcs[l].Split(k)) changed = true;
      }
      if (changed) arcs[l].Resnap();
      progressed |= changed;
    }
    if (!progressed) break;  // only sub-edges of the original polygons left: they cannot clash
  }
  std::vector<std::vector<IPoint>> out;
  for (auto& a : arcs) out.push_back(std::move(a.snapped));
  return out;
}

}  // namespace toonstyle::deform::internal
