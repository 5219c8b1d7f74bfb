// softwalk-sim: runs a scenario with the controller in the loop, in lockstep, and writes a
// summary. The controller reaches the simulated robot through the safety filter and one of
// the HALs: the MuJoCo HAL directly, the CAN HAL over socketpairs to the servo emulator
// (--hal can), or the LCM HAL to the simulator as its bridge (--hal lcm). A scenario with
// can.faults runs one episode per fault and judges each.
//
// Exit codes: 0 the scenario completed, 1 the run failed (the robot fell or the HAL
// failed), 2 usage or configuration error.
#include "renderer.hpp"
#include "summary.hpp"
#include "telemetry_log.hpp"
#include "telemetry_publisher.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/geometry2d.hpp"
#include "servo_emulator.hpp"
#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/hal/mujoco_scenario.hpp"
#include "softwalk/hal/safety_filter.hpp"
#include "softwalk/kinematics.hpp"

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include <poll.h>


#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

using softwalk::hal::HalStatus;

constexpr int kExitCompleted = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

/// The configuration data: beside an installed binary (<prefix>/share/softwalk/config),
/// else the source tree it was built from.
std::string defaultConfigDir() {
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    exe[n] = '\0';
    std::string dir(exe);
    dir = dir.substr(0, dir.find_last_of('/'));
    const std::string installed = dir + "/../share/softwalk/config";
    if (std::ifstream(installed + "/scenarios/standing.yaml")) return installed;
  }
  return SOFTWALK_DEFAULT_CONFIG_DIR;
}

struct Options {
  std::string scenario = defaultConfigDir() + "/scenarios/standing.yaml";
  unsigned long long seed = 0;
  std::string summary;
  bool quiet = false;
  bool open_loop = false;
  std::string log;
  bool log_timing = false;
  std::string lcm_url;
  std::string render_dir;
  double render_fps = 10.0;
  std::string hal = "mujoco";
  int fault = -1;
  std::string bridge_url;
  int bridge_watchdog_periods = 10;
};

std::string fileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

