// ZMP-force distribution (paper IV): the properties the paper states, checked over random
// stances 100 m from the origin with rotated feet, against references computed here
// independently (rectangle-frame formulas, exact segment distances, dense sampling):
// forces sum to eq. (11), the IV-B ZMP equations hold, CoPs stay in their feet and on
// (L)/(R), the feasible ZMP is the control ZMP when feasible and the nearest feasible
// point otherwise; then hand-worked stances and degenerate inputs.
#include "softwalk/force_distribution.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace softwalk {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
namespace g2 = geometry2d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kHl = 0.112;
constexpr double kHw = 0.065;
constexpr double kG = 9.81;
constexpr double kMass = 39.0;
constexpr double kOmegaSq = kG / 0.78;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::size_t L = static_cast<std::size_t>(index(Side::Left));
const std::size_t R = static_cast<std::size_t>(index(Side::Right));

Vector2d rotate(double yaw, const Vector2d& v) {
  return {std::cos(yaw) * v.x() - std::sin(yaw) * v.y(), std::sin(yaw) * v.x() + std::cos(yaw) * v.y()};
}

// Reference sole, queried in its own frame.
struct RefFoot {
  Vector2d c;
  double yaw;
  double hl = kHl;
  double hw = kHw;
  Vector2d local(const Vector2d& p) const { return rotate(-yaw, p - c); }
  bool inside(const Vector2d& p, double tol) const {
    const Vector2d q = local(p);
    return std::abs(q.x()) <= hl + tol && std::abs(q.y()) <= hw + tol;
  }
  Vector2d nearest(const Vector2d& p) const {
    const Vector2d q = local(p);
    return c + rotate(yaw, Vector2d(std::clamp(q.x(), -hl, hl), std::clamp(q.y(), -hw, hw)));
  }
  // How far the line through the centre along unit `dir` stays inside.
  double reach(const Vector2d& dir) const {
    const Vector2d d = rotate(-yaw, dir);
    const double rx = std::abs(d.x()) > 1e-300 ? hl / std::abs(d.x()) : kInf;
    const double ry = std::abs(d.y()) > 1e-300 ? hw / std::abs(d.y()) : kInf;
    return std::min(rx, ry);
  }
  Vector2d boundary(double s) const {  // s in [0, 1) around the perimeter
    const double per = 4.0 * (hl + hw);
    double a = s * per;
    Vector2d q;
    if (a < 2 * hl) q = {-hl + a, -hw};
    else if ((a -= 2 * hl) < 2 * hw) q = {hl, -hw + a};
    else if ((a -= 2 * hw) < 2 * hl) q = {hl - a, hw};
    else q = {-hl, hw - (a - 2 * hl)};
    return c + rotate(yaw, q);
  }
};

double segmentDistance(const Vector2d& a, const Vector2d& b, const Vector2d& p) {
  const Vector2d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + s * ab - p).norm();
}

// The DSP construction, rebuilt from the paper's definitions.
struct RefDsp {
  RefFoot left, right;
  Vector2d u, n;
  double d, s_left, s_right;
  RefDsp(const DistributionInput& in)
      : left{in.feet[L].center_world, in.feet[L].yaw_rad}, right{in.feet[R].center_world, in.feet[R].yaw_rad} {
    const Vector2d delta = left.c - right.c;
    d = delta.norm();
    u = delta / d;
    n = {-u.y(), u.x()};
    s_left = left.reach(n);
    s_right = right.reach(n);
  }
  double t(const Vector2d& p) const { return (p - right.c).dot(u) / d; }
  double lateral(const Vector2d& p) const { return (p - right.c).dot(n); }
  bool inHull(const Vector2d& p, double tol) const {
    const double tt = t(p);
    if (tt < -tol / d || tt > 1.0 + tol / d) return false;
    const double tc = std::clamp(tt, 0.0, 1.0);
    return std::abs(lateral(p)) <= (1.0 - tc) * s_right + tc * s_left + tol;
  }
  std::array<Vector2d, 4> hull() const {
    return {right.c - s_right * n, left.c - s_left * n, left.c + s_left * n, right.c + s_right * n};
  }
  double hullDistance(const Vector2d& p) const {
    if (inHull(p, 0.0)) return 0.0;
    const auto h = hull();
    double best = kInf;
    for (int i = 0; i < 4; ++i) best = std::min(best, segmentDistance(h[i], h[(i + 1) % 4], p));
    return best;
  }
  // Cap of foot `toward_left` beyond its line.
  bool inCap(bool toward_left, const Vector2d& p, double tol) const {
    const RefFoot& f = toward_left ? left : right;
    const double beyond = toward_left ? (p - left.c).dot(u) : -(p - right.c).dot(u);
    return f.inside(p, tol) && beyond >= -tol;
  }
  // Distance to the cap by dense sampling of its boundary: an upper bound, within the
  // sampling step of the true distance.
  double capDistanceSampled(bool toward_left, const Vector2d& p) const {
    if (inCap(toward_left, p, 0.0)) return 0.0;
    const RefFoot& f = toward_left ? left : right;
    const double sf = toward_left ? s_left : s_right;
    double best = kInf;
    const int nb = 8000;
    for (int k = 0; k < nb; ++k) {
      const Vector2d q = f.boundary((k + 0.5) / nb);
      const double beyond = toward_left ? (q - left.c).dot(u) : -(q - right.c).dot(u);
      if (beyond >= 0.0) best = std::min(best, (q - p).norm());
    }
    const int ns = 2000;
    for (int k = 0; k <= ns; ++k) best = std::min(best, (f.c + sf * (2.0 * k / ns - 1.0) * n - p).norm());
    return best;
  }
};

