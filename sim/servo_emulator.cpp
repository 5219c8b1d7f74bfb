#include "servo_emulator.hpp"

#include <algorithm>
#include <cmath>

namespace softwalk::sim {

namespace can = hal::can;
using can::CanFrame;
using can::ServoState;
using can::Status;

namespace {

bool tracking(ServoState s) {
  return s == ServoState::Ready || s == ServoState::Position || s == ServoState::DampedHold ||
         s == ServoState::ZeroTorqueDamping;
}

bool latched(ServoState s) {
  return s == ServoState::TimeoutHold || s == ServoState::EStopHold || s == ServoState::Fault ||
         s == ServoState::Off;
}

uint8_t nodeOf(uint32_t id) {
  uint8_t node = 0;
  can::classify(id, node);
  return node;
}

}  // namespace

ServoEmulator::ServoEmulator(hal::MujocoHal& sim, ServoEmulatorOptions options)
    : sim_(sim), options_(std::move(options)) {}

bool ServoEmulator::start(const hal::HalDescription& desc, std::vector<can::FrameLink> device_links,
                          std::string& error) {
  const can::BusMap& map = options_.map;
  if (device_links.size() != map.buses.size()) {
    error = "servo emulator: one link per bus needed";
    return false;
  }
  desc_ = desc;
  links_ = std::move(device_links);
  period_ns_ = std::llround(desc.control_period_s * 1e9);
  servo_at_.assign(map.buses.size(), std::vector<int>(128, -1));
  servos_.clear();
  for (const can::JointNode& jn : map.joints) {
    const auto it = std::find(desc.joint_names.begin(), desc.joint_names.end(), jn.joint);
    if (it == desc.joint_names.end()) {
      error = "servo emulator: bus map joint " + jn.joint + " is not a simulated joint";
      return false;
    }
    Servo s;
    s.joint = static_cast<int>(it - desc.joint_names.begin());
    s.bus = jn.bus;
    s.node = jn.node;
    const ServoModel& model = options_.robot.servoFor(jn.joint);
    s.hw_kp = model.kp_Nm_per_rad;
    s.hw_kd = model.kd_Nms_per_rad;
    servo_at_[static_cast<size_t>(jn.bus)][jn.node] = static_cast<int>(servos_.size());
    servos_.push_back(s);
  }
  sensors_.clear();
  for (const can::SensorNode& sn : map.sensors) {
    SensorNode s;
    s.kind = sn.kind;
    s.bus = sn.bus;
    s.node = sn.node;
    if (sn.kind == can::SensorKind::ForceTorque) {
      for (size_t k = 0; k < desc.ft_sensor_frames.size(); ++k)
        if (desc.ft_sensor_frames[k] == sn.frame) s.ft_index = static_cast<int>(k);
      if (s.ft_index < 0) continue;
    } else if (sn.frame != desc.imu_frame) {
      continue;
    }
    sensors_.push_back(s);
  }
  fault_bus_.assign(options_.faults.size(), -1);
  fault_servo_.assign(options_.faults.size(), -1);
  for (size_t k = 0; k < options_.faults.size(); ++k) {
    const CanFaultConfig& f = options_.faults[k];
    if (f.kind == "bus_off") {
      fault_bus_[k] = map.busIndex(f.bus);
      if (fault_bus_[k] < 0) {
        error = "can.faults[" + std::to_string(k) + "].bus: \"" + f.bus + "\" is not a bus of the bus map";
        return false;
      }
    } else {
      const can::JointNode* jn = map.joint(f.joint);
      if (!jn) {
        error = "can.faults[" + std::to_string(k) + "].joint: \"" + f.joint + "\" is not in the bus map";
        return false;
      }
      fault_servo_[k] = servo_at_[static_cast<size_t>(jn->bus)][jn->node];
      fault_bus_[k] = jn->bus;
    }
  }
  injected_.assign(options_.faults.size(), InjectedFault{});
  bus_silent_.assign(map.buses.size(), false);
  delayed_.clear();
  delayed_.reserve(4096);
  const int n = static_cast<int>(desc.joint_names.size());
  state_.resize(n, static_cast<int>(desc.ft_sensor_frames.size()));
  command_.resize(n);
  applied_.resize(n);
  modes_.assign(static_cast<size_t>(n), hal::ServoMode::Off);
  rng_ = options_.seed * 0x9E3779B97F4A7C15ULL + 0x5EED;
  if (sim_.read(state_) != hal::HalStatus::Ok) {
    error = std::string("servo emulator: ") + sim_.lastError();
    return false;
  }
  for (Servo& s : servos_) s.q_des = state_.joint_position[s.joint];
  started_ = true;
  return true;
}

double ServoEmulator::uniform() {
  // SplitMix64: the same sequence on every platform.
  uint64_t z = (rng_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

bool ServoEmulator::faultActive(size_t k, int64_t now) const {
  const CanFaultConfig& f = options_.faults[k];
  const auto start = static_cast<int64_t>(std::llround(f.at_s * 1e9));
  if (now < start) return false;
  if (f.duration_s <= 0.0) return true;
  return now < start + static_cast<int64_t>(std::llround(f.duration_s * 1e9));
}

int ServoEmulator::linkFaultFor(int bus, uint8_t node, bool to_host, int64_t now) const {
  for (size_t k = 0; k < options_.faults.size(); ++k) {
    const CanFaultConfig& f = options_.faults[k];
    if (f.kind != "drop" && f.kind != "duplicate" && f.kind != "delay" && f.kind != "corrupt_crc") continue;
    const int si = fault_servo_[k];
    if (si < 0 || servos_[static_cast<size_t>(si)].bus != bus || servos_[static_cast<size_t>(si)].node != node)
      continue;
    const bool dir_ok = f.direction == "both" || (to_host ? f.direction == "feedback" : f.direction == "command");
    if (dir_ok && faultActive(k, now)) return static_cast<int>(k);
  }
  return -1;
}

void ServoEmulator::delay(int bus, const CanFrame& frame, bool to_host, int64_t release_step) {
  delayed_.push_back({release_step, bus, to_host, frame});
}

bool ServoEmulator::queuedBehind(int bus, uint8_t node, bool to_host) const {
  for (const Delayed& d : delayed_)
    if (d.bus == bus && d.to_host == to_host && nodeOf(d.frame.id) == node) return true;
  return false;
}

int64_t ServoEmulator::lastRelease(int bus, uint8_t node, bool to_host) const {
  int64_t last = steps_;
  for (const Delayed& d : delayed_)
    if (d.bus == bus && d.to_host == to_host && nodeOf(d.frame.id) == node) last = std::max(last, d.release_step);
  return last;
}

void ServoEmulator::sendNow(int bus, const CanFrame& frame) {
  if (links_[static_cast<size_t>(bus)].send(frame) == can::IoResult::Frame) ++frames_out_;
}

void ServoEmulator::emit(int bus, const CanFrame& frame_in) {
  if (bus_silent_[static_cast<size_t>(bus)]) return;
  CanFrame frame = frame_in;
  const int64_t now = sim_.clock().nowNs();
  const int k = linkFaultFor(bus, nodeOf(frame.id), true, now);
  if (k >= 0) {
    const CanFaultConfig& f = options_.faults[static_cast<size_t>(k)];
    ++injected_[static_cast<size_t>(k)].frames_affected;
    if (f.kind == "drop") return;
    if (f.kind == "corrupt_crc") frame.data[frame.dlc - 1] ^= 0x01;
    if (f.kind == "delay") {
      delay(bus, frame, true, steps_ + f.delay_ticks);
      return;
    }
    if (f.kind == "duplicate") sendNow(bus, frame);
  } else if (queuedBehind(bus, nodeOf(frame.id), true)) {
    // A node's frames leave in order: nothing overtakes what a delay still holds back.
    delay(bus, frame, true, lastRelease(bus, nodeOf(frame.id), true));
    return;
  }
  // Random faults hit the cyclic frames (feedback, slow feedback, sensors): configuration
  // is a retried handshake and heartbeats are slow, neither is what the noise is about.
  uint8_t node = 0;
  const can::FrameKind kind = can::classify(frame.id, node);
  const bool cyclic = kind == can::FrameKind::Feedback || kind == can::FrameKind::SlowFeedback ||
                      kind == can::FrameKind::SensorA || kind == can::FrameKind::SensorB ||
                      kind == can::FrameKind::SensorC;
  if (!cyclic) {
    sendNow(bus, frame);
    return;
  }
  if (options_.noise.drop_probability > 0 && uniform() < options_.noise.drop_probability) {
    ++random_drops_;
    return;
  }
  if (options_.noise.corrupt_probability > 0 && uniform() < options_.noise.corrupt_probability) {
    ++random_corruptions_;
    frame.data[0] ^= 0x10;
  }
  sendNow(bus, frame);
}

void ServoEmulator::sendHeartbeat(Servo& s, int64_t now) {
  can::Heartbeat hb;
  hb.state = s.state;
  hb.fault_code = s.fault_code;
  hb.uptime_10ms = static_cast<uint32_t>((now / 10'000'000) & 0xFFFFFF);
  CanFrame f;
  can::encodeHeartbeat(s.node, hb, f);
  emit(s.bus, f);
  s.next_heartbeat_ns = now + std::llround(s.heartbeat_s * 1e9);
}

void ServoEmulator::latchFault(Servo& s, uint8_t bit, uint16_t code) {
  if (s.state != ServoState::Fault) s.fault_code = code;
  s.fault_bits |= bit;
  s.state = ServoState::Fault;
}

void ServoEmulator::handleCommand(Servo& s, const CanFrame& frame) {
  can::CyclicCommand c;
  if (can::decodeCommand(frame, s.node, c) != Status::Ok) return;  // counted by nobody: dropped
  const Status ct = s.commands.accept(c.counter);
  if (ct != Status::Ok && ct != Status::CounterGap) return;  // duplicates never feed the watchdog
  if (latched(s.state)) return;  // checked and counted, not applied (s3.2)
  s.pending = true;
  s.pending_command = c;
  s.last_command_ns = sim_.clock().nowNs();
  s.watchdog_armed = true;
}

void ServoEmulator::handleConfig(Servo& s, const CanFrame& frame) {
  can::ConfigRequest req;
  if (can::decodeConfigRequest(frame, s.node, req) != Status::Ok) return;
  can::ConfigResponse resp;
  resp.op = req.op;
  resp.param = req.param;
  resp.transaction = req.transaction;
  resp.value_raw = req.value_raw;
  bool boot_heartbeat = false;
  if (req.op == can::ConfigOp::Clear) {
    if (s.fault_persists) {
      resp.result = can::ConfigResult::Refused;
    } else {
      if (latched(s.state)) {
        // The re-arm (s3.7); in any other state a Clear is a no-op that answers ok.
        s.state = ServoState::Ready;
        s.fault_bits = 0;
        s.fault_code = 0;
        s.commands.reset();
        s.echo = can::kCounterNone;
        s.watchdog_armed = false;
        s.pending = false;
      }
      boot_heartbeat = true;
    }
  } else if (req.op == can::ConfigOp::Write && s.state == ServoState::Position) {
    resp.result = can::ConfigResult::Refused;
  } else {
    double lsb = 0, lo = 0, hi = 0;
    if (!can::configParamInfo(req.param, lsb, lo, hi)) {
      resp.result = can::ConfigResult::Rejected;
    } else if (req.op == can::ConfigOp::Write) {
      const double v = req.value_raw * lsb;
      switch (req.param) {
        case can::ConfigParam::Kp:
          s.kp = s.hw_kp;  // the simulated servo's own gain
          if (std::abs(v - s.hw_kp) > lsb) {
            resp.result = can::ConfigResult::Clamped;
            resp.value_raw = static_cast<int32_t>(std::llround(s.hw_kp / lsb));
          }
          break;
        case can::ConfigParam::Kd:
          s.kd = s.hw_kd;
          if (std::abs(v - s.hw_kd) > lsb) {
            resp.result = can::ConfigResult::Clamped;
            resp.value_raw = static_cast<int32_t>(std::llround(s.hw_kd / lsb));
          }
          break;
        case can::ConfigParam::HoldKd: s.hold_kd = v; break;
        case can::ConfigParam::TorqueLimit: s.torque_limit = v; break;
        case can::ConfigParam::PositionMin: s.position_min = v; break;
        case can::ConfigParam::PositionMax: s.position_max = v; break;
        case can::ConfigParam::VelocityLimit: s.velocity_limit = v; break;
        case can::ConfigParam::WatchdogTimeout: s.watchdog_s = v; break;
        case can::ConfigParam::SlowFeedbackDivider: s.divider = std::max(1, static_cast<int>(req.value_raw)); break;
        case can::ConfigParam::HeartbeatPeriod: s.heartbeat_s = v; break;
        case can::ConfigParam::TrackingErrorLimit: s.tracking_limit = v; break;
        case can::ConfigParam::None: break;
      }
    }
  }
  CanFrame f;
  if (can::encodeConfigResponse(s.node, resp, f) == Status::Ok) emit(s.bus, f);
  if (boot_heartbeat) sendHeartbeat(s, sim_.clock().nowNs());
}

void ServoEmulator::handleEStop(int bus) {
  // Any frame on 0x000 stops (PROTOCOL.md s3.5); an undecodable one means damped hold.
  for (Servo& s : servos_) {
    if (s.bus != bus || s.state == ServoState::Fault) continue;
    s.state = ServoState::EStopHold;
    s.fault_bits |= can::fault_bit::kEStop;
    s.fault_code = can::fault_code::kEStop;
    s.pending = false;
  }
}

void ServoEmulator::receive(int bus, const CanFrame& frame_in) {
  ++frames_in_;
  CanFrame frame = frame_in;
  uint8_t node = 0;
  const can::FrameKind kind = can::classify(frame.id, node);
  if (kind == can::FrameKind::EStop) {
    can::EStop e;
    const Status st = can::decodeEStop(frame, e);
    for (Servo& s : servos_)
      if (s.bus == bus) s.estop_action = st == Status::Ok ? e.action : can::EStopAction::DampedHold;
    return handleEStop(bus);
  }
  if (kind == can::FrameKind::Sync) {
    uint8_t tick = 0;
    if (can::decodeSync(frame, tick) == Status::Ok) sync_tick_ = tick;
    sync_seen_ = true;
    return;
  }
  if (!can::validNode(node)) return;
  const int si = servo_at_[static_cast<size_t>(bus)][node];
  if (si < 0) return;
  Servo& s = servos_[static_cast<size_t>(si)];
  const int k = linkFaultFor(bus, node, false, sim_.clock().nowNs());
  int copies = 1;
  if (k >= 0) {
    const CanFaultConfig& f = options_.faults[static_cast<size_t>(k)];
    ++injected_[static_cast<size_t>(k)].frames_affected;
    if (f.kind == "drop") return;
    if (f.kind == "corrupt_crc") frame.data[frame.dlc - 1] ^= 0x01;
    if (f.kind == "delay") {
      delay(bus, frame, false, steps_ + f.delay_ticks);
      return;
    }
    if (f.kind == "duplicate") copies = 2;
  } else if (queuedBehind(bus, node, false)) {
    delay(bus, frame, false, lastRelease(bus, node, false));
    return;
  }
  for (int c = 0; c < copies; ++c) {
    if (kind == can::FrameKind::Command) handleCommand(s, frame);
    if (kind == can::FrameKind::ConfigRequest) handleConfig(s, frame);
  }
}

void ServoEmulator::service() {
  if (!started_ || failed_) return;
  CanFrame f;
  for (size_t b = 0; b < links_.size(); ++b) {
    for (int k = 0; k < 100000; ++k) {
      uint32_t ec = 0;
      const can::IoResult r = links_[b].receive(f, ec);
      if (r == can::IoResult::Empty || r == can::IoResult::Failed) break;
      if (r != can::IoResult::Frame) continue;
      if (bus_silent_[b]) continue;  // bus-off: nothing gets through
      receive(static_cast<int>(b), f);
    }
  }
  if (sync_seen_) step();
}

bool ServoEmulator::tick() {
  if (!started_) return false;
  sync_seen_ = false;
  const int64_t before = steps_;
  service();
  if (steps_ == before && !failed_) {
    ++sync_tick_;  // no SYNC: the servos' own 5 ms timer, which keeps the slow-frame stagger
    step();
  }
  return !failed_;
}

void ServoEmulator::applyFaultSchedule(int64_t now) {
  for (size_t k = 0; k < options_.faults.size(); ++k) {
    const CanFaultConfig& f = options_.faults[k];
    InjectedFault& inj = injected_[k];
    const bool active = faultActive(k, now);
    if (active && !inj.started) {
      inj.started = true;
      inj.start_ns = now;
      const int si = fault_servo_[k];
      if (f.kind == "stuck" && si >= 0) {
        Servo& s = servos_[static_cast<size_t>(si)];
        s.stuck = true;
        s.stuck_q = state_.joint_position[s.joint];
      }
      if (f.kind == "servo_fault" && si >= 0) {
        Servo& s = servos_[static_cast<size_t>(si)];
        uint8_t bit = can::fault_bit::kOverTemperature;
        uint16_t code = can::fault_code::kMotorOverTemperature;
        if (f.servo_fault == "driver") { bit = can::fault_bit::kDriver; code = can::fault_code::kOverCurrent; }
        if (f.servo_fault == "encoder") { bit = can::fault_bit::kEncoder; code = can::fault_code::kEncoder; }
        if (f.servo_fault == "supply_voltage") { bit = can::fault_bit::kSupplyVoltage; code = can::fault_code::kUnderVoltage; }
        s.power_fault = f.servo_fault != "over_temperature";  // s4.5: off for driver, supply, encoder
        s.fault_persists = true;
        latchFault(s, bit, code);
        sendHeartbeat(s, now);
      }
      if (f.kind == "bus_off") {
        const auto b = static_cast<size_t>(fault_bus_[k]);
        links_[b].sendErrorFrame(can::error_class::kBusOff);
        bus_silent_[b] = true;
      }
    }
    if (f.kind == "bus_off" && inj.started && !active && bus_silent_[static_cast<size_t>(fault_bus_[k])]) {
      const auto b = static_cast<size_t>(fault_bus_[k]);
      bus_silent_[b] = false;  // restart-ms: the controller rejoins the bus
      links_[b].sendErrorFrame(can::error_class::kRestarted);
    }
  }
}

void ServoEmulator::step() {
  sync_seen_ = false;
  const int64_t now = sim_.clock().nowNs();
  applyFaultSchedule(now);
  // Frames held back by a delay fault whose time has come.
  for (size_t k = 0; k < delayed_.size();) {
    if (delayed_[k].release_step <= steps_) {
      const Delayed d = delayed_[k];
      delayed_.erase(delayed_.begin() + static_cast<long>(k));
      if (bus_silent_[static_cast<size_t>(d.bus)]) continue;
      if (d.to_host) {
        sendNow(d.bus, d.frame);
      } else {
        uint8_t node = 0;
        const can::FrameKind kind = can::classify(d.frame.id, node);
        const int si = can::validNode(node) ? servo_at_[static_cast<size_t>(d.bus)][node] : -1;
        if (si >= 0 && kind == can::FrameKind::Command) handleCommand(servos_[static_cast<size_t>(si)], d.frame);
        if (si >= 0 && kind == can::FrameKind::ConfigRequest) handleConfig(servos_[static_cast<size_t>(si)], d.frame);
      }
    } else {
      ++k;
    }
  }

  for (Servo& s : servos_) {
    if (tracking(s.state) && s.pending) {
      const can::CyclicCommand& c = s.pending_command;
      switch (c.mode) {
        case can::CommandMode::Position:
          s.q_des = c.hold_current_position ? state_.joint_position[s.joint] : c.position_rad;
          s.tau_ff = c.torque_ff_Nm;
          s.state = ServoState::Position;
          break;
        case can::CommandMode::DampedHold: s.state = ServoState::DampedHold; break;
        case can::CommandMode::ZeroTorqueDamping: s.state = ServoState::ZeroTorqueDamping; break;
        case can::CommandMode::Off: s.state = ServoState::Off; break;
      }
      s.echo = c.counter;
      s.pending = false;
    }
    if (tracking(s.state) && s.state != ServoState::Ready && s.watchdog_armed &&
        now - s.last_command_ns >= std::llround(s.watchdog_s * 1e9)) {
      s.state = ServoState::TimeoutHold;  // latched (s4.2)
      s.fault_bits |= can::fault_bit::kWatchdog;
      s.fault_code = can::fault_code::kWatchdogTimeout;
    }
    hal::ServoMode mode = hal::ServoMode::DampedHold;
    switch (s.state) {
      case ServoState::Position: mode = hal::ServoMode::Position; break;
      case ServoState::ZeroTorqueDamping: mode = hal::ServoMode::ZeroTorqueDamping; break;
      case ServoState::Off: mode = hal::ServoMode::Off; break;
      case ServoState::EStopHold:
        mode = s.estop_action == can::EStopAction::Off
                   ? hal::ServoMode::Off
                   : (s.estop_action == can::EStopAction::ZeroTorqueDamping ? hal::ServoMode::ZeroTorqueDamping
                                                                           : hal::ServoMode::DampedHold);
        break;
      case ServoState::Fault: mode = s.power_fault ? hal::ServoMode::Off : hal::ServoMode::DampedHold; break;
      default: mode = hal::ServoMode::DampedHold; break;
    }
    const auto j = static_cast<Eigen::Index>(s.joint);
    command_.position[j] = s.q_des;
    command_.torque_ff[j] = std::clamp(s.tau_ff, -s.torque_limit, s.torque_limit);
    command_.velocity_ff[j] = 0.0;  // not on the wire: folded into tau_ff by the host
    if (s.stuck) {
      // A jammed joint: it stays where it stuck whatever is commanded; the servo keeps
      // reporting, so its own tracking check is what sees it.
      mode = hal::ServoMode::Position;
      command_.position[j] = s.stuck_q;
      command_.torque_ff[j] = 0.0;
    }
    modes_[static_cast<size_t>(s.joint)] = mode;
  }
  command_.mode = hal::ServoMode::Position;
  if (sim_.writePerJointModes(command_, modes_.data(), applied_) != hal::HalStatus::Ok ||
      sim_.read(state_) != hal::HalStatus::Ok) {
    failed_ = true;
    return;
  }
  ++steps_;
  const int64_t t = sim_.clock().nowNs();

  CanFrame f;
  for (Servo& s : servos_) {
    const double q = state_.joint_position[s.joint];
    if (s.state == ServoState::Position && std::abs(s.q_des - q) > s.tracking_limit)
      latchFault(s, can::fault_bit::kTrackingError, can::fault_code::kTrackingError);
    if (q < s.position_min - options_.position_bound_margin_rad ||
        q > s.position_max + options_.position_bound_margin_rad)
      latchFault(s, can::fault_bit::kPositionLimit, can::fault_code::kPositionLimit);

    can::CyclicFeedback fb;
    fb.position_rad = q;
    fb.velocity_rad_s = state_.joint_velocity[s.joint];
    fb.command_echo = s.echo;
    fb.state = s.state;
    fb.position_valid = !(s.state == ServoState::Fault && (s.fault_bits & can::fault_bit::kEncoder));
    if (can::frameWritten(can::encodeFeedback(s.node, fb, f))) emit(s.bus, f);
    if (sync_tick_ % s.divider == s.node % s.divider) {
      can::SlowFeedback sf;
      sf.torque_Nm = state_.joint_torque[s.joint];
      sf.motor_temperature_C = (s.fault_bits & can::fault_bit::kOverTemperature) ? 105 : 41;
      sf.driver_temperature_C = 38;
      sf.fault_bits = s.fault_bits;
      sf.supply_voltage_V = 48.0;
      sf.counter = s.slow_counter;
      s.slow_counter = can::nextCounter(s.slow_counter);
      sf.state = s.state;
      if (can::frameWritten(can::encodeSlowFeedback(s.node, sf, f))) emit(s.bus, f);
    }
    if (t >= s.next_heartbeat_ns) sendHeartbeat(s, t);
  }
  for (SensorNode& s : sensors_) {
    can::SensorTriple a, b, c;
    a.counter = b.counter = c.counter = s.counter;
    if (s.kind == can::SensorKind::ForceTorque) {
      const hal::ForceTorqueSample& ft = state_.force_torque[static_cast<size_t>(s.ft_index)];
      for (int k = 0; k < 3; ++k) {
        a.value[k] = ft.force_sensor[k];
        b.value[k] = ft.torque_sensor[k];
      }
      if (can::frameWritten(can::encodeSensor(s.node, can::SensorQuantity::Force, a, f))) emit(s.bus, f);
      if (can::frameWritten(can::encodeSensor(s.node, can::SensorQuantity::Torque, b, f))) emit(s.bus, f);
    } else {
      const Eigen::Quaterniond& qi = state_.imu.orientation_world_imu;
      const double wxyz[4] = {qi.w(), qi.x(), qi.y(), qi.z()};
      if (can::encodeOrientation(s.node, wxyz, s.counter, 0, f) == Status::Ok) emit(s.bus, f);
      for (int k = 0; k < 3; ++k) {
        b.value[k] = state_.imu.angular_velocity_imu[k];
        c.value[k] = state_.imu.linear_acceleration_imu[k];
      }
      if (can::frameWritten(can::encodeSensor(s.node, can::SensorQuantity::AngularVelocity, b, f))) emit(s.bus, f);
      if (can::frameWritten(can::encodeSensor(s.node, can::SensorQuantity::LinearAcceleration, c, f)))
        emit(s.bus, f);
    }
    s.counter = can::nextCounter(s.counter);
  }
}

}  // namespace softwalk::sim
