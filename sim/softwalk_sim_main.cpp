// softwalk-sim: runs a scenario with the controller in the loop through the MuJoCo HAL,
// in lockstep, and writes a summary.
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
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/hal/safety_filter.hpp"
#include "softwalk/kinematics.hpp"

#include <CLI/CLI.hpp>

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

/// The base pose that puts the lowest sole on the ground (z = 0) in posture q, with the
/// feet centred on the world origin.
Eigen::Isometry3d baseOnGround(const softwalk::KinematicModel& model,
                               const softwalk::RobotDescription& robot, const Eigen::VectorXd& q) {
  softwalk::KinematicData data(model);
  softwalk::forwardKinematics(model, data, Eigen::Isometry3d::Identity(), q);
  const Eigen::Vector3d left = softwalk::framePose(data, model.frameIndex(robot.sole_frames.left)).translation();
  const Eigen::Vector3d right =
      softwalk::framePose(data, model.frameIndex(robot.sole_frames.right)).translation();
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d mid = 0.5 * (left + right);
  base.translation() = Eigen::Vector3d(-mid.x(), -mid.y(), -std::min(left.z(), right.z()));
  return base;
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

/// The simulated world of a scenario. Everything random in it derives from the seed.
softwalk::sim::WorldOptions worldOptions(const softwalk::Scenario& sc, unsigned long long seed) {
  namespace sim = softwalk::sim;
  sim::WorldOptions w;
  w.timestep_s = sc.timing.physics_step_s;
  switch (sc.terrain.kind) {
    case softwalk::TerrainKind::Flat: w.terrain = sim::TerrainKind::Flat; break;
    case softwalk::TerrainKind::Plank: w.terrain = sim::TerrainKind::Plank; break;
    case softwalk::TerrainKind::Gravel: w.terrain = sim::TerrainKind::Gravel; break;
    case softwalk::TerrainKind::PlankToGravel: w.terrain = sim::TerrainKind::PlankToGravel; break;
  }
  const softwalk::TerrainConfig& t = sc.terrain;
  w.plank.thickness_m = t.plank_thickness_m;
  w.plank.x_min_m = t.plank_x_min_m;
  w.plank.x_max_m = t.plank_x_max_m;
  w.gravel.seed = seed + 1;  // any seed, 0 included, gives a valid stone bed
  w.gravel.x_min_m = t.gravel_x_min_m;
  w.gravel.x_max_m = t.gravel_x_max_m;
  w.gravel.y_min_m = t.gravel_y_min_m;
  w.gravel.y_max_m = t.gravel_y_max_m;
  w.gravel.stone_diameter_min_m = t.stone_diameter_min_m;
  w.gravel.stone_diameter_max_m = t.stone_diameter_max_m;
  w.gravel.mean_height_m = t.gravel_mean_height_m;
  w.gravel.top_spread_m = t.gravel_top_spread_m;
  if (sc.soles.kind == softwalk::SoleKind::Soft) {
    w.sole = sim::SoleKind::SoftPads;
    w.soft_sole.young_modulus_Pa = sc.soles.young_modulus_Pa;
    w.soft_sole.poisson_ratio = sc.soles.poisson_ratio;
    w.soft_sole.thickness_m = sc.soles.thickness_m;
    w.soft_sole.pads_x = sc.soles.pads_x;
    w.soft_sole.pads_y = sc.soles.pads_y;
  }
  return w;
}

int fail(const std::string& message, int code) {
  std::cerr << "softwalk-sim: " << message << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{
      "softwalk-sim: run a scenario with the softwalk controller in the loop (MuJoCo, lockstep).\n"
      "Exit codes: 0 completed, 1 failed (fell or HAL error), 2 usage or configuration error."};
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

  softwalk::hal::MujocoHalOptions hal_options;
  hal_options.robot = scenario.robot;
  hal_options.world = worldOptions(scenario, opt.seed);
  const softwalk::SensorNoiseConfig& n = scenario.sensor_noise;
  softwalk::hal::SensorNoiseOptions& noise = hal_options.noise;
  noise.seed = opt.seed;
  noise.joint_position_std_rad = n.joint_position_std_rad;
  noise.joint_velocity_std_radps = n.joint_velocity_std_radps;
  noise.ft_force_std_N = n.ft_force_std_N;
  noise.ft_torque_std_Nm = n.ft_torque_std_Nm;
  noise.ft_force_bias_std_N = n.ft_force_bias_std_N;
  noise.ft_torque_bias_std_Nm = n.ft_torque_bias_std_Nm;
  noise.imu_gyro_std_radps = n.imu_gyro_std_radps;
  noise.imu_gyro_bias_std_radps = n.imu_gyro_bias_std_radps;
  noise.imu_orientation_std_rad = n.imu_orientation_std_rad;
  noise.imu_accel_std_mps2 = n.imu_accel_std_mps2;
  softwalk::hal::MujocoHal sim_hal(hal_options);
  // The controller talks to the simulator through the same safety filter as to the robot.
  std::unique_ptr<softwalk::hal::SafetyFilter> filter;
  try {
    filter = std::make_unique<softwalk::hal::SafetyFilter>(
        sim_hal, softwalk::hal::SafetyLimits::fromJointLimits(
                     model->jointLower(), model->jointUpper(), model->jointVelocityLimit(),
                     model->jointEffortLimit(), softwalk::hal::SafetyFilterConfig{}));
  } catch (const std::exception& e) {
    return fail(std::string("safety limits: ") + e.what(), kExitUsage);
  }
  softwalk::hal::RobotHal& hal = *filter;

  softwalk::hal::HalDescription desc;
  desc.joint_names = model->jointNames();
  desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left,
                           scenario.robot.ft_sensor_frames.right};
  desc.imu_frame = scenario.robot.imu_frame;
  desc.control_period_s = scenario.timing.control_period_s;

  if (hal.init(desc) != HalStatus::Ok) return fail(std::string("HAL init: ") + hal.lastError(), kExitUsage);
  if (hal.configure() != HalStatus::Ok) {
    return fail(std::string("HAL configure: ") + hal.lastError(), kExitUsage);
  }
  const Eigen::VectorXd q0 = controller.halfSitting();
  // Feet centred on the origin, the lower foot's contact points (pads or sole) on the
  // terrain under them.
  if (sim_hal.setInitialStateOnGround(baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok) {
    return fail(std::string("HAL initial state: ") + sim_hal.lastError(), kExitFailed);
  }
  if (hal.activate() != HalStatus::Ok) {
    return fail(std::string("HAL activate: ") + hal.lastError(), kExitFailed);
  }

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
  const long long num_ticks = std::llround(scenario.duration_s / dt);
  const long long progress_every = std::max(1LL, num_ticks / 10);
  std::vector<double> tick_us;
  tick_us.reserve(static_cast<size_t>(num_ticks));

  softwalk::hal::SimGroundTruth truth;
  sim_hal.groundTruth(truth);
  const Eigen::Vector3d com_start = truth.com_pos_world;
  WalkMetrics metrics;

  softwalk::sim::TelemetryLog telemetry_log;
  softwalk::sim::TelemetryPublisher live;
  if (!opt.log.empty() || !opt.lcm_url.empty()) {
    softwalk::sim::TelemetryLogMetadata meta;
    meta.softwalk_version = SOFTWALK_VERSION;
    meta.git_hash = SOFTWALK_GIT_HASH;
    meta.scenario_name = scenario.name;
    meta.config_text = "# " + opt.scenario + "\n" + fileText(opt.scenario) + "\n# robot\n" +
                       fileText(scenario.robot_path) + (opt.open_loop ? "\n# --open-loop\n" : "");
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
  bool hal_failed = false;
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
    ++ticks_done;
    if (renderer.isOpen() &&
        renderer.capture(sim_hal.model(), sim_hal.data()) == softwalk::sim::CaptureStatus::Failed) {
      return fail(renderer.lastError(), kExitFailed);
    }

    sim_hal.groundTruth(truth);
    const softwalk::ControllerTelemetry& tel = controller.telemetry();
    if (telemetry_log.isOpen() &&
        !telemetry_log.record(tel.tick, state.stamp_ns, state, command, applied, tel,
                              controller.estimate(), truth, tick_us.back())) {
      return fail(telemetry_log.lastError(), kExitFailed);
    }
    if (live.running()) {
      live.push(tel.tick, state.stamp_ns, state, command, applied, tel, controller.estimate(), truth,
                tick_us.back());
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
    if (tilt > scenario.fall.max_tilt_deg || truth.com_pos_world.z() < scenario.fall.min_com_height_m) {
      fell = true;
      failure = "the robot fell at t = " + std::to_string(1e-9 * static_cast<double>(truth.stamp_ns)) + " s";
      break;
    }
    if (!opt.quiet && (k + 1) % progress_every == 0) {
      std::fprintf(stderr, "softwalk-sim: %s  t = %6.2f / %.2f s  state %s\n", scenario.name.c_str(),
                   (k + 1) * dt, scenario.duration_s, softwalk::toString(controller.state()));
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  hal.deactivate();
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
  if (failure.empty() && failsafe) {
    failure = std::string("controller failsafe: ") + softwalk::toString(tel.safety_event);
  }
  if (failure.empty() && !walk_done && ticks_done == num_ticks) {
    failure = "the walk did not finish within duration_s";
  }
  const bool completed = !fell && !hal_failed && !failsafe && walk_done && ticks_done == num_ticks;
  std::vector<double> sorted = tick_us;
  std::sort(sorted.begin(), sorted.end());
  const double tick_median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const double tick_max = sorted.empty() ? 0.0 : sorted.back();

  softwalk::sim::JsonSummary summary;
  summary.set("scenario", scenario.name);
  summary.set("seed", static_cast<long long>(opt.seed));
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
  summary.set("safety_events", static_cast<long long>(filter->status().event_count));
  summary.set("safe_state", softwalk::hal::toString(filter->level()));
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
  if (!failure.empty()) summary.set("failure", failure);
  if (!opt.summary.empty()) {
    std::string error;
    if (!summary.write(opt.summary, error)) return fail(error, kExitFailed);
  }
  if (!opt.quiet) {
    std::fprintf(stderr, "softwalk-sim: %s %s: %.2f s simulated in %.2f s (%.1fx real time)%s%s\n",
                 scenario.name.c_str(), completed ? "completed" : "FAILED", sim_s, wall_s,
                 wall_s > 0 ? sim_s / wall_s : 0.0, failure.empty() ? "" : ": ", failure.c_str());
  }
  return completed ? kExitCompleted : kExitFailed;
}
