// MuJoCo backend of the HAL: the robot of the generated world (softwalk/sim/world.hpp)
// simulated in lockstep with the control tick. It lives in sim/ with the world it steps:
// everything that links MuJoCo is under sim/, the hal/ folder holds the interface and the
// hardware backends.
//
// write() applies the command and steps the physics control_period / physics_step times;
// read() reports the state after the last step. The clock is the physics clock (an
// integer count of physics steps), so a run is deterministic: the same commands give
// bit-identical states.
//
// Servo modes (every actuated joint is a PD position servo, see sim/world/world.cpp):
//   Position           tau = kp (q* - q) + kd (qd_ff - qd) + tau_ff, clamped at the effort
//   DampedHold         kp * damped_hold_kp_fraction towards the position held when the mode
//                      was entered (the last position target, or the measured position when
//                      coming from an unpowered mode), damping kd
//   ZeroTorqueDamping  tau = -kd qd
//   Off                tau = 0
// Joint armature and viscous damping act in every mode (they are mechanics, not control).
// Actuated joints that the controller does not command (not in HalDescription::joint_names)
// follow the commanded mode, holding their initial position.
//
// MuJoCo messages: this backend installs mju_user_warning / mju_user_error once per
// process (nothing is written to MUJOCO_LOG.TXT). Warnings raised during a HAL call are
// counted by that HAL (warningCount(), lastWarning()). A MuJoCo error raised during a HAL
// call becomes HalStatus::Error with the message in lastError(); outside HAL calls it is
// thrown as std::runtime_error (MuJoCo's error handler must not return).
#pragma once

#include "softwalk/hal/ground_truth.hpp"
#include "softwalk/hal/robot_hal.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/sim/world.hpp"

#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <vector>

namespace softwalk::hal {

struct MujocoHalOptions {
  RobotDescription robot;
  sim::WorldOptions world;  ///< world.timestep_s is the physics step
  /// DampedHold stiffness as a fraction of each joint's servo kp.
  double damped_hold_kp_fraction = 0.1;
  sim::SensorNoiseOptions noise;  ///< off by default
};

class MujocoHal final : public RobotHal, public GroundTruthSource {
 public:
  explicit MujocoHal(MujocoHalOptions options);
  ~MujocoHal() override;
  MujocoHal(const MujocoHal&) = delete;
  MujocoHal& operator=(const MujocoHal&) = delete;

  const char* name() const override { return "mujoco"; }

  /// Builds the world from the options and validates desc against it: every joint name an
  /// actuated joint, every F/T frame one of the robot's F/T sensor frames, the IMU frame the
  /// robot's IMU frame, control period a positive integer multiple of the physics step.
  HalStatus init(const HalDescription& desc) override;
  /// Loads the model (from memory), sizes everything, puts the robot in half-sitting with
  /// the lower sole on the ground at the world origin, servos off.
  HalStatus configure() override;
  /// Servos on in Position mode, holding the current joint positions.
  HalStatus activate() override;
  HalStatus read(RobotState& state) override;
  HalStatus write(const JointCommand& desired, JointCommand& applied) override;
  /// Servos to DampedHold; the simulation does not advance until the next activate().
  HalStatus deactivate() override;

  LifecycleState lifecycleState() const override { return lifecycle_; }
  const Clock& clock() const override { return clock_; }
  const char* lastError() const override { return error_.c_str(); }

  // ---- simulation only ----------------------------------------------------------------

  /// Sets the base pose and the commanded joints (controller order; other joints keep their
  /// initial position), zero velocities. Only while Inactive (after configure(), before
  /// activate()).
  HalStatus setInitialState(const Eigen::Isometry3d& base_pose_world, const Eigen::VectorXd& q);
  /// Same, then moves the base vertically so that the lower foot just touches the ground
  /// under it, using MuJoCo's own forward kinematics: the highest point of the terrain under
  /// each sole's contact points (the rigid sole's rectangle, or the unloaded pads, which are
  /// WorldModel::sole_thickness_m below the sole frame) meets that point.
  HalStatus setInitialStateOnGround(const Eigen::Isometry3d& base_pose_world,
                                    const Eigen::VectorXd& q);
  /// write() with one servo mode per commanded joint (controller order) instead of
  /// desired.mode, which the joints the controller does not command follow. For a servo
  /// emulator whose servos change state one by one (a watchdog timeout, a servo fault).
  HalStatus writePerJointModes(const JointCommand& desired, const ServoMode* joint_modes,
                               JointCommand& applied);
  /// Fills `out` from the current simulation state (no allocation).
  void groundTruth(SimGroundTruth& out) const override;
  /// Plant change during an episode (scenario plant.servo_changes): every servo's kp and kd
  /// become the simulated robot's (world().joints, i.e. after the plant's initial scales)
  /// times these factors, in whatever mode it is. Factors > 1 are refused (false): the
  /// physics step was checked against the initial servos.
  bool scaleServoGains(double kp_factor, double kd_factor);

  /// Direct access for the harness and tests. write() relies on mjData being forwarded at
  /// the current state: after editing qpos/qvel (or anything before the acceleration
  /// stage) call mj_forward(). Forces such as xfrc_applied may be set freely.
  const mjModel* model() const { return model_; }
  mjModel* model() { return model_; }
  const mjData* data() const { return data_; }
  mjData* data() { return data_; }
  const sim::WorldModel& world() const { return world_; }
  /// Physics steps per control period (valid after init()).
  int substeps() const { return substeps_; }
  int64_t physicsSteps() const { return physics_steps_; }
  int warningCount() const { return messages_.warning_count; }
  const char* lastWarning() const { return messages_.last_warning.data(); }

