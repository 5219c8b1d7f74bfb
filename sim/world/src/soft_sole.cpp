// The soft sole's pads and what they add up to (world.hpp: SoleKind::SoftPads).
//
// Calibration (Winkler foundation): a thin elastic layer of Young's modulus E and thickness
// h pressed by a rigid plate responds, point by point, with the pressure p = E u / h to the
// local compression u (lateral coupling inside the foam neglected). Giving pad i the share
// A_i of the sole area and the spring k_i = E A_i / h at (x_i, y_i) gives, for a plate
// displacement u = u0 + phi_x y - phi_y x:
//   vertical  k_z     = sum k_i              = E A / h  when the shares tile the sole
//   roll      k_roll  = sum k_i (y_i - yc)^2 -> E l w^3 / (12 h)
//   pitch     k_pitch = sum k_i (x_i - xc)^2 -> E w l^3 / (12 h)
// i.e. the sums are quadrature rules for the integrals of 1, y^2, x^2 over the rectangle.
//   PadLayout::Cells: n equal cells per axis, a pad at each centre (the midpoint rule):
//     mean y_i^2 = w^2 (1 - 1/n^2) / 12, softer than the block by exactly 1/n^2.
//   PadLayout::Nodes: n (odd) nodes per axis including both edges, composite Simpson
//     weights (1, 4, 2, 4, ..., 4, 1) / (3 (n - 1)): exact for polynomials up to degree 3, so
//     the three stiffnesses are the block's exactly (3 x 3: weights 1/6, 4/6, 1/6 per axis).
// computeSoleModel() reports the layout's values, which are what the simulator has.
//
// Loss: Kelvin-Voigt, c_i = tau k_i. For the robot's mass M_f on one sole the heave mode
// has damping ratio tau sqrt(k_z / M_f) / 2; the loss factor at omega is omega tau.
//
// A pad is a sphere fixed to the sole whose contact is the spring-damper itself: MuJoCo's
// soft constraint with a constant impedance d and direct-mode solref (-K', -B') has, per
// contact row, reference acceleration aref = -(B'/d) v - (K'/d^2) d r and regulariser
// R = (1 - d)/d * A (A: MuJoCo's diagonal inverse-inertia approximation for the row, from
// body_invweight0). In static equilibrium the row's acceleration is zero and the solver's
// optimality condition leaves R f = aref: f = K' r / ((1 - d) A) + B' v / ((1 - d) A). So
// K' = k (1 - d) A and B' = c (1 - d) A make the force exactly k r + c v at rest, whatever
// the other contacts do. Moving, the solver adds the term -(1/R) a (an inertia of
// d / ((1 - d) A) per contact), whose relative size is about (contacts on the body) * d:
// a small d (1e-3) makes it negligible (docs/simulation.md).
//
// Friction: MuJoCo 2.2 gives a contact's friction rows the normal row's solref (there is no
// solreffriction) and regulariser R / impratio. With the foam's (B = c (1 - d) A / d, huge for
// a small d) the friction rows would try to stop a sliding pad in a fraction of a step and
// chatter on the cone; with impratio = 1 friction would be a viscous creep of F / c_sole
// (1 cm/s under 30 N). The friction rows of pad contacts are therefore re-parametrised after
// the constraints are made (installSoftPadFriction(): mjcb_passive runs in mj_fwdVelocity
// before the reference accelerations are computed) as regularised Coulomb friction: reference
// acceleration -B v with B = 2 / t_f (a velocity servo with time constant t_f, two physics
// steps by default), and R = B v_s / (mu F_n) with F_n = k_i * penetration the pad's spring
// force. A sticking pad then carries f_t = mu F_n v / v_s at the slip speed v (tangential
// load shared in proportion to the normal load, as on a rigid sole with uniform friction),
// and slides on the Coulomb cone beyond (the regularised cone's mu is recomputed as
// mj_makeConstraint does, friction * sqrt(R_friction / R_normal)). R is capped at the normal
// row's R for a pad barely touching. The pad geoms carry (1, v_s, t_f, k_i) in their user
// data (kPadUserFields): the model says which contacts are pads.
#include "softwalk/sim/world.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace softwalk::sim {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

