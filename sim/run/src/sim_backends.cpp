#include "softwalk/run/sim_backends.hpp"

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"
#include "softwalk/run/can_report.hpp"
#include "softwalk/sim/mujoco_scenario.hpp"
#include "softwalk/support_area.hpp"
#include "servo_emulator.hpp"

#include <lcm/lcm-cpp.hpp>

#include <poll.h>

#include <chrono>
#include <cstdio>
#include <utility>
#include <vector>

namespace softwalk::run {

using hal::HalStatus;
namespace can = hal::can;

namespace {

/// What every simulated backend shares: the scenario, the simulator, its truth and world.
class SimBase : public SimBackend {
 public:
  SimBase(const sim::SimScenario& scenario, uint64_t seed)
      : scenario_(scenario), sim_(hal::mujocoHalOptions(scenario, seed)) {}

  hal::MujocoHal& simulator() override { return sim_; }
  const hal::MujocoHal& simulator() const override { return sim_; }
  const char* lastError() const override { return error_.c_str(); }

  void summarizeWorld(JsonSummary& summary) const override {
    summary.set("terrain", sim::toString(scenario_.world.terrain));
    summary.set("soles", softwalk::toString(scenario_.soles.kind));
    if (scenario_.soles.kind == softwalk::SoleKind::Soft) {
      // The soles the simulator really has (per foot, from the pad layout).
      const auto& sole = sim_.world().sole_model[0];
      summary.setObject("sole_model", {{"vertical_N_per_m", sole.vertical_N_per_m},
                                       {"roll_Nm_per_rad", sole.roll_Nm_per_rad},
                                       {"pitch_Nm_per_rad", sole.pitch_Nm_per_rad},
                                       {"thickness_m", scenario_.soles.thickness_m}});
    }
    // How the simulated robot differs from the controller's description (scenario plant:).
    const sim::PlantOptions& plant = scenario_.world.plant;
    if (plant.perturbed()) {
      const sim::WorldModel& w = sim_.world();
      std::string json = "{\"mass_scale\": " + jsonNumber(plant.mass_scale) +
                         ", \"total_mass_kg\": " + jsonNumber(w.total_mass_kg);
      if (!plant.link_mass_scale.empty()) {
        json += ", \"link_mass_scale\": {";
        for (size_t i = 0; i < plant.link_mass_scale.size(); ++i)
          json += std::string(i ? ", " : "") + jsonString(plant.link_mass_scale[i].first) + ": " + jsonNumber(plant.link_mass_scale[i].second);
        json += "}";
      }
      if (!plant.com_offset_m.empty()) {
        json += ", \"com_offset_m\": {";
        for (size_t i = 0; i < plant.com_offset_m.size(); ++i) {
          const auto& o = plant.com_offset_m[i].second;
          json += std::string(i ? ", " : "") + jsonString(plant.com_offset_m[i].first) + ": [" +
                  jsonNumber(o[0]) + ", " + jsonNumber(o[1]) + ", " + jsonNumber(o[2]) + "]";
        }
        json += "}";
      }
      json += ", \"sole_stiffness_scale\": " + jsonNumber(plant.sole_stiffness_scale) +
              ", \"servo_stiffness_scale\": " + jsonNumber(plant.servo_stiffness_scale) +
              ", \"servo_damping_scale\": " + jsonNumber(plant.servo_damping_scale) +
              ", \"friction_scale\": " + jsonNumber(plant.friction_scale) + "}";
      summary.setJson("plant", json);
    }
    // What the physics cost: per physics step, the contacts, constraint rows and solver
    // iterations (deterministic), and the wall time (physics_wall_time_s, not).
    const hal::MujocoHal::PhysicsStats& p = sim_.physicsStats();
    const double steps = p.steps > 0 ? static_cast<double>(p.steps) : 1.0;
    const double solves = static_cast<double>(p.steps + p.forward_passes > 0 ? p.steps + p.forward_passes : 1);
    summary.setObject("physics", {{"steps", static_cast<double>(p.steps)},
                                  {"mean_contacts", static_cast<double>(p.contacts_sum) / steps},
                                  {"max_contacts", p.contacts_max},
                                  {"mean_sliding_contacts", static_cast<double>(p.sliding_sum) / steps},
                                  {"mean_constraint_rows", static_cast<double>(p.rows_sum) / steps},
                                  {"max_constraint_rows", p.rows_max},
                                  {"mean_solver_iterations", static_cast<double>(p.iterations_sum) / solves},
                                  {"max_solver_iterations", p.iterations_max}});
    summary.set("physics_wall_time_s", p.wall_s);
  }

