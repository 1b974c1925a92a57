#include "nuoffset/layers/contour.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace nuoffset {

double signedArea(const Contour& c) {
  double a = 0;
  const size_t n = c.points.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2& p = c.points[i];
    const Point2& q = c.points[(i + 1) % n];
    a += p.x * q.y - q.x * p.y;
  }
  return 0.5 * a;
}

double layerArea(const Layer& layer) {
  double a = 0;
  for (const Contour& c : layer.contours) a += signedArea(c);
  return a;
}

bool contains(const Contour& c, const Point2& p) {
  bool in = false;
  const size_t n = c.points.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2 &a = c.points[i], &b = c.points[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

namespace {
double segmentDistance(const Point2& p, const Point2& a, const Point2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

void douglasPeucker(const std::vector<Point2>& p, size_t i, size_t j, double tol,
                    std::vector<char>& keep) {
  // Iterative to bound the stack on long contours.
  std::vector<std::pair<size_t, size_t>> stack{{i, j}};
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    if (b <= a + 1) continue;
    double worst = -1;
    size_t at = a;
    for (size_t k = a + 1; k < b; ++k) {
      const double d = segmentDistance(p[k], p[a], p[b]);
      if (d > worst) worst = d, at = k;
    }
    if (worst > tol) {
      keep[at] = 1;
      stack.push_back({a, at});
      stack.push_back({at, b});
    }
  }
}
}  // namespace

Contour simplifyContour(const Contour& c, double tolerance) {
  Contour out;
  out.part = c.part;
  std::vector<Point2> p;
  for (const Point2& q : c.points)
    if (p.empty() || std::hypot(q.x - p.back().x, q.y - p.back().y) > 1e-12) p.push_back(q);
  while (p.size() > 1 && std::hypot(p.front().x - p.back().x, p.front().y - p.back().y) <= 1e-12)
    p.pop_back();
  if (p.size() < 4 || !(tolerance > 0)) {
    out.points = p;
    return out;
  }
  // Anchor at point 0 and the point farthest from it; simplify both halves.
  size_t far = 0;
  double best = -1;
  for (size_t k = 1; k < p.size(); ++k) {
    const double d = std::hypot(p[k].x - p[0].x, p[k].y - p[0].y);
    if (d > best) best = d, far = k;
  }
  std::vector<Point2> ring = p;
  ring.push_back(p[0]);
  std::vector<char> keep(ring.size(), 0);
  keep[0] = keep[far] = keep[ring.size() - 1] = 1;
  douglasPeucker(ring, 0, far, tolerance, keep);
  douglasPeucker(ring, far, ring.size() - 1, tolerance, keep);
  for (size_t k = 0; k + 1 < ring.size(); ++k)
    if (keep[k]) out.points.push_back(ring[k]);
  if (out.points.size() < 3) out.points = p;  // never collapse a loop
  return out;
}

bool selfIntersects(const Contour& c) {
  const size_t n = c.points.size();
  if (n < 4) return false;
  struct Seg {
    Point2 a, b;
    size_t i;
  };
  std::vector<Seg> segs(n);
  for (size_t i = 0; i < n; ++i) {
    Point2 a = c.points[i], b = c.points[(i + 1) % n];
    if (a.x > b.x) std::swap(a, b);
    segs[i] = {a, b, i};
  }
  auto orient = [](const Point2& p, const Point2& q, const Point2& r) {
    const double v = (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    return (v > 0) - (v < 0);
  };
  auto onSeg = [](const Point2& p, const Point2& q, const Point2& r) {
    return std::min(p.x, r.x) <= q.x && q.x <= std::max(p.x, r.x) && std::min(p.y, r.y) <= q.y &&
           q.y <= std::max(p.y, r.y);
  };
  auto cross = [&](const Seg& s, const Seg& t) {
    const int o1 = orient(s.a, s.b, t.a), o2 = orient(s.a, s.b, t.b);
    const int o3 = orient(t.a, t.b, s.a), o4 = orient(t.a, t.b, s.b);
    if (o1 != o2 && o3 != o4) return true;
    return (o1 == 0 && onSeg(s.a, t.a, s.b)) || (o2 == 0 && onSeg(s.a, t.b, s.b)) ||
           (o3 == 0 && onSeg(t.a, s.a, t.b)) || (o4 == 0 && onSeg(t.a, s.b, t.b));
  };
  // Sweep in x: compare each segment with those whose x-range overlaps it.
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return segs[a].a.x < segs[b].a.x; });
  for (size_t oi = 0; oi < n; ++oi) {
    const Seg& s = segs[order[oi]];
    for (size_t oj = oi + 1; oj < n && segs[order[oj]].a.x <= s.b.x; ++oj) {
      const Seg& t = segs[order[oj]];
      const size_t d = (s.i > t.i ? s.i - t.i : t.i - s.i);
      if (d == 1 || d == n - 1) continue;  // neighbours share a point
      if (cross(s, t)) return true;
    }
  }
  return false;
}

}  // namespace nuoffset
