// 2-D convex polygon helpers, checked against closed-form answers computed in the
// rectangle's own frame, with rotated rectangles far from the origin.
#include "softwalk/geometry2d.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace softwalk {
namespace {

using geometry2d::ConvexPolygon;
using Eigen::Vector2d;

constexpr double kPi = 3.14159265358979323846;

Vector2d rotate(double yaw, const Vector2d& v) {
  return {std::cos(yaw) * v.x() - std::sin(yaw) * v.y(), std::sin(yaw) * v.x() + std::cos(yaw) * v.y()};
}

// A rotated rectangle, with the closed-form queries done in its own frame.
struct Rect {
  Vector2d center;
  double yaw;
  double hl;
  double hw;
  Vector2d toLocal(const Vector2d& p) const { return rotate(-yaw, p - center); }
  Vector2d toWorld(const Vector2d& q) const { return center + rotate(yaw, q); }
  bool inside(const Vector2d& p, double tol) const {
    const Vector2d q = toLocal(p);
    return std::abs(q.x()) <= hl + tol && std::abs(q.y()) <= hw + tol;
  }
  Vector2d nearest(const Vector2d& p) const {
    const Vector2d q = toLocal(p);
    return toWorld({std::clamp(q.x(), -hl, hl), std::clamp(q.y(), -hw, hw)});
  }
  ConvexPolygon polygon() const { return geometry2d::makeRectangle(center, yaw, hl, hw); }
};

TEST(Geometry2d, RectangleIsCounterClockwiseWithTheRightCorners) {
  const Rect r{{100.0, -50.0}, kPi / 2.0, 0.112, 0.065};
  const ConvexPolygon poly = r.polygon();
  ASSERT_EQ(poly.size, 4);
  EXPECT_NEAR(geometry2d::signedArea(poly), 4.0 * r.hl * r.hw, 1e-12);
  // Yaw 90 deg: the long axis points along +y, so the front-left corner is at -x, +y.
  EXPECT_NEAR((poly[2] - Vector2d(100.0 - 0.065, -50.0 + 0.112)).norm(), 0.0, 1e-12);
  for (int i = 0; i < poly.size; ++i) {
    const Vector2d q = r.toLocal(poly[i]);
    EXPECT_NEAR(std::abs(q.x()), r.hl, 1e-12);
    EXPECT_NEAR(std::abs(q.y()), r.hw, 1e-12);
  }
}

TEST(Geometry2d, ContainsMatchesTheRectangleFrameTest) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const Rect r{{100.0 * uni(rng), 100.0 * uni(rng)}, kPi * uni(rng), 0.05 + 0.1 * std::abs(uni(rng)),
                 0.03 + 0.05 * std::abs(uni(rng))};
    const Vector2d p = r.center + 0.3 * Vector2d(uni(rng), uni(rng));
    const bool expected = r.inside(p, 0.0);
    // Skip points within rounding of the boundary, where either answer is right.
    const Vector2d q = r.toLocal(p);
    if (std::abs(std::abs(q.x()) - r.hl) < 1e-9 || std::abs(std::abs(q.y()) - r.hw) < 1e-9) continue;
    EXPECT_EQ(geometry2d::contains(r.polygon(), p), expected) << k;
  }
}

TEST(Geometry2d, ContainsToleranceAcceptsBoundaryPoints) {
  const Rect r{{-80.0, 60.0}, 0.3, 0.1, 0.05};
  const Vector2d on_edge = r.toWorld({0.1, 0.01});
  const Vector2d just_out = r.toWorld({0.1 + 1e-6, 0.01});
  EXPECT_TRUE(geometry2d::contains(r.polygon(), on_edge, 1e-9));
  EXPECT_FALSE(geometry2d::contains(r.polygon(), just_out, 1e-9));
  EXPECT_TRUE(geometry2d::contains(r.polygon(), just_out, 1e-5));
  ConvexPolygon segment;
  segment.push({0.0, 0.0});
  segment.push({1.0, 0.0});
  EXPECT_FALSE(geometry2d::contains(segment, {0.5, 0.0}));  // not a 2-D region
}

TEST(Geometry2d, NearestPointMatchesClampInRectangleFrame) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const Rect r{{100.0 + uni(rng), -100.0 + uni(rng)}, kPi * uni(rng), 0.112, 0.065};
    const Vector2d p = r.center + 0.4 * Vector2d(uni(rng), uni(rng));
    bool inside = false;
    const Vector2d got = geometry2d::nearestPoint(r.polygon(), p, &inside);
    EXPECT_LT((got - r.nearest(p)).norm(), 1e-9) << k;
    EXPECT_EQ(inside, r.inside(p, 0.0) && (got - p).norm() == 0.0) << k;
    if (inside) {
      EXPECT_EQ(got, p);
    }
  }
}

