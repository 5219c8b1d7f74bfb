// State estimation (paper Fig. 2, "robot state"; the COM observer of Section VI-A): the
// floating base, the COM and its velocity, the measured ZMP and per-foot forces/CoPs, and
// contact detection, from joint encoders, the pelvis IMU and the two ankle F/T sensors.
//
// The paper's observer is "based on joint encoders, the assumption that contacts do not
// translate, and an estimate of the pelvis orientation frame provided by the robot
// software" (VI-A). This one does exactly that, with the choices below made explicit.
//
// Floating base
// -------------
//   Orientation  the IMU frame's world orientation composed with the fixed IMU-to-base
//                transform of the model (the IMU frame must be fixed to the base link).
//                Roll and pitch always come from the IMU. Yaw (YawSource):
//                  Anchor    the heading of the support soles: the base is turned
//                            about the world vertical so that each anchor sole's heading
//                            (the angle of its x axis projected on the horizontal plane)
//                            equals its anchor's heading, blended by the anchor weights.
//                            On hardware the IMU's yaw drifts and the feet do not turn,
//                            so this is the yaw that stays put (lipm_walking_controller
//                            does the same). It is a rotation about the world z axis, so
//                            the IMU's gravity direction (roll, pitch) is left unchanged.
//                  Imu       the IMU's yaw as reported.
//                  Gyro (default)  the previous tick's base orientation turned by the
//                            gyro's rate over the IMU samples' interval, less the estimated
//                            bias about the vertical; its heading replaces the IMU's. The
//                            first estimate takes the anchors' yaw. A sole that twists while
//                            loaded (a soft sole on stones) turns the base with it, which
//                            Anchor cannot see: the twist then enters the next foot's anchor
//                            and the walk's odometry (docs/identification.md: 15 mm of COM
//                            drift in 12 brisk steps). Gyro sees it, and drifts by the
//                            gyro's bias instead (1e-3 rad/s: 1.1 deg in 20 s): it wants a
//                            calibrated gyro. Optionally (gyro_heading_time_constant_s > 0),
//                            while the feet stand still (the caller says so, e.g. standing
//                            before a walk, and both feet are anchors in double support) the
//                            heading is pulled to the anchors' and the bias about the
//                            vertical estimated, a critically damped observer with both
//                            poles at -1 / gyro_heading_time_constant_s; while walking the
//                            gyro alone, bias frozen. Off by default: soft soles on stones
//                            settle in yaw while the robot stands (0.4 deg in 1.4 s, both
//                            feet together), which the observer takes for a bias
//                            (docs/identification.md, "Heading odometry").
//                Invalid or stale IMU: the last base orientation is held (flag imu_valid);
//                before any valid IMU sample, the base orientation is the one that puts
//                the anchor soles flat at their anchors' heading.
//   Position     forward kinematics from the encoders with the base placed so that each
//                anchor sole origin sits at its anchor position (contacts do not
//                translate). In double support the two solutions are blended with the
//                anchor weights (below), so the base does not jump at contact switches.
//   Anchors      one world pose per foot in contact: the sole pose at the moment the
//                contact was established (horizontal position and heading from the
//                current estimate, height set to the ground height: terrain-blind, flat
//                ground at the initial sole height, the mean of the two initial sole
//                heights). init() takes the initial world stance as the first anchors.
//                With a yaw source other than Anchor, an anchor's heading follows its
//                sole's estimated heading while it is an anchor (held while the gyro
//                observer runs): the controller holds a foot in contact at its anchor, and
//                a sole that twists under load must be held where it is, not turned back
//                through the body (paper_gravel seed 8017 at T_p 0.44 s: the body yawed
//                5 deg and fell).
//   Which feet   a foot is an anchor when the contact detector says it is loaded AND the
//                WPG's expected phase has it on the ground: a foot the WPG swings is never
//                an anchor, even when loaded (early touchdown, scuffing). If that leaves
//                none (the WPG's support foot reads unloaded), the loaded feet are used
//                alone; if none is loaded (airborne, both F/T invalid), the previous
//                anchors are kept. Both fallbacks raise anchor_fallback.
//   Weights      AnchorBlend::ForceRatio (default): w_i proportional to
//                max(0, F_n,i - contact_on_force_N) over the anchor feet (F_n the
//                sole-normal force). A foot becomes an anchor when F_n crosses the on
//                threshold and stops being one below the off threshold, both where its
//                weight is already zero: the blend is continuous at every switch.
//                AnchorBlend::Phase: in double support the caller gives the left foot's
//                weight (dsp_left_weight, e.g. the WPG's DSP progress towards the left
//                foot), clamped to [0, 1]; continuity is then the caller's: the weight must
//                reach 0 (1) before the left (right) foot leaves. A non-finite weight
//                falls back to the force ratio.
//
// COM
// ---
//   com_pos_world  whole-body COM from FK at the estimated base.
//   com_vel_world  ComVelocitySource::Kinematic (default): the COM Jacobian times
//                  v = [v_base, w_base, qdot], w_base from the gyro, v_base such that the
//                  weighted anchor sole origins do not move (same assumption as the
//                  position). FiniteDifference: (com_k - com_{k-1}) / control_period_s.
//                  Either is low-passed by a first-order filter with cut-off
//                  com_velocity_cutoff_hz (<= 0: off), time constant tau = 1/(2 pi f_c).
//                  The filter delays the velocity by about tau (8 ms at 20 Hz). In the
//                  ZMP-COM tracking (paper III) the velocity error this causes is about
//                  tau * xddot_com = tau * omega^2 (x_com - x_zmp): at 20 Hz and
//                  omega^2 = g / 0.78, 0.10 m/s per metre of COM-ZMP offset, i.e. 5 mm/s
//                  for a 5 cm offset, which the gain k_r2 (-0.80) turns into a 4 mm error of
//                  the control ZMP. A lower cut-off trades that for less encoder noise.
//
// Forces, CoPs, ZMP
// -----------------
//   Sensor wrench  hal::ForceTorqueSample: exerted by the environment on the robot, in the
//                  sensor frame, about the sensor origin; force_torque[index(Side)].
//   Foot weight    the sensor also carries the links below it (the foot). With
//                  compensate_foot_weight, their static weight is removed so that the
//                  outputs are the ground reaction: F = F_sensor + m g e_z,
//                  M = M_sensor + (c - p) x (m g e_z) about p, c the links' COM (the foot's
//                  inertial forces in swing are not compensated). "Below the sensor" is the
//                  sensor frame's subtree, or its parent link's subtree when the sensor
//                  frame is a massless frame on a fixed joint (the URDF's convention for
//                  HRP-4: l_ankle_ft on L_FOOT_LINK).
//   Per foot       moment transfer to the sole origin, M_sole = M_sensor + r x F with
//                  r = p_sensor - p_sole (0.055 m on HRP-4), expressed in sole axes; CoP on
//                  the sole plane (sole z = 0): cop_sole = (-M_y / F_z, M_x / F_z, 0).
//                  Below min_cop_force_N (sole-normal force) the CoP is undefined: the last
//                  valid cop_sole/cop_world are kept and cop_valid is false.
//   Net ZMP        on the horizontal ground plane (z = ground height): the feet's
//                  wrenches summed about a LOCAL point (the midpoint of the two sole
//                  origins, dropped on the plane), never the world origin (mc_rtc's
//                  stabiliser failed far from the origin from that). Valid when the net
//                  vertical force is at least min_zmp_force_N; otherwise the last valid
//                  value is kept and zmp_valid is false. A foot whose F/T is invalid is
//                  left out if it is not in contact; if it is in contact the ZMP is held.
//
// Contact detection
// -----------------
//   Per foot, hysteresis on the sole-normal ground force: off -> on when F_n >=
//   contact_on_force_N, on -> off when F_n < contact_off_force_N. Invalid F/T: state held.
//   init() starts both feet in contact (the initial stance).
//
// Validity (all checks real-time, no exceptions)
// ---------
//   Joints  every joint_valid true, positions and velocities finite, sample age within
//           max_sensor_age_s (<= 0: no age check). Otherwise nothing is updated: the
//           whole previous estimate is held and kinematics_valid is false.
//   IMU     valid flag, finite quaternion of norm within 0.1 of 1, finite gyro, age.
//   F/T     valid flag, finite, age. Invalid: that foot's sole-frame wrench is held
//           (ft_valid false), its contact state held.
//   update() returns true only when every input was valid.
//
// Model / data split: init() copies the kinematic model and sizes every buffer; update()
// does not allocate, throw, lock or do I/O.
#pragma once

