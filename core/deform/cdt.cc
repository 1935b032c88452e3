#include "core/deform/cdt.h"

#include <algorithm>
#include <deque>
#include <utility>

#include "absl/strings/str_format.h"

namespace toonstyle::deform::internal {
namespace {

__extension__ typedef __int128 int128;  // exact in-circle determinant

// > 0 when d lies inside the circle through the counter-clockwise a, b, c.
int InCircle(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  const int64_t adx = a.x - d.x, ady = a.y - d.y;
  const int64_t bdx = b.x - d.x, bdy = b.y - d.y;
  const int64_t cdx = c.x - d.x, cdy = c.y - d.y;
  const int128 alift = int128{adx} * adx + int128{ady} * ady;
  const int128 blift = int128{bdx} * bdx + int128{bdy} * bdy;
  const int128 clift = int128{cdx} * cdx + int128{cdy} * cdy;
  const int128 det = alift * (int128{bdx} * cdy - int128{cdx} * bdy) +
                     blift * (int128{cdx} * ady - int128{adx} * cdy) +
                     clift * (int128{adx} * bdy - int128{bdx} * ady);
  return det > 0 ? 1 : (det < 0 ? -1 : 0);
}

int Sign(int64_t v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

// c on the closed segment ab, given that a, b, c are collinear.
bool Between(const IPoint& a, const IPoint& b, const IPoint& c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) &&
         std::min(a.y, b.y) <= c.y && c.y <= std::max(a.y, b.y);
}

}  // namespace

int64_t Orient(const IPoint& a, const IPoint& b, const IPoint& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

bool SegmentsIntersect(const IPoint& p, const IPoint& q, const IPoint& r, const IPoint& s) {
  const int d1 = Sign(Orient(r, s, p)), d2 = Sign(Orient(r, s, q));
  const int d3 = Sign(Orient(p, q, r)), d4 = Sign(Orient(p, q, s));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && Between(r, s, p)) || (d2 == 0 && Between(r, s, q)) ||
         (d3 == 0 && Between(p, q, r)) || (d4 == 0 && Between(p, q, s));
}

Cdt::Cdt(int64_t min_x, int64_t min_y, int64_t max_x, int64_t max_y) {
  // An enclosing triangle far enough out that it never matters which of its
  // corners the hull triangles use: they are all outside and dropped.
  const int64_t d = std::max(max_x - min_x, max_y - min_y) + 1;
  const int64_t cx = min_x + (max_x - min_x) / 2, cy = min_y + (max_y - min_y) / 2;
  points_ = {{cx - 20 * d, cy - d}, {cx + 20 * d, cy - d}, {cx, cy + 20 * d}};
  tris_.push_back({{0, 1, 2}, {-1, -1, -1}, {}});
  vertex_tri_ = {0, 0, 0};
}

int Cdt::Slot(int t, int vertex) const {
  const auto& v = tris_[t].v;
  return v[0] == vertex ? 0 : (v[1] == vertex ? 1 : 2);
}

bool Cdt::FindEdge(int a, int b, int* t, int* k) const {
  // Turn around a: from triangle (a, l, r) the next one counter-clockwise is
  // across edge (r, a), the slot opposite l; clockwise across (a, l). Only
  // the enclosing triangle's corners have open stars, so both ways are tried.
  const int start = vertex_tri_[a];
  for (int dir = 1; dir <= 2; ++dir) {
    int cur = start;
    do {
      const int i = Slot(cur, a);
      if (tris_[cur].v[(i + 1) % 3] == b) {
        *t = cur;
        *k = (i + 2) % 3;
        return true;
      }
      cur = tris_[cur].n[(i + dir) % 3];
    } while (cur != start && cur >= 0);
    if (cur == start) break;
  }
  return false;
}

void Cdt::MarkFixed(int t, int k) {
  tris_[t].fixed[k] = true;
  const int u = tris_[t].n[k];
  if (u < 0) return;
  for (int j = 0; j < 3; ++j) {
    if (tris_[u].n[j] == t) tris_[u].fixed[j] = true;
  }
}

void Cdt::Set(int t, std::array<int, 3> v, std::array<int, 3> n, std::array<bool, 3> fixed) {
  tris_[t] = {v, n, fixed};
  for (int x : v) vertex_tri_[x] = t;
}

void Cdt::Relink(int neighbour, int old_t, int new_t) {
  if (neighbour < 0) return;
  for (int& x : tris_[neighbour].n) {
    if (x == old_t) {
      x = new_t;
      return;
    }
  }
}

int Cdt::Locate(const IPoint& p, int* on_edge, int* vertex) {
  int t = last_;
  for (;;) {
    rng_ = rng_ * 1664525u + 1013904223u;
    const int first = static_cast<int>(rng_ >> 30) % 3;
    bool moved = false;
    for (int j = 0; j < 3 && !moved; ++j) {
      const int k = (first + j) % 3;
      const auto& v = tris_[t].v;
      if (Orient(P(v[(k + 1) % 3]), P(v[(k + 2) % 3]), p) < 0) {
        t = tris_[t].n[k];
        moved = true;
      }
    }
    if (!moved) break;
  }
  *on_edge = -1;
  *vertex = -1;
  const auto& v = tris_[t].v;
  for (int k = 0; k < 3; ++k) {
    if (P(v[k]) == p) *vertex = v[k];
    if (Orient(P(v[(k + 1) % 3]), P(v[(k + 2) % 3]), p) == 0) *on_edge = k;
  }
  last_ = t;
  return t;
}

int Cdt::InsertPoint(const IPoint& p) {
  int on_edge = -1, vertex = -1;
  const int t = Locate(p, &on_edge, &vertex);
  if (vertex >= 0) return vertex - 3;
  const int index = static_cast<int>(points_.size());
  points_.push_back(p);
  vertex_tri_.push_back(t);
  if (on_edge >= 0) {
    SplitEdge(t, on_edge, index);
  } else {
    SplitTriangle(t, index);
  }
  return index - 3;
}

void Cdt::SplitTriangle(int t, int p) {
  const Triangle old = tris_[t];
  const int a = old.v[0], b = old.v[1], c = old.v[2];
  const int t1 = static_cast<int>(tris_.size()), t2 = t1 + 1;
  tris_.resize(tris_.size() + 2);
  Set(t, {a, b, p}, {t1, t2, old.n[2]}, {false, false, old.fixed[2]});
  Set(t1, {b, c, p}, {t2, t, old.n[0]}, {false, false, old.fixed[0]});
  Set(t2, {c, a, p}, {t, t1, old.n[1]}, {false, false, old.fixed[1]});
  Relink(old.n[0], t, t1);
  Relink(old.n[1], t, t2);
  Legalize(t, 2);
  Legalize(t1, 2);
  Legalize(t2, 2);
}

void Cdt::SplitEdge(int t, int k, int p) {
  // t = (c, a, b) with p on ab; u = (d, b, a) across it.
  const Triangle tt = tris_[t];
  const int c = tt.v[k], a = tt.v[(k + 1) % 3], b = tt.v[(k + 2) % 3];
  const int n_bc = tt.n[(k + 1) % 3], n_ca = tt.n[(k + 2) % 3];
  const bool f_bc = tt.fixed[(k + 1) % 3], f_ca = tt.fixed[(k + 2) % 3], f_ab = tt.fixed[k];
  const int u = tt.n[k];
  const Triangle tu = tris_[u];
  int j = 0;
  while (tu.n[j] != t) ++j;
  const int d = tu.v[j];
  const int n_ad = tu.n[(j + 1) % 3], n_db = tu.n[(j + 2) % 3];
  const bool f_ad = tu.fixed[(j + 1) % 3], f_db = tu.fixed[(j + 2) % 3];
  const int t2 = static_cast<int>(tris_.size()), u2 = t2 + 1;
  tris_.resize(tris_.size() + 2);
  Set(t, {c, a, p}, {u2, t2, n_ca}, {f_ab, false, f_ca});
  Set(t2, {c, p, b}, {u, n_bc, t}, {f_ab, f_bc, false});
  Set(u, {d, b, p}, {t2, u2, n_db}, {f_ab, false, f_db});
  Set(u2, {d, p, a}, {t, n_ad, u}, {f_ab, f_ad, false});
  Relink(n_bc, t, t2);
  Relink(n_ad, u, u2);
  Legalize(t, 2);
  Legalize(t2, 1);
  Legalize(u, 2);
  Legalize(u2, 1);
}

void Cdt::Flip(int t, int k) {
  const Triangle tt = tris_[t];
  const int u = tt.n[k];
  const Triangle tu = tris_[u];
  const int p = tt.v[k], a = tt.v[(k + 1) % 3], b = tt.v[(k + 2) % 3];
  int j = 0;
  while (tu.n[j] != t) ++j;
  const int q = tu.v[j];
  // t = (p, a, b), u = (q, b, a); outer edges and their neighbours:
  const int n_pa = tt.n[(k + 2) % 3], n_bp = tt.n[(k + 1) % 3];
  const int n_qb = tu.n[(j + 2) % 3], n_aq = tu.n[(j + 1) % 3];
  const bool f_pa = tt.fixed[(k + 2) % 3], f_bp = tt.fixed[(k + 1) % 3];
  const bool f_qb = tu.fixed[(j + 2) % 3], f_aq = tu.fixed[(j + 1) % 3];
  Set(t, {p, a, q}, {n_aq, u, n_pa}, {f_aq, false, f_pa});
  Set(u, {q, b, p}, {n_bp, t, n_qb}, {f_bp, false, f_qb});
  Relink(n_aq, u, t);
  Relink(n_bp, t, u);
}

bool Cdt::IsConvexQuad(int t, int k) const {
  const Triangle& tt = tris_[t];
  const int u = tt.n[k];
  int j = 0;
  while (tris_[u].n[j] != t) ++j;
  const IPoint& p = P(tt.v[k]);
  const IPoint& q = P(tris_[u].v[j]);
  return Orient(p, P(tt.v[(k + 1) % 3]), q) > 0 && Orient(q, P(tt.v[(k + 2) % 3]), p) > 0;
}

bool Cdt::NeedsFlip(int t, int k) const {
  const Triangle& tt = tris_[t];
  const int u = tt.n[k];
  if (u < 0 || tt.fixed[k]) return false;
  int j = 0;
  while (tris_[u].n[j] != t) ++j;
  return InCircle(P(tt.v[0]), P(tt.v[1]), P(tt.v[2]), P(tris_[u].v[j])) > 0;
}

void Cdt::Legalize(int t0, int k0) {
  // Each pending edge is named by the new point's triangle and the slot
  // opposite the new point; after a flip both outer edges become pending.
  std::vector<std::pair<int, int>> stack = {{t0, k0}};
  while (!stack.empty()) {
    const auto [t, k] = stack.back();
    stack.pop_back();
    if (!NeedsFlip(t, k)) continue;
    const int u = tris_[t].n[k];
    Flip(t, k);  // t = (p, a, q), u = (q, b, p)
    stack.push_back({t, 0});
    stack.push_back({u, 2});
  }
}

absl::Status Cdt::InsertConstraint(int a_user, int b_user) {
  const int a = a_user + 3, b = b_user + 3;
  if (a == b) return absl::OkStatus();
  int t = -1, k = -1;
  if (FindEdge(a, b, &t, &k)) {
    MarkFixed(t, k);
    return absl::OkStatus();
  }
  const IPoint& pa = P(a);
  const IPoint& pb = P(b);
  // Around a: the wedge (l, r) that the ray a -> b leaves through, or a
  // vertex on the segment, which splits it.
  std::deque<std::pair<int, int>> crossed;  // edges crossed by ab
  const int start = vertex_tri_[a];
  int cur = start;
  int first_t = -1;
  do {
    const int i = Slot(cur, a);
    const int l = tris_[cur].v[(i + 1) % 3], r = tris_[cur].v[(i + 2) % 3];
    const int64_t ol = Orient(pa, pb, P(l)), orr = Orient(pa, pb, P(r));
    for (int w : {l, r}) {
      const IPoint& pw = P(w);
      if (Orient(pa, pb, pw) == 0 && (pw.x - pa.x) * (pb.x - pa.x) + (pw.y - pa.y) * (pb.y - pa.y) > 0) {
        if (absl::Status s = InsertConstraint(a_user, w - 3); !s.ok()) return s;
        return InsertConstraint(w - 3, b_user);
      }
    }
    if (ol < 0 && orr > 0) {  // (a, l, r) counter-clockwise: l right of a -> b, r left
      first_t = cur;
      break;
    }
    cur = tris_[cur].n[(i + 1) % 3];
  } while (cur != start);
  if (first_t < 0) return absl::InternalError("constraint start not found");
  // Walk across the triangles the segment cuts, collecting the crossed edges.
  t = first_t;
  k = Slot(t, a);
  for (;;) {
    if (tris_[t].fixed[k]) {
      return absl::InternalError(absl::StrFormat("constraint %d-%d crosses another constraint",
                                                 a_user, b_user));
    }
    // Invariant: v[k+1] is right of a -> b, v[k+2] left.
    const int right = tris_[t].v[(k + 1) % 3], left = tris_[t].v[(k + 2) % 3];
    crossed.push_back({left, right});
    const int u = tris_[t].n[k];
    int j = 0;
    while (tris_[u].n[j] != t) ++j;
    const int w = tris_[u].v[j];
    if (w == b) break;
    const int64_t ow = Orient(pa, pb, P(w));
    if (ow == 0) {
      if (absl::Status s = InsertConstraint(a_user, w - 3); !s.ok()) return s;
      return InsertConstraint(w - 3, b_user);
    }
    // u = (w, left, right): leave across (w, left) if w is right of a -> b,
    // else across (right, w); either way the invariant holds again.
    t = u;
    k = ow < 0 ? Slot(u, right) : Slot(u, left);
  }
  // Sloan's step: flip crossed edges whose quadrilateral is convex until none
  // crosses; remember the new edges to restore the Delaunay property after.
  std::vector<std::pair<int, int>> fresh;
  size_t stalled = 0;
  while (!crossed.empty()) {
    const auto [l, r] = crossed.front();
    crossed.pop_front();
    int et = -1, ek = -1;
    if (!FindEdge(l, r, &et, &ek)) return absl::InternalError("crossed edge lost");
    if (!IsConvexQuad(et, ek)) {
      crossed.push_back({l, r});
      if (++stalled > 4 * crossed.size() + 16) return absl::InternalError("constraint flips stalled");
      continue;
    }
    stalled = 0;
    Flip(et, ek);
    const int p = tris_[et].v[0], q = tris_[et].v[2];  // the new diagonal
    const int64_t op = Orient(pa, pb, P(p)), oq = Orient(pa, pb, P(q));
    if (p != a && p != b && q != a && q != b && ((op > 0 && oq < 0) || (op < 0 && oq > 0))) {
      crossed.push_back(op > 0 ? std::pair{p, q} : std::pair{q, p});
    } else {
      fresh.push_back({p, q});
    }
  }
  if (!FindEdge(a, b, &t, &k)) return absl::InternalError("constraint edge missing after flips");
  MarkFixed(t, k);
  for (bool changed = true; changed;) {
    changed = false;
    for (auto& [p, q] : fresh) {
      int et = -1, ek = -1;
      if (!FindEdge(p, q, &et, &ek) || !NeedsFlip(et, ek)) continue;
      Flip(et, ek);
      p = tris_[et].v[0];
      q = tris_[et].v[2];
      changed = true;
    }
  }
  return absl::OkStatus();
}

void Cdt::InsideTriangles(std::vector<std::array<int, 3>>* triangles,
                          std::vector<int>* piece) const {
  const int n = static_cast<int>(tris_.size());
  // Parity by breadth-first search from a triangle on the enclosing one.
  std::vector<int> parity(n, -1);
  std::deque<int> queue = {vertex_tri_[0]};
  parity[vertex_tri_[0]] = 0;
  while (!queue.empty()) {
    const int t = queue.front();
    queue.pop_front();
    for (int k = 0; k < 3; ++k) {
      const int u = tris_[t].n[k];
      if (u < 0 || parity[u] >= 0) continue;
      parity[u] = parity[t] ^ static_cast<int>(tris_[t].fixed[k]);
      queue.push_back(u);
    }
  }
  std::vector<int> label(n, -1);
  int pieces = 0;
  triangles->clear();
  piece->clear();
  std::vector<int> order;
  for (int s = 0; s < n; ++s) {
    if (parity[s] != 1 || label[s] >= 0) continue;
    label[s] = pieces;
    queue = {s};
    while (!queue.empty()) {
      const int t = queue.front();
      queue.pop_front();
      order.push_back(t);
      for (int k = 0; k < 3; ++k) {
        const int u = tris_[t].n[k];
        if (u < 0 || tris_[t].fixed[k] || label[u] >= 0) continue;
        label[u] = pieces;
        queue.push_back(u);
      }
    }
    ++pieces;
  }
  std::sort(order.begin(), order.end());
  for (int t : order) {
    const auto& v = tris_[t].v;
    triangles->push_back({v[0] - 3, v[1] - 3, v[2] - 3});
    piece->push_back(label[t]);
  }
}

}  // namespace toonstyle::deform::internal
