// The bottom of the telemetry library: the channels of a softwalk log and of the live
// stream, their types and fingerprints, the run's metadata message, the fixed-size record of
// one tick (TelemetrySnapshot) and every conversion from the controller's and the HAL's
// types into the LCM messages. The log writer (telemetry_log.hpp), the validated reader
// (telemetry_reader.hpp), the CSV export (telemetry_csv.hpp) and the live publisher
// (telemetry_publisher.hpp) each depend on this file only, so that a log and a live stream
// carry the same messages with the same values.
//
// Target softwalk_telemetry: the controller's types, the HAL types and the generated LCM
// types; no simulator (hal::SimGroundTruth is a plain type).
#pragma once

#include "softwalk/controller.hpp"
#include "softwalk/estimator.hpp"
#include "softwalk/hal/ground_truth.hpp"
#include "softwalk/hal/types.hpp"
#include "softwalk/robot_description.hpp"

#include <softwalk_lcm/can_status_t.hpp>
#include <softwalk_lcm/controller_status_t.hpp>
#include <softwalk_lcm/joint_command_t.hpp>
#include <softwalk_lcm/log_metadata_t.hpp>
#include <softwalk_lcm/loop_timing_t.hpp>
#include <softwalk_lcm/robot_state_t.hpp>
#include <softwalk_lcm/sim_truth_t.hpp>
#include <softwalk_lcm/stabilizer_t.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace softwalk::sim {

// Channel names. One type per channel (the two command channels share joint_command_t).
inline constexpr const char* SOFTWALK_ROBOT_STATE = "SOFTWALK_ROBOT_STATE";
inline constexpr const char* SOFTWALK_COMMAND_DESIRED = "SOFTWALK_COMMAND_DESIRED";
inline constexpr const char* SOFTWALK_COMMAND_APPLIED = "SOFTWALK_COMMAND_APPLIED";
inline constexpr const char* SOFTWALK_STABILIZER = "SOFTWALK_STABILIZER";
inline constexpr const char* SOFTWALK_CONTROLLER_STATUS = "SOFTWALK_CONTROLLER_STATUS";
inline constexpr const char* SOFTWALK_LOOP_TIMING = "SOFTWALK_LOOP_TIMING";
inline constexpr const char* SOFTWALK_SIM_TRUTH = "SOFTWALK_SIM_TRUTH";
inline constexpr const char* SOFTWALK_METADATA = "SOFTWALK_METADATA";
/// Optional: written only by runs through the CAN HAL, every kCanStatusEveryTicks ticks.
inline constexpr const char* SOFTWALK_CAN_STATUS = "SOFTWALK_CAN_STATUS";
inline constexpr int kCanStatusEveryTicks = 10;

/// The channels of a softwalk log, in the order of a tick's events (metadata last here,
/// although it is the log's first event).
enum class LogChannel : int {
  RobotState = 0,
  CommandDesired,
  CommandApplied,
  Stabilizer,
  ControllerStatus,
  LoopTiming,
  SimTruth,
  Metadata,
  CanStatus,  ///< optional (--hal can), not every tick
};
inline constexpr int kNumLogChannels = 9;

/// Channel name, lcm type name ("softwalk_lcm.stabilizer_t") and fingerprint of a channel.
struct LogChannelInfo {
  LogChannel channel;
  const char* name;
  const char* type_name;
  int64_t type_hash;
};
const std::array<LogChannelInfo, kNumLogChannels>& logChannels();
/// The channel called `name`, or nullptr.
const LogChannelInfo* findLogChannel(const std::string& name);

/// Largest joint count a reader accepts (bounds every joint array before decoding).
inline constexpr int kMaxLogJoints = 1024;

/// What the metadata event says about the run.
struct TelemetryLogMetadata {
  std::string softwalk_version = "unknown";
  std::string git_hash = "unknown";
  std::string scenario_name;
  std::string config_text;  ///< the whole configuration (scenario and robot YAML) as text
  int64_t seed = 0;
  bool simulated = true;
  double control_period_s = 0.005;
  SoleGeometry sole;  ///< the sole rectangle, for readers that draw the support area
  std::vector<std::string> joint_names;  ///< controller joint order
  int64_t start_stamp_ns = 0;  ///< HAL clock at open (simulated time): the metadata's stamp
};

/// A type fingerprint as the log's readers print it: 0x followed by 16 hex digits.
std::string fingerprintHex(int64_t type_hash);