#include "softwalk/hal/types.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/stance.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>

namespace softwalk {

enum class YawSource : std::uint8_t { Anchor = 0, Imu = 1, Gyro = 2 };
enum class AnchorBlend : std::uint8_t { ForceRatio = 0, Phase = 1 };
enum class ComVelocitySource : std::uint8_t { Kinematic = 0, FiniteDifference = 1 };

struct EstimatorConfig {
  double control_period_s = 0.005;  ///< tick period, for the filter and finite differences [s]
  double gravity_mps2 = 9.81;       ///< [m/s^2]
  double contact_on_force_N = 50.0;   ///< sole-normal force to declare a contact [N]
  double contact_off_force_N = 20.0;  ///< below it the contact is lost [N]; < on threshold
  double min_cop_force_N = 15.0;      ///< per-foot CoP defined at and above it [N]
  double min_zmp_force_N = 30.0;      ///< net ZMP defined at and above it (world z) [N]
  ComVelocitySource com_velocity_source = ComVelocitySource::Kinematic;
  double com_velocity_cutoff_hz = 20.0;  ///< first-order low-pass cut-off; <= 0: no filter
  YawSource yaw_source = YawSource::Gyro;
  /// YawSource::Gyro: time constant of the heading's pull to the anchors and of the gyro
  /// bias estimate while the feet stand still; <= 0: neither (the gyro as it reads) [s].
  double gyro_heading_time_constant_s = 0.0;
  AnchorBlend anchor_blend = AnchorBlend::ForceRatio;
  bool compensate_foot_weight = true;  ///< remove the static weight of the links below the F/T
  double max_sensor_age_s = 0.05;      ///< older samples are stale; <= 0: no age check [s]
};

/// One foot's estimate. Forces are the ground reaction on the foot (environment on robot).
struct FootEstimate {
  Eigen::Isometry3d sole_pose_world = Eigen::Isometry3d::Identity();  ///< from FK
  /// Where this foot's contact is assumed fixed: position and heading (z axis vertical).
  Eigen::Isometry3d anchor_pose_world = Eigen::Isometry3d::Identity();
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();   ///< [N] world axes
  Eigen::Vector3d force_sole = Eigen::Vector3d::Zero();    ///< [N] sole axes
  Eigen::Vector3d moment_sole = Eigen::Vector3d::Zero();   ///< [Nm] about the sole origin, sole axes
  Eigen::Vector3d cop_sole = Eigen::Vector3d::Zero();      ///< [m] on the sole plane (z = 0)
  Eigen::Vector3d cop_world = Eigen::Vector3d::Zero();     ///< [m] the same point in world
  double normal_force_N = 0.0;  ///< force_sole.z()
  double anchor_weight = 0.0;   ///< share of this foot in the base position, in [0, 1]
  bool ft_valid = false;        ///< this tick's F/T sample was used
  bool cop_valid = false;       ///< cop_* computed this tick (else held)
  bool contact = false;         ///< contact detector (hysteresis)
  bool expected_contact = false;  ///< the WPG's phase has this foot on the ground
  bool anchor = false;          ///< used as a kinematic anchor this tick
};

struct EstimatorOutput {
  int64_t stamp_ns = 0;  ///< RobotState::stamp_ns of the last update()
  Eigen::Isometry3d base_pose_world = Eigen::Isometry3d::Identity();
  Eigen::Vector3d base_lin_vel_world = Eigen::Vector3d::Zero();  ///< base origin [m/s]
  Eigen::Vector3d base_ang_vel_world = Eigen::Vector3d::Zero();  ///< [rad/s]
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();       ///< [m]
  Eigen::Vector3d com_vel_world = Eigen::Vector3d::Zero();       ///< filtered [m/s]
  Eigen::Vector3d com_vel_raw_world = Eigen::Vector3d::Zero();   ///< before the filter [m/s]
  Eigen::Vector3d zmp_world = Eigen::Vector3d::Zero();  ///< on the ground plane [m]
  Eigen::Vector3d net_force_world = Eigen::Vector3d::Zero();  ///< sum of the feet's forces [N]
  double ground_height_world = 0.0;  ///< height of the (flat) ground plane [m]
  std::array<FootEstimate, 2> foot{};  ///< per Side index
  bool has_estimate = false;     ///< at least one update() had valid joints
  bool kinematics_valid = false;  ///< joints valid this tick (else everything held)
  bool imu_valid = false;        ///< IMU used this tick (else orientation held)
  bool zmp_valid = false;        ///< zmp_world computed this tick (else held)
  bool contact_mismatch = false;  ///< detector and WPG phase disagree on a foot
  bool anchor_fallback = false;   ///< anchors not from detector AND WPG (see header)
  double gyro_bias_z_radps = 0.0;  ///< YawSource::Gyro: estimated bias about the vertical

