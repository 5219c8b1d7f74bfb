#include "softwalk/hal/can/bus_map.hpp"

#include "softwalk/yaml_reader.hpp"

#include <map>
#include <set>
#include <utility>

namespace softwalk::hal::can {

int BusMap::busIndex(const std::string& name) const {
  for (size_t i = 0; i < buses.size(); ++i)
    if (buses[i].name == name) return static_cast<int>(i);
  return -1;
}

const JointNode* BusMap::joint(const std::string& name) const {
  for (const JointNode& j : joints)
    if (j.joint == name) return &j;
  return nullptr;
}

BusMap loadBusMap(const std::string& path) {
  using config::YamlReader;
  YamlReader top = YamlReader::loadFile(path);
  BusMap map;
  map.protocol_version = top.getInt("protocol_version", 1, 1, 1);
  map.bitrate_bps = top.getDouble("bitrate_bps", 1e6, 1e4, 1e6);
  map.control_rate_hz = top.getDouble("control_rate_hz", 200.0, 1.0, 1000.0);
  map.slow_feedback_divider = top.getInt("slow_feedback_divider", 2, 1, 100);
  map.heartbeat_period_s = top.getDouble("heartbeat_period_s", 0.1, 0.01, 1.0);
  map.watchdog_timeout_s = top.getDouble("watchdog_timeout_s", 0.015, 0.001, 0.1);
  map.servo_tracking_error_limit_rad = top.getDouble("servo_tracking_error_limit_rad", 0.15, 0.001, 1.0);
  map.max_bus_load = top.getDouble("max_bus_load", 0.7, 0.05, 1.0);

  YamlReader buses = top.child("buses");
  for (const std::string& name : buses.keys()) {
    YamlReader b = buses.child(name);
    map.buses.push_back({name, b.getString("interface")});
    b.finish();
  }
  if (map.buses.empty()) buses.fail("", "at least one bus", "none");

  std::map<std::pair<int, int>, std::string> used;  // (bus, node) -> owner
  auto place = [&](YamlReader& r, const std::string& owner, int& bus, uint8_t& node) {
    const std::string bus_name = r.getString("bus");
    bus = map.busIndex(bus_name);
    if (bus < 0) r.fail("bus", "one of the buses declared under buses:", "\"" + bus_name + "\"");
    node = static_cast<uint8_t>(r.getInt("node", 0, 1, 127));
    const auto [it, fresh] = used.emplace(std::make_pair(bus, static_cast<int>(node)), owner);
    if (!fresh)
      r.fail("node", "a node unique on bus " + bus_name,
             std::to_string(node) + ", already used by " + it->second);
  };

  YamlReader joints = top.child("joints");
  for (const std::string& name : joints.keys()) {
    YamlReader j = joints.child(name);
    JointNode jn;
    jn.joint = name;
    place(j, name, jn.bus, jn.node);
    j.finish();
    map.joints.push_back(jn);
  }
  YamlReader sensors = top.optionalChild("sensors");
  for (const std::string& name : sensors.keys()) {
    YamlReader s = sensors.child(name);
    SensorNode sn;
    sn.name = name;
    sn.kind = s.getChoice("kind", {"force_torque", "imu"}, "force_torque") == "imu" ? SensorKind::Imu
                                                                                 : SensorKind::ForceTorque;
    sn.frame = s.getString("frame");
    place(s, name, sn.bus, sn.node);
    s.finish();
    map.sensors.push_back(sn);
  }
  top.finish();
  return map;
}

}  // namespace softwalk::hal::can
