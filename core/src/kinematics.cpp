#include "softwalk/kinematics.hpp"

#include "softwalk/robot_description.hpp"
#include "softwalk/urdf_edit.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace softwalk {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  Eigen::Quaterniond quat(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  T.linear() = quat.normalized().toRotationMatrix();
  return T;
}

bool isFinite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

std::string describe(const std::string& source) { return "URDF '" + source + "'"; }

// Shared part of the Jacobians of a point attached to `frame` (point_world in world):
// fills the linear rows (and the angular rows if J_angular is non-null) for the base and
// for every actuated joint on the path from the frame to the base; other columns are 0.
template <typename LinearBlock, typename AngularBlock>
void fillPointJacobian(const KinematicModel& model, const KinematicData& data, int frame,
                       const Eigen::Vector3d& point_world, LinearBlock&& J_linear,
                       AngularBlock* J_angular) {
  J_linear.setZero();
  const Eigen::Vector3d base_to_point = point_world - data.frame_pose_world[0].translation();
  // Base: v = v_base + w_base x (p - p_base) = v_base - skew(p - p_base) w_base.
  J_linear.template middleCols<3>(0).setIdentity();
  J_linear.template middleCols<3>(3) = -skew(base_to_point);
  if (J_angular != nullptr) {
    J_angular->setZero();
    J_angular->template middleCols<3>(3).setIdentity();
  }
  for (int f = frame; f > 0; f = model.frameParent(f)) {
    const int j = model.frameJoint(f);
    if (j < 0) continue;
    const auto ju = static_cast<size_t>(j);
    const Eigen::Vector3d& axis = data.joint_axis_world[ju];
    if (model.jointType(j) == KinematicModel::JointType::Revolute) {
      J_linear.col(6 + j) = axis.cross(point_world - data.joint_anchor_world[ju]);
      if (J_angular != nullptr) J_angular->col(6 + j) = axis;
    } else {
      J_linear.col(6 + j) = axis;
    }
  }
}

bool dataMatches(const KinematicModel& model, const KinematicData& data) {
  return data.num_frames == model.numFrames() && data.num_joints == model.numJoints();
}

}  // namespace

KinematicModel KinematicModel::fromUrdfFile(const std::string& path,
                                            const std::string& base_link) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("KinematicModel: cannot open URDF file '" + path + "'");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return build(buffer.str(), base_link, path);
}

KinematicModel KinematicModel::fromUrdfString(const std::string& xml,
                                              const std::string& base_link) {
  return build(xml, base_link, "<URDF string>");
}

KinematicModel KinematicModel::fromRobot(const RobotDescription& robot) {
  std::ifstream file(robot.urdf_path);
  if (!file) throw std::runtime_error("KinematicModel: cannot open URDF file '" + robot.urdf_path + "'");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return build(buffer.str(), robot.base_link, robot.urdf_path, &robot);
}

void applyLinkComOffsets(urdf::ModelInterface& model,
                         const std::vector<std::pair<std::string, std::array<double, 3>>>& offsets,
                         const std::string& what) {
  for (const auto& [name, offset] : offsets) {
    const auto it = model.links_.find(name);
    if (it == model.links_.end() || !it->second)
      throw std::invalid_argument(what + ": no link named \"" + name + "\" in the URDF");
    if (!it->second->inertial)
      throw std::invalid_argument(what + ": link \"" + name + "\" has no <inertial>");
    urdf::Vector3& origin = it->second->inertial->origin.position;
    origin.x += offset[0];
    origin.y += offset[1];
    origin.z += offset[2];
  }
}

