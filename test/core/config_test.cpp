// Configuration loading: the real files load, and each kind of bad input is rejected with
// one line that names the file, the key and what was expected.
#include "softwalk/config.hpp"
#include "softwalk/controller.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <unistd.h>

namespace softwalk {
namespace {

const std::string kConfigDir = SOFTWALK_CONFIG_DIR;
const std::string kRobotYaml = kConfigDir + "/robots/hrp4/robot.yaml";

class ConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/softwalk_config_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    for (const auto& f : files_) std::remove(f.c_str());
    ::rmdir(dir_.c_str());
  }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    files_.push_back(path);
    return path;
  }
  // A valid scenario with `extra` appended (or `timing_block` replaced).
  std::string scenario(const std::string& body) {
    return write("scenario.yaml", "name: test\nrobot: " + kRobotYaml + "\n" + body);
  }
  std::string dir_;
  std::vector<std::string> files_;
};

// Scenario files are read as softwalk-sim reads them: the controller's keys and the world's.
std::string errorOf(const std::string& path) {
  try {
    sim::loadSimScenario(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Config, RepositoryFilesLoad) {
  const sim::SimScenario s = sim::loadSimScenario(kConfigDir + "/scenarios/standing.yaml");
  EXPECT_EQ(s.name, "standing");
  EXPECT_DOUBLE_EQ(s.duration_s, 10.0);
  EXPECT_DOUBLE_EQ(s.timing.control_period_s, 0.005);
  EXPECT_EQ(s.robot.leg_joints[index(Side::Left)].size(), 6u);
  EXPECT_EQ(s.robot.leg_joints[index(Side::Right)].size(), 6u);
  EXPECT_FALSE(s.robot.half_sitting.empty());
  EXPECT_GT(s.robot.sole.half_length_m, s.robot.sole.half_width_m);
}

TEST(Config, WorldKeysGoToTheSimulatorAndTheSoleMaterialToBoth) {
  const sim::SimScenario s = sim::loadSimScenario(kConfigDir + "/scenarios/paper_gravel.yaml");
  EXPECT_EQ(s.world.terrain, sim::TerrainKind::Gravel);
  EXPECT_EQ(s.world.sole, sim::SoleKind::SoftPads);
  EXPECT_EQ(s.soles.kind, SoleKind::Soft);
  // The controller's stiffness model and the simulated pads are made of the same foam.
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.admittance.elastic.young_modulus_Pa, s.world.soft_sole.young_modulus_Pa);
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.admittance.elastic.thickness_m, s.world.soft_sole.thickness_m);
  EXPECT_DOUBLE_EQ(s.controller.control_period_s, s.timing.control_period_s);
  EXPECT_GT(s.world.timestep_s, 0.0);
}

TEST_F(ConfigFiles, ControllerLoaderAloneRefusesWorldKeys) {
  // Without the simulator's extension a world key is an unknown key, named with its line.
  const std::string path = scenario("duration_s: 1\nterrain: {kind: gravel}\n");
  try {
    loadScenario(path);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), path + ":4: terrain: unknown key")) << e.what();
  }
  EXPECT_EQ(errorOf(path), "");  // the simulator reads it
}

std::string errorWith(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    sim::loadSimScenario(path, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, OverridesChangeNestedKeysListElementsAndCreateMappings) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  const sim::SimScenario base = sim::loadSimScenario(gravel);
  const sim::SimScenario s = sim::loadSimScenario(
      gravel, {"walk.ssp_s=0.7", "controller.zmp_com.zmp_lag_s=0.05", "controller.zmp_com.poles[2]=-5",
               "controller.safety.max_tilt_deg=20", "duration_s=3"});
  EXPECT_DOUBLE_EQ(s.controller.walk.parameters.ssp_duration_s, 0.7);
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.zmp_com.zmp_lag_s, 0.05);
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.zmp_com.poles[2].real(), -5.0);
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.zmp_com.poles[0].real(), base.controller.stabilizer.zmp_com.poles[0].real());
  EXPECT_DOUBLE_EQ(s.controller.safety.max_tilt_deg, 20.0);  // a mapping the file lacks
  EXPECT_DOUBLE_EQ(s.duration_s, 3.0);
  // Keys not overridden are the file's.
  EXPECT_DOUBLE_EQ(s.controller.walk.parameters.dsp_duration_s, base.controller.walk.parameters.dsp_duration_s);
  // A value that is YAML: a whole list.
  const sim::SimScenario p = sim::loadSimScenario(gravel, {"controller.zmp_com.poles=[-1, -2, -3, -omega]"});
  EXPECT_DOUBLE_EQ(p.controller.stabilizer.zmp_com.poles[1].real(), -2.0);
}

