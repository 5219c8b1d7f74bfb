// Online walking pattern generator (WPG): the desired COM and ZMP of the linear inverted
// pendulum (paper eq. 2) and the feet targets, one tick at a time, from a queue of
// footsteps that may grow while walking. docs/walking_pattern.md explains the choices.
//
// Model (Kajita et al. 2003, "Biped walking pattern generation by using preview control
// of zero-moment point"): per horizontal axis the cart-table state x = [c, c', c''] with
// the COM jerk u as input, discretised exactly at the control period dt:
//   x_{k+1} = A x_k + B u_k,  A = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],
//   B = [dt^3/6, dt^2/2, dt]^T,  p_k = C x_k,  C = [1, 0, -1/w^2],  w^2 = g / z_c,
// where p = c - c''/w^2 is the ZMP of eq. (2). Preview control minimises
//   J = sum_k Qe (p_k - p_ref_k)^2 + R u_k^2
// over an infinite horizon with the reference known N ticks ahead:
//   u_k = -K x_k + sum_{j=1..N} f_j p_ref_{k+j} + f_tail p_ref_{k+N},
//   K = (R + B'PB)^-1 B'PA,  f_j = (R + B'PB)^-1 B' (A_c')^(j-1) C' Qe,  A_c = A - BK,
// P the stabilising solution of the discrete algebraic Riccati equation (DARE) with state
// weight C'Qe C, solved once at init by the structured doubling algorithm. f_tail sums the
// gains beyond the horizon, f_tail = (R + B'PB)^-1 B' (I - A_c')^-1 (A_c')^N C'Qe, i.e. the
// reference is assumed to stay at its last previewed value. With it sum(f) + f_tail =
// K [1 0 0]', so a constant reference is tracked without offset and the law is exactly
// invariant to translations: walking 100 m from the origin gives the same motion.
//
// ZMP reference (piecewise, per step): during a step's DSP it moves from where it was to
// the centre of the support foot (linear or cubic blend), stays there during the SSP;
// after the last step a DSP of the last step's DSP duration brings it to the middle of
// the final feet. Before the first step it is at the middle of the initial feet.
//
// Outputs are the cart-table's: the COM position/velocity/acceleration of the state and
// the ZMP p = C x consistent with them through eq. (2) (what the stabiliser must track),
// plus the previewed reference p_ref (telemetry). COM height is constant: the initial
// stance's ground height + z_c.
//
// Real time: init() validates, allocates and solves the DARE (may throw). reset(),
// appendFootstep() and update() never allocate, throw, lock or do I/O.
#pragma once

#include "softwalk/footstep_plan.hpp"
#include "softwalk/stance.hpp"
#include "softwalk/swing_trajectory.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace softwalk {

enum class DspZmpInterpolation : std::uint8_t {
  Linear = 0,  ///< constant ZMP velocity across the DSP
  Cubic = 1,   ///< 3s^2 - 2s^3: zero ZMP velocity at both ends of the DSP
};

struct WalkingPatternConfig {
  double com_height_m = 0.78;       ///< z_c above the ground [m]
  double gravity_m_s2 = 9.81;
  double dt_s = 0.005;              ///< control period [s]
  double preview_horizon_s = 1.6;   ///< N = round(horizon / dt) ticks previewed
  double zmp_error_weight = 1.0;    ///< Qe [1/m^2]
  double jerk_weight = 1e-6;        ///< R [s^6/m^2]
  DspZmpInterpolation dsp_interpolation = DspZmpInterpolation::Cubic;
  /// Steps given while standing start their first DSP this long after the current tick,
  /// so the preview sees the whole weight shift coming (>= 0) [s].
  double start_lead_s = 1.6;
  SwingTrajectoryConfig swing;
  int footstep_capacity = 64;       ///< size of the step queue (>= 2)
  /// `finished` needs the COM within these of rest above the middle of the final feet.
  double settle_position_tolerance_m = 1e-4;
  double settle_velocity_tolerance_m_s = 1e-4;
  double settle_acceleration_tolerance_m_s2 = 1e-3;
};

