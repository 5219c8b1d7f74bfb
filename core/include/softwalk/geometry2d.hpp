// Small 2-D geometry on convex polygons of bounded size, for the ZMP support areas of the
// force distribution layer (paper IV-B): point-in-polygon, nearest point, segment
// intersection, clipping a line or a half-plane against a convex polygon.
//
// Everything here is allocation-free and exception-free (fixed-capacity storage) so that
// it may run inside the control tick. Polygons are counter-clockwise (interior on the
// left of each edge). Callers should express points in a local frame (near the polygons)
// rather than about a far-away world origin, so that differences keep their precision.
#pragma once

#include <Eigen/Core>

#include <array>

namespace softwalk {
namespace geometry2d {

/// Capacity of ConvexPolygon. A rectangle clipped by another rectangle has at most 8
/// vertices; 16 leaves room for a few more half-plane cuts.
inline constexpr int kMaxPolygonVertices = 16;

/// A convex polygon, vertices counter-clockwise, stored in place.
struct ConvexPolygon {
  std::array<Eigen::Vector2d, kMaxPolygonVertices> vertices{};
  int size = 0;

  /// Appends a vertex; false (and no change) when the capacity is exhausted.
  bool push(const Eigen::Vector2d& v) {
    if (size >= kMaxPolygonVertices) return false;
    vertices[static_cast<std::size_t>(size++)] = v;
    return true;
  }
  const Eigen::Vector2d& operator[](int i) const { return vertices[static_cast<std::size_t>(i)]; }
  bool empty() const { return size == 0; }
};

/// z component of the cross product of two planar vectors.
inline double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

/// The vector rotated by +90 degrees.
inline Eigen::Vector2d perpendicular(const Eigen::Vector2d& a) { return {-a.y(), a.x()}; }

/// Rectangle centred on `center`, its first axis rotated by `yaw` [rad] from x; extends
/// +-half_length along that axis and +-half_width across it (a sole seen from above).
ConvexPolygon makeRectangle(const Eigen::Vector2d& center, double yaw, double half_length,
                            double half_width);

/// The polygon shifted by `offset`.
ConvexPolygon translated(const ConvexPolygon& polygon, const Eigen::Vector2d& offset);

/// Signed area (positive for counter-clockwise vertices).
double signedArea(const ConvexPolygon& polygon);

/// True when `p` is inside `polygon` or within `tolerance` [m] of every edge line
/// (tolerance >= 0 grows the polygon, i.e. boundary points count as inside).
bool contains(const ConvexPolygon& polygon, const Eigen::Vector2d& p, double tolerance = 0.0);

/// Closest point to `p` on the segment [a, b] (a == b allowed).
Eigen::Vector2d nearestPointOnSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                      const Eigen::Vector2d& p);

/// Closest point to `p` in the (filled) polygon: `p` itself when inside, otherwise the
/// nearest point of the boundary. `*inside` (optional) tells which. Polygons of one or
/// two vertices act as a point or a segment; an empty polygon returns `p`, inside false.
Eigen::Vector2d nearestPoint(const ConvexPolygon& polygon, const Eigen::Vector2d& p,
                             bool* inside = nullptr);

/// Intersection of the closed segments [a0, a1] and [b0, b1]. Returns false when they do
/// not meet or are parallel (collinear overlaps included: there is no single point).
bool intersectSegments(const Eigen::Vector2d& a0, const Eigen::Vector2d& a1,
                       const Eigen::Vector2d& b0, const Eigen::Vector2d& b1,
                       Eigen::Vector2d* point);

/// The part of the line {origin + s * direction} inside the polygon, as the parameter
/// interval [*s_min, *s_max] (Cyrus-Beck). Returns false when the line misses the
/// polygon (or the polygon has fewer than 3 vertices, or direction is zero).
bool clipLine(const ConvexPolygon& polygon, const Eigen::Vector2d& origin,
              const Eigen::Vector2d& direction, double* s_min, double* s_max);

/// polygon intersected with the half-plane {x : normal . x <= offset} (one
/// Sutherland-Hodgman pass). Returns an empty polygon if nothing is left, or if the
/// result would exceed the capacity (impossible for inputs below the capacity).
ConvexPolygon clipHalfPlane(const ConvexPolygon& polygon, const Eigen::Vector2d& normal,
                            double offset);

/// Intersection of two convex polygons (`subject` clipped by every edge of `clipper`).
ConvexPolygon intersect(const ConvexPolygon& subject, const ConvexPolygon& clipper);

/// Convex hull (counter-clockwise) of up to kMaxPolygonVertices points, by Andrew's
/// monotone chain; collinear points on the hull are dropped. Extra points are ignored.
ConvexPolygon convexHull(const Eigen::Vector2d* points, int count);

/// Hull of two polygons (e.g. the support area of two feet).
ConvexPolygon convexHull(const ConvexPolygon& a, const ConvexPolygon& b);

}  // namespace geometry2d
}  // namespace softwalk