TEST(Config, BadOverridesNameTheOverride) {
  const std::string standing = kConfigDir + "/scenarios/standing.yaml";
  std::string msg = errorWith(standing, {"duration_s=abc"});
  EXPECT_TRUE(contains(msg, "(--set duration_s): duration_s: expected a number")) << msg;
  msg = errorWith(standing, {"controller.zmp_com.zmp_lagg_s=0.1"});
  EXPECT_TRUE(contains(msg, "(--set controller.zmp_com.zmp_lagg_s)")) << msg;
  EXPECT_TRUE(contains(msg, "unknown key")) << msg;
  msg = errorWith(standing, {"no_equals_sign"});
  EXPECT_TRUE(contains(msg, "expected key.path=value")) << msg;
  msg = errorWith(standing, {"duration_s=[1"});
  EXPECT_TRUE(contains(msg, "malformed YAML value")) << msg;
  msg = errorWith(standing, {"duration_s[0]=1"});
  EXPECT_TRUE(contains(msg, "not an element of a list")) << msg;
  msg = errorWith(standing, {"a..b=1"});
  EXPECT_TRUE(contains(msg, "empty key")) << msg;
}

TEST(Config, PushesAndPlantKeysLoad) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  const sim::SimScenario s = sim::loadSimScenario(
      gravel, {"disturbances.pushes=[{at_s: 2.5, impulse_Ns: [1, 2, 3]}, "
               "{at: {step: 2, phase: dsp, fraction: 0.25}, body: l_ankle, impulse_Ns: [0, -10, 0], duration_s: 0.2}]",
               "plant={mass_scale: 1.1, link_mass_scale: {torso: 1.5}, com_offset_m: {torso: [0.03, -0.02, 0]}, "
               "sole_stiffness_scale: 0.5, servo_stiffness_scale: 0.5, servo_damping_scale: 2, friction_scale: 0.7}"});
  ASSERT_EQ(s.pushes.size(), 2u);
  EXPECT_EQ(s.pushes[0].trigger, sim::PushTrigger::Time);
  EXPECT_DOUBLE_EQ(s.pushes[0].at_s, 2.5);
  EXPECT_DOUBLE_EQ(s.pushes[0].impulse_Ns[2], 3.0);
  EXPECT_DOUBLE_EQ(s.pushes[0].duration_s, 0.1);  // the default
  EXPECT_TRUE(s.pushes[0].body.empty());           // the torso frame
  EXPECT_EQ(s.pushes[1].trigger, sim::PushTrigger::DoubleSupport);
  EXPECT_EQ(s.pushes[1].step, 2);
  EXPECT_DOUBLE_EQ(s.pushes[1].fraction, 0.25);
  EXPECT_EQ(s.pushes[1].body, "l_ankle");
  const sim::PlantOptions& p = s.world.plant;
  EXPECT_TRUE(p.perturbed());
  EXPECT_DOUBLE_EQ(p.mass_scale, 1.1);
  ASSERT_EQ(p.link_mass_scale.size(), 1u);
  EXPECT_EQ(p.link_mass_scale[0].first, "torso");
  ASSERT_EQ(p.com_offset_m.size(), 1u);
  EXPECT_DOUBLE_EQ(p.com_offset_m[0].second[1], -0.02);
  EXPECT_DOUBLE_EQ(p.friction_scale, 0.7);
  // The controller still reads the description's sole material.
  EXPECT_DOUBLE_EQ(s.controller.stabilizer.admittance.elastic.young_modulus_Pa, s.soles.young_modulus_Pa);
  EXPECT_FALSE(sim::loadSimScenario(gravel).world.plant.perturbed());
}

