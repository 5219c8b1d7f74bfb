#include "softwalk/force_distribution.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace softwalk {

namespace g2 = geometry2d;

namespace {

// Below this weight a foot's CoP is not recovered from its torque (division by ~0); the
// foot carries (almost) nothing, so its CoP is put on its centre.
constexpr double kTinyWeight = 1e-12;

double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

bool footFinite(const FootContact& foot) {
  return foot.center_world.allFinite() && std::isfinite(foot.yaw_rad);
}

bool validPhase(StancePhase phase) {
  const auto v = static_cast<std::uint8_t>(phase);
  return v <= static_cast<std::uint8_t>(StancePhase::RightSupport);
}

// Expresses a local-frame offset from a foot centre in that foot's sole frame.
Eigen::Vector2d toSole(const Eigen::Vector2d& offset_local, double yaw) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  return {c * offset_local.x() + s * offset_local.y(), -s * offset_local.x() + c * offset_local.y()};
}

// The all-zero output of a call that cannot be computed, with the phase's weight ratios.
DistributionOutput zeroFallback(StancePhase phase, std::uint32_t flags) {
  DistributionOutput out;
  out.flags = flags;
  if (phase == StancePhase::LeftSupport) {
    out.feet[static_cast<std::size_t>(index(Side::Left))].weight_ratio = 1.0;
  } else if (phase == StancePhase::RightSupport) {
    out.feet[static_cast<std::size_t>(index(Side::Right))].weight_ratio = 1.0;
  } else {
    out.feet[0].weight_ratio = 0.5;
    out.feet[1].weight_ratio = 0.5;
  }
  return out;
}

bool outputFinite(const DistributionOutput& out) {
  bool ok = out.zmp_feasible_world.allFinite() && out.force_world.allFinite();
  for (const FootDistribution& f : out.feet) {
    ok = ok && f.force_world.allFinite() && f.cop_world.allFinite() && f.cop_sole.allFinite() &&
         std::isfinite(f.weight_ratio) && f.segment_world[0].allFinite() &&
         f.segment_world[1].allFinite();
  }
  return ok;
}

// Everything the phase-specific part computes, in the local frame (origin `origin`).
struct LocalResult {
  Eigen::Vector2d zmp_feasible = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector2d, 2> cop{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  std::array<double, 2> ratio{0.0, 0.0};
  std::array<std::array<Eigen::Vector2d, 2>, 2> segment{};
};

}  // namespace


ForceDistributionConfig ForceDistributionConfig::fromSole(const SoleGeometry& sole,
                                                          double margin_m) {
  ForceDistributionConfig config;
  config.sole_half_length_m = sole.half_length_m;
  config.sole_half_width_m = sole.half_width_m;
  config.sole_margin_m = margin_m;
  return config;
}

ForceDistributor::ForceDistributor(const ForceDistributionConfig& config) { init(config); }

void ForceDistributor::init(const ForceDistributionConfig& config) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("ForceDistributionConfig: " + what);
  };
  require(std::isfinite(config.sole_half_length_m) && config.sole_half_length_m > 0.0,
          "sole_half_length_m must be finite and > 0, got " +
              std::to_string(config.sole_half_length_m));
  require(std::isfinite(config.sole_half_width_m) && config.sole_half_width_m > 0.0,
          "sole_half_width_m must be finite and > 0, got " +
              std::to_string(config.sole_half_width_m));
  require(std::isfinite(config.sole_margin_m) && config.sole_margin_m >= 0.0,
          "sole_margin_m must be finite and >= 0, got " + std::to_string(config.sole_margin_m));
  require(std::isfinite(config.gravity_mps2) && config.gravity_mps2 > 0.0,
          "gravity_mps2 must be finite and > 0, got " + std::to_string(config.gravity_mps2));
  require(std::isfinite(config.min_foot_distance_m) && config.min_foot_distance_m > 0.0,
          "min_foot_distance_m must be finite and > 0, got " +
              std::to_string(config.min_foot_distance_m));
  const double half_length = config.sole_half_length_m - config.sole_margin_m;
  const double half_width = config.sole_half_width_m - config.sole_margin_m;
  // Coincident feet are handled through the intersection of the soles, which must then
  // contain both centres: the remaining sole has to be wider than that distance.
  require(half_length > config.min_foot_distance_m && half_width > config.min_foot_distance_m,
          "sole_margin_m = " + std::to_string(config.sole_margin_m) +
              " leaves no sole (half sizes after the margin must exceed min_foot_distance_m)");
  config_ = config;
  half_length_ = half_length;
  half_width_ = half_width;
  initialized_ = true;
}

