// SocketCAN backend of the HAL: the host side of the softwalk servo protocol
// (hal/can/PROTOCOL.md), one FrameLink per bus.
//
//   configure()  opens the buses (SocketCAN interfaces, or the links given with
//                useLinks()); per servo: Clear, its boot heartbeat (protocol version),
//                then every configuration parameter written and acknowledged.
//   activate()   "hold the current position" to every servo + SYNC; waits for the first
//                feedback of every joint (asks again, twice, if one is lost).
//   read()       drains every bus: cyclic and slow feedback, heartbeats, sensor frames,
//                error frames. Marks stale joints, reports the servo's and the link's
//                word in joint_status.
//   write()      per bus: one cyclic command per servo, then SYNC; non-blocking, with a
//                deadline (a frame that would leave late is dropped, not delayed).
//   deactivate() broadcast e-stop (damped hold) three times; the servos latch it.
//
// Host rules (PROTOCOL.md section 8), as implemented:
//   - A feedback frame is fresh when it decodes (CRC, ID, fields) and either its echo is
//     the counter of the command sent in the last write(), or the servo reports a latched
//     state (timeout hold, e-stop hold, fault, off), in which the echo is frozen by design
//     but the sample is new. An older echo is a late frame: counted, not used. A second
//     fresh feedback frame of a joint in one read() is a duplicate: counted, not used. A
//     command the HAL itself could not send (deadline, full buffer) does not move the
//     expected echo.
//   - A joint with no fresh feedback for stale_ticks reads is invalid (Stale).
//   - CRC failures, bad lengths/IDs/fields, duplicates and late frames are link errors.
//     link_error_limit of them within any link_error_window_ticks reads latch the joint's
//     LinkErrors status (one bad frame is noise; a stream of them is a fault).
//   - A bus-off error frame latches BusOff for every joint of that bus.
//   - Servo state timeout hold / e-stop hold (while Active) -> ServoHold; fault, or
//     fault bits other than watchdog / e-stop -> ServoFault; off while not commanded off
//     -> ServoOff. The safety filter maps these to its tiers.
//   - The HAL's velocity feed-forward is folded into the torque feed-forward as kd * v_ff:
//     the servo law kp (q* - q) + kd (v_ff - dq) + tau_ff is then exact.
//
// read()/write() do not allocate, throw or lock; everything is sized in configure().
#pragma once