TEST(Config, StepAdjustmentKeysLoadAndAreOffByDefault) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  EXPECT_FALSE(sim::loadSimScenario(gravel).controller.step_adjustment.enabled);
  const sim::SimScenario s = sim::loadSimScenario(
      gravel, {"controller.step_adjustment={enabled: true, max_forward_m: 0.2, min_step_width_m: 0.12, "
               "early_touchdown: false, swing_retarget_s: 0.3, ankle_margin_m: 0.02}"});
  const StepAdjustmentConfig& a = s.controller.step_adjustment;
  EXPECT_TRUE(a.enabled);
  EXPECT_DOUBLE_EQ(a.max_forward_m, 0.2);
  EXPECT_DOUBLE_EQ(a.min_step_width_m, 0.12);
  EXPECT_FALSE(a.early_touchdown);
  EXPECT_DOUBLE_EQ(a.swing_retarget_s, 0.3);
  EXPECT_DOUBLE_EQ(a.ankle_margin_m, 0.02);
  EXPECT_DOUBLE_EQ(a.max_backward_m, StepAdjustmentConfig{}.max_backward_m);
  std::string msg = errorWith(gravel, {"controller.step_adjustment.max_forward_m=-1"});
  EXPECT_TRUE(contains(msg, "max_forward_m")) << msg;
  msg = errorWith(gravel, {"controller.step_adjustment.deadband_x_m=0.03"});
  EXPECT_TRUE(contains(msg, "unknown key")) << msg;
}

TEST(Config, ZmpLagAdaptationAndServoChangesLoad) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  const sim::SimScenario base = sim::loadSimScenario(gravel);
  EXPECT_FALSE(base.controller.zmp_lag_adaptation.enabled);
  EXPECT_TRUE(base.world.plant.servo_changes.empty());
  const sim::SimScenario s = sim::loadSimScenario(
      gravel, {"controller.zmp_lag_adaptation={enabled: true, design_ratio_x: 12, design_ratio_y: 8, min_s: 0.1, max_s: 0.9, "
               "max_log_rate_per_s: 0.5}",
               "plant={servo_stiffness_scale: 0.8, servo_changes: [{at_s: 8, stiffness_scale: 0.4}, "
               "{at_s: 12, stiffness_scale: 0.5, damping_scale: 0.5}]}"});
  const ZmpLagAdaptationConfig& a = s.controller.zmp_lag_adaptation;
  EXPECT_TRUE(a.enabled);
  EXPECT_DOUBLE_EQ(a.design_ratio_x, 12.0);
  EXPECT_DOUBLE_EQ(a.design_ratio_y, 8.0);
  EXPECT_DOUBLE_EQ(a.min_lag_s, 0.1);
  EXPECT_DOUBLE_EQ(a.max_lag_s, 0.9);
  EXPECT_DOUBLE_EQ(a.max_log_rate_per_s, 0.5);
  const auto& c = s.world.plant.servo_changes;
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].at_s, 8.0);
  EXPECT_DOUBLE_EQ(c[0].stiffness_scale, 0.4);
  EXPECT_DOUBLE_EQ(c[0].damping_scale, 1.0);  // the initial scale
  EXPECT_DOUBLE_EQ(c[1].damping_scale, 0.5);
  EXPECT_TRUE(s.world.plant.perturbed());
  std::string msg = errorWith(gravel, {"controller.zmp_lag_adaptation={min_s: 0.5, max_s: 0.2}"});
  EXPECT_TRUE(contains(msg, "zmp_lag_adaptation.min_s")) << msg;
  msg = errorWith(gravel, {"controller.zmp_lag_adaptation.gain=3"});
  EXPECT_TRUE(contains(msg, "unknown key")) << msg;
  // A rise of the servos past the initial ones is refused: the physics step was checked
  // against those.
  msg = errorWith(gravel, {"plant.servo_changes=[{at_s: 5, stiffness_scale: 1.5}]"});
  EXPECT_TRUE(contains(msg, "servo_changes[0].stiffness_scale")) << msg;
  msg = errorWith(gravel, {"plant.servo_changes=[{at_s: 5, stiffness_scale: 0.5}, {at_s: 2, stiffness_scale: 0.4}]"});
  EXPECT_TRUE(contains(msg, "servo_changes[1].at_s")) << msg;
}