TEST(Geometry2d, NearestPointOnDegeneratePolygons) {
  ConvexPolygon empty;
  bool inside = true;
  EXPECT_EQ(geometry2d::nearestPoint(empty, {1.0, 2.0}, &inside), Vector2d(1.0, 2.0));
  EXPECT_FALSE(inside);
  ConvexPolygon point;
  point.push({3.0, 4.0});
  EXPECT_EQ(geometry2d::nearestPoint(point, {0.0, 0.0}), Vector2d(3.0, 4.0));
  ConvexPolygon seg;
  seg.push({0.0, 0.0});
  seg.push({2.0, 0.0});
  EXPECT_LT((geometry2d::nearestPoint(seg, {1.5, 3.0}) - Vector2d(1.5, 0.0)).norm(), 1e-15);
  EXPECT_LT((geometry2d::nearestPoint(seg, {-1.0, -1.0}) - Vector2d(0.0, 0.0)).norm(), 1e-15);
  EXPECT_EQ(geometry2d::nearestPointOnSegment({1.0, 1.0}, {1.0, 1.0}, {5.0, 5.0}), Vector2d(1.0, 1.0));
}

TEST(Geometry2d, SegmentIntersection) {
  Vector2d x;
  const Vector2d o(250.0, -120.0);
  ASSERT_TRUE(geometry2d::intersectSegments(o + Vector2d(0.0, 0.0), o + Vector2d(2.0, 2.0), o + Vector2d(0.0, 2.0),
                                            o + Vector2d(2.0, 0.0), &x));
  EXPECT_LT((x - (o + Vector2d(1.0, 1.0))).norm(), 1e-12);
  // Lines cross, segments do not.
  EXPECT_FALSE(geometry2d::intersectSegments(o, o + Vector2d(1.0, 1.0), o + Vector2d(0.0, 4.0),
                                             o + Vector2d(4.0, 0.0), &x));
  // Parallel and collinear.
  EXPECT_FALSE(geometry2d::intersectSegments(o, o + Vector2d(1.0, 0.0), o + Vector2d(0.0, 1.0),
                                             o + Vector2d(1.0, 1.0), &x));
  EXPECT_FALSE(geometry2d::intersectSegments(o, o + Vector2d(2.0, 0.0), o + Vector2d(1.0, 0.0),
                                             o + Vector2d(3.0, 0.0), &x));
  // Touching at an endpoint counts.
  ASSERT_TRUE(geometry2d::intersectSegments(o, o + Vector2d(1.0, 0.0), o + Vector2d(1.0, 0.0),
                                            o + Vector2d(1.0, 5.0), &x));
  EXPECT_LT((x - (o + Vector2d(1.0, 0.0))).norm(), 1e-12);
  // Random crossings: the point lies on both segments.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const Vector2d a0 = o + Vector2d(uni(rng), uni(rng)), a1 = o + Vector2d(uni(rng), uni(rng));
    const Vector2d b0 = o + Vector2d(uni(rng), uni(rng)), b1 = o + Vector2d(uni(rng), uni(rng));
    if (!geometry2d::intersectSegments(a0, a1, b0, b1, &x)) continue;
    EXPECT_LT((geometry2d::nearestPointOnSegment(a0, a1, x) - x).norm(), 1e-9);
    EXPECT_LT((geometry2d::nearestPointOnSegment(b0, b1, x) - x).norm(), 1e-9);
  }
}

TEST(Geometry2d, ClipLineThroughRotatedRectangle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const Rect r{{-100.0 + uni(rng), 100.0 + uni(rng)}, kPi * uni(rng), 0.112, 0.065};
    const double angle = kPi * uni(rng);
    const Vector2d dir(std::cos(angle), std::sin(angle));
    // Through the centre: symmetric interval, reaching the first side hit.
    const Vector2d d_local = rotate(-r.yaw, dir);
    const double reach = std::min(std::abs(d_local.x()) > 0 ? r.hl / std::abs(d_local.x()) : 1e300,
                                  std::abs(d_local.y()) > 0 ? r.hw / std::abs(d_local.y()) : 1e300);
    double lo = 0, hi = 0;
    ASSERT_TRUE(geometry2d::clipLine(r.polygon(), r.center, dir, &lo, &hi));
    EXPECT_NEAR(lo, -reach, 1e-9);
    EXPECT_NEAR(hi, reach, 1e-9);
    // Through an arbitrary point: both ends on the boundary, the middle inside.
    const Vector2d origin = r.center + 0.2 * Vector2d(uni(rng), uni(rng));
    if (geometry2d::clipLine(r.polygon(), origin, 0.5 * dir, &lo, &hi)) {
      EXPECT_LE(lo, hi);
      for (double s : {lo, hi}) {
        const Vector2d q = r.toLocal(origin + s * 0.5 * dir);
        EXPECT_NEAR(std::max(std::abs(q.x()) - r.hl, std::abs(q.y()) - r.hw), 0.0, 1e-9);
      }
      EXPECT_TRUE(r.inside(origin + 0.5 * (lo + hi) * 0.5 * dir, 1e-12));
    } else {
      // A miss: no point along the line is inside (sampled).
      for (double s = -2.0; s <= 2.0; s += 0.001) EXPECT_FALSE(r.inside(origin + s * dir, -1e-9));
    }
  }
  ConvexPolygon tri;
  EXPECT_FALSE(geometry2d::clipLine(tri, {0.0, 0.0}, {1.0, 0.0}, nullptr, nullptr));
  const Rect r{{0.0, 0.0}, 0.0, 1.0, 1.0};
  EXPECT_FALSE(geometry2d::clipLine(r.polygon(), {0.0, 0.0}, {0.0, 0.0}, nullptr, nullptr));
  EXPECT_FALSE(geometry2d::clipLine(r.polygon(), {0.0, 3.0}, {1.0, 0.0}, nullptr, nullptr));
}

