#include "softwalk/run/control_loop.hpp"

#include <chrono>

namespace softwalk::run {

using hal::HalStatus;

ControlLoop::ControlLoop() = default;
ControlLoop::~ControlLoop() = default;

bool ControlLoop::build(const Scenario& scenario, const ControllerConfig& config, RunError& error) {
  // The controller's model and the simulated robot come from the same URDF.
  try {
    model_ = std::make_unique<KinematicModel>(
        KinematicModel::fromRobot(scenario.robot));
    controller_.init(*model_, scenario.robot, config);
  } catch (const std::exception& e) {
    error = {kExitUsage, scenario.robot.urdf_path + ": " + e.what()};
    return false;
  }
  robot_ = scenario.robot;
  desc_ = halDescription(*model_, scenario);
  return true;
}

hal::RobotHal& ControlLoop::hal() { return *filter_; }

bool ControlLoop::bringUp(Backend& backend, const hal::SafetyFilterConfig& safety, RunError& error,
                          int configure_exit_code) {
  backend_ = &backend;
  const Eigen::VectorXd& q0 = controller_.halfSitting();
  if (!backend.prepare(desc_, q0, baseOnGround(*model_, robot_, q0), error)) return false;
  // The controller talks to every backend through the same safety filter as to the robot.
  try {
    filter_ = std::make_unique<hal::SafetyFilter>(
        backend.hal(), hal::SafetyLimits::fromJointLimits(model_->jointLower(), model_->jointUpper(),
                                                          model_->jointVelocityLimit(),
                                                          model_->jointEffortLimit(), safety));
  } catch (const std::exception& e) {
    error = {kExitUsage, std::string("safety limits: ") + e.what()};
    return false;
  }
  if (filter_->init(desc_) != HalStatus::Ok) {
    error = {kExitUsage, std::string("HAL init: ") + filter_->lastError()};
    return false;
  }
  if (filter_->configure() != HalStatus::Ok) {
    error = {configure_exit_code, std::string("HAL configure: ") + filter_->lastError()};
    return false;
  }
  if (!backend.afterConfigure(error)) return false;
  // Everything the loop touches is allocated here.
  state_.resize(model_->numJoints(), 2);
  command_.resize(model_->numJoints());
  applied_.resize(model_->numJoints());
  return true;
}

bool ControlLoop::activate(RunError& error) {
  if (filter_->activate() != HalStatus::Ok) {
    error = {kExitFailed, std::string("HAL activate: ") + filter_->lastError()};
    return false;
  }
  return true;
}

hal::HalStatus ControlLoop::read() noexcept { return filter_->read(state_); }

double ControlLoop::update() noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  controller_.update(state_, command_);
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count();
}

hal::HalStatus ControlLoop::write(bool& serviced) noexcept {
  const HalStatus w = filter_->write(command_, applied_);
  serviced = w == HalStatus::Error || backend_->afterWrite();
  return w;
}

TickResult ControlLoop::tick() noexcept {
  TickResult r;
  r.read = read();
  if (r.read != HalStatus::Ok) return r;
  r.update_us = update();
  r.write = write(r.serviced);
  return r;
}

TickResult ControlLoop::holdTick() noexcept {
  TickResult r;
  r.read = filter_->read(state_);
  if (r.read == HalStatus::Ok) controller_.update(state_, command_);
  r.write = filter_->write(command_, applied_);
  return r;
}

}  // namespace softwalk::run