TEST(Config, EstimatorYawSourceLoads) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  EXPECT_EQ(sim::loadSimScenario(gravel).controller.estimator.yaw_source, YawSource::Gyro);
  EXPECT_DOUBLE_EQ(sim::loadSimScenario(gravel).controller.estimator.gyro_heading_time_constant_s, 0.0);
  const sim::SimScenario anchor = sim::loadSimScenario(
      gravel, {"controller.estimator={yaw_source: anchor, gyro_heading_time_constant_s: 2}"});
  EXPECT_EQ(anchor.controller.estimator.yaw_source, YawSource::Anchor);
  EXPECT_DOUBLE_EQ(anchor.controller.estimator.gyro_heading_time_constant_s, 2.0);
  EXPECT_EQ(sim::loadSimScenario(gravel, {"controller.estimator.yaw_source=imu"}).controller.estimator.yaw_source,
            YawSource::Imu);
  std::string msg = errorWith(gravel, {"controller.estimator.yaw_source=compass"});
  EXPECT_TRUE(contains(msg, "controller.estimator.yaw_source")) << msg;
  EXPECT_TRUE(contains(msg, "gyro")) << msg;
  msg = errorWith(gravel, {"controller.estimator.gyro_heading_time_constant_s=-1"});
  EXPECT_TRUE(contains(msg, "gyro_heading_time_constant_s")) << msg;
}

TEST(Config, BadPushesAndPlantKeysAreNamed) {
  const std::string gravel = kConfigDir + "/scenarios/paper_gravel.yaml";
  std::string msg = errorWith(gravel, {"disturbances.pushes=[{at_s: 1, at: {step: 1}, impulse_Ns: [1, 0, 0]}]"});
  EXPECT_TRUE(contains(msg, "disturbances.pushes[0].at_s: expected either at_s or at")) << msg;
  msg = errorWith(gravel, {"disturbances.pushes=[{impulse_Ns: [1, 0, 0]}]"});
  EXPECT_TRUE(contains(msg, "got neither")) << msg;
  msg = errorWith(gravel, {"disturbances.pushes=[{at: {step: 1, phase: flight}, impulse_Ns: [1, 0, 0]}]"});
  EXPECT_TRUE(contains(msg, "disturbances.pushes[0].at.phase")) << msg;
  msg = errorWith(gravel, {"disturbances.pushes=[{at_s: 1, impulse_Ns: [1, 0]}]"});
  EXPECT_TRUE(contains(msg, "impulse_Ns: expected a list of 3 numbers")) << msg;
  msg = errorWith(kConfigDir + "/scenarios/standing.yaml", {"disturbances.pushes=[{at: {step: 0}, impulse_Ns: [1, 0, 0]}]"});
  EXPECT_TRUE(contains(msg, "a standing task")) << msg;
  msg = errorWith(gravel, {"plant.mass_scale=0"});
  EXPECT_TRUE(contains(msg, "plant.mass_scale: expected a number in [0.1, 10]")) << msg;
  msg = errorWith(gravel, {"plant.com_offset_m={torso: [0.1, x, 0]}"});
  EXPECT_TRUE(contains(msg, "plant.com_offset_m.torso")) << msg;
  msg = errorWith(gravel, {"plant.masss_scale=1"});
  EXPECT_TRUE(contains(msg, "unknown key")) << msg;
}

TEST_F(ConfigFiles, MissingFileNamesThePath) {
  const std::string msg = errorOf(dir_ + "/nope.yaml");
  EXPECT_TRUE(contains(msg, dir_ + "/nope.yaml")) << msg;
  EXPECT_TRUE(contains(msg, "no such file")) << msg;
}

TEST_F(ConfigFiles, MalformedYamlNamesFileAndLine) {
  const std::string path = write("bad.yaml", "name: test\nduration_s: [1, 2\n");
  const std::string msg = errorOf(path);
  EXPECT_TRUE(contains(msg, path)) << msg;
  EXPECT_TRUE(contains(msg, "malformed YAML")) << msg;
}

TEST_F(ConfigFiles, UnknownKeyIsRejected) {
  const std::string path = scenario("duration_s: 1\ntiming:\n  control_period: 0.005\n");
  const std::string msg = errorOf(path);
  EXPECT_TRUE(contains(msg, path + ":5")) << msg;  // the line of the bad key
  EXPECT_TRUE(contains(msg, "timing.control_period: unknown key")) << msg;
  EXPECT_TRUE(contains(msg, "control_period_s")) << msg;  // says what was expected
}