DistributionInput randomStance(std::mt19937& rng, StancePhase phase) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double angle = kPi * uni(rng);
  const Vector2d base = (100.0 + 5.0 * uni(rng)) * Vector2d(std::cos(angle), std::sin(angle));
  const double heading = kPi * uni(rng);
  // Lateral spacing from crossed (-0.1 m) to wide (0.4 m), one foot up to 0.3 m ahead.
  const double lateral = -0.1 + 0.5 * unit(rng);
  const double forward = 0.3 * uni(rng);
  DistributionInput in;
  in.phase = phase;
  in.feet[L].center_world = base + rotate(heading, Vector2d(0.5 * forward, 0.5 * lateral));
  in.feet[R].center_world = base + rotate(heading, Vector2d(-0.5 * forward, -0.5 * lateral));
  const bool wild = unit(rng) < 0.15;
  in.feet[L].yaw_rad = wild ? kPi * uni(rng) : heading + 0.6 * uni(rng);
  in.feet[R].yaw_rad = wild ? kPi * uni(rng) : heading + 0.6 * uni(rng);
  in.zmp_control_world = base + 0.35 * Vector2d(uni(rng), uni(rng));
  in.com_pos_world << base + 0.05 * Vector2d(uni(rng), uni(rng)), 0.78;
  in.omega_sq = kOmegaSq;
  in.mass_kg = kMass;
  return in;
}

ForceDistributor makeDistributor(double margin = 0.0) {
  ForceDistributionConfig config;
  config.sole_half_length_m = kHl;
  config.sole_half_width_m = kHw;
  config.sole_margin_m = margin;
  config.gravity_mps2 = kG;
  return ForceDistributor(config);
}

bool allFinite(const DistributionOutput& out) {
  bool ok = out.zmp_feasible_world.allFinite() && out.force_world.allFinite();
  for (const auto& f : out.feet)
    ok = ok && f.force_world.allFinite() && f.cop_world.allFinite() && f.cop_sole.allFinite() &&
         std::isfinite(f.weight_ratio) && f.segment_world[0].allFinite() && f.segment_world[1].allFinite();
  return ok;
}

// Checks shared by every phase: eq. (11) at the feasible ZMP, forces summing to it, the
// IV-B ZMP equations, CoPs in their feet, sole-frame CoPs consistent.
void expectEquilibrium(const DistributionInput& in, const DistributionOutput& out, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(allFinite(out));
  const Vector2d& zs = out.zmp_feasible_world;
  const double mg = kMass * kG;
  Vector3d f_expected;
  f_expected << kMass * in.omega_sq * (in.com_pos_world.head<2>() - zs), mg;
  EXPECT_LT((out.force_world - f_expected).norm(), 1e-9 * mg);
  const Vector3d sum = out.feet[L].force_world + out.feet[R].force_world;
  EXPECT_LT((sum - out.force_world).norm(), 1e-9 * mg);
  EXPECT_NEAR(out.feet[L].weight_ratio + out.feet[R].weight_ratio, 1.0, 1e-12);
  for (std::size_t i : {L, R}) {
    EXPECT_GE(out.feet[i].weight_ratio, 0.0);
    EXPECT_LE(out.feet[i].weight_ratio, 1.0);
    EXPECT_GE(out.feet[i].force_world.z(), 0.0);
  }
  // IV-B: (x_R - x) F_R + (x_L - x) F_L = 0, same in y.
  const double fl = out.feet[L].force_world.z(), fr = out.feet[R].force_world.z();
  const Vector2d moment = (out.feet[R].cop_world - zs) * fr + (out.feet[L].cop_world - zs) * fl;
  EXPECT_LT(moment.norm(), 1e-9 * mg) << "IV-B ZMP equations";
  // Each loaded CoP inside its sole; sole-frame CoP is the world CoP seen from the sole.
  for (std::size_t i : {L, R}) {
    const RefFoot foot{in.feet[i].center_world, in.feet[i].yaw_rad};
    if (!foot.c.allFinite() || !std::isfinite(foot.yaw)) continue;  // SSP swing foot unknown
    if (out.feet[i].weight_ratio > 0.0) {
      EXPECT_TRUE(foot.inside(out.feet[i].cop_world, 1e-9)) << "foot " << i;
    }
    EXPECT_LT((foot.local(out.feet[i].cop_world) - out.feet[i].cop_sole).norm(), 1e-9);
  }
}