/// Throws std::invalid_argument naming the field.
void validateWalkingPatternConfig(const WalkingPatternConfig& config);

/// Preview-control gains of one axis (both axes share them).
struct PreviewGains {
  Eigen::Matrix3d riccati = Eigen::Matrix3d::Zero();     ///< P
  Eigen::RowVector3d feedback = Eigen::RowVector3d::Zero();  ///< K
  std::vector<double> preview;                           ///< f_1 .. f_N
  double preview_tail = 0.0;                             ///< f_tail
  Eigen::Matrix3d closed_loop = Eigen::Matrix3d::Zero(); ///< A_c = A - BK
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();           ///< A
  Eigen::Vector3d b = Eigen::Vector3d::Zero();           ///< B
  Eigen::RowVector3d c = Eigen::RowVector3d::Zero();     ///< C
  int doubling_iterations = 0;
  double dare_residual = 0.0;  ///< max |DARE(P) - P| / max(1, max |P|)
};

/// Builds the model and solves the DARE. Throws std::invalid_argument on bad inputs and
/// std::runtime_error if the doubling does not converge to a stabilising solution.
PreviewGains computePreviewGains(double dt_s, double com_height_m, double gravity_m_s2,
                                 double zmp_error_weight, double jerk_weight, int horizon_ticks);

struct FootReference {
  FootPose pose;  ///< target sole pose (world)
  Eigen::Vector3d linear_velocity_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_acceleration_world = Eigen::Vector3d::Zero();
  double yaw_rate_rad_s = 0.0;
  bool in_contact = true;
};

struct WalkingReference {
  double time_s = 0.0;
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_vel_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_acc_world = Eigen::Vector3d::Zero();
  /// ZMP of the cart-table, eq. (2): com_xy - com_acc_xy / w^2 exactly.
  Eigen::Vector2d zmp_world = Eigen::Vector2d::Zero();
  /// The piecewise ZMP reference preview control tracks (telemetry).
  Eigen::Vector2d zmp_preview_world = Eigen::Vector2d::Zero();
  StancePhase phase = StancePhase::DoubleSupport;
  bool swinging = false;            ///< a foot is in the air (SSP)
  Side swing_side = Side::Right;    ///< meaningful when swinging
  double swing_progress = 0.0;      ///< in [0, 1] during the swing, 0 otherwise
  std::array<FootReference, 2> feet{};  ///< indexed by index(Side)
  /// Steps counted from reset(), 0-based: the one whose DSP or SSP is under way (after
  /// the last step: the last one). -1 before the first step starts.
  int step_index = -1;
  int pending_steps = 0;  ///< queued steps that have not landed yet
  /// No step pending, the ZMP reference at the middle of the final feet and the COM at
  /// rest above it (within the settle tolerances). True while standing with no steps.
  bool finished = true;
};

class WalkingPatternGenerator {
 public:
  /// Validates the config (std::invalid_argument), sizes the queue and the preview buffer,
  /// solves the DARE, then reset(stance, start_time_s) (std::invalid_argument if the
  /// stance is not finite).
  void init(const WalkingPatternConfig& config, const InitialStance& stance,
            double start_time_s = 0.0);

  /// Standing at rest above the middle of `stance`, queue emptied, next tick at
  /// start_time_s. Returns false (nothing changed) if a value is not finite or before
  /// init().
  bool reset(const InitialStance& stance, double start_time_s) noexcept;
  /// The same, but starting from where the robot is: the COM at rest at `com_world` (x, y;
  /// its height stays z_c above the stance), the ZMP reference there too, moving to the
  /// middle of the feet over `blend_s` (minimum jerk), so that neither reference jumps when
  /// the measured COM is off the middle. Steps should start after the blend (the preview of
  /// a step appended earlier would not see the rest of it). False (nothing changed) if a
  /// value is not finite, blend_s < 0 or before init().
  bool resetFrom(const InitialStance& stance, double start_time_s, const Eigen::Vector2d& com_world,
                 double blend_s) noexcept;