// Found by fuzz_config: a key holding a NUL or a newline was quoted as it was, and the
// one-line message became two lines (or was cut at the NUL where it was printed).
TEST_F(ConfigFiles, ControlCharactersQuotedFromTheFileAreEscaped) {
  const std::string path = scenario(std::string("duration_s: 1\ntiming:\n  \"ki\\0nd\\nx\": 1\n"));
  const std::string msg = errorOf(path);
  EXPECT_TRUE(contains(msg, "timing.ki\\x00nd\\x0ax: unknown key")) << msg;
  for (const char c : msg) EXPECT_GE(static_cast<unsigned char>(c), 0x20u) << msg;
  EXPECT_EQ(std::string(ConfigError("a\tb\x7f").what()), "a\\x09b\\x7f");
}

// Found by fuzz_config: a robot whose sole frame is not in its URDF made the walk's size
// scaling read the frame at index -1 (out of bounds) instead of refusing the robot.
TEST_F(ConfigFiles, ASoleFrameMissingFromTheUrdfIsNamed) {
  std::ifstream in(kRobotYaml);
  std::stringstream text;
  text << in.rdbuf();
  std::string robot = text.str();
  const auto replace = [&robot](const std::string& from, const std::string& to) {
    const size_t at = robot.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    robot.replace(at, from.size(), to);
  };
  replace("urdf: hrp4.urdf", "urdf: " + kConfigDir + "/robots/hrp4/hrp4.urdf");
  replace("right_sole: r_sole ", "right_sole: r_soleJ");
  const std::string robot_path = write("robot.yaml", robot);
  const std::string path = write("walk.yaml", "name: t\nrobot: " + robot_path +
                                                  "\nduration_s: 1\ntask:\n  kind: walk\nwalk:\n"
                                                  "  sizes_for_robot: " + kRobotYaml + "\n");
  const std::string msg = errorOf(path);
  EXPECT_TRUE(contains(msg, "r_soleJ")) << msg;
  EXPECT_TRUE(contains(msg, "sole frames are in their URDF")) << msg;
}

TEST_F(ConfigFiles, WrongTypeIsRejected) {
  const std::string msg = errorOf(scenario("duration_s: ten\n"));
  EXPECT_TRUE(contains(msg, "duration_s: expected a number")) << msg;
  EXPECT_TRUE(contains(msg, "\"ten\"")) << msg;
}

TEST_F(ConfigFiles, OutOfRangeIsRejected) {
  const std::string msg = errorOf(scenario("duration_s: -1\n"));
  EXPECT_TRUE(contains(msg, "duration_s: expected a number in [0, 3600]")) << msg;
}

TEST_F(ConfigFiles, MissingRequiredKeyIsRejected) {
  const std::string msg = errorOf(scenario("timing: {control_period_s: 0.005}\n"));
  EXPECT_TRUE(contains(msg, "duration_s: missing required key")) << msg;
}

TEST_F(ConfigFiles, ControlPeriodMustBeAMultipleOfThePhysicsStep) {
  const std::string msg =
      errorOf(scenario("duration_s: 1\ntiming: {control_period_s: 0.005, physics_step_s: 0.002}\n"));
  EXPECT_TRUE(contains(msg, "timing.control_period_s: expected an integer multiple")) << msg;
}

TEST_F(ConfigFiles, UnknownChoiceListsTheChoices) {
  const std::string msg = errorOf(scenario("duration_s: 1\nterrain: {kind: lava}\n"));
  EXPECT_TRUE(contains(msg, "terrain.kind: expected one of flat")) << msg;
  EXPECT_TRUE(contains(msg, "\"lava\"")) << msg;
}

TEST_F(ConfigFiles, MissingRobotFileIsRejected) {
  const std::string path = write("s.yaml", "name: t\nrobot: missing/robot.yaml\nduration_s: 1\n");
  const std::string msg = errorOf(path);
  EXPECT_TRUE(contains(msg, "robot: expected an existing robot YAML")) << msg;
}

