#include "runner_config.hpp"

#include <sched.h>

namespace softwalk::robot {

const char* toString(HalKind kind) {
  switch (kind) {
    case HalKind::Mujoco: return "mujoco";
    case HalKind::Lcm: return "lcm";
    case HalKind::Can: return "can";
  }
  return "unknown";
}

const char* toString(PacingMode mode) {
  switch (mode) {
    case PacingMode::FreeRunning: return "free_running";
    case PacingMode::StateTriggered: return "state_triggered";
  }
  return "unknown";
}

RunnerConfig loadRunnerConfig(const std::string& path) {
  auto root = config::YamlReader::loadFile(path);
  RunnerConfig c;
  c.path = path;

  // Robot, controller, walk plan and control period come from a scenario, so that the
  // runner drives exactly what softwalk-sim validated.
  const std::string scenario = root.getString("scenario");
  const std::string scenario_path = config::resolvePath(config::directoryOf(path), scenario);
  if (!config::fileExists(scenario_path)) {
    root.fail("scenario", "an existing scenario YAML (relative to the runner config)",
              "\"" + scenario + "\" (" + scenario_path + " does not exist)");
  }
  c.scenario = sim::loadSimScenario(scenario_path);

  auto hal = root.child("hal");
  if (!hal.has("kind")) hal.getString("kind");  // throws: missing required key
  const std::string kind = hal.getChoice("kind", {"mujoco", "lcm", "can"}, "");
  c.hal.kind = kind == "lcm" ? HalKind::Lcm : kind == "can" ? HalKind::Can : HalKind::Mujoco;
  c.hal.options = hal;  // the backend reads the rest and calls finish()

  auto pacing = root.optionalChild("pacing");
  const std::string mode = pacing.getChoice("mode", {"free_running", "state_triggered"}, "free_running");
  c.pacing.mode = mode == "state_triggered" ? PacingMode::StateTriggered : PacingMode::FreeRunning;
  if (c.pacing.mode == PacingMode::StateTriggered && c.hal.kind != HalKind::Lcm) {
    // Only the LCM HAL has a robot on its own clock whose states can release the tick: the
    // simulator in this process steps on write(), the CAN HAL answers the runner's polls.
    pacing.fail("mode", std::string("free_running with hal.kind ") + toString(c.hal.kind) +
                            " (state_triggered needs hal.kind lcm: a bridge whose states release the tick)",
                "\"state_triggered\"");
  }
  if (c.pacing.mode == PacingMode::FreeRunning && pacing.has("state_deadline_periods")) {
    pacing.fail("state_deadline_periods", "mode: state_triggered beside it (the deadline is for the next state)",
                "mode " + mode);
  }
  // More than a period, or every state with a little jitter would be a miss; at most 100
  // periods (0.5 s at 200 Hz), beyond which a silence is better found by the stale checks.
  c.pacing.state_deadline_periods = pacing.getDouble("state_deadline_periods", 1.5, 1.1, 100.0);
  pacing.finish();

  auto rt = root.optionalChild("realtime");
  c.realtime.lock_memory = rt.getBool("lock_memory", false);
  c.realtime.fifo_priority = rt.getInt("fifo_priority", 0, 0, 99);
  c.realtime.cpu = rt.getInt("cpu", -1, -1, CPU_SETSIZE - 1);
  c.realtime.required = rt.getBool("required", false);
  rt.finish();

  auto safety = root.optionalChild("safety");
  c.safety.joint_stale_ticks = safety.getInt("joint_stale_ticks", 3, 1, 1000);
  c.safety.state_stale_ticks = safety.getInt("state_stale_ticks", 3, 1, 1000);
  c.safety.max_stamp_gap_periods = safety.getDouble("max_stamp_gap_periods", 3.0, 1.0, 1000.0);
  c.safety.servo_fault_ticks = safety.getInt("servo_fault_ticks", 40, 1, 10000);
  safety.finish();

  auto tel = root.optionalChild("telemetry");
  c.telemetry.lcm_url = tel.getString("lcm_url", "");
  if (!c.telemetry.lcm_url.empty() && c.telemetry.lcm_url.find("://") == std::string::npos)
    tel.fail("lcm_url", "an LCM URL such as udpm://239.255.76.67:7667?ttl=0", "\"" + c.telemetry.lcm_url + "\"");
  c.telemetry.log = tel.getString("log", "");
  tel.finish();

  c.duration_s = root.getDouble("duration_s", 0.0, 0.0, 86400.0);
  auto stop = root.optionalChild("stop");
  c.hold_ticks = stop.getInt("hold_ticks", 200, 1, 100000);
  stop.finish();
  c.progress_period_s = root.getDouble("progress_period_s", 5.0, 0.0, 3600.0);
  root.finish();
  return c;
}

}  // namespace softwalk::robot