 protected:
  /// The simulator comes up on its own (it is the robot, powered and standing), before the
  /// host HAL that talks to it: init, configure, placed on the ground; activated if asked.
  bool bringUpSimulator(const hal::HalDescription& desc, const Eigen::VectorXd& q0,
                        const Eigen::Isometry3d& base, bool activate, RunError& error) {
    if (sim_.init(desc) != HalStatus::Ok || sim_.configure() != HalStatus::Ok) {
      error = {kExitUsage, std::string("simulator: ") + sim_.lastError()};
      return false;
    }
    if (sim_.setInitialStateOnGround(base, q0) != HalStatus::Ok ||
        (activate && sim_.activate() != HalStatus::Ok)) {
      error = {kExitFailed, std::string("simulator: ") + sim_.lastError()};
      return false;
    }
    return true;
  }

  const sim::SimScenario& scenario_;
  hal::MujocoHal sim_;
  std::string error_;
};

/// The controller talks to the simulator's HAL directly.
class MujocoBackend final : public SimBase {
 public:
  using SimBase::SimBase;
  const char* kind() const override { return "mujoco"; }
  hal::RobotHal& hal() override { return sim_; }

  bool prepare(const hal::HalDescription&, const Eigen::VectorXd& q0, const Eigen::Isometry3d& base,
               RunError&) override {
    q0_ = q0;
    base_ = base;
    return true;
  }
  bool afterConfigure(RunError& error) override {
    // Feet centred on the origin, the lower foot's contact points (pads or sole) on the
    // terrain under them.
    if (sim_.setInitialStateOnGround(base_, q0_) != HalStatus::Ok) {
      error = {kExitFailed, std::string("HAL initial state: ") + sim_.lastError()};
      return false;
    }
    return true;
  }

 private:
  Eigen::VectorXd q0_;
  Eigen::Isometry3d base_ = Eigen::Isometry3d::Identity();
};

/// The SocketCAN HAL over socketpairs to the servo emulator in front of the simulator.
class CanBackend final : public SimBase {
 public:
  CanBackend(const sim::SimScenario& scenario, uint64_t seed, const KinematicModel& model,
             const sim::CanFaultConfig* fault)
      : SimBase(scenario, seed), seed_(seed), model_(model), fault_(fault) {}

  const char* kind() const override { return "can"; }
  hal::RobotHal& hal() override { return *can_hal_; }
  const sim::ServoEmulator* emulator() const override { return emulator_.get(); }

  bool prepare(const hal::HalDescription& desc, const Eigen::VectorXd& q0, const Eigen::Isometry3d& base,
               RunError& error) override {
    can::BusMap map;
    try {
      map = can::loadBusMap(scenario_.can.bus_map_path);
    } catch (const ConfigError& e) {
      error = {kExitUsage, e.what()};
      return false;
    }
    // The emulated servos boot Off and wait for the host.
    if (!bringUpSimulator(desc, q0, base, true, error)) return false;
    sim::ServoEmulatorOptions eo;
    eo.map = map;
    eo.robot = scenario_.robot;
    if (fault_) eo.faults = {*fault_};
    eo.noise = scenario_.can.noise;
    eo.seed = seed_;
    emulator_ = std::make_unique<sim::ServoEmulator>(sim_, eo);
    std::vector<can::FrameLink> host_ends(map.buses.size()), device_ends(map.buses.size());
    std::string why;
    for (size_t b = 0; b < map.buses.size(); ++b) {
      if (!can::makeFramePair(host_ends[b], device_ends[b], map.buses[b].name, why)) {
        error = {kExitFailed, why};
        return false;
      }
    }
    if (!emulator_->start(desc, std::move(device_ends), why)) {
      error = {kExitUsage, why};
      return false;
    }
    can::CanHalOptions co;
    co.map = map;
    co.servos = can::servoSettings(model_, scenario_.robot);
    co.clock = &sim_.clock();
    sim::ServoEmulator* emu = emulator_.get();
    co.wait_hook = [emu] { emu->service(); };
    can_hal_ = std::make_unique<can::CanHal>(co);
    can_hal_->useLinks(std::move(host_ends));
    return true;
  }

