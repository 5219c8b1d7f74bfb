#include "softwalk/run/episode.hpp"

#include "softwalk/support_area.hpp"

#include <algorithm>
#include <csignal>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

namespace softwalk::run {

using hal::HalStatus;

namespace {

constexpr double kPi = 3.14159265358979323846;

bool stateFinite(const hal::RobotState& st) {
  for (Eigen::Index i = 0; i < st.joint_position.size(); ++i)
    if (st.joint_valid[i] && (!std::isfinite(st.joint_position[i]) || !std::isfinite(st.joint_velocity[i])))
      return false;
  return true;
}

bool commandFinite(const hal::JointCommand& c) {
  return c.position.allFinite() && c.velocity_ff.allFinite() && c.torque_ff.allFinite();
}

}  // namespace

std::string readTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

sim::TelemetryLogMetadata runMetadata(const ControlLoop& loop, const Scenario& scenario, const std::string& config_text,
                                      int64_t seed, bool simulated, int64_t start_stamp_ns) {
  sim::TelemetryLogMetadata meta;
  meta.softwalk_version = SOFTWALK_VERSION;
  meta.git_hash = SOFTWALK_GIT_HASH;
  meta.scenario_name = scenario.name;
  meta.config_text = config_text;
  meta.seed = seed;
  meta.simulated = simulated;
  meta.control_period_s = scenario.timing.control_period_s;
  meta.sole = scenario.robot.sole;
  meta.joint_names = loop.model().jointNames();
  meta.start_stamp_ns = start_stamp_ns;
  return meta;
}

bool fell(const hal::SimGroundTruth& truth, const sim::FallDetectionConfig& fall, double* tilt_deg) {
  const double tilt = tiltDeg(truth.base_pose_world.linear());
  if (tilt_deg) *tilt_deg = tilt;
  return tilt > fall.max_tilt_deg || truth.com_pos_world.z() < fall.min_com_height_m;
}

void WalkMetrics::observe(const ControllerTelemetry& tel, const EstimatorOutput& est,
                          const hal::SimGroundTruth& truth) {
  if (tel.ik.flags != 0) {  // the whole-body kinematics ran this tick
    ++ik_ticks;
    if ((tel.ik.flags & kIkClosedForm) != 0) ++ik_closed_form_ticks;
  }
  if (tel.state != ControllerState::Walking) return;
  com_error_sq_sum += (truth.com_pos_world.head<2>() - tel.reference.com_pos_world.head<2>()).squaredNorm();
  zmp_error_sq_sum += (est.zmp_world.head<2>() - tel.reference.zmp_world).squaredNorm();
  com_estimate_sq_sum += (est.com_pos_world.head<2>() - truth.com_pos_world.head<2>()).squaredNorm();
  const auto heading = [](const Eigen::Isometry3d& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); };
  max_heading_error_rad = std::max(
      max_heading_error_rad, std::abs(std::remainder(heading(est.base_pose_world) - heading(truth.base_pose_world),
                                                     2.0 * kPi)));
  ++samples;
  if (!geometry2d::contains(tel.support_world, est.zmp_world.head<2>(), 1e-3)) ++zmp_outside_ticks;
}

double WalkMetrics::comRms() const { return samples ? std::sqrt(com_error_sq_sum / samples) : 0.0; }
double WalkMetrics::comEstimateRms() const { return samples ? std::sqrt(com_estimate_sq_sum / samples) : 0.0; }
double WalkMetrics::zmpRms() const { return samples ? std::sqrt(zmp_error_sq_sum / samples) : 0.0; }

const char* signalName(int signal_number) {
  switch (signal_number) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    default: return "a signal";
  }
}