TEST(Geometry2d, ClipHalfPlane) {
  const Rect r{{100.0, 100.0}, 0.7, 0.112, 0.065};
  const ConvexPolygon poly = r.polygon();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const double angle = kPi * uni(rng);
    const Vector2d normal(std::cos(angle), std::sin(angle));
    // Through the centre: half the area by symmetry.
    const ConvexPolygon half = geometry2d::clipHalfPlane(poly, normal, normal.dot(r.center));
    ASSERT_GE(half.size, 3);
    EXPECT_NEAR(geometry2d::signedArea(half), 0.5 * geometry2d::signedArea(poly), 1e-12);
    // Any cut: vertices on the kept side and inside the rectangle; area matches sampling.
    const double offset = normal.dot(r.center) + 0.1 * uni(rng);
    const ConvexPolygon cut = geometry2d::clipHalfPlane(poly, normal, offset);
    for (int i = 0; i < cut.size; ++i) {
      EXPECT_LE(normal.dot(cut[i]) - offset, 1e-12);
      EXPECT_TRUE(r.inside(cut[i], 1e-12));
    }
    int hits = 0;
    const int n = 200;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const Vector2d p = r.toWorld({r.hl * (2.0 * (a + 0.5) / n - 1.0), r.hw * (2.0 * (b + 0.5) / n - 1.0)});
        if (normal.dot(p) <= offset) ++hits;
      }
    const double sampled_area = 4.0 * r.hl * r.hw * hits / (n * n);
    EXPECT_NEAR(cut.empty() ? 0.0 : geometry2d::signedArea(cut), sampled_area, 2e-4);
  }
  // Entirely kept / entirely removed.
  EXPECT_EQ(geometry2d::clipHalfPlane(poly, {1.0, 0.0}, 1e3).size, 4);
  EXPECT_TRUE(geometry2d::clipHalfPlane(poly, {1.0, 0.0}, -1e3).empty());
}

TEST(Geometry2d, IntersectConvexPolygons) {
  const Vector2d o(-300.0, 200.0);
  // Two overlapping axis-aligned rectangles.
  const ConvexPolygon a = geometry2d::makeRectangle(o, 0.0, 1.0, 0.5);
  const ConvexPolygon b = geometry2d::makeRectangle(o + Vector2d(0.5, 0.25), 0.0, 1.0, 0.5);
  EXPECT_NEAR(geometry2d::signedArea(geometry2d::intersect(a, b)), 1.5 * 0.75, 1e-9);
  // A square and itself rotated by 45 deg: a regular octagon of inradius 1.
  const ConvexPolygon s0 = geometry2d::makeRectangle(o, 0.0, 1.0, 1.0);
  const ConvexPolygon s1 = geometry2d::makeRectangle(o, kPi / 4.0, 1.0, 1.0);
  const ConvexPolygon oct = geometry2d::intersect(s0, s1);
  EXPECT_EQ(oct.size, 8);
  EXPECT_NEAR(geometry2d::signedArea(oct), 8.0 * (std::sqrt(2.0) - 1.0), 1e-9);
  // Disjoint.
  EXPECT_TRUE(geometry2d::intersect(a, geometry2d::makeRectangle(o + Vector2d(5.0, 0.0), 0.3, 1.0, 1.0)).empty());
  // translated() moves every vertex.
  const ConvexPolygon moved = geometry2d::translated(a, {1.0, 2.0});
  for (int i = 0; i < a.size; ++i) EXPECT_EQ(moved[i], a[i] + Vector2d(1.0, 2.0));
}

TEST(Geometry2d, PushStopsAtCapacity) {
  ConvexPolygon p;
  for (int i = 0; i < geometry2d::kMaxPolygonVertices; ++i) EXPECT_TRUE(p.push({static_cast<double>(i), 0.0}));
  EXPECT_FALSE(p.push({0.0, 1.0}));
  EXPECT_EQ(p.size, geometry2d::kMaxPolygonVertices);
}

}  // namespace
}  // namespace softwalk
