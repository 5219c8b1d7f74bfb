// Robot YAML -> RobotDescription (schema: config/robots/hrp4/robot.yaml).
#include "softwalk/config.hpp"
#include "softwalk/yaml_reader.hpp"

#include <array>
#include <cmath>

namespace softwalk {

namespace {

constexpr double kPi = 3.14159265358979323846;

ServoModel readServo(config::YamlReader r, const ServoModel& base) {
  ServoModel s;
  s.kp_Nm_per_rad = r.getDouble("kp_Nm_per_rad", base.kp_Nm_per_rad, 0.0, 1e7);
  s.kd_Nms_per_rad = r.getDouble("kd_Nms_per_rad", base.kd_Nms_per_rad, 0.0, 1e6);
  s.armature_kgm2 = r.getDouble("armature_kgm2", base.armature_kgm2, 0.0, 1e3);
  s.damping_Nms_per_rad = r.getDouble("damping_Nms_per_rad", base.damping_Nms_per_rad, 0.0, 1e6);
  r.finish();
  return s;
}

}  // namespace

RobotDescription loadRobotDescription(const std::string& path) {
  auto root = config::YamlReader::loadFile(path);
  RobotDescription d;
  d.name = root.getString("name");
  const std::string urdf = root.getString("urdf");
  d.urdf_path = config::resolvePath(config::directoryOf(path), urdf);
  if (!config::fileExists(d.urdf_path)) {
    root.fail("urdf", "an existing URDF file (relative to the robot YAML)",
              "\"" + urdf + "\" (" + d.urdf_path + " does not exist)");
  }
  d.base_link = root.getString("base_link");

  // Each frame: a URDF link name, or {link, xyz_m, rpy_rad}: a frame fixed on that link
  // (many URDFs have no sole or F/T link), added to the URDF as link "softwalk_<key>".
  auto frames = root.child("frames");
  const auto frame = [&](const std::string& key) -> std::string {
    if (!frames.hasMapping(key)) return frames.getString(key);
    auto f = frames.child(key);
    FixedFrame ff;
    ff.name = "softwalk_" + key;
    ff.source = frames.keyPath(key) + " of " + path;
    ff.link = f.getString("link");
    ff.xyz_m = f.getVector3("xyz_m", ff.xyz_m, 10.0, "(m, in the link frame)");
    ff.rpy_rad = f.getVector3("rpy_rad", ff.rpy_rad, 2.0 * kPi, "(rad, URDF roll-pitch-yaw)");
    f.finish();
    d.fixed_frames.push_back(ff);
    return ff.name;
  };
  d.sole_frames.left = frame("left_sole");
  d.sole_frames.right = frame("right_sole");
  d.ft_sensor_frames.left = frame("left_ft_sensor");
  d.ft_sensor_frames.right = frame("right_ft_sensor");
  d.imu_frame = frame("imu");
  d.torso_frame = frame("torso");
  frames.finish();

  auto legs = root.child("leg_joints");
  d.leg_joints[index(Side::Left)] = legs.getStringList("left");
  d.leg_joints[index(Side::Right)] = legs.getStringList("right");
  for (Side s : kSides) {
    if (d.leg_joints[index(s)].size() != 6) {
      legs.fail(toString(s), "a list of 6 joint names (hip to ankle)",
                std::to_string(d.leg_joints[index(s)].size()) + " names");
    }
  }
  legs.finish();

  auto posture = root.optionalChild("half_sitting_deg");
  for (const auto& joint : posture.keys()) {
    const double deg = posture.getDouble(joint, -360.0, 360.0);
    d.half_sitting.emplace_back(joint, deg * kPi / 180.0);
  }
  posture.finish();

  auto sole = root.child("sole");
  d.sole.half_length_m = sole.getDouble("half_length_m", 0.01, 1.0);
  d.sole.half_width_m = sole.getDouble("half_width_m", 0.01, 1.0);
  d.sole.friction = sole.getDouble("friction", 0.05, 5.0);
  sole.finish();

  auto soft = root.optionalChild("soft_sole");
  const SoftSoleMaterial paper;
  d.soft_sole.young_modulus_Pa =
      1e6 * soft.getDouble("young_modulus_MPa", paper.young_modulus_Pa / 1e6, 1e-3, 1e3);
  d.soft_sole.poisson_ratio = soft.getDouble("poisson_ratio", paper.poisson_ratio, 0.0, 0.499);
  d.soft_sole.thickness_m = soft.getDouble("thickness_m", paper.thickness_m, 1e-3, 0.1);
  soft.finish();

  auto servo = root.optionalChild("servo");
  if (servo.has("default")) d.servo_default = readServo(servo.child("default"), ServoModel{});
  auto overrides = servo.optionalChild("overrides");
  for (const auto& joint : overrides.keys()) {
    d.servo_overrides.emplace_back(joint, readServo(overrides.child(joint), d.servo_default));
  }
  overrides.finish();
  servo.finish();

  root.finish();
  return d;
}

}  // namespace softwalk
