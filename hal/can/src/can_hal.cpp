#include "softwalk/hal/can/can_hal.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace softwalk::hal::can {

namespace {

CommandMode wireMode(ServoMode mode) {
  switch (mode) {
    case ServoMode::Position: return CommandMode::Position;
    case ServoMode::DampedHold: return CommandMode::DampedHold;
    case ServoMode::ZeroTorqueDamping: return CommandMode::ZeroTorqueDamping;
    case ServoMode::Off: return CommandMode::Off;
  }
  return CommandMode::DampedHold;
}

bool latchedState(ServoState s) {
  return s == ServoState::TimeoutHold || s == ServoState::EStopHold || s == ServoState::Fault ||
         s == ServoState::Off;
}

/// Fault bits that only say "a hold of my own" (the state says which).
constexpr uint8_t kHoldBits = fault_bit::kWatchdog | fault_bit::kEStop;

}  // namespace

int64_t CanHal::MonotonicClock::nowNs() const {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

CanHal::CanHal(CanHalOptions options)
    : options_(std::move(options)), clock_(options_.clock ? options_.clock : &monotonic_) {}

CanHal::~CanHal() = default;

HalStatus CanHal::fail(const char* fmt, const char* a, const char* b) {
  error_.set(fmt, a, b);
  return HalStatus::Error;
}

void CanHal::useLinks(std::vector<FrameLink> links) {
  links_ = std::move(links);
  links_given_ = true;
}

int CanHal::jointAt(int bus, uint8_t node) const {
  return node_joint_[static_cast<size_t>(bus)][node];
}
int CanHal::sensorAt(int bus, uint8_t node) const {
  return node_sensor_[static_cast<size_t>(bus)][node];
}

HalStatus CanHal::init(const HalDescription& desc) {
  if (lifecycle_ != LifecycleState::Unconfigured && lifecycle_ != LifecycleState::Initialized)
    return fail("init: only before configure()");
  error_.clear();
  const BusMap& map = options_.map;
  if (!(desc.control_period_s > 0.0)) return fail("init: control period must be > 0");
  period_ns_ = std::llround(desc.control_period_s * 1e9);
  if (std::abs(1.0 / desc.control_period_s - map.control_rate_hz) > 1e-6 * map.control_rate_hz)
    return fail("init: the bus map's control_rate_hz does not match the control period");
  if (options_.stale_ticks < 1 || options_.link_error_limit < 1 || options_.link_error_window_ticks < 1)
    return fail("init: stale_ticks, link_error_limit and link_error_window_ticks must be >= 1");

  joints_.clear();
  for (const std::string& name : desc.joint_names) {
    const JointNode* jn = map.joint(name);
    if (!jn) return fail("init: joint %.60s is not in the CAN bus map", name.c_str());
    const auto it = std::find_if(options_.servos.begin(), options_.servos.end(),
                                 [&](const auto& p) { return p.first == name; });
    if (it == options_.servos.end()) return fail("init: no servo settings for joint %.60s", name.c_str());
    Joint j;
    j.bus = jn->bus;
    j.node = jn->node;
    j.settings = it->second;
    joints_.push_back(j);
  }
  n_ = static_cast<int>(joints_.size());
  for (const JointNode& jn : map.joints) {
    if (std::find(desc.joint_names.begin(), desc.joint_names.end(), jn.joint) != desc.joint_names.end())
      continue;
    Joint j;
    j.bus = jn.bus;
    j.node = jn.node;
    const auto it = std::find_if(options_.servos.begin(), options_.servos.end(),
                                 [&](const auto& p) { return p.first == jn.joint; });
    if (it == options_.servos.end()) return fail("init: no servo settings for joint %.60s", jn.joint.c_str());
    j.settings = it->second;
    joints_.push_back(j);
  }

  sensors_.clear();
  bool have_imu = desc.imu_frame.empty();
  std::vector<bool> have_ft(desc.ft_sensor_frames.size(), false);
  for (const SensorNode& sn : map.sensors) {
    Sensor s;
    s.bus = sn.bus;
    s.node = sn.node;
    s.kind = sn.kind;
    if (sn.kind == SensorKind::Imu) {
      if (sn.frame != desc.imu_frame) continue;
      have_imu = true;
    } else {
      for (size_t k = 0; k < desc.ft_sensor_frames.size(); ++k)
        if (desc.ft_sensor_frames[k] == sn.frame) s.ft_index = static_cast<int>(k);
      if (s.ft_index < 0) continue;
      have_ft[static_cast<size_t>(s.ft_index)] = true;
    }
    sensors_.push_back(s);
  }
  if (!have_imu) return fail("init: IMU frame %.60s is not a sensor of the CAN bus map", desc.imu_frame.c_str());
  for (size_t k = 0; k < have_ft.size(); ++k)
    if (!have_ft[k])
      return fail("init: F/T frame %.60s is not a sensor of the CAN bus map", desc.ft_sensor_frames[k].c_str());

  node_joint_.assign(map.buses.size(), std::vector<int>(128, -1));
  node_sensor_.assign(map.buses.size(), std::vector<int>(128, -1));
  for (size_t j = 0; j < joints_.size(); ++j)
    node_joint_[static_cast<size_t>(joints_[j].bus)][joints_[j].node] = static_cast<int>(j);
  for (size_t s = 0; s < sensors_.size(); ++s)
    node_sensor_[static_cast<size_t>(sensors_[s].bus)][sensors_[s].node] = static_cast<int>(s);
  for (Joint& j : joints_) j.error_ticks.assign(static_cast<size_t>(options_.link_error_limit), 0);
  bus_counters_.assign(map.buses.size(), BusCounters{});
  joint_counters_.assign(joints_.size(), JointCounters{});
  desc_ = desc;
  lifecycle_ = LifecycleState::Initialized;
  return HalStatus::Ok;
}

bool CanHal::openBuses() {
  const BusMap& map = options_.map;
  if (links_given_) {
    if (links_.size() != map.buses.size()) {
      error_.set("configure: %zu links given for %zu buses", links_.size(), map.buses.size());
      return false;
    }
    return true;
  }
  links_.clear();
  links_.resize(map.buses.size());
  for (size_t b = 0; b < map.buses.size(); ++b) {
    std::string why;
    if (!links_[b].openSocketCan(map.buses[b].interface, why)) {
      error_.set("%.16s: %.140s", map.buses[b].interface.c_str(), why.c_str());
      return false;
    }
  }
  return true;
}

void CanHal::drainAll() {
  CanFrame f;
  uint32_t ec = 0;
  for (FrameLink& l : links_)
    for (int k = 0; k < 100000 && l.receive(f, ec) != IoResult::Empty; ++k) {
    }
}

bool CanHal::waitFor(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(timeout_s > 0 ? timeout_s : options_.handshake_timeout_s);
  while (true) {
    receiveAll(clock_->nowNs());
    if (done()) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    if (options_.wait_hook) {
      options_.wait_hook();
    } else {
      std::vector<pollfd> fds;
      for (const FrameLink& l : links_) fds.push_back({l.fd(), POLLIN, 0});
      ::poll(fds.data(), fds.size(), 1);
    }
  }
}

bool CanHal::sendTo(int bus, const CanFrame& frame, int64_t deadline_ns) {
  BusCounters& c = bus_counters_[static_cast<size_t>(bus)];
  if (deadline_ns > 0 && clock_->nowNs() > deadline_ns) {
    ++c.tx_dropped;  // late: dropped, not delayed (PROTOCOL.md s8)
    return false;
  }
  switch (links_[static_cast<size_t>(bus)].send(frame)) {
    case IoResult::Frame: ++c.tx_frames; return true;
    case IoResult::Empty: ++c.tx_dropped; return false;
    default: ++c.tx_failed; return false;
  }
}

bool CanHal::request(size_t j, const ConfigRequest& req_in) {
  Joint& jt = joints_[j];
  ConfigRequest req = req_in;
  CanFrame f;
  for (int attempt = 0; attempt <= options_.config_retries; ++attempt) {
    if (encodeConfigRequest(jt.node, req, f) != Status::Ok) {
      error_.set("configure: cannot encode a configuration request for node %d", jt.node);
      return false;
    }
    jt.answered = false;
    transaction_ = req.transaction;
    sendTo(jt.bus, f, 0);
    if (waitFor([&] { return jt.answered; })) return true;
  }
  return false;
}

bool CanHal::configureServo(size_t j) {
  Joint& jt = joints_[j];
  const std::string& bus = options_.map.buses[static_cast<size_t>(jt.bus)].name;
  const char* jname = j < desc_.joint_names.size() ? desc_.joint_names[j].c_str() : "(uncommanded)";
  ConfigRequest clear;
  clear.op = ConfigOp::Clear;
  clear.transaction = ++transaction_;
  jt.heartbeat_seen = false;
  if (!request(j, clear) || jt.result != ConfigResult::Ok) {
    error_.set("configure: servo %.40s (bus %.16s node %d) did not acknowledge Clear", jname,
               bus.c_str(), jt.node);
    return false;
  }
  // The boot heartbeat after a Clear carries the protocol version (PROTOCOL.md s3.4).
  if (!waitFor([&] { return jt.heartbeat_seen; })) {
    error_.set("configure: no heartbeat from servo %.40s (bus %.16s node %d)", jname, bus.c_str(), jt.node);
    return false;
  }
  const ServoSettings& s = jt.settings;
  const BusMap& m = options_.map;
  const std::pair<ConfigParam, double> params[] = {
      {ConfigParam::Kp, s.kp_Nm_per_rad},
      {ConfigParam::Kd, s.kd_Nms_per_rad},
      {ConfigParam::HoldKd, s.hold_kd_Nms_per_rad},
      {ConfigParam::TorqueLimit, std::min(s.torque_limit_Nm, 327.67)},
      {ConfigParam::PositionMin, s.position_min_rad},
      {ConfigParam::PositionMax, s.position_max_rad},
      {ConfigParam::VelocityLimit, std::min(s.velocity_limit_radps, 50.0)},
      {ConfigParam::WatchdogTimeout, m.watchdog_timeout_s},
      {ConfigParam::SlowFeedbackDivider, static_cast<double>(m.slow_feedback_divider)},
      {ConfigParam::HeartbeatPeriod, m.heartbeat_period_s},
      {ConfigParam::TrackingErrorLimit, m.servo_tracking_error_limit_rad},
  };
  for (const auto& [param, value] : params) {
    ConfigRequest req;
    if (makeConfigWrite(param, value, ++transaction_, req) != Status::Ok) {
      error_.set("configure: servo %.40s: parameter %d = %g is outside the protocol's range", jname,
                 static_cast<int>(param), value);
      return false;
    }
    if (!request(j, req)) {
      error_.set("configure: servo %.40s (bus %.16s node %d) did not answer a configuration write",
                 jname, bus.c_str(), jt.node);
      return false;
    }
    // Gains and limits the controller relies on must be in effect as asked; only the
    // torque limit may be clamped to the servo's rating.
    const bool clamped_ok = param == ConfigParam::TorqueLimit && jt.result == ConfigResult::Clamped;
    if (jt.result != ConfigResult::Ok && !clamped_ok) {
      error_.set("configure: servo %.40s refused parameter %d (result %d)", jname,
                 static_cast<int>(param), static_cast<int>(jt.result));
      return false;
    }
  }
  return true;
}

HalStatus CanHal::configure() {
  if (lifecycle_ != LifecycleState::Initialized && lifecycle_ != LifecycleState::Inactive)
    return fail("configure: call init() first");
  error_.clear();
  if (!openBuses()) return HalStatus::Error;
  for (BusCounters& c : bus_counters_) c = BusCounters{};
  for (JointCounters& c : joint_counters_) c = JointCounters{};
  drainAll();
  for (size_t j = 0; j < joints_.size(); ++j) {
    Joint& jt = joints_[j];
    const ServoSettings keep = jt.settings;
    const int bus = jt.bus;
    const uint8_t node = jt.node;
    jt = Joint{};
    jt.settings = keep;
    jt.bus = bus;
    jt.node = node;
    jt.error_ticks.assign(static_cast<size_t>(options_.link_error_limit), 0);
    if (!configureServo(j)) return HalStatus::Error;
  }
  for (Sensor& s : sensors_) s.tracker.reset();
  tick_ = 0;
  lifecycle_ = LifecycleState::Inactive;
  return HalStatus::Ok;
}

HalStatus CanHal::activate() {
  if (lifecycle_ != LifecycleState::Inactive) return fail("activate: call configure() first");
  // "Hold the current position" first (PROTOCOL.md s3.1): the servos latch where they are.
  // A lost answer is asked again (a few times): a hold repeated is still a hold.
  CanFrame f;
  drainAll();  // frames from before (the answers to deactivate()'s e-stop) are not answers
  lifecycle_ = LifecycleState::Active;
  for (size_t k = 0; k < joints_.size(); ++k) {
    joints_[k].have_sample = false;
    joints_[k].ticks_since_fresh = 0;
    joint_counters_[k].servo_state = ServoState::Off;
  }
  for (int attempt = 0; attempt < 3; ++attempt) {
    for (Joint& j : joints_) {
      CyclicCommand c;
      c.mode = CommandMode::Position;
      c.hold_current_position = true;
      c.counter = j.counter;
      encodeCommand(j.node, c, f);
      if (sendTo(j.bus, f, 0)) j.last_sent = j.counter;
      j.counter = nextCounter(j.counter);
      j.fresh = false;
    }
    for (size_t b = 0; b < links_.size(); ++b) {
      encodeSync(sync_tick_, f);
      sendTo(static_cast<int>(b), f, 0);
    }
    ++sync_tick_;
    const bool all = waitFor([&] {
      for (const Joint& j : joints_)
        if (!j.have_sample) return false;
      return true;
    }, options_.handshake_timeout_s / 3.0);
    for (Joint& j : joints_) j.fresh = false;
    if (!all) continue;
    // Answers from servos in a latched state (timeout or e-stop hold, fault, off) mean the
    // hold command was not applied: they need a Clear, which configure() sends.
    for (size_t k = 0; k < joints_.size(); ++k) {
      const ServoState st = joint_counters_[k].servo_state;
      if (st != ServoState::Position) {
        lifecycle_ = LifecycleState::Inactive;
        const char* jname = k < desc_.joint_names.size() ? desc_.joint_names[k].c_str() : "(uncommanded)";
        return fail("activate: servo %.40s is in %.20s; configure() (a Clear) first", jname, toString(st));
      }
    }
    return HalStatus::Ok;
  }
  lifecycle_ = LifecycleState::Inactive;
  return fail("activate: not every servo answered the first command");
}

void CanHal::linkError(Joint& j, int64_t& counter) {
  ++counter;
  // A sliding window: the last link_error_limit errors, latched when they all fall within
  // link_error_window_ticks reads.
  const int limit = options_.link_error_limit;
  j.error_ticks[static_cast<size_t>(j.error_next)] = tick_;
  j.error_next = (j.error_next + 1) % limit;
  j.error_count = std::min(j.error_count + 1, limit);
  const int oldest = j.error_ticks[static_cast<size_t>(j.error_count < limit ? 0 : j.error_next)];
  if (j.error_count == limit && tick_ - oldest < options_.link_error_window_ticks) j.link_errors_latched = true;
}

void CanHal::handleFrame(int bus, const CanFrame& frame, int64_t now) {
  uint8_t node = 0;
  const FrameKind kind = classify(frame.id, node);
  const int ji = validNode(node) ? jointAt(bus, node) : -1;
  const int si = validNode(node) ? sensorAt(bus, node) : -1;
  auto statusError = [&](Status st, Joint& j, JointCounters& c) {
    switch (st) {
      case Status::BadCrc: linkError(j, c.bad_crc); break;
      case Status::BadLength: linkError(j, c.bad_length); break;
      case Status::BadId: linkError(j, c.bad_id); break;
      default: linkError(j, c.bad_field); break;
    }
  };
  if (ji >= 0) {
    Joint& j = joints_[static_cast<size_t>(ji)];
    JointCounters& c = joint_counters_[static_cast<size_t>(ji)];
    switch (kind) {
      case FrameKind::Feedback: {
        CyclicFeedback fb;
        const Status st = decodeFeedback(frame, node, fb);
        if (st != Status::Ok) return statusError(st, j, c);
        ++c.feedback_frames;
        const bool echo_ok = fb.command_echo == j.last_sent;
        const bool before_first = lifecycle_ != LifecycleState::Active && fb.command_echo == kCounterNone;
        if (!echo_ok && !latchedState(fb.state) && !before_first) return linkError(j, c.late);
        if (j.fresh) return linkError(j, c.duplicates);  // a second fresh frame in one read
        c.servo_state = fb.state;
        if (!fb.position_valid || !fb.velocity_valid) return;  // the servo says: no encoder
        j.position = fb.position_rad;
        j.velocity = fb.velocity_rad_s;
        j.fresh = true;
        j.have_sample = true;
        j.stamp_ns = now;
        return;
      }
      case FrameKind::SlowFeedback: {
        SlowFeedback sf;
        const Status st = decodeSlowFeedback(frame, node, sf);
        if (st != Status::Ok) return statusError(st, j, c);
        const Status ct = j.slow_tracker.accept(sf.counter);
        if (ct == Status::Duplicate) return linkError(j, c.duplicates);
        if (ct == Status::CounterGap) ++c.slow_gaps;  // lost slow frames: noted, not an error
        ++c.slow_frames;
        if (sf.torque_valid) j.torque = sf.torque_Nm;
        c.fault_bits = sf.fault_bits;
        c.motor_temperature_C = sf.motor_temperature_C;
        c.supply_voltage_V = sf.supply_voltage_V;
        c.servo_state = sf.state;
        return;
      }
      case FrameKind::Heartbeat: {
        Heartbeat hb;
        const Status st = decodeHeartbeat(frame, node, hb);
        if (st != Status::Ok) return statusError(st, j, c);
        ++c.heartbeats;
        c.fault_code = hb.fault_code;
        if (hb.protocol_version == kProtocolVersion) j.heartbeat_seen = true;
        return;
      }
      case FrameKind::ConfigResponse: {
        ConfigResponse r;
        const Status st = decodeConfigResponse(frame, node, r);
        if (st != Status::Ok) return statusError(st, j, c);
        if (r.transaction != transaction_) return;  // an answer to an earlier retry
        j.result = r.result;
        j.value_raw = r.value_raw;
        j.answered = true;
        return;
      }
      default: ++bus_counters_[static_cast<size_t>(bus)].rx_unknown; return;
    }
  }
  if (si >= 0) {
    Sensor& s = sensors_[static_cast<size_t>(si)];
    const bool imu = s.kind == SensorKind::Imu;
    if (kind == FrameKind::SensorA && imu) {
      if (decodeOrientation(frame, node, s.quat, s.quat_counter, s.quat_status) == Status::Ok) s.got_quat = true;
      return;
    }
    int slot = -1;
    SensorQuantity q = SensorQuantity::Force;
    if (kind == FrameKind::SensorA && !imu) { slot = 0; q = SensorQuantity::Force; }
    if (kind == FrameKind::SensorB) { slot = 1; q = imu ? SensorQuantity::AngularVelocity : SensorQuantity::Torque; }
    if (kind == FrameKind::SensorC && imu) { slot = 2; q = SensorQuantity::LinearAcceleration; }
    if (slot >= 0 && decodeSensor(frame, node, q, s.frames[slot]) == Status::Ok) s.got[slot] = true;
    return;  // heartbeats of sensor nodes carry nothing the state needs
  }
  ++bus_counters_[static_cast<size_t>(bus)].rx_unknown;
}

void CanHal::receiveAll(int64_t now) {
  CanFrame f;
  for (size_t b = 0; b < links_.size(); ++b) {
    BusCounters& c = bus_counters_[b];
    // Bounded: a babbling bus cannot hold the tick forever.
    for (int k = 0; k < 4096; ++k) {
      uint32_t ec = 0;
      const IoResult r = links_[b].receive(f, ec);
      if (r == IoResult::Empty) break;
      if (r == IoResult::Failed) {
        ++c.rx_failed;
        if (links_[b].lastErrno() == EPIPE) break;  // the peer closed
        continue;
      }
      if (r == IoResult::ErrorFrame) {
        ++c.error_frames;
        if (ec & error_class::kBusOff) {
          if (!c.bus_off) ++c.bus_off_events;
          c.bus_off = true;  // latched until configure(), even though the kernel restarts
        }
        if (ec & error_class::kRestarted) ++c.restarts;
        continue;
      }
      ++c.rx_frames;
      handleFrame(static_cast<int>(b), f, now);
    }
  }
}

HalStatus CanHal::read(RobotState& state) {
  if (lifecycle_ != LifecycleState::Active && lifecycle_ != LifecycleState::Inactive)
    return fail("read: call configure() first");
  const auto n = static_cast<Eigen::Index>(n_);
  if (state.joint_position.size() != n || state.joint_velocity.size() != n ||
      state.joint_torque.size() != n || state.joint_stamp_ns.size() != n ||
      state.joint_valid.size() != n || state.joint_status.size() != static_cast<size_t>(n_) ||
      state.force_torque.size() != desc_.ft_sensor_frames.size())
    return fail("read: RobotState not sized with resize(num_joints, num_ft_sensors)");
  for (Joint& j : joints_) j.fresh = false;
  for (Sensor& s : sensors_) {
    s.got[0] = s.got[1] = s.got[2] = false;
    s.got_quat = false;
  }
  const int64_t now = clock_->nowNs();
  receiveAll(now);
  ++tick_;
  state.stamp_ns = now;
  const bool active = lifecycle_ == LifecycleState::Active;
  for (int i = 0; i < n_; ++i) {
    Joint& j = joints_[static_cast<size_t>(i)];
    JointCounters& c = joint_counters_[static_cast<size_t>(i)];
    if (j.fresh) {
      j.ticks_since_fresh = 0;
    } else if (++j.ticks_since_fresh == options_.stale_ticks) {
      ++c.stale_events;
    }
    const bool stale = !j.have_sample || j.ticks_since_fresh >= options_.stale_ticks;
    state.joint_position[i] = j.position;
    state.joint_velocity[i] = j.velocity;
    state.joint_torque[i] = j.torque;
    state.joint_stamp_ns[i] = j.stamp_ns;
    state.joint_valid[i] = !stale;

    // One status per joint, the one the safety filter must act on: a fault or power loss
    // over the link's state over the servo's own hold over staleness.
    JointStatus st = stale ? JointStatus::Stale : JointStatus::Ok;
    if (active) {
      const ServoState ss = c.servo_state;
      if (ss == ServoState::TimeoutHold || ss == ServoState::EStopHold ||
          (c.fault_bits & kHoldBits) != 0)
        st = JointStatus::ServoHold;
    }
    if (j.link_errors_latched) st = JointStatus::LinkErrors;
    if (active) {
      const ServoState ss = c.servo_state;
      if (bus_counters_[static_cast<size_t>(j.bus)].bus_off) st = JointStatus::BusOff;
      if (ss == ServoState::Fault || (c.fault_bits & ~kHoldBits) != 0) st = JointStatus::ServoFault;
      if (ss == ServoState::Off && !j.commanded_off) st = JointStatus::ServoOff;
    }
    state.joint_status[static_cast<size_t>(i)] = st;
  }
  // Sensors: a sample is used only when all its frames arrived with one counter (s7).
  for (Sensor& s : sensors_) {
    if (s.kind == SensorKind::ForceTorque) {
      ForceTorqueSample& ft = state.force_torque[static_cast<size_t>(s.ft_index)];
      const bool whole = s.got[0] && s.got[1] && s.frames[0].counter == s.frames[1].counter &&
                         ((s.frames[0].status | s.frames[1].status) &
                          (sensor_status::kFault | sensor_status::kNotReady)) == 0;
      ft.valid = whole && s.tracker.accept(s.frames[0].counter) != Status::Duplicate;
      if (ft.valid) {
        for (int a = 0; a < 3; ++a) {
          ft.force_sensor[a] = s.frames[0].value[a];
          ft.torque_sensor[a] = s.frames[1].value[a];
        }
        ft.stamp_ns = now;
      }
    } else {
      ImuSample& imu = state.imu;
      const bool whole = s.got_quat && s.got[1] && s.got[2] && s.quat_counter == s.frames[1].counter &&
                         s.quat_counter == s.frames[2].counter &&
                         ((s.quat_status | s.frames[1].status | s.frames[2].status) &
                          (sensor_status::kFault | sensor_status::kNotReady)) == 0;
      imu.valid = whole && s.tracker.accept(s.quat_counter) != Status::Duplicate;
      if (imu.valid) {
        imu.orientation_world_imu = Eigen::Quaterniond(s.quat[0], s.quat[1], s.quat[2], s.quat[3]);
        imu.angular_velocity_imu = Eigen::Vector3d(s.frames[1].value[0], s.frames[1].value[1], s.frames[1].value[2]);
        imu.linear_acceleration_imu =
            Eigen::Vector3d(s.frames[2].value[0], s.frames[2].value[1], s.frames[2].value[2]);
        imu.stamp_ns = now;
      }
    }
  }
  return HalStatus::Ok;
}

HalStatus CanHal::write(const JointCommand& desired, JointCommand& applied) {
  if (lifecycle_ != LifecycleState::Active) return fail("write: not active");
  const auto n = static_cast<Eigen::Index>(n_);
  if (desired.position.size() != n || desired.velocity_ff.size() != n ||
      desired.torque_ff.size() != n || applied.position.size() != n ||
      applied.velocity_ff.size() != n || applied.torque_ff.size() != n)
    return fail("write: JointCommand not sized with resize(num_joints)");
  const int64_t start = clock_->nowNs();
  const int64_t deadline =
      start + (options_.tx_deadline_s > 0 ? std::llround(options_.tx_deadline_s * 1e9) : period_ns_);
  const CommandMode mode = wireMode(desired.mode);
  bool encode_failed = false;
  CanFrame f;
  for (size_t k = 0; k < joints_.size(); ++k) {
    Joint& j = joints_[k];
    const int i = static_cast<int>(k);
    CyclicCommand c;
    c.counter = j.counter;
    if (i < n_) {
      c.mode = mode;
      c.position_rad = desired.position[i];
      // Velocity feed-forward through the torque: kd (v_ff - dq) = kd v_ff - kd dq.
      c.torque_ff_Nm = desired.torque_ff[i] + j.settings.kd_Nms_per_rad * desired.velocity_ff[i];
    } else {
      c.mode = mode == CommandMode::Position ? CommandMode::DampedHold : mode;
    }
    const Status st = encodeCommand(j.node, c, f);
    if (!frameWritten(st)) {
      encode_failed = true;  // NotFinite / OutOfRange: nothing sent for this joint
      continue;
    }
    if (st == Status::Saturated) ++joint_counters_[k].saturated_commands;
    // The counter advances either way (the servo sees a gap); the expected echo only when
    // the frame went out.
    if (sendTo(j.bus, f, deadline)) j.last_sent = j.counter;
    j.counter = nextCounter(j.counter);
    j.commanded_off = mode == CommandMode::Off;
    if (i < n_) {
      applied.position[i] = desired.position[i];
      applied.velocity_ff[i] = desired.velocity_ff[i];
      applied.torque_ff[i] = desired.torque_ff[i];
    }
  }
  for (size_t b = 0; b < links_.size(); ++b) {
    encodeSync(sync_tick_, f);
    sendTo(static_cast<int>(b), f, deadline);
  }
  ++sync_tick_;
  applied.mode = desired.mode;
  applied.stamp_ns = start;
  if (encode_failed) return fail("write: a command could not be encoded (non-finite or out of range)");
  return HalStatus::Ok;
}

HalStatus CanHal::deactivate() {
  if (lifecycle_ != LifecycleState::Active) return fail("deactivate: not active");
  // The broadcast e-stop, three times one tick apart (PROTOCOL.md s3.5): every servo
  // latches e-stop hold, a damped hold about where it is.
  CanFrame f;
  for (int k = 0; k < 3; ++k) {
    EStop e;
    e.action = EStopAction::DampedHold;
    e.reason = 1;  // host deactivation
    e.counter = estop_counter_;
    estop_counter_ = nextCounter(estop_counter_);
    encodeEStop(e, f);
    for (size_t b = 0; b < links_.size(); ++b) sendTo(static_cast<int>(b), f, 0);
    encodeSync(sync_tick_++, f);
    for (size_t b = 0; b < links_.size(); ++b) sendTo(static_cast<int>(b), f, 0);
    if (options_.wait_hook) {
      options_.wait_hook();
    } else {
      std::this_thread::sleep_for(std::chrono::nanoseconds(period_ns_));
    }
  }
  lifecycle_ = LifecycleState::Inactive;
  return HalStatus::Ok;
}

}  // namespace softwalk::hal::can