  const FootEstimate& operator[](Side s) const { return foot[static_cast<size_t>(index(s))]; }
};

class Estimator {
 public:
  /// Copies the model, resolves the frames of `robot`, validates `config` and the initial
  /// stance (finite poses, orthonormal rotations), and sets both feet in contact with these
  /// poses as anchors. Throws std::invalid_argument with one message naming what is wrong.
  void init(const KinematicModel& model, const RobotDescription& robot,
            const EstimatorConfig& config, const Eigen::Isometry3d& initial_left_sole_world,
            const Eigen::Isometry3d& initial_right_sole_world);

  /// One tick. `expected_phase` is the WPG's support phase; `dsp_left_weight` is the left
  /// foot's anchor weight in double support with AnchorBlend::Phase (ignored otherwise);
  /// `feet_still`: the feet are not moving on the ground (standing, not walking), so the
  /// gyro heading may be corrected to the anchors' (YawSource::Gyro).
  /// Returns true when every input was valid and used. Real-time; before init() it
  /// returns false and does nothing.
  bool update(const hal::RobotState& state, StancePhase expected_phase,
              double dsp_left_weight = std::numeric_limits<double>::quiet_NaN(),
              bool feet_still = false) noexcept;

  const EstimatorOutput& output() const { return out_; }
  const EstimatorConfig& config() const { return config_; }
  bool initialized() const { return data_.has_value(); }
  /// Forward kinematics of the last tick's encoders with the base frame at the origin
  /// (valid when has_estimate); output().base_pose_world places it in the world.
  const KinematicData& kinematics() const { return *data_; }
  const KinematicModel& model() const { return *model_; }
  /// Mass whose weight is removed from each F/T reading [kg] (0 without compensation).
  double massBelowSensorKg(Side s) const { return foot_mass_kg_[static_cast<size_t>(index(s))]; }