TEST(ForceDistribution, DoubleSupportPropertiesOverRandomStances) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(20171115);
  int unchanged = 0, projected_in_band = 0, outside_band = 0, paper_solution = 0, clamped = 0;
  const int samples = 4000;
  for (int k = 0; k < samples; ++k) {
    const DistributionInput in = randomStance(rng, StancePhase::DoubleSupport);
    const DistributionOutput out = dist.distribute(in);
    SCOPED_TRACE(k);
    ASSERT_EQ(out.flags & kDistributionDegenerateMask, 0u);
    expectEquilibrium(in, out, "dsp");
    const RefDsp ref(in);
    const Vector2d& zc = in.zmp_control_world;
    const Vector2d& zs = out.zmp_feasible_world;
    // Segments [P_i^1, P_i^2] of the paper.
    EXPECT_LT((out.feet[L].segment_world[0] - (ref.left.c - ref.s_left * ref.n)).norm(), 1e-9);
    EXPECT_LT((out.feet[L].segment_world[1] - (ref.left.c + ref.s_left * ref.n)).norm(), 1e-9);
    EXPECT_LT((out.feet[R].segment_world[0] - (ref.right.c - ref.s_right * ref.n)).norm(), 1e-9);
    EXPECT_LT((out.feet[R].segment_world[1] - (ref.right.c + ref.s_right * ref.n)).norm(), 1e-9);

    const double tc = ref.t(zc);
    if (tc >= 0.0 && tc <= 1.0) {
      EXPECT_EQ(out.flags & kZmpOutsideBand, 0u);
      // Feasible set: the reduced hull; nearest point of it.
      EXPECT_TRUE(ref.inHull(zs, 1e-9));
      EXPECT_NEAR((zs - zc).norm(), ref.hullDistance(zc), 1e-9);
      if (ref.inHull(zc, -1e-9)) {
        ++unchanged;
        EXPECT_LT((zs - zc).norm(), 1e-12);
        EXPECT_FALSE(out.projected());
      } else if (!ref.inHull(zc, 1e-9)) {
        ++projected_in_band;
        EXPECT_TRUE(out.projected());
      }
      // CoPs on (L) and (R); split of eq. (12).
      EXPECT_LT(std::abs((out.feet[L].cop_world - ref.left.c).dot(ref.u)), 1e-9);
      EXPECT_LT(std::abs((out.feet[R].cop_world - ref.right.c).dot(ref.u)), 1e-9);
      const double t = std::clamp(ref.t(zs), 0.0, 1.0);
      EXPECT_NEAR(out.feet[L].weight_ratio, t, 1e-9);
      // Minimum ankle torques: the paper's (12), read with |P_R P^o| in the ratio, when its
      // CoPs are inside the feet; otherwise no other admissible pair has smaller torques.
      const double mg = kMass * kG;
      const Vector2d mid = 0.5 * (ref.left.c + ref.right.c);
      const double a_l = (out.feet[L].cop_world - ref.left.c).dot(ref.n);
      const double a_r = (out.feet[R].cop_world - ref.right.c).dot(ref.n);
      if (t > 0.02 && t < 0.98) {
        const Vector2d paper_l = mid + (zs - ref.right.c) * (0.5 * ref.d) / (t * ref.d);
        const Vector2d paper_r = mid + (zs - ref.left.c) * (0.5 * ref.d) / ((1.0 - t) * ref.d);
        const double pa_l = (paper_l - ref.left.c).dot(ref.n);
        const double pa_r = (paper_r - ref.right.c).dot(ref.n);
        EXPECT_LT(std::abs((paper_l - ref.left.c).dot(ref.u)), 1e-9) << "paper CoP_L on (L)";
        EXPECT_LT(std::abs((paper_r - ref.right.c).dot(ref.u)), 1e-9) << "paper CoP_R on (R)";
        if (std::abs(pa_l) <= ref.s_left && std::abs(pa_r) <= ref.s_right) {
          ++paper_solution;
          EXPECT_LT((out.feet[L].cop_world - paper_l).norm(), 1e-9);
          EXPECT_LT((out.feet[R].cop_world - paper_r).norm(), 1e-9);
        } else {
          ++clamped;
        }
        const double cost = std::pow(mg * t * a_l, 2) + std::pow(mg * (1.0 - t) * a_r, 2);
        const double s = ref.lateral(zs);
        for (int j = 0; j <= 200; ++j) {
          const double alt_l = ref.s_left * (2.0 * j / 200.0 - 1.0);
          const double alt_r = (s - t * alt_l) / (1.0 - t);
          if (std::abs(alt_r) > ref.s_right) continue;
          const double alt_cost = std::pow(mg * t * alt_l, 2) + std::pow(mg * (1.0 - t) * alt_r, 2);
          EXPECT_GE(alt_cost, cost - 1e-9 * mg * mg * 1e-2);
        }
      }
    } else {
      ++outside_band;
      const bool to_left = tc > 1.0;
      const std::size_t ia = to_left ? L : R, ib = to_left ? R : L;
      EXPECT_NE(out.flags & kZmpOutsideBand, 0u);
      EXPECT_EQ(out.feet[ia].weight_ratio, 1.0);
      EXPECT_EQ(out.feet[ib].weight_ratio, 0.0);
      EXPECT_LT((out.feet[ia].cop_world - zs).norm(), 1e-12);
      EXPECT_LT((out.feet[ib].cop_world - in.feet[ib].center_world).norm(), 1e-9);
      EXPECT_TRUE(ref.inCap(to_left, zs, 1e-9));
      const double ours = (zs - zc).norm();
      const double sampled = ref.capDistanceSampled(to_left, zc);
      EXPECT_LE(ours, sampled + 1e-12);
      EXPECT_GE(ours, sampled - 1e-4);  // sampling step ~0.1 mm
      if (ref.inCap(to_left, zc, -1e-9)) {
        EXPECT_LT(ours, 1e-12);
        EXPECT_FALSE(out.projected());
      }
    }
  }
  // The random stances exercised every branch.
  EXPECT_GT(unchanged, samples / 20);
  EXPECT_GT(projected_in_band, samples / 20);
  EXPECT_GT(outside_band, samples / 20);
  EXPECT_GT(paper_solution, samples / 50);
  EXPECT_GT(clamped, samples / 50);
}