double tiltDeg(const Eigen::Matrix3d& R_world_base) {
  // Angle between the base z axis and the world vertical.
  const double c = std::clamp(R_world_base(2, 2), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

/// Whether the ZMP lies in the support area of the feet the reference has on the ground.
bool zmpInSupport(const softwalk::ControllerTelemetry& tel, const softwalk::EstimatorOutput& est,
                  const softwalk::SoleGeometry& sole) {
  namespace g2 = softwalk::geometry2d;
  g2::ConvexPolygon support;
  for (softwalk::Side s : softwalk::kSides) {
    if (!softwalk::inContact(tel.reference.phase, s)) continue;
    const Eigen::Isometry3d& X = est[s].sole_pose_world;
    const double yaw = std::atan2(X.linear()(1, 0), X.linear()(0, 0));
    const auto rect = g2::makeRectangle(X.translation().head<2>(), yaw, sole.half_length_m, sole.half_width_m);
    support = support.empty() ? rect : g2::convexHull(support, rect);
  }
  return g2::contains(support, est.zmp_world.head<2>(), 1e-3);
}

/// Running statistics of the walk for the summary.
struct WalkMetrics {
  double com_error_sq_sum = 0.0;
  double zmp_error_sq_sum = 0.0;
  long long samples = 0;
  long long zmp_outside_ticks = 0;

  double comRms() const { return samples ? std::sqrt(com_error_sq_sum / samples) : 0.0; }
  double zmpRms() const { return samples ? std::sqrt(zmp_error_sq_sum / samples) : 0.0; }
};

int fail(const std::string& message, int code) {
  std::cerr << "softwalk-sim: " << message << "\n";
  return code;
}

/// How a run talks to the simulated robot.
enum class HalKind { Mujoco, Can, Lcm };

HalKind halKindOf(const std::string& s) {
  if (s == "can") return HalKind::Can;
  if (s == "lcm") return HalKind::Lcm;
  return HalKind::Mujoco;
}

/// The CAN HAL's counters as a telemetry message (fixed arrays, no allocation).
void fillCanStatus(const softwalk::hal::can::CanHal& can, const softwalk::hal::RobotState& state,
                   int64_t tick, int64_t stamp_ns, softwalk_lcm::can_status_t& m) {
  m.utime = stamp_ns / 1000;
  m.tick = tick;
  const auto& buses = can.busCounters();
  const auto& joints = can.jointCounters();
  m.num_buses = static_cast<int32_t>(std::min<size_t>(buses.size(), softwalk_lcm::can_status_t::MAX_BUSES));
  m.num_joints = static_cast<int32_t>(std::min<size_t>(state.joint_status.size(), softwalk_lcm::can_status_t::MAX_JOINTS));
  for (int b = 0; b < m.num_buses; ++b) {
    const auto& c = buses[static_cast<size_t>(b)];
    m.tx_frames[b] = c.tx_frames;
    m.tx_dropped[b] = c.tx_dropped;
    m.tx_failed[b] = c.tx_failed;
    m.rx_frames[b] = c.rx_frames;
    m.rx_unknown[b] = c.rx_unknown;
    m.rx_failed[b] = c.rx_failed;
    m.error_frames[b] = c.error_frames;
    m.bus_off_events[b] = c.bus_off_events;
    m.restarts[b] = c.restarts;
    m.bus_off[b] = c.bus_off;
  }
  for (int j = 0; j < m.num_joints; ++j) {
    const auto& c = joints[static_cast<size_t>(j)];
    m.joint_status[j] = static_cast<int8_t>(state.joint_status[static_cast<size_t>(j)]);
    m.servo_state[j] = static_cast<int8_t>(c.servo_state);
    m.fault_bits[j] = c.fault_bits;
    m.fault_code[j] = c.fault_code;
    m.motor_temperature_C[j] = static_cast<int16_t>(c.motor_temperature_C);
    m.supply_voltage_V[j] = static_cast<float>(c.supply_voltage_V);
    m.feedback_frames[j] = static_cast<int32_t>(c.feedback_frames);
    m.bad_crc[j] = static_cast<int32_t>(c.bad_crc);
    m.bad_length[j] = static_cast<int32_t>(c.bad_length);
    m.bad_id[j] = static_cast<int32_t>(c.bad_id);
    m.bad_field[j] = static_cast<int32_t>(c.bad_field);
    m.duplicates[j] = static_cast<int32_t>(c.duplicates);
    m.late[j] = static_cast<int32_t>(c.late);
    m.slow_gaps[j] = static_cast<int32_t>(c.slow_gaps);
    m.stale_events[j] = static_cast<int32_t>(c.stale_events);
    m.saturated_commands[j] = static_cast<int32_t>(c.saturated_commands);
  }
}

bool stateFinite(const softwalk::hal::RobotState& st) {
  for (Eigen::Index i = 0; i < st.joint_position.size(); ++i)
    if (st.joint_valid[i] && (!std::isfinite(st.joint_position[i]) || !std::isfinite(st.joint_velocity[i])))
      return false;
  return true;
}

bool commandFinite(const softwalk::hal::JointCommand& c) {
  return c.position.allFinite() && c.velocity_ff.allFinite() && c.torque_ff.allFinite();
}

/// Runs the scenario once, with `fault` injected (CAN only) or as is. Fills `summary`;
/// `ok` is completion (no fault) or the fault's expectations met. Returns -1, or the exit
/// code of a usage/configuration error it already reported.
int runEpisode(const softwalk::Scenario& scenario, const Options& opt,
               const softwalk::CanFaultConfig* fault, softwalk::sim::JsonSummary& summary, bool& ok) {
  namespace can = softwalk::hal::can;
  ok = false;
  const HalKind hal_kind = halKindOf(opt.hal);

  // The controller's model and the simulated robot come from the same URDF.
  std::unique_ptr<softwalk::KinematicModel> model;
  softwalk::Controller controller;
  try {
    model = std::make_unique<softwalk::KinematicModel>(
        softwalk::KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link));
    softwalk::ControllerConfig cc = scenario.controller;
    if (opt.open_loop) cc.stabilizer_enabled = false;
    controller.init(*model, scenario.robot, cc);
  } catch (const std::exception& e) {
    return fail(scenario.robot.urdf_path + ": " + e.what(), kExitUsage);
  }

  softwalk::hal::MujocoHal sim_hal(softwalk::hal::mujocoHalOptions(scenario, opt.seed));

  const softwalk::hal::HalDescription desc = softwalk::hal::halDescription(*model, scenario);
  const Eigen::VectorXd q0 = controller.halfSitting();

  // The backend the controller talks to: the simulator itself, or the CAN HAL over
  // socketpairs to the servo emulator in front of the simulator.
  std::unique_ptr<can::CanHal> can_hal;
  std::unique_ptr<softwalk::sim::ServoEmulator> emulator;
  std::unique_ptr<lcm::LCM> lcm_bus;  // before the bridge and the HAL that use it
  std::unique_ptr<softwalk::hal::LcmBridge> bridge;
  std::unique_ptr<softwalk::hal::LcmHal> lcm_hal;
  softwalk::hal::RobotHal* backend = &sim_hal;
  if (hal_kind == HalKind::Can) {
    can::BusMap map;
    try {
      map = can::loadBusMap(scenario.can.bus_map_path);
    } catch (const softwalk::ConfigError& e) {
      return fail(e.what(), kExitUsage);
    }
    // The simulator comes up on its own (it is the robot, powered and standing); the
    // emulated servos boot Off and wait for the host.
    if (sim_hal.init(desc) != HalStatus::Ok || sim_hal.configure() != HalStatus::Ok)
      return fail(std::string("simulator: ") + sim_hal.lastError(), kExitUsage);
    if (sim_hal.setInitialStateOnGround(softwalk::hal::baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok ||
        sim_hal.activate() != HalStatus::Ok)
      return fail(std::string("simulator: ") + sim_hal.lastError(), kExitFailed);
    softwalk::sim::ServoEmulatorOptions eo;
    eo.map = map;
    eo.robot = scenario.robot;
    if (fault) eo.faults = {*fault};
    eo.noise = scenario.can.noise;
    eo.seed = opt.seed;
    emulator = std::make_unique<softwalk::sim::ServoEmulator>(sim_hal, eo);
    std::vector<can::FrameLink> host_ends(map.buses.size()), device_ends(map.buses.size());
    std::string error;
    for (size_t b = 0; b < map.buses.size(); ++b)
      if (!can::makeFramePair(host_ends[b], device_ends[b], map.buses[b].name, error)) return fail(error, kExitFailed);
    if (!emulator->start(desc, std::move(device_ends), error)) return fail(error, kExitUsage);
    can::CanHalOptions co;
    co.map = map;
    co.servos = can::servoSettings(*model, scenario.robot);
    co.clock = &sim_hal.clock();
    softwalk::sim::ServoEmulator* emu = emulator.get();
    co.wait_hook = [emu] { emu->service(); };
    can_hal = std::make_unique<can::CanHal>(co);
    can_hal->useLinks(std::move(host_ends));
    backend = can_hal.get();
  } else if (hal_kind == HalKind::Lcm) {
    // The simulator as the bridge process's hardware, in this process: one memq instance
    // shared by the host HAL and the bridge, pumped in lockstep (hal/lcm/README.md).
    if (sim_hal.init(desc) != HalStatus::Ok || sim_hal.configure() != HalStatus::Ok)
      return fail(std::string("simulator: ") + sim_hal.lastError(), kExitUsage);
    if (sim_hal.setInitialStateOnGround(softwalk::hal::baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok)
      return fail(std::string("simulator: ") + sim_hal.lastError(), kExitFailed);
    lcm_bus = std::make_unique<lcm::LCM>("memq://");
    if (!lcm_bus->good()) return fail("cannot open LCM memq://", kExitFailed);
    softwalk::hal::LcmBridgeOptions bo;
    bo.lcm = lcm_bus.get();
    bridge = std::make_unique<softwalk::hal::LcmBridge>(sim_hal, desc, bo);
    if (bridge->open() != HalStatus::Ok) return fail(std::string("LCM bridge: ") + bridge->lastError(), kExitFailed);
    softwalk::hal::LcmHalOptions lo;
    lo.lcm = lcm_bus.get();
    lo.clock = &sim_hal.clock();
    softwalk::hal::LcmBridge* b = bridge.get();
    lo.wait_hook = [b] { b->service(); };
    lcm_hal = std::make_unique<softwalk::hal::LcmHal>(lo);
    backend = lcm_hal.get();
  }

  // The controller talks to every backend through the same safety filter as to the robot.
  std::unique_ptr<softwalk::hal::SafetyFilter> filter;
  try {
    filter = std::make_unique<softwalk::hal::SafetyFilter>(
        *backend, softwalk::hal::SafetyLimits::fromJointLimits(model->jointLower(), model->jointUpper(),
                                                    model->jointVelocityLimit(), model->jointEffortLimit(),
                                                    softwalk::hal::SafetyFilterConfig{}));
  } catch (const std::exception& e) {
    return fail(std::string("safety limits: ") + e.what(), kExitUsage);
  }
  softwalk::hal::RobotHal& hal = *filter;

  if (hal.init(desc) != HalStatus::Ok) return fail(std::string("HAL init: ") + hal.lastError(), kExitUsage);
  if (hal.configure() != HalStatus::Ok) return fail(std::string("HAL configure: ") + hal.lastError(), kExitUsage);
  if (hal_kind == HalKind::Mujoco &&
      sim_hal.setInitialStateOnGround(softwalk::hal::baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok) {
    // Feet centred on the origin, the lower foot's contact points (pads or sole) on the
    // terrain under them.
    return fail(std::string("HAL initial state: ") + sim_hal.lastError(), kExitFailed);
  }
  if (hal.activate() != HalStatus::Ok) return fail(std::string("HAL activate: ") + hal.lastError(), kExitFailed);

  // After configure(): the render context uploads the gravel's final height field.
  softwalk::sim::Renderer renderer;
  if (!opt.render_dir.empty()) {
    softwalk::sim::RenderOptions render_options;
    render_options.out_dir = opt.render_dir;
    render_options.fps = opt.render_fps;
    try {
      renderer.open(sim_hal.model(), render_options);
    } catch (const std::exception& e) {
      return fail(e.what(), kExitUsage);
    }
  }

  softwalk::hal::RobotState state;
  state.resize(model->numJoints(), 2);
  softwalk::hal::JointCommand command, applied;
  command.resize(model->numJoints());
  applied.resize(model->numJoints());

  const double dt = scenario.timing.control_period_s;
  double run_s = scenario.duration_s;
  if (fault) run_s = std::min(run_s, fault->at_s + scenario.can.episode_after_s);
  const long long num_ticks = std::llround(run_s / dt);
  const long long progress_every = std::max(1LL, num_ticks / 10);
  std::vector<double> tick_us;
  tick_us.reserve(static_cast<size_t>(num_ticks));

  softwalk::hal::SimGroundTruth truth;
  sim_hal.groundTruth(truth);
  const Eigen::Vector3d com_start = truth.com_pos_world;
  WalkMetrics metrics;

  softwalk::sim::TelemetryLog telemetry_log;
  softwalk::sim::TelemetryPublisher live;
  softwalk_lcm::can_status_t can_status{};
  if (!opt.log.empty() || !opt.lcm_url.empty()) {
    softwalk::sim::TelemetryLogMetadata meta;
    meta.softwalk_version = SOFTWALK_VERSION;
    meta.git_hash = SOFTWALK_GIT_HASH;
    meta.scenario_name = scenario.name;
    meta.config_text = "# " + opt.scenario + "\n" + fileText(opt.scenario) + "\n# robot\n" +
                       fileText(scenario.robot_path) + (opt.open_loop ? "\n# --open-loop\n" : "") +
                       "\n# --hal " + opt.hal + (fault ? "\n# --fault " + std::to_string(opt.fault) : "") + "\n";
    meta.seed = static_cast<int64_t>(opt.seed);
    meta.control_period_s = scenario.timing.control_period_s;
    meta.sole = scenario.robot.sole;
    meta.joint_names = model->jointNames();
    meta.start_stamp_ns = truth.stamp_ns;
    softwalk::sim::TelemetryLogOptions log_options;
    log_options.record_tick_duration = opt.log_timing;
    softwalk::sim::TelemetryPublisherOptions live_options;
    live_options.lcm_url = opt.lcm_url;
    try {
      if (!opt.log.empty()) telemetry_log.open(opt.log, meta, log_options);
      if (!opt.lcm_url.empty()) live.start(meta, live_options);
    } catch (const std::exception& e) {
      return fail(e.what(), kExitUsage);
    }
  }
  bool fell = false;
  double fell_at_s = -1.0;
  bool hal_failed = false;
  bool non_finite = false;
  std::string failure;
  double max_tilt = 0.0;
  long long ticks_done = 0;
  const auto wall_start = std::chrono::steady_clock::now();
  for (long long k = 0; k < num_ticks; ++k) {
    if (hal.read(state) != HalStatus::Ok) {
      hal_failed = true;
      failure = std::string("HAL read: ") + hal.lastError();
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    controller.update(state, command);
    const auto t1 = std::chrono::steady_clock::now();
    tick_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    const HalStatus w = hal.write(command, applied);
    if (w == HalStatus::Error) {
      hal_failed = true;
      failure = std::string("HAL write: ") + hal.lastError();
      break;
    }
    if (emulator && !emulator->tick()) {
      hal_failed = true;
      failure = std::string("simulator: ") + sim_hal.lastError();
      break;
    }
    if (bridge && bridge->service() < 0) {
      hal_failed = true;
      failure = std::string("LCM bridge: ") + bridge->lastError();
      break;
    }
    ++ticks_done;
    if (!stateFinite(state) || !commandFinite(filter->appliedCommand())) non_finite = true;
    if (renderer.isOpen() &&
        renderer.capture(sim_hal.model(), sim_hal.data()) == softwalk::sim::CaptureStatus::Failed) {
      return fail(renderer.lastError(), kExitFailed);
    }

    sim_hal.groundTruth(truth);
    const softwalk::ControllerTelemetry& tel = controller.telemetry();
    if (telemetry_log.isOpen() &&
        !telemetry_log.record(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(),
                              truth, tick_us.back())) {
      return fail(telemetry_log.lastError(), kExitFailed);
    }
    if (live.running()) {
      live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth,
                tick_us.back());
    }
    if (can_hal && telemetry_log.isOpen() && tel.tick % softwalk::sim::kCanStatusEveryTicks == 0) {
      fillCanStatus(*can_hal, state, tel.tick, state.stamp_ns, can_status);
      if (!telemetry_log.recordCanStatus(state.stamp_ns, can_status)) return fail(telemetry_log.lastError(), kExitFailed);
    }
    if (tel.state == softwalk::ControllerState::Walking) {
      // Measured = the simulator's true COM (what the robot did, not what the estimator
      // thinks it did); the ZMP is the one measured by the F/T sensors.
      metrics.com_error_sq_sum +=
          (truth.com_pos_world.head<2>() - tel.reference.com_pos_world.head<2>()).squaredNorm();
      metrics.zmp_error_sq_sum +=
          (controller.estimate().zmp_world.head<2>() - tel.reference.zmp_world).squaredNorm();
      ++metrics.samples;
      if (!zmpInSupport(tel, controller.estimate(), scenario.robot.sole)) ++metrics.zmp_outside_ticks;
    }
    const double tilt = tiltDeg(truth.base_pose_world.linear());
    max_tilt = std::max(max_tilt, tilt);
    if (!fell && (tilt > scenario.fall.max_tilt_deg || truth.com_pos_world.z() < scenario.fall.min_com_height_m)) {
      fell = true;
      fell_at_s = 1e-9 * static_cast<double>(truth.stamp_ns);
      failure = "the robot fell at t = " + std::to_string(fell_at_s) + " s";
      // A fault episode goes on: what matters is the safe state and that nothing breaks.
      if (!fault) break;
    }
    if (!opt.quiet && !fault && (k + 1) % progress_every == 0) {
      std::fprintf(stderr, "softwalk-sim: %s  t = %6.2f / %.2f s  state %s\n", scenario.name.c_str(),
                   (k + 1) * dt, run_s, softwalk::toString(controller.state()));
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  hal.deactivate();
  if (emulator) emulator->tick();  // the e-stop reaches the servos
  if (live.running()) {
    live.stop();
    if (!opt.quiet || live.dropped() > 0) {
      std::fprintf(stderr, "softwalk-sim: live telemetry on %s: %lld ticks published, %lld dropped\n",
                   opt.lcm_url.c_str(), static_cast<long long>(live.queued()),
                   static_cast<long long>(live.dropped()));
    }
  }
  if (renderer.isOpen()) {
    const softwalk::sim::RenderSummary r = renderer.close();
    if (!opt.quiet) {
      std::fprintf(stderr,
                   "softwalk-sim: %d frames in %s: %.2f s rendering (%.3f s per frame, of which "
                   "%.3f s PNG), GIF %.2f s %s\n",
                   r.frames, opt.render_dir.c_str(), r.render_wall_s,
                   r.frames ? r.render_wall_s / r.frames : 0.0, r.frames ? r.png_wall_s / r.frames : 0.0,
                   r.gif_wall_s, r.gif_path.empty() ? r.message.c_str() : r.gif_path.c_str());
    }
  }

  const double sim_s = ticks_done * dt;
  const softwalk::ControllerTelemetry& tel = controller.telemetry();
  const bool walk_done = !scenario.controller.walk.enabled || tel.walk_finished;
  const bool failsafe = controller.state() == softwalk::ControllerState::Failsafe;
  if (failure.empty() && failsafe) failure = std::string("controller failsafe: ") + softwalk::toString(tel.safety_event);
  if (failure.empty() && !walk_done && ticks_done == num_ticks) failure = "the walk did not finish within duration_s";
  const bool completed = !fell && !hal_failed && !failsafe && walk_done && ticks_done == num_ticks;
  std::vector<double> sorted = tick_us;
  std::sort(sorted.begin(), sorted.end());
  const double tick_median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const double tick_max = sorted.empty() ? 0.0 : sorted.back();
  const softwalk::hal::SafetyStatus& safety = filter->status();

  summary.set("scenario", scenario.name);
  summary.set("seed", static_cast<long long>(opt.seed));
  summary.set("hal", opt.hal);
  summary.set("fell", fell);
  summary.set("completed", completed);
  summary.set("sim_time_s", sim_s);
  summary.set("wall_time_s", wall_s);
  summary.set("realtime_factor", wall_s > 0 ? sim_s / wall_s : 0.0);
  summary.set("steps_completed", tel.steps_completed);
  summary.set("distance_m", (truth.com_pos_world - com_start).head<2>().norm());
  summary.set("com_error_rms_m", metrics.comRms());
  summary.set("zmp_error_rms_m", metrics.zmpRms());
  summary.set("max_tilt_deg", max_tilt);
  summary.set("zmp_outside_support_s", metrics.zmp_outside_ticks * dt);
  summary.set("stabilizer", scenario.controller.stabilizer_enabled && !opt.open_loop);
  summary.set("safety_events", static_cast<long long>(safety.event_count));
  summary.set("safe_state", softwalk::hal::toString(filter->level()));
  if (safety.event_count > 0) {
    summary.set("first_safety_event", softwalk::hal::toString(safety.first_event.kind));
    summary.set("first_safety_event_t_s", 1e-9 * static_cast<double>(safety.first_event.stamp_ns));
    summary.set("first_safety_event_joint",
                safety.first_event.joint >= 0 ? model->jointNames()[static_cast<size_t>(safety.first_event.joint)]
                                              : std::string());
  }
  summary.set("terrain", softwalk::toString(scenario.terrain.kind));
  summary.set("soles", softwalk::toString(scenario.soles.kind));
  if (scenario.soles.kind == softwalk::SoleKind::Soft) {
    // The soles the simulator really has (per foot, from the pad layout).
    const auto& sole = sim_hal.world().sole_model[0];
    summary.setObject("sole_model", {{"vertical_N_per_m", sole.vertical_N_per_m},
                                     {"roll_Nm_per_rad", sole.roll_Nm_per_rad},
                                     {"pitch_Nm_per_rad", sole.pitch_Nm_per_rad},
                                     {"thickness_m", scenario.soles.thickness_m}});
  }
  summary.set("tick_time_median_us", tick_median);
  summary.set("tick_time_max_us", tick_max);
  summary.set("final_state", softwalk::toString(controller.state()));
  if (can_hal) {
    // The HAL's counters: what the link and the servos did (PROTOCOL.md s8).
    std::string buses = "[";
    for (size_t b = 0; b < can_hal->busCounters().size(); ++b) {
      const can::BusCounters& c = can_hal->busCounters()[b];
      softwalk::sim::JsonSummary bus;
      bus.set("tx_frames", static_cast<long long>(c.tx_frames));
      bus.set("tx_dropped", static_cast<long long>(c.tx_dropped));
      bus.set("rx_frames", static_cast<long long>(c.rx_frames));
      bus.set("rx_unknown", static_cast<long long>(c.rx_unknown));
      bus.set("error_frames", static_cast<long long>(c.error_frames));
      bus.set("bus_off_events", static_cast<long long>(c.bus_off_events));
      bus.set("restarts", static_cast<long long>(c.restarts));
      buses += (b ? "," : "") + bus.toString();
    }
    summary.setJson("can_buses", buses + "]");
    long long crc = 0, dup = 0, late = 0, stale = 0, bad = 0;
    for (const can::JointCounters& c : can_hal->jointCounters()) {
      crc += c.bad_crc;
      dup += c.duplicates;
      late += c.late;
      stale += c.stale_events;
      bad += c.bad_length + c.bad_id + c.bad_field;
    }
    summary.setObject("can_joint_totals", {{"bad_crc", static_cast<double>(crc)},
                                           {"duplicates", static_cast<double>(dup)},
                                           {"late", static_cast<double>(late)},
                                           {"stale_events", static_cast<double>(stale)},
                                           {"malformed", static_cast<double>(bad)}});
  }
  if (lcm_hal) {
    const softwalk::hal::LcmHalCounters& c = lcm_hal->counters();
    summary.setObject("lcm_host", {{"states_accepted", static_cast<double>(c.states_accepted)},
                                   {"states_rejected", static_cast<double>(c.rejected())},
                                   {"late", static_cast<double>(c.late_states)},
                                   {"stale_reads", static_cast<double>(c.stale_reads)}});
    const softwalk::hal::LcmBridgeCounters& b = bridge->counters();
    summary.setObject("lcm_bridge", {{"commands_applied", static_cast<double>(b.commands_applied)},
                                     {"commands_rejected", static_cast<double>(b.rejected())},
                                     {"watchdog_trips", static_cast<double>(b.watchdog_trips)}});
  }
  if (fault) {
    // The verdict of a fault episode: detected (the expected event, after the injection),
    // reported, and ended in the documented safe state, without a non-finite value.
    const auto& inj = emulator->injected().front();
    const double at_s = 1e-9 * static_cast<double>(inj.start_ns);
    long long expected_count = 0;
    for (size_t k = 0; k < softwalk::hal::kNumSafetyEventKinds; ++k)
      if (fault->expect_event == softwalk::hal::toString(static_cast<softwalk::hal::SafetyEventKind>(k)))
        expected_count = safety.event_counts[k];
    const bool detected = inj.started && safety.event_count > 0 && safety.first_event.stamp_ns >= inj.start_ns &&
                          (fault->expect_event.empty() || expected_count > 0);
    const bool state_ok = fault->expect_safe_state.empty() ||
                          fault->expect_safe_state == softwalk::hal::toString(filter->level());
    ok = detected && state_ok && !non_finite && !hal_failed;
    summary.set("fault_kind", fault->kind);
    summary.set("fault_target", fault->kind == "bus_off" ? fault->bus : fault->joint);
    if (!fault->direction.empty() && fault->kind != "stuck" && fault->kind != "servo_fault" && fault->kind != "bus_off")
      summary.set("fault_direction", fault->direction);
    summary.set("fault_injected", inj.started);
    summary.set("fault_injected_t_s", at_s);
    summary.set("fault_frames_affected", static_cast<long long>(inj.frames_affected));
    summary.set("detected", detected);
    if (detected) {
      summary.set("detection_latency_s", 1e-9 * static_cast<double>(safety.first_event.stamp_ns - inj.start_ns));
    }
    summary.set("expected_event", fault->expect_event);
    summary.set("expected_event_count", expected_count);
    summary.set("expected_safe_state", fault->expect_safe_state);
    summary.set("non_finite", non_finite);
    if (fell) summary.set("fell_t_s", fell_at_s);
    summary.set("passed", ok);
  } else {
    ok = completed;
  }
  if (!failure.empty()) summary.set("failure", failure);
  if (!opt.quiet) {
    if (fault) {
      std::fprintf(stderr, "softwalk-sim: fault %s on %s at %.2f s: %s, first event %s, safe state %s -> %s\n",
                   fault->kind.c_str(), fault->kind == "bus_off" ? fault->bus.c_str() : fault->joint.c_str(),
                   fault->at_s, ok ? "detected" : "NOT as documented",
                   safety.event_count ? softwalk::hal::toString(safety.first_event.kind) : "none", softwalk::hal::toString(filter->level()),
                   ok ? "passed" : "FAILED");
    } else {
      std::fprintf(stderr, "softwalk-sim: %s %s: %.2f s simulated in %.2f s (%.1fx real time)%s%s\n",
                   scenario.name.c_str(), completed ? "completed" : "FAILED", sim_s, wall_s,
                   wall_s > 0 ? sim_s / wall_s : 0.0, failure.empty() ? "" : ": ", failure.c_str());
    }
  }
  return -1;
}

/// --bridge URL: the simulator as the hardware of an LCM bridge process, for a host that
/// runs the controller elsewhere (softwalk-robot with hal.kind lcm). Like hardware, the
/// simulated robot runs on its own clock: one physics period per control period of wall
/// time, with the newest command, or the last one again when none came (the servos keep
/// their setpoint); after a stall of this process it catches up, at most kMaxCatchUp
/// periods at once. Ends when the host deactivates after having been active, or after
/// idle_s of wall time without a command.
int runBridge(const softwalk::Scenario& scenario, const Options& opt) {
  using softwalk::hal::LifecycleState;
  std::unique_ptr<softwalk::KinematicModel> model;
  softwalk::Controller posture;  // only for the half-sitting posture of the start
  try {
    model = std::make_unique<softwalk::KinematicModel>(
        softwalk::KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link));
    posture.init(*model, scenario.robot, scenario.controller);
  } catch (const std::exception& e) {
    return fail(scenario.robot.urdf_path + ": " + e.what(), kExitUsage);
  }
  softwalk::hal::MujocoHal sim_hal(softwalk::hal::mujocoHalOptions(scenario, opt.seed));
  const softwalk::hal::HalDescription desc = softwalk::hal::halDescription(*model, scenario);
  const Eigen::VectorXd q0 = posture.halfSitting();
  if (sim_hal.init(desc) != HalStatus::Ok || sim_hal.configure() != HalStatus::Ok)
    return fail(std::string("simulator: ") + sim_hal.lastError(), kExitUsage);
  if (sim_hal.setInitialStateOnGround(softwalk::hal::baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok)
    return fail(std::string("simulator: ") + sim_hal.lastError(), kExitFailed);
  softwalk::hal::LcmBridgeOptions bo;
  bo.lcm_url = opt.bridge_url;
  bo.repeat_last_command = true;
  bo.command_queue = 1;
  bo.watchdog_periods = opt.bridge_watchdog_periods;
  softwalk::hal::LcmBridge bridge(sim_hal, desc, bo);
  if (bridge.open() != HalStatus::Ok) return fail(std::string("LCM bridge: ") + bridge.lastError(), kExitUsage);
  if (bridge.fileno() < 0)
    return fail("LCM bridge: not connected at " + opt.bridge_url + " (for tcpq, start the relay first)", kExitFailed);
  if (!opt.quiet)
    std::fprintf(stderr, "softwalk-sim: %s: simulator serving as LCM bridge on %s\n", scenario.name.c_str(),
                 opt.bridge_url.c_str());

  using Steady = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(std::llround(desc.control_period_s * 1e9));
  auto deadline = Steady::now() + period;
  auto last_command = Steady::now();
  const double idle_s = 30.0;
  bool was_active = false;
  int after_done = 0;
  bool fell = false;
  double max_tilt = 0.0;
  uint64_t applied_before = 0;
  softwalk::hal::SimGroundTruth truth;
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
      const double tilt = tiltDeg(truth.base_pose_world.linear());
      max_tilt = std::max(max_tilt, tilt);
      if (tilt > scenario.fall.max_tilt_deg || truth.com_pos_world.z() < scenario.fall.min_com_height_m) fell = true;
    }
    if (was_active && sim_hal.lifecycleState() != LifecycleState::Active && ++after_done > 40) break;
    if (std::chrono::duration<double>(now - last_command).count() > idle_s) {
      if (!opt.quiet) std::fprintf(stderr, "softwalk-sim: bridge: no command for %.0f s, stopping\n", idle_s);
      break;
    }
  }
  sim_hal.groundTruth(truth);
  const softwalk::hal::LcmBridgeCounters& c = bridge.counters();
  softwalk::sim::JsonSummary summary;
  summary.set("scenario", scenario.name);
  summary.set("seed", static_cast<long long>(opt.seed));
  summary.set("hal", "lcm-bridge");
  summary.set("host_came_and_went", was_active);
  summary.set("fell", fell);
  summary.set("sim_time_s", 1e-9 * static_cast<double>(truth.stamp_ns));
  summary.set("max_tilt_deg", max_tilt);
  summary.set("com_height_m", truth.com_pos_world.z());
  summary.setObject("lcm_bridge", {{"commands_applied", static_cast<double>(c.commands_applied)},
                                   {"commands_held", static_cast<double>(c.commands_held)},
                                   {"commands_repeated", static_cast<double>(c.commands_repeated)},
                                   {"commands_rejected", static_cast<double>(c.rejected())},
                                   {"states_published", static_cast<double>(c.states_published)},
                                   {"watchdog_trips", static_cast<double>(c.watchdog_trips)}});
  if (!opt.summary.empty()) {
    std::string error;
    if (!summary.write(opt.summary, error)) return fail(error, kExitFailed);
  }
  if (!opt.quiet)
    std::fprintf(stderr, "softwalk-sim: bridge: %llu commands applied, %.2f s simulated, %s\n",
                 static_cast<unsigned long long>(c.commands_applied), 1e-9 * static_cast<double>(truth.stamp_ns),
                 fell ? "the robot FELL" : "the robot stayed up");
  return was_active && !fell ? kExitCompleted : kExitFailed;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{
      "softwalk-sim: run a scenario with the softwalk controller in the loop (MuJoCo, lockstep).\n"
      "Exit codes: 0 completed (fault campaign: every fault as documented), 1 failed (fell, HAL\n"
      "error, a fault not detected or not ending in its safe state), 2 usage or configuration error."};
  app.add_option("--scenario", opt.scenario, "Scenario YAML (config/scenarios/*.yaml)")
      ->capture_default_str();
  app.add_option("--seed", opt.seed, "Seed for everything random in the scenario")
      ->capture_default_str();
  app.add_option("--summary", opt.summary, "Write the run summary as JSON to FILE ('-' for stdout)");
  app.add_flag("--open-loop", opt.open_loop,
               "Stabilizer off: WPG references straight to the whole-body kinematics (the "
               "paper's baseline)");
  app.add_option("--log", opt.log,
                 "Write the telemetry of every tick as an LCM event log to FILE (simulated time "
                 "stamps; the same scenario and seed give the same file)");
  app.add_flag("--log-timing", opt.log_timing,
               "Also put the wall-clock tick durations in the log (then it is not reproducible)");
  app.add_option("--lcm-url", opt.lcm_url,
                 "Publish the telemetry live on this LCM URL while the simulation runs, e.g. "
                 "'udpm://239.255.76.67:7667?ttl=0' (watch it with tools/lcm-spy)");
  app.add_option("--render", opt.render_dir,
                 "Write offscreen-rendered PNG frames of the run and walk.gif to DIR (a camera "
                 "following the robot; the simulation is the same with or without it)");
  app.add_option("--render-fps", opt.render_fps, "Frames per second of simulated time for --render")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 200.0));
  app.add_flag("--quiet,-q", opt.quiet, "No progress output");
  app.add_option("--hal", opt.hal,
                 "How the controller reaches the simulated robot: mujoco (the simulator's HAL "
                 "directly), can (the SocketCAN HAL over socketpairs to emulated servos, "
                 "hal/can/PROTOCOL.md), lcm (the LCM HAL to the simulator as its bridge)")
      ->capture_default_str()
      ->check(CLI::IsMember({"mujoco", "can", "lcm"}));
  app.add_option("--fault", opt.fault,
                 "With a scenario listing can.faults: run only the episode of fault N (0-based); "
                 "default: every fault, one episode each")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--bridge", opt.bridge_url,
                 "Run only the simulator, as the LCM bridge of a controller in another process "
                 "(softwalk-robot, hal.kind lcm) on this LCM URL, e.g. tcpq://127.0.0.1:7700");
  app.add_option("--bridge-watchdog-periods", opt.bridge_watchdog_periods,
                 "With --bridge: control periods without a command before the bridge holds the "
                 "servos itself")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  softwalk::Scenario scenario;
  try {
    scenario = softwalk::loadScenario(opt.scenario);
  } catch (const softwalk::ConfigError& e) {
    return fail(e.what(), kExitUsage);
  }
  if (!opt.bridge_url.empty()) {
    if (opt.bridge_url.find("://") == std::string::npos)
      return fail("--bridge " + opt.bridge_url + ": expected an LCM URL such as tcpq://127.0.0.1:7700", kExitUsage);
    return runBridge(scenario, opt);
  }
  const std::vector<softwalk::CanFaultConfig>& faults = scenario.can.faults;
  if (!faults.empty() && opt.hal != "can")
    return fail(opt.scenario + ": can.faults are injected by the CAN servo emulator: run with --hal can", kExitUsage);
  if (opt.fault >= 0 && opt.fault >= static_cast<int>(faults.size()))
    return fail("--fault " + std::to_string(opt.fault) + ": the scenario lists " + std::to_string(faults.size()) +
                    " faults",
                kExitUsage);
  for (const softwalk::CanFaultConfig& f : faults) {
    bool known = f.expect_event.empty();
    for (size_t k = 0; k < softwalk::hal::kNumSafetyEventKinds; ++k)
      known |= f.expect_event == softwalk::hal::toString(static_cast<softwalk::hal::SafetyEventKind>(k));
    if (!known) return fail(opt.scenario + ": can.faults: expect_event \"" + f.expect_event +
                                "\" is not a safety event kind (docs/safety.md)", kExitUsage);
  }
  const bool campaign = !faults.empty() && opt.fault < 0;
  if (campaign && (!opt.log.empty() || !opt.render_dir.empty() || !opt.lcm_url.empty()))
    return fail("--log, --render and --lcm-url record one run: with can.faults pick the episode with --fault N",
                kExitUsage);

  softwalk::sim::JsonSummary summary;
  bool ok = false;
  if (faults.empty() || !campaign) {
    const softwalk::CanFaultConfig* fault = faults.empty() ? nullptr : &faults[static_cast<size_t>(opt.fault)];
    const int code = runEpisode(scenario, opt, fault, summary, ok);
    if (code >= 0) return code;
  } else {
    // One episode per fault: the same walk, that fault alone.
    std::string episodes = "[";
    int passed = 0;
    for (size_t k = 0; k < faults.size(); ++k) {
      softwalk::sim::JsonSummary ep;
      bool ep_ok = false;
      const int code = runEpisode(scenario, opt, &faults[k], ep, ep_ok);
      if (code >= 0) return code;
      passed += ep_ok ? 1 : 0;
      episodes += (k ? "," : "") + ep.toString();
      if (!opt.quiet)
        std::fprintf(stderr, "softwalk-sim: %s: fault %zu / %zu done\n", scenario.name.c_str(), k + 1, faults.size());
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
      std::fprintf(stderr, "softwalk-sim: %s: %d of %zu faults detected and ended in their safe state\n",
                   scenario.name.c_str(), passed, faults.size());
  }
  if (!opt.summary.empty()) {
    std::string error;
    if (!summary.write(opt.summary, error)) return fail(error, kExitFailed);
  }
  return ok ? kExitCompleted : kExitFailed;
}
