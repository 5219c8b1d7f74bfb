#include "softwalk/telemetry/telemetry_csv.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace softwalk::sim {

// ---------------------------------------------------------------------------------------
// CSV export

namespace {

const char* const kSideNames[2] = {"left", "right"};
const char* const kAxes[3] = {"x", "y", "z"};
const char* const kQuat[4] = {"w", "x", "y", "z"};
const char* const kWrenchNames[6] = {"fx", "fy", "fz", "cop_x", "cop_y", "tz"};
const char* const kWrenchUnits[6] = {"N", "N", "N", "m", "m", "Nm"};
const char* const kOffsetNames[6] = {"px", "py", "pz", "rx", "ry", "rz"};
const char* const kOffsetUnits[6] = {"m", "m", "m", "rad", "rad", "rad"};
const char* const kRateUnits[6] = {"m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"};

/// Builds one CSV row; on the first row also the header.
class Row {
 public:
  explicit Row(bool with_header) : with_header_(with_header) {}

  void num(const std::string& name, const char* unit, double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    cell(name, unit, buf);
  }
  void integer(const std::string& name, const char* unit, int64_t v) {
    cell(name, unit, std::to_string(v));
  }
  template <size_t N>
  void vec(const std::string& name, const char* unit, const double (&v)[N],
           const char* const* labels = kAxes) {
    for (size_t i = 0; i < N; ++i) num(name + "." + labels[i], unit, v[i]);
  }
  void quat(const std::string& name, const double (&v)[4]) {
    for (size_t i = 0; i < 4; ++i) num(name + "." + kQuat[i], "-", v[i]);
  }
  template <size_t N>
  void perSide(const std::string& name, const char* unit, const double (&v)[2][N],
               const char* const* labels = kAxes) {
    for (int s = 0; s < 2; ++s) {
      for (size_t i = 0; i < N; ++i) num(name + "." + kSideNames[s] + "." + labels[i], unit, v[s][i]);
    }
  }
  template <size_t N>
  void perSide6(const std::string& name, const double (&v)[2][N], const char* const* labels,
                const char* const* units) {
    for (int s = 0; s < 2; ++s) {
      for (size_t i = 0; i < N; ++i) num(name + "." + kSideNames[s] + "." + labels[i], units[i], v[s][i]);
    }
  }
  template <class T>
  void sides(const std::string& name, const char* unit, const T (&v)[2]) {
    for (int s = 0; s < 2; ++s) {
      if constexpr (std::is_floating_point_v<T>) {
        num(name + "." + kSideNames[s], unit, v[s]);
      } else {
        integer(name + "." + kSideNames[s], unit, static_cast<int64_t>(v[s]));
      }
    }
  }

  const std::string& header() const { return header_; }
  const std::string& values() const { return values_; }