  /// What the physics did over the write() calls since configure(): per physics step (and
  /// per sensor pass, the forward pass that ends each write()), the contacts, constraint
  /// rows and constraint solver iterations, and the wall time spent stepping.
  struct PhysicsStats {
    int64_t steps = 0;            ///< physics steps
    int64_t forward_passes = 0;   ///< sensor passes (one per write())
    int64_t contacts_sum = 0;     ///< over the steps
    int contacts_max = 0;
    int64_t rows_sum = 0;         ///< constraint rows (nefc), over the steps
    int rows_max = 0;
    int64_t sliding_sum = 0;      ///< contacts sliding (on the friction cone), over the steps
    int64_t iterations_sum = 0;   ///< solver iterations, over steps and sensor passes
    int iterations_max = 0;
    double wall_s = 0.0;          ///< wall time inside write()'s stepping and sensor passes
  };
  const PhysicsStats& physicsStats() const { return stats_; }

  /// Where the process-wide MuJoCo message handlers deliver messages during a HAL call.
  struct MessageSink {
    int warning_count = 0;
    std::array<char, 256> last_warning{};
  };

 private:
  class PhysicsClock final : public Clock {
   public:
    explicit PhysicsClock(const MujocoHal& hal) : hal_(hal) {}
    int64_t nowNs() const override { return hal_.physics_steps_ * hal_.physics_step_ns_; }

   private:
    const MujocoHal& hal_;
  };

  /// Per actuator (MuJoCo actuator index = position in world_.joints).
  struct Servo {
    int qpos_adr = 0;
    int dof_adr = 0;
    int controlled_index = -1;  ///< index in the controller's joint order, -1 if not commanded
    double kp = 0.0;
    double kd = 0.0;
    double damping = 0.0;     ///< the joint's own viscous damping
    double kd_now = 0.0;      ///< the kd the current mode applies
    double lower = 0.0;
    double upper = 0.0;
    bool limited = false;
    double effort = 0.0;    ///< <= 0: unlimited
    double velocity = 0.0;  ///< <= 0: unlimited
    double initial_position = 0.0;
    double target = 0.0;  ///< last position target
    ServoMode mode = ServoMode::Off;  ///< the gains in the model now
  };

  HalStatus fail(const char* what);
  void setServoGains(ServoMode mode);
  void setServoGain(size_t actuator, ServoMode mode);
  /// The servo's torque on its joint: the actuator's, less kd qd with ServoDamping::Joint.
  double servoTorque(size_t actuator) const;
  /// ServoDamping::Joint: each effort-limited actuator's force range, shifted by kd qd.
  void updateServoForceRanges();
  HalStatus writeModes(const JointCommand& desired, const ServoMode* joint_modes,
                       JointCommand& applied);
  void forwardAfterStateChange();
  void releaseModel();

  MujocoHalOptions options_;
  HalDescription desc_;
  sim::WorldModel world_;
  LifecycleState lifecycle_ = LifecycleState::Unconfigured;
  ErrorText error_;
  MessageSink messages_;
  PhysicsClock clock_{*this};

  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;

  int64_t physics_step_ns_ = 0;
  int64_t physics_steps_ = 0;
  int substeps_ = 0;
  bool failed_ = false;
  PhysicsStats stats_;

  std::vector<Servo> servos_;
  std::vector<int> controlled_actuator_;  ///< controller joint index -> actuator index
  std::vector<int> ft_force_adr_;         ///< per HalDescription F/T sensor, sensordata address
  std::vector<int> ft_torque_adr_;
  int imu_quat_adr_ = -1;
  int imu_gyro_adr_ = -1;
  int imu_accel_adr_ = -1;
  int com_pos_adr_ = -1;
  int com_vel_adr_ = -1;
  int base_body_ = -1;
  int root_qpos_adr_ = 0;
  int root_dof_adr_ = 0;
  std::array<int, 2> sole_site_{{-1, -1}};
  std::vector<int> geom_side_;  ///< per geom: Side index of the foot it belongs to, or -1
  std::vector<char> geom_is_pad_;  ///< per geom: a soft-sole pad
  std::array<std::vector<int>, 2> pad_geoms_;  ///< per Side index: the soft sole's pad geoms
  mutable std::vector<double> pad_compression_;  ///< per geom, groundTruth()'s scratch [m]

  /// Seeded Gaussian noise (SplitMix64 + Box-Muller: the same numbers on every platform).
  class NoiseSource {
   public:
    void reset(uint64_t seed) { state_ = seed; has_spare_ = false; }
    double gaussian(double std_dev);

   private:
    uint64_t state_ = 0;
    bool has_spare_ = false;
    double spare_ = 0.0;
  };
  NoiseSource noise_;
  std::vector<Eigen::Vector3d> ft_force_bias_;   ///< per HalDescription F/T sensor
  std::vector<Eigen::Vector3d> ft_torque_bias_;
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  int bad_qacc_count_ = 0;
};

}  // namespace softwalk::hal