 private:
  struct FootFrames {
    int sole = -1;
    int sensor = -1;
    int below_sensor = -1;  ///< frame whose subtree is the mass carried by the sensor
  };
  bool jointsUsable(const hal::RobotState& state) const;
  bool imuUsable(const hal::RobotState& state) const;
  bool ftUsable(const hal::RobotState& state, int foot) const;
  /// Anchor weights over the feet in `set`; writes `weights` (zero outside the set).
  void anchorWeights(const std::array<bool, 2>& set, StancePhase phase, double dsp_left_weight,
                     std::array<double, 2>& weights) const;
  /// Base orientation and position placing the weighted anchor soles on their anchors,
  /// from the provisional base orientation R0 (IMU roll/pitch) and X_base_sole_.
  /// `yaw` (when finite) is the turn about the world z applied to R0 instead of the anchors'.
  void solveBase(const std::array<double, 2>& weights, const Eigen::Matrix3d& R0, double yaw,
                 Eigen::Matrix3d& R_world_base, Eigen::Vector3d& p_world_base) const;

  std::optional<KinematicModel> model_;
  std::optional<KinematicData> data_;
  EstimatorConfig config_;
  std::array<FootFrames, 2> frames_{};
  std::array<double, 2> foot_mass_kg_{{0.0, 0.0}};
  int imu_frame_ = -1;
  Eigen::Matrix3d R_base_imu_ = Eigen::Matrix3d::Identity();
  double filter_alpha_ = 1.0;
  int64_t max_age_ns_ = 0;

  // State carried between ticks.
  std::array<bool, 2> anchor_{{true, true}};
  /// Sole poses in the base frame, from this tick's encoders.
  std::array<Eigen::Isometry3d, 2> X_base_sole_{{Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}};
  /// Ground wrench of each foot about its sole origin in sole axes (held when F/T invalid).
  std::array<Eigen::Vector3d, 2> force_sole_{{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  std::array<Eigen::Vector3d, 2> moment_sole_{{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  std::array<bool, 2> contact_{{true, true}};
  std::array<double, 2> anchor_heading_{{0.0, 0.0}};
  std::array<Eigen::Vector3d, 2> anchor_pos_world_{
      {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  Eigen::Matrix3d R_world_base_held_ = Eigen::Matrix3d::Identity();
  bool have_orientation_ = false;
  int64_t last_imu_stamp_ns_ = 0;  ///< of the last IMU sample used (YawSource::Gyro)
  bool have_imu_stamp_ = false;
  double gyro_bias_z_ = 0.0;  ///< [rad/s] about the world vertical
  Eigen::Vector3d gyro_world_held_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_prev_world_ = Eigen::Vector3d::Zero();
  bool have_com_prev_ = false;
  bool have_filter_ = false;
  Eigen::VectorXd v_;  ///< generalized velocity buffer, size nv
  EstimatorOutput out_;
};

}  // namespace softwalk
