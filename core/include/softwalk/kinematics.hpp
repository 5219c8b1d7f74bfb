// Floating-base kinematics of a URDF tree: forward kinematics, frame and COM Jacobians.
//
// Model / data split (as MuJoCo's mjModel / mjData):
//   KinematicModel  everything constant, built once from the URDF at init (tree
//                   topology, fixed joint placements, joint axes, link masses and local
//                   COMs, joint limits). Construction validates the URDF and throws.
//   KinematicData   the workspace of one evaluation (world poses of all frames, joint
//                   axes and anchors in world, subtree COMs). All buffers are sized by
//                   its constructor; it belongs to one model.
//   free functions  forwardKinematics(), frameJacobian(), ... are the real-time part:
//                   they never allocate, throw, lock or do I/O, and return false (leaving
//                   outputs untouched) when given arguments of the wrong size.
//
// Conventions
//   Frames       every URDF link is a frame, whether its parent joint is actuated or
//                fixed. A frame's pose is the URDF link frame (not its inertial frame).
//   Base         the floating base is the URDF root link; its pose in the world is an
//                input of forwardKinematics().
//   Order        frames are numbered depth-first from the base link (frame 0), the
//                children of a link taken in increasing order of their joint's name
//                (std::string comparison). Joints are numbered in the order of their
//                child frame, so a joint's index is always greater than its ancestors'.
//                This order is the controller's joint order (hal/types.hpp).
//   Joints       actuated joints are the URDF's 1-DOF joints: revolute, continuous
//                (position limits +-inf) and prismatic. Fixed joints only place frames.
//                Floating and planar joints are rejected. Mimic tags are ignored (each
//                such joint is an independent degree of freedom). Joint axes are
//                normalised.
//   Configuration  (base_pose_world, q): the pose of the base frame in the world and the
//                numJoints() joint positions [rad or m].
//   Velocity     v = [ v_base (3) ; w_base (3) ; qdot (numJoints) ], size nv():
//                  v_base  linear velocity of the base frame's origin, in world axes
//                  w_base  angular velocity of the base frame, in world axes
//                  qdot    joint velocities [rad/s or m/s]
//                so that d/dt p_base = v_base and d/dt R_base = skew(w_base) R_base.
//   Jacobians    6 x nv frame Jacobians have rows [ linear velocity of the frame origin
//                in world (3) ; angular velocity of the frame in world (3) ]; the COM
//                Jacobian is 3 x nv, the velocity of the whole-body COM in world.
//   Units        SI: m, kg, rad.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace softwalk {

struct RobotDescription;

class KinematicModel {
 public:
  enum class JointType : int { Revolute = 0, Prismatic = 1 };

  /// Parses the URDF file and builds the model with base_link as the floating base.
  /// base_link must be the URDF's root link; an empty string means "the root link".
  /// Throws std::runtime_error (file missing, unparsable URDF) or std::invalid_argument
  /// (unknown or non-root base link, floating/planar joints, zero axis, inverted
  /// limits, negative or non-finite values, a tree without mass), naming the source.
  static KinematicModel fromUrdfFile(const std::string& path, const std::string& base_link);
  /// Same from URDF text; error messages name the source as "<URDF string>".
  static KinematicModel fromUrdfString(const std::string& xml, const std::string& base_link);
  /// The robot's model: its URDF file with the description's corrections
  /// (RobotDescription::link_com_offset_m). Throws as fromUrdfFile().
  static KinematicModel fromRobot(const RobotDescription& robot);

  int numJoints() const { return static_cast<int>(joint_names_.size()); }
  int nv() const { return 6 + numJoints(); }
  int numFrames() const { return static_cast<int>(frame_names_.size()); }

  /// Index of a joint / frame by its URDF name, -1 if absent (init-time look-ups).
  int jointIndex(const std::string& name) const;
  int frameIndex(const std::string& name) const;
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  const std::vector<std::string>& frameNames() const { return frame_names_; }
  const std::string& baseFrameName() const { return frame_names_.front(); }

