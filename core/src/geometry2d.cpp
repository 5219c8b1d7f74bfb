#include "softwalk/geometry2d.hpp"

#include <cmath>
#include <limits>

namespace softwalk {
namespace geometry2d {

ConvexPolygon makeRectangle(const Eigen::Vector2d& center, double yaw, double half_length,
                            double half_width) {
  const Eigen::Vector2d axis_long(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d axis_lat = perpendicular(axis_long);
  const Eigen::Vector2d a = half_length * axis_long;
  const Eigen::Vector2d b = half_width * axis_lat;
  ConvexPolygon rect;
  // Counter-clockwise: rear-right, front-right, front-left, rear-left.
  rect.push(center - a - b);
  rect.push(center + a - b);
  rect.push(center + a + b);
  rect.push(center - a + b);
  return rect;
}

ConvexPolygon translated(const ConvexPolygon& polygon, const Eigen::Vector2d& offset) {
  ConvexPolygon out = polygon;
  for (int i = 0; i < out.size; ++i) out.vertices[static_cast<std::size_t>(i)] += offset;
  return out;
}

double signedArea(const ConvexPolygon& polygon) {
  // Fan from the first vertex: about a local point, not the origin, to keep precision.
  double twice_area = 0.0;
  for (int i = 1; i + 1 < polygon.size; ++i) {
    twice_area += cross(polygon[i] - polygon[0], polygon[i + 1] - polygon[0]);
  }
  return 0.5 * twice_area;
}

bool contains(const ConvexPolygon& polygon, const Eigen::Vector2d& p, double tolerance) {
  if (polygon.size < 3) return false;
  for (int i = 0; i < polygon.size; ++i) {
    const Eigen::Vector2d& v = polygon[i];
    const Eigen::Vector2d edge = polygon[(i + 1) % polygon.size] - v;
    const double length = edge.norm();
    if (length <= 0.0) continue;  // repeated vertex: no edge to test
    // Signed distance of p to the edge line, positive on the interior (left) side.
    if (cross(edge, p - v) / length < -tolerance) return false;
  }
  return true;
}

Eigen::Vector2d nearestPointOnSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                      const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double length_sq = ab.squaredNorm();
  if (length_sq <= 0.0) return a;
  double s = (p - a).dot(ab) / length_sq;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  return a + s * ab;
}

Eigen::Vector2d nearestPoint(const ConvexPolygon& polygon, const Eigen::Vector2d& p,
                             bool* inside) {
  if (inside) *inside = false;
  if (polygon.size == 0) return p;
  if (polygon.size == 1) return polygon[0];
  if (polygon.size >= 3 && contains(polygon, p)) {
    if (inside) *inside = true;
    return p;
  }
  Eigen::Vector2d best = polygon[0];
  double best_dist_sq = std::numeric_limits<double>::infinity();
  const int edges = polygon.size == 2 ? 1 : polygon.size;
  for (int i = 0; i < edges; ++i) {
    const Eigen::Vector2d q = nearestPointOnSegment(polygon[i], polygon[(i + 1) % polygon.size], p);
    const double dist_sq = (q - p).squaredNorm();
    if (dist_sq < best_dist_sq) {
      best_dist_sq = dist_sq;
      best = q;
    }
  }
  return best;
}

bool intersectSegments(const Eigen::Vector2d& a0, const Eigen::Vector2d& a1,
                       const Eigen::Vector2d& b0, const Eigen::Vector2d& b1,
                       Eigen::Vector2d* point) {
  const Eigen::Vector2d da = a1 - a0;
  const Eigen::Vector2d db = b1 - b0;
  const double denom = cross(da, db);
  const double scale = da.norm() * db.norm();
  if (!(std::abs(denom) > 1e-14 * scale)) return false;  // parallel, or a zero-length segment
  const Eigen::Vector2d d0 = b0 - a0;
  const double sa = cross(d0, db) / denom;
  const double sb = cross(d0, da) / denom;
  constexpr double kSlack = 1e-12;  // endpoints touching count as meeting
  if (sa < -kSlack || sa > 1.0 + kSlack || sb < -kSlack || sb > 1.0 + kSlack) return false;
  if (point) *point = a0 + sa * da;
  return true;
}

bool clipLine(const ConvexPolygon& polygon, const Eigen::Vector2d& origin,
              const Eigen::Vector2d& direction, double* s_min, double* s_max) {
  if (polygon.size < 3 || !(direction.squaredNorm() > 0.0)) return false;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  for (int i = 0; i < polygon.size; ++i) {
    const Eigen::Vector2d& v = polygon[i];
    const Eigen::Vector2d edge = polygon[(i + 1) % polygon.size] - v;
    if (!(edge.squaredNorm() > 0.0)) continue;
    // Inside this edge's half-plane: cross(edge, origin + s d - v) >= 0, i.e. num + s den >= 0.
    const double num = cross(edge, origin - v);
    const double den = cross(edge, direction);
    if (den == 0.0) {
      if (num < 0.0) return false;  // parallel to the edge and outside it
      continue;
    }
    const double s = -num / den;
    if (den > 0.0) {
      if (s > lo) lo = s;
    } else {
      if (s < hi) hi = s;
    }
  }
  if (!(lo <= hi)) return false;
  if (s_min) *s_min = lo;
  if (s_max) *s_max = hi;
  return true;
}

ConvexPolygon clipHalfPlane(const ConvexPolygon& polygon, const Eigen::Vector2d& normal,
                            double offset) {
  ConvexPolygon out;
  bool ok = true;
  for (int i = 0; i < polygon.size; ++i) {
    const Eigen::Vector2d& cur = polygon[i];
    const Eigen::Vector2d& next = polygon[(i + 1) % polygon.size];
    const double d_cur = normal.dot(cur) - offset;
    const double d_next = normal.dot(next) - offset;
    if (d_cur <= 0.0) ok = ok && out.push(cur);
    if ((d_cur < 0.0 && d_next > 0.0) || (d_cur > 0.0 && d_next < 0.0)) {
      ok = ok && out.push(cur + (next - cur) * (d_cur / (d_cur - d_next)));
    }
  }
  if (!ok) out.size = 0;
  return out;
}

ConvexPolygon intersect(const ConvexPolygon& subject, const ConvexPolygon& clipper) {
  ConvexPolygon out = subject;
  for (int i = 0; i < clipper.size && !out.empty(); ++i) {
    const Eigen::Vector2d& v = clipper[i];
    const Eigen::Vector2d edge = clipper[(i + 1) % clipper.size] - v;
    if (!(edge.squaredNorm() > 0.0)) continue;
    // Interior of a counter-clockwise edge is on its left: keep -perp(edge) . x <= -perp(edge) . v.
    const Eigen::Vector2d outward = -perpendicular(edge);
    out = clipHalfPlane(out, outward, outward.dot(v));
  }
  return out;
}


ConvexPolygon convexHull(const Eigen::Vector2d* points, int count) {
  std::array<Eigen::Vector2d, kMaxPolygonVertices> p{};
  const int n = count < kMaxPolygonVertices ? count : kMaxPolygonVertices;
  for (int i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = points[i];
  // Insertion sort by (x, y): n is tiny and this never allocates.
  for (int i = 1; i < n; ++i) {
    const Eigen::Vector2d v = p[static_cast<std::size_t>(i)];
    int j = i - 1;
    while (j >= 0 && (p[static_cast<std::size_t>(j)].x() > v.x() ||
                      (p[static_cast<std::size_t>(j)].x() == v.x() && p[static_cast<std::size_t>(j)].y() > v.y()))) {
      p[static_cast<std::size_t>(j + 1)] = p[static_cast<std::size_t>(j)];
      --j;
    }
    p[static_cast<std::size_t>(j + 1)] = v;
  }
  ConvexPolygon hull;
  if (n < 3) {
    for (int i = 0; i < n; ++i) hull.push(p[static_cast<std::size_t>(i)]);
    return hull;
  }
  std::array<Eigen::Vector2d, 2 * kMaxPolygonVertices> h{};
  int k = 0;
  for (int i = 0; i < n; ++i) {  // lower hull
    while (k >= 2 && cross(h[static_cast<std::size_t>(k - 1)] - h[static_cast<std::size_t>(k - 2)],
                           p[static_cast<std::size_t>(i)] - h[static_cast<std::size_t>(k - 2)]) <= 0.0)
      --k;
    h[static_cast<std::size_t>(k++)] = p[static_cast<std::size_t>(i)];
  }
  for (int i = n - 2, lower = k + 1; i >= 0; --i) {  // upper hull
    while (k >= lower && cross(h[static_cast<std::size_t>(k - 1)] - h[static_cast<std::size_t>(k - 2)],
                               p[static_cast<std::size_t>(i)] - h[static_cast<std::size_t>(k - 2)]) <= 0.0)
      --k;
    h[static_cast<std::size_t>(k++)] = p[static_cast<std::size_t>(i)];
  }
  for (int i = 0; i < k - 1; ++i) hull.push(h[static_cast<std::size_t>(i)]);
  return hull;
}

ConvexPolygon convexHull(const ConvexPolygon& a, const ConvexPolygon& b) {
  std::array<Eigen::Vector2d, kMaxPolygonVertices> pts{};
  int n = 0;
  for (int i = 0; i < a.size && n < kMaxPolygonVertices; ++i) pts[static_cast<std::size_t>(n++)] = a[i];
  for (int i = 0; i < b.size && n < kMaxPolygonVertices; ++i) pts[static_cast<std::size_t>(n++)] = b[i];
  return convexHull(pts.data(), n);
}

}  // namespace geometry2d
}  // namespace softwalk
