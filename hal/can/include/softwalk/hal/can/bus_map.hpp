// Which joint and sensor sits on which bus and node, and the bus timing: the contents of
// config/robots/<robot>/can_bus.yaml (documented in that file and in PROTOCOL.md s6).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace softwalk::hal::can {

struct BusEntry {
  std::string name;       ///< bus name used by joints and sensors ("can0")
  std::string interface;  ///< SocketCAN interface on the control PC
};

struct JointNode {
  std::string joint;  ///< URDF joint name
  int bus = 0;        ///< index in BusMap::buses
  uint8_t node = 0;   ///< 1..127
};

enum class SensorKind : uint8_t { ForceTorque, Imu };

struct SensorNode {
  std::string name;   ///< "right_ft"
  SensorKind kind = SensorKind::ForceTorque;
  std::string frame;  ///< URDF frame
  int bus = 0;
  uint8_t node = 0;
};

struct BusMap {
  int protocol_version = 1;
  double bitrate_bps = 1e6;
  double control_rate_hz = 200.0;
  int slow_feedback_divider = 2;
  double heartbeat_period_s = 0.1;
  double watchdog_timeout_s = 0.015;
  /// The servo's own tracking-error limit (fault bit 4) [rad].
  double servo_tracking_error_limit_rad = 0.15;
  double max_bus_load = 0.7;
  std::vector<BusEntry> buses;
  std::vector<JointNode> joints;
  std::vector<SensorNode> sensors;

  int busIndex(const std::string& name) const;
  const JointNode* joint(const std::string& name) const;
};

/// Loads and validates a bus map: known keys only, every joint and sensor on a declared
/// bus with a node 1..127 unique on that bus. Throws softwalk::ConfigError with
/// "file:line: key: expected ..., got ...".
BusMap loadBusMap(const std::string& path);

}  // namespace softwalk::hal::can