  /// Queues a step. If the previous step's SSP ends no earlier than the end of the preview
  /// window (next tick + horizon), the step's DSP follows it seamlessly: the walk is the
  /// same, bit for bit, as if the step had been known from the start. Otherwise (the
  /// preview is already bringing the COM to rest, or the robot stands) the ending DSP to
  /// the middle of the feet completes and the step's DSP begins at max(its end, next tick
  /// + start_lead_s): a pause, never a change of the reference inside the preview window.
  /// Streaming steps more than the horizon ahead of their predecessor's landing therefore
  /// walks without stopping.
  /// Returns false (nothing changed) when the queue is full, the pose is not finite, the
  /// SSP is shorter than 2 dt or the DSP shorter than dt, or before init().
  bool appendFootstep(const Footstep& step) noexcept;
  /// Appends in order; stops at the first refused step. Returns how many were queued.
  int appendFootsteps(const std::vector<Footstep>& steps) noexcept;

  /// Step adjustment: moves the landing (x, y) of the step whose swing is under way by
  /// `delta_xy` and every later queued step with it (the walk's shape kept). The swing
  /// foot is re-targeted from its current motion (SwingTrajectory::retarget, within
  /// `max_duration_s` when positive), the ZMP
  /// references follow and the preview is refilled. False (nothing changed) when no swing
  /// is under way at the next tick, less than `min_remaining_s` of it is left, a value is
  /// not finite, or before init().
  bool shiftCurrentLanding(const Eigen::Vector2d& delta_xy, double min_remaining_s,
                           double max_duration_s = 0.0) noexcept;
  /// Early touch-down (the swing foot found the ground before its time): the swing under
  /// way ends at the next tick, the foot landing at `landing_xy` (where it was found; the
  /// plan's height and heading); every later step moves with the landing, as in
  /// shiftCurrentLanding(), and comes earlier by the swing time left; the landing's move
  /// goes to `landing_shift_xy` if given. False (nothing changed) when no swing is under
  /// way at the next tick, a value is not finite, or before init().
  bool touchdownNow(const Eigen::Vector2d& landing_xy, Eigen::Vector2d* landing_shift_xy = nullptr) noexcept;
  /// Moves the cart-table's COM state (x, y position and velocity; the acceleration kept)
  /// to `com_world`, `com_vel_world`: after a push, the reference walk restarts from where
  /// the robot is instead of pulling it back to where it was. False if not finite.
  bool resyncCom(const Eigen::Vector2d& com_world, const Eigen::Vector2d& com_vel_world) noexcept;
  /// The swing under way at the next tick: its step, the support foot's pose and the time
  /// until touch-down. False when none is.
  bool currentSwing(Footstep& step, FootPose& support, double& time_remaining_s) const noexcept;

  /// The reference at the current tick, then advances one tick. Before init(): a
  /// default-constructed reference.
  const WalkingReference& update() noexcept;

  /// The reference returned by the last update().
  const WalkingReference& last() const { return out_; }
  /// Time of the reference the next update() returns [s].
  double nextTime() const;

  bool initialised() const { return initialised_; }
  const WalkingPatternConfig& config() const { return config_; }
  const PreviewGains& gains() const { return gains_; }
  int horizonTicks() const { return horizon_; }
  double omegaSquared() const { return omega_sq_; }
  int capacity() const { return static_cast<int>(queue_.size()); }
  int queuedSteps() const { return count_; }
  /// Feet poses after every queued step has landed.
  const std::array<FootPose, 2>& plannedFinalFeet() const { return planned_feet_; }