TEST(ForceDistribution, SingleSupportPropertiesOverRandomStances) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(42);
  int inside = 0, projected = 0;
  for (int k = 0; k < 3000; ++k) {
    const StancePhase phase = k % 2 ? StancePhase::LeftSupport : StancePhase::RightSupport;
    const std::size_t is = phase == StancePhase::LeftSupport ? L : R, io = is == L ? R : L;
    DistributionInput in = randomStance(rng, phase);
    // Control ZMP around the support foot, inside it about a third of the time.
    std::uniform_real_distribution<double> uni(-0.2, 0.2);
    in.zmp_control_world = in.feet[is].center_world + Vector2d(uni(rng), uni(rng));
    const DistributionOutput out = dist.distribute(in);
    SCOPED_TRACE(k);
    ASSERT_EQ(out.flags & kDistributionDegenerateMask, 0u);
    expectEquilibrium(in, out, "ssp");
    const RefFoot foot{in.feet[is].center_world, in.feet[is].yaw_rad};
    EXPECT_LT((out.zmp_feasible_world - foot.nearest(in.zmp_control_world)).norm(), 1e-9);
    EXPECT_EQ(out.feet[is].weight_ratio, 1.0);
    EXPECT_EQ(out.feet[io].weight_ratio, 0.0);
    EXPECT_EQ(out.feet[io].force_world, Vector3d::Zero());
    EXPECT_EQ(out.feet[is].force_world, out.force_world);
    EXPECT_LT((out.feet[is].cop_world - out.zmp_feasible_world).norm(), 1e-12);
    EXPECT_LT((out.feet[io].cop_world - in.feet[io].center_world).norm(), 1e-9);
    const bool in_foot = foot.inside(in.zmp_control_world, 0.0);
    (in_foot ? inside : projected)++;
    EXPECT_EQ(out.projected(), !in_foot);
  }
  EXPECT_GT(inside, 300);
  EXPECT_GT(projected, 300);
}

TEST(ForceDistribution, ResultDoesNotDependOnDistanceFromOrigin) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(5);
  for (int k = 0; k < 500; ++k) {
    DistributionInput near = randomStance(rng, static_cast<StancePhase>(k % 3));
    const Vector2d base = near.feet[R].center_world;
    for (auto& f : near.feet) f.center_world -= base;
    near.zmp_control_world -= base;
    near.com_pos_world.head<2>() -= base;
    DistributionInput far = near;
    const Vector2d offset(-3.0e4, 7.0e4);
    for (auto& f : far.feet) f.center_world += offset;
    far.zmp_control_world += offset;
    far.com_pos_world.head<2>() += offset;
    const DistributionOutput a = dist.distribute(near), b = dist.distribute(far);
    EXPECT_EQ(a.flags, b.flags);
    EXPECT_LT((a.zmp_feasible_world + offset - b.zmp_feasible_world).norm(), 1e-9);
    EXPECT_LT((a.force_world - b.force_world).norm(), 1e-7);
    for (std::size_t i : {L, R}) {
      EXPECT_LT((a.feet[i].cop_world + offset - b.feet[i].cop_world).norm(), 1e-9);
      EXPECT_LT((a.feet[i].force_world - b.feet[i].force_world).norm(), 1e-7);
    }
  }
}

