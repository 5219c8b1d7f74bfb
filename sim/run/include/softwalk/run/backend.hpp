// The run library: the controller against a HAL, the way every softwalk program runs it
// (softwalk-sim in lockstep, softwalk-robot in real time, tests and campaigns in-process).
//
// A Backend is the HAL a run drives and whatever stands behind it (a simulator, emulated
// servos over socketpairs, an LCM bridge, or nothing but the robot). The run wraps hal() in
// the safety filter (ControlLoop, control_loop.hpp) and drives the lifecycle in this order:
//   prepare()          bring up what the HAL talks to (before the HAL's init)
//   init, configure    through the safety filter
//   afterConfigure()   place the simulated robot on the ground (before activate)
//   activate
//   per tick: read, Controller::update, write, afterWrite() (lockstep services)
//   deactivate, afterDeactivate()
//
// Target softwalk_run: no MuJoCo. The simulated backends are in softwalk_run_sim
// (sim_backends.hpp); the hardware ones in hardware_backends.hpp.
#pragma once

#include "softwalk/config.hpp"
#include "softwalk/hal/ground_truth.hpp"
#include "softwalk/hal/robot_hal.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/run/summary.hpp"

#include <softwalk_lcm/can_status_t.hpp>

#include <Eigen/Geometry>

#include <string>

namespace softwalk::run {

inline constexpr int kExitCompleted = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;

/// Why a run could not be set up: a sentence and the exit code it calls for (kExitUsage for
/// a configuration error, kExitFailed for a failure of the robot or the simulator).
struct RunError {
  int exit_code = kExitFailed;
  std::string message;
};

class Backend {
 public:
  virtual ~Backend() = default;
  /// The summary's "hal": mujoco, can, lcm.
  virtual const char* kind() const = 0;
  /// The HAL the controller talks to (through the safety filter).
  virtual hal::RobotHal& hal() = 0;

  /// Brings up what hal() talks to, for `desc`, with the robot in posture q0 and its base at
  /// `base_world`. False with `error` set when it cannot.
  virtual bool prepare(const hal::HalDescription& /*desc*/, const Eigen::VectorXd& /*q0*/,
                       const Eigen::Isometry3d& /*base_world*/, RunError& /*error*/) {
    return true;
  }
  /// After the HAL's configure(), before activate().
  virtual bool afterConfigure(RunError& /*error*/) { return true; }
  /// After each write(), in lockstep (servo emulator, bridge). Real-time: no allocation.
  /// False: lastError() says why.
  virtual bool afterWrite() noexcept { return true; }
  /// After deactivate(): the last command reaches the (emulated) servos.
  virtual void afterDeactivate() {}
  /// What the failing afterWrite() said, prefixed with its component ("simulator: ...").
  virtual const char* lastError() const { return ""; }

  /// The simulated robot's truth; nullptr on a robot.
  virtual const hal::GroundTruthSource* groundTruth() const { return nullptr; }
  /// The world the run happened in, into the summary (terrain, soles, the soles' stiffness,
  /// what the simulated physics cost).
  virtual void summarizeWorld(JsonSummary& /*summary*/) const {}
  /// The backend's own counters into the summary (CAN buses and joints, LCM host and bridge).
  virtual void summarize(JsonSummary& /*summary*/) const {}
  /// The backend's status message for the log (CAN: SOFTWALK_CAN_STATUS); false: none.
  /// No allocation.
  virtual bool canStatus(const hal::RobotState& /*state*/, int64_t /*tick*/, int64_t /*stamp_ns*/,
                         softwalk_lcm::can_status_t& /*out*/) const {
    return false;
  }
};

/// What every softwalk program tells its HAL at init: the model's joints, the robot's F/T
/// sensor frames (left, right) and IMU frame, the scenario's control period.
hal::HalDescription halDescription(const KinematicModel& model, const Scenario& scenario);

/// The base pose that puts the lower sole at z = 0 in posture q with the feet centred on
/// the world origin (a simulator then puts the contact points on the terrain under them).
Eigen::Isometry3d baseOnGround(const KinematicModel& model, const RobotDescription& robot,
                               const Eigen::VectorXd& q);

}  // namespace softwalk::run