 private:
  // One queued step with everything the tick needs, computed when it is appended.
  struct StepEntry {
    Footstep step;
    int index = 0;
    double dsp_start_s = 0.0;
    double ssp_start_s = 0.0;
    double ssp_end_s = 0.0;
    double settle_end_s = 0.0;  ///< end of the DSP towards the middle if nothing follows
    Eigen::Vector2d zmp_start_world = Eigen::Vector2d::Zero();    ///< at dsp_start
    Eigen::Vector2d zmp_support_world = Eigen::Vector2d::Zero();  ///< during the SSP
    Eigen::Vector2d zmp_rest_world = Eigen::Vector2d::Zero();     ///< middle after landing
    FootPose support;  ///< the other foot's pose during this step
    SwingTrajectory swing;
  };

  const StepEntry& entry(int queue_offset) const;
  StepEntry& entryAt(int queue_offset);
  /// Moves the head step's landing by delta_xy and every later queued step with it.
  void moveHeadLanding(const Eigen::Vector2d& delta_xy) noexcept;
  double tickTime(std::int64_t tick) const;
  double blend(double s) const;
  /// ZMP reference at time t; `cursor` (a queue offset, monotone in t) speeds up the
  /// search and is updated.
  Eigen::Vector2d zmpReference(double t, int* cursor) const;
  Eigen::Vector2d zmpReferenceOfSteps(double t, int* cursor) const;  ///< without the start blend
  void refillPreview();
  void advanceQueue(double t);
  void compose(double t);

  // Model, constant after init.
  WalkingPatternConfig config_;
  PreviewGains gains_;
  bool initialised_ = false;
  int horizon_ = 0;
  double omega_sq_ = 0.0;

  // Workspace, sized at init.
  std::vector<StepEntry> queue_;     ///< ring of footstep_capacity entries
  int head_ = 0;                     ///< slot of the oldest entry
  int count_ = 0;                    ///< entries in the ring
  bool head_landed_ = false;         ///< the oldest entry's SSP has ended
  int next_index_ = 0;               ///< index the next appended step gets
  /// Ring of N + 1 samples: p_ref at ticks k .. k+N (k = tick_), relative to origin_world_,
  /// x and y apart and each slot stored twice (at s and s + N + 1) so that the N samples
  /// after the head are contiguous: the preview sum is then two dot products.
  Eigen::VectorXd preview_x_, preview_y_;
  int preview_head_ = 0;             ///< slot of p_ref_k
  void setPreview(int slot, const Eigen::Vector2d& p) {
    const int m = horizon_ + 1;
    preview_x_[slot] = preview_x_[slot + m] = p.x();
    preview_y_[slot] = preview_y_[slot + m] = p.y();
  }
  int preview_cursor_ = 0;           ///< queue offset of the step holding tick k+N

  // State. Positions are relative to origin_world_ (the initial stance midpoint) so that
  // precision does not depend on the distance to the world origin.
  Eigen::Vector2d origin_world_ = Eigen::Vector2d::Zero();
  double com_z_world_ = 0.0;
  Eigen::Vector3d state_x_ = Eigen::Vector3d::Zero();  ///< [c, c', c''] local, x axis
  Eigen::Vector3d state_y_ = Eigen::Vector3d::Zero();
  std::int64_t tick_ = 0;            ///< ticks since reset: next output at tickTime(tick_)
  double start_time_s_ = 0.0;
  Eigen::Vector2d initial_rest_world_ = Eigen::Vector2d::Zero();
  /// resetFrom(): the start's ZMP offset from initial_rest_world_, blended out over
  /// start_blend_s_ from start_time_s_.
  Eigen::Vector2d start_offset_ = Eigen::Vector2d::Zero();
  double start_blend_s_ = 0.0;
  std::array<FootPose, 2> landed_feet_{};   ///< current contact poses
  std::array<FootPose, 2> planned_feet_{};  ///< after all queued steps
  WalkingReference out_;
};

}  // namespace softwalk