// Side by side, 0.2 m apart, at x = 100 m: (L) and (R) are the lines y = +-0.1 along x,
// u = +y, n = -x. Values worked by hand from (12) and the IV-B equations.
DistributionInput sideBySide(const Vector2d& zmp) {
  DistributionInput in;
  in.phase = StancePhase::DoubleSupport;
  in.feet[L].center_world = {100.0, 0.1};
  in.feet[R].center_world = {100.0, -0.1};
  in.zmp_control_world = zmp;
  in.com_pos_world = {100.0, 0.0, 0.78};
  in.omega_sq = kOmegaSq;
  in.mass_kg = kMass;
  return in;
}

// Whole hull (not the paper's): over random stances the same equilibrium, CoPs in their
// soles, a feasible ZMP never farther from the control ZMP than the paper's, and the
// control ZMP kept whenever it is in the soles' hull (parallel feet).
TEST(ForceDistribution, WholeHullKeepsEquilibriumAndReachesFurther) {
  ForceDistributionConfig config;
  config.sole_half_length_m = kHl;
  config.sole_half_width_m = kHw;
  config.gravity_mps2 = kG;
  const ForceDistributor paper(config);
  config.whole_hull = true;
  const ForceDistributor whole(config);
  std::mt19937 rng(20261217);
  int kept_outside_reduced = 0;
  for (int k = 0; k < 3000; ++k) {
    DistributionInput in = randomStance(rng, StancePhase::DoubleSupport);
    if (k % 2 == 0) in.feet[R].yaw_rad = in.feet[L].yaw_rad;  // parallel feet half the time
    const DistributionOutput a = paper.distribute(in);
    const DistributionOutput b = whole.distribute(in);
    if (b.flags & kCoincidentFeet) continue;
    expectEquilibrium(in, b, "whole hull");
    const double da = (a.zmp_feasible_world - in.zmp_control_world).norm();
    const double db = (b.zmp_feasible_world - in.zmp_control_world).norm();
    if (in.feet[R].yaw_rad == in.feet[L].yaw_rad) {
      // Parallel soles: the area is their whole hull, a superset of the paper's.
      EXPECT_LE(db, da + 1e-9) << k;
      const g2::ConvexPolygon hull = g2::convexHull(
          g2::makeRectangle(in.feet[L].center_world, in.feet[L].yaw_rad, kHl, kHw),
          g2::makeRectangle(in.feet[R].center_world, in.feet[R].yaw_rad, kHl, kHw));
      if (g2::contains(hull, in.zmp_control_world, -1e-9)) {
        EXPECT_LT(db, 1e-9) << k;
        if (da > 1e-6) ++kept_outside_reduced;
      }
    }
  }
  EXPECT_GT(kept_outside_reduced, 10);  // the case it is for does occur in the sample
}

// A foot 25 cm ahead and 12 cm aside (a step adjusted forward): a ZMP beside the back
// foot's toe, in the soles' hull but outside the paper's reduced hull, is kept, with the
// weight shared and both CoPs inside their soles.
TEST(ForceDistribution, WholeHullHoldsAZmpBesideADiagonalStance) {
  ForceDistributionConfig config;
  config.sole_half_length_m = kHl;
  config.sole_half_width_m = kHw;
  config.gravity_mps2 = kG;
  DistributionInput in;
  in.phase = StancePhase::DoubleSupport;
  in.feet[R].center_world = {0.067, -0.08};
  in.feet[L].center_world = {0.317, 0.04};
  in.zmp_control_world = {0.20, -0.125};
  in.com_pos_world = {0.2, -0.08, 0.83};
  in.omega_sq = kOmegaSq;
  in.mass_kg = kMass;
  const DistributionOutput paper = ForceDistributor(config).distribute(in);
  EXPECT_GT((paper.zmp_feasible_world - in.zmp_control_world).norm(), 0.02);
  config.whole_hull = true;
  const DistributionOutput whole = ForceDistributor(config).distribute(in);
  expectEquilibrium(in, whole, "diagonal");
  EXPECT_LT((whole.zmp_feasible_world - in.zmp_control_world).norm(), 1e-12);
  EXPECT_GT(whole.feet[L].weight_ratio, 0.05);
  EXPECT_GT(whole.feet[R].weight_ratio, 0.05);
}

