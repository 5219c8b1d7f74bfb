// softwalk-robot: runs the controller against a HAL backend in real time, paced on an
// absolute clock, until SIGINT, SIGTERM or the configured duration; then commands the safe
// state for a number of ticks and deactivates.
//
// Exit codes: 0 clean stop, 1 failure (HAL error, safety trip, controller failsafe, the
// simulated robot fell), 2 usage or configuration error (including a required real-time
// step that is not permitted).
//
// Unlike softwalk-sim, nothing here is lockstep: the loop sleeps to absolute release times
// (Pacer) and counts the ticks that end late. With the MuJoCo backend the physics advances
// one control period per write(), so a desk test behaves as the robot would if the
// computer kept up, and the overrun count says whether it did.
#include "hal_factory.hpp"
#include "mujoco_backend.hpp"
#include "realtime.hpp"
#include "runner_config.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/hal/mujoco_scenario.hpp"
#include "softwalk/hal/safety_filter.hpp"
#include "softwalk/kinematics.hpp"
#include "telemetry_publisher.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

namespace {

namespace hal = softwalk::hal;
namespace robot = softwalk::robot;
using hal::HalStatus;

constexpr int kExitStopped = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

/// Timing statistics keep the last this many ticks (about 22 min at 200 Hz); maxima and
/// counts cover the whole run.
constexpr std::size_t kMaxStatsTicks = std::size_t{1} << 18;

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "softwalk-robot: %s\n", message.c_str());
  return code;
}

/// Runs one real-time setup step: on failure either stops (required) or warns.
bool realtimeStep(const robot::RtResult& result, const char* key, const robot::RunnerConfig& rc,
                  int& exit_code) {
  if (result) return true;
  if (rc.realtime.required) {
    exit_code = fail(rc.path + ": realtime." + key + ": " + result.message, kExitUsage);
    return false;
  }
  std::fprintf(stderr,
               "softwalk-robot: warning: realtime.%s: %s (realtime.required is false: going on without it)\n",
               key, result.message.c_str());
  return true;
}

