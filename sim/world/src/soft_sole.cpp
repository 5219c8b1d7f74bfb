// The soft sole's pad grid and what it adds up to (world.hpp: SoleKind::SoftPads).
//
// Calibration (Winkler foundation): a thin elastic layer of Young's modulus E and thickness
// h pressed by a rigid plate responds, point by point, with the pressure p = E u / h to the
// local compression u (lateral coupling inside the foam neglected). Cutting the sole
// rectangle into cells of area A_i and putting one spring k_i = E A_i / h at each cell
// centre (x_i, y_i) gives, for a plate displacement u = u0 + phi_x y - phi_y x:
//   vertical  k_z     = sum k_i              = E A / h               (continuum: exact)
//   roll      k_roll  = sum k_i (y_i - yc)^2 -> E l w^3 / (12 h)     (continuum limit)
//   pitch     k_pitch = sum k_i (x_i - xc)^2 -> E w l^3 / (12 h)
// For n equal cells across a width w, sum (y_i)^2 / n = w^2 (1 - 1/n^2) / 12: the grid is
// stiffer in neither direction than the block, and softer by exactly 1/n^2 (1/64 in pitch,
// 1/25 in roll for 8 x 5 pads). computeSoleModel() reports the grid's values, which are
// what the simulator has.
//
// Loss: Kelvin-Voigt, c_i = tau k_i. For the robot's mass M_f on one sole the heave mode
// has damping ratio tau sqrt(k_z / M_f) / 2; the loss factor at omega is omega tau.
#include "softwalk/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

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
  if (o.pads_x < 2 || o.pads_y < 2 || o.pads_x > 40 || o.pads_y > 40)
    throw std::invalid_argument("world options: soft_sole.pads_x and pads_y must be in [2, 40]");
  if (!(o.retardation_time_s >= 0.0 && o.retardation_time_s < 1.0))
    throw std::invalid_argument("world options: soft_sole.retardation_time_s must be in [0, 1) s");
  if (!(o.pads_mass_kg > 0.0))
    throw std::invalid_argument("world options: soft_sole.pads_mass_kg must be > 0");
  if (!(o.pad_omega_dt > 0.0 && o.pad_omega_dt <= o.max_pad_omega_dt && o.max_pad_omega_dt < 2.0))
    throw std::invalid_argument(
        "world options: soft_sole needs 0 < pad_omega_dt <= max_pad_omega_dt < 2");
  if (!(o.contact_impedance > 0.5 && o.contact_impedance < 1.0))
    throw std::invalid_argument("world options: soft_sole.contact_impedance must be in (0.5, 1)");
}

}  // namespace

std::vector<SolePad> layoutSolePads(const SoleGeometry& sole, const SoftSoleOptions& options) {
  validate(sole, options);
  const double l = 2.0 * sole.half_length_m;
  const double w = 2.0 * sole.half_width_m;
  const double dx = l / options.pads_x;
  const double dy = w / options.pads_y;
  std::vector<SolePad> pads;
  pads.reserve(static_cast<size_t>(options.pads_x * options.pads_y));
  for (int i = 0; i < options.pads_x; ++i)
    for (int j = 0; j < options.pads_y; ++j) {
      SolePad p;
      p.x_m = -sole.half_length_m + (i + 0.5) * dx;
      p.y_m = -sole.half_width_m + (j + 0.5) * dy;
      p.area_m2 = dx * dy;
      p.stiffness_N_per_m = options.young_modulus_Pa * p.area_m2 / options.thickness_m;
      p.damping_Ns_per_m = options.retardation_time_s * p.stiffness_N_per_m;
      pads.push_back(p);
    }
  return pads;
}

SoleModel computeSoleModel(const SoleGeometry& sole, const SoftSoleOptions& options,
                           const std::vector<SolePad>& pads, double timestep_s) {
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

  double k = 0.0, kx = 0.0, ky = 0.0, k_max = 0.0, c_at_max = 0.0;
  for (const SolePad& p : pads) {
    k += p.stiffness_N_per_m;
    kx += p.stiffness_N_per_m * p.x_m;
    ky += p.stiffness_N_per_m * p.y_m;
    if (p.stiffness_N_per_m > k_max) {
      k_max = p.stiffness_N_per_m;
      c_at_max = p.damping_Ns_per_m;
    }
  }
  // Moments about the stiffness centroid (the sole frame origin for a centred grid).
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

  m.pad_mass_kg = options.pads_mass_kg / static_cast<double>(pads.size());
  m.pad_stiffness_N_per_m = k_max;
  m.pad_damping_Ns_per_m = c_at_max;
  if (options.pad_armature_kg >= 0.0) {
    m.pad_armature_kg = options.pad_armature_kg;
  } else {
    // sqrt(k / (m + a)) * dt = target  ->  a = k dt^2 / target^2 - m (never negative).
    const double inertia = k_max * timestep_s * timestep_s / (options.pad_omega_dt * options.pad_omega_dt);
    m.pad_armature_kg = std::max(0.0, inertia - m.pad_mass_kg);
  }
  const double inertia = m.pad_mass_kg + m.pad_armature_kg;
  const double omega = std::sqrt(k_max / inertia);
  m.pad_natural_frequency_Hz = omega / (2.0 * M_PI);
  m.pad_omega_dt = omega * timestep_s;
  m.pad_damping_ratio = c_at_max / (2.0 * std::sqrt(k_max * inertia));
  if (!(m.pad_omega_dt <= options.max_pad_omega_dt))
    throw std::invalid_argument(
        "world options: soft sole pads too stiff for the physics step: sqrt(k_pad / (m_pad + "
        "armature)) * dt = " + fmt(m.pad_omega_dt) + " (k_pad " + fmt(k_max) + " N/m, m_pad " +
        fmt(m.pad_mass_kg) + " kg, armature " + fmt(m.pad_armature_kg) + " kg, dt " +
        fmt(timestep_s) + " s) exceeds max_pad_omega_dt " + fmt(options.max_pad_omega_dt) +
        "; the semi-implicit Euler step needs it well under 1: raise the armature (or leave it "
        "automatic), use more pads or a smaller step");
  return m;
}

}  // namespace softwalk::sim