TEST(ForceDistribution, NominalStanceSplitsHalfAndHalfAtFootCentres) {
  const DistributionOutput out = makeDistributor().distribute(sideBySide({100.0, 0.0}));
  EXPECT_EQ(out.flags, 0u);
  for (std::size_t i : {L, R}) {
    EXPECT_NEAR(out.feet[i].force_world.z(), 0.5 * kMass * kG, 1e-9);
    EXPECT_LT(out.feet[i].cop_sole.norm(), 1e-12);
  }
  EXPECT_LT(out.force_world.head<2>().norm(), 1e-9);
}

TEST(ForceDistribution, HandWorkedDoubleSupport) {
  const ForceDistributor dist = makeDistributor();
  const double mg = kMass * kG;
  {
    // t = 0.75, lateral offset 0.05 forward: equal torques give a_L = 0.025/0.75 and
    // a_R = 0.025/0.25 forward of the centres.
    const DistributionOutput out = dist.distribute(sideBySide({100.05, 0.05}));
    EXPECT_EQ(out.flags, 0u);
    EXPECT_NEAR(out.feet[L].force_world.z(), 0.75 * mg, 1e-9);
    EXPECT_NEAR(out.feet[R].force_world.z(), 0.25 * mg, 1e-9);
    EXPECT_LT((out.feet[L].cop_world - Vector2d(100.0 + 0.025 / 0.75, 0.1)).norm(), 1e-12);
    EXPECT_LT((out.feet[R].cop_world - Vector2d(100.1, -0.1)).norm(), 1e-12);
    // Horizontal force of (11) towards the COM, shared 3:1.
    EXPECT_NEAR(out.force_world.x(), kMass * kOmegaSq * -0.05, 1e-9);
    EXPECT_NEAR(out.feet[L].force_world.x(), 0.75 * out.force_world.x(), 1e-9);
  }
  {
    // t = 0.25, 0.1 forward: the paper's a_L = 0.05/0.25 = 0.2 would leave the foot; the
    // left CoP stops at the toe (0.112) and the right one makes up the rest:
    // 0.25 * 0.112 + 0.75 * a_R = 0.1.
    const DistributionOutput out = dist.distribute(sideBySide({100.1, -0.05}));
    EXPECT_EQ(out.flags, 0u);
    EXPECT_NEAR(out.feet[L].weight_ratio, 0.25, 1e-12);
    EXPECT_LT((out.feet[L].cop_world - Vector2d(100.112, 0.1)).norm(), 1e-12);
    EXPECT_LT((out.feet[R].cop_world - Vector2d(100.0 + (0.1 - 0.25 * 0.112) / 0.75, -0.1)).norm(), 1e-12);
  }
  {
    // Beyond (L), outside the foot: projected onto the left sole's outer half; all on it.
    const DistributionOutput out = dist.distribute(sideBySide({100.0, 0.25}));
    EXPECT_EQ(out.flags, kZmpProjected | kZmpOutsideBand);
    EXPECT_LT((out.zmp_feasible_world - Vector2d(100.0, 0.1 + kHw)).norm(), 1e-12);
    EXPECT_EQ(out.feet[L].weight_ratio, 1.0);
    EXPECT_LT((out.feet[L].cop_world - out.zmp_feasible_world).norm(), 1e-12);
  }
  {
    // Beyond (R) but inside the right foot: kept, all on the right foot.
    const DistributionOutput out = dist.distribute(sideBySide({99.95, -0.13}));
    EXPECT_EQ(out.flags, kZmpOutsideBand);
    EXPECT_LT((out.zmp_feasible_world - Vector2d(99.95, -0.13)).norm(), 1e-12);
    EXPECT_EQ(out.feet[R].weight_ratio, 1.0);
    EXPECT_LT((out.feet[R].cop_sole - Vector2d(-0.05, -0.03)).norm(), 1e-12);
  }
  {
    // In the band, ahead of both feet: projected onto the front edge of the reduced hull.
    const DistributionOutput out = dist.distribute(sideBySide({100.3, 0.02}));
    EXPECT_EQ(out.flags, kZmpProjected);
    EXPECT_LT((out.zmp_feasible_world - Vector2d(100.112, 0.02)).norm(), 1e-12);
    EXPECT_LT((out.feet[L].cop_world - Vector2d(100.112, 0.1)).norm(), 1e-12);
    EXPECT_LT((out.feet[R].cop_world - Vector2d(100.112, -0.1)).norm(), 1e-12);
  }
}