 private:
  void cell(const std::string& name, const char* unit, const std::string& value) {
    if (!values_.empty()) values_ += ',';
    values_ += value;
    if (with_header_) {
      if (!header_.empty()) header_ += ',';
      header_ += name + "[" + unit + "]";
    }
  }
  bool with_header_;
  std::string header_;
  std::string values_;
};

void columns(Row& r, int64_t ts, const softwalk_lcm::robot_state_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  for (int i = 0; i < m.num_joints; ++i) r.num("position." + joints[static_cast<size_t>(i)], "rad", m.joint_position[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("velocity." + joints[static_cast<size_t>(i)], "rad/s", m.joint_velocity[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("torque." + joints[static_cast<size_t>(i)], "Nm", m.joint_torque[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.integer("valid." + joints[static_cast<size_t>(i)], "-", m.joint_valid[static_cast<size_t>(i)]);
  r.vec("ft_left_force", "N", m.ft_left_force);
  r.vec("ft_left_torque", "Nm", m.ft_left_torque);
  r.integer("ft_left_valid", "-", m.ft_left_valid);
  r.vec("ft_right_force", "N", m.ft_right_force);
  r.vec("ft_right_torque", "Nm", m.ft_right_torque);
  r.integer("ft_right_valid", "-", m.ft_right_valid);
  r.quat("imu_orientation", m.imu_orientation_wxyz);
  r.vec("imu_angular_velocity", "rad/s", m.imu_angular_velocity);
  r.vec("imu_linear_acceleration", "m/s^2", m.imu_linear_acceleration);
  r.integer("imu_valid", "-", m.imu_valid);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::joint_command_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("mode", "-", m.mode);
  for (int i = 0; i < m.num_joints; ++i) r.num("position." + joints[static_cast<size_t>(i)], "rad", m.position[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("velocity_ff." + joints[static_cast<size_t>(i)], "rad/s", m.velocity_ff[static_cast<size_t>(i)]);
  for (int i = 0; i < m.num_joints; ++i) r.num("torque_ff." + joints[static_cast<size_t>(i)], "Nm", m.torque_ff[static_cast<size_t>(i)]);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::stabilizer_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("active", "-", m.active);
  r.integer("phase", "-", m.phase);
  r.vec("support_min_world", "m", m.support_min_world);
  r.vec("support_max_world", "m", m.support_max_world);
  r.vec("com_ref_world", "m", m.com_ref_world);
  r.vec("com_vel_ref_world", "m/s", m.com_vel_ref_world);
  r.vec("com_measured_world", "m", m.com_measured_world);
  r.vec("com_vel_measured_world", "m/s", m.com_vel_measured_world);
  r.vec("zmp_ref_world", "m", m.zmp_ref_world);
  r.vec("zmp_measured_world", "m", m.zmp_measured_world);
  r.integer("zmp_measured_valid", "-", m.zmp_measured_valid);
  r.num("ground_height_world", "m", m.ground_height_world);
  r.vec("com_error", "m", m.com_error);
  r.vec("integral", "m s", m.integral);
  r.vec("zmp_control_world", "m", m.zmp_control_world);
  r.integer("zmp_com_status", "-", m.zmp_com_status);
  r.vec("zmp_lag_estimate", "s", m.zmp_lag_estimate);
  for (int a = 0; a < 2; ++a)
    r.integer(std::string("zmp_lag_confident.") + kAxes[a], "-", m.zmp_lag_confident[a]);
  r.vec("zmp_lag_design", "s", m.zmp_lag_design);
  for (int a = 0; a < 2; ++a) {
    static const char* const kGainNames[] = {"kr1", "kr2", "kr3", "ki"};
    static const char* const kGainUnits[] = {"-", "s", "-", "1/s"};
    for (int g = 0; g < 4; ++g)
      r.num(std::string("zmp_com_gains.") + kAxes[a] + "." + kGainNames[g], kGainUnits[g], m.zmp_com_gains[a][g]);
  }
  r.vec("zmp_feasible_world", "m", m.zmp_feasible_world);
  r.vec("net_force_ref_world", "N", m.net_force_ref_world);
  r.vec("net_force_measured_world", "N", m.net_force_measured_world);
  r.integer("distribution_flags", "-", m.distribution_flags);
  r.sides("contact_phase", "-", m.contact_phase);
  r.sides("contact_detected", "-", m.contact_detected);
  r.perSide("force_ref_world", "N", m.force_ref_world);
  r.perSide("force_measured_world", "N", m.force_measured_world);
  r.perSide("cop_ref_world", "m", m.cop_ref_world);
  r.perSide("cop_measured_world", "m", m.cop_measured_world);
  r.sides("cop_measured_valid", "-", m.cop_measured_valid);
  r.sides("weight_ratio", "-", m.weight_ratio);
  r.perSide6("wrench_ref_sole", m.wrench_ref_sole, kWrenchNames, kWrenchUnits);
  r.perSide6("wrench_measured_sole", m.wrench_measured_sole, kWrenchNames, kWrenchUnits);
  r.sides("stiffness_factor", "-", m.stiffness_factor);
  r.perSide6("offset_sole", m.offset_sole, kOffsetNames, kOffsetUnits);
  r.perSide6("offset_rate_sole", m.offset_rate_sole, kOffsetNames, kRateUnits);
  r.sides("offset_limited", "-", m.offset_limited);
  r.sides("rate_limited", "-", m.rate_limited);
  r.sides("admittance_status", "-", m.admittance_status);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::controller_status_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.integer("state", "-", m.state);
  r.integer("safety_event", "-", m.safety_event);
  r.num("tilt_deg", "deg", m.tilt_deg);
  r.num("com_support_distance", "m", m.com_support_distance_m);
  r.integer("steps_completed", "-", m.steps_completed);
  r.integer("walk_finished", "-", m.walk_finished);
  r.integer("step_index", "-", m.step_index);
  r.integer("pending_steps", "-", m.pending_steps);
  r.num("reference_time", "s", m.reference_time_s);
  r.integer("swinging", "-", m.swinging);
  r.integer("swing_side", "-", m.swing_side);
  r.num("swing_progress", "-", m.swing_progress);
  r.integer("ik_flags", "-", m.ik_flags);
  r.integer("ik_iterations", "-", m.ik_iterations);
  r.integer("ik_factorizations", "-", m.ik_factorizations);
  r.sides("ik_sole_position_error", "m", m.ik_sole_position_error_m);
  r.sides("ik_sole_orientation_error", "rad", m.ik_sole_orientation_error_rad);
  r.num("ik_com_error", "m", m.ik_com_error_m);
  r.num("ik_torso_orientation_error", "rad", m.ik_torso_orientation_error_rad);
  r.num("ik_pelvis_orientation_error", "rad", m.ik_pelvis_orientation_error_rad);
  r.num("ik_posture_error_rms", "rad", m.ik_posture_error_rms_rad);
  r.num("ik_cost", "-", m.ik_cost);
  r.perSide("sole_target_position_world", "m", m.sole_target_position_world);
  r.perSide("sole_target_orientation", "-", m.sole_target_orientation_wxyz, kQuat);
  r.integer("has_estimate", "-", m.has_estimate);
  r.integer("kinematics_valid", "-", m.kinematics_valid);
  r.integer("imu_valid", "-", m.imu_valid);
  r.integer("zmp_valid", "-", m.zmp_valid);
  r.integer("contact_mismatch", "-", m.contact_mismatch);
  r.integer("anchor_fallback", "-", m.anchor_fallback);
  r.sides("ft_valid", "-", m.ft_valid);
  r.sides("anchor", "-", m.anchor);
  r.vec("base_position_world", "m", m.base_position_world);
  r.quat("base_orientation", m.base_orientation_wxyz);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::loop_timing_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.num("period", "us", m.period_us);
  r.integer("duration_measured", "-", m.duration_measured);
  r.num("tick_duration", "us", m.tick_duration_us);
  r.num("max_tick_duration", "us", m.max_tick_duration_us);
  r.integer("overruns", "-", m.overruns);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::sim_truth_t& m, const std::vector<std::string>&) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  r.vec("base_position_world", "m", m.base_position_world);
  r.quat("base_orientation", m.base_orientation_wxyz);
  r.vec("base_linear_velocity_world", "m/s", m.base_linear_velocity_world);
  r.vec("base_angular_velocity_world", "rad/s", m.base_angular_velocity_world);
  r.vec("com_position_world", "m", m.com_position_world);
  r.vec("com_velocity_world", "m/s", m.com_velocity_world);
  r.perSide("sole_position_world", "m", m.sole_position_world);
  r.perSide("sole_orientation", "-", m.sole_orientation_wxyz, kQuat);
  r.perSide("contact_force_world", "N", m.contact_force_world);
  r.sides("contact_count", "-", m.contact_count);
  r.sides("sole_mean_compression", "m", m.sole_mean_compression_m);
  r.sides("sole_max_compression", "m", m.sole_max_compression_m);
  r.sides("pads_in_contact", "-", m.pads_in_contact);
  r.vec("external_force_world", "N", m.external_force_world);
}

void columns(Row& r, int64_t ts, const softwalk_lcm::can_status_t& m, const std::vector<std::string>& joints) {
  r.integer("timestamp", "us", ts);
  r.integer("utime", "us", m.utime);
  r.integer("tick", "-", m.tick);
  for (int b = 0; b < m.num_buses; ++b) {
    const std::string p = "bus" + std::to_string(b) + ".";
    r.integer(p + "tx_frames", "-", m.tx_frames[b]);
    r.integer(p + "tx_dropped", "-", m.tx_dropped[b]);
    r.integer(p + "tx_failed", "-", m.tx_failed[b]);
    r.integer(p + "rx_frames", "-", m.rx_frames[b]);
    r.integer(p + "rx_unknown", "-", m.rx_unknown[b]);
    r.integer(p + "rx_failed", "-", m.rx_failed[b]);
    r.integer(p + "error_frames", "-", m.error_frames[b]);
    r.integer(p + "bus_off_events", "-", m.bus_off_events[b]);
    r.integer(p + "restarts", "-", m.restarts[b]);
    r.integer(p + "bus_off", "-", m.bus_off[b] ? 1 : 0);
  }
  for (int j = 0; j < m.num_joints; ++j) {
    const std::string p = (static_cast<size_t>(j) < joints.size() ? joints[static_cast<size_t>(j)]
                                                                  : "joint" + std::to_string(j)) + ".";
    r.integer(p + "joint_status", "-", m.joint_status[j]);
    r.integer(p + "servo_state", "-", m.servo_state[j]);
    r.integer(p + "fault_bits", "-", m.fault_bits[j]);
    r.integer(p + "fault_code", "-", m.fault_code[j]);
    r.integer(p + "motor_temperature", "degC", m.motor_temperature_C[j]);
    r.num(p + "supply_voltage", "V", m.supply_voltage_V[j]);
    r.integer(p + "feedback_frames", "-", m.feedback_frames[j]);
    r.integer(p + "bad_crc", "-", m.bad_crc[j]);
    r.integer(p + "bad_length", "-", m.bad_length[j]);
    r.integer(p + "bad_id", "-", m.bad_id[j]);
    r.integer(p + "bad_field", "-", m.bad_field[j]);
    r.integer(p + "duplicates", "-", m.duplicates[j]);
    r.integer(p + "late", "-", m.late[j]);
    r.integer(p + "slow_gaps", "-", m.slow_gaps[j]);
    r.integer(p + "stale_events", "-", m.stale_events[j]);
    r.integer(p + "saturated_commands", "-", m.saturated_commands[j]);
  }
}

class CsvExporter final : public TelemetryLogVisitor {
 public:
  explicit CsvExporter(std::filesystem::path dir) : dir_(std::move(dir)) {}

  void onMetadata(int64_t, const softwalk_lcm::log_metadata_t& m) override {
    joints_ = m.joint_names;
    std::ofstream out(dir_ / "metadata.txt");
    out << "format_version: " << m.format_version << "\nsoftwalk_version: " << m.softwalk_version
        << "\ngit_hash: " << m.git_hash << "\nscenario_name: " << m.scenario_name
        << "\nseed: " << m.seed << "\nsimulated: " << (m.simulated ? "true" : "false")
        << "\ncontrol_period_s: " << m.control_period_s
        << "\nsole_half_length_m: " << m.sole_half_length_m
        << "\nsole_half_width_m: " << m.sole_half_width_m << "\njoint_names:";
    for (const std::string& j : m.joint_names) out << " " << j;
    out << "\nchannels:\n";
    for (size_t i = 0; i < m.channels.size(); ++i) {
      out << "  " << m.channels[i] << " " << m.type_names[i] << " " << fingerprintHex(m.type_hashes[i]) << "\n";
    }
    out << "config_text: |\n";
    std::istringstream lines(m.config_text);
    for (std::string line; std::getline(lines, line);) out << "  " << line << "\n";
    if (!out) fail("metadata.txt");
  }
  void onRobotState(int64_t ts, const softwalk_lcm::robot_state_t& m) override {
    row(LogChannel::RobotState, "robot_state.csv", ts, m);
  }
  void onCommand(LogChannel c, int64_t ts, const softwalk_lcm::joint_command_t& m) override {
    row(c, c == LogChannel::CommandDesired ? "command_desired.csv" : "command_applied.csv", ts, m);
  }
  void onStabilizer(int64_t ts, const softwalk_lcm::stabilizer_t& m) override {
    row(LogChannel::Stabilizer, "stabilizer.csv", ts, m);
  }
  void onControllerStatus(int64_t ts, const softwalk_lcm::controller_status_t& m) override {
    row(LogChannel::ControllerStatus, "controller_status.csv", ts, m);
  }
  void onLoopTiming(int64_t ts, const softwalk_lcm::loop_timing_t& m) override {
    row(LogChannel::LoopTiming, "loop_timing.csv", ts, m);
  }
  void onSimTruth(int64_t ts, const softwalk_lcm::sim_truth_t& m) override {
    row(LogChannel::SimTruth, "sim_truth.csv", ts, m);
  }
  void onCanStatus(int64_t ts, const softwalk_lcm::can_status_t& m) override {
    row(LogChannel::CanStatus, "can_status.csv", ts, m);
  }

  bool close() {
    for (auto& f : files_) {
      if (f.is_open()) {
        f.close();
        if (f.fail()) write_error_ = true;
      }
    }
    return !write_error_;
  }
  const std::string& failedFile() const { return failed_file_; }

 private:
  template <class Msg>
  void row(LogChannel c, const char* file, int64_t ts, const Msg& m) {
    std::ofstream& out = files_[static_cast<size_t>(c)];
    const bool first = !out.is_open();
    Row r(first);
    columns(r, ts, m, joints_);
    if (first) {
      out.open(dir_ / file);
      out << r.header() << "\n";
    }
    out << r.values() << "\n";
    if (!out) fail(file);
  }
  void fail(const std::string& file) {
    write_error_ = true;
    if (failed_file_.empty()) failed_file_ = (dir_ / file).string();
  }

  std::filesystem::path dir_;
  std::vector<std::string> joints_;
  std::array<std::ofstream, kNumLogChannels> files_;
  bool write_error_ = false;
  std::string failed_file_;
};

}  // namespace

LogReadResult exportTelemetryCsv(const std::string& log_path, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    LogReadResult r;
    r.status = LogReadStatus::CannotOpen;
    r.message = dir + ": cannot create the directory: " + ec.message();
    return r;
  }
  CsvExporter exporter{std::filesystem::path(dir)};
  LogReadResult r = readTelemetryLog(log_path, exporter);
  if (!exporter.close() && r.status == LogReadStatus::Ok) {
    r.status = LogReadStatus::CannotOpen;
    r.message = exporter.failedFile() + ": cannot write";
  }
  return r;
}

}  // namespace softwalk::sim
