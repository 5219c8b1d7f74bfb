// ZMP-force distribution layer (paper Section IV): from the whole-body control ZMP
// P_zmp^c given by the ZMP-COM tracking controller, compute a feasible ZMP P_zmp^s, the
// net contact force F, and per-foot forces F_i and CoPs P_CoP_i for the foot admittance
// controllers (paper Section V).
//
// Construction
// ------------
// Feet are flat in this layer: each sole is the rectangle +-half_length x +-half_width
// (shrunk by a safety margin) about its sole frame's world position, rotated by its yaw.
// All geometry is done in a local frame (origin at the support foot centre in SSP, at the
// midpoint N of the foot centres in DSP), never about the world origin.
//
// SSP: P_zmp^s is the nearest point to P_zmp^c in the support foot's rectangle (IV-B).
//   All of F goes to the support foot, its CoP is P_zmp^s.
//
// DSP: P_L, P_R are the foot centres, u = (P_L - P_R) / |P_R P_L|, n = u rotated +90 deg.
//   (L) and (R) are the lines through P_L and P_R along n (perpendicular to [P_R P_L]).
//   [P_i^1, P_i^2] is line (i) clipped by foot i (P_i^1 on the -n side). The reduced
//   convex hull is the quadrilateral (P_R^1, P_L^1, P_L^2, P_R^2) (Fig. 5).
//   With t(P) = (P - P_R) . u / |P_R P_L|, P is "between (L) and (R)" when 0 <= t <= 1.
//   - Between (L) and (R): P_zmp^s = nearest point of the reduced hull (IV-B).
//   - Beyond (L) (t > 1), resp. beyond (R) (t < 0): "the same projection as in SSP". We
//     project onto the part of foot L lying beyond (L), i.e. foot L clipped by the
//     half-plane t >= 1 (resp. foot R clipped by t <= 0), and give foot L (resp. R) all
//     of F with its CoP at P_zmp^s. Clipping (rather than the whole foot) keeps the split
//     of eq. (12) true everywhere: F_L^z / (Mg) = clamp(t(P_zmp^s), 0, 1) holds for every
//     output, and at t = 1 both rules give F_L = F and CoP_R at P_R. The DSP support
//     area is therefore the reduced hull plus these two caps; a control ZMP inside it is
//     left unchanged.
//   Vertical split, eq. (12): F_L^z = Mg |P_R P^o| / |P_R P_L| = Mg t, F_R^z = Mg - F_L^z,
//   P^o the orthogonal projection of P_zmp^s on (P_R P_L).
//   CoPs, eq. (12) and the IV-B ZMP equations. CoP_L = P_L + a_L n, CoP_R = P_R + a_R n
//   (on (L) and (R)). The ZMP equations (x_R - x) F_R + (x_L - x) F_L = 0 (same in y),
//   F_R + F_L = Mg hold along u by the split above, and across (along n) they require
//   t a_L + (1 - t) a_R = s, s = (P_zmp^s - P_R) . n. One equation, two unknowns: the
//   paper picks the solution minimising the ankle torques [15]. With tau_i = F_i^z a_i
//   (the torque about the ankle axis along u), minimising tau_L^2 + tau_R^2 gives equal
//   torques tau_L = tau_R = Mg s / 2, i.e. a_L = s / (2t), a_R = s / (2(1 - t)). That is
//   what (12) draws in Fig. 4 once its ratio is read as |P_R N| / |P_R P^o| (the printed
//   |P_R N| / |P_R P_L| is 1/2 and would put P_ZMP_L off line (L)):
//     N P_ZMP_L = P_R P_ZMP * |P_R N| / |P_R P^o|,  N P_ZMP_R = P_L P_ZMP * |P_L N| / |P_L P^o|.
//   That unconstrained solution can leave the foot (a_L = s / (2t) grows as t -> 0) even
//   with P_zmp^s inside the reduced hull, so we solve the same least-squares problem with
//   the bounds a_i in [P_i^1, P_i^2]: in torque form, tau_L + tau_R = Mg s with
//   tau_L in Mg t [a_L^1, a_L^2] and tau_R in Mg (1 - t) [a_R^1, a_R^2], the minimum of
//   tau_L^2 + tau_R^2 is tau_L = s/2 clamped to that interval (non-empty exactly when
//   P_zmp^s is in the reduced hull). It equals the paper's solution whenever the paper's
//   CoPs are inside the feet, and satisfies the ZMP equations exactly in every case.
//
// Whole hull (config whole_hull, not the paper's): the reduced hull leaves out the two
//   triangles beside the line of the feet. Feet side by side lose little; a foot that
//   landed far ahead or behind (step adjustment) leaves the DCM in such a triangle, and the
//   paper's projection then moves the ZMP onto the other foot and away from the DCM. With
//   K the CoP offsets both soles can take about their centres (their rectangles about the
//   origin, intersected: the sole for parallel feet), the area is hull(P_R + K, P_L + K)
//   and every P in it is t CoP_L + (1 - t) CoP_R with both CoPs at the same offset
//   P - (P_R + t (P_L - P_R)) in K; the weights t that allow it form an interval, and t is
//   eq. (12)'s split clamped to it. The ZMP equations hold exactly; (12)'s split holds
//   wherever the interval contains it (always for feet side by side).
//
// Net force, eq. (11): F = M [w^2 (x_com - x_zmp), w^2 (y_com - y_zmp), g], evaluated at
//   the feasible ZMP P_zmp^s: that is the ZMP the contacts will actually produce, and with
//   it the force line passes through the COM (F_xy / F_z = (com - zmp) w^2 / g), so the
//   commanded wrench (F at P_zmp^s) is the LIPM's and consistent with the CoPs we
//   command. The vertical part is M g, as in (11) and (12) (LIPM: constant COM height);
//   F_i = (F_i^z / F^z) F, i.e. the horizontal force is shared as the vertical force is.
//
// Degenerate inputs never give NaN and always raise a flag:
//   - coincident feet in DSP (|P_R P_L| < min_foot_distance): no lines (L), (R) exist. The
//     ZMP is projected onto the intersection of the two feet, split 50/50, both CoPs at
//     P_zmp^s (the ZMP equations still hold). If the feet do not overlap: CoPs at the foot
//     centres, P_zmp^s at their midpoint.
//   - non-finite control ZMP: replaced by the centre of the support (N in DSP, the foot
//     centre in SSP), which gives the nominal distribution (Mg/2 per foot at the centres).
//   - non-finite COM or omega^2 (or omega^2 < 0): horizontal force set to zero.
//   - non-finite or non-positive mass: all forces zero, geometry still computed.
//   - non-finite pose of a foot in contact, unknown phase, or a result that overflowed:
//     everything zero (finite) with the weight ratio of the phase; use the overload taking
//     the last valid output to hold it instead.
#pragma once