void addFixedFrames(urdf::ModelInterface& model, const std::vector<FixedFrame>& frames,
                    const std::string& what) {
  for (const FixedFrame& f : frames) {
    const auto parent = model.links_.find(f.link);
    if (parent == model.links_.end() || !parent->second)
      throw std::invalid_argument(what + ": frame " + f.name + " (" + f.source + "): no link named \"" +
                                  f.link + "\" in the URDF");
    const std::string joint_name = f.name + "_fixed";
    if (model.links_.count(f.name) != 0)
      throw std::invalid_argument(what + ": frame " + f.name + " (" + f.source +
                                  "): the URDF already has a link of that name");
    if (model.joints_.count(joint_name) != 0)
      throw std::invalid_argument(what + ": frame " + f.name + " (" + f.source +
                                  "): the URDF already has a joint named \"" + joint_name + "\"");
    auto link = std::make_shared<urdf::Link>();
    link->name = f.name;
    auto joint = std::make_shared<urdf::Joint>();
    joint->name = joint_name;
    joint->type = urdf::Joint::FIXED;
    joint->parent_link_name = f.link;
    joint->child_link_name = f.name;
    joint->parent_to_joint_origin_transform.position = urdf::Vector3(f.xyz_m[0], f.xyz_m[1], f.xyz_m[2]);
    joint->parent_to_joint_origin_transform.rotation.setFromRPY(f.rpy_rad[0], f.rpy_rad[1], f.rpy_rad[2]);
    link->setParent(parent->second);
    link->parent_joint = joint;
    parent->second->child_joints.push_back(joint);
    parent->second->child_links.push_back(link);
    model.links_[f.name] = link;
    model.joints_[joint_name] = joint;
  }
}

KinematicModel KinematicModel::build(const std::string& xml, const std::string& base_link,
                                     const std::string& source, const RobotDescription* corrections) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  try {
    urdf_model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw std::runtime_error("KinematicModel: cannot parse " + describe(source) + ": " +
                             e.what());
  }
  if (!urdf_model || !urdf_model->getRoot())
    throw std::runtime_error("KinematicModel: cannot parse " + describe(source) +
                             " (urdfdom rejected it; its message is printed above)");

  if (corrections) {
    applyLinkComOffsets(*urdf_model, corrections->link_com_offset_m, "robot_com_offset_m");
    addFixedFrames(*urdf_model, corrections->fixed_frames, "robot description frames");
  }
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!base_link.empty()) {
    if (!urdf_model->getLink(base_link))
      throw std::invalid_argument("KinematicModel: base link '" + base_link +
                                  "' not found in " + describe(source));
    if (base_link != root->name)
      throw std::invalid_argument("KinematicModel: base link '" + base_link + "' of " +
                                  describe(source) + " is not the root of the URDF tree ('" +
                                  root->name + "'); only the root link can be the floating base");
  }

  KinematicModel model;
  // Depth-first from the root; children of a link in increasing order of joint name so
  // that the order does not depend on how urdfdom stores them.
  struct Pending {
    urdf::LinkConstSharedPtr link;
    int parent_frame;
  };
  std::vector<Pending> stack{{root, -1}};
  while (!stack.empty()) {
    const Pending item = stack.back();
    stack.pop_back();
    const urdf::Link& link = *item.link;
    const int frame = model.numFrames();
    model.frame_names_.push_back(link.name);
    model.frame_parent_.push_back(item.parent_frame);

    Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();
    int joint_index = -1;
    if (item.parent_frame >= 0) {
      const urdf::Joint& joint = *link.parent_joint;
      const std::string what = "joint '" + joint.name + "' of " + describe(source);
      placement = toIsometry(joint.parent_to_joint_origin_transform);
      if (!isFinite(placement))
        throw std::invalid_argument("KinematicModel: " + what + " has a non-finite origin");
      switch (joint.type) {
        case urdf::Joint::FIXED:
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
          if (!axis.allFinite() || axis.norm() < 1e-12)
            throw std::invalid_argument("KinematicModel: " + what + " has a zero axis");
          double lower = -kInf, upper = kInf, velocity = kInf, effort = kInf;
          if (joint.limits) {
            if (joint.type != urdf::Joint::CONTINUOUS) {
              lower = joint.limits->lower;
              upper = joint.limits->upper;
            }
            // urdfdom writes 0 for an absent velocity/effort attribute: no limit given.
            if (joint.limits->velocity > 0.0) velocity = joint.limits->velocity;
            if (joint.limits->effort > 0.0) effort = joint.limits->effort;
          }
          if (std::isnan(lower) || std::isnan(upper) || !(lower <= upper))
            throw std::invalid_argument("KinematicModel: " + what +
                                        " has a lower limit above its upper limit");
          joint_index = model.numJoints();
          model.joint_names_.push_back(joint.name);
          model.joint_frame_.push_back(frame);
          model.joint_type_.push_back(joint.type == urdf::Joint::PRISMATIC
                                          ? JointType::Prismatic
                                          : JointType::Revolute);
          model.joint_axis_local_.push_back(axis.normalized());
          model.joint_lower_.conservativeResize(joint_index + 1);
          model.joint_upper_.conservativeResize(joint_index + 1);
          model.joint_velocity_limit_.conservativeResize(joint_index + 1);
          model.joint_effort_limit_.conservativeResize(joint_index + 1);
          model.joint_lower_[joint_index] = lower;
          model.joint_upper_[joint_index] = upper;
          model.joint_velocity_limit_[joint_index] = velocity;
          model.joint_effort_limit_[joint_index] = effort;
          break;
        }
        case urdf::Joint::FLOATING:
          throw std::invalid_argument("KinematicModel: " + what +
                                      " is 'floating'; only the base may float, and it "
                                      "floats implicitly");
        case urdf::Joint::PLANAR:
          throw std::invalid_argument("KinematicModel: " + what +
                                      " is 'planar', which is not supported");
        default:
          throw std::invalid_argument("KinematicModel: " + what + " has an unknown type");
      }
    }
    model.frame_placement_.push_back(placement);
    model.frame_joint_.push_back(joint_index);

    double mass = 0.0;
    Eigen::Vector3d com_local = Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia_local = Eigen::Matrix3d::Zero();
    if (link.inertial) {
      const urdf::Inertial& in = *link.inertial;
      mass = in.mass;
      const Eigen::Isometry3d T_link_inertial = toIsometry(in.origin);
      com_local = T_link_inertial.translation();
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d& R = T_link_inertial.linear();
      inertia_local = R * I * R.transpose();
      if (!std::isfinite(mass) || mass < 0.0 || !isFinite(T_link_inertial) || !I.allFinite())
        throw std::invalid_argument("KinematicModel: link '" + link.name + "' of " +
                                    describe(source) +
                                    " has a negative or non-finite mass or inertial origin");
    }
    model.frame_mass_.push_back(mass);
    model.frame_com_local_.push_back(com_local);
    model.frame_inertia_local_.push_back(inertia_local);

    std::vector<urdf::JointSharedPtr> children = link.child_joints;
    // Pushed in decreasing name order so that they are popped in increasing order.
    std::sort(children.begin(), children.end(),
              [](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
                return a->name > b->name;
              });
    for (const urdf::JointSharedPtr& child_joint : children) {
      const urdf::LinkConstSharedPtr child = urdf_model->getLink(child_joint->child_link_name);
      if (!child)
        throw std::invalid_argument("KinematicModel: joint '" + child_joint->name + "' of " +
                                    describe(source) + " has no child link");
      stack.push_back({child, frame});
    }
  }

  // Children come after their parent, so one backward pass accumulates subtree masses.
  model.subtree_mass_ = model.frame_mass_;
  for (int f = model.numFrames() - 1; f > 0; --f)
    model.subtree_mass_[static_cast<size_t>(model.frame_parent_[static_cast<size_t>(f)])] +=
        model.subtree_mass_[static_cast<size_t>(f)];
  if (!(model.totalMass() > 0.0))
    throw std::invalid_argument("KinematicModel: " + describe(source) +
                                " has no mass (no link has an <inertial> with mass > 0)");
  return model;
}

