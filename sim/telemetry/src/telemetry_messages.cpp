#include "softwalk/telemetry/telemetry_messages.hpp"

#include <algorithm>
#include <cstdio>

namespace softwalk::sim {

namespace {

template <class Msg>
std::string typeName() {
  return std::string("softwalk_lcm.") + Msg::getTypeName();
}

const std::array<LogChannelInfo, kNumLogChannels>& channelTable() {
  static const std::array<LogChannelInfo, kNumLogChannels> table = [] {
    using namespace softwalk_lcm;
    static const std::string names[] = {typeName<robot_state_t>(),    typeName<joint_command_t>(),
                                        typeName<stabilizer_t>(),     typeName<controller_status_t>(),
                                        typeName<loop_timing_t>(),    typeName<sim_truth_t>(),
                                        typeName<log_metadata_t>(),   typeName<can_status_t>()};
    return std::array<LogChannelInfo, kNumLogChannels>{{
        {LogChannel::RobotState, SOFTWALK_ROBOT_STATE, names[0].c_str(), robot_state_t::getHash()},
        {LogChannel::CommandDesired, SOFTWALK_COMMAND_DESIRED, names[1].c_str(), joint_command_t::getHash()},
        {LogChannel::CommandApplied, SOFTWALK_COMMAND_APPLIED, names[1].c_str(), joint_command_t::getHash()},
        {LogChannel::Stabilizer, SOFTWALK_STABILIZER, names[2].c_str(), stabilizer_t::getHash()},
        {LogChannel::ControllerStatus, SOFTWALK_CONTROLLER_STATUS, names[3].c_str(),
         controller_status_t::getHash()},
        {LogChannel::LoopTiming, SOFTWALK_LOOP_TIMING, names[4].c_str(), loop_timing_t::getHash()},
        {LogChannel::SimTruth, SOFTWALK_SIM_TRUTH, names[5].c_str(), sim_truth_t::getHash()},
        {LogChannel::Metadata, SOFTWALK_METADATA, names[6].c_str(), log_metadata_t::getHash()},
        {LogChannel::CanStatus, SOFTWALK_CAN_STATUS, names[7].c_str(), can_status_t::getHash()},
    }};
  }();
  return table;
}

}  // namespace

const std::array<LogChannelInfo, kNumLogChannels>& logChannels() { return channelTable(); }

const LogChannelInfo* findLogChannel(const std::string& name) {
  for (const LogChannelInfo& c : channelTable()) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

std::string fingerprintHex(int64_t type_hash) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(static_cast<uint64_t>(type_hash)));
  return buf;
}

softwalk_lcm::log_metadata_t metadataMessage(const TelemetryLogMetadata& metadata) {
  softwalk_lcm::log_metadata_t meta{};
  meta.utime = metadata.start_stamp_ns / 1000;
  meta.tick = 0;
  meta.format_version = softwalk_lcm::log_metadata_t::LOG_FORMAT_VERSION;
  meta.softwalk_version = metadata.softwalk_version;
  meta.git_hash = metadata.git_hash;
  meta.scenario_name = metadata.scenario_name;
  meta.seed = metadata.seed;
  meta.simulated = metadata.simulated;
  meta.control_period_s = metadata.control_period_s;
  meta.sole_half_length_m = metadata.sole.half_length_m;
  meta.sole_half_width_m = metadata.sole.half_width_m;
  meta.config_text = metadata.config_text;
  meta.num_joints = static_cast<int32_t>(metadata.joint_names.size());
  meta.joint_names = metadata.joint_names;
  for (const LogChannelInfo& c : logChannels()) {
    meta.channels.push_back(c.name);
    meta.type_names.push_back(c.type_name);
    meta.type_hashes.push_back(c.type_hash);
  }
  meta.num_channels = static_cast<int32_t>(meta.channels.size());
  return meta;
}

void resizeJoints(softwalk_lcm::robot_state_t& m, int n) {
  const auto un = static_cast<size_t>(n);
  m = {};
  m.num_joints = n;
  m.joint_position.assign(un, 0.0);
  m.joint_velocity.assign(un, 0.0);
  m.joint_torque.assign(un, 0.0);
  m.joint_valid.assign(un, 0);
}

void resizeJoints(softwalk_lcm::joint_command_t& m, int n) {
  const auto un = static_cast<size_t>(n);
  m = {};
  m.num_joints = n;
  m.position.assign(un, 0.0);
  m.velocity_ff.assign(un, 0.0);
  m.torque_ff.assign(un, 0.0);
}

void TelemetryMessages::resize(int n) {
  resizeJoints(robot_state, n);
  resizeJoints(desired, n);
  resizeJoints(applied, n);
  stabilizer = {};
  status = {};
  timing = {};
  truth = {};
}

int TelemetryMessages::largestEncodedSize() const {
  return std::max({robot_state.getEncodedSize(), desired.getEncodedSize(), applied.getEncodedSize(),
                   stabilizer.getEncodedSize(), status.getEncodedSize(), timing.getEncodedSize(),
                   truth.getEncodedSize(), softwalk_lcm::can_status_t().getEncodedSize()});
}

}  // namespace softwalk::sim
