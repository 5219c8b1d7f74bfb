// The controller, its kinematic model and the safety filter around a Backend, brought up in
// the order every softwalk program uses, and one tick of the loop (backend.hpp explains the
// lifecycle). softwalk-sim drives it in lockstep (episode.hpp), softwalk-robot paced on an
// absolute clock, tests and benchmarks tick by tick.
#pragma once

#include "softwalk/controller.hpp"
#include "softwalk/hal/safety_filter.hpp"
#include "softwalk/run/backend.hpp"

#include <memory>

namespace softwalk::run {

/// What one tick did: the HAL's word on read() and write(), whether the backend's lockstep
/// services ran, and the wall-clock duration of Controller::update().
struct TickResult {
  hal::HalStatus read = hal::HalStatus::Ok;
  hal::HalStatus write = hal::HalStatus::Ok;
  bool serviced = true;    ///< Backend::afterWrite() succeeded (or was not due)
  double update_us = 0.0;  ///< 0 when the controller did not run
};

class ControlLoop {
 public:
  ControlLoop();
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// The model from the scenario's URDF and the controller built with `config` (the
  /// scenario's controller configuration, possibly changed by the caller, e.g. open loop).
  /// False with a usage error naming the URDF when either fails.
  bool build(const Scenario& scenario, const ControllerConfig& config, RunError& error);

  /// Brings `backend` up behind the safety filter: prepare(), the filter (limits from the
  /// URDF, freshness from `safety`), init, configure, afterConfigure(). Sizes the state and
  /// command buffers. `configure_exit_code` is the exit code of a failed configure(): a
  /// configuration error for a simulator, a failure on a robot.
  bool bringUp(Backend& backend, const hal::SafetyFilterConfig& safety, RunError& error,
               int configure_exit_code = kExitUsage);
  /// The first command: servos on, holding.
  bool activate(RunError& error);

  /// One tick: read, Controller::update (timed), write, then the backend's lockstep
  /// services unless write() failed. Stops at the first HAL status that is not Ok (read) or
  /// is Error (write). Real-time: no allocation, no exception.
  TickResult tick() noexcept;
  /// tick() in its three steps, for callers that measure one of them (allocation tests,
  /// benchmarks): read() through the filter; update() runs the controller and returns its
  /// wall-clock duration [us]; write() through the filter, then the backend's services
  /// unless it failed (`serviced` false when those failed).
  hal::HalStatus read() noexcept;
  double update() noexcept;
  hal::HalStatus write(bool& serviced) noexcept;
  /// A tick of the stop: the safe command goes out whatever read() said (the filter's
  /// write() needs no good read, and a backend that failed once may still take the hold);
  /// the controller runs only on a good read. No backend services.
  TickResult holdTick() noexcept;

  const KinematicModel& model() const { return *model_; }
  Controller& controller() { return controller_; }
  const Controller& controller() const { return controller_; }
  hal::SafetyFilter& filter() { return *filter_; }
  const hal::SafetyFilter& filter() const { return *filter_; }
  /// The safety filter, as the RobotHal the controller talks to.
  hal::RobotHal& hal();
  Backend& backend() { return *backend_; }
  const Backend& backend() const { return *backend_; }
  const hal::HalDescription& description() const { return desc_; }

  const hal::RobotState& state() const { return state_; }
  const hal::JointCommand& command() const { return command_; }
  const hal::JointCommand& applied() const { return applied_; }

 private:
  std::unique_ptr<KinematicModel> model_;
  RobotDescription robot_;
  Controller controller_;
  Backend* backend_ = nullptr;
  std::unique_ptr<hal::SafetyFilter> filter_;
  hal::HalDescription desc_;
  hal::RobotState state_;
  hal::JointCommand command_;
  hal::JointCommand applied_;
};

}  // namespace softwalk::run