TEST(ForceDistribution, ContinuousAcrossLineL) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(77);
  for (int k = 0; k < 300; ++k) {
    DistributionInput in = randomStance(rng, StancePhase::DoubleSupport);
    const RefDsp ref(in);
    if (ref.d < 0.05) continue;
    const bool left_side = k % 2 == 0;
    const RefFoot& f = left_side ? ref.left : ref.right;
    const double a = (left_side ? ref.s_left : ref.s_right) *
                     std::uniform_real_distribution<double>(-0.99, 0.99)(rng);
    const Vector2d on_line = f.c + a * ref.n;
    const double out_sign = left_side ? 1.0 : -1.0;
    in.zmp_control_world = on_line - out_sign * 1e-9 * ref.u;
    const DistributionOutput inside = dist.distribute(in);
    in.zmp_control_world = on_line + out_sign * 1e-9 * ref.u;
    const DistributionOutput outside = dist.distribute(in);
    EXPECT_EQ(inside.flags & kZmpOutsideBand, 0u);
    EXPECT_NE(outside.flags & kZmpOutsideBand, 0u);
    EXPECT_LT((inside.zmp_feasible_world - outside.zmp_feasible_world).norm(), 1e-8);
    for (std::size_t i : {L, R}) {
      EXPECT_NEAR(inside.feet[i].weight_ratio, outside.feet[i].weight_ratio, 1e-7);
      if (inside.feet[i].weight_ratio > 0.5) {
        EXPECT_LT((inside.feet[i].cop_world - outside.feet[i].cop_world).norm(), 1e-8);
      }
    }
  }
}

TEST(ForceDistribution, MarginShrinksTheSoles) {
  const double margin = 0.01;
  const ForceDistributor dist = makeDistributor(margin);
  EXPECT_DOUBLE_EQ(dist.effectiveHalfLength(), kHl - margin);
  EXPECT_DOUBLE_EQ(dist.effectiveHalfWidth(), kHw - margin);
  std::mt19937 rng(8);
  for (int k = 0; k < 1000; ++k) {
    const DistributionInput in = randomStance(rng, static_cast<StancePhase>(k % 3));
    const DistributionOutput out = dist.distribute(in);
    for (std::size_t i : {L, R}) {
      if (out.feet[i].weight_ratio == 0.0) continue;
      const Vector2d c = out.feet[i].cop_sole;
      EXPECT_LE(std::abs(c.x()), kHl - margin + 1e-9);
      EXPECT_LE(std::abs(c.y()), kHw - margin + 1e-9);
    }
  }
}

TEST(ForceDistribution, CoincidentFeetGiveAFlaggedFeasibleSplit) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    DistributionInput in = randomStance(rng, StancePhase::DoubleSupport);
    in.feet[R].center_world = in.feet[L].center_world + (k % 2 ? 0.0 : 1e-6) * Vector2d(uni(rng), uni(rng));
    const DistributionOutput out = dist.distribute(in);
    EXPECT_NE(out.flags & kCoincidentFeet, 0u);
    EXPECT_TRUE(out.degenerate());
    expectEquilibrium(in, out, "coincident");
    EXPECT_DOUBLE_EQ(out.feet[L].weight_ratio, 0.5);
    for (std::size_t i : {L, R}) {
      const RefFoot f{in.feet[i].center_world, in.feet[i].yaw_rad};
      EXPECT_TRUE(f.inside(out.zmp_feasible_world, 1e-9));
    }
  }
}

TEST(ForceDistribution, NonFiniteOrInvalidInputsGiveFiniteFlaggedOutput) {
  const ForceDistributor dist = makeDistributor();
  std::mt19937 rng(21);
  for (int phase = 0; phase < 3; ++phase) {
    for (double bad : {kNan, kInf, -kInf}) {
      const DistributionInput good = randomStance(rng, static_cast<StancePhase>(phase));
      // Every scalar field in turn.
      for (int field = 0; field < 11; ++field) {
        DistributionInput in = good;
        switch (field) {
          case 0: in.feet[L].center_world.x() = bad; break;
          case 1: in.feet[L].center_world.y() = bad; break;
          case 2: in.feet[L].yaw_rad = bad; break;
          case 3: in.feet[R].center_world.x() = bad; break;
          case 4: in.feet[R].yaw_rad = bad; break;
          case 5: in.zmp_control_world.x() = bad; break;
          case 6: in.zmp_control_world.y() = bad; break;
          case 7: in.com_pos_world.x() = bad; break;
          case 8: in.com_pos_world.y() = bad; break;
          case 9: in.omega_sq = bad; break;
          case 10: in.mass_kg = bad; break;
        }
        const DistributionOutput out = dist.distribute(in);
        SCOPED_TRACE(::testing::Message() << "phase " << phase << " field " << field << " value " << bad);
        EXPECT_TRUE(allFinite(out));
        const bool swing_foot = (phase == 1 && field >= 3 && field <= 4) || (phase == 2 && field <= 2);
        if (swing_foot) {
          // The swing foot's pose does not matter in SSP.
          EXPECT_FALSE(out.degenerate());
          expectEquilibrium(in, out, "swing foot garbage");
        } else {
          EXPECT_TRUE(out.degenerate());
        }
      }
    }
  }
}

