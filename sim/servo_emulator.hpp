// The servo side of the softwalk CAN protocol (hal/can/PROTOCOL.md), backed by the MuJoCo
// simulation: every servo and sensor node of the bus map, on the device ends of the
// links whose host ends the CanHal uses.
//
// Each servo follows PROTOCOL.md section 4: boots Off; a Clear gives Ready and its boot
// heartbeat; configuration writes (refused while tracking; kp and kd are the simulated
// servo's own and are answered "clamped" if asked otherwise); the watchdog fed only by
// valid, advancing commands, latching timeout hold; e-stop hold; faults (tracking error,
// position bound, injected) latched until a Clear. At each tick it applies the newest
// valid command, the physics steps once (every servo in its own mode, through
// MujocoHal::writePerJointModes), and it answers with feedback, slow feedback every
// divider-th tick (staggered by node), heartbeats and the F/T and IMU frames.
//
// Fault injection, seeded and scheduled (scenario key can.faults, see
// config/scenarios/README.md): on the link (drop, duplicate, delay, corrupt CRC, in
// either direction, for one joint's frames), in a servo (stuck, servo fault) and on a bus
// (bus-off: an error frame to the host, silence both ways, then a restart).
#pragma once

#include "softwalk/sim/scenario.hpp"
#include "softwalk/hal/can/bus_map.hpp"
#include "softwalk/hal/can/frame_link.hpp"
#include "softwalk/hal/can/protocol.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/robot_description.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace softwalk::sim {

struct ServoEmulatorOptions {
  hal::can::BusMap map;
  RobotDescription robot;                ///< the simulated servos' gains
  std::vector<CanFaultConfig> faults;    ///< scheduled faults
  CanLinkNoiseConfig noise;              ///< random link faults
  uint64_t seed = 0;
  double position_bound_margin_rad = 0.05;
};

/// What happened to one scheduled fault.
struct InjectedFault {
  bool started = false;
  int64_t start_ns = 0;
  int64_t frames_affected = 0;
};

class ServoEmulator {
 public:
  ServoEmulator(hal::MujocoHal& sim, ServoEmulatorOptions options);

  /// `desc` is the simulator's description (it names the joints the map's nodes drive);
  /// the simulator must be Active. `device_links`: one per bus, in map order.
  bool start(const hal::HalDescription& desc, std::vector<hal::can::FrameLink> device_links,
             std::string& error);

  /// Handles every pending frame (configuration answers at once). Steps the physics if a
  /// SYNC arrived. For the host's waits (CanHalOptions::wait_hook).
  void service();
  /// One control tick: service(), and a step at the servos' own timer if no SYNC came
  /// (PROTOCOL.md s3.6). False when the simulation failed (MujocoHal::lastError()).
  bool tick();

  bool failed() const { return failed_; }
  int64_t steps() const { return steps_; }
  const std::vector<InjectedFault>& injected() const { return injected_; }
  int64_t framesIn() const { return frames_in_; }
  int64_t framesOut() const { return frames_out_; }
  int64_t randomDrops() const { return random_drops_; }
  int64_t randomCorruptions() const { return random_corruptions_; }

 private:
  struct Servo {
    int joint = -1;  ///< index in the simulator's description
    int bus = 0;
    uint8_t node = 0;
    hal::can::ServoState state = hal::can::ServoState::Off;
    hal::can::CounterTracker commands;
    bool pending = false;
    hal::can::CyclicCommand pending_command;
    uint8_t echo = hal::can::kCounterNone;
    bool watchdog_armed = false;
    int64_t last_command_ns = 0;
    double q_des = 0.0;
    double tau_ff = 0.0;
    hal::can::EStopAction estop_action = hal::can::EStopAction::DampedHold;
    // configuration
    double kp = 0.0, kd = 0.0, hold_kd = 0.0, torque_limit = 1e9;
    double position_min = -1e9, position_max = 1e9, velocity_limit = 1e9;
    double watchdog_s = 0.015, heartbeat_s = 0.1, tracking_limit = 1.0;
    int divider = 2;
    double hw_kp = 0.0, hw_kd = 0.0;
    // reports
    uint8_t fault_bits = 0;
    uint16_t fault_code = 0;
    bool fault_persists = false;  ///< an injected fault: a Clear is refused
    bool power_fault = false;
    uint8_t slow_counter = 0;
    int64_t next_heartbeat_ns = 0;
    bool stuck = false;
    double stuck_q = 0.0;
  };
  struct SensorNode {
    hal::can::SensorKind kind = hal::can::SensorKind::ForceTorque;
    int bus = 0;
    uint8_t node = 0;
    int ft_index = -1;
    uint8_t counter = 0;
    int64_t next_heartbeat_ns = 0;
  };
  struct Delayed {
    int64_t release_step = 0;
    int bus = 0;
    bool to_host = true;
    hal::can::CanFrame frame;
  };

  void receive(int bus, const hal::can::CanFrame& frame);
  void handleCommand(Servo& s, const hal::can::CanFrame& frame);
  void handleConfig(Servo& s, const hal::can::CanFrame& frame);
  void handleEStop(int bus);
  void step();
  void applyFaultSchedule(int64_t now);
  void emit(int bus, const hal::can::CanFrame& frame);
  /// Holds a frame back until release_step; the node's later frames queue behind it.
  void delay(int bus, const hal::can::CanFrame& frame, bool to_host, int64_t release_step);
  bool queuedBehind(int bus, uint8_t node, bool to_host) const;
  int64_t lastRelease(int bus, uint8_t node, bool to_host) const;
  void sendNow(int bus, const hal::can::CanFrame& frame);
  void sendHeartbeat(Servo& s, int64_t now);
  void latchFault(Servo& s, uint8_t bit, uint16_t code);
  bool faultActive(size_t k, int64_t now) const;
  /// The link fault acting on a frame of this bus and node in this direction, or -1.
  int linkFaultFor(int bus, uint8_t node, bool to_host, int64_t now) const;
  double uniform();

  hal::MujocoHal& sim_;
  ServoEmulatorOptions options_;
  hal::HalDescription desc_;
  std::vector<hal::can::FrameLink> links_;
  std::vector<Servo> servos_;
  std::vector<SensorNode> sensors_;
  std::vector<std::vector<int>> servo_at_;  ///< [bus][node] -> servo index or -1
  std::vector<int> fault_bus_;              ///< per fault: bus index or -1
  std::vector<int> fault_servo_;            ///< per fault: servo index or -1
  std::vector<InjectedFault> injected_;
  std::vector<bool> bus_silent_;
  std::vector<Delayed> delayed_;
  hal::RobotState state_;
  hal::JointCommand command_, applied_;
  std::vector<hal::ServoMode> modes_;
  bool sync_seen_ = false;
  uint8_t sync_tick_ = 0;
  int64_t steps_ = 0;
  int64_t period_ns_ = 0;
  uint64_t rng_ = 0;
  bool failed_ = false;
  bool started_ = false;
  int64_t frames_in_ = 0;
  int64_t frames_out_ = 0;
  int64_t random_drops_ = 0;
  int64_t random_corruptions_ = 0;
};

}  // namespace softwalk::sim
