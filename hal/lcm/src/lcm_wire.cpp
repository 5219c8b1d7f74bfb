#include "lcm_wire.hpp"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

namespace softwalk::hal::lcm_wire {
namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ULL;
constexpr uint64_t kFnvPrime = 1099511628211ULL;

uint64_t fnv(uint64_t h, const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
  return h;
}

// A separator that cannot occur in a name keeps {"ab","c"} and {"a","bc"} apart.
uint64_t fnvField(uint64_t h, const std::string& s) {
  h = fnv(h, s.data(), s.size());
  const char sep = '\x1f';
  return fnv(h, &sep, 1);
}

}  // namespace

uint64_t descriptionHash(const HalDescription& desc) {
  uint64_t h = kFnvOffset;
  for (const std::string& j : desc.joint_names) h = fnvField(h, j);
  h = fnvField(h, "|ft");
  for (const std::string& f : desc.ft_sensor_frames) h = fnvField(h, f);
  h = fnvField(h, "|imu");
  h = fnvField(h, desc.imu_frame);
  // The period in whole nanoseconds: the same on both sides for the same YAML value.
  const int64_t period_ns = std::llround(desc.control_period_s * 1e9);
  return fnv(h, &period_ns, sizeof period_ns);
}

void sizeState(softwalk_lcm::hal_state_t& m, int n) {
  m = softwalk_lcm::hal_state_t{};
  const auto k = static_cast<size_t>(n);
  m.num_joints = n;
  m.joint_position.assign(k, 0.0);
  m.joint_velocity.assign(k, 0.0);
  m.joint_torque.assign(k, 0.0);
  m.joint_stamp_ns.assign(k, 0);
  m.joint_valid.assign(k, 0);
  m.joint_status.assign(k, 0);
  m.applied_position.assign(k, 0.0);
  m.applied_velocity_ff.assign(k, 0.0);
  m.applied_torque_ff.assign(k, 0.0);
  m.imu_orientation_wxyz[0] = 1.0;
}

void sizeCommand(softwalk_lcm::hal_command_t& m, int n) {
  m = softwalk_lcm::hal_command_t{};
  const auto k = static_cast<size_t>(n);
  m.num_joints = n;
  m.position.assign(k, 0.0);
  m.velocity_ff.assign(k, 0.0);
  m.torque_ff.assign(k, 0.0);
}

Reject checkStateValues(const softwalk_lcm::hal_state_t& m, int num_ft_sensors) {
  if (m.num_ft_sensors != num_ft_sensors) return Reject::Length;
  if (m.sequence <= 0 || m.command_sequence < 0) return Reject::Value;
  if (!validLifecycleCode(m.lifecycle) || !validStatusCode(m.backend_status) ||
      !validModeCode(m.applied_mode))
    return Reject::Value;
  for (const int8_t s : m.joint_status)
    if (!validJointStatusCode(s)) return Reject::Value;
  if (!allFinite(m.joint_position) || !allFinite(m.joint_velocity) || !allFinite(m.joint_torque) ||
      !allFinite(m.applied_position) || !allFinite(m.applied_velocity_ff) ||
      !allFinite(m.applied_torque_ff))
    return Reject::Value;
  for (int k = 0; k < 2; ++k)
    if (!allFinite(m.ft_force[k]) || !allFinite(m.ft_torque[k])) return Reject::Value;
  if (!allFinite(m.imu_orientation_wxyz) || !allFinite(m.imu_angular_velocity) ||
      !allFinite(m.imu_linear_acceleration))
    return Reject::Value;
  return Reject::None;
}

Reject checkCommandValues(const softwalk_lcm::hal_command_t& m) {
  if (m.sequence <= 0 || m.session == 0) return Reject::Value;
  if (m.request < softwalk_lcm::hal_command_t::REQUEST_NONE ||
      m.request > softwalk_lcm::hal_command_t::REQUEST_DEACTIVATE || !validModeCode(m.mode))
    return Reject::Value;
  if (!allFinite(m.position) || !allFinite(m.velocity_ff) || !allFinite(m.torque_ff))
    return Reject::Value;
  return Reject::None;
}

bool validChannelPrefix(const std::string& prefix) {
  if (prefix.empty()) return false;
  for (const char c : prefix)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'))
      return false;
  return true;
}

bool tuneSocket(int fd) {
  if (fd < 0) return false;
  int type = 0;
  socklen_t len = sizeof type;
  if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0 || type != SOCK_STREAM) return false;
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  rearmQuickAck(fd);
  return true;
}

void rearmQuickAck(int fd) {
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_QUICKACK, &one, sizeof one);
}

int pump(lcm_t* lcm, int max_messages, bool& limit_hit, int& tuned_fd, bool& tuned_tcp) {
  limit_hit = false;
  int handled = 0;
  while (true) {
    const int fd = lcm_get_fileno(lcm);
    if (fd < 0) break;
    if (fd != tuned_fd) {
      tuned_tcp = tuneSocket(fd);
      tuned_fd = fd;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) break;
    if (handled >= max_messages) {
      limit_hit = true;
      break;
    }
    // The first bytes of the message are here and their ACK is pending: send it now, so
    // that the relay's Nagle releases the rest before lcm_handle() waits for it.
    if (tuned_tcp) rearmQuickAck(fd);
    const int status = lcm_handle(lcm);
    if (status != 0) break;
    ++handled;
  }
  return handled;
}

void waitReadable(lcm_t* lcm, int timeout_ms) {
  const int fd = lcm_get_fileno(lcm);
  if (fd < 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    return;
  }
  pollfd p{fd, POLLIN, 0};
  ::poll(&p, 1, timeout_ms);
}

}  // namespace softwalk::hal::lcm_wire
