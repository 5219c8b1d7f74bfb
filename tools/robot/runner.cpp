// The real-time loop of softwalk-robot (softwalk_robot_main.cpp parses the command line):
// the run library's ControlLoop against the configured backend, paced on an absolute clock,
// then the stop in damped hold and the report.
#include "runner.hpp"

#include "hal_factory.hpp"
#include "lcm_state_source.hpp"
#include "realtime.hpp"
#include "runner_config.hpp"

#include "softwalk/run/control_loop.hpp"
#include "softwalk/run/episode.hpp"
#include "softwalk/support_area.hpp"
#include "softwalk/telemetry/telemetry_publisher.hpp"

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

namespace softwalk::robot {

namespace {

namespace hal = softwalk::hal;
using hal::HalStatus;

constexpr int kExitStopped = softwalk::run::kExitCompleted;
using softwalk::run::kExitFailed;
using softwalk::run::kExitUsage;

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

enum class StopReason { Signal, Duration, BackendDeactivate, HalError };

}  // namespace

int runRobot(const RunnerConfig& rc, const std::string& config_path) {
  const softwalk::sim::SimScenario& scenario = rc.scenario;

  // Installed first: from here on a signal never kills the process, it asks for a stop
  // that the loop carries out (before activate() there is nothing to stop).
  if (const RtResult r = installStopSignalHandlers(); !r) return fail(r.message, kExitFailed);

  softwalk::run::RunError error;
  std::unique_ptr<softwalk::run::Backend> backend;  // outlives the loop, whose filter wraps it
  softwalk::run::ControlLoop loop;
  if (!loop.build(scenario, scenario.controller, error)) return fail(error.message, error.exit_code);
  try {
    backend = makeBackend(rc.hal, scenario, loop.model());
  } catch (const softwalk::ConfigError& e) {
    return fail(e.what(), kExitUsage);
  } catch (const std::exception& e) {
    return fail(std::string("HAL ") + toString(rc.hal.kind) + ": " + e.what(), kExitUsage);
  }
  // Simulation only: the ground truth for the log and the fall test at stop.
  const hal::GroundTruthSource* sim = backend->groundTruth();

  // The controller talks to every backend through the safety filter.
  hal::SafetyFilterConfig safety;
  safety.joint_stale_ticks = rc.safety.joint_stale_ticks;
  safety.state_stale_ticks = rc.safety.state_stale_ticks;
  safety.max_stamp_gap_periods = rc.safety.max_stamp_gap_periods;
  safety.servo_fault_ticks = rc.safety.servo_fault_ticks;
  // On a robot a failed configure() is a failure (no bus, no bridge), not a usage error.
  if (!loop.bringUp(*backend, safety, error, kExitFailed)) return fail(error.message, error.exit_code);
  softwalk::Controller& controller = loop.controller();
  hal::SafetyFilter* filter = &loop.filter();
  hal::RobotHal& robot_hal = loop.hal();
  const hal::RobotState& state = loop.state();
  const hal::JointCommand& command = loop.command();
  const hal::JointCommand& applied = loop.applied();

  // Everything the loop touches is allocated here, before the memory is locked.
  const double dt = scenario.timing.control_period_s;
  const auto period_ns = static_cast<int64_t>(std::llround(dt * 1e9));
  const long long max_ticks = rc.duration_s > 0 ? std::max(1LL, std::llround(rc.duration_s / dt)) : -1;
  const long long progress_every =
      rc.progress_period_s > 0 ? std::max(1LL, std::llround(rc.progress_period_s / dt)) : 0;
  const std::size_t stats_ticks =
      max_ticks > 0 ? std::min(kMaxStatsTicks, static_cast<std::size_t>(max_ticks + rc.hold_ticks))
                    : kMaxStatsTicks;
  Pacer pacer(period_ns, stats_ticks);
  // pacing.mode state_triggered: the bridge's states release the ticks (the config allows it
  // only with hal.kind lcm, whose backend is the LcmHal itself).
  std::unique_ptr<LcmStateSource> state_source;
  std::unique_ptr<StateTrigger> trigger;
  if (rc.pacing.mode == PacingMode::StateTriggered) {
    auto* lcm_hal = dynamic_cast<hal::LcmHal*>(&backend->hal());
    if (lcm_hal == nullptr)
      return fail(rc.path + ": pacing.mode: state_triggered needs the LCM HAL, not " + backend->hal().name(),
                  kExitUsage);
    state_source = std::make_unique<LcmStateSource>(*lcm_hal);
    const auto deadline_ns = static_cast<int64_t>(std::llround(rc.pacing.state_deadline_periods * dt * 1e9));
    trigger = std::make_unique<StateTrigger>(*state_source, period_ns, deadline_ns, stats_ticks);
  }
  // Either the pacer's next release or the trigger's next state (or deadline); false: the
  // trigger's source failed. No allocation.
  auto waitForTick = [&pacer, &trigger]() {
    if (trigger) return trigger->waitForTrigger() != Trigger::Error;
    pacer.waitForRelease();
    return true;
  };
  auto tickDone = [&pacer, &trigger]() {
    if (trigger)
      trigger->tickDone();
    else
      pacer.tickDone();
  };
  softwalk::hal::SimGroundTruth truth;
  std::array<char, 256> failure{};  // the first failure, formatted without allocation

  // Telemetry: the tick copies into the publishers' rings; their threads encode and send
  // (live) or write the log file (LCM's file provider), as softwalk-sim's channels. Started
  // before the real-time setup, which applies to the control thread only: the writers keep
  // the normal scheduler and every CPU, and never compete with the loop at its priority.
  softwalk::sim::TelemetryPublisher live, log_pub;
  if (!rc.telemetry.lcm_url.empty() || !rc.telemetry.log.empty()) {
    using softwalk::run::readTextFile;
    const std::string config_text = "# " + config_path + "\n" + readTextFile(config_path) + "\n# " + scenario.path +
                                    "\n" + readTextFile(scenario.path) + "\n# robot\n" +
                                    readTextFile(scenario.robot_path);
    const softwalk::sim::TelemetryLogMetadata meta =
        softwalk::run::runMetadata(loop, scenario, config_text, 0, sim != nullptr, 0);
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
    const RtResult r = lockMemory();
    if (!realtimeStep(r, "lock_memory", rc, exit_code)) return exit_code;
    if (r) rt_done += ", memory locked";
  }
  if (rc.realtime.fifo_priority > 0) {
    const RtResult r = setFifoPriority(rc.realtime.fifo_priority);
    if (!realtimeStep(r, "fifo_priority", rc, exit_code)) return exit_code;
    if (r) rt_done += ", SCHED_FIFO priority " + std::to_string(rc.realtime.fifo_priority);
  }
  if (rc.realtime.cpu >= 0) {
    const RtResult r = setCpuAffinity(rc.realtime.cpu);
    if (!realtimeStep(r, "cpu", rc, exit_code)) return exit_code;
    if (r) rt_done += ", pinned to CPU " + std::to_string(rc.realtime.cpu);
  }
  std::array<char, 96> pacing_text{};
  if (trigger)
    std::snprintf(pacing_text.data(), pacing_text.size(), "triggered by the robot's states (deadline %.2f ms)",
                  rc.pacing.state_deadline_periods * dt * 1e3);
  else
    std::snprintf(pacing_text.data(), pacing_text.size(), "free-running");
  std::fprintf(stderr, "softwalk-robot: %s on %s at %.0f Hz, %s, %s; real time: %s\n", scenario.name.c_str(),
               backend->hal().name(), 1.0 / dt, pacing_text.data(),
               max_ticks > 0 ? (std::to_string(max_ticks) + " ticks").c_str() : "until SIGINT or SIGTERM",
               rt_done.empty() ? "none" : rt_done.c_str() + 2);

  if (stopSignal() != 0) {
    std::fprintf(stderr, "softwalk-robot: stopped by %s before activation\n",
                 signalName(stopSignal()));
    return kExitStopped;
  }
  if (!loop.activate(error)) return fail(error.message, error.exit_code);

  // ---- the real-time loop: no allocation, no exceptions, I/O only every few seconds ----
  StopReason reason = StopReason::Duration;
  hal::SafeLevel reported_level = hal::SafeLevel::Normal;
  long long k = 0;
  if (trigger)
    trigger->start();
  else
    pacer.start();
  for (;;) {
    if (stopSignal() != 0) {
      reason = StopReason::Signal;
      break;
    }
    if (max_ticks >= 0 && k >= max_ticks) {
      reason = StopReason::Duration;
      break;
    }
    if (!waitForTick()) {
      std::snprintf(failure.data(), failure.size(), "HAL wait for state: %s", robot_hal.lastError());
      reason = StopReason::HalError;
      break;
    }
    const softwalk::run::TickResult t = loop.tick();
    if (t.read == HalStatus::Deactivate) {  // the backend asks to stop: not a failure
      tickDone();
      reason = StopReason::BackendDeactivate;
      break;
    }
    if (t.read != HalStatus::Ok) {
      tickDone();
      std::snprintf(failure.data(), failure.size(), "HAL read: %s", robot_hal.lastError());
      reason = StopReason::HalError;
      break;
    }
    const HalStatus w = t.write;
    if (live.running() || log_pub.running()) {
      if (sim) sim->groundTruth(truth);  // on the robot: zeros, and metadata.simulated false
      const softwalk::ControllerTelemetry& tel = controller.telemetry();
      if (live.running())
        live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, t.update_us);
      if (log_pub.running())
        log_pub.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, t.update_us);
    }
    tickDone();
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
    if (progress_every > 0 && k % progress_every == 0 && trigger) {
      std::fprintf(stderr,
                   "softwalk-robot: tick %lld  t = %.1f s  state %s  safe state %s  states %lld  missed %lld "
                   "(longest run %lld)  overruns %lld  max work %.0f us  max state interval %.0f us\n",
                   k, static_cast<double>(k) * dt, softwalk::toString(controller.state()),
                   hal::toString(filter->level()), static_cast<long long>(trigger->states()),
                   static_cast<long long>(trigger->missedStates()), static_cast<long long>(trigger->longestMissRun()),
                   static_cast<long long>(trigger->overruns()), trigger->workMaxUs(), trigger->intervalMaxUs());
    } else if (progress_every > 0 && k % progress_every == 0) {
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
    tilt_at_request = softwalk::tiltDeg(truth.base_pose_world.linear());
  }
  int held = 0;
  for (; held < rc.hold_ticks; ++held) {
    // A failed wait still lets the hold go out: the command matters more than the timing.
    (void)waitForTick();
    // The safe command goes out every hold tick whatever read() said: the filter's write()
    // needs no good read, and a backend that failed once may still take the hold.
    const softwalk::run::TickResult t = loop.holdTick();
    const HalStatus rs = t.read;
    const HalStatus r = t.write;
    if (rs == HalStatus::Ok && r == HalStatus::Ok && (live.running() || log_pub.running())) {
      // The stop is what a log of an incident is for: its ticks are recorded too.
      if (sim) sim->groundTruth(truth);
      const softwalk::ControllerTelemetry& tel = controller.telemetry();
      if (live.running()) live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, 0.0);
      if (log_pub.running())
        log_pub.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth, 0.0);
    }
    tickDone();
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
  const PacerStats ps = pacer.stats();
  const TriggerStats ts = trigger ? trigger->stats() : TriggerStats{};
  const hal::SafetyStatus& status = filter->status();
  const auto requested = status.event_counts[static_cast<std::size_t>(hal::SafetyEventKind::Requested)];
  const bool tripped = status.event_count > requested;
  const bool failsafe = controller.state() == softwalk::ControllerState::Failsafe;
  if (sim) {
    double tilt = 0.0;
    const double com_z = truth.com_pos_world.z();
    fell = softwalk::run::fell(truth, scenario.fall, &tilt);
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
  const char* why = reason == StopReason::Signal              ? signalName(stopSignal())
                    : reason == StopReason::Duration          ? "duration_s"
                    : reason == StopReason::BackendDeactivate ? "the backend"
                                                              : "a HAL error";
  // The timing part of the final line: the pacer's or the trigger's.
  std::array<char, 320> timing{};
  if (trigger) {
    std::snprintf(timing.data(), timing.size(),
                  "states %lld, missed states %lld (longest run %lld), overruns %lld, tick work median %.0f us max "
                  "%.0f us (tick %lld), state interval median %.0f us max %.0f us (tick %lld)",
                  static_cast<long long>(ts.states), static_cast<long long>(ts.missed_states),
                  static_cast<long long>(ts.longest_miss_run), static_cast<long long>(ts.overruns), ts.work_median_us,
                  ts.work_max_us, static_cast<long long>(ts.work_max_tick), ts.interval_median_us, ts.interval_max_us,
                  static_cast<long long>(ts.interval_max_tick));
  } else {
    std::snprintf(timing.data(), timing.size(),
                  "overruns %lld, missed periods %lld, tick work median %.0f us max %.0f us (tick %lld), lateness "
                  "median %.0f us max %.0f us (tick %lld)",
                  static_cast<long long>(ps.overruns), static_cast<long long>(ps.missed_periods), ps.work_median_us,
                  ps.work_max_us, static_cast<long long>(ps.work_max_tick), ps.lateness_median_us, ps.lateness_max_us,
                  static_cast<long long>(ps.lateness_max_tick));
  }
  std::fprintf(stderr,
               "softwalk-robot: stopped by %s after %lld ticks (%d held): %s, safe state %s (applied %s), safety "
               "events %lld, controller %s, steps completed %d%s\n",
               why, static_cast<long long>(trigger ? ts.ticks : ps.ticks), held, timing.data(),
               hal::toString(filter->level()), hal::toString(applied.mode),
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

}  // namespace softwalk::robot