int KinematicModel::jointIndex(const std::string& name) const {
  const auto it = std::find(joint_names_.begin(), joint_names_.end(), name);
  return it == joint_names_.end() ? -1 : static_cast<int>(it - joint_names_.begin());
}

int KinematicModel::frameIndex(const std::string& name) const {
  const auto it = std::find(frame_names_.begin(), frame_names_.end(), name);
  return it == frame_names_.end() ? -1 : static_cast<int>(it - frame_names_.begin());
}

KinematicData::KinematicData(const KinematicModel& model)
    : num_frames(model.numFrames()),
      num_joints(model.numJoints()),
      q(Eigen::VectorXd::Zero(model.numJoints())),
      frame_pose_world(static_cast<size_t>(model.numFrames()), Eigen::Isometry3d::Identity()),
      joint_axis_world(static_cast<size_t>(model.numJoints()), Eigen::Vector3d::UnitZ()),
      joint_anchor_world(static_cast<size_t>(model.numJoints()), Eigen::Vector3d::Zero()),
      subtree_mass_com_world(static_cast<size_t>(model.numFrames()), Eigen::Vector3d::Zero()) {}

bool forwardKinematics(const KinematicModel& model, KinematicData& data,
                       const Eigen::Isometry3d& base_pose_world,
                       const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!dataMatches(model, data) || q.size() != model.numJoints() || !q.allFinite() ||
      !isFinite(base_pose_world))
    return false;
  data.q = q;
  data.frame_pose_world[0] = base_pose_world;
  data.subtree_mass_com_world[0] =
      model.frameMass(0) * (base_pose_world * model.frameComLocal(0));
  for (int f = 1; f < model.numFrames(); ++f) {
    const auto fu = static_cast<size_t>(f);
    const Eigen::Isometry3d& parent_pose =
        data.frame_pose_world[static_cast<size_t>(model.frameParent(f))];
    Eigen::Isometry3d& pose = data.frame_pose_world[fu];
    pose = parent_pose * model.framePlacement(f);
    const int j = model.frameJoint(f);
    if (j >= 0) {
      const auto ju = static_cast<size_t>(j);
      const Eigen::Vector3d& axis_local = model.jointAxisLocal(j);
      // The joint frame is the child frame at q = 0: its axis in world is unchanged by
      // the joint's own motion (rotation about it, or translation along it).
      data.joint_axis_world[ju] = pose.linear() * axis_local;
      data.joint_anchor_world[ju] = pose.translation();
      if (model.jointType(j) == KinematicModel::JointType::Revolute) {
        pose.linear() = pose.linear() * Eigen::AngleAxisd(q[j], axis_local).toRotationMatrix();
      } else {
        pose.translation() += q[j] * data.joint_axis_world[ju];
      }
    }
    data.subtree_mass_com_world[fu] = model.frameMass(f) * (pose * model.frameComLocal(f));
  }
  for (int f = model.numFrames() - 1; f > 0; --f)
    data.subtree_mass_com_world[static_cast<size_t>(model.frameParent(f))] +=
        data.subtree_mass_com_world[static_cast<size_t>(f)];
  data.com_world = data.subtree_mass_com_world[0] / model.totalMass();
  return true;
}

