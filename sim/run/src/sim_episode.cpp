#include "softwalk/run/sim_episode.hpp"

#include "renderer.hpp"

#include "softwalk/run/plant_changes.hpp"
#include "softwalk/run/push_schedule.hpp"

#include "softwalk/hal/safety_filter.hpp"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <string>

namespace softwalk::run {

namespace {

using Fail = std::function<int(const std::string&, int)>;

/// Runs the scenario once, with `fault` injected (CAN only) or as is. Fills `summary`;
/// `ok` is completion (no fault) or the fault's expectations met. Returns -1, or the exit
/// code of an error it already reported.
int runOnce(const sim::SimScenario& scenario, const SimRunOptions& opt, const sim::CanFaultConfig* fault,
            JsonSummary& summary, bool& ok, const Fail& fail) {
  ok = false;
  RunError error;
  std::unique_ptr<SimBackend> backend;  // outlives the loop, whose filter wraps it
  ControlLoop loop;
  ControllerConfig cc = scenario.controller;
  if (opt.open_loop) cc.stabilizer_enabled = false;
  if (!loop.build(scenario, cc, error)) return fail(error.message, error.exit_code);
  backend = makeSimBackend(opt.hal, scenario, opt.seed, loop.model(), fault);
  if (!loop.bringUp(*backend, hal::SafetyFilterConfig{}, error) || !loop.activate(error))
    return fail(error.message, error.exit_code);

  // After configure(): the render context uploads the gravel's final height field.
  sim::Renderer renderer;
  hal::MujocoHal& sim = backend->simulator();
  if (!opt.render_dir.empty()) {
    sim::RenderOptions render_options;
    render_options.out_dir = opt.render_dir;
    render_options.fps = opt.render_fps;
    try {
      renderer.open(sim.model(), render_options);
    } catch (const std::exception& e) {
      return fail(e.what(), kExitUsage);
    }
  }

  PushSchedule pushes;
  {
    std::string push_error;
    if (!pushes.init(scenario, sim, push_error)) return fail(push_error, kExitUsage);
  }
  PlantChangeSchedule plant_changes;
  plant_changes.init(scenario, sim);
  EpisodeOptions eo;
  if (!pushes.empty() || !plant_changes.empty())
    eo.before_tick = [&] {
      pushes.beforeTick(loop.controller().telemetry(), sim.data()->time);
      plant_changes.beforeTick(sim.data()->time);
    };
  eo.run_s = scenario.duration_s;
  if (fault) eo.run_s = std::min(eo.run_s, fault->at_s + scenario.can.episode_after_s);
  eo.stop_on_fall = fault == nullptr;  // a fault episode goes on: the safe state matters
  eo.fall = scenario.fall;
  eo.stop_signal = opt.stop_signal;
  sim::TelemetryLog telemetry_log;
  sim::TelemetryPublisher live;
  if (!opt.log.empty() || !opt.lcm_url.empty()) {
    hal::SimGroundTruth truth;
    sim.groundTruth(truth);
    std::string set_text;
    for (const std::string& o : opt.overrides) set_text += "# --set " + o + "\n";
    const std::string config_text = "# " + opt.scenario_path + "\n" + readTextFile(opt.scenario_path) + set_text +
                                    "\n# robot\n" +
                                    readTextFile(scenario.robot_path) +
                                    (opt.open_loop ? "\n# --open-loop\n" : "") + "\n# --hal " + opt.hal +
                                    (fault ? "\n# --fault " + std::to_string(opt.fault) : "") + "\n";
    const sim::TelemetryLogMetadata meta =
        runMetadata(loop, scenario, config_text, static_cast<int64_t>(opt.seed), true, truth.stamp_ns);
    sim::TelemetryLogOptions log_options;
    log_options.record_tick_duration = opt.log_timing;
    sim::TelemetryPublisherOptions live_options;
    live_options.lcm_url = opt.lcm_url;
    try {
      if (!opt.log.empty()) telemetry_log.open(opt.log, meta, log_options);
      if (!opt.lcm_url.empty()) live.start(meta, live_options);
    } catch (const std::exception& e) {
      return fail(e.what(), kExitUsage);
    }
  }
  eo.log = &telemetry_log;
  eo.live = &live;
  if (renderer.isOpen()) {
    eo.after_tick = [&](RunError& e) {
      if (renderer.capture(sim.model(), sim.data()) != sim::CaptureStatus::Failed) return true;
      e = {kExitFailed, renderer.lastError()};
      return false;
    };
  }
  if (!opt.quiet && !fault) {
    const double dt = scenario.timing.control_period_s;
    // dt by value: this block ends before the episode calls the progress line.
    eo.progress = [&, dt](long long done, long long) {
      std::fprintf(stderr, "%s: %s  t = %6.2f / %.2f s  state %s\n", opt.program.c_str(), scenario.name.c_str(), done * dt,
                   eo.run_s, softwalk::toString(loop.controller().state()));
    };
  }

  EpisodeResult r;
  if (!runEpisode(loop, scenario, eo, r, error)) return fail(error.message, error.exit_code);
  if (live.running()) {
    live.stop();
    if (!opt.quiet || live.dropped() > 0) {
      std::fprintf(stderr, "%s: live telemetry on %s: %lld ticks published, %lld dropped\n", opt.program.c_str(),
                   opt.lcm_url.c_str(), static_cast<long long>(live.queued()),
                   static_cast<long long>(live.dropped()));
    }
  }
  if (renderer.isOpen()) {
    const sim::RenderSummary rs = renderer.close();
    if (!opt.quiet) {
      std::fprintf(stderr,
                   "%s: %d frames in %s: %.2f s rendering (%.3f s per frame, of which "
                   "%.3f s PNG), GIF %.2f s %s\n",
                   opt.program.c_str(), rs.frames, opt.render_dir.c_str(), rs.render_wall_s,
                   rs.frames ? rs.render_wall_s / rs.frames : 0.0, rs.frames ? rs.png_wall_s / rs.frames : 0.0,
                   rs.gif_wall_s, rs.gif_path.empty() ? rs.message.c_str() : rs.gif_path.c_str());
    }
  }

  pushes.clear();
  summarizeEpisode(loop, scenario, opt.seed, r, summary);
  pushes.summarize(r.fell, r.fell_at_s, summary);
  plant_changes.summarize(summary);
  if (!opt.overrides.empty()) summary.setStrings("overrides", opt.overrides);
  ok = fault ? judgeFaultEpisode(loop, *backend, *fault, r, summary) : r.completed;
  if (!r.failure.empty()) summary.set("failure", r.failure);
  if (!opt.quiet) {
    const hal::SafetyStatus& safety = loop.filter().status();
    if (fault) {
      std::fprintf(stderr, "%s: fault %s on %s at %.2f s: %s, first event %s, safe state %s -> %s\n", opt.program.c_str(),
                   fault->kind.c_str(), fault->kind == "bus_off" ? fault->bus.c_str() : fault->joint.c_str(),
                   fault->at_s, ok ? "detected" : "NOT as documented",
                   safety.event_count ? hal::toString(safety.first_event.kind) : "none",
                   hal::toString(loop.filter().level()), ok ? "passed" : "FAILED");
    } else {
      std::fprintf(stderr, "%s: %s %s: %.2f s simulated in %.2f s (%.1fx real time)%s%s\n", opt.program.c_str(),
                   scenario.name.c_str(),
                   r.completed ? "completed" : r.interrupted_by != 0 ? "interrupted" : "FAILED", r.sim_s, r.wall_s,
                   r.wall_s > 0 ? r.sim_s / r.wall_s : 0.0, r.failure.empty() ? "" : ": ", r.failure.c_str());
    }
  }
  return -1;
}

}  // namespace

int runScenario(const sim::SimScenario& scenario, const SimRunOptions& opt, JsonSummary& summary, bool& ok) {
  const Fail fail = [&opt](const std::string& message, int code) {
    std::fprintf(stderr, "%s: %s\n", opt.program.c_str(), message.c_str());
    return code;
  };
  ok = false;
  const std::vector<sim::CanFaultConfig>& faults = scenario.can.faults;
  if (!faults.empty() && opt.hal != "can")
    return fail(opt.scenario_path + ": can.faults are injected by the CAN servo emulator: run with --hal can", kExitUsage);
  if (opt.fault >= 0 && opt.fault >= static_cast<int>(faults.size()))
    return fail("--fault " + std::to_string(opt.fault) + ": the scenario lists " + std::to_string(faults.size()) +
                    " faults",
                kExitUsage);
  for (const sim::CanFaultConfig& f : faults) {
    bool known = f.expect_event.empty();
    for (size_t k = 0; k < hal::kNumSafetyEventKinds; ++k)
      known |= f.expect_event == hal::toString(static_cast<hal::SafetyEventKind>(k));
    if (!known) return fail(opt.scenario_path + ": can.faults: expect_event \"" + f.expect_event +
                                "\" is not a safety event kind (docs/safety.md)", kExitUsage);
  }
  const bool campaign = !faults.empty() && opt.fault < 0;
  if (campaign && (!opt.log.empty() || !opt.render_dir.empty() || !opt.lcm_url.empty()))
    return fail("--log, --render and --lcm-url record one run: with can.faults pick the episode with --fault N",
                kExitUsage);

  if (faults.empty() || !campaign) {
    const sim::CanFaultConfig* fault = faults.empty() ? nullptr : &faults[static_cast<size_t>(opt.fault)];
    const int code = runOnce(scenario, opt, fault, summary, ok, fail);
    if (code >= 0) return code;
  } else {
    // One episode per fault: the same walk, that fault alone.
    std::string episodes = "[";
    int passed = 0;
    for (size_t k = 0; k < faults.size(); ++k) {
      JsonSummary ep;
      bool ep_ok = false;
      const int code = runOnce(scenario, opt, &faults[k], ep, ep_ok, fail);
      if (code >= 0) return code;
      passed += ep_ok ? 1 : 0;
      episodes += (k ? "," : "") + ep.toString();
      if (opt.stop_signal && *opt.stop_signal != 0) {  // the rest is not run
        summary.set("interrupted", true);
        summary.set("interrupted_by", signalName(*opt.stop_signal));
        break;
      }
      if (!opt.quiet)
        std::fprintf(stderr, "%s: %s: fault %zu / %zu done\n", opt.program.c_str(), scenario.name.c_str(), k + 1, faults.size());
    }
    ok = passed == static_cast<int>(faults.size());
    summary.set("scenario", scenario.name);
    summary.set("seed", static_cast<long long>(opt.seed));
    summary.set("hal", opt.hal);
    summary.set("faults", static_cast<long long>(faults.size()));
    summary.set("faults_passed", static_cast<long long>(passed));
    summary.set("completed", ok);
    summary.setJson("episodes", episodes + "]");
    if (!opt.quiet)
      std::fprintf(stderr, "%s: %s: %d of %zu faults detected and ended in their safe state\n", opt.program.c_str(),
                   scenario.name.c_str(), passed, faults.size());
  }
  return -1;
}

}  // namespace softwalk::run