  /// Per joint, from the URDF <limit>: position limits [rad or m] (+-inf for continuous
  /// joints), velocity limit [rad/s or m/s] and effort limit [Nm or N] (+inf where the
  /// URDF gives none).
  const Eigen::VectorXd& jointLower() const { return joint_lower_; }
  const Eigen::VectorXd& jointUpper() const { return joint_upper_; }
  const Eigen::VectorXd& jointVelocityLimit() const { return joint_velocity_limit_; }
  const Eigen::VectorXd& jointEffortLimit() const { return joint_effort_limit_; }
  JointType jointType(int joint) const { return joint_type_[static_cast<size_t>(joint)]; }
  /// Frame moved by a joint (the joint's URDF child link).
  int jointFrame(int joint) const { return joint_frame_[static_cast<size_t>(joint)]; }

  /// Unit joint axis in the joint's frame (revolute: rotation axis; prismatic: direction).
  const Eigen::Vector3d& jointAxisLocal(int joint) const {
    return joint_axis_local_[static_cast<size_t>(joint)];
  }

  /// Parent frame of a frame, -1 for the base frame.
  int frameParent(int frame) const { return frame_parent_[static_cast<size_t>(frame)]; }
  /// Actuated joint between a frame and its parent, -1 for a fixed joint or the base.
  int frameJoint(int frame) const { return frame_joint_[static_cast<size_t>(frame)]; }
  /// Pose of a frame in its parent frame with its joint at zero (the URDF joint origin);
  /// identity for the base frame.
  const Eigen::Isometry3d& framePlacement(int frame) const {
    return frame_placement_[static_cast<size_t>(frame)];
  }
  double frameMass(int frame) const { return frame_mass_[static_cast<size_t>(frame)]; }
  /// Link COM in the link frame [m].
  const Eigen::Vector3d& frameComLocal(int frame) const {
    return frame_com_local_[static_cast<size_t>(frame)];
  }
  /// Rotational inertia about the link COM, in link-frame axes [kg m^2].
  const Eigen::Matrix3d& frameInertiaLocal(int frame) const {
    return frame_inertia_local_[static_cast<size_t>(frame)];
  }
  /// Mass of a frame's link plus all links below it [kg].
  double subtreeMass(int frame) const { return subtree_mass_[static_cast<size_t>(frame)]; }
  double totalMass() const { return subtree_mass_.front(); }

 private:
  KinematicModel() = default;
  static KinematicModel build(const std::string& xml, const std::string& base_link,
                              const std::string& source, const RobotDescription* corrections = nullptr);

  template <typename T>
  using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;

  std::vector<std::string> frame_names_;
  std::vector<int> frame_parent_;
  std::vector<int> frame_joint_;
  /// Pose of the frame in its parent frame when its joint is at zero (URDF joint origin).
  AlignedVector<Eigen::Isometry3d> frame_placement_;
  std::vector<double> frame_mass_;
  AlignedVector<Eigen::Vector3d> frame_com_local_;
  AlignedVector<Eigen::Matrix3d> frame_inertia_local_;
  std::vector<double> subtree_mass_;

  std::vector<std::string> joint_names_;
  std::vector<int> joint_frame_;
  std::vector<JointType> joint_type_;
  AlignedVector<Eigen::Vector3d> joint_axis_local_;  ///< unit axis in the child frame
  Eigen::VectorXd joint_lower_;
  Eigen::VectorXd joint_upper_;
  Eigen::VectorXd joint_velocity_limit_;
  Eigen::VectorXd joint_effort_limit_;
};

/// Workspace of the kinematic functions, sized for one model at construction. Written by
/// forwardKinematics(); the Jacobian and velocity functions read it. Read the results
/// through framePose() and centerOfMass(); the members are public to keep the data plain
/// (like mjData), not to be written by callers.
class KinematicData {
 public:
  explicit KinematicData(const KinematicModel& model);