geometry2d::ConvexPolygon ForceDistributor::solePolygonWorld(const FootContact& foot) const {
  return g2::makeRectangle(foot.center_world, foot.yaw_rad, half_length_, half_width_);
}

DistributionOutput ForceDistributor::distribute(const DistributionInput& input) const {
  if (!initialized_) return zeroFallback(input.phase, kNotInitialized);
  if (!validPhase(input.phase)) return zeroFallback(StancePhase::DoubleSupport, kInvalidPhase);

  std::uint32_t flags = 0;
  const bool dsp = input.phase == StancePhase::DoubleSupport;
  const Side support = input.phase == StancePhase::RightSupport ? Side::Right : Side::Left;
  const std::size_t il = static_cast<std::size_t>(index(Side::Left));
  const std::size_t ir = static_cast<std::size_t>(index(Side::Right));
  const FootContact& left = input.feet[il];
  const FootContact& right = input.feet[ir];

  if (dsp ? !(footFinite(left) && footFinite(right))
          : !footFinite(input.feet[static_cast<std::size_t>(index(support))])) {
    return zeroFallback(input.phase, kNonFiniteFoot);
  }

  // Local frame: translation only (world axes), origin at the centre of the support. In
  // SSP the swing foot is expressed in it only if its pose is finite.
  const Eigen::Vector2d origin =
      dsp ? Eigen::Vector2d(right.center_world + 0.5 * (left.center_world - right.center_world))
          : input.feet[static_cast<std::size_t>(index(support))].center_world;
  std::array<Eigen::Vector2d, 2> center_local{};
  std::array<bool, 2> center_known{};
  for (std::size_t i = 0; i < 2; ++i) {
    center_known[i] = footFinite(input.feet[i]);
    center_local[i] = center_known[i] ? Eigen::Vector2d(input.feet[i].center_world - origin)
                                      : Eigen::Vector2d::Zero();
  }

  Eigen::Vector2d zmp_control = Eigen::Vector2d::Zero();  // support centre if unusable
  if (input.zmp_control_world.allFinite()) {
    zmp_control = input.zmp_control_world - origin;
  } else {
    flags |= kNonFiniteZmp;
  }

  LocalResult r;
  bool inside = false;
  if (!dsp) {
    // SSP (IV-B): nearest point of the support foot; all force on it.
    const std::size_t is = static_cast<std::size_t>(index(support));
    const std::size_t io = is == il ? ir : il;
    const g2::ConvexPolygon foot =
        g2::makeRectangle(center_local[is], input.feet[is].yaw_rad, half_length_, half_width_);
    r.zmp_feasible = g2::nearestPoint(foot, zmp_control, &inside);
    r.ratio[is] = 1.0;
    r.cop[is] = r.zmp_feasible;
    // The swing foot carries nothing; its CoP sits at its centre (or the support's when its
    // pose is unknown) so that every output stays a meaningful point.
    r.cop[io] = center_local[io];
    for (std::size_t i = 0; i < 2; ++i) r.segment[i] = {center_local[i], center_local[i]};
  } else {
    const Eigen::Vector2d& p_left = center_local[il];
    const Eigen::Vector2d& p_right = center_local[ir];
    const g2::ConvexPolygon foot_left =
        g2::makeRectangle(p_left, left.yaw_rad, half_length_, half_width_);
    const g2::ConvexPolygon foot_right =
        g2::makeRectangle(p_right, right.yaw_rad, half_length_, half_width_);
    const Eigen::Vector2d delta = p_left - p_right;
    const double distance = delta.norm();

    if (!(distance >= config_.min_foot_distance_m)) {
      // Coincident feet: no lines (L), (R). Any point of both soles is a CoP both feet can
      // take, so the ZMP goes to the nearest such point and the weight is halved.
      flags |= kCoincidentFeet;
      const g2::ConvexPolygon common = g2::intersect(foot_left, foot_right);
      r.ratio = {0.5, 0.5};
      if (common.size >= 3) {
        r.zmp_feasible = g2::nearestPoint(common, zmp_control, &inside);
        r.cop = {r.zmp_feasible, r.zmp_feasible};
      } else {
        r.zmp_feasible = 0.5 * (p_left + p_right);
        r.cop = {p_left, p_right};
        inside = (r.zmp_feasible - zmp_control).norm() == 0.0;
      }
      for (std::size_t i = 0; i < 2; ++i) r.segment[i] = {center_local[i], center_local[i]};
    } else {
      const Eigen::Vector2d u = delta / distance;     // from P_R to P_L
      const Eigen::Vector2d n = g2::perpendicular(u);  // direction of (L) and (R)
      // [P_i^1, P_i^2] = line (i) inside foot i, as offsets along n from P_i. The lines go
      // through the foot centres, so both intervals contain 0.
      double l_min = 0.0, l_max = 0.0, r_min = 0.0, r_max = 0.0;
      if (!g2::clipLine(foot_left, p_left, n, &l_min, &l_max)) l_min = l_max = 0.0;
      if (!g2::clipLine(foot_right, p_right, n, &r_min, &r_max)) r_min = r_max = 0.0;
      r.segment[il] = {p_left + l_min * n, p_left + l_max * n};
      r.segment[ir] = {p_right + r_min * n, p_right + r_max * n};

      const double t_control = (zmp_control - p_right).dot(u) / distance;
      if (config_.whole_hull) {
        // Not the paper's: the whole hull of the soles (see the header). K = the CoP
        // offsets both soles can take about their centres; every P = t CoP_L + (1 - t)
        // CoP_R with both CoPs at the same offset P - (P_R + t (P_L - P_R)) in K.
        const g2::ConvexPolygon K =
            g2::intersect(g2::makeRectangle(Eigen::Vector2d::Zero(), left.yaw_rad, half_length_, half_width_),
                          g2::makeRectangle(Eigen::Vector2d::Zero(), right.yaw_rad, half_length_, half_width_));
        const g2::ConvexPolygon area = g2::convexHull(g2::translated(K, p_right), g2::translated(K, p_left));
        r.zmp_feasible = g2::nearestPoint(area, zmp_control, &inside);
        const Eigen::Vector2d rel = r.zmp_feasible - p_right;
        // The weights that keep the offset in K, an interval; eq. (12)'s split clamped to it.
        const double t_split = clamp(rel.dot(u) / distance, 0.0, 1.0);
        double s_min = 1.0, s_max = 0.0;
        const bool met = g2::clipLine(K, rel, -delta, &s_min, &s_max);
        const double lo = std::max(0.0, s_min), hi = std::min(1.0, s_max);
        double t = t_split;
        if (met && lo <= hi) {
          t = clamp(t_split, lo, hi);
        } else {
          // A feasible ZMP on the area's edge meets K in a point: rounding can lose it.
          // The weight whose offset is nearest to K (a convex function of t), by golden
          // section, then the ZMP moved onto it (by the rounding error only).
          double a = 0.0, b = 1.0;
          auto gap = [&](double w) {
            const Eigen::Vector2d o = rel - w * delta;
            return (g2::nearestPoint(K, o) - o).squaredNorm();
          };
          constexpr double kGolden = 0.6180339887498949;
          for (int it = 0; it < 60; ++it) {
            const double m1 = b - kGolden * (b - a), m2 = a + kGolden * (b - a);
            if (gap(m1) <= gap(m2)) b = m2; else a = m1;
          }
          t = 0.5 * (a + b);
          r.zmp_feasible = p_right + t * delta + g2::nearestPoint(K, rel - t * delta);
        }
        const Eigen::Vector2d offset = r.zmp_feasible - (p_right + t * delta);
        r.ratio[il] = t;
        r.ratio[ir] = 1.0 - t;
        r.cop[il] = p_left + offset;
        r.cop[ir] = p_right + offset;
      } else if (t_control > 1.0 || t_control < 0.0) {
        // Beyond (L) or (R): SSP-like projection onto that foot's part beyond its line, so
        // that the split of (12), clamp(t, 0, 1), gives it the whole force.
        flags |= kZmpOutsideBand;
        const bool to_left = t_control > 1.0;
        const std::size_t ia = to_left ? il : ir;
        const std::size_t ib = to_left ? ir : il;
        const g2::ConvexPolygon cap =
            to_left ? g2::clipHalfPlane(foot_left, -u, -u.dot(p_left))
                    : g2::clipHalfPlane(foot_right, u, u.dot(p_right));
        r.zmp_feasible = g2::nearestPoint(cap, zmp_control, &inside);
        r.ratio[ia] = 1.0;
        r.cop[ia] = r.zmp_feasible;
        r.cop[ib] = center_local[ib];
      } else {
        // Between (L) and (R): nearest point of the reduced hull (P_R^1, P_L^1, P_L^2, P_R^2),
        // counter-clockwise since n is u rotated by +90 deg.
        g2::ConvexPolygon hull;
        hull.push(r.segment[ir][0]);
        hull.push(r.segment[il][0]);
        hull.push(r.segment[il][1]);
        hull.push(r.segment[ir][1]);
        r.zmp_feasible = g2::nearestPoint(hull, zmp_control, &inside);

        // Eq. (12): F_L^z / Mg = |P_R P^o| / |P_R P_L|.
        const Eigen::Vector2d rel = r.zmp_feasible - p_right;
        const double t = clamp(rel.dot(u) / distance, 0.0, 1.0);
        const double s = rel.dot(n);
        // CoP offsets a_i along (i): t a_L + (1 - t) a_R = s (IV-B ZMP equations across
        // u). Minimum ankle torques, in torque form tau_L = t a_L, tau_R = (1 - t) a_R
        // (per unit Mg): tau_L = tau_R = s / 2 (the paper's (12)), clamped so both CoPs
        // stay on their segments [P_i^1, P_i^2].
        double lo = t * l_min;
        double hi = t * l_max;
        const double lo_from_right = s - (1.0 - t) * r_max;
        const double hi_from_right = s - (1.0 - t) * r_min;
        if (lo_from_right > lo) lo = lo_from_right;
        if (hi_from_right < hi) hi = hi_from_right;
        const double tau_left = lo <= hi ? clamp(0.5 * s, lo, hi) : 0.5 * (lo + hi);
        const double tau_right = s - tau_left;
        const double a_left = t > kTinyWeight ? clamp(tau_left / t, l_min, l_max) : 0.0;
        const double a_right =
            (1.0 - t) > kTinyWeight ? clamp(tau_right / (1.0 - t), r_min, r_max) : 0.0;
        r.ratio[il] = t;
        r.ratio[ir] = 1.0 - t;
        r.cop[il] = p_left + a_left * n;
        r.cop[ir] = p_right + a_right * n;
      }
    }
  }
  if (!inside) flags |= kZmpProjected;

  // Eq. (11) at the feasible ZMP (see the header for why).
  const bool mass_ok = std::isfinite(input.mass_kg) && input.mass_kg > 0.0;
  if (!mass_ok) flags |= kInvalidMass;
  const double mass = mass_ok ? input.mass_kg : 0.0;
  const Eigen::Vector2d com_xy = input.com_pos_world.head<2>();
  const bool com_ok =
      com_xy.allFinite() && std::isfinite(input.omega_sq) && input.omega_sq >= 0.0;
  if (!com_ok) flags |= kNonFiniteCom;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  if (com_ok) force.head<2>() = mass * input.omega_sq * ((com_xy - origin) - r.zmp_feasible);
  force.z() = mass * config_.gravity_mps2;

  DistributionOutput out;
  out.flags = flags;
  out.zmp_feasible_world = origin + r.zmp_feasible;
  out.force_world = force;
  for (std::size_t i = 0; i < 2; ++i) {
    FootDistribution& foot = out.feet[i];
    foot.weight_ratio = r.ratio[i];
    foot.force_world = r.ratio[i] * force;  // horizontal shared like the vertical force
    foot.cop_world = origin + r.cop[i];
    foot.cop_sole =
        center_known[i] ? toSole(r.cop[i] - center_local[i], input.feet[i].yaw_rad)
                        : Eigen::Vector2d::Zero();
    foot.segment_world = {origin + r.segment[i][0], origin + r.segment[i][1]};
  }
  if (!outputFinite(out)) return zeroFallback(input.phase, flags | kNonFiniteResult);
  return out;
}

DistributionOutput ForceDistributor::distribute(const DistributionInput& input,
                                                const DistributionOutput& last_valid) const {
  constexpr std::uint32_t kUnusable =
      kNotInitialized | kInvalidPhase | kNonFiniteFoot | kNonFiniteResult;
  DistributionOutput out = distribute(input);
  if ((out.flags & kUnusable) == 0 || !outputFinite(last_valid)) return out;
  DistributionOutput held = last_valid;
  held.flags = out.flags | kHeldLastValid;
  return held;
}

}  // namespace softwalk