#include "softwalk/stance.hpp"
#include "softwalk/geometry2d.hpp"
#include "softwalk/robot_description.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace softwalk {

/// Which feet carry the robot for the force distribution.

/// A flat foot contact: sole frame origin projected on the ground plane, and its yaw.
struct FootContact {
  Eigen::Vector2d center_world = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
};

struct DistributionInput {
  StancePhase phase = StancePhase::DoubleSupport;
  std::array<FootContact, 2> feet{};  ///< indexed by index(Side)
  Eigen::Vector2d zmp_control_world = Eigen::Vector2d::Zero();  ///< P_zmp^c
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();      ///< only x, y are used
  double omega_sq = 0.0;  ///< w^2 = g / z_c of the LIPM [1/s^2]
  double mass_kg = 0.0;   ///< M
};

/// Bits of DistributionOutput::flags.
enum DistributionFlag : std::uint32_t {
  kZmpProjected = 1u << 0,      ///< P_zmp^c was outside the support area
  kZmpOutsideBand = 1u << 1,    ///< DSP, P_zmp^c beyond (L) or (R): one foot takes all
  kCoincidentFeet = 1u << 2,    ///< DSP, |P_R P_L| < min_foot_distance
  kNonFiniteFoot = 1u << 3,     ///< a foot in contact has a non-finite pose
  kNonFiniteZmp = 1u << 4,      ///< P_zmp^c non-finite, replaced by the support centre
  kNonFiniteCom = 1u << 5,      ///< COM or omega^2 unusable, horizontal force zeroed
  kInvalidMass = 1u << 6,       ///< mass non-finite or <= 0, forces zeroed
  kInvalidPhase = 1u << 7,      ///< phase value out of range
  kNonFiniteResult = 1u << 8,   ///< overflow in the computation, output zeroed
  kNotInitialized = 1u << 9,    ///< distribute() before init()
  kHeldLastValid = 1u << 10,    ///< the last valid output was returned instead
};
/// Flags that mean the output is a fallback rather than the paper's construction.
inline constexpr std::uint32_t kDistributionDegenerateMask =
    kCoincidentFeet | kNonFiniteFoot | kNonFiniteZmp | kNonFiniteCom | kInvalidMass |
    kInvalidPhase | kNonFiniteResult | kNotInitialized | kHeldLastValid;