bool moveBase(const KinematicModel& model, KinematicData& data,
              const Eigen::Isometry3d& new_base_pose_world) {
  if (!dataMatches(model, data) || !isFinite(new_base_pose_world)) return false;
  const Eigen::Isometry3d& old_base = data.frame_pose_world[0];
  const Eigen::Matrix3d R = new_base_pose_world.linear() * old_base.linear().transpose();
  const Eigen::Vector3d t = new_base_pose_world.translation() - R * old_base.translation();
  for (int f = 1; f < model.numFrames(); ++f) {
    Eigen::Isometry3d& pose = data.frame_pose_world[static_cast<size_t>(f)];
    pose.linear() = R * pose.linear();
    pose.translation() = R * pose.translation() + t;
    // sum m c over the subtree maps as m_sub (R c + t).
    Eigen::Vector3d& mc = data.subtree_mass_com_world[static_cast<size_t>(f)];
    mc = R * mc + model.subtreeMass(f) * t;
  }
  data.frame_pose_world[0] = new_base_pose_world;
  data.subtree_mass_com_world[0] = R * data.subtree_mass_com_world[0] + model.totalMass() * t;
  for (int j = 0; j < model.numJoints(); ++j) {
    const auto ju = static_cast<size_t>(j);
    data.joint_axis_world[ju] = R * data.joint_axis_world[ju];
    data.joint_anchor_world[ju] = R * data.joint_anchor_world[ju] + t;
  }
  data.com_world = data.subtree_mass_com_world[0] / model.totalMass();
  return true;
}

bool frameJacobian(const KinematicModel& model, const KinematicData& data, int frame,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  if (!dataMatches(model, data) || frame < 0 || frame >= model.numFrames() ||
      J.cols() != model.nv())
    return false;
  auto J_angular = J.bottomRows<3>();
  fillPointJacobian(model, data, frame, data.frame_pose_world[static_cast<size_t>(frame)].translation(),
                    J.topRows<3>(), &J_angular);
  return true;
}

bool pointJacobian(const KinematicModel& model, const KinematicData& data, int frame,
                   const Eigen::Vector3d& point_in_frame,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J) {
  if (!dataMatches(model, data) || frame < 0 || frame >= model.numFrames() ||
      J.cols() != model.nv())
    return false;
  using NoAngular = Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>>;
  fillPointJacobian(model, data, frame,
                    data.frame_pose_world[static_cast<size_t>(frame)] * point_in_frame, J,
                    static_cast<NoAngular*>(nullptr));
  return true;
}

