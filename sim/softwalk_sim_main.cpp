// softwalk-sim: runs a scenario with the controller in the loop through the MuJoCo HAL,
// in lockstep, and writes a summary.
//
// Exit codes: 0 the scenario completed, 1 the run failed (the robot fell or the HAL
// failed), 2 usage or configuration error.
#include "summary.hpp"

#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/hal/mujoco_hal.hpp"
#include "softwalk/kinematics.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace {

using softwalk::hal::HalStatus;

constexpr int kExitCompleted = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

struct Options {
  std::string scenario = std::string(SOFTWALK_DEFAULT_CONFIG_DIR) + "/scenarios/standing.yaml";
  unsigned long long seed = 0;
  std::string summary;
  bool quiet = false;
};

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
    softwalk::ControllerConfig cc;
    cc.control_period_s = scenario.timing.control_period_s;
    cc.posture_transition_s = scenario.task.posture_transition_s;
    controller.init(*model, scenario.robot, cc);
    for (const std::string* frame :
         {&scenario.robot.sole_frames.left, &scenario.robot.sole_frames.right,
          &scenario.robot.ft_sensor_frames.left, &scenario.robot.ft_sensor_frames.right,
          &scenario.robot.imu_frame, &scenario.robot.torso_frame}) {
      if (model->frameIndex(*frame) < 0) {
        throw std::invalid_argument("frame '" + *frame + "' is not in the URDF");
      }
    }
  } catch (const std::exception& e) {
    return fail(scenario.robot.urdf_path + ": " + e.what(), kExitUsage);
  }

  softwalk::hal::MujocoHalOptions hal_options;
  hal_options.robot = scenario.robot;
  hal_options.world.timestep_s = scenario.timing.physics_step_s;
  softwalk::hal::MujocoHal hal(hal_options);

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
  if (hal.setInitialState(baseOnGround(*model, scenario.robot, q0), q0) != HalStatus::Ok) {
    return fail(std::string("HAL initial state: ") + hal.lastError(), kExitFailed);
  }
  if (hal.activate() != HalStatus::Ok) {
    return fail(std::string("HAL activate: ") + hal.lastError(), kExitFailed);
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

    hal.groundTruth(truth);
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

  const double sim_s = ticks_done * dt;
  const bool completed = !fell && !hal_failed && ticks_done == num_ticks;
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
  summary.set("max_tilt_deg", max_tilt);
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