  template <typename T>
  using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;

  int num_frames = 0;
  int num_joints = 0;
  Eigen::VectorXd q;                                   ///< joint positions of the last FK
  AlignedVector<Eigen::Isometry3d> frame_pose_world;   ///< per frame
  AlignedVector<Eigen::Vector3d> joint_axis_world;     ///< per joint, unit
  AlignedVector<Eigen::Vector3d> joint_anchor_world;   ///< per joint: child frame origin
  /// Per frame: sum over the links of its subtree of mass * COM position in world.
  AlignedVector<Eigen::Vector3d> subtree_mass_com_world;
  Eigen::Vector3d com_world = Eigen::Vector3d::Zero();
};

/// Forward kinematics: world poses of all frames, joint axes and anchors, subtree COMs
/// and the whole-body COM. Returns false (data untouched) if q does not have numJoints()
/// entries, data was sized for another model, or an input is not finite.
bool forwardKinematics(const KinematicModel& model, KinematicData& data,
                       const Eigen::Isometry3d& base_pose_world,
                       const Eigen::Ref<const Eigen::VectorXd>& q);

/// World pose of a frame after forwardKinematics(). frame must be a valid index.
inline const Eigen::Isometry3d& framePose(const KinematicData& data, int frame) {
  return data.frame_pose_world[static_cast<size_t>(frame)];
}

/// Whole-body COM in world [m] after forwardKinematics().
inline Eigen::Vector3d centerOfMass(const KinematicData& data) { return data.com_world; }

/// 6 x nv Jacobian of a frame (rows: origin linear velocity in world; angular velocity in
/// world). Returns false (J untouched) if frame is out of range or J is not 6 x nv.
bool frameJacobian(const KinematicModel& model, const KinematicData& data, int frame,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J);

/// 3 x nv Jacobian of the world velocity of a point rigidly attached to a frame, the
/// point given in that frame's coordinates (e.g. a sole corner, a contact point).
bool pointJacobian(const KinematicModel& model, const KinematicData& data, int frame,
                   const Eigen::Vector3d& point_in_frame,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J);

/// 3 x nv Jacobian of the whole-body COM velocity in world.
bool comJacobian(const KinematicModel& model, const KinematicData& data,
                 Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J);

/// Velocity of a frame for the generalized velocity v (size nv): [ origin linear
/// velocity in world ; angular velocity in world ], equal to frameJacobian() * v but
/// without forming J. Returns false (out untouched) on a bad frame index or size of v.
bool frameVelocity(const KinematicModel& model, const KinematicData& data, int frame,
                   const Eigen::Ref<const Eigen::VectorXd>& v,
                   Eigen::Matrix<double, 6, 1>& velocity_world);

/// Whole-body COM velocity in world for the generalized velocity v, equal to
/// comJacobian() * v without forming J.
bool comVelocity(const KinematicModel& model, const KinematicData& data,
                 const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Vector3d& com_vel_world);

/// Moves the result of forwardKinematics() rigidly to another base pose, as if it had
/// been computed there with the same q: every pose, axis, anchor and COM is mapped by
/// new_base_pose_world * old_base_pose_world^-1. A few rotations per frame instead of the
/// trigonometry and products of a new pass (same result to rounding). Returns false
/// (data untouched) if data belongs to another model or the pose is not finite.
bool moveBase(const KinematicModel& model, KinematicData& data,
              const Eigen::Isometry3d& new_base_pose_world);

/// Integrates the configuration over dt with the constant generalized velocity v in the
/// convention above: p_base += v_base dt, R_base = exp(skew(w_base) dt) R_base,
/// q += qdot dt (no joint-limit clamping). Returns false (nothing changed) on bad sizes.
bool integrateConfiguration(const KinematicModel& model, Eigen::Isometry3d& base_pose_world,
                            Eigen::Ref<Eigen::VectorXd> q,
                            const Eigen::Ref<const Eigen::VectorXd>& v, double dt);

}  // namespace softwalk