/// The metadata message of `metadata` (the log's first event and the live stream's
/// repeated one): configuration, joint order, and the type and fingerprint of every channel.
/// Tick 0, stamped metadata.start_stamp_ns.
softwalk_lcm::log_metadata_t metadataMessage(const TelemetryLogMetadata& metadata);

/// Largest joint count a snapshot holds (HRP-4 has 34 actuated joints).
inline constexpr int kMaxSnapshotJoints = 64;

/// One tick's record, fixed size (no heap member): what TelemetryLog::record() takes, with
/// the joint vectors in arrays of kMaxSnapshotJoints. Copying it never allocates.
struct TelemetrySnapshot {
  struct Command {
    hal::ServoMode mode = hal::ServoMode::Position;
    std::array<double, kMaxSnapshotJoints> position{};     ///< [rad]
    std::array<double, kMaxSnapshotJoints> velocity_ff{};  ///< [rad/s]
    std::array<double, kMaxSnapshotJoints> torque_ff{};    ///< [Nm]
  };

  int64_t tick = 0;
  int64_t stamp_ns = 0;        ///< HAL clock of the tick [ns]
  uint32_t channel_mask = 0;   ///< bit LogChannel: the channels due this tick
  int32_t num_joints = 0;
  std::array<double, kMaxSnapshotJoints> joint_position{};  ///< [rad]
  std::array<double, kMaxSnapshotJoints> joint_velocity{};  ///< [rad/s]
  std::array<double, kMaxSnapshotJoints> joint_torque{};    ///< [Nm]
  std::array<bool, kMaxSnapshotJoints> joint_valid{};
  std::array<hal::ForceTorqueSample, 2> force_torque{};     ///< left, right (absent: invalid zeros)
  hal::ImuSample imu;
  Command desired;
  Command applied;
  ControllerTelemetry telemetry;
  EstimatorOutput estimate;
  hal::SimGroundTruth truth;
  double tick_duration_us = 0.0;      ///< wall clock of Controller::update() (0 if not recorded)
  double max_tick_duration_us = 0.0;  ///< since start(), over every pushed tick
  int64_t overruns = 0;               ///< ticks since start() longer than the period
};

// Copying a snapshot into a ring slot must never touch the heap: no member may own memory.
static_assert(std::is_trivially_destructible_v<TelemetrySnapshot>,
              "TelemetrySnapshot must hold no heap-owning member (the tick copies it)");
static_assert(kNumLogChannels <= 32, "TelemetrySnapshot::channel_mask has 32 bits");

/// A joint message zeroed with its joint arrays n long (the only allocation of a stream).
void resizeJoints(softwalk_lcm::robot_state_t& m, int n);
void resizeJoints(softwalk_lcm::joint_command_t& m, int n);

/// The per-tick messages of one stream, sized once for the joint count (resize(), the only
/// allocation) and then filled from snapshots without allocating.
struct TelemetryMessages {
  softwalk_lcm::robot_state_t robot_state;
  softwalk_lcm::joint_command_t desired;
  softwalk_lcm::joint_command_t applied;
  softwalk_lcm::stabilizer_t stabilizer;
  softwalk_lcm::controller_status_t status;
  softwalk_lcm::loop_timing_t timing;
  softwalk_lcm::sim_truth_t truth;

  /// Every message zeroed, the joint arrays num_joints long.
  void resize(int num_joints);
  /// The largest encoded size of the per-tick messages (can_status_t included) [bytes].
  int largestEncodedSize() const;
};

namespace telemetry_detail {

inline uint32_t bit(LogChannel c) { return 1u << static_cast<unsigned>(c); }

inline void copy3(double (&dst)[3], const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) dst[i] = v[i];
}
inline void copy2(double (&dst)[2], const Eigen::Vector2d& v) {
  dst[0] = v.x();
  dst[1] = v.y();
}
inline void copy6(double (&dst)[6], const Eigen::Matrix<double, 6, 1>& v) {
  for (int i = 0; i < 6; ++i) dst[i] = v[i];
}
/// (w, x, y, z) with w >= 0: one sign for the same rotation, as the log writes it.
inline void copyQuat(double (&dst)[4], const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  dst[0] = q.w();
  dst[1] = q.x();
  dst[2] = q.y();
  dst[3] = q.z();
}

inline void copyJoints(std::array<double, kMaxSnapshotJoints>& dst, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) dst[static_cast<size_t>(i)] = v[i];
}