TEST_F(ConfigFiles, RobotYamlErrorsNameTheRobotFile) {
  // A robot YAML with a leg of five joints: the error names that file and key.
  const std::string urdf = kConfigDir + "/robots/hrp4/hrp4.urdf";
  const std::string robot = write("robot.yaml",
      "name: r\nurdf: " + urdf + "\nbase_link: body\n"
      "frames: {left_sole: a, right_sole: b, left_ft_sensor: c, right_ft_sensor: d, imu: e, torso: f}\n"
      "leg_joints: {left: [A, B, C, D, E], right: [A, B, C, D, E, F]}\n"
      "sole: {half_length_m: 0.1, half_width_m: 0.05, friction: 0.7}\n");
  try {
    loadRobotDescription(robot);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(contains(msg, robot)) << msg;
    EXPECT_TRUE(contains(msg, "leg_joints.left: expected a list of 6 joint names")) << msg;
  }
}

TEST_F(ConfigFiles, RobotServoOverrideInheritsTheDefault) {
  const std::string urdf = kConfigDir + "/robots/hrp4/hrp4.urdf";
  const std::string robot = write("robot.yaml",
      "name: r\nurdf: " + urdf + "\nbase_link: body\n"
      "frames: {left_sole: a, right_sole: b, left_ft_sensor: c, right_ft_sensor: d, imu: e, torso: f}\n"
      "leg_joints: {left: [A, B, C, D, E, F], right: [A, B, C, D, E, F]}\n"
      "sole: {half_length_m: 0.1, half_width_m: 0.05, friction: 0.7}\n"
      "servo:\n  default: {kp_Nm_per_rad: 100, kd_Nms_per_rad: 2, armature_kgm2: 0.1, damping_Nms_per_rad: 1}\n"
      "  overrides:\n    B: {kp_Nm_per_rad: 50}\n");
  const RobotDescription d = loadRobotDescription(robot);
  EXPECT_DOUBLE_EQ(d.servoFor("A").kp_Nm_per_rad, 100.0);
  EXPECT_DOUBLE_EQ(d.servoFor("B").kp_Nm_per_rad, 50.0);
  EXPECT_DOUBLE_EQ(d.servoFor("B").kd_Nms_per_rad, 2.0);
}

// Without walk.step_width_m the plan takes the robot's own stance width (0 in the
// parameters, resolved against the half-sitting stance by makeFootstepPlan).
TEST_F(ConfigFiles, StepWidthDefaultsToTheRobotsStance) {
  const std::string walk = "duration_s: 5\ntask: {kind: walk}\nwalk: {steps: 2, step_length_m: 0.05";
  EXPECT_EQ(sim::loadSimScenario(scenario(walk + "}\n")).controller.walk.parameters.step_width_m, 0.0);
  EXPECT_DOUBLE_EQ(
      sim::loadSimScenario(scenario(walk + ", step_width_m: 0.2}\n")).controller.walk.parameters.step_width_m, 0.2);
  EXPECT_TRUE(contains(errorOf(scenario(walk + ", step_width_m: 0.0}\n")), "walk.step_width_m: expected a number in [0.05, 0.5]"))
      << errorOf(scenario(walk + ", step_width_m: 0.0}\n"));
}