bool comJacobian(const KinematicModel& model, const KinematicData& data,
                 Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic>> J) {
  if (!dataMatches(model, data) || J.cols() != model.nv()) return false;
  const double inv_mass = 1.0 / model.totalMass();
  J.leftCols<3>().setIdentity();
  J.middleCols<3>(3) = -skew(data.com_world - data.frame_pose_world[0].translation());
  // A joint moves its child's subtree rigidly, so the COM moves by (m_sub / M) times the
  // velocity of the subtree's COM point: axis x (c_sub - anchor) or axis.
  for (int j = 0; j < model.numJoints(); ++j) {
    const auto ju = static_cast<size_t>(j);
    const int f = model.jointFrame(j);
    const double m_sub = model.subtreeMass(f);
    const Eigen::Vector3d& axis = data.joint_axis_world[ju];
    if (model.jointType(j) == KinematicModel::JointType::Revolute) {
      J.col(6 + j) = inv_mass * axis.cross(data.subtree_mass_com_world[static_cast<size_t>(f)] -
                                           m_sub * data.joint_anchor_world[ju]);
    } else {
      J.col(6 + j) = (m_sub * inv_mass) * axis;
    }
  }
  return true;
}

bool frameVelocity(const KinematicModel& model, const KinematicData& data, int frame,
                   const Eigen::Ref<const Eigen::VectorXd>& v,
                   Eigen::Matrix<double, 6, 1>& velocity_world) {
  if (!dataMatches(model, data) || frame < 0 || frame >= model.numFrames() ||
      v.size() != model.nv())
    return false;
  const Eigen::Vector3d& p = data.frame_pose_world[static_cast<size_t>(frame)].translation();
  const Eigen::Vector3d w_base = v.segment<3>(3);
  Eigen::Vector3d linear = v.head<3>() + w_base.cross(p - data.frame_pose_world[0].translation());
  Eigen::Vector3d angular = w_base;
  for (int f = frame; f > 0; f = model.frameParent(f)) {
    const int j = model.frameJoint(f);
    if (j < 0) continue;
    const auto ju = static_cast<size_t>(j);
    const Eigen::Vector3d& axis = data.joint_axis_world[ju];
    const double qdot = v[6 + j];
    if (model.jointType(j) == KinematicModel::JointType::Revolute) {
      linear += qdot * axis.cross(p - data.joint_anchor_world[ju]);
      angular += qdot * axis;
    } else {
      linear += qdot * axis;
    }
  }
  velocity_world << linear, angular;
  return true;
}

bool comVelocity(const KinematicModel& model, const KinematicData& data,
                 const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Vector3d& com_vel_world) {
  if (!dataMatches(model, data) || v.size() != model.nv()) return false;
  const Eigen::Vector3d w_base = v.segment<3>(3);
  Eigen::Vector3d vel =
      v.head<3>() + w_base.cross(data.com_world - data.frame_pose_world[0].translation());
  const double inv_mass = 1.0 / model.totalMass();
  for (int j = 0; j < model.numJoints(); ++j) {
    const auto ju = static_cast<size_t>(j);
    const int f = model.jointFrame(j);
    const double m_sub = model.subtreeMass(f);
    const Eigen::Vector3d& axis = data.joint_axis_world[ju];
    const double qdot = v[6 + j];
    if (model.jointType(j) == KinematicModel::JointType::Revolute) {
      vel += (qdot * inv_mass) * axis.cross(data.subtree_mass_com_world[static_cast<size_t>(f)] -
                                            m_sub * data.joint_anchor_world[ju]);
    } else {
      vel += (qdot * m_sub * inv_mass) * axis;
    }
  }
  com_vel_world = vel;
  return true;
}

bool integrateConfiguration(const KinematicModel& model, Eigen::Isometry3d& base_pose_world,
                            Eigen::Ref<Eigen::VectorXd> q,
                            const Eigen::Ref<const Eigen::VectorXd>& v, double dt) {
  if (q.size() != model.numJoints() || v.size() != model.nv()) return false;
  base_pose_world.translation() += dt * v.head<3>();
  const Eigen::Vector3d rotation_vector = dt * v.segment<3>(3);
  const double angle = rotation_vector.norm();
  if (angle > 0.0) {
    base_pose_world.linear() =
        Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix() *
        base_pose_world.linear();
  }
  q += dt * v.tail(model.numJoints());
  return true;
}

}  // namespace softwalk