const char* signalName(int signal_number) {
  switch (signal_number) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

double tiltDeg(const Eigen::Matrix3d& R_world_base) {
  // Angle between the base z axis and the world vertical.
  const double c = std::clamp(R_world_base(2, 2), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

enum class StopReason { Signal, Duration, BackendDeactivate, HalError };

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  CLI::App app{
      "softwalk-robot: run the softwalk controller on a robot through a HAL backend, in real time "
      "(absolute-time pacing, optional mlockall / SCHED_FIFO / CPU affinity). SIGINT or SIGTERM: "
      "safe state (damped hold) for stop.hold_ticks ticks, then the servos are deactivated.\n"
      "Exit codes: 0 clean stop, 1 failure (HAL error, safety trip, failsafe, fall), 2 usage or "
      "configuration error."};
  app.add_option("--config", config_path, "Runner YAML (config/runner/*.yaml, keys in its README)")
      ->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  robot::RunnerConfig rc;
  try {
    rc = robot::loadRunnerConfig(config_path);
  } catch (const softwalk::ConfigError& e) {
    return fail(e.what(), kExitUsage);
  }
  const softwalk::Scenario& scenario = rc.scenario;

  // Installed first: from here on a signal never kills the process, it asks for a stop
  // that the loop carries out (before activate() there is nothing to stop).
  if (const robot::RtResult r = robot::installStopSignalHandlers(); !r) return fail(r.message, kExitFailed);

  std::unique_ptr<softwalk::KinematicModel> model;
  softwalk::Controller controller;
  try {
    model = std::make_unique<softwalk::KinematicModel>(
        softwalk::KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link));
    controller.init(*model, scenario.robot, scenario.controller);
  } catch (const std::exception& e) {
    return fail(scenario.robot.urdf_path + ": " + e.what(), kExitUsage);
  }

  std::unique_ptr<hal::RobotHal> backend;
  try {
    backend = robot::makeHal(rc.hal, scenario);
  } catch (const softwalk::ConfigError& e) {
    return fail(e.what(), kExitUsage);
  } catch (const std::exception& e) {
    return fail(std::string("HAL ") + robot::toString(rc.hal.kind) + ": " + e.what(), kExitUsage);
  }
  // Simulation only: the initial placement and the ground truth at stop.
  auto* sim = dynamic_cast<hal::MujocoHal*>(backend.get());

  // The controller talks to every backend through the safety filter.
  std::unique_ptr<hal::SafetyFilter> filter;
  hal::SafetyFilterConfig safety;
  safety.joint_stale_ticks = rc.safety.joint_stale_ticks;
  safety.state_stale_ticks = rc.safety.state_stale_ticks;
  safety.max_stamp_gap_periods = rc.safety.max_stamp_gap_periods;
  safety.servo_fault_ticks = rc.safety.servo_fault_ticks;
  try {
    filter = std::make_unique<hal::SafetyFilter>(
        *backend, hal::SafetyLimits::fromJointLimits(model->jointLower(), model->jointUpper(),
                                                     model->jointVelocityLimit(), model->jointEffortLimit(),
                                                     safety));
  } catch (const std::exception& e) {
    return fail(std::string("safety limits: ") + e.what(), kExitUsage);
  }
  hal::RobotHal& robot_hal = *filter;

  const softwalk::hal::HalDescription desc = softwalk::hal::halDescription(*model, scenario);
  if (robot_hal.init(desc) != HalStatus::Ok) {
    return fail(std::string("HAL init: ") + robot_hal.lastError(), kExitUsage);
  }
  if (robot_hal.configure() != HalStatus::Ok) {
    return fail(std::string("HAL configure: ") + robot_hal.lastError(), kExitFailed);
  }
  if (sim && robot::placeOnGround(*sim, *model, scenario.robot, controller.halfSitting()) != HalStatus::Ok) {
    return fail(std::string("HAL initial state: ") + sim->lastError(), kExitFailed);
  }

  // Everything the loop touches is allocated here, before the memory is locked.
  hal::RobotState state;
  state.resize(model->numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model->numJoints());
  applied.resize(model->numJoints());
  const double dt = scenario.timing.control_period_s;
  const auto period_ns = static_cast<int64_t>(std::llround(dt * 1e9));
  const long long max_ticks = rc.duration_s > 0 ? std::max(1LL, std::llround(rc.duration_s / dt)) : -1;
  const long long progress_every =
      rc.progress_period_s > 0 ? std::max(1LL, std::llround(rc.progress_period_s / dt)) : 0;
  const std::size_t stats_ticks =
      max_ticks > 0 ? std::min(kMaxStatsTicks, static_cast<std::size_t>(max_ticks + rc.hold_ticks))
                    : kMaxStatsTicks;
  robot::Pacer pacer(period_ns, stats_ticks);
  softwalk::hal::SimGroundTruth truth;
  std::array<char, 256> failure{};  // the first failure, formatted without allocation

  // Telemetry: the tick copies into the publishers' rings; their threads encode and send
  // (live) or write the log file (LCM's file provider), as softwalk-sim's channels. Started
  // before the real-time setup, which applies to the control thread only: the writers keep
  // the normal scheduler and every CPU, and never compete with the loop at its priority.
  softwalk::sim::TelemetryPublisher live, log_pub;
  if (!rc.telemetry.lcm_url.empty() || !rc.telemetry.log.empty()) {
    softwalk::sim::TelemetryLogMetadata meta;
    meta.softwalk_version = SOFTWALK_VERSION;
    meta.git_hash = SOFTWALK_GIT_HASH;
    meta.scenario_name = scenario.name;
    auto text = [](const std::string& path) {
      std::ifstream in(path);
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    };
    meta.config_text = "# " + config_path + "\n" + text(config_path) + "\n# " + scenario.path + "\n" +
                       text(scenario.path) + "\n# robot\n" + text(scenario.robot_path);
    meta.simulated = sim != nullptr;
    meta.control_period_s = dt;
    meta.sole = scenario.robot.sole;
    meta.joint_names = model->jointNames();
    try {
      if (!rc.telemetry.lcm_url.empty()) {
        softwalk::sim::TelemetryPublisherOptions o;
        o.lcm_url = rc.telemetry.lcm_url;
        live.start(meta, o);
      }
      if (!rc.telemetry.log.empty()) {
        softwalk::sim::TelemetryPublisherOptions o;
        o.lcm_url = "file://" + std::filesystem::absolute(rc.telemetry.log).string() + "?mode=w";
        o.decimation.fill(1);
        o.decimation[static_cast<size_t>(softwalk::sim::LogChannel::Metadata)] = 0;  // once, first
        o.ring_capacity = 1024;
        log_pub.start(meta, o);
      }
    } catch (const std::exception& e) {
      return fail(rc.path + ": telemetry: " + e.what(), kExitUsage);
    }
  }

  // Real-time setup: each step on request, after the allocations of init.
  int exit_code = kExitStopped;
  std::string rt_done;
  if (rc.realtime.lock_memory) {
    const robot::RtResult r = robot::lockMemory();
    if (!realtimeStep(r, "lock_memory", rc, exit_code)) return exit_code;
    if (r) rt_done += ", memory locked";
  }
  if (rc.realtime.fifo_priority > 0) {
    const robot::RtResult r = robot::setFifoPriority(rc.realtime.fifo_priority);
    if (!realtimeStep(r, "fifo_priority", rc, exit_code)) return exit_code;
    if (r) rt_done += ", SCHED_FIFO priority " + std::to_string(rc.realtime.fifo_priority);
  }
  if (rc.realtime.cpu >= 0) {
    const robot::RtResult r = robot::setCpuAffinity(rc.realtime.cpu);
    if (!realtimeStep(r, "cpu", rc, exit_code)) return exit_code;
    if (r) rt_done += ", pinned to CPU " + std::to_string(rc.realtime.cpu);
  }
  std::fprintf(stderr, "softwalk-robot: %s on %s at %.0f Hz, %s; real time: %s\n", scenario.name.c_str(),
               backend->name(), 1.0 / dt,
               max_ticks > 0 ? (std::to_string(max_ticks) + " ticks").c_str() : "until SIGINT or SIGTERM",
               rt_done.empty() ? "none" : rt_done.c_str() + 2);

  if (robot::stopSignal() != 0) {
    std::fprintf(stderr, "softwalk-robot: stopped by %s before activation\n",
                 signalName(robot::stopSignal()));
    return kExitStopped;
  }
  if (robot_hal.activate() != HalStatus::Ok) {
    return fail(std::string("HAL activate: ") + robot_hal.lastError(), kExitFailed);
  }

  // ---- the real-time loop: no allocation, no exceptions, I/O only every few seconds ----
  StopReason reason = StopReason::Duration;
  hal::SafeLevel reported_level = hal::SafeLevel::Normal;
  long long k = 0;
  pacer.start();
  for (;;) {
    if (robot::stopSignal() != 0) {
      reason = StopReason::Signal;
      break;
    }
    if (max_ticks >= 0 && k >= max_ticks) {
      reason = StopReason::Duration;
      break;
    }
    pacer.waitForRelease();
    const HalStatus rs = robot_hal.read(state);
    if (rs == HalStatus::Deactivate) {  // the backend asks to stop: not a failure
      pacer.tickDone();
      reason = StopReason::BackendDeactivate;
      break;
    }
    if (rs != HalStatus::Ok) {
      pacer.tickDone();
      std::snprintf(failure.data(), failure.size(), "HAL read: %s", robot_hal.lastError());
      reason = StopReason::HalError;
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    controller.update(state, command);
    const double update_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const HalStatus w = robot_hal.write(command, applied);
    if (live.running() || log_pub.running()) {
      if (sim) sim->groundTruth(truth);  // on the robot: zeros, and metadata.simulated false
      const softwalk::ControllerTelemetry& tel = controller.telemetry();
      if (live.running())
        live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, update_us);
      if (log_pub.running())
        log_pub.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, update_us);
    }
    pacer.tickDone();
    ++k;
    if (w == HalStatus::Error) {
      std::snprintf(failure.data(), failure.size(), "HAL write: %s", robot_hal.lastError());
      reason = StopReason::HalError;
      break;
    }
    if (w == HalStatus::Deactivate) {
      reason = StopReason::BackendDeactivate;
      break;
    }
    if (filter->level() != reported_level) {
      // A trip is rare and latched: worth a line at once.
      reported_level = filter->level();
      const hal::SafetyEventRecord& e = filter->status().last_event;
      std::fprintf(stderr,
                   "softwalk-robot: tick %lld: safety filter -> %s (%s, joint %d, value %g, limit %g)\n", k,
                   hal::toString(reported_level), hal::toString(e.kind), e.joint, e.value, e.limit);
    }
    if (progress_every > 0 && k % progress_every == 0) {
      std::fprintf(stderr,
                   "softwalk-robot: tick %lld  t = %.1f s  state %s  safe state %s  overruns %lld  "
                   "missed %lld  max work %.0f us  max lateness %.0f us\n",
                   k, static_cast<double>(k) * dt, softwalk::toString(controller.state()),
                   hal::toString(filter->level()), static_cast<long long>(pacer.overruns()),
                   static_cast<long long>(pacer.missedPeriods()), pacer.workMaxUs(), pacer.latenessMaxUs());
    }
  }

  // ---- stop: command the safe state for hold_ticks ticks, so that it is really applied,
  // then deactivate. Also after a HAL error: the backend may still take the hold.
  filter->requestSafeState(hal::SafeLevel::DampedHold);
  controller.stop();
  double tilt_at_request = 0.0;
  if (sim) {
    sim->groundTruth(truth);
    tilt_at_request = tiltDeg(truth.base_pose_world.linear());
  }
  int held = 0;
  for (; held < rc.hold_ticks; ++held) {
    pacer.waitForRelease();
    // The safe command goes out every hold tick whatever read() said: the filter's write()
    // needs no good read, and a backend that failed once may still take the hold.
    const HalStatus rs = robot_hal.read(state);
    if (rs == HalStatus::Ok) controller.update(state, command);
    HalStatus r = robot_hal.write(command, applied);
    if (rs == HalStatus::Ok && r == HalStatus::Ok && (live.running() || log_pub.running())) {
      // The stop is what a log of an incident is for: its ticks are recorded too.
      if (sim) sim->groundTruth(truth);
      const softwalk::ControllerTelemetry& tel = controller.telemetry();
      if (live.running()) live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, 0.0);
      if (log_pub.running())
        log_pub.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, 0.0);
    }
    pacer.tickDone();
    if (r == HalStatus::Error) {
      if (failure[0] == '\0') {
        std::snprintf(failure.data(), failure.size(), "HAL error while holding: %s", robot_hal.lastError());
      }
      break;
    }
  }
  bool fell = false;
  if (sim) sim->groundTruth(truth);
  const HalStatus deactivated = robot_hal.deactivate();
  for (softwalk::sim::TelemetryPublisher* p : {&live, &log_pub}) {
    if (!p->running()) continue;
    p->stop();
    std::fprintf(stderr, "softwalk-robot: telemetry %s: %lld ticks, %lld dropped\n",
                 p == &live ? rc.telemetry.lcm_url.c_str() : rc.telemetry.log.c_str(),
                 static_cast<long long>(p->queued()), static_cast<long long>(p->dropped()));
  }
  std::array<char, 256> deactivate_error{};  // reported after the cause it may follow from
  if (deactivated != HalStatus::Ok) {
    std::snprintf(deactivate_error.data(), deactivate_error.size(), "HAL deactivate: %s", robot_hal.lastError());
  }

  // ---- report ---------------------------------------------------------------------------
  const robot::PacerStats ps = pacer.stats();
  const hal::SafetyStatus& status = filter->status();
  const auto requested = status.event_counts[static_cast<std::size_t>(hal::SafetyEventKind::Requested)];
  const bool tripped = status.event_count > requested;
  const bool failsafe = controller.state() == softwalk::ControllerState::Failsafe;
  if (sim) {
    const double tilt = tiltDeg(truth.base_pose_world.linear());
    const double com_z = truth.com_pos_world.z();
    fell = tilt > scenario.fall.max_tilt_deg || com_z < scenario.fall.min_com_height_m;
    std::fprintf(stderr,
                 "softwalk-robot: ground truth at stop (mujoco): base height %.3f m, COM height %.3f m, "
                 "tilt %.1f deg (%.1f deg when the stop was requested): %s\n",
                 truth.base_pose_world.translation().z(), com_z, tilt, tilt_at_request,
                 fell ? "FELL" : "standing");
  }
  if (failure[0] == '\0') {
    if (fell) {
      std::snprintf(failure.data(), failure.size(), "the robot fell");
    } else if (tripped) {
      std::snprintf(failure.data(), failure.size(), "safety filter tripped: first event %s",
                    hal::toString(status.first_event.kind));
    } else if (failsafe) {
      std::snprintf(failure.data(), failure.size(), "controller failsafe: %s",
                    softwalk::toString(controller.telemetry().safety_event));
    }
  }
  const char* why = reason == StopReason::Signal              ? signalName(robot::stopSignal())
                    : reason == StopReason::Duration          ? "duration_s"
                    : reason == StopReason::BackendDeactivate ? "the backend"
                                                              : "a HAL error";
  std::fprintf(stderr,
               "softwalk-robot: stopped by %s after %lld ticks (%d held): overruns %lld, missed periods "
               "%lld, tick work median %.0f us max %.0f us (tick %lld), lateness median %.0f us max %.0f us "
               "(tick %lld), safe state %s (applied %s), safety events %lld, controller %s, steps "
               "completed %d%s\n",
               why, static_cast<long long>(ps.ticks), held, static_cast<long long>(ps.overruns),
               static_cast<long long>(ps.missed_periods), ps.work_median_us, ps.work_max_us,
               static_cast<long long>(ps.work_max_tick), ps.lateness_median_us, ps.lateness_max_us,
               static_cast<long long>(ps.lateness_max_tick), hal::toString(filter->level()),
               hal::toString(applied.mode),
               static_cast<long long>(status.event_count), softwalk::toString(controller.state()),
               controller.telemetry().steps_completed, controller.telemetry().walk_finished ? " (walk finished)" : "");
  if (deactivate_error[0] != '\0') {
    if (failure[0] == '\0') {
      failure = deactivate_error;
    } else {
      std::fprintf(stderr, "softwalk-robot: also: %s\n", deactivate_error.data());
    }
  }
  if (failure[0] != '\0') return fail(std::string("FAILED: ") + failure.data(), kExitFailed);
  return kExitStopped;
}