// walk.sizes_for_robot: the scenario's sizes were written for that robot and scale by the
// half-sitting COM height ratio; the same robot gives exactly 1 (the paper's scenarios keep
// their numbers on HRP-4), a crouching one smaller steps.
TEST_F(ConfigFiles, WalkSizesScaleWithTheRobotTheyWereWrittenFor) {
  const std::string walk =
      "duration_s: 5\ntask: {kind: walk}\nwalk: {steps: 2, step_length_m: 0.06, swing_height_m: 0.04, "
      "sizes_for_robot: " + kRobotYaml;
  const sim::SimScenario same = sim::loadSimScenario(scenario(walk + "}\n"));
  EXPECT_EQ(same.controller.walk.size_scale, 1.0);
  EXPECT_EQ(same.controller.walk.parameters.step_length_m, 0.06);
  EXPECT_EQ(same.controller.walk.parameters.step_width_m, 0.0);  // still the robot's own stance
  EXPECT_EQ(same.controller.wpg.swing.apex_height_m, 0.04);

  // The same robot in a deeper crouch (knees 41.2 -> 70 deg, hips and ankles sharing it).
  std::string text;
  {
    std::ifstream in(kRobotYaml);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto replace = [&](const std::string& from, const std::string& to) {
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  };
  replace("urdf: hrp4.urdf", "urdf: " + kConfigDir + "/robots/hrp4/hrp4.urdf");
  replace("_KNEE_P: 41.2", "_KNEE_P: 70.0");
  replace("_HIP_P: -22.2", "_HIP_P: -36.6");
  replace("_ANKLE_P: -18.9", "_ANKLE_P: -33.4");
  const std::string crouch = write("crouch.yaml", text);
  const sim::SimScenario low = sim::loadSimScenario(
      write("low.yaml", "name: low\nrobot: " + crouch + "\n" + walk + "}\n"));
  const auto comHeight = [](const RobotDescription& robot) {
    const KinematicModel model = KinematicModel::fromRobot(robot);
    KinematicData kin(model);
    forwardKinematics(model, kin, Eigen::Isometry3d::Identity(), halfSittingPosture(model, robot));
    return centerOfMass(kin).z() - 0.5 * (framePose(kin, model.frameIndex(robot.sole_frames.left)).translation().z() +
                                          framePose(kin, model.frameIndex(robot.sole_frames.right)).translation().z());
  };
  const double k = comHeight(low.robot) / comHeight(loadRobotDescription(kRobotYaml));
  EXPECT_LT(k, 0.95);
  EXPECT_GT(k, 0.7);
  EXPECT_NEAR(low.controller.walk.size_scale, k, 1e-12);
  EXPECT_NEAR(low.controller.walk.parameters.step_length_m, 0.06 * k, 1e-12);
  EXPECT_NEAR(low.controller.wpg.swing.apex_height_m, 0.04 * k, 1e-12);

  const std::string error = errorOf(scenario(
      "duration_s: 5\ntask: {kind: walk}\nwalk: {steps: 2, sizes_for_robot: nowhere/robot.yaml}\n"));
  EXPECT_TRUE(contains(error, "walk.sizes_for_robot: expected an existing robot YAML")) << error;
}

// Soft soles are the robot's own (robot.yaml soft_sole:, the paper's foam if absent) unless
// the scenario gives a value; the controller's stiffness model and the simulated pads read
// the same material.
TEST_F(ConfigFiles, SoftSoleIsTheRobotsUnlessTheScenarioSaysOtherwise) {
  std::string robot_text;
  {
    std::ifstream in(kRobotYaml);
    robot_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // The HRP-4 file wears the paper's foam explicitly.
  EXPECT_DOUBLE_EQ(loadRobotDescription(kRobotYaml).soft_sole.young_modulus_Pa, 0.32e6);
  EXPECT_DOUBLE_EQ(loadRobotDescription(kRobotYaml).soft_sole.thickness_m, 0.03);
  // A robot with a thinner, stiffer sole, its URDF next to the test's copy of the YAML.
  const std::string marker = "soft_sole:";
  const size_t at = robot_text.find(marker);
  ASSERT_NE(at, std::string::npos);
  const size_t end = robot_text.find("\nservo:", at);
  ASSERT_NE(end, std::string::npos);
  std::string thin = robot_text.substr(0, at) +
                     "soft_sole: {young_modulus_MPa: 0.5, poisson_ratio: 0.3, thickness_m: 0.015}" +
                     robot_text.substr(end);
  const std::string urdf_line = "urdf: hrp4.urdf";
  ASSERT_NE(thin.find(urdf_line), std::string::npos);
  thin.replace(thin.find(urdf_line), urdf_line.size(), "urdf: " + kConfigDir + "/robots/hrp4/hrp4.urdf");
  const std::string robot = write("thin.yaml", thin);
  const std::string head = "name: t\nrobot: " + robot + "\nduration_s: 1\nsoles: {kind: soft";
  const sim::SimScenario own = sim::loadSimScenario(write("own.yaml", head + "}\n"));
  EXPECT_DOUBLE_EQ(own.soles.young_modulus_Pa, 0.5e6);
  EXPECT_DOUBLE_EQ(own.soles.poisson_ratio, 0.3);
  EXPECT_DOUBLE_EQ(own.soles.thickness_m, 0.015);
  EXPECT_DOUBLE_EQ(own.world.soft_sole.thickness_m, 0.015);
  EXPECT_DOUBLE_EQ(own.controller.stabilizer.admittance.elastic.thickness_m, 0.015);
  const sim::SimScenario given = sim::loadSimScenario(write("given.yaml", head + ", thickness_m: 0.02}\n"));
  EXPECT_DOUBLE_EQ(given.soles.thickness_m, 0.02);
  EXPECT_DOUBLE_EQ(given.soles.young_modulus_Pa, 0.5e6);  // the rest still the robot's
  EXPECT_DOUBLE_EQ(given.world.soft_sole.thickness_m, 0.02);
  // Out of range in the robot file: named there.
  thin.replace(thin.find("thickness_m: 0.015"), 18, "thickness_m: 0.5");
  const std::string bad = write("bad_sole.yaml", thin);
  const std::string error = errorOf(write("bad.yaml", "name: t\nrobot: " + bad + "\nduration_s: 1\n"));
  EXPECT_TRUE(contains(error, "soft_sole.thickness_m")) << error;
}

// A frame may be a URDF link or an offset on one: {link, xyz_m, rpy_rad} becomes a fixed
// frame "softwalk_<key>" that the frame names then refer to; its keys are checked by name.
TEST_F(ConfigFiles, RobotFramesMayBeOffsetsOnLinks) {
  const std::string urdf = kConfigDir + "/robots/hrp4/hrp4.urdf";
  const std::string head = "name: r\nurdf: " + urdf + "\nbase_link: body\n";
  const std::string rest =
      "leg_joints: {left: [A, B, C, D, E, F], right: [A, B, C, D, E, F]}\n"
      "sole: {half_length_m: 0.1, half_width_m: 0.05, friction: 0.7}\n";
  const std::string robot = write("robot.yaml", head +
      "frames:\n  left_sole: {link: L_FOOT_LINK, xyz_m: [0, 0, -0.038]}\n  right_sole: r_sole\n"
      "  left_ft_sensor: {link: L_FOOT_LINK}\n  right_ft_sensor: r_ankle_ft\n"
      "  imu: {link: body, xyz_m: [-0.03, 0, 0.1], rpy_rad: [0, 0, 3.14159]}\n  torso: torso\n" + rest);
  const RobotDescription d = loadRobotDescription(robot);
  ASSERT_EQ(d.fixed_frames.size(), 3u);
  EXPECT_EQ(d.sole_frames.left, "softwalk_left_sole");
  EXPECT_EQ(d.sole_frames.right, "r_sole");
  EXPECT_EQ(d.ft_sensor_frames.left, "softwalk_left_ft_sensor");
  EXPECT_EQ(d.imu_frame, "softwalk_imu");
  EXPECT_EQ(d.fixed_frames[0].link, "L_FOOT_LINK");
  EXPECT_DOUBLE_EQ(d.fixed_frames[0].xyz_m[2], -0.038);
  EXPECT_DOUBLE_EQ(d.fixed_frames[1].xyz_m[2], 0.0);  // defaults: no offset, no turn
  EXPECT_DOUBLE_EQ(d.fixed_frames[2].rpy_rad[2], 3.14159);
  EXPECT_TRUE(contains(d.fixed_frames[2].source, "frames.imu of " + robot)) << d.fixed_frames[2].source;

  const auto error = [&](const std::string& frames) {
    try {
      loadRobotDescription(write("bad.yaml", head + frames + rest));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string others = "  right_sole: r_sole\n  left_ft_sensor: l_ankle_ft\n  right_ft_sensor: r_ankle_ft\n"
                             "  imu: imu\n  torso: torso\n";
  std::string msg = error("frames:\n  left_sole: {xyz_m: [0, 0, 0]}\n" + others);
  EXPECT_TRUE(contains(msg, "frames.left_sole.link: missing required key")) << msg;
  msg = error("frames:\n  left_sole: {link: L_FOOT_LINK, xyz_m: [0, 0]}\n" + others);
  EXPECT_TRUE(contains(msg, "frames.left_sole.xyz_m: expected a list of 3 numbers")) << msg;
  msg = error("frames:\n  left_sole: {link: L_FOOT_LINK, rpy: [0, 0, 0]}\n" + others);
  EXPECT_TRUE(contains(msg, "frames.left_sole.rpy: unknown key")) << msg;
}

}  // namespace
}  // namespace softwalk
