// Scenario YAML -> Scenario (schema documented in config/scenarios/README.md).
#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/yaml_reader.hpp"

#include <cmath>
#include <complex>
#include <exception>

namespace softwalk {

namespace {

constexpr double kPi = 3.14159265358979323846;

// One pole: a number, the string "-omega" (minus the LIPM's natural frequency, resolved
// once z_c is known: marked here by NaN real part), or [re, im] for a complex pole.
std::complex<double> readPole(config::YamlReader& r, const std::string& key, const YAML::Node& n,
                              size_t i) {
  const std::string where = key + "[" + std::to_string(i) + "]";
  if (n.IsScalar()) {
    if (n.Scalar() == "-omega") return kOmegaPole;
    try {
      return {n.as<double>(), 0.0};
    } catch (const YAML::Exception&) {
    }
  } else if (n.IsSequence() && n.size() == 2) {
    try {
      return {n[0].as<double>(), n[1].as<double>()};
    } catch (const YAML::Exception&) {
    }
  }
  r.fail(where, "a number, \"-omega\", or [re, im]", n.IsScalar() ? "\"" + n.Scalar() + "\"" : "a list");
}

void readZmpCom(config::YamlReader r, ZmpComTrackingConfig& c) {
  // Paper VI: (-4, -4, -3, -omega); "-omega" is resolved by the controller once it knows
  // the robot's COM height (kOmegaPole).
  c.poles = {std::complex<double>(-4.0), std::complex<double>(-4.0), std::complex<double>(-3.0),
             kOmegaPole};
  if (r.has("poles")) {
    const auto nodes = r.getList("poles");
    if (nodes.size() != 4) r.fail("poles", "a list of 4 poles", std::to_string(nodes.size()) + " poles");
    for (size_t i = 0; i < 4; ++i) c.poles[i] = readPole(r, "poles", nodes[i], i);
  }
  c.zmp_lag_s = r.getDouble("zmp_lag_s", 0.11, 1e-3, 1.0);
  const std::string anti_windup = r.getChoice("anti_windup", {"sliding_window", "clamp"}, "sliding_window");
  c.anti_windup = anti_windup == "clamp" ? ZmpComAntiWindup::Clamp : ZmpComAntiWindup::SlidingWindow;
  c.window_s = r.getDouble("window_s", 0.4, 0.005, 10.0);
  c.max_window_s = std::max(2.0, c.window_s);
  c.integral_limit_m_s = r.getDouble("integral_limit_m_s", std::numeric_limits<double>::infinity(), 0.0,
                                     std::numeric_limits<double>::infinity());
  r.finish();
}

void readAdmittance(config::YamlReader r, SoleAdmittanceConfig& c) {
  c.decay_rate_per_s = r.getDouble("decay_rate_per_s", 50.0, 0.0, 1000.0);
  c.kf_double_support_min = r.getDouble("kf_dsp_min", 0.5, 0.01, 10.0);
  c.kf_double_support_max = r.getDouble("kf_dsp_max", 1.5, 0.01, 10.0);
  if (c.kf_double_support_max < c.kf_double_support_min) {
    r.fail("kf_dsp_max", "a value >= kf_dsp_min", std::to_string(c.kf_double_support_max));
  }
  c.kf_single_support = r.getDouble("kf_ssp", 0.9, 0.01, 10.0);
  c.max_position_offset_m = r.getDouble("max_position_offset_m", 0.03, 0.0, 0.2);
  c.max_angle_offset_rad = r.getDouble("max_angle_offset_rad", 0.2, 0.0, 1.0);
  c.max_position_rate_m_per_s = r.getDouble("max_position_rate_m_per_s", 0.1, 0.0, 2.0);
  c.max_angle_rate_rad_per_s = r.getDouble("max_angle_rate_rad_per_s", 1.0, 0.0, 10.0);
  c.swing_return_time_s = r.getDouble("swing_return_time_s", 0.1, 1e-3, 10.0);
  c.load_scheduled_cop = r.getBool("load_scheduled_cop", true);
  c.cop_force_floor_N = r.getDouble("cop_force_floor_N", 15.0, 1.0, 1000.0);
  const std::string common_mode = r.getChoice("dsp_common_mode_z", {"per_foot", "leak", "differential"}, "leak");
  c.dsp_common_mode_z = common_mode == "per_foot" ? SoleCommonModeZ::PerFoot
                        : common_mode == "leak"   ? SoleCommonModeZ::Leak
                                                  : SoleCommonModeZ::Differential;
  c.common_mode_z_time_constant_s = r.getDouble("common_mode_z_time_constant_s", 0.2, 0.01, 100.0);
  c.hold_unmeasured_cop = r.getBool("hold_unmeasured_cop", true);
  r.finish();
}

// Half-sitting COM height above the soles' mean height [m]: the LIPM's z_c of that robot.
double halfSittingComHeight(const RobotDescription& robot, const std::string& what, config::YamlReader& at) {
  try {
    const KinematicModel model = KinematicModel::fromRobot(robot);
    // The robot loader checks the YAML, not the URDF: a sole frame may be missing from it.
    const int left_sole = model.frameIndex(robot.sole_frames.left);
    const int right_sole = model.frameIndex(robot.sole_frames.right);
    if (left_sole < 0 || right_sole < 0)
      at.fail("sizes_for_robot", "robots whose sole frames are in their URDF",
              what + ": frames.left_sole \"" + robot.sole_frames.left + "\", frames.right_sole \"" +
                  robot.sole_frames.right + "\" (" + robot.urdf_path + ")");
    KinematicData kin(model);
    forwardKinematics(model, kin, Eigen::Isometry3d::Identity(), halfSittingPosture(model, robot));
    const double left = framePose(kin, left_sole).translation().z();
    const double right = framePose(kin, right_sole).translation().z();
    const double z = centerOfMass(kin).z() - 0.5 * (left + right);
    if (!(z > 0.0)) at.fail("sizes_for_robot", "robots whose half-sitting COM is above their soles", what + ": " + std::to_string(z) + " m");
    return z;
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    at.fail("sizes_for_robot", "robots whose kinematic model loads", what + ": " + e.what());
  }
  return 0.0;
}

}  // namespace

const char* toString(TaskKind kind) {
  switch (kind) {
    case TaskKind::Stand: return "stand";
    case TaskKind::Walk: return "walk";
  }
  return "unknown";
}

const char* toString(SoleKind kind) {
  switch (kind) {
    case SoleKind::Rigid: return "rigid";
    case SoleKind::Soft: return "soft";
  }
  return "unknown";
}

Scenario loadScenario(const std::string& path, ScenarioExtension* world,
                      const std::vector<std::string>& overrides) {
  auto root = config::YamlReader::loadFile(path, overrides);
  Scenario s;
  s.path = path;
  s.name = root.getString("name");

  const std::string robot = root.getString("robot");
  const std::string robot_path = config::resolvePath(config::directoryOf(path), robot);
  if (!config::fileExists(robot_path)) {
    root.fail("robot", "an existing robot YAML (relative to the scenario file)",
              "\"" + robot + "\" (" + robot_path + " does not exist)");
  }
  s.robot = loadRobotDescription(robot_path);
  s.robot_path = robot_path;
  // Corrections of the robot itself (controller and simulator alike), unlike plant:.
  auto com_offsets = root.optionalChild("robot_com_offset_m");
  for (const std::string& link : com_offsets.keys())
    s.robot.link_com_offset_m.emplace_back(link, com_offsets.getVector3(link, 1.0, "(m, link frame)"));
  com_offsets.finish();
  s.duration_s = root.getDouble("duration_s", 0.0, 3600.0);

  auto timing = root.optionalChild("timing");
  s.timing.control_period_s = timing.getDouble("control_period_s", 0.005, 1e-4, 0.1);
  if (world) world->readTiming(timing, s);
  timing.finish();

  auto soles = root.optionalChild("soles");
  s.soles.kind = soles.getChoice("kind", {"rigid", "soft"}, "rigid") == "soft" ? SoleKind::Soft : SoleKind::Rigid;
  // The material is the robot's own soft sole unless the scenario says otherwise.
  const SoftSoleMaterial& worn = s.robot.soft_sole;
  s.soles.young_modulus_Pa = 1e6 * soles.getDouble("young_modulus_MPa", worn.young_modulus_Pa / 1e6, 1e-3, 1e3);
  s.soles.poisson_ratio = soles.getDouble("poisson_ratio", worn.poisson_ratio, 0.0, 0.499);
  s.soles.thickness_m = soles.getDouble("thickness_m", worn.thickness_m, 1e-3, 0.1);
  if (world) world->readSoles(soles, s);
  soles.finish();

  ControllerConfig& cc = s.controller;
  cc.control_period_s = s.timing.control_period_s;

  auto task = root.optionalChild("task");
  s.task.kind = task.getChoice("kind", {"stand", "walk"}, "stand") == "walk" ? TaskKind::Walk : TaskKind::Stand;
  s.task.posture_transition_s = task.getDouble("posture_transition_s", 1.0, 0.0, 60.0);
  cc.posture_transition_s = s.task.posture_transition_s;
  cc.walk.stand_before_s = task.getDouble("stand_before_walk_s", 1.0, 0.0, 60.0);
  cc.start_blend_s = task.getDouble("start_blend_s", 1.0, 0.0, 60.0);
  task.finish();

  if (s.task.kind == TaskKind::Walk) {
    auto walk = root.child("walk");
    cc.walk.enabled = true;
    FootstepPlanParameters& p = cc.walk.parameters;
    p.ssp_duration_s = walk.getDouble("ssp_s", 1.0, 0.05, 10.0);
    p.dsp_duration_s = walk.getDouble("dsp_s", 0.2, 0.01, 10.0);
    p.first_swing_side = walk.getChoice("first_foot", {"left", "right"}, "right") == "left" ? Side::Left : Side::Right;
    cc.wpg.swing.apex_height_m = walk.getDouble("swing_height_m", 0.04, 0.0, 0.3);
    if (walk.has("footsteps")) {
      for (auto step : walk.getMappingList("footsteps")) {
        FootstepSpec spec;
        spec.side = step.getChoice("side", {"left", "right"}, "right") == "left" ? Side::Left : Side::Right;
        spec.x_m = step.getDouble("x_m", -10.0, 10.0);
        spec.y_m = step.getDouble("y_m", -10.0, 10.0);
        spec.yaw_rad = step.getDouble("yaw_deg", 0.0, -180.0, 180.0) * kPi / 180.0;
        if (step.has("ssp_s")) spec.ssp_duration_s = step.getDouble("ssp_s", 0.05, 10.0);
        if (step.has("dsp_s")) spec.dsp_duration_s = step.getDouble("dsp_s", 0.01, 10.0);
        step.finish();
        cc.walk.footsteps.push_back(spec);
      }
    } else {
      p.num_steps = walk.getInt("steps", 4, 1, 1000);
      p.step_length_m = walk.getDouble("step_length_m", 0.05, -0.5, 0.5);
      // Absent: the robot's own stance width at half-sitting (FootstepPlanParameters).
      p.step_width_m = walk.has("step_width_m") ? walk.getDouble("step_width_m", 0.05, 0.5) : 0.0;
      p.close_feet_at_end = walk.getBool("close_feet_at_end", true);
    }
    if (walk.has("sizes_for_robot")) {
      // The sizes above were written for another robot: scale them by the LIPM's length,
      // the half-sitting COM height, of this robot over that one's. The same robot file
      // gives exactly 1.
      const std::string ref = walk.getString("sizes_for_robot");
      const std::string ref_path = config::resolvePath(config::directoryOf(path), ref);
      if (!config::fileExists(ref_path))
        walk.fail("sizes_for_robot", "an existing robot YAML (relative to the scenario file)",
                  "\"" + ref + "\" (" + ref_path + " does not exist)");
      const double z_ref = halfSittingComHeight(loadRobotDescription(ref_path), "walk.sizes_for_robot", walk);
      const double z_own = halfSittingComHeight(s.robot, "robot", walk);
      const double k = z_own / z_ref;
      cc.walk.size_scale = k;
      p.step_length_m *= k;
      p.step_width_m *= k;  // 0 (the robot's own stance) stays 0
      cc.wpg.swing.apex_height_m *= k;
      for (FootstepSpec& spec : cc.walk.footsteps) {
        spec.x_m *= k;
        spec.y_m *= k;
      }
    }
    walk.finish();
  }

  auto controller = root.optionalChild("controller");
  cc.stabilizer_enabled = controller.getBool("stabilizer", true);
  readZmpCom(controller.optionalChild("zmp_com"), cc.stabilizer.zmp_com);
  readAdmittance(controller.optionalChild("admittance"), cc.stabilizer.admittance);
  std::string identified_path;
  if (controller.has("identified")) {
    identified_path = config::resolvePath(config::directoryOf(path), controller.getString("identified"));
  }
  auto distribution = controller.optionalChild("distribution");
  cc.stabilizer.distribution.sole_margin_m = distribution.getDouble("sole_margin_m", 0.005, 0.0, 0.05);
  cc.stabilizer.distribution.whole_hull = distribution.getBool("whole_hull", false);
  distribution.finish();
  auto step = controller.optionalChild("step_adjustment");
  StepAdjustmentConfig& sa = cc.step_adjustment;
  sa.enabled = step.getBool("enabled", sa.enabled);
  sa.ankle_margin_m = step.getDouble("ankle_margin_m", sa.ankle_margin_m, 0.0, 0.1);
  sa.max_forward_m = step.getDouble("max_forward_m", sa.max_forward_m, 0.0, 1.0);
  sa.max_backward_m = step.getDouble("max_backward_m", sa.max_backward_m, 0.0, 1.0);
  sa.max_outward_m = step.getDouble("max_outward_m", sa.max_outward_m, 0.0, 1.0);
  sa.max_inward_m = step.getDouble("max_inward_m", sa.max_inward_m, 0.0, 1.0);
  sa.min_step_width_m = step.getDouble("min_step_width_m", sa.min_step_width_m, 0.0, 1.0);
  sa.capture_inward = step.getBool("capture_inward", sa.capture_inward);
  sa.minimal_step = step.getBool("minimal_step", sa.minimal_step);
  sa.capture_margin_m = step.getDouble("capture_margin_m", sa.capture_margin_m, 0.0, 0.2);
  sa.freeze_before_touchdown_s = step.getDouble("freeze_before_touchdown_s", sa.freeze_before_touchdown_s, 0.0, 5.0);
  sa.min_change_m = step.getDouble("min_change_m", sa.min_change_m, 0.0, 0.1);
  sa.swing_retarget_s = step.getDouble("swing_retarget_s", sa.swing_retarget_s, 0.0, 5.0);
  sa.resync_com = step.getBool("resync_com", sa.resync_com);
  sa.resync_min_shift_m = step.getDouble("resync_min_shift_m", sa.resync_min_shift_m, 0.0, 1.0);
  sa.early_touchdown = step.getBool("early_touchdown", sa.early_touchdown);
  sa.early_touchdown_min_progress =
      step.getDouble("early_touchdown_min_progress", sa.early_touchdown_min_progress, 0.0, 1.0);
  step.finish();
  auto estimator = controller.optionalChild("estimator");
  const std::string yaw = estimator.getChoice("yaw_source", {"anchor", "imu", "gyro"}, "gyro");
  cc.estimator.yaw_source = yaw == "gyro" ? YawSource::Gyro : yaw == "imu" ? YawSource::Imu : YawSource::Anchor;
  cc.estimator.gyro_heading_time_constant_s = estimator.getDouble(
      "gyro_heading_time_constant_s", cc.estimator.gyro_heading_time_constant_s, 0.0, 60.0);
  estimator.finish();
  auto lag_estimator = controller.optionalChild("zmp_lag_estimator");
  ZmpLagEstimatorConfig& ze = cc.zmp_lag_estimator;
  ze.forgetting = lag_estimator.getDouble("forgetting", ze.forgetting, 0.5, 1.0);
  ze.min_excitation_m = lag_estimator.getDouble("min_excitation_m", ze.min_excitation_m, 0.0, 0.1);
  ze.min_information_m2 = lag_estimator.getDouble("min_information_m2", ze.min_information_m2, 0.0, 1.0);
  lag_estimator.finish();
  auto adaptation = controller.optionalChild("zmp_lag_adaptation");
  ZmpLagAdaptationConfig& za = cc.zmp_lag_adaptation;
  za.enabled = adaptation.getBool("enabled", za.enabled);
  za.design_ratio_x = adaptation.getDouble("design_ratio_x", za.design_ratio_x, 0.1, 100.0);
  za.design_ratio_y = adaptation.getDouble("design_ratio_y", za.design_ratio_y, 0.1, 100.0);
  za.min_lag_s = adaptation.getDouble("min_s", za.min_lag_s, 1e-3, 1.0);
  za.max_lag_s = adaptation.getDouble("max_s", za.max_lag_s, 1e-3, 2.0);
  za.max_log_rate_per_s = adaptation.getDouble("max_log_rate_per_s", za.max_log_rate_per_s, 1e-3, 100.0);
  if (za.min_lag_s > za.max_lag_s) adaptation.fail("min_s", "a value <= max_s", std::to_string(za.min_lag_s));
  adaptation.finish();
  auto safety = controller.optionalChild("safety");
  cc.safety.max_tilt_deg = safety.getDouble("max_tilt_deg", 25.0, 1.0, 90.0);
  cc.safety.com_support_margin_m = safety.getDouble("com_support_margin_m", 0.08, 0.0, 1.0);
  safety.finish();
  controller.finish();

  // The admittance's stiffness model is the analytic block of the sole the scenario
  // wears (DESIGN.md section 3); identified values replace it when given.
  SoleElasticBlock& block = cc.stabilizer.admittance.elastic;
  block.young_modulus_Pa = s.soles.young_modulus_Pa;
  block.poisson_ratio = s.soles.poisson_ratio;
  block.thickness_m = s.soles.thickness_m;
  block.length_m = 2.0 * s.robot.sole.half_length_m;
  block.width_m = 2.0 * s.robot.sole.half_width_m;

  // Values identified by softwalk-identify (docs/identification.md) replace the configured
  // ZMP lag per axis and the analytic sole stiffness row by row.
  if (!identified_path.empty()) {
    if (!config::fileExists(identified_path)) {
      root.fail("controller.identified", "an existing softwalk-identify YAML", "\"" + identified_path + "\"");
    }
    auto id = config::YamlReader::loadFile(identified_path);
    auto lag = id.optionalChild("zmp_lag");
    if (lag.has("x_s")) cc.zmp_lag_x_s = lag.getDouble("x_s", 1e-3, 1.0);
    if (lag.has("y_s")) cc.zmp_lag_y_s = lag.getDouble("y_s", 1e-3, 1.0);
    lag.getDouble("delay_s", 0.0, 0.0, 1.0);  // reported by the tool; nothing applies it yet
    lag.finish();
    auto stiffness = id.optionalChild("sole_stiffness");
    SoleStiffness mean = soleStiffnessFromElasticBlock(block);
    double vertical = 0.0, roll = 0.0, pitch = 0.0;
    int n_vertical = 0, n_roll = 0, n_pitch = 0;
    for (const char* side : {"left", "right"}) {
      auto foot = stiffness.optionalChild(side);
      if (foot.has("vertical_N_per_m")) vertical += foot.getDouble("vertical_N_per_m", 1.0, 1e9), ++n_vertical;
      if (foot.has("roll_Nm_per_rad")) roll += foot.getDouble("roll_Nm_per_rad", 1e-3, 1e7), ++n_roll;
      if (foot.has("pitch_Nm_per_rad")) pitch += foot.getDouble("pitch_Nm_per_rad", 1e-3, 1e7), ++n_pitch;
      foot.finish();
    }
    stiffness.finish();
    // One admittance model serves both feet: the mean of the two identified soles.
    if (n_vertical) mean.vertical_N_per_m = vertical / n_vertical;
    if (n_roll) mean.roll_Nm_per_rad = roll / n_roll;
    if (n_pitch) mean.pitch_Nm_per_rad = pitch / n_pitch;
    if (n_vertical || n_roll || n_pitch) {
      cc.stabilizer.admittance.stiffness_source = SoleStiffnessSource::Identified;
      cc.stabilizer.admittance.identified = mean;
    }
    id.optionalChild("fit_quality");     // for the reader, not the controller
    id.optionalChild("not_determined");
    id.finish();
  }

  if (world) world->readTopLevel(root, s);
  root.finish();
  return s;
}

}  // namespace softwalk
