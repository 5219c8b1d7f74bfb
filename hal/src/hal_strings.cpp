#include "softwalk/hal/robot_hal.hpp"

namespace softwalk::hal {

const char* toString(ServoMode mode) {
  switch (mode) {
    case ServoMode::Position: return "position";
    case ServoMode::DampedHold: return "damped_hold";
    case ServoMode::ZeroTorqueDamping: return "zero_torque_damping";
    case ServoMode::Off: return "off";
  }
  return "unknown";
}

const char* toString(JointStatus status) {
  switch (status) {
    case JointStatus::Ok: return "ok";
    case JointStatus::Stale: return "stale";
    case JointStatus::LinkErrors: return "link_errors";
    case JointStatus::BusOff: return "bus_off";
    case JointStatus::ServoHold: return "servo_hold";
    case JointStatus::ServoFault: return "servo_fault";
    case JointStatus::ServoOff: return "servo_off";
  }
  return "unknown";
}

const char* toString(HalStatus status) {
  switch (status) {
    case HalStatus::Ok: return "ok";
    case HalStatus::Error: return "error";
    case HalStatus::Deactivate: return "deactivate";
  }
  return "unknown";
}

const char* toString(LifecycleState state) {
  switch (state) {
    case LifecycleState::Unconfigured: return "unconfigured";
    case LifecycleState::Initialized: return "initialized";
    case LifecycleState::Inactive: return "inactive";
    case LifecycleState::Active: return "active";
    case LifecycleState::Finalized: return "finalized";
  }
  return "unknown";
}

}  // namespace softwalk::hal