  bool afterWrite() noexcept override {
    if (emulator_->tick()) return true;
    error_ = std::string("simulator: ") + sim_.lastError();
    return false;
  }
  void afterDeactivate() override { emulator_->tick(); }

  void summarize(JsonSummary& summary) const override { summarizeCan(*can_hal_, summary); }
  bool canStatus(const hal::RobotState& state, int64_t tick, int64_t stamp_ns,
                 softwalk_lcm::can_status_t& out) const override {
    fillCanStatus(*can_hal_, state, tick, stamp_ns, out);
    return true;
  }

 private:
  uint64_t seed_;
  const KinematicModel& model_;
  const sim::CanFaultConfig* fault_;
  std::unique_ptr<sim::ServoEmulator> emulator_;
  std::unique_ptr<can::CanHal> can_hal_;
};

/// The LCM HAL to the simulator as the bridge process's hardware, in this process: one memq
/// instance shared by the host HAL and the bridge, pumped in lockstep.
class LcmBackend final : public SimBase {
 public:
  using SimBase::SimBase;
  const char* kind() const override { return "lcm"; }
  hal::RobotHal& hal() override { return *lcm_hal_; }

  bool prepare(const hal::HalDescription& desc, const Eigen::VectorXd& q0, const Eigen::Isometry3d& base,
               RunError& error) override {
    if (!bringUpSimulator(desc, q0, base, false, error)) return false;
    lcm_bus_ = std::make_unique<lcm::LCM>("memq://");
    if (!lcm_bus_->good()) {
      error = {kExitFailed, "cannot open LCM memq://"};
      return false;
    }
    hal::LcmBridgeOptions bo;
    bo.lcm = lcm_bus_.get();
    bridge_ = std::make_unique<hal::LcmBridge>(sim_, desc, bo);
    if (bridge_->open() != HalStatus::Ok) {
      error = {kExitFailed, std::string("LCM bridge: ") + bridge_->lastError()};
      return false;
    }
    hal::LcmHalOptions lo;
    lo.lcm = lcm_bus_.get();
    lo.clock = &sim_.clock();
    hal::LcmBridge* b = bridge_.get();
    lo.wait_hook = [b] { b->service(); };
    lcm_hal_ = std::make_unique<hal::LcmHal>(lo);
    return true;
  }

  bool afterWrite() noexcept override {
    if (bridge_->service() >= 0) return true;
    error_ = std::string("LCM bridge: ") + bridge_->lastError();
    return false;
  }

  void summarize(JsonSummary& summary) const override {
    const hal::LcmHalCounters& c = lcm_hal_->counters();
    summary.setObject("lcm_host", {{"states_accepted", static_cast<double>(c.states_accepted)},
                                   {"states_rejected", static_cast<double>(c.rejected())},
                                   {"late", static_cast<double>(c.late_states)},
                                   {"stale_reads", static_cast<double>(c.stale_reads)}});
    const hal::LcmBridgeCounters& b = bridge_->counters();
    summary.setObject("lcm_bridge", {{"commands_applied", static_cast<double>(b.commands_applied)},
                                     {"commands_rejected", static_cast<double>(b.rejected())},
                                     {"watchdog_trips", static_cast<double>(b.watchdog_trips)}});
  }