inline void copyCommand(TelemetrySnapshot::Command& dst, const hal::JointCommand& cmd) {
  dst.mode = cmd.mode;
  copyJoints(dst.position, cmd.position);
  copyJoints(dst.velocity_ff, cmd.velocity_ff);
  copyJoints(dst.torque_ff, cmd.torque_ff);
}

/// Copies one tick's inputs into a snapshot (no allocation): the one conversion shared by
/// the live publisher and the log writer, so that both give the same messages.
inline void captureSnapshot(TelemetrySnapshot& s, int num_joints, int64_t tick, int64_t stamp_ns,
                            const hal::RobotState& state, const hal::JointCommand& desired,
                            const hal::JointCommand& applied, const ControllerTelemetry& telemetry,
                            const EstimatorOutput& estimate, const hal::SimGroundTruth& truth) {
  s.tick = tick;
  s.stamp_ns = stamp_ns;
  s.num_joints = num_joints;
  copyJoints(s.joint_position, state.joint_position);
  copyJoints(s.joint_velocity, state.joint_velocity);
  copyJoints(s.joint_torque, state.joint_torque);
  for (Eigen::Index i = 0; i < state.joint_valid.size(); ++i) {
    s.joint_valid[static_cast<size_t>(i)] = state.joint_valid[i];
  }
  for (size_t i = 0; i < 2; ++i) {
    s.force_torque[i] = i < state.force_torque.size() ? state.force_torque[i] : hal::ForceTorqueSample{};
  }
  s.imu = state.imu;
  copyCommand(s.desired, desired);
  copyCommand(s.applied, applied);
  s.telemetry = telemetry;
  s.estimate = estimate;
  s.truth = truth;
}

inline void fillCommand(softwalk_lcm::joint_command_t& m, int64_t utime, int64_t tick,
                        const TelemetrySnapshot::Command& c) {
  m.utime = utime;
  m.tick = tick;
  m.mode = static_cast<int8_t>(c.mode);
  for (size_t i = 0; i < m.position.size(); ++i) {
    m.position[i] = c.position[i];
    m.velocity_ff[i] = c.velocity_ff[i];
    m.torque_ff[i] = c.torque_ff[i];
  }
}

inline void fillRobotState(softwalk_lcm::robot_state_t& m, int64_t utime, const TelemetrySnapshot& s) {
  m.utime = utime;
  m.tick = s.tick;
  for (size_t i = 0; i < m.joint_position.size(); ++i) {
    m.joint_position[i] = s.joint_position[i];
    m.joint_velocity[i] = s.joint_velocity[i];
    m.joint_torque[i] = s.joint_torque[i];
    m.joint_valid[i] = s.joint_valid[i];
  }
  const hal::ForceTorqueSample& left = s.force_torque[0];
  const hal::ForceTorqueSample& right = s.force_torque[1];
  copy3(m.ft_left_force, left.force_sensor);
  copy3(m.ft_left_torque, left.torque_sensor);
  m.ft_left_valid = left.valid;
  copy3(m.ft_right_force, right.force_sensor);
  copy3(m.ft_right_torque, right.torque_sensor);
  m.ft_right_valid = right.valid;
  const Eigen::Quaterniond& q = s.imu.orientation_world_imu;
  m.imu_orientation_wxyz[0] = q.w();
  m.imu_orientation_wxyz[1] = q.x();
  m.imu_orientation_wxyz[2] = q.y();
  m.imu_orientation_wxyz[3] = q.z();
  copy3(m.imu_angular_velocity, s.imu.angular_velocity_imu);
  copy3(m.imu_linear_acceleration, s.imu.linear_acceleration_imu);
  m.imu_valid = s.imu.valid;
}