TEST(ForceDistribution, DegenerateCasesHaveMeaningfulFallbacks) {
  const ForceDistributor dist = makeDistributor();
  {
    // Unknown control ZMP: nominal distribution, Mg/2 at each foot centre.
    DistributionInput in = sideBySide({kNan, 0.0});
    const DistributionOutput out = dist.distribute(in);
    EXPECT_EQ(out.flags, kNonFiniteZmp);
    for (std::size_t i : {L, R}) {
      EXPECT_NEAR(out.feet[i].weight_ratio, 0.5, 1e-12);
      EXPECT_LT((out.feet[i].cop_world - in.feet[i].center_world).norm(), 1e-12);
    }
  }
  {
    // Unusable COM: vertical force only.
    DistributionInput in = sideBySide({100.05, 0.0});
    in.omega_sq = -1.0;
    const DistributionOutput out = dist.distribute(in);
    EXPECT_EQ(out.flags, kNonFiniteCom);
    EXPECT_EQ(out.force_world.head<2>(), Vector2d::Zero());
    EXPECT_NEAR(out.force_world.z(), kMass * kG, 1e-9);
  }
  for (double mass : {0.0, -39.0, kNan}) {
    DistributionInput in = sideBySide({100.05, 0.0});
    in.mass_kg = mass;
    const DistributionOutput out = dist.distribute(in);
    EXPECT_EQ(out.flags, kInvalidMass);
    EXPECT_EQ(out.force_world, Vector3d::Zero());
    EXPECT_NEAR(out.feet[L].weight_ratio, 0.5, 1e-12);  // geometry still meaningful
  }
  {
    DistributionInput in = sideBySide({100.0, 0.0});
    in.phase = static_cast<StancePhase>(7);
    const DistributionOutput out = dist.distribute(in);
    EXPECT_EQ(out.flags, kInvalidPhase);
    EXPECT_TRUE(allFinite(out));
  }
  {
    // Finite but overflowing inputs.
    DistributionInput in = sideBySide({0.0, 0.0});
    in.feet[L].center_world = {1.7e308, 0.0};
    in.feet[R].center_world = {-1.7e308, 0.0};
    const DistributionOutput out = dist.distribute(in);
    EXPECT_NE(out.flags & kNonFiniteResult, 0u);
    EXPECT_TRUE(allFinite(out));
  }
  {
    const ForceDistributor uninitialized;
    const DistributionOutput out = uninitialized.distribute(sideBySide({100.0, 0.0}));
    EXPECT_EQ(out.flags, kNotInitialized);
    EXPECT_TRUE(allFinite(out));
  }
}

TEST(ForceDistribution, HoldsTheLastValidOutputWhenAsked) {
  const ForceDistributor dist = makeDistributor();
  const DistributionOutput last = dist.distribute(sideBySide({100.05, 0.05}));
  DistributionInput in = sideBySide({100.05, 0.05});
  in.feet[L].yaw_rad = kNan;
  const DistributionOutput held = dist.distribute(in, last);
  EXPECT_EQ(held.flags, kNonFiniteFoot | kHeldLastValid);
  EXPECT_EQ(held.zmp_feasible_world, last.zmp_feasible_world);
  EXPECT_EQ(held.feet[L].cop_world, last.feet[L].cop_world);
  // A usable input is not replaced.
  const DistributionOutput fresh = dist.distribute(sideBySide({100.0, 0.0}), last);
  EXPECT_EQ(fresh.flags, 0u);
  EXPECT_NEAR(fresh.feet[L].weight_ratio, 0.5, 1e-12);
}

TEST(ForceDistribution, InitRejectsBadConfiguration) {
  ForceDistributor dist;
  ForceDistributionConfig config;
  EXPECT_NO_THROW(dist.init(config));
  auto expect_throw = [&](auto edit) {
    ForceDistributionConfig c;
    edit(c);
    EXPECT_THROW(ForceDistributor{c}, std::invalid_argument);
  };
  expect_throw([](ForceDistributionConfig& c) { c.sole_half_length_m = -0.1; });
  expect_throw([](ForceDistributionConfig& c) { c.sole_half_width_m = kNan; });
  expect_throw([](ForceDistributionConfig& c) { c.sole_margin_m = 0.065; });
  expect_throw([](ForceDistributionConfig& c) { c.sole_margin_m = -0.01; });
  expect_throw([](ForceDistributionConfig& c) { c.gravity_mps2 = 0.0; });
  expect_throw([](ForceDistributionConfig& c) { c.min_foot_distance_m = 0.0; });
  const ForceDistributionConfig from_sole = ForceDistributionConfig::fromSole(SoleGeometry{}, 0.005);
  EXPECT_DOUBLE_EQ(from_sole.sole_half_length_m, SoleGeometry{}.half_length_m);
  EXPECT_DOUBLE_EQ(from_sole.sole_margin_m, 0.005);
}

}  // namespace
}  // namespace softwalk