 private:
  // Destroyed in reverse: the HAL and the bridge before the LCM instance they use.
  std::unique_ptr<lcm::LCM> lcm_bus_;
  std::unique_ptr<hal::LcmBridge> bridge_;
  std::unique_ptr<hal::LcmHal> lcm_hal_;
};

}  // namespace

bool judgeFaultEpisode(const ControlLoop& loop, const SimBackend& backend, const sim::CanFaultConfig& fault,
                       const EpisodeResult& r, JsonSummary& summary) {
  const hal::SafetyStatus& safety = loop.filter().status();
  const auto& inj = backend.emulator()->injected().front();
  const double at_s = 1e-9 * static_cast<double>(inj.start_ns);
  long long expected_count = 0;
  for (size_t k = 0; k < hal::kNumSafetyEventKinds; ++k)
    if (fault.expect_event == hal::toString(static_cast<hal::SafetyEventKind>(k)))
      expected_count = safety.event_counts[k];
  const bool detected = inj.started && safety.event_count > 0 && safety.first_event.stamp_ns >= inj.start_ns &&
                        (fault.expect_event.empty() || expected_count > 0);
  const bool state_ok = fault.expect_safe_state.empty() ||
                        fault.expect_safe_state == hal::toString(loop.filter().level());
  const bool ok = detected && state_ok && !r.non_finite && !r.hal_failed;
  summary.set("fault_kind", fault.kind);
  summary.set("fault_target", fault.kind == "bus_off" ? fault.bus : fault.joint);
  if (!fault.direction.empty() && fault.kind != "stuck" && fault.kind != "servo_fault" && fault.kind != "bus_off")
    summary.set("fault_direction", fault.direction);
  summary.set("fault_injected", inj.started);
  summary.set("fault_injected_t_s", at_s);
  summary.set("fault_frames_affected", static_cast<long long>(inj.frames_affected));
  summary.set("detected", detected);
  if (detected) {
    summary.set("detection_latency_s", 1e-9 * static_cast<double>(safety.first_event.stamp_ns - inj.start_ns));
  }
  summary.set("expected_event", fault.expect_event);
  summary.set("expected_event_count", expected_count);
  summary.set("expected_safe_state", fault.expect_safe_state);
  summary.set("non_finite", r.non_finite);
  if (r.fell) summary.set("fell_t_s", r.fell_at_s);
  summary.set("passed", ok);
  return ok;
}

int runSimulatorBridge(const sim::SimScenario& scenario, const BridgeOptions& opt) {
  auto fail = [&opt](const std::string& message, int code) {
    std::fprintf(stderr, "%s: %s\n", opt.program.c_str(), message.c_str());
    return code;
  };
  using hal::LifecycleState;
  if (!scenario.pushes.empty())
    return fail(scenario.path + ": disturbances.pushes are applied by softwalk-sim's own episode (their walk "
                "triggers read its controller): not with --bridge",
                kExitUsage);
  if (!scenario.world.plant.servo_changes.empty())
    return fail(scenario.path + ": plant.servo_changes are applied by softwalk-sim's own episode: not with --bridge",
                kExitUsage);
  std::unique_ptr<KinematicModel> model;
  Controller posture;  // only for the half-sitting posture of the start
  try {
    model = std::make_unique<KinematicModel>(
        KinematicModel::fromRobot(scenario.robot));
    posture.init(*model, scenario.robot, scenario.controller);
  } catch (const std::exception& e) {
    return fail(scenario.robot.urdf_path + ": " + e.what(), kExitUsage);
  }
  hal::MujocoHal sim_hal(hal::mujocoHalOptions(scenario, opt.seed));
  const hal::HalDescription desc = halDescription(*model, scenario);
  const Eigen::VectorXd q0 = posture.halfSitting();
  if (sim_hal.init(desc) != HalStatus::Ok || sim_hal.configure() != HalStatus::Ok)
    return fail(std::string("simulator: ") + sim_hal.lastError(), kExitUsage);
  if (sim_hal.setInitialStateOnGround(baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok)
    return fail(std::string("simulator: ") + sim_hal.lastError(), kExitFailed);
  hal::LcmBridgeOptions bo;
  bo.lcm_url = opt.url;
  bo.repeat_last_command = true;
  bo.command_queue = 1;
  bo.watchdog_periods = opt.watchdog_periods;
  hal::LcmBridge bridge(sim_hal, desc, bo);
  if (bridge.open() != HalStatus::Ok) return fail(std::string("LCM bridge: ") + bridge.lastError(), kExitUsage);
  if (bridge.fileno() < 0)
    return fail("LCM bridge: not connected at " + opt.url + " (for tcpq, start the relay first)", kExitFailed);
  if (!opt.quiet)
    std::fprintf(stderr, "%s: %s: simulator serving as LCM bridge on %s\n", opt.program.c_str(), scenario.name.c_str(),
                 opt.url.c_str());

  using Steady = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(std::llround(desc.control_period_s * 1e9));
  auto deadline = Steady::now() + period;
  auto last_command = Steady::now();
  const double idle_s = 30.0;
  bool was_active = false;
  int after_done = 0;
  bool robot_fell = false;
  double max_tilt = 0.0;
  uint64_t applied_before = 0;
  hal::SimGroundTruth truth;
  constexpr int kMaxCatchUp = 10;
  while (true) {
    // One service() per period at absolute deadlines: each is one period of the robot's
    // time (and of the bridge watchdog's).
    // Wake when a message comes, take it in (receive(): queued, not applied), sleep on;
    // apply at the period's deadline (service()). Leaving the descriptor unread until the
    // deadline lost most commands over tcpq, and polling it unread would spin.
    const auto left = deadline - Steady::now();
    if (left > Steady::duration::zero()) {
      pollfd p{bridge.fileno(), POLLIN, 0};
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
      if (::poll(&p, 1, static_cast<int>(ms)) > 0 && bridge.receive() < 0)
        return fail(std::string("LCM bridge: ") + bridge.lastError(), kExitFailed);
      if (Steady::now() < deadline) continue;
    }
    int periods = 0;
    while (Steady::now() >= deadline && periods < kMaxCatchUp) {
      if (bridge.service() < 0) return fail(std::string("LCM bridge: ") + bridge.lastError(), kExitFailed);
      deadline += period;
      ++periods;
    }
    if (Steady::now() >= deadline) deadline = Steady::now() + period;  // too far behind: drop the rest
    const auto now = Steady::now();
    if (bridge.counters().commands_applied != applied_before) {
      applied_before = bridge.counters().commands_applied;
      last_command = now;
    }
    if (sim_hal.lifecycleState() == LifecycleState::Active) {
      was_active = true;
      sim_hal.groundTruth(truth);
      double tilt = 0.0;
      if (run::fell(truth, scenario.fall, &tilt)) robot_fell = true;
      max_tilt = std::max(max_tilt, tilt);
    }
    if (was_active && sim_hal.lifecycleState() != LifecycleState::Active && ++after_done > 40) break;
    if (std::chrono::duration<double>(now - last_command).count() > idle_s) {
      if (!opt.quiet) std::fprintf(stderr, "%s: bridge: no command for %.0f s, stopping\n", opt.program.c_str(), idle_s);
      break;
    }
  }
  sim_hal.groundTruth(truth);
  const hal::LcmBridgeCounters& c = bridge.counters();
  JsonSummary summary;
  summary.set("scenario", scenario.name);
  summary.set("seed", static_cast<long long>(opt.seed));
  summary.set("hal", "lcm-bridge");
  summary.set("host_came_and_went", was_active);
  summary.set("fell", robot_fell);
  summary.set("sim_time_s", 1e-9 * static_cast<double>(truth.stamp_ns));
  summary.set("max_tilt_deg", max_tilt);
  summary.set("com_height_m", truth.com_pos_world.z());
  summary.setObject("lcm_bridge", {{"commands_applied", static_cast<double>(c.commands_applied)},
                                   {"commands_held", static_cast<double>(c.commands_held)},
                                   {"commands_repeated", static_cast<double>(c.commands_repeated)},
                                   {"commands_rejected", static_cast<double>(c.rejected())},
                                   {"states_published", static_cast<double>(c.states_published)},
                                   {"watchdog_trips", static_cast<double>(c.watchdog_trips)}});
  if (!opt.summary_path.empty()) {
    std::string error;
    if (!summary.write(opt.summary_path, error)) return fail(error, kExitFailed);
  }
  if (!opt.quiet)
    std::fprintf(stderr, "%s: bridge: %llu commands applied, %.2f s simulated, %s\n", opt.program.c_str(),
                 static_cast<unsigned long long>(c.commands_applied), 1e-9 * static_cast<double>(truth.stamp_ns),
                 robot_fell ? "the robot FELL" : "the robot stayed up");
  return was_active && !robot_fell ? kExitCompleted : kExitFailed;
}

std::unique_ptr<SimBackend> makeSimBackend(const std::string& kind, const sim::SimScenario& scenario,
                                           uint64_t seed, const KinematicModel& model,
                                           const sim::CanFaultConfig* fault) {
  if (kind == "can") return std::make_unique<CanBackend>(scenario, seed, model, fault);
  if (kind == "lcm") return std::make_unique<LcmBackend>(scenario, seed);
  return std::make_unique<MujocoBackend>(scenario, seed);
}

}  // namespace softwalk::run