inline void fillStabilizer(softwalk_lcm::stabilizer_t& m, int64_t utime, const TelemetrySnapshot& s) {
  const ControllerTelemetry& tel = s.telemetry;
  const EstimatorOutput& est = s.estimate;
  const StabilizerTelemetry& st = tel.stabilizer;
  m.utime = utime;
  m.tick = s.tick;
  m.active = tel.stabilizer_active;
  m.phase = static_cast<int8_t>(tel.reference.phase);
  // Support area: the controller's bounding box of the soles the reference has on the
  // ground, at their estimated poses (support_area.hpp; NaN without a foot in contact).
  for (int a = 0; a < 2; ++a) {
    m.support_min_world[a] = tel.support_box_world.min_world[a];
    m.support_max_world[a] = tel.support_box_world.max_world[a];
  }
  copy3(m.com_ref_world, tel.reference.com_pos_world);
  copy3(m.com_vel_ref_world, tel.reference.com_vel_world);
  copy3(m.com_measured_world, est.com_pos_world);
  copy3(m.com_vel_measured_world, est.com_vel_world);
  copy2(m.zmp_ref_world, tel.reference.zmp_world);
  copy2(m.zmp_measured_world, est.zmp_world.head<2>());
  m.zmp_measured_valid = est.zmp_valid;
  m.ground_height_world = est.ground_height_world;
  copy2(m.com_error, st.com_error);
  copy2(m.integral, st.integral);
  copy2(m.zmp_control_world, st.zmp_control_world);
  m.zmp_com_status = static_cast<int8_t>(st.zmp_com_status);
  copy2(m.zmp_lag_estimate, tel.zmp_lag_estimate_s);
  copy2(m.zmp_lag_design, tel.zmp_lag_design_s);
  for (int a = 0; a < 2; ++a) {
    const ZmpComGains& g = tel.zmp_com_gains[static_cast<size_t>(a)];
    m.zmp_lag_confident[a] = tel.zmp_lag_confident[static_cast<size_t>(a)];
    m.zmp_com_gains[a][0] = g.kr1;
    m.zmp_com_gains[a][1] = g.kr2;
    m.zmp_com_gains[a][2] = g.kr3;
    m.zmp_com_gains[a][3] = g.ki;
  }
  copy2(m.zmp_feasible_world, st.zmp_feasible_world);
  copy3(m.net_force_ref_world, st.force_world);
  copy3(m.net_force_measured_world, est.net_force_world);
  m.distribution_flags = static_cast<int32_t>(st.distribution_flags);
  for (int i = 0; i < 2; ++i) {
    const StabilizerFootTelemetry& f = st.feet[static_cast<size_t>(i)];
    const FootEstimate& e = est.foot[static_cast<size_t>(i)];
    m.contact_phase[i] = static_cast<int8_t>(f.contact);
    m.contact_detected[i] = e.contact;
    copy3(m.force_ref_world[i], f.force_ref_world);
    copy3(m.force_measured_world[i], e.force_world);
    copy2(m.cop_ref_world[i], f.cop_ref_world);
    copy3(m.cop_measured_world[i], e.cop_world);
    m.cop_measured_valid[i] = e.cop_valid;
    m.weight_ratio[i] = f.weight_ratio;
    copy6(m.wrench_ref_sole[i], f.mu_ref_sole);
    copy6(m.wrench_measured_sole[i], f.mu_meas_sole);
    m.stiffness_factor[i] = f.stiffness_factor;
    copy6(m.offset_sole[i], f.offset_sole);
    copy6(m.offset_rate_sole[i], f.rate_sole);
    m.offset_limited[i] = f.offset_limited;
    m.rate_limited[i] = f.rate_limited;
    m.admittance_status[i] = static_cast<int8_t>(f.status);
  }
}