void validate(const SoleGeometry& sole, const SoftSoleOptions& o) {
  if (!(sole.half_length_m > 0.0 && sole.half_width_m > 0.0))
    throw std::invalid_argument("robot description: sole half_length_m and half_width_m must be > 0");
  if (!(o.young_modulus_Pa > 0.0))
    throw std::invalid_argument("world options: soft_sole.young_modulus_Pa must be > 0");
  if (!(o.poisson_ratio > -1.0 && o.poisson_ratio < 0.5))
    throw std::invalid_argument("world options: soft_sole.poisson_ratio must be in (-1, 0.5)");
  if (!(o.thickness_m > 0.0 && o.thickness_m < 0.2))
    throw std::invalid_argument("world options: soft_sole.thickness_m must be in (0, 0.2) m, got " +
                                fmt(o.thickness_m));
  switch (o.layout) {
    case PadLayout::Cells:
      if (o.pads_x < 2 || o.pads_y < 2 || o.pads_x > 40 || o.pads_y > 40)
        throw std::invalid_argument("world options: soft_sole.pads_x and pads_y must be in [2, 40] "
                                    "with the cells layout, got " +
                                    std::to_string(o.pads_x) + " x " + std::to_string(o.pads_y));
      break;
    case PadLayout::Nodes:
      if (o.pads_x < 3 || o.pads_y < 3 || o.pads_x > 41 || o.pads_y > 41 || o.pads_x % 2 == 0 ||
          o.pads_y % 2 == 0)
        throw std::invalid_argument("world options: soft_sole.pads_x and pads_y must be odd and in "
                                    "[3, 41] with the nodes layout (Simpson weights), got " +
                                    std::to_string(o.pads_x) + " x " + std::to_string(o.pads_y));
      break;
    case PadLayout::CornersCentre:
      break;
    default:
      throw std::invalid_argument("world options: soft_sole.layout is not a known layout");
  }
  if (!(o.pad_radius_m > 0.0 && o.pad_radius_m <= o.thickness_m))
    throw std::invalid_argument("world options: soft_sole.pad_radius_m must be in (0, thickness_m], got " +
                                fmt(o.pad_radius_m));
  if (!(o.retardation_time_s >= 0.0 && o.retardation_time_s < 1.0))
    throw std::invalid_argument("world options: soft_sole.retardation_time_s must be in [0, 1) s");
  if (!(o.contact_impedance >= 1e-4 && o.contact_impedance <= 0.5))
    throw std::invalid_argument("world options: soft_sole.contact_impedance must be in [1e-4, 0.5], got " +
                                fmt(o.contact_impedance));
  if (!(o.friction_stiction_speed_mps >= 1e-6 && o.friction_stiction_speed_mps <= 0.1))
    throw std::invalid_argument("world options: soft_sole.friction_stiction_speed_mps must be in [1e-6, 0.1] "
                                "m/s, got " + fmt(o.friction_stiction_speed_mps));
  if (!(o.friction_timeconst_s < 1.0))
    throw std::invalid_argument("world options: soft_sole.friction_timeconst_s must be < 1 s (<= 0: two "
                                "physics steps)");
}

/// Positions (from -half to +half) and weights (summing to 1) of the pads along one axis.
void axisRule(PadLayout layout, int n, double half, std::vector<double>& pos, std::vector<double>& weight) {
  pos.assign(static_cast<size_t>(n), 0.0);
  weight.assign(static_cast<size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<size_t>(i);
    if (layout == PadLayout::Cells) {
      pos[k] = -half + (i + 0.5) * 2.0 * half / n;
      weight[k] = 1.0 / n;
    } else {
      pos[k] = -half + i * 2.0 * half / (n - 1);
      const double simpson = (i == 0 || i == n - 1) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
      weight[k] = simpson / (3.0 * (n - 1));
    }
  }
}

}  // namespace

std::vector<SolePad> layoutSolePads(const SoleGeometry& sole, const SoftSoleOptions& options) {
  validate(sole, options);
  const double area = 4.0 * sole.half_length_m * sole.half_width_m;
  const auto pad = [&](double x, double y, double share) {
    SolePad p;
    p.x_m = x;
    p.y_m = y;
    p.area_m2 = share * area;
    p.stiffness_N_per_m = options.young_modulus_Pa * p.area_m2 / options.thickness_m;
    p.damping_Ns_per_m = options.retardation_time_s * p.stiffness_N_per_m;
    return p;
  };
  if (options.layout == PadLayout::CornersCentre) {
    // Corners c = 4 * (1/12), centre 2/3: sum of shares 1; c (l/2)^2 = l^2 / 12 and
    // c (w/2)^2 = w^2 / 12, the rectangle's second moments; odd moments zero by symmetry.
    const double hx = sole.half_length_m, hy = sole.half_width_m;
    return {pad(-hx, -hy, 1.0 / 12.0), pad(-hx, hy, 1.0 / 12.0), pad(0.0, 0.0, 2.0 / 3.0),
            pad(hx, -hy, 1.0 / 12.0), pad(hx, hy, 1.0 / 12.0)};
  }
  std::vector<double> xs, wx, ys, wy;
  axisRule(options.layout, options.pads_x, sole.half_length_m, xs, wx);
  axisRule(options.layout, options.pads_y, sole.half_width_m, ys, wy);
  std::vector<SolePad> pads;
  pads.reserve(static_cast<size_t>(options.pads_x * options.pads_y));
  for (size_t i = 0; i < xs.size(); ++i)
    for (size_t j = 0; j < ys.size(); ++j) pads.push_back(pad(xs[i], ys[j], wx[i] * wy[j]));
  return pads;
}

