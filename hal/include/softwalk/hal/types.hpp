// Typed robot state and joint command exchanged between the controller and a HAL backend.
//
// Units are SI throughout (m, rad, s, N, Nm). Arrays are indexed in the controller's joint
// order, the order of HalDescription::joint_names, which is the kinematic model's order;
// every backend maps names to its own indices once, at configure time.
//
// All buffers are sized once by resize() at configure time; read()/write() never resize.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace softwalk::hal {

/// One 6-axis force/torque sensor sample.
/// Sign convention: the wrench exerted BY THE ENVIRONMENT ON THE ROBOT (ground -> sole ->
/// sensor -> ankle), expressed in the sensor frame, about the sensor frame origin. A robot
/// standing still on flat ground reads force_sensor.z() ~ +(its weight share below the
/// sensor) when the sensor's z axis points up.
struct ForceTorqueSample {
  Eigen::Vector3d force_sensor = Eigen::Vector3d::Zero();   ///< [N]
  Eigen::Vector3d torque_sensor = Eigen::Vector3d::Zero();  ///< [Nm] about the sensor origin
  int64_t stamp_ns = 0;  ///< time the sample was taken [ns]
  bool valid = false;
};

/// Inertial measurement unit sample (on the pelvis for HRP-4).
struct ImuSample {
  /// Orientation of the IMU frame in the world frame, as the IMU's own filter reports it
  /// (gravity-aligned; yaw may drift on hardware).
  Eigen::Quaterniond orientation_world_imu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity_imu = Eigen::Vector3d::Zero();  ///< [rad/s] in IMU frame
  /// Specific force in IMU frame [m/s^2]: reads +g upward at rest.
  Eigen::Vector3d linear_acceleration_imu = Eigen::Vector3d::Zero();
  int64_t stamp_ns = 0;
  bool valid = false;
};

/// What a backend knows about a joint beyond its values: the servo's and the link's word.
/// The safety filter turns every status but Ok and Stale into a safety event (Stale is
/// judged by joint_valid and the stamps). Values are stable: they go into logs.
enum class JointStatus : uint8_t {
  Ok = 0,
  Stale = 1,       ///< no fresh sample this tick (joint_valid is false)
  LinkErrors = 2,  ///< its frames were corrupted, duplicated or late beyond the backend's
                   ///< tolerance (the values may still be valid)
  BusOff = 3,      ///< its bus went bus-off (latched by the backend)
  ServoHold = 4,   ///< the servo latched a safe state of its own (watchdog timeout, e-stop)
  ServoFault = 5,  ///< the servo reports a fault (fault bits, fault state)
  ServoOff = 6,    ///< the power stage is off though not commanded off (power fault)
};

const char* toString(JointStatus status);

/// What the HAL read from the robot in one tick.
struct RobotState {
  int64_t stamp_ns = 0;                 ///< time of this read() [ns], from the HAL's clock
  Eigen::VectorXd joint_position;       ///< [rad]
  Eigen::VectorXd joint_velocity;       ///< [rad/s]
  Eigen::VectorXd joint_torque;         ///< [Nm] as the servo reports or estimates it
  Eigen::Matrix<int64_t, Eigen::Dynamic, 1> joint_stamp_ns;  ///< per-joint sample time [ns]
  Eigen::Array<bool, Eigen::Dynamic, 1> joint_valid;         ///< false: stale or faulty
  std::vector<JointStatus> joint_status;  ///< per joint; all Ok for backends without one
  std::vector<ForceTorqueSample> force_torque;  ///< one per HalDescription::ft_sensor_frames
  ImuSample imu;

  void resize(int num_joints, int num_ft_sensors) {
    joint_position.setZero(num_joints);
    joint_velocity.setZero(num_joints);
    joint_torque.setZero(num_joints);
    joint_stamp_ns.setZero(num_joints);
    joint_valid.setConstant(num_joints, false);
    joint_status.assign(static_cast<size_t>(num_joints), JointStatus::Ok);
    force_torque.assign(static_cast<size_t>(num_ft_sensors), ForceTorqueSample{});
  }
};

/// How the servos should behave. Tiers follow the safety design: position control in
/// normal operation; damped hold then zero-torque damping as safe states; Off only for
/// power or servo faults (a biped with servos off falls).
enum class ServoMode : uint8_t {
  Position = 0,           ///< track position (+ velocity and torque feed-forward)
  DampedHold = 1,         ///< hold the last position with low stiffness and damping
  ZeroTorqueDamping = 2,  ///< no stiffness, damping only
  Off = 3,                ///< servos powered off
};

const char* toString(ServoMode mode);

/// A joint command. write() returns the command actually applied (after limits).
struct JointCommand {
  int64_t stamp_ns = 0;
  ServoMode mode = ServoMode::Position;
  Eigen::VectorXd position;     ///< [rad]
  Eigen::VectorXd velocity_ff;  ///< [rad/s] feed-forward
  Eigen::VectorXd torque_ff;    ///< [Nm] feed-forward

  void resize(int num_joints) {
    position.setZero(num_joints);
    velocity_ff.setZero(num_joints);
    torque_ff.setZero(num_joints);
  }
};

/// What the controller tells a backend at init: which joints, in which order, which
/// sensors, at which period. Backend-specific settings go to the backend's constructor.
struct HalDescription {
  std::vector<std::string> joint_names;       ///< controller (model) joint order
  std::vector<std::string> ft_sensor_frames;  ///< URDF frame names, e.g. left then right
  std::string imu_frame;                      ///< URDF frame name of the IMU
  double control_period_s = 0.005;
};

}  // namespace softwalk::hal