struct FootDistribution {
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();  ///< F_i (contact force on the robot)
  Eigen::Vector2d cop_world = Eigen::Vector2d::Zero();    ///< P_CoP_i
  Eigen::Vector2d cop_sole = Eigen::Vector2d::Zero();     ///< P_CoP_i in the sole frame (x fwd)
  double weight_ratio = 0.0;                              ///< F_i^z / F^z, in [0, 1]
  /// DSP: the CoP segment [P_i^1, P_i^2] (line (i) inside foot i), world. Else both at
  /// the foot centre.
  std::array<Eigen::Vector2d, 2> segment_world{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
};

struct DistributionOutput {
  Eigen::Vector2d zmp_feasible_world = Eigen::Vector2d::Zero();  ///< P_zmp^s
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();         ///< F, eq. (11) at P_zmp^s
  std::array<FootDistribution, 2> feet{};                        ///< indexed by index(Side)
  std::uint32_t flags = 0;                                       ///< DistributionFlag bits

  bool projected() const { return (flags & kZmpProjected) != 0; }
  bool degenerate() const { return (flags & kDistributionDegenerateMask) != 0; }
};

struct ForceDistributionConfig {
  double sole_half_length_m = 0.112;
  double sole_half_width_m = 0.065;
  /// Shrinks the sole rectangle on every side, keeping CoPs off the edges [m].
  double sole_margin_m = 0.0;
  double gravity_mps2 = 9.81;
  /// Below this distance between foot centres, DSP is handled as coincident feet [m].
  double min_foot_distance_m = 1e-4;
  /// DSP area: false (the paper) the reduced hull and the caps beyond (L), (R); true the
  /// whole hull of the soles (for parallel soles; of their common rectangle otherwise),
  /// see "Whole hull" above.
  bool whole_hull = false;

  static ForceDistributionConfig fromSole(const SoleGeometry& sole, double margin_m);
};

/// Stateless after init(): distribute() is a pure function of its input (real-time safe:
/// no allocation, no exceptions).
class ForceDistributor {
 public:
  ForceDistributor() = default;
  /// Same as init().
  explicit ForceDistributor(const ForceDistributionConfig& config);

  /// Throws std::invalid_argument naming the offending field (non-finite, non-positive
  /// sizes or gravity, margin leaving no sole, ...).
  void init(const ForceDistributionConfig& config);

  bool initialized() const { return initialized_; }
  const ForceDistributionConfig& config() const { return config_; }
  /// The sole rectangle's half sizes after the margin [m].
  double effectiveHalfLength() const { return half_length_; }
  double effectiveHalfWidth() const { return half_width_; }

  DistributionOutput distribute(const DistributionInput& input) const;

  /// As distribute(), but when the result would be a zeroed fallback (non-finite foot
  /// pose, invalid phase, overflow, not initialised) returns `last_valid` with its flags
  /// or'ed with the new ones and kHeldLastValid.
  DistributionOutput distribute(const DistributionInput& input,
                                const DistributionOutput& last_valid) const;

  /// The sole polygon of a foot contact, world frame (after the margin).
  geometry2d::ConvexPolygon solePolygonWorld(const FootContact& foot) const;

 private:
  ForceDistributionConfig config_;
  bool initialized_ = false;
  double half_length_ = 0.0;
  double half_width_ = 0.0;
};

}  // namespace softwalk