#include "softwalk/hal/can/bus_map.hpp"
#include "softwalk/hal/can/frame_link.hpp"
#include "softwalk/hal/can/protocol.hpp"
#include "softwalk/hal/robot_hal.hpp"

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace softwalk::hal::can {

/// What configure() writes into one servo (PROTOCOL.md s3.7 parameters).
struct ServoSettings {
  double kp_Nm_per_rad = 0.0;
  double kd_Nms_per_rad = 0.0;
  double hold_kd_Nms_per_rad = 0.0;
  double torque_limit_Nm = 0.0;
  double position_min_rad = -3.0;
  double position_max_rad = 3.0;
  double velocity_limit_radps = 10.0;
};

struct CanHalOptions {
  BusMap map;
  /// Per joint name. Every commanded joint needs an entry.
  std::vector<std::pair<std::string, ServoSettings>> servos;
  /// The time base of stamps and TX deadlines; nullptr: CLOCK_MONOTONIC.
  const Clock* clock = nullptr;
  int stale_ticks = 2;
  int link_error_limit = 3;
  int link_error_window_ticks = 200;
  /// A frame not sent within this of write()'s start is dropped [s]; <= 0: one period.
  double tx_deadline_s = 0.0;
  /// configure()/activate() wait this long for every answer [s] (wall time).
  double handshake_timeout_s = 1.0;
  int config_retries = 3;
  /// Called while configure()/activate() wait for the servos. In a single-threaded
  /// simulation it runs the emulated servos; empty: poll() on the buses for up to 1 ms.
  std::function<void()> wait_hook;
};

/// Per-bus counters (telemetry).
struct BusCounters {
  int64_t tx_frames = 0;
  int64_t tx_dropped = 0;    ///< send buffer full, or past the deadline
  int64_t tx_failed = 0;
  int64_t rx_frames = 0;
  int64_t rx_unknown = 0;    ///< IDs of no configured node
  int64_t rx_failed = 0;     ///< malformed records, read errors
  int64_t error_frames = 0;
  int64_t bus_off_events = 0;
  int64_t restarts = 0;
  bool bus_off = false;      ///< latched until configure()
};

/// Per-joint counters and last servo report (telemetry).
struct JointCounters {
  int64_t feedback_frames = 0;
  int64_t slow_frames = 0;
  int64_t heartbeats = 0;
  int64_t bad_crc = 0;
  int64_t bad_length = 0;
  int64_t bad_id = 0;
  int64_t bad_field = 0;
  int64_t duplicates = 0;
  int64_t late = 0;
  int64_t slow_gaps = 0;
  int64_t stale_events = 0;
  int64_t saturated_commands = 0;
  ServoState servo_state = ServoState::Off;
  uint8_t fault_bits = 0;
  uint16_t fault_code = 0;
  int motor_temperature_C = kTemperatureUnavailable;
  double supply_voltage_V = 0.0;
};

class CanHal final : public RobotHal {
 public:
  explicit CanHal(CanHalOptions options);
  ~CanHal() override;
  CanHal(const CanHal&) = delete;
  CanHal& operator=(const CanHal&) = delete;

  const char* name() const override { return "can"; }

  /// Maps every joint of desc to its (bus, node) and its settings, every F/T frame and the
  /// IMU frame to a sensor node. No I/O.
  HalStatus init(const HalDescription& desc) override;
  HalStatus configure() override;
  HalStatus activate() override;
  HalStatus read(RobotState& state) override;
  HalStatus write(const JointCommand& desired, JointCommand& applied) override;
  HalStatus deactivate() override;

  LifecycleState lifecycleState() const override { return lifecycle_; }
  const Clock& clock() const override { return *clock_; }
  const char* lastError() const override { return error_.c_str(); }

  /// Use these links (one per bus, in BusMap order) instead of opening the interfaces:
  /// socketpairs in tests and in simulation. Before configure().
  void useLinks(std::vector<FrameLink> links);

  const std::vector<BusCounters>& busCounters() const { return bus_counters_; }
  /// In the controller's joint order.
  const std::vector<JointCounters>& jointCounters() const { return joint_counters_; }
  /// Which bus a controller joint is on (after init()).
  int jointBus(int joint) const { return joints_[static_cast<size_t>(joint)].bus; }

 private:
  struct Joint {
    int bus = 0;
    uint8_t node = 0;
    ServoSettings settings;
    uint8_t counter = 0;            ///< of the next command
    uint8_t last_sent = kCounterNone;
    bool commanded_off = false;
    bool fresh = false;             ///< a fresh feedback frame in this read()
    int ticks_since_fresh = 0;
    CounterTracker slow_tracker;
    bool link_errors_latched = false;
    std::vector<int> error_ticks;  ///< ring of the last link_error_limit error ticks (init())
    int error_next = 0;
    int error_count = 0;
    double position = 0.0;
    double velocity = 0.0;
    double torque = 0.0;
    bool have_sample = false;
    int64_t stamp_ns = 0;
    // handshake
    bool answered = false;
    bool heartbeat_seen = false;
    ConfigResult result = ConfigResult::Ok;
    int32_t value_raw = 0;
  };
  struct Sensor {
    int bus = 0;
    uint8_t node = 0;
    SensorKind kind = SensorKind::ForceTorque;
    int ft_index = -1;          ///< in HalDescription::ft_sensor_frames, -1 for the IMU
    SensorTriple frames[3];     ///< force/torque or gyro/accel as received this read
    bool got[3] = {false, false, false};
    double quat[4] = {1, 0, 0, 0};
    uint8_t quat_counter = 0;
    uint8_t quat_status = 0;
    bool got_quat = false;
    CounterTracker tracker;
  };
  class MonotonicClock final : public Clock {
   public:
    int64_t nowNs() const override;
  };

  HalStatus fail(const char* fmt, const char* a = "", const char* b = "");
  bool openBuses();
  void drainAll();
  void receiveAll(int64_t now);
  void handleFrame(int bus, const CanFrame& frame, int64_t now);
  void linkError(Joint& j, int64_t& counter);
  /// Receives and waits (wait_hook or poll) until done() or timeout_s (<= 0: the handshake
  /// timeout) of wall time.
  bool waitFor(const std::function<bool()>& done, double timeout_s = 0.0);
  bool configureServo(size_t j);
  bool request(size_t j, const ConfigRequest& req);
  /// True when the frame went out (not dropped past the deadline or on a full buffer).
  bool sendTo(int bus, const CanFrame& frame, int64_t deadline_ns);
  int jointAt(int bus, uint8_t node) const;
  int sensorAt(int bus, uint8_t node) const;

  CanHalOptions options_;
  MonotonicClock monotonic_;
  const Clock* clock_;
  HalDescription desc_;
  LifecycleState lifecycle_ = LifecycleState::Unconfigured;
  ErrorText error_;
  std::vector<FrameLink> links_;
  bool links_given_ = false;
  /// The controller's joints first (desc order), then the map's joints it does not
  /// command (they get damped-hold commands).
  std::vector<Joint> joints_;
  int n_ = 0;
  std::vector<Sensor> sensors_;
  std::vector<std::vector<int>> node_joint_;   ///< [bus][node] -> joint index or -1
  std::vector<std::vector<int>> node_sensor_;  ///< [bus][node] -> sensor index or -1
  std::vector<BusCounters> bus_counters_;
  std::vector<JointCounters> joint_counters_;
  int64_t period_ns_ = 5'000'000;
  int tick_ = 0;
  uint8_t sync_tick_ = 0;
  uint8_t estop_counter_ = 0;
  uint8_t transaction_ = 0;
};

}  // namespace softwalk::hal::can
