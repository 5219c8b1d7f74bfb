// softwalk-robot-setup: a lab's URDF -> a documented robot.yaml (the format of
// config/robots/hrp4/robot.yaml), and a check that the result stands and walks in the
// simulator. docs/robot_setup.md says what is found, what is guessed and what to check.
//
// The analysis works on the project's own kinematic model (KinematicModel::fromUrdfFile)
// and reads from urdfdom only what the model does not keep: the links' collision shapes
// (for the soles) and their visual shapes (for the size a link's inertia should have).
#pragma once

#include "softwalk/robot_description.hpp"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace softwalk::setup {

/// A URDF the tool cannot turn into a robot description, or a bad argument: the message
/// names the file, the link or key, and what was expected. The executable exits with 2.
class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SetupOptions {
  std::string urdf_path;
  std::string name;                   ///< empty: the URDF's robot name
  double knee_deg = 40.0;             ///< half-sitting knee bend
  std::optional<double> com_height_m; ///< instead of the knee bend: COM height above the soles
  /// Lateral distance between the sole centres at half-sitting [m]; unset: their q = 0 spacing.
  std::optional<double> stance_width_m;
  double friction = 0.7;
};

/// A frame of robot.yaml `frames:`: a URDF link, or an offset on a link ({link, xyz_m, rpy_rad}).
struct FrameProposal {
  std::string link;
  bool offset = false;
  Eigen::Vector3d xyz_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();
  std::string comment;  ///< what it is and where it came from
  std::string guess;    ///< non-empty: what to check on the real robot
};

struct ServoProposal {
  std::string joint;
  ServoModel servo;
  double effort_Nm = 0.0;             ///< URDF effort limit (inf if none)
  double reflected_inertia_kgm2 = 0;  ///< links beyond the joint about its axis, at half-sitting
  double stance_inertia_kgm2 = 0;     ///< leg joints: the rest of the robot about it, foot planted
  double gravity_torque_Nm = 0.0;     ///< static load in double support at half-sitting
  double load_torque_Nm = 0.0;        ///< leg joints: the whole weight on its sole, single support
};

struct InertiaIssue {
  std::string link;
  std::string problem;     ///< what is implausible
  std::string suggestion;  ///< a plausible value
};

/// Euler stability of the proposed servos (sim/world checkEulerStability: 2 b + a <= 3).
struct StabilityFigure {
  double step_s = 0.0;
  bool kd_in_actuator = true;  ///< false: kd as joint damping (implicit, b = 0)
  double two_b_plus_a = 0.0;
  std::string worst_joint;
};

struct RobotProposal {
  std::string name;
  std::string urdf_path;  ///< as given
  std::string base_link;
  std::array<std::string, 2> foot_link;  ///< per Side index: the link carrying the sole
  std::array<std::vector<std::string>, 2> leg_joints;
  std::array<FrameProposal, 2> sole;
  std::array<FrameProposal, 2> ft_sensor;
  FrameProposal imu;
  FrameProposal torso;
  double sole_half_length_m = 0.0;
  double sole_half_width_m = 0.0;
  double friction = 0.7;
  std::string sole_source;  ///< which geometry made the rectangle
  /// Every actuated joint's half-sitting angle [rad], model order.
  std::vector<std::pair<std::string, double>> half_sitting_rad;
  double knee_rad = 0.0;
  double com_height_m = 0.0;       ///< above the soles, at half-sitting
  /// Proposed soft-sole thickness [m] (the paper's foam): 30 mm, thinner on a narrow sole
  /// so that one sole's roll stiffness stays at least kMinRollStiffnessPerMgh m g h.
  double soft_sole_thickness_m = 0.03;
  double soft_sole_roll_Nm_per_rad = 0.0;  ///< at that thickness
  double stance_width_m = 0.0;     ///< lateral distance between the sole centres
  double com_minus_soles_x_m = 0.0;
  double total_mass_kg = 0.0;
  std::vector<std::string> upper_body_clamped;  ///< joints whose limits exclude 0
  ServoModel servo_default;
  std::vector<std::pair<std::string, ServoModel>> servo_overrides;
  std::vector<ServoProposal> servo_details;  ///< every joint, model order
  std::vector<StabilityFigure> stability;
  std::vector<InertiaIssue> inertia_issues;
  std::vector<std::string> warnings;  ///< printed and written into the YAML
};

/// The whole analysis: structure, frames, half-sitting, servos, inertia checks. Throws
/// SetupError.
RobotProposal proposeRobot(const SetupOptions& options);

/// The servo rule in one line, for the YAML's comment and the docs.
std::string servoRuleText();

/// The robot YAML text. `out_path` is where it will be written: the urdf key is relative
/// to its folder.
std::string robotYaml(const RobotProposal& proposal, const std::string& out_path);

/// proposeRobot + robotYaml + write the file; `force` allows overwriting. Prints the
/// warnings and a summary on `log`. Throws SetupError.
RobotProposal writeRobotSetup(const SetupOptions& options, const std::string& out_path, bool force,
                              std::ostream& log);

// ---- --check ---------------------------------------------------------------------------

struct CheckOptions {
  std::string robot_yaml;
  std::string sim_path;    ///< softwalk-sim
  std::string config_dir;  ///< the folder holding scenarios/standing.yaml and paper_flat.yaml
  double standing_s = 10.0;
  int walk_steps = 4;
};

/// One simulator run of the check.
struct CheckRun {
  std::string what;  ///< "standing 10 s", "paper_flat walk, 4 steps"
  int exit_code = -1;
  bool passed = false;
  bool fell = false;
  bool completed = false;
  double sim_time_s = 0.0;
  double max_tilt_deg = 0.0;
  double com_error_rms_m = 0.0;
  int steps_completed = 0;
  std::string diagnosis;  ///< what failed and which key to look at
};

/// Runs both scenarios, prints a verdict on `out`. Returns 0 (both pass), 1 (a run
/// failed), 2 (usage or configuration error: the message on `err`).
int runCheck(const CheckOptions& options, std::ostream& out, std::ostream& err,
             std::vector<CheckRun>* runs = nullptr);

/// The verdict of one run from its summary JSON text and exit code (exposed for tests).
CheckRun judgeRun(const std::string& what, bool walk, int expected_steps, int exit_code,
                  const std::string& summary_json);

/// softwalk-sim beside the executable at `self_path` (../sim/softwalk-sim, or
/// ../../sim/softwalk-sim), empty if absent.
std::string findSimulatorBeside(const std::string& self_path);

}  // namespace softwalk::setup