inline void fillStatus(softwalk_lcm::controller_status_t& m, int64_t utime, const TelemetrySnapshot& s) {
  const ControllerTelemetry& tel = s.telemetry;
  const EstimatorOutput& est = s.estimate;
  m.utime = utime;
  m.tick = s.tick;
  m.state = static_cast<int8_t>(tel.state);
  m.safety_event = static_cast<int8_t>(tel.safety_event);
  m.tilt_deg = tel.tilt_deg;
  m.com_support_distance_m = tel.com_support_distance_m;
  m.steps_completed = tel.steps_completed;
  m.walk_finished = tel.walk_finished;
  m.step_index = tel.reference.step_index;
  m.pending_steps = tel.reference.pending_steps;
  m.reference_time_s = tel.reference.time_s;
  m.swinging = tel.reference.swinging;
  m.swing_side = static_cast<int8_t>(index(tel.reference.swing_side));
  m.swing_progress = tel.reference.swing_progress;
  // The wire's IK_* bits are the solver's flags, bit for bit.
  using Cs = softwalk_lcm::controller_status_t;
  constexpr auto bit = [](auto flag) { return static_cast<long long>(flag); };
  static_assert(bit(Cs::IK_CONVERGED) == bit(kIkConverged) && bit(Cs::IK_MAX_ITERATIONS) == bit(kIkMaxIterations) &&
                bit(Cs::IK_STALLED) == bit(kIkStalled) &&
                bit(Cs::IK_POSITION_LIMIT_ACTIVE) == bit(kIkPositionLimitActive) &&
                bit(Cs::IK_VELOCITY_LIMIT_ACTIVE) == bit(kIkVelocityLimitActive) &&
                bit(Cs::IK_INPUT_CLAMPED) == bit(kIkInputClamped) &&
                bit(Cs::IK_INVALID_INPUT) == bit(kIkInvalidInput) &&
                bit(Cs::IK_NOT_INITIALIZED) == bit(kIkNotInitialized) &&
                bit(Cs::IK_CLOSED_FORM) == bit(kIkClosedForm));
  m.ik_flags = static_cast<int32_t>(tel.ik.flags);
  m.ik_iterations = tel.ik.iterations;
  m.ik_factorizations = tel.ik.factorizations;
  for (int i = 0; i < 2; ++i) {
    const auto si = static_cast<size_t>(i);
    m.ik_sole_position_error_m[i] = tel.ik.sole_position_error_m[si];
    m.ik_sole_orientation_error_rad[i] = tel.ik.sole_orientation_error_rad[si];
    copy3(m.sole_target_position_world[i], tel.sole_target_world[si].translation());
    copyQuat(m.sole_target_orientation_wxyz[i], tel.sole_target_world[si].linear());
    m.ft_valid[i] = est.foot[si].ft_valid;
    m.anchor[i] = est.foot[si].anchor;
  }
  m.ik_com_error_m = tel.ik.com_error_m;
  m.ik_torso_orientation_error_rad = tel.ik.torso_orientation_error_rad;
  m.ik_pelvis_orientation_error_rad = tel.ik.pelvis_orientation_error_rad;
  m.ik_posture_error_rms_rad = tel.ik.posture_error_rms_rad;
  m.ik_cost = tel.ik.cost;
  m.has_estimate = est.has_estimate;
  m.kinematics_valid = est.kinematics_valid;
  m.imu_valid = est.imu_valid;
  m.zmp_valid = est.zmp_valid;
  m.contact_mismatch = est.contact_mismatch;
  m.anchor_fallback = est.anchor_fallback;
  copy3(m.base_position_world, est.base_pose_world.translation());
  copyQuat(m.base_orientation_wxyz, est.base_pose_world.linear());
}

inline void fillTiming(softwalk_lcm::loop_timing_t& m, int64_t utime, const TelemetrySnapshot& s,
                       double period_us, bool measured) {
  m.utime = utime;
  m.tick = s.tick;
  m.period_us = period_us;
  m.duration_measured = measured;
  m.tick_duration_us = measured ? s.tick_duration_us : 0.0;
  m.max_tick_duration_us = s.max_tick_duration_us;
  m.overruns = s.overruns;
}

inline void fillTruth(softwalk_lcm::sim_truth_t& m, const TelemetrySnapshot& s) {
  const hal::SimGroundTruth& truth = s.truth;
  m.utime = truth.stamp_ns / 1000;
  m.tick = s.tick;
  copy3(m.base_position_world, truth.base_pose_world.translation());
  copyQuat(m.base_orientation_wxyz, truth.base_pose_world.linear());
  copy3(m.base_linear_velocity_world, truth.base_linear_velocity_world);
  copy3(m.base_angular_velocity_world, truth.base_angular_velocity_world);
  copy3(m.com_position_world, truth.com_pos_world);
  copy3(m.com_velocity_world, truth.com_vel_world);
  for (int i = 0; i < 2; ++i) {
    const auto si = static_cast<size_t>(i);
    copy3(m.sole_position_world[i], truth.sole_pose_world[si].translation());
    copyQuat(m.sole_orientation_wxyz[i], truth.sole_pose_world[si].linear());
    copy3(m.contact_force_world[i], truth.contact_force_world[si]);
    m.contact_count[i] = truth.contact_count[si];
    m.sole_mean_compression_m[i] = truth.sole_mean_compression_m[si];
    m.sole_max_compression_m[i] = truth.sole_max_compression_m[si];
    m.pads_in_contact[i] = truth.pads_in_contact[si];
  }
  copy3(m.external_force_world, truth.external_force_world);
}

}  // namespace telemetry_detail

}  // namespace softwalk::sim
