// Whole-body kinematics: weighted, damped, box-constrained Gauss-Newton (Levenberg-
// Marquardt). The algorithm and its reasons are in whole_body_ik.hpp.
#include "softwalk/whole_body_ik.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace softwalk {
namespace {

// Rows of the stacked task system A dx ~ b.
constexpr int kRowsFoot = 6;
constexpr int kRowCom = 12;
constexpr int kRowTorso = 15;
constexpr int kRowPelvis = 18;
constexpr int kRowsHigh = 15;  // feet and COM: the part of E that sets the damping

int rowFoot(int side) { return kRowsFoot * side; }

// log(R_des R^T) as a rotation vector in world: the rotation that takes the current
// orientation to the desired one. Via the quaternion (sign chosen for the short way),
// exact up to pi and smooth near zero.
Eigen::Vector3d rotationError(const Eigen::Matrix3d& R_des, const Eigen::Matrix3d& R) {
  Eigen::Quaterniond dq(R_des * R.transpose());
  if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
  const double s = dq.vec().norm();
  if (s < 1e-12) return 2.0 * dq.vec();
  return (2.0 * std::atan2(s, dq.w()) / s) * dq.vec();
}

bool finiteIsometry(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

// A sole target's turn from one tick to the next above which its term of the first guess
// is learnt (1 mrad): below it, what the guess misses is mostly other terms.
constexpr double kMinLearnedTurn2 = 1e-6;

// The small rotation from R_old to R_new as a rotation vector in world, to first order:
// the skew part of R_new R_old^T (sin of the angle; the predictor needs no more).
Eigen::Vector3d smallRotation(const Eigen::Matrix3d& R_new, const Eigen::Matrix3d& R_old) {
  const Eigen::Matrix3d M = R_new * R_old.transpose();
  return 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
}

void requireFinite(double v, const char* name) {
  if (!std::isfinite(v))
    throw std::invalid_argument(std::string("WholeBodyIkConfig.") + name + " must be finite");
}

void requireNonNegative(double v, const char* name) {
  requireFinite(v, name);
  if (v < 0.0)
    throw std::invalid_argument(std::string("WholeBodyIkConfig.") + name + " must be >= 0");
}

void requirePositive(double v, const char* name) {
  requireFinite(v, name);
  if (!(v > 0.0))
    throw std::invalid_argument(std::string("WholeBodyIkConfig.") + name + " must be > 0");
}

void validate(const WholeBodyIkConfig& c) {
  if (c.max_iterations < 1)
    throw std::invalid_argument("WholeBodyIkConfig.max_iterations must be >= 1");
  if (c.max_damping_retries < 0)
    throw std::invalid_argument("WholeBodyIkConfig.max_damping_retries must be >= 0");
  if (c.max_active_set_iterations < 1)
    throw std::invalid_argument("WholeBodyIkConfig.max_active_set_iterations must be >= 1");
  requirePositive(c.position_tolerance_m, "position_tolerance_m");
  requirePositive(c.orientation_tolerance_rad, "orientation_tolerance_rad");
  requireNonNegative(c.step_tolerance, "step_tolerance");
  requireNonNegative(c.min_step, "min_step");
  requireNonNegative(c.foot_position_weight_contact, "foot_position_weight_contact");
  requireNonNegative(c.foot_orientation_weight_contact, "foot_orientation_weight_contact");
  requireNonNegative(c.foot_position_weight_swing, "foot_position_weight_swing");
  requireNonNegative(c.foot_orientation_weight_swing, "foot_orientation_weight_swing");
  for (int k = 0; k < 3; ++k) {
    requireNonNegative(c.com_weight[k], "com_weight");
    requireNonNegative(c.torso_orientation_weight[k], "torso_orientation_weight");
    requireNonNegative(c.pelvis_orientation_weight[k], "pelvis_orientation_weight");
  }
  requireNonNegative(c.posture_weight, "posture_weight");
  requireNonNegative(c.leg_posture_weight, "leg_posture_weight");
  // A positive floor keeps H + lambda I positive definite whatever the weights.
  requirePositive(c.damping_min, "damping_min");
  requireNonNegative(c.damping_error_gain, "damping_error_gain");
  requirePositive(c.dt_s, "dt_s");
  requirePositive(c.velocity_limit_scale, "velocity_limit_scale");
  requireNonNegative(c.position_limit_margin_rad, "position_limit_margin_rad");
  if (c.closed_form_max_iterations < 1)
    throw std::invalid_argument("WholeBodyIkConfig.closed_form_max_iterations must be >= 1");
}

}  // namespace

Eigen::Matrix3d uprightOrientationBetween(const Eigen::Matrix3d& left_sole_world,
                                          const Eigen::Matrix3d& right_sole_world) {
  // Mean of the unit headings rather than of the yaw angles: no wrap-around at +-pi.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Vector2d first = Eigen::Vector2d::UnitX();
  bool have_first = false;
  for (const Eigen::Matrix3d* R : {&left_sole_world, &right_sole_world}) {
    const Eigen::Vector2d heading(R->coeff(0, 0), R->coeff(1, 0));
    const double n = heading.norm();
    if (!(n > 1e-9) || !std::isfinite(n)) continue;  // sole x axis vertical: no heading
    if (!have_first) {
      first = heading / n;
      have_first = true;
    }
    sum += heading / n;
  }
  // Opposite headings have no mean: keep the left one.
  const Eigen::Vector2d h = sum.norm() > 1e-9 ? sum : first;
  return Eigen::AngleAxisd(std::atan2(h.y(), h.x()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

void WholeBodyIk::init(const KinematicModel& model, const RobotDescription& robot,
                       const WholeBodyIkConfig& config) {
  validate(config);
  const int nj = model.numJoints();
  const int nv = model.nv();

  std::array<int, 2> soles{};
  for (Side s : kSides) {
    const std::string& name = robot.sole_frames[s];
    const int f = model.frameIndex(name);
    if (f < 0)
      throw std::invalid_argument("WholeBodyIk: " + std::string(toString(s)) + " sole frame '" +
                                  name + "' is not a frame of the kinematic model");
    soles[static_cast<size_t>(index(s))] = f;
  }
  const int torso = model.frameIndex(robot.torso_frame);
  if (torso < 0)
    throw std::invalid_argument("WholeBodyIk: torso frame '" + robot.torso_frame +
                                "' is not a frame of the kinematic model");

  Eigen::VectorXd lower = model.jointLower().array() + config.position_limit_margin_rad;
  Eigen::VectorXd upper = model.jointUpper().array() - config.position_limit_margin_rad;
  for (int j = 0; j < nj; ++j) {
    if (!(lower[j] <= upper[j]))
      throw std::invalid_argument("WholeBodyIk: position_limit_margin_rad leaves no range for joint '" +
                                  model.jointNames()[static_cast<size_t>(j)] + "'");
  }

  Eigen::VectorXd weights = Eigen::VectorXd::Constant(nj, config.posture_weight);
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> is_leg =
      Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1>::Zero(nj);
  std::array<std::array<int, 6>, 2> leg_joint{};
  std::string why_not;
  for (Side s : kSides) {
    const auto& names = robot.leg_joints[static_cast<size_t>(index(s))];
    if (names.size() != 6 && why_not.empty())
      why_not = std::string(toString(s)) + " leg has " + std::to_string(names.size()) +
                " joints, the closed form needs 6";
    for (size_t k = 0; k < names.size(); ++k) {
      const std::string& name = names[k];
      const int j = model.jointIndex(name);
      if (j < 0)
        throw std::invalid_argument("WholeBodyIk: " + std::string(toString(s)) + " leg joint '" +
                                    name + "' is not a joint of the kinematic model");
      weights[j] = config.leg_posture_weight;
      is_leg[j] = 1;
      if (k < 6) leg_joint[static_cast<size_t>(index(s))][k] = j;
    }
  }

  // Half-sitting, projected into the limits: the posture target must be reachable.
  Eigen::VectorXd half_sitting = Eigen::VectorXd::Zero(nj);
  for (const auto& [name, angle] : robot.half_sitting) {
    const int j = model.jointIndex(name);
    if (j < 0)
      throw std::invalid_argument("WholeBodyIk: half-sitting joint '" + name +
                                  "' is not a joint of the kinematic model");
    if (!std::isfinite(angle))
      throw std::invalid_argument("WholeBodyIk: half-sitting angle of '" + name + "' is not finite");
    half_sitting[j] = angle;
  }
  half_sitting = half_sitting.cwiseMax(lower).cwiseMin(upper);

  Eigen::VectorXd max_step(nj);
  for (int j = 0; j < nj; ++j) {
    const double vmax = model.jointVelocityLimit()[j];
    // A URDF velocity of 0 means "not given" for many exporters: no limit then.
    max_step[j] = (config.limit_joint_velocity && std::isfinite(vmax) && vmax > 0.0)
                      ? vmax * config.velocity_limit_scale * config.dt_s
                      : std::numeric_limits<double>::infinity();
  }

  // Everything validated: commit.
  model_ = &model;
  config_ = config;
  nv_ = nv;
  nj_ = nj;
  sole_frame_ = soles;
  torso_frame_ = torso;
  half_sitting_ = half_sitting;
  lower_ = lower;
  upper_ = upper;
  max_step_ = max_step;
  posture_weight_ = weights;
  row_sqrt_weight_.setZero();

  data_.emplace(model);
  J6_.setZero(6, nv);
  J3_.setZero(3, nv);
  A_.setZero(21, nv);
  b_.setZero();
  e_.setZero();
  H_.setZero(nv, nv);
  M_.setZero(nv, nv);
  g_.setZero(nv);
  rhs_.setZero(nv);
  dx_.setZero(nv);
  lo_.setZero(nj);
  hi_.setZero(nj);
  box_lo_.setZero(nj);
  box_hi_.setZero(nj);
  active_.setZero(nj);
  q_start_.setZero(nj);
  q_cur_.setZero(nj);
  q_trial_.setZero(nj);
  leg_cos_sin_.setZero(2 * nj);
  posture_err_.setZero(nj);
  // Sized here so that the tick's compute() never allocates. Not by moving in LLT(nv):
  // Eigen 3.4's sizing constructor leaves its ComputationInfo uninitialised and the move
  // copies it (UndefinedBehaviorSanitizer: not a valid value for 'ComputationInfo').
  llt_.compute(Eigen::MatrixXd::Identity(nv, nv));
  initClosedForm(robot, leg_joint, is_leg, why_not);
}

void WholeBodyIk::initClosedForm(const RobotDescription& robot,
                                 const std::array<std::array<int, 6>, 2>& leg_joint,
                                 const Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1>& is_leg,
                                 std::string why_not) {
  closed_form_ = false;
  have_last_ = false;
  leg_joint_ = leg_joint;
  is_leg_ = is_leg;
  if (!config_.closed_form_legs && why_not.empty()) why_not = "disabled (closed_form_legs: false)";
  if (config_.leg_posture_weight > 0.0 && why_not.empty())
    why_not = "the legs carry a posture term (leg_posture_weight > 0): the feet and the COM are "
              "then traded against it, which only the numerical solve does";
  for (Side s : kSides) {
    if (!why_not.empty()) break;
    const auto k = static_cast<size_t>(index(s));
    std::string why;
    if (!leg_ik_[k].init(*model_, leg_joint_[k], sole_frame_[k], &why))
      why_not = std::string(toString(s)) + " leg (" + robot.leg_joints[k].front() + " .. " +
                robot.leg_joints[k].back() + "): " + why;
  }
  if (why_not.empty()) {
    // The leg subtrees (frames are numbered depth-first: a subtree is a contiguous run)
    // and the slot of every frame in the leg pose buffer.
    leg_frames_.clear();
    std::vector<int> slot_of(static_cast<size_t>(model_->numFrames()), -1);
    for (size_t k = 0; k < 2; ++k) {
      const int root = model_->jointFrame(leg_joint_[k][0]);
      leg_root_frame_[k] = root;
      leg_frames_begin_[k] = leg_frames_.size();
      for (int f = root; f < model_->numFrames(); ++f) {
        int a = f;
        while (a > root) a = model_->frameParent(a);
        if (a != root) break;
        const int j = model_->frameJoint(f);
        if (j >= 0 && !is_leg_[j]) {
          why_not = std::string(toString(kSides[k])) + " leg subtree holds joint '" +
                    model_->jointNames()[static_cast<size_t>(j)] + "', which is not a leg joint";
          break;
        }
        LegFrame lf;
        lf.frame = f;
        lf.slot = static_cast<int>(leg_frames_.size());
        lf.parent_slot = f == root ? -1 - static_cast<int>(k) : slot_of[static_cast<size_t>(model_->frameParent(f))];
        lf.joint = j;
        lf.mass = model_->frameMass(f);
        if (j >= 0) {
          const Eigen::Vector3d& u = model_->jointAxisLocal(j);
          for (int i = 0; i < 3; ++i)
            if (std::abs(std::abs(u[i]) - 1.0) < 1e-15) {
              lf.axis = i;
              lf.axis_sign = u[i] > 0.0 ? 1.0 : -1.0;
            }
        }
        slot_of[static_cast<size_t>(f)] = lf.slot;
        leg_frames_.push_back(lf);
      }
      leg_sole_slot_[k] = slot_of[static_cast<size_t>(sole_frame_[k])];
      if (leg_sole_slot_[k] < 0 && why_not.empty())
        why_not = std::string(toString(kSides[k])) + " sole frame is not below the leg's first joint";
      for (int f = torso_frame_; f > 0; f = model_->frameParent(f))
        if (f == root && why_not.empty()) why_not = "the torso frame is in a leg";
    }
    leg_frames_begin_[2] = leg_frames_.size();
    leg_pose_.assign(leg_frames_.size(), Eigen::Isometry3d::Identity());
    for (size_t k = 0; k < 2; ++k) {
      leg_mass_[k] = 0.0;
      for (size_t i = leg_frames_begin_[k]; i < leg_frames_begin_[k + 1]; ++i) leg_mass_[k] += leg_frames_[i].mass;
    }
    upper_mass_ = model_->totalMass() - leg_mass_[0] - leg_mass_[1];
    upper_q_ = half_sitting_;
    upper_valid_ = false;
  }
  closed_form_why_not_ = why_not;
  if (!why_not.empty()) return;

  // Each leg's dL/dp at half-sitting with the feet fixed, by central differences: the
  // start of the Broyden estimates (and where they return if they degenerate).
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  forwardKinematics(*model_, *data_, base, half_sitting_);
  WholeBodyIkTargets feet;
  for (int s = 0; s < 2; ++s)
    feet.sole_pose_world[static_cast<size_t>(s)] = framePose(*data_, sole_frame_[static_cast<size_t>(s)]);
  constexpr double kStep = 1e-4;
  for (int a = 0; a < 3; ++a) {
    std::array<std::array<Eigen::Vector3d, 2>, 2> mc;  // [sign][leg]
    for (int sign = 0; sign < 2; ++sign) {
      base.translation() = Eigen::Vector3d::Zero();
      base.translation()[a] = sign == 0 ? -kStep : kStep;
      q_cur_ = half_sitting_;
      if (!placeLegs(feet, base) || !forwardKinematics(*model_, *data_, base, q_cur_)) {
        closed_form_why_not_ = "the legs cannot reach half-sitting's feet 0.1 mm away";
        return;
      }
      for (size_t k = 0; k < 2; ++k)
        mc[static_cast<size_t>(sign)][k] = data_->subtree_mass_com_world[static_cast<size_t>(leg_root_frame_[k])];
    }
    for (size_t k = 0; k < 2; ++k) leg_jac_init_[k].col(a) = (mc[1][k] - mc[0][k]) / (2.0 * kStep);
  }
  // Each leg's dL/dtheta for a small turn of its sole target about the sole origin, and
  // of the pelvis about its origin (the feet held), in pelvis axes: the predictor's terms
  // for the targets' orientations, which move a little every tick (the admittance turns
  // the stance soles), kept at their half-sitting values.
  for (int a = 0; a < 3; ++a) {
    std::array<std::array<Eigen::Vector3d, 2>, 2> sole_turn;    // [sign][leg]
    std::array<std::array<Eigen::Vector3d, 2>, 2> pelvis_turn;  // [sign][leg]
    for (int sign = 0; sign < 2; ++sign) {
      const Eigen::Matrix3d turn(Eigen::AngleAxisd(sign == 0 ? -kStep : kStep, Eigen::Vector3d::Unit(a)));
      for (size_t k = 0; k < 2; ++k) {
        WholeBodyIkTargets turned = feet;
        turned.sole_pose_world[k].linear() = turn * feet.sole_pose_world[k].linear();
        base = Eigen::Isometry3d::Identity();
        q_cur_ = half_sitting_;
        if (!placeLegs(turned, base) || !forwardKinematics(*model_, *data_, base, q_cur_)) {
          closed_form_why_not_ = "the legs cannot reach half-sitting's feet turned by 0.1 mrad";
          return;
        }
        sole_turn[static_cast<size_t>(sign)][k] =
            data_->subtree_mass_com_world[static_cast<size_t>(leg_root_frame_[k])];
      }
      base = Eigen::Isometry3d::Identity();
      base.linear() = turn;
      q_cur_ = half_sitting_;
      if (!placeLegs(feet, base) || !forwardKinematics(*model_, *data_, base, q_cur_)) {
        closed_form_why_not_ = "the legs cannot reach half-sitting's feet with the pelvis turned by 0.1 mrad";
        return;
      }
      for (size_t k = 0; k < 2; ++k)
        pelvis_turn[static_cast<size_t>(sign)][k] =
            data_->subtree_mass_com_world[static_cast<size_t>(leg_root_frame_[k])];
    }
    for (size_t k = 0; k < 2; ++k) {
      leg_sole_turn_jac_init_[k].col(a) = (sole_turn[1][k] - sole_turn[0][k]) / (2.0 * kStep);
      leg_pelvis_turn_jac_[k].col(a) = (pelvis_turn[1][k] - pelvis_turn[0][k]) / (2.0 * kStep);
    }
  }
  leg_jac_ = leg_jac_init_;
  leg_sole_turn_jac_ = leg_sole_turn_jac_init_;
  if (!(std::abs(pelvisComMatrix().determinant()) > 1e-3 * std::pow(model_->totalMass(), 3))) {
    closed_form_why_not_ = "the COM does not follow the pelvis at half-sitting (dc/dp singular)";
    return;
  }
  com_matrix_init_det_ = pelvisComMatrix().determinant();
  closed_form_ = true;
}

bool WholeBodyIk::evaluate(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                           const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                           double& cost, double& cost_high) {
  if (!forwardKinematics(*model_, *data_, base, q)) return false;
  return evaluateErrors(targets, q_ref, base, q, cost, cost_high);
}

bool WholeBodyIk::evaluateErrors(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                                 const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                                 double& cost, double& cost_high) {
  const KinematicData& data = *data_;
  return taskErrors(targets, q_ref, base, q,
                    {&framePose(data, sole_frame_[0]), &framePose(data, sole_frame_[1])},
                    framePose(data, torso_frame_).linear(), data.com_world, cost, cost_high);
}

bool WholeBodyIk::taskErrors(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                             const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                             const std::array<const Eigen::Isometry3d*, 2>& sole_pose,
                             const Eigen::Matrix3d& torso_orientation, const Eigen::Vector3d& com,
                             double& cost, double& cost_high) {
  for (int s = 0; s < 2; ++s) {
    const Eigen::Isometry3d& X = *sole_pose[static_cast<size_t>(s)];
    const Eigen::Isometry3d& X_des = targets.sole_pose_world[static_cast<size_t>(s)];
    e_.segment<3>(rowFoot(s)) = X_des.translation() - X.translation();
    e_.segment<3>(rowFoot(s) + 3) = rotationError(X_des.linear(), X.linear());
  }
  e_.segment<3>(kRowCom) = targets.com_pos_world - com;
  e_.segment<3>(kRowTorso) = rotationError(targets.torso_orientation_world, torso_orientation);
  e_.segment<3>(kRowPelvis) = rotationError(targets.pelvis_orientation_world, base.linear());
  b_ = row_sqrt_weight_.cwiseProduct(e_);
  posture_err_ = q_ref - q;
  cost_high = 0.5 * e_.head<kRowsHigh>().squaredNorm();
  cost = 0.5 * (b_.squaredNorm() +
                posture_weight_.dot(posture_err_.cwiseAbs2()));
  return std::isfinite(cost);
}

bool WholeBodyIk::highPriorityConverged() const {
  const double tol_p = config_.position_tolerance_m;
  const double tol_r = config_.orientation_tolerance_rad;
  for (int s = 0; s < 2; ++s) {
    if (e_.segment<3>(rowFoot(s)).norm() > tol_p) return false;
    if (e_.segment<3>(rowFoot(s) + 3).norm() > tol_r) return false;
  }
  return e_.segment<3>(kRowCom).norm() <= tol_p;
}

void WholeBodyIk::buildJacobians() {
  const KinematicData& data = *data_;
  // Rows are scaled by the square roots of the weights: A^T A is then the weighted
  // Gauss-Newton Hessian of E.
  for (int s = 0; s < 2; ++s) {
    frameJacobian(*model_, data, sole_frame_[static_cast<size_t>(s)], J6_);
    for (int r = 0; r < 6; ++r)
      A_.row(rowFoot(s) + r) = row_sqrt_weight_[rowFoot(s) + r] * J6_.row(r);
  }
  comJacobian(*model_, data, J3_);
  for (int r = 0; r < 3; ++r) A_.row(kRowCom + r) = row_sqrt_weight_[kRowCom + r] * J3_.row(r);
  frameJacobian(*model_, data, torso_frame_, J6_);
  for (int r = 0; r < 3; ++r)
    A_.row(kRowTorso + r) = row_sqrt_weight_[kRowTorso + r] * J6_.row(3 + r);
  // The pelvis is the base: its angular velocity is v[3..6) itself.
  A_.middleRows<3>(kRowPelvis).setZero();
  for (int r = 0; r < 3; ++r) A_(kRowPelvis + r, 3 + r) = row_sqrt_weight_[kRowPelvis + r];

  H_.noalias() = A_.transpose() * A_;
  H_.diagonal().tail(nj_) += posture_weight_;
  g_.noalias() = A_.transpose() * b_;
  g_.tail(nj_) += posture_weight_.cwiseProduct(posture_err_);
}

int WholeBodyIk::solveBox(double lambda) {
  // minimise 1/2 dx^T (H + lambda I) dx - g^T dx  s.t.  lo <= dq <= hi (base free).
  // Active set with the system kept at full size: a joint fixed at a bound gets an
  // identity row and column, its bound on the right-hand side, and its column moved to
  // the right-hand side of the others.
  // The active set starts from the previous step's (reset each tick in solve()): joints
  // on a bound tend to stay there, and a wrong guess is released by the sign check.
  constexpr double kViolation = 1e-12;
  int factorizations = 0;
  for (int pass = 0; pass < config_.max_active_set_iterations; ++pass) {
    M_ = H_;
    M_.diagonal().array() += lambda;
    rhs_ = g_;
    for (int j = 0; j < nj_; ++j) {
      if (active_[j] == 0) continue;
      const int i = 6 + j;
      const double v = active_[j] > 0 ? hi_[j] : lo_[j];
      rhs_.noalias() -= v * M_.col(i);
      M_.row(i).setZero();
      M_.col(i).setZero();
      M_(i, i) = 1.0;
      rhs_[i] = v;
    }
    llt_.compute(M_);
    ++factorizations;
    if (llt_.info() != Eigen::Success) {
      dx_.setZero();
      return factorizations;
    }
    dx_ = llt_.solve(rhs_);
    if (!dx_.allFinite()) {
      dx_.setZero();
      return factorizations;
    }

    bool changed = false;
    for (int j = 0; j < nj_; ++j) {
      if (active_[j] != 0) continue;
      const double d = dx_[6 + j];
      if (d < lo_[j] - kViolation) {
        active_[j] = -1;
        changed = true;
      } else if (d > hi_[j] + kViolation) {
        active_[j] = 1;
        changed = true;
      }
    }
    if (!changed) {
      // KKT sign check: release a bound that the quadratic model would rather leave.
      for (int j = 0; j < nj_; ++j) {
        if (active_[j] == 0) continue;
        const int i = 6 + j;
        const double grad = H_.row(i).dot(dx_) + lambda * dx_[i] - g_[i];
        if ((active_[j] < 0 && grad < 0.0) || (active_[j] > 0 && grad > 0.0)) {
          active_[j] = 0;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  // Whatever the loop reached, the step is feasible.
  dx_.tail(nj_) = dx_.tail(nj_).cwiseMax(lo_).cwiseMin(hi_);
  return factorizations;
}

bool WholeBodyIk::placeLegs(const WholeBodyIkTargets& targets, const Eigen::Isometry3d& base) {
  const Eigen::Isometry3d world_to_base = base.inverse(Eigen::Isometry);
  for (size_t k = 0; k < 2; ++k) {
    const std::array<int, 6>& joints = leg_joint_[k];
    double q_near[6];
    double q_leg[6];
    double cos_sin[12];
    for (int i = 0; i < 6; ++i) q_near[i] = q_cur_[joints[static_cast<size_t>(i)]];
    if (leg_ik_[k].solve(world_to_base * targets.sole_pose_world[k], q_near, q_leg, cos_sin) !=
        LegIkStatus::Ok)
      return false;
    for (int i = 0; i < 6; ++i) {
      const int j = joints[static_cast<size_t>(i)];
      q_cur_[j] = q_leg[i];
      leg_cos_sin_[2 * j] = cos_sin[2 * i];
      leg_cos_sin_[2 * j + 1] = cos_sin[2 * i + 1];
    }
  }
  return true;
}

void WholeBodyIk::legKinematics(const Eigen::Isometry3d& base) {
  // Forward kinematics of the two leg subtrees only (everything else is rigid with the
  // base this tick): their frames' poses and each leg's mass-weighted COM. The subtrees
  // hold leg joints only (init), whose cos and sin placeLegs() has just written.
  for (size_t leg = 0; leg < 2; ++leg) {
    Eigen::Vector3d mc = Eigen::Vector3d::Zero();
    for (size_t n = leg_frames_begin_[leg]; n < leg_frames_begin_[leg + 1]; ++n) {
      const LegFrame& lf = leg_frames_[n];
      const Eigen::Isometry3d& parent =
          lf.parent_slot < 0 ? leg_parent_in_base_[static_cast<size_t>(-1 - lf.parent_slot)]
                             : leg_pose_[static_cast<size_t>(lf.parent_slot)];
      Eigen::Isometry3d& pose = leg_pose_[static_cast<size_t>(lf.slot)];
      pose = (lf.parent_slot < 0 ? base * parent : parent) * model_->framePlacement(lf.frame);
      if (lf.joint >= 0) {
        if (lf.axis >= 0) {
          // About a signed coordinate axis of the joint frame (the usual URDF case): only
          // the two other columns turn, R [.. a b ..] -> [.. c a + s b, -s a + c b ..].
          const double c = leg_cos_sin_[2 * lf.joint];
          const double s = lf.axis_sign * leg_cos_sin_[2 * lf.joint + 1];
          const int i = (lf.axis + 1) % 3;
          const int k = (lf.axis + 2) % 3;
          const Eigen::Vector3d a = pose.linear().col(i);
          const Eigen::Vector3d b = pose.linear().col(k);
          pose.linear().col(i) = c * a + s * b;
          pose.linear().col(k) = c * b - s * a;
        } else {
          pose.linear() = pose.linear() *
                          Eigen::AngleAxisd(q_cur_[lf.joint], model_->jointAxisLocal(lf.joint)).toRotationMatrix();
        }
      }
      if (lf.mass > 0.0) mc += lf.mass * (pose * model_->frameComLocal(lf.frame));
    }
    leg_mass_com_world_[leg] = mc;
  }
}

bool WholeBodyIk::refreshUpperBody(const Eigen::VectorXd& q_ref) {
  // The base, the trunk, the arms and the head move rigidly with the base at the
  // posture: their mass-weighted COM and the torso orientation in the base frame are
  // those of one FK at the posture, redone only when the posture changes.
  bool same = upper_valid_;
  for (int j = 0; same && j < nj_; ++j)
    if (!is_leg_[j] && q_ref[j] != upper_q_[j]) same = false;
  if (same) return true;
  if (!forwardKinematics(*model_, *data_, Eigen::Isometry3d::Identity(), q_ref)) return false;
  Eigen::Vector3d legs = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < 2; ++k)
    legs += data_->subtree_mass_com_world[static_cast<size_t>(leg_root_frame_[k])];
  upper_mass_com_base_ = data_->subtree_mass_com_world[0] - legs;
  upper_torso_in_base_ = framePose(*data_, torso_frame_).linear();
  for (size_t k = 0; k < 2; ++k)
    leg_parent_in_base_[k] =
        framePose(*data_, model_->frameParent(leg_root_frame_[k]));
  upper_q_ = q_ref;
  upper_valid_ = true;
  return true;
}

bool WholeBodyIk::solveClosedForm(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                                  Eigen::Isometry3d& base, double& cost, WholeBodyIkResult& result) {
  // Every joint not in a leg at its posture, within the tick's box.
  q_cur_ = q_start_;
  for (int j = 0; j < nj_; ++j) {
    if (is_leg_[j]) continue;
    if (!(q_ref[j] >= box_lo_[j] && q_ref[j] <= box_hi_[j])) return false;
    q_cur_[j] = q_ref[j];
  }
  if (!refreshUpperBody(q_ref)) return false;
  base.linear() = targets.pelvis_orientation_world;
  // The COM is M c = R u + m_up p + L_0 + L_1: the rigid rest of the body (u its sum m c
  // in the base frame) and the legs, each L = m f + G(p - f) with leg_jac_ = dG/d(p - f)
  // (f the sole target; the orientations held). Newton on p uses
  // dc/dp = (m_up I + K_0 + K_1) / M; the first guess predicts each leg from the last
  // solve and how far its sole target moved since (to first order, both terms).
  const double total_mass = model_->totalMass();
  const Eigen::Vector3d upper_rotated = base.linear() * upper_mass_com_base_;
  std::array<Eigen::Vector3d, 2> foot;
  for (size_t k = 0; k < 2; ++k) foot[k] = targets.sole_pose_world[k].translation();
  Eigen::Vector3d p = base.translation();
  if (have_last_) {
    const Eigen::Matrix3d& R_pelvis = base.linear();
    const Eigen::Vector3d pelvis_turn = R_pelvis.transpose() * smallRotation(R_pelvis, last_pelvis_R_);
    Eigen::Vector3d rhs = total_mass * targets.com_pos_world - upper_rotated - upper_mass_ * last_p_;
    for (size_t k = 0; k < 2; ++k) {
      const Eigen::Vector3d df = foot[k] - last_foot_[k];
      const Eigen::Vector3d sole_turn =
          R_pelvis.transpose() * smallRotation(targets.sole_pose_world[k].linear(), last_sole_R_[k]);
      sole_turn_[k] = sole_turn;
      // First order in the targets' moves; the terms of higher order are taken as those
      // the last tick's prediction missed (they vary smoothly along a walk).
      predicted_mc_[k] = last_leg_mc_[k] + leg_mass_[k] * df - leg_jac_[k] * df +
                         R_pelvis * (leg_sole_turn_jac_[k] * sole_turn + leg_pelvis_turn_jac_[k] * pelvis_turn);
      rhs -= predicted_mc_[k] + last_miss_[k];
    }
    const Eigen::Vector3d dp = pelvisComMatrix().inverse() * rhs;
    for (size_t k = 0; k < 2; ++k) predicted_mc_[k] += leg_jac_[k] * dp;
    p = last_p_ + dp;
  }
  const bool predicted = have_last_;
  have_last_ = false;
  // The secant updates come from the evaluations within this tick only: from one tick to
  // the next the orientations move too, which the model leaves out, and such secants
  // were seen to spoil the estimate (the residual after one step 100x larger).
  bool have_prev = false;
  Eigen::Vector3d p_prev = p;
  std::array<Eigen::Vector3d, 2> mc_prev = last_leg_mc_;

  const double tol = config_.position_tolerance_m;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  bool converged = false;
  int steps = 0;
  for (int it = 0; it <= config_.closed_form_max_iterations; ++it) {
    base.translation() = p;
    if (!placeLegs(targets, base)) return false;
    legKinematics(base);
    if (it == 0) {
      for (size_t k = 0; k < 2; ++k) {
        if (!predicted) {
          last_miss_[k].setZero();
          continue;
        }
        // A sole target that turned by more than the rest explains: what the prediction
        // still missed goes to that leg's turn term, a Broyden update along the turn
        // (the half-sitting value drifts with the leg's configuration); the carried
        // remainder then keeps only what the turn does not explain.
        const double turn2 = sole_turn_[k].squaredNorm();
        if (turn2 > kMinLearnedTurn2) {
          const Eigen::Vector3d unexplained = leg_mass_com_world_[k] - predicted_mc_[k] - last_miss_[k];
          const Eigen::Matrix3d update =
              (base.linear().transpose() * unexplained) * sole_turn_[k].transpose() / turn2;
          leg_sole_turn_jac_[k] += update;
          predicted_mc_[k] += base.linear() * (update * sole_turn_[k]);
          // Back to half-sitting's if the estimate wanders off.
          if (!((leg_sole_turn_jac_[k] - leg_sole_turn_jac_init_[k]).norm() <=
                0.5 * leg_sole_turn_jac_init_[k].norm()))
            leg_sole_turn_jac_[k] = leg_sole_turn_jac_init_[k];
        }
        last_miss_[k] = leg_mass_com_world_[k] - predicted_mc_[k];
      }
    }
    if (have_prev) {
      // Broyden's update per leg: the secant condition K s = y along the last move.
      const Eigen::Vector3d step = p - p_prev;
      const double s2 = step.squaredNorm();
      for (size_t k = 0; k < 2; ++k) {
        const Eigen::Vector3d y = leg_mass_com_world_[k] - mc_prev[k];
        if (s2 > 1e-24) leg_jac_[k] += (y - leg_jac_[k] * step) * step.transpose() / s2;
      }
      // A degenerate estimate (rounding on tiny steps) starts over from half-sitting's.
      const double det = pelvisComMatrix().determinant();
      if (!(std::abs(det) > 0.25 * std::abs(com_matrix_init_det_)) || !std::isfinite(det))
        leg_jac_ = leg_jac_init_;
    }
    c = (upper_rotated + upper_mass_ * p + leg_mass_com_world_[0] + leg_mass_com_world_[1]) / total_mass;
    const Eigen::Vector3d err = targets.com_pos_world - c;
    if (err.norm() <= tol) {
      converged = true;
      break;
    }
    if (it == config_.closed_form_max_iterations) break;
    p_prev = p;
    mc_prev = leg_mass_com_world_;
    have_prev = true;
    p += pelvisComMatrix().inverse() * (total_mass * err);
    ++steps;
  }
  if (!converged) return false;
  // The legs inside the box (limits and velocity budget): otherwise the numerical solve,
  // which knows how to give way.
  for (int j = 0; j < nj_; ++j)
    if (is_leg_[j] && !(q_cur_[j] >= box_lo_[j] && q_cur_[j] <= box_hi_[j])) return false;
  double cost_high = 0.0;
  if (!taskErrors(targets, q_ref, base, q_cur_,
                  {&leg_pose_[static_cast<size_t>(leg_sole_slot_[0])],
                   &leg_pose_[static_cast<size_t>(leg_sole_slot_[1])]},
                  base.linear() * upper_torso_in_base_, c, cost, cost_high))
    return false;
  // The low-priority optimum is zero error only if the torso target agrees with the
  // pelvis target and the posture; else the weights decide, and only the iteration can.
  if (e_.segment<3>(kRowTorso).norm() > config_.orientation_tolerance_rad) return false;
  if (!highPriorityConverged()) return false;
  result.iterations = steps;
  last_p_ = p;
  last_foot_ = foot;
  last_pelvis_R_ = base.linear();
  for (size_t k = 0; k < 2; ++k) last_sole_R_[k] = targets.sole_pose_world[k].linear();
  last_leg_mc_ = leg_mass_com_world_;
  have_last_ = true;
  return true;
}

void WholeBodyIk::fillResult(double cost, WholeBodyIkResult& result) const {
  for (int s = 0; s < 2; ++s) {
    result.sole_position_error_m[static_cast<size_t>(s)] = e_.segment<3>(rowFoot(s)).norm();
    result.sole_orientation_error_rad[static_cast<size_t>(s)] =
        e_.segment<3>(rowFoot(s) + 3).norm();
  }
  result.com_error_m = e_.segment<3>(kRowCom).norm();
  result.torso_orientation_error_rad = e_.segment<3>(kRowTorso).norm();
  result.pelvis_orientation_error_rad = e_.segment<3>(kRowPelvis).norm();
  double sum = 0.0;
  int count = 0;
  for (int j = 0; j < nj_; ++j) {
    if (posture_weight_[j] > 0.0) {
      sum += posture_err_[j] * posture_err_[j];
      ++count;
    }
  }
  result.posture_error_rms_rad = count > 0 ? std::sqrt(sum / count) : 0.0;
  result.cost = cost;
}

WholeBodyIkResult WholeBodyIk::solve(const WholeBodyIkTargets& targets,
                                     Eigen::Isometry3d& base_pose_world,
                                     Eigen::Ref<Eigen::VectorXd> q) noexcept {
  WholeBodyIkResult result;
  if (model_ == nullptr) {
    result.flags = kIkNotInitialized;
    return result;
  }
  bool inputs_ok = q.size() == nj_ && q.allFinite() && finiteIsometry(base_pose_world) &&
                   targets.com_pos_world.allFinite() &&
                   targets.torso_orientation_world.allFinite() &&
                   targets.pelvis_orientation_world.allFinite() &&
                   finiteIsometry(targets.sole_pose_world[0]) &&
                   finiteIsometry(targets.sole_pose_world[1]);
  if (targets.posture != nullptr)
    inputs_ok = inputs_ok && targets.posture->size() == nj_ && targets.posture->allFinite();
  if (!inputs_ok) {
    result.flags = kIkInvalidInput;
    return result;
  }
  const Eigen::VectorXd& q_ref = targets.posture != nullptr ? *targets.posture : half_sitting_;

  for (int s = 0; s < 2; ++s) {
    const bool contact = targets.in_contact[static_cast<size_t>(s)];
    const double wp = contact ? config_.foot_position_weight_contact : config_.foot_position_weight_swing;
    const double wr =
        contact ? config_.foot_orientation_weight_contact : config_.foot_orientation_weight_swing;
    row_sqrt_weight_.segment<3>(rowFoot(s)).setConstant(std::sqrt(wp));
    row_sqrt_weight_.segment<3>(rowFoot(s) + 3).setConstant(std::sqrt(wr));
  }
  row_sqrt_weight_.segment<3>(kRowCom) = config_.com_weight.cwiseSqrt();
  row_sqrt_weight_.segment<3>(kRowTorso) = config_.torso_orientation_weight.cwiseSqrt();
  row_sqrt_weight_.segment<3>(kRowPelvis) = config_.pelvis_orientation_weight.cwiseSqrt();

  // The tick's box: position limits, and the velocity budget around the input.
  q_start_ = q.cwiseMax(lower_).cwiseMin(upper_);
  if (q_start_ != q) result.flags |= kIkInputClamped;
  box_lo_ = (q_start_ - max_step_).cwiseMax(lower_);
  box_hi_ = (q_start_ + max_step_).cwiseMin(upper_);
  active_.setZero();
  Eigen::Isometry3d base_cur = base_pose_world;

  double cost = 0.0;
  if (closed_form_ && solveClosedForm(targets, q_ref, base_cur, cost, result)) {
    result.flags |= kIkClosedForm;
    finish(result, cost, base_cur, base_pose_world, q);
    return result;
  }
  base_cur = base_pose_world;
  q_cur_ = q_start_;
  double cost_high = 0.0;
  if (!evaluate(targets, q_ref, base_cur, q_cur_, cost, cost_high)) {
    result.flags = kIkInvalidInput;
    return result;
  }

  bool stalled = false;
  bool small_step = false;
  double damping_scale = 1.0;
  for (int it = 0; it < config_.max_iterations; ++it) {
    buildJacobians();
    lo_ = (box_lo_ - q_cur_).cwiseMin(0.0);
    hi_ = (box_hi_ - q_cur_).cwiseMax(0.0);
    // Sugihara's damping: the squared error of the hard tasks plus a floor, times a
    // scale that grows on rejected steps and relaxes after accepted ones (classic LM),
    // so that one bad linearisation does not cost rejections at every iteration.
    double lambda = damping_scale * (config_.damping_error_gain * cost_high + config_.damping_min);
    bool accepted = false;
    for (int attempt = 0; attempt <= config_.max_damping_retries; ++attempt) {
      result.factorizations += solveBox(lambda);
      if (dx_.lpNorm<Eigen::Infinity>() <= config_.min_step) {
        // At the solution (or nothing may move): no trial, rounding would only reject it.
        small_step = true;
        break;
      }
      Eigen::Isometry3d base_trial = base_cur;
      q_trial_ = q_cur_;
      integrateConfiguration(*model_, base_trial, q_trial_, dx_, 1.0);
      // Rounding in q + dq must not leave the box.
      q_trial_ = q_trial_.cwiseMax(box_lo_).cwiseMin(box_hi_);
      double cost_trial = 0.0;
      double cost_high_trial = 0.0;
      if (evaluate(targets, q_ref, base_trial, q_trial_, cost_trial, cost_high_trial) &&
          cost_trial <= cost) {
        base_cur = base_trial;
        q_cur_ = q_trial_;
        cost = cost_trial;
        cost_high = cost_high_trial;
        accepted = true;
        damping_scale = std::max(1.0, 0.1 * damping_scale);
        break;
      }
      lambda *= 10.0;
      damping_scale *= 10.0;
    }
    if (small_step) break;
    if (!accepted) {
      // Back to the last accepted configuration (data_ and e_ describe it again).
      evaluate(targets, q_ref, base_cur, q_cur_, cost, cost_high);
      stalled = true;
      break;
    }
    ++result.iterations;
    // Gauss-Newton converges quadratically: after a step of size s what is left of the
    // low-priority tasks' correction is of order s^2. So stop once the hard tasks are met
    // (measured on the new FK) and the step that got there was small.
    const double step = dx_.lpNorm<Eigen::Infinity>();
    if (step <= config_.step_tolerance && highPriorityConverged()) break;
    // Nothing moves any more (budget used up, or a best-effort minimum).
    small_step = step <= config_.min_step;
    if (small_step) break;
  }

  const bool converged = highPriorityConverged();
  if (!converged && (stalled || small_step)) result.flags |= kIkStalled;
  if (!converged && !stalled && !small_step) result.flags |= kIkMaxIterations;
  finish(result, cost, base_cur, base_pose_world, q);
  return result;
}

void WholeBodyIk::finish(WholeBodyIkResult& result, double cost, Eigen::Isometry3d& base_cur,
                         Eigen::Isometry3d& base_pose_world, Eigen::Ref<Eigen::VectorXd> q) const {
  if (highPriorityConverged()) result.flags |= kIkConverged;
  constexpr double kOnBound = 1e-12;
  for (int j = 0; j < nj_; ++j) {
    if (q_cur_[j] <= lower_[j] + kOnBound || q_cur_[j] >= upper_[j] - kOnBound)
      result.flags |= kIkPositionLimitActive;
    if (std::abs(q_cur_[j] - q_start_[j]) >= max_step_[j] - kOnBound)
      result.flags |= kIkVelocityLimitActive;
  }
  fillResult(cost, result);
  // Warm-started tick after tick, the base rotation would drift from orthonormal by
  // rounding: project it back (a change of order 1e-16).
  base_cur.linear() = Eigen::Quaterniond(base_cur.linear()).normalized().toRotationMatrix();
  base_pose_world = base_cur;
  q = q_cur_;
}

}  // namespace softwalk
