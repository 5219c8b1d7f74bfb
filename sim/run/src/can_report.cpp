#include "softwalk/run/can_report.hpp"

#include <algorithm>

namespace softwalk::run {

void fillCanStatus(const hal::can::CanHal& can, const hal::RobotState& state, int64_t tick, int64_t stamp_ns,
                   softwalk_lcm::can_status_t& m) {
  m.utime = stamp_ns / 1000;
  m.tick = tick;
  const auto& buses = can.busCounters();
  const auto& joints = can.jointCounters();
  m.num_buses = static_cast<int32_t>(std::min<size_t>(buses.size(), softwalk_lcm::can_status_t::MAX_BUSES));
  m.num_joints = static_cast<int32_t>(std::min<size_t>(state.joint_status.size(), softwalk_lcm::can_status_t::MAX_JOINTS));
  for (int b = 0; b < m.num_buses; ++b) {
    const auto& c = buses[static_cast<size_t>(b)];
    m.tx_frames[b] = c.tx_frames;
    m.tx_dropped[b] = c.tx_dropped;
    m.tx_failed[b] = c.tx_failed;
    m.rx_frames[b] = c.rx_frames;
    m.rx_unknown[b] = c.rx_unknown;
    m.rx_failed[b] = c.rx_failed;
    m.error_frames[b] = c.error_frames;
    m.bus_off_events[b] = c.bus_off_events;
    m.restarts[b] = c.restarts;
    m.bus_off[b] = c.bus_off;
  }
  for (int j = 0; j < m.num_joints; ++j) {
    const auto& c = joints[static_cast<size_t>(j)];
    m.joint_status[j] = static_cast<int8_t>(state.joint_status[static_cast<size_t>(j)]);
    m.servo_state[j] = static_cast<int8_t>(c.servo_state);
    m.fault_bits[j] = c.fault_bits;
    m.fault_code[j] = c.fault_code;
    m.motor_temperature_C[j] = static_cast<int16_t>(c.motor_temperature_C);
    m.supply_voltage_V[j] = static_cast<float>(c.supply_voltage_V);
    m.feedback_frames[j] = static_cast<int32_t>(c.feedback_frames);
    m.bad_crc[j] = static_cast<int32_t>(c.bad_crc);
    m.bad_length[j] = static_cast<int32_t>(c.bad_length);
    m.bad_id[j] = static_cast<int32_t>(c.bad_id);
    m.bad_field[j] = static_cast<int32_t>(c.bad_field);
    m.duplicates[j] = static_cast<int32_t>(c.duplicates);
    m.late[j] = static_cast<int32_t>(c.late);
    m.slow_gaps[j] = static_cast<int32_t>(c.slow_gaps);
    m.stale_events[j] = static_cast<int32_t>(c.stale_events);
    m.saturated_commands[j] = static_cast<int32_t>(c.saturated_commands);
  }
}

void summarizeCan(const hal::can::CanHal& can, JsonSummary& summary) {
  std::string buses = "[";
  for (size_t b = 0; b < can.busCounters().size(); ++b) {
    const hal::can::BusCounters& c = can.busCounters()[b];
    JsonSummary bus;
    bus.set("tx_frames", static_cast<long long>(c.tx_frames));
    bus.set("tx_dropped", static_cast<long long>(c.tx_dropped));
    bus.set("rx_frames", static_cast<long long>(c.rx_frames));
    bus.set("rx_unknown", static_cast<long long>(c.rx_unknown));
    bus.set("error_frames", static_cast<long long>(c.error_frames));
    bus.set("bus_off_events", static_cast<long long>(c.bus_off_events));
    bus.set("restarts", static_cast<long long>(c.restarts));
    buses += (b ? "," : "") + bus.toString();
  }
  summary.setJson("can_buses", buses + "]");
  long long crc = 0, dup = 0, late = 0, stale = 0, bad = 0;
  for (const hal::can::JointCounters& c : can.jointCounters()) {
    crc += c.bad_crc;
    dup += c.duplicates;
    late += c.late;
    stale += c.stale_events;
    bad += c.bad_length + c.bad_id + c.bad_field;
  }
  summary.setObject("can_joint_totals", {{"bad_crc", static_cast<double>(crc)},
                                         {"duplicates", static_cast<double>(dup)},
                                         {"late", static_cast<double>(late)},
                                         {"stale_events", static_cast<double>(stale)},
                                         {"malformed", static_cast<double>(bad)}});
}

}  // namespace softwalk::run