SoleModel computeSoleModel(const SoleGeometry& sole, const SoftSoleOptions& options,
                           const std::vector<SolePad>& pads) {
  validate(sole, options);
  if (pads.empty()) throw std::invalid_argument("soft sole: no pads");
  SoleModel m;
  const double l = 2.0 * sole.half_length_m;
  const double w = 2.0 * sole.half_width_m;
  const double e = options.young_modulus_Pa;
  const double h = options.thickness_m;
  const double g = e / (2.0 * (1.0 + options.poisson_ratio));
  m.analytic_vertical_N_per_m = e * l * w / h;
  m.analytic_roll_Nm_per_rad = e * l * w * w * w / (12.0 * h);
  m.analytic_pitch_Nm_per_rad = e * w * l * l * l / (12.0 * h);
  m.analytic_shear_N_per_m = g * l * w / h;
  m.thickness_m = h;
  m.num_pads = static_cast<int>(pads.size());

  double k = 0.0, kx = 0.0, ky = 0.0;
  for (const SolePad& p : pads) {
    k += p.stiffness_N_per_m;
    kx += p.stiffness_N_per_m * p.x_m;
    ky += p.stiffness_N_per_m * p.y_m;
    if (p.stiffness_N_per_m > m.pad_stiffness_N_per_m) {
      m.pad_stiffness_N_per_m = p.stiffness_N_per_m;
      m.pad_damping_Ns_per_m = p.damping_Ns_per_m;
    }
  }
  // Moments about the stiffness centroid (the sole frame origin for a centred layout).
  const double xc = kx / k;
  const double yc = ky / k;
  double roll = 0.0, pitch = 0.0;
  for (const SolePad& p : pads) {
    roll += p.stiffness_N_per_m * (p.y_m - yc) * (p.y_m - yc);
    pitch += p.stiffness_N_per_m * (p.x_m - xc) * (p.x_m - xc);
  }
  m.vertical_N_per_m = k;
  m.roll_Nm_per_rad = roll;
  m.pitch_Nm_per_rad = pitch;
  return m;
}

PadContactParameters padContactParameters(double stiffness_N_per_m, double damping_Ns_per_m,
                                          double impedance, double inverse_weight) {
  if (!(stiffness_N_per_m > 0.0 && damping_Ns_per_m >= 0.0 && impedance > 0.0 && impedance < 1.0 &&
        inverse_weight > 0.0 && std::isfinite(inverse_weight)))
    throw std::invalid_argument("soft sole: pad contact needs k > 0, c >= 0, 0 < d < 1 and a positive "
                                "inverse weight, got k " + fmt(stiffness_N_per_m) + ", c " +
                                fmt(damping_Ns_per_m) + ", d " + fmt(impedance) + ", A " +
                                fmt(inverse_weight));
  PadContactParameters p;
  const double scale = (1.0 - impedance) * inverse_weight;
  p.solref[0] = -stiffness_N_per_m * scale;
  p.solref[1] = -damping_Ns_per_m * scale;
  p.impedance = impedance;
  return p;
}

namespace {

void softPadFriction(const mjModel* m, mjData* d) {
  if (m->nuser_geom < kPadUserFields || m->opt.cone != mjCONE_ELLIPTIC) return;
  for (int c = 0; c < d->ncon; ++c) {
    mjContact& con = d->contact[c];
    const int adr = con.efc_address;
    if (adr < 0 || con.dim != 3) continue;
    const mjtNum* user = nullptr;
    for (int g : {con.geom1, con.geom2})
      if (m->geom_user[m->nuser_geom * g] == 1.0) user = m->geom_user + m->nuser_geom * g;
    if (!user) continue;
    const mjtNum stiction_speed = user[1];
    const mjtNum b = 2.0 / std::max(user[2], 2.0 * m->opt.timestep);
    const mjtNum load = user[3] * std::max<mjtNum>(0.0, -con.dist);
    const mjtNum r_normal = d->efc_R[adr];
    const mjtNum r = load > 0.0 ? std::min(r_normal, b * stiction_speed / (con.friction[0] * load)) : r_normal;
    for (int j = 1; j < 3; ++j) {
      const int i = adr + j;
      d->efc_R[i] = r;  // condim 3: both tangents have friction[0]
      d->efc_D[i] = 1.0 / r;
      d->efc_KBIP[4 * i + 0] = 0.0;  // friction rows have no position term
      d->efc_KBIP[4 * i + 1] = b;
      d->efc_KBIP[4 * i + 3] = 0.0;
    }
    con.mu = con.friction[0] * std::sqrt(r / r_normal);
  }
}

}  // namespace

void installSoftPadFriction() {
  if (mjcb_passive != nullptr && mjcb_passive != softPadFriction)
    throw std::runtime_error("world: mjcb_passive is taken; the soft soles' friction needs it");
  mjcb_passive = softPadFriction;
}

}  // namespace softwalk::sim
