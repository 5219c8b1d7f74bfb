// What the LCM HAL and its bridge share about the wire: the checks a raw message passes
// before lcm-gen's decoder sees it, the value checks after, and non-blocking pumping.
//
// lcm-gen's C++ decoders trust the lengths inside the message (a negative one throws
// std::length_error, a huge one allocates before looking at the buffer), so both message
// types are laid out with their only dimension field, num_joints, at byte 24 (after the
// fingerprint, utime and sequence) and without strings: for a configured joint count the
// encoded size is one exact number, and a message that has the right fingerprint, the right
// num_joints and exactly that size is one the decoder reads without surprises.
#pragma once

#include "softwalk/hal/robot_hal.hpp"

#include <lcm/lcm.h>
#include <softwalk_lcm/hal_command_t.hpp>
#include <softwalk_lcm/hal_state_t.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace softwalk::hal::lcm_wire {

/// Byte offset of num_joints in both hal_state_t and hal_command_t.
constexpr int kNumJointsOffset = 24;
/// The smallest buffer that holds everything up to and including num_joints.
constexpr int kHeaderBytes = kNumJointsOffset + 4;

/// Why a message was refused. The order is the order of the checks.
enum class Reject : uint8_t {
  None = 0,
  Size,         ///< shorter than a header, or not the exact size for the joint count
  Fingerprint,  ///< not the expected type (the first 8 bytes)
  Length,       ///< num_joints (or the F/T count) is not the configured one
  Value,        ///< a non-finite number, an out-of-range enum or sequence, a zero session
  Description,  ///< the other side's HalDescription hash differs
  Duplicate,    ///< the sequence of the last accepted message again
  Old,          ///< a sequence below the last accepted one
  Session,      ///< a valid message from (or echoing) another session
};

/// Counts a refused message in the counter named after its reason (rejected_size, ...) and
/// returns true; false for Reject::None. `session` is the counter of Reject::Session (the
/// host ignores another session's states, the bridge rejects its commands).
template <class Counters>
bool countRejection(Reject r, Counters& c, uint64_t Counters::*session) {
  uint64_t Counters::*field = nullptr;
  switch (r) {
    case Reject::None: return false;
    case Reject::Size: field = &Counters::rejected_size; break;
    case Reject::Fingerprint: field = &Counters::rejected_fingerprint; break;
    case Reject::Length: field = &Counters::rejected_length; break;
    case Reject::Value: field = &Counters::rejected_value; break;
    case Reject::Description: field = &Counters::rejected_description; break;
    case Reject::Duplicate: field = &Counters::rejected_duplicate; break;
    case Reject::Old: field = &Counters::rejected_old; break;
    case Reject::Session: field = session; break;
  }
  ++(c.*field);
  return true;
}

inline int64_t readBigEndian64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  int64_t out;
  std::memcpy(&out, &v, sizeof out);
  return out;
}

inline int32_t readBigEndian32(const uint8_t* p) {
  const uint32_t v = (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
  int32_t out;
  std::memcpy(&out, &v, sizeof out);
  return out;
}

/// The checks on the raw bytes: header size, fingerprint, num_joints, exact size.
inline Reject checkRaw(const void* data, uint32_t size, int64_t fingerprint, int32_t num_joints,
                       uint32_t exact_size) {
  if (data == nullptr || size < static_cast<uint32_t>(kHeaderBytes)) return Reject::Size;
  const auto* bytes = static_cast<const uint8_t*>(data);
  if (readBigEndian64(bytes) != fingerprint) return Reject::Fingerprint;
  if (readBigEndian32(bytes + kNumJointsOffset) != num_joints) return Reject::Length;
  if (size != exact_size) return Reject::Size;
  return Reject::None;
}

/// FNV-1a over the joint names, F/T frames, IMU frame and period: equal on both sides when
/// they were given the same description (the joint order included).
uint64_t descriptionHash(const HalDescription& desc);

inline int8_t lifecycleCode(LifecycleState s) { return static_cast<int8_t>(s); }
inline bool validLifecycleCode(int code) {
  return code >= 0 && code <= static_cast<int>(LifecycleState::Finalized);
}
inline bool validModeCode(int code) { return code >= 0 && code <= static_cast<int>(ServoMode::Off); }
inline bool validJointStatusCode(int code) {
  return code >= 0 && code <= static_cast<int>(JointStatus::ServoOff);
}
inline bool validStatusCode(int code) { return code >= 0 && code <= static_cast<int>(HalStatus::Deactivate); }

template <typename Container>
bool allFinite(const Container& values) {
  for (const auto v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

template <size_t N>
bool allFinite(const double (&values)[N]) {
  for (const double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

/// Sizes every array of a message for n joints (zeros; identity quaternion), so that the
/// decoder's resize() to the same length never allocates.
void sizeState(softwalk_lcm::hal_state_t& m, int n);
void sizeCommand(softwalk_lcm::hal_command_t& m, int n);

/// Value checks after decoding (the sizes were checked on the raw bytes): the F/T count,
/// sequences, enums in range, every number finite.
Reject checkStateValues(const softwalk_lcm::hal_state_t& m, int num_ft_sensors);
/// Sequence and session > 0, request and mode in range, every number finite.
Reject checkCommandValues(const softwalk_lcm::hal_command_t& m);

/// Letters, digits and '_': LCM subscribes by regular expression.
bool validChannelPrefix(const std::string& prefix);

/// Dispatches up to `max_messages` pending messages of `lcm` without blocking: the fd is
/// polled with a zero timeout before each lcm_handle() (which would block otherwise).
/// Returns how many were handled; sets `limit_hit` if messages were still pending. The fd is
/// asked for each time (tcpq reconnects on a new one) and tuned (tuneSocket()) when it
/// differs from `tuned_fd`; `tuned_tcp` remembers whether that one is a TCP socket.
int pump(lcm_t* lcm, int max_messages, bool& limit_hit, int& tuned_fd, bool& tuned_tcp);

/// For a TCP socket (tcpq), TCP_NODELAY and TCP_QUICKACK; returns whether it is one. tcpq
/// (and LCM's Java relay) write each message in several small writes; Nagle's algorithm on
/// the sender with the receiver's delayed ACK then holds the rest of a message for some
/// 40 ms, several control periods. NODELAY covers our sends; the relay's cannot be changed,
/// so pump() flushes the pending ACK (QUICKACK) as soon as a message's first bytes are
/// there, before lcm_handle() blocks for the rest. memq's pipe is left alone. Syscalls only,
/// no allocation.
bool tuneSocket(int fd);
void rearmQuickAck(int fd);

/// Waits up to timeout_ms for the LCM fd to become readable (not real-time).
void waitReadable(lcm_t* lcm, int timeout_ms);

}  // namespace softwalk::hal::lcm_wire
