// What the controller needs to know about a robot beyond its URDF: which frames are the
// soles, the ankle force sensors and the IMU, which joints make each leg, the half-sitting
// posture, the sole rectangle. Loaded from the robot YAML beside the URDF
// (config/robots/<robot>/robot.yaml, keys documented there); nothing about a particular
// robot is hard-coded in C++.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace softwalk {

enum class Side : int { Left = 0, Right = 1 };
inline constexpr std::array<Side, 2> kSides{Side::Left, Side::Right};
inline int index(Side s) { return static_cast<int>(s); }
inline Side other(Side s) { return s == Side::Left ? Side::Right : Side::Left; }
inline const char* toString(Side s) { return s == Side::Left ? "left" : "right"; }

/// The sole's contact rectangle, centred on the sole frame origin, axes along the sole
/// frame's x (forward) and y (left).
struct SoleGeometry {
  double half_length_m = 0.112;
  double half_width_m = 0.065;
  double friction = 0.7;
};

/// The soft sole the robot wears when a scenario asks for soft soles (robot YAML
/// `soft_sole:`; a scenario's `soles.*` keys override each value). The default is the
/// paper's foam on HRP-4 (section VI): E = 0.32 MPa, nu = 0.31, 30 mm.
struct SoftSoleMaterial {
  double young_modulus_Pa = 0.32e6;
  double poisson_ratio = 0.31;
  double thickness_m = 0.03;
};

/// Joint servo model used by the simulator (HRP-4 is position controlled: a stiff PD per
/// joint with rotor inertia reflected through the gear, and viscous friction).
struct ServoModel {
  double kp_Nm_per_rad = 3000.0;
  double kd_Nms_per_rad = 30.0;
  double armature_kgm2 = 0.1;
  double damping_Nms_per_rad = 1.0;
};

/// A frame the URDF does not have as a link: fixed on a link at an offset (robot YAML
/// `frames.<key>: {link, xyz_m, rpy_rad}`). The controller's model and the simulated robot
/// both add it to the URDF as a massless link `name` on a fixed joint (addFixedFrames()).
struct FixedFrame {
  std::string name;                        ///< the added link's name ("softwalk_<key>")
  std::string link;                        ///< the URDF link it is fixed to
  std::array<double, 3> xyz_m{0.0, 0.0, 0.0};    ///< origin in the link frame [m]
  std::array<double, 3> rpy_rad{0.0, 0.0, 0.0};  ///< orientation, URDF roll-pitch-yaw [rad]
  std::string source;  ///< where it was given, for messages ("frames.imu of robot.yaml")
};

struct PerSide {
  std::string left;
  std::string right;
  const std::string& operator[](Side s) const { return s == Side::Left ? left : right; }
};

struct RobotDescription {
  std::string name;            ///< e.g. "hrp4"
  std::string urdf_path;       ///< absolute path, resolved relative to the robot YAML
  std::string base_link;       ///< the floating-base link (pelvis)
  PerSide sole_frames;         ///< frame at the centre of each sole's contact surface, z up
  PerSide ft_sensor_frames;    ///< 6-axis F/T sensor frame of each ankle
  std::string imu_frame;       ///< IMU frame on the pelvis
  std::string torso_frame;     ///< kept upright by the whole-body kinematics
  /// Frames given as offsets on links (in the order of the frames keys); the frame names
  /// above then name these.
  std::vector<FixedFrame> fixed_frames;
  std::array<std::vector<std::string>, 2> leg_joints;  ///< hip to ankle, per Side index
  /// Half-sitting posture [rad]; joints not listed are at 0.
  std::vector<std::pair<std::string, double>> half_sitting;
  /// Corrections of the URDF's link centres of mass, link frame [m] (scenario key
  /// robot_com_offset_m): applied to the controller's model (KinematicModel::fromRobot) and
  /// the simulated robot alike, i.e. the robot is this, not the file.
  std::vector<std::pair<std::string, std::array<double, 3>>> link_com_offset_m;
  SoleGeometry sole;
  SoftSoleMaterial soft_sole;
  ServoModel servo_default;
  /// Per-joint servo overrides (joint name, model).
  std::vector<std::pair<std::string, ServoModel>> servo_overrides;

  const ServoModel& servoFor(const std::string& joint) const {
    for (const auto& [joint_name, model] : servo_overrides)
      if (joint_name == joint) return model;
    return servo_default;
  }
};

}  // namespace softwalk