bool runEpisode(ControlLoop& loop, const sim::SimScenario& scenario, const EpisodeOptions& opt,
                EpisodeResult& r, RunError& error) {
  Backend& backend = loop.backend();
  Controller& controller = loop.controller();
  const hal::GroundTruthSource* truth_source = backend.groundTruth();
  const double dt = scenario.timing.control_period_s;
  r = EpisodeResult{};
  r.num_ticks = std::llround(opt.run_s / dt);
  const long long progress_every = std::max(1LL, r.num_ticks / 10);
  r.tick_us.reserve(static_cast<size_t>(r.num_ticks));
  if (truth_source) truth_source->groundTruth(r.truth);
  r.com_start = r.truth.com_pos_world;
  softwalk_lcm::can_status_t can_status{};

  const auto wall_start = std::chrono::steady_clock::now();
  for (long long k = 0; k < r.num_ticks; ++k) {
    if (opt.stop_signal && *opt.stop_signal != 0) {
      r.interrupted_by = *opt.stop_signal;
      r.failure = std::string("interrupted by ") + signalName(r.interrupted_by) + " at t = " +
                  std::to_string(static_cast<double>(k) * dt) + " s";
      break;
    }
    if (opt.before_tick) opt.before_tick();
    const TickResult t = loop.tick();
    if (t.read != HalStatus::Ok) {
      r.hal_failed = true;
      r.failure = std::string("HAL read: ") + loop.hal().lastError();
      break;
    }
    r.tick_us.push_back(t.update_us);
    if (t.write == HalStatus::Error) {
      r.hal_failed = true;
      r.failure = std::string("HAL write: ") + loop.hal().lastError();
      break;
    }
    if (!t.serviced) {
      r.hal_failed = true;
      r.failure = backend.lastError();
      break;
    }
    ++r.ticks_done;
    const hal::RobotState& state = loop.state();
    if (!stateFinite(state) || !commandFinite(loop.filter().appliedCommand())) r.non_finite = true;
    if (opt.after_tick && !opt.after_tick(error)) return false;

    if (truth_source) truth_source->groundTruth(r.truth);
    const ControllerTelemetry& tel = controller.telemetry();
    if (opt.log && opt.log->isOpen() &&
        !opt.log->record(tel.tick, state.stamp_ns, state, loop.command(), loop.applied(), tel,
                         controller.estimate(), r.truth, t.update_us)) {
      error = {kExitFailed, opt.log->lastError()};
      return false;
    }
    if (opt.live && opt.live->running()) {
      opt.live->push(tel.tick, state.stamp_ns, state, loop.command(), loop.applied(), tel, controller.estimate(),
                     r.truth, t.update_us);
    }
    if (opt.log && opt.log->isOpen() && tel.tick % sim::kCanStatusEveryTicks == 0 &&
        backend.canStatus(state, tel.tick, state.stamp_ns, can_status) &&
        !opt.log->recordCanStatus(state.stamp_ns, can_status)) {
      error = {kExitFailed, opt.log->lastError()};
      return false;
    }
    r.metrics.observe(tel, controller.estimate(), r.truth);
    double tilt = 0.0;
    const bool down = fell(r.truth, opt.fall, &tilt);
    r.max_tilt_deg = std::max(r.max_tilt_deg, tilt);
    if (!r.fell && down) {
      r.fell = true;
      r.fell_at_s = 1e-9 * static_cast<double>(r.truth.stamp_ns);
      r.failure = "the robot fell at t = " + std::to_string(r.fell_at_s) + " s";
      if (opt.stop_on_fall) break;
    }
    if (opt.progress && (k + 1) % progress_every == 0) opt.progress(k + 1, r.num_ticks);
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  loop.hal().deactivate();
  backend.afterDeactivate();  // the e-stop reaches the servos

  r.sim_s = static_cast<double>(r.ticks_done) * dt;
  const ControllerTelemetry& tel = controller.telemetry();
  const bool walk_done = !scenario.controller.walk.enabled || tel.walk_finished;
  const bool failsafe = controller.state() == ControllerState::Failsafe;
  if (r.failure.empty() && failsafe) r.failure = std::string("controller failsafe: ") + toString(tel.safety_event);
  if (r.failure.empty() && !walk_done && r.ticks_done == r.num_ticks)
    r.failure = "the walk did not finish within duration_s";
  r.completed = !r.fell && !r.hal_failed && !failsafe && walk_done && r.ticks_done == r.num_ticks;
  return true;
}

void summarizeEpisode(const ControlLoop& loop, const sim::SimScenario& scenario, uint64_t seed,
                      const EpisodeResult& r, JsonSummary& summary) {
  const Controller& controller = loop.controller();
  const ControllerTelemetry& tel = controller.telemetry();
  const hal::SafetyStatus& safety = loop.filter().status();
  const double dt = scenario.timing.control_period_s;
  std::vector<double> sorted = r.tick_us;
  std::sort(sorted.begin(), sorted.end());
  const double tick_median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const double tick_max = sorted.empty() ? 0.0 : sorted.back();
  // Nearest-rank 99th percentile: the tick time 99 % of the ticks stay at or below.
  const double tick_p99 =
      sorted.empty() ? 0.0
                     : sorted[static_cast<size_t>(std::ceil(0.99 * static_cast<double>(sorted.size()))) - 1];

  summary.set("scenario", scenario.name);
  summary.set("seed", static_cast<long long>(seed));
  summary.set("hal", loop.backend().kind());
  summary.set("fell", r.fell);
  summary.set("completed", r.completed);
  summary.set("sim_time_s", r.sim_s);
  summary.set("wall_time_s", r.wall_s);
  summary.set("realtime_factor", r.wall_s > 0 ? r.sim_s / r.wall_s : 0.0);
  summary.set("steps_completed", tel.steps_completed);
  summary.set("distance_m", (r.truth.com_pos_world - r.com_start).head<2>().norm());
  summary.set("com_error_rms_m", r.metrics.comRms());
  summary.set("zmp_error_rms_m", r.metrics.zmpRms());
  summary.set("max_tilt_deg", r.max_tilt_deg);
  summary.set("ik_closed_form_share",
              r.metrics.ik_ticks > 0
                  ? static_cast<double>(r.metrics.ik_closed_form_ticks) / static_cast<double>(r.metrics.ik_ticks)
                  : 0.0);
  if (!controller.wholeBodyIk().closedFormLegs())
    summary.set("ik_closed_form_unavailable", controller.wholeBodyIk().closedFormUnavailableReason());
  summary.set("zmp_outside_support_s", r.metrics.zmp_outside_ticks * dt);
  if (controller.config().step_adjustment.enabled) {
    summary.set("steps_adjusted", static_cast<long long>(tel.steps_adjusted));
    summary.set("early_touchdowns", static_cast<long long>(tel.early_touchdowns));
  }
  if (controller.config().walk.enabled)
    summary.set("walk_size_scale", controller.config().walk.size_scale);
  summary.set("stabilizer", controller.config().stabilizer_enabled);
  if (controller.config().stabilizer_enabled)
    summary.setObject("zmp_lag_estimate", {{"x_s", tel.zmp_lag_estimate_s.x()},
                                           {"y_s", tel.zmp_lag_estimate_s.y()},
                                           {"x_confident", tel.zmp_lag_confident[0] ? 1.0 : 0.0},
                                           {"y_confident", tel.zmp_lag_confident[1] ? 1.0 : 0.0},
                                           {"x_design_s", tel.zmp_lag_design_s.x()},
                                           {"y_design_s", tel.zmp_lag_design_s.y()},
                                           {"adaptive", controller.config().zmp_lag_adaptation.enabled ? 1.0 : 0.0}});
  // The estimator against the truth while walking (its odometry drifts, the controller
  // tracks the estimate).
  const YawSource yaw_source = controller.config().estimator.yaw_source;
  summary.set("yaw_source", yaw_source == YawSource::Gyro ? "gyro" : yaw_source == YawSource::Imu ? "imu" : "anchor");
  summary.setObject("estimator",
                    {{"com_error_rms_m", r.metrics.comEstimateRms()},
                     {"max_heading_error_deg", r.metrics.max_heading_error_rad * 180.0 / kPi},
                     {"gyro_bias_z_radps", controller.estimate().gyro_bias_z_radps}});
  summary.set("safety_events", static_cast<long long>(safety.event_count));
  summary.set("safe_state", hal::toString(loop.filter().level()));
  if (safety.event_count > 0) {
    summary.set("first_safety_event", hal::toString(safety.first_event.kind));
    summary.set("first_safety_event_t_s", 1e-9 * static_cast<double>(safety.first_event.stamp_ns));
    summary.set("first_safety_event_joint",
                safety.first_event.joint >= 0
                    ? loop.model().jointNames()[static_cast<size_t>(safety.first_event.joint)]
                    : std::string());
  }
  loop.backend().summarizeWorld(summary);
  summary.set("tick_time_median_us", tick_median);
  summary.set("tick_time_max_us", tick_max);
  summary.set("tick_time_p99_us", tick_p99);
  summary.set("final_state", toString(controller.state()));
  summary.set("interrupted", r.interrupted_by != 0);
  if (r.interrupted_by != 0) summary.set("interrupted_by", signalName(r.interrupted_by));
  loop.backend().summarize(summary);
}

}  // namespace softwalk::run
