// Step adjustment from the divergent component of motion (DCM, xi = c + c' / omega): when a
// push drives the DCM off the support sole, the swing foot lands where the DCM is going
// instead of where the plan said. The paper's controller has no such layer; this is the
// capture-point rule of the LIPM (docs/robustness.md, "Step adjustment").
//
// While the DCM is on the support sole (shrunk by a margin) the ankles bring it back: no
// step. Beyond it the ZMP at best sits at the sole's nearest point p and the DCM runs away,
// xi(T) = p + (xi - p) exp(omega T) at touch-down T later; the landing moves by xi(T) minus
// the reference's DCM, in the support foot's heading frame, within kinematic limits
// (forward/backward, outward/inward of the planned landing, and a minimum lateral distance
// between the feet so that the legs never cross). A landing far forward or back puts the
// feet on a diagonal: it then moves inward until xi(T) is inside the soles' hull.
#pragma once

#include "softwalk/footstep_plan.hpp"
#include "softwalk/robot_description.hpp"

#include <Eigen/Core>

namespace softwalk {

struct StepAdjustmentConfig {
  bool enabled = false;
  /// The ankles recover a DCM over the support sole shrunk by this margin: no step [m].
  double ankle_margin_m = 0.01;
  double max_forward_m = 0.15;  ///< landing moves, support foot heading frame [m]
  double max_backward_m = 0.10;
  double max_outward_m = 0.15;  ///< away from the support foot
  double max_inward_m = 0.05;   ///< toward it
  double min_step_width_m = 0.10;  ///< lateral distance between the sole centres, at least [m]
  /// The DCM predicted at touch-down must lie this far inside the hull of the two soles;
  /// if it does not, the landing moves inward (down to the minimum width) [m].
  bool capture_inward = true;
  /// Move the landing only as far as capture needs (none when the planned landing already
  /// holds the predicted DCM in the soles' hull): false moves it by the whole DCM offset.
  bool minimal_step = true;
  double capture_margin_m = 0.02;
  /// No change this close to touch-down (the foot is about to land) [s].
  double freeze_before_touchdown_s = 0.1;
  /// The swing foot reaches a moved landing within this time (or by the end of its
  /// horizontal motion if sooner) [s]; 0: by the end of its horizontal motion.
  double swing_retarget_s = 0.25;
  double min_change_m = 0.002;  ///< smaller changes of the landing are not applied [m]
  /// When an adjusted step lands, the walking pattern's COM state moves to the measured
  /// COM (WalkingPatternGenerator::resyncCom): the reference walk goes on from where the
  /// push left the robot instead of the stabilizer pulling it back. Not during the swing:
  /// the DCM error against the plan is what the landing is computed from.
  bool resync_com = false;
  /// Only after a landing moved this far from the plan (a small move, an early touch-down
  /// a few cm off, is left to the stabilizer) [m].
  double resync_min_shift_m = 0.05;
  /// The swing foot found loaded by the contact detector after this share of its swing has
  /// landed: the step ends there and then (WalkingPatternGenerator::touchdownNow), the walk
  /// goes on from the actual landing, earlier. After a push the robot tips onto its swing
  /// foot before the planned touch-down; holding the swing then drags the foot.
  bool early_touchdown = true;
  double early_touchdown_min_progress = 0.5;
};

/// Throws std::invalid_argument naming the field.
void validateStepAdjustmentConfig(const StepAdjustmentConfig& config);

/// The landing's offset (world x, y) from `planned` (the plan's touch-down of the swing
/// foot `swing_side`) for the measured DCM `dcm_world` against the reference's
/// `dcm_ref_world`, with `time_remaining_s` until touch-down; zero inside the deadband.
/// `support` is the other foot's pose, `sole` the soles' rectangle.
Eigen::Vector2d stepAdjustment(const StepAdjustmentConfig& config, const Eigen::Vector2d& dcm_world,
                               const Eigen::Vector2d& dcm_ref_world, double omega_rad_s,
                               double time_remaining_s, Side swing_side, const FootPose& support,
                               const FootPose& planned, const SoleGeometry& sole) noexcept;

}  // namespace softwalk
