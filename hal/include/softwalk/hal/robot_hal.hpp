// The hardware abstraction layer the controller is written against.
//
// Lifecycle (names as in ros2_control):
//   init(desc)   parse and validate, no I/O                        Unconfigured -> Initialized
//   configure()  open devices, handshake; state becomes readable  -> Inactive
//   activate()   servos on; the first command holds the current position -> Active
//   read()/write()  once per tick, never block; write() only when Active
//   deactivate() leave the servos in the safe state                -> Inactive
//
// read() and write() are real-time: no allocation, no exceptions, no locks.
// The clock is injected (Clock), never a global.
#pragma once

#include "softwalk/hal/types.hpp"

#include <array>
#include <cstdint>
#include <cstdio>

namespace softwalk::hal {

enum class HalStatus : uint8_t {
  Ok = 0,
  Error = 1,       ///< the call failed; last_error() says why
  Deactivate = 2,  ///< the backend asks the controller to stop (e.g. simulation over)
};

enum class LifecycleState : uint8_t { Unconfigured, Initialized, Inactive, Active, Finalized };

const char* toString(HalStatus status);
const char* toString(LifecycleState state);

/// Time source. In simulation it is the physics time; on the robot a monotonic clock.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual int64_t nowNs() const = 0;
};

/// Fixed-size error text, written without allocation; the first error is kept until
/// clear() so that a fault can be traced to its cause.
class ErrorText {
 public:
  template <typename... Args>
  void set(const char* fmt, Args... args) {
    if (latched_) return;
    std::snprintf(text_.data(), text_.size(), fmt, args...);
    latched_ = true;
  }
  void clear() {
    text_[0] = '\0';
    latched_ = false;
  }
  bool hasError() const { return latched_; }
  const char* c_str() const { return text_.data(); }

 private:
  std::array<char, 160> text_{};
  bool latched_ = false;
};

class RobotHal {
 public:
  virtual ~RobotHal() = default;

  virtual const char* name() const = 0;

  virtual HalStatus init(const HalDescription& desc) = 0;
  virtual HalStatus configure() = 0;
  virtual HalStatus activate() = 0;
  virtual HalStatus read(RobotState& state) = 0;
  /// Sends `desired`; fills `applied` with what was actually commanded after the
  /// backend's own limits (effort, position range). Both sized at configure().
  virtual HalStatus write(const JointCommand& desired, JointCommand& applied) = 0;
  virtual HalStatus deactivate() = 0;

  virtual LifecycleState lifecycleState() const = 0;
  virtual const Clock& clock() const = 0;
  /// The first error since the last successful configure(), or "".
  virtual const char* lastError() const = 0;
};

}  // namespace softwalk::hal
