#include "softwalk/sim/mujoco_hal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace softwalk::hal {

namespace {

// ---- MuJoCo message handlers -------------------------------------------------------------
//
// mju_user_warning / mju_user_error are process globals. A HAL call points the calling
// thread's sink at its HAL (SinkScope), so concurrent HALs on different threads each count
// their own warnings. MuJoCo's error handler must not return (MuJoCo continues into
// undefined state otherwise), so it throws; HAL calls catch it and return an error status.

thread_local MujocoHal::MessageSink* t_sink = nullptr;
MujocoHal::MessageSink g_unattributed;  // warnings outside any HAL call
std::mutex g_unattributed_mutex;

class MujocoFatalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void copyMessage(std::array<char, 256>& dst, const char* msg) {
  std::snprintf(dst.data(), dst.size(), "%s", msg ? msg : "");
  // MuJoCo messages end with a newline or carry several lines; keep the text on one line.
  for (char& c : dst)
    if (c == '\n') c = ' ';
}

void onMujocoWarning(const char* msg) {
  if (t_sink) {
    ++t_sink->warning_count;
    copyMessage(t_sink->last_warning, msg);
    return;
  }
  std::lock_guard<std::mutex> lock(g_unattributed_mutex);
  ++g_unattributed.warning_count;
  copyMessage(g_unattributed.last_warning, msg);
}

void onMujocoError(const char* msg) {
  throw MujocoFatalError(std::string("MuJoCo error: ") + (msg ? msg : ""));
}

void installMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = onMujocoWarning;
    mju_user_error = onMujocoError;
  });
}

class SinkScope {
 public:
  explicit SinkScope(MujocoHal::MessageSink& sink) : previous_(t_sink) { t_sink = &sink; }
  ~SinkScope() { t_sink = previous_; }
  SinkScope(const SinkScope&) = delete;
  SinkScope& operator=(const SinkScope&) = delete;

 private:
  MujocoHal::MessageSink* previous_;
};

struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

bool isMultiple(int64_t period_ns, int64_t step_ns) {
  return step_ns > 0 && period_ns > 0 && period_ns % step_ns == 0;
}

/// Seconds -> integer nanoseconds, only when the value is (to rounding) a whole number of ns.
bool toWholeNs(double seconds, int64_t& ns) {
  const double v = seconds * 1e9;
  if (!std::isfinite(v)) return false;
  ns = std::llround(v);
  return std::abs(v - static_cast<double>(ns)) < 1e-3;
}

double clampTo(double v, double limit) { return limit > 0.0 ? std::clamp(v, -limit, limit) : v; }

}  // namespace

double MujocoHal::NoiseSource::gaussian(double std_dev) {
  if (!(std_dev > 0.0)) return 0.0;
  if (has_spare_) {
    has_spare_ = false;
    return std_dev * spare_;
  }
  auto uniform = [this] {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  };
  const double u1 = uniform();
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return std_dev * r * std::cos(2.0 * M_PI * u2);
}

MujocoHal::MujocoHal(MujocoHalOptions options) : options_(std::move(options)) {
  installMujocoHandlers();
}

MujocoHal::~MujocoHal() { releaseModel(); }

void MujocoHal::releaseModel() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
  data_ = nullptr;
  model_ = nullptr;
}

HalStatus MujocoHal::fail(const char* what) {
  error_.set("%s", what);
  return HalStatus::Error;
}

HalStatus MujocoHal::init(const HalDescription& desc) {
  error_.clear();
  if (lifecycle_ != LifecycleState::Unconfigured && lifecycle_ != LifecycleState::Initialized)
    return fail("init: only allowed before configure()");
  try {
    world_ = sim::buildWorld(options_.robot, options_.world);
  } catch (const std::exception& e) {
    error_.set("init: %s", e.what());
    return HalStatus::Error;
  }

  for (const auto& name : desc.joint_names) {
    const auto it = std::find_if(world_.joints.begin(), world_.joints.end(),
                                 [&](const sim::ActuatedJoint& j) { return j.name == name; });
    if (it == world_.joints.end()) {
      error_.set("init: joint \"%s\" is not an actuated joint of %s", name.c_str(),
                 options_.robot.urdf_path.c_str());
      return HalStatus::Error;
    }
    if (std::count(desc.joint_names.begin(), desc.joint_names.end(), name) != 1) {
      error_.set("init: joint \"%s\" is listed twice in joint_names", name.c_str());
      return HalStatus::Error;
    }
  }
  for (const auto& frame : desc.ft_sensor_frames) {
    if (frame != options_.robot.ft_sensor_frames.left &&
        frame != options_.robot.ft_sensor_frames.right) {
      error_.set("init: \"%s\" is not an F/T sensor frame of the robot (have \"%s\", \"%s\")",
                 frame.c_str(), options_.robot.ft_sensor_frames.left.c_str(),
                 options_.robot.ft_sensor_frames.right.c_str());
      return HalStatus::Error;
    }
  }
  if (desc.imu_frame != options_.robot.imu_frame) {
    error_.set("init: \"%s\" is not the IMU frame of the robot (\"%s\")", desc.imu_frame.c_str(),
               options_.robot.imu_frame.c_str());
    return HalStatus::Error;
  }
  int64_t step_ns = 0;
  int64_t period_ns = 0;
  if (!toWholeNs(options_.world.timestep_s, step_ns) || step_ns <= 0) {
    error_.set("init: physics step %.9g s is not a positive whole number of nanoseconds",
               options_.world.timestep_s);
    return HalStatus::Error;
  }
  if (!toWholeNs(desc.control_period_s, period_ns) || !isMultiple(period_ns, step_ns)) {
    error_.set("init: control period %.9g s is not a positive integer multiple of the physics "
               "step %.9g s",
               desc.control_period_s, options_.world.timestep_s);
    return HalStatus::Error;
  }
  if (!(options_.damped_hold_kp_fraction >= 0.0 && options_.damped_hold_kp_fraction <= 1.0))
    return fail("init: damped_hold_kp_fraction must be in [0, 1]");
  {
    const sim::SensorNoiseOptions& n = options_.noise;
    for (double v : {n.joint_position_std_rad, n.joint_velocity_std_radps, n.ft_force_std_N,
                     n.ft_torque_std_Nm, n.ft_force_bias_std_N, n.ft_torque_bias_std_Nm,
                     n.imu_gyro_std_radps, n.imu_gyro_bias_std_radps, n.imu_orientation_std_rad,
                     n.imu_accel_std_mps2})
      if (!(v >= 0.0 && std::isfinite(v)))
        return fail("init: sensor noise standard deviations must be finite and >= 0");
  }

  desc_ = desc;
  physics_step_ns_ = step_ns;
  substeps_ = static_cast<int>(period_ns / step_ns);
  lifecycle_ = LifecycleState::Initialized;
  return HalStatus::Ok;
}

HalStatus MujocoHal::configure() {
  if (lifecycle_ != LifecycleState::Initialized && lifecycle_ != LifecycleState::Inactive)
    return fail("configure: call init() first");
  error_.clear();
  SinkScope scope(messages_);
  releaseModel();
  try {
    // Load from memory: the MJCF never touches the file system. mjVFS is ~2 MB: heap.
    std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
    mj_defaultVFS(vfs.get());
    const char* file = "softwalk_world.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(world_.mjcf.size())) != 0)
      return fail("configure: cannot create the in-memory MJCF file");
    const int idx = mj_findFileVFS(vfs.get(), file);
    std::memcpy(vfs->filedata[idx], world_.mjcf.data(), world_.mjcf.size());
    char load_error[512] = "";
    model_ = mj_loadXML(file, vfs.get(), load_error, sizeof(load_error));
    if (!model_) {
      for (char& c : load_error)
        if (c == '\n') c = ' ';
      error_.set("configure: MuJoCo rejected the generated model: %s", load_error);
      return HalStatus::Error;
    }
    sim::finishLoadedModel(world_, model_);
    data_ = mj_makeData(model_);
    if (!data_) return fail("configure: mj_makeData failed");
  } catch (const std::exception& e) {
    releaseModel();
    error_.set("configure: %s", e.what());
    return HalStatus::Error;
  }

  auto sensorAdr = [&](const std::string& name) {
    const int id = mj_name2id(model_, mjOBJ_SENSOR, name.c_str());
    return id < 0 ? -1 : model_->sensor_adr[id];
  };

  // Servos, in actuator order (the world writes one actuator per actuated joint, checked
  // by finishLoadedModel()).
  servos_.assign(world_.joints.size(), Servo{});
  for (size_t a = 0; a < world_.joints.size(); ++a) {
    const auto& j = world_.joints[a];
    const int jid = mj_name2id(model_, mjOBJ_JOINT, j.name.c_str());
    if (jid < 0 || model_->actuator_trnid[2 * a] != jid)
      return fail("configure: actuator/joint mapping of the generated model is inconsistent");
    Servo& s = servos_[a];
    s.qpos_adr = model_->jnt_qposadr[jid];
    s.dof_adr = model_->jnt_dofadr[jid];
    s.kp = j.servo.kp_Nm_per_rad;
    s.kd = j.servo.kd_Nms_per_rad;
    s.damping = j.servo.damping_Nms_per_rad;
    s.limited = j.position_limited;
    s.lower = j.lower_rad;
    s.upper = j.upper_rad;
    s.effort = j.effort_limit_Nm;
    s.velocity = j.velocity_limit_radps;
    double q0 = 0.0;
    for (const auto& [name, value] : options_.robot.half_sitting)
      if (name == j.name) q0 = value;
    s.initial_position = s.limited ? std::clamp(q0, s.lower, s.upper) : q0;
    s.target = s.initial_position;
  }
  controlled_actuator_.assign(desc_.joint_names.size(), -1);
  for (size_t i = 0; i < desc_.joint_names.size(); ++i)
    for (size_t a = 0; a < world_.joints.size(); ++a)
      if (world_.joints[a].name == desc_.joint_names[i]) {
        controlled_actuator_[i] = static_cast<int>(a);
        servos_[a].controlled_index = static_cast<int>(i);
      }

  ft_force_adr_.clear();
  ft_torque_adr_.clear();
  for (const auto& frame : desc_.ft_sensor_frames) {
    ft_force_adr_.push_back(sensorAdr(sim::forceSensorName(frame)));
    ft_torque_adr_.push_back(sensorAdr(sim::torqueSensorName(frame)));
    if (ft_force_adr_.back() < 0 || ft_torque_adr_.back() < 0)
      return fail("configure: F/T sensor missing from the generated model");
  }
  imu_quat_adr_ = sensorAdr(sim::imuQuatSensorName(desc_.imu_frame));
  imu_gyro_adr_ = sensorAdr(sim::imuGyroSensorName(desc_.imu_frame));
  imu_accel_adr_ = sensorAdr(sim::imuAccelSensorName(desc_.imu_frame));
  com_pos_adr_ = sensorAdr(sim::kComPosSensorName);
  com_vel_adr_ = sensorAdr(sim::kComVelSensorName);
  if (imu_quat_adr_ < 0 || imu_gyro_adr_ < 0 || imu_accel_adr_ < 0 || com_pos_adr_ < 0 ||
      com_vel_adr_ < 0)
    return fail("configure: IMU or COM sensor missing from the generated model");

  base_body_ = mj_name2id(model_, mjOBJ_BODY, options_.robot.base_link.c_str());
  const int root_body = mj_name2id(model_, mjOBJ_BODY, world_.root_body.c_str());
  if (base_body_ < 0 || root_body < 0 || model_->body_jntnum[root_body] != 1 ||
      model_->jnt_type[model_->body_jntadr[root_body]] != mjJNT_FREE)
    return fail("configure: floating base missing from the generated model");
  root_qpos_adr_ = model_->jnt_qposadr[model_->body_jntadr[root_body]];
  root_dof_adr_ = model_->jnt_dofadr[model_->body_jntadr[root_body]];

  // Which foot each geom belongs to: the subtree of that side's F/T sensor body.
  std::array<int, 2> ft_body{{-1, -1}};
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    sole_site_[k] = mj_name2id(model_, mjOBJ_SITE, options_.robot.sole_frames[s].c_str());
    ft_body[k] = mj_name2id(model_, mjOBJ_BODY, world_.ft_sensor_body[k].c_str());
    if (sole_site_[k] < 0 || ft_body[k] < 0)
      return fail("configure: sole site or F/T body missing from the generated model");
  }
  geom_is_pad_.assign(static_cast<size_t>(model_->ngeom), 0);
  pad_compression_.assign(static_cast<size_t>(model_->ngeom), 0.0);
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    pad_geoms_[k].clear();
    for (const sim::SolePad& p : world_.sole_pads[k]) {
      const int g = mj_name2id(model_, mjOBJ_GEOM, p.geom.c_str());
      if (g < 0) return fail("configure: soft-sole pad missing from the generated model");
      pad_geoms_[k].push_back(g);
      geom_is_pad_[static_cast<size_t>(g)] = 1;
    }
  }
  // Sensor biases, held for the run; the noise sequence restarts with the seed.
  noise_.reset(options_.noise.seed);
  ft_force_bias_.assign(ft_force_adr_.size(), Eigen::Vector3d::Zero());
  ft_torque_bias_.assign(ft_force_adr_.size(), Eigen::Vector3d::Zero());
  for (size_t k = 0; k < ft_force_adr_.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      ft_force_bias_[k][a] = noise_.gaussian(options_.noise.ft_force_bias_std_N);
      ft_torque_bias_[k][a] = noise_.gaussian(options_.noise.ft_torque_bias_std_Nm);
    }
  for (int a = 0; a < 3; ++a) gyro_bias_[a] = noise_.gaussian(options_.noise.imu_gyro_bias_std_radps);

  geom_side_.assign(static_cast<size_t>(model_->ngeom), -1);
  for (int g = 0; g < model_->ngeom; ++g)
    for (int b = model_->geom_bodyid[g]; b > 0; b = model_->body_parentid[b])
      for (Side s : kSides)
        if (b == ft_body[static_cast<size_t>(index(s))]) geom_side_[static_cast<size_t>(g)] = index(s);

  // Servos unpowered until activate(); half-sitting, soles on the ground at the origin.
  physics_steps_ = 0;
  stats_ = PhysicsStats{};
  failed_ = false;
  bad_qacc_count_ = 0;
  setServoGains(ServoMode::Off);
  lifecycle_ = LifecycleState::Inactive;
  Eigen::VectorXd q(static_cast<Eigen::Index>(desc_.joint_names.size()));
  for (size_t i = 0; i < desc_.joint_names.size(); ++i)
    q[static_cast<Eigen::Index>(i)] =
        servos_[static_cast<size_t>(controlled_actuator_[i])].initial_position;
  return setInitialStateOnGround(Eigen::Isometry3d::Identity(), q);
}

void MujocoHal::forwardAfterStateChange() {
  data_->time = static_cast<double>(physics_steps_ * physics_step_ns_) * 1e-9;
  mj_forward(model_, data_);
}

HalStatus MujocoHal::setInitialState(const Eigen::Isometry3d& base_pose_world,
                                     const Eigen::VectorXd& q) {
  if (lifecycle_ != LifecycleState::Inactive)
    return fail("setInitialState: only after configure() and before activate()");
  if (q.size() != static_cast<Eigen::Index>(desc_.joint_names.size()) || !q.allFinite())
    return fail("setInitialState: q must hold one finite value per HalDescription joint");
  SinkScope scope(messages_);
  mj_resetData(model_, data_);
  bad_qacc_count_ = 0;
  const Eigen::Vector3d p = base_pose_world.translation();
  const Eigen::Quaterniond r(base_pose_world.rotation());
  mjtNum* root = data_->qpos + root_qpos_adr_;
  root[0] = p.x();
  root[1] = p.y();
  root[2] = p.z();
  root[3] = r.w();  // MuJoCo quaternions are w, x, y, z
  root[4] = r.x();
  root[5] = r.y();
  root[6] = r.z();
  for (Servo& s : servos_) {
    s.target = s.controlled_index >= 0 ? q[s.controlled_index] : s.initial_position;
    data_->qpos[s.qpos_adr] = s.target;
  }
  try {
    forwardAfterStateChange();
  } catch (const std::exception& e) {
    error_.set("setInitialState: %s", e.what());
    return HalStatus::Error;
  }
  return HalStatus::Ok;
}

HalStatus MujocoHal::setInitialStateOnGround(const Eigen::Isometry3d& base_pose_world,
                                             const Eigen::VectorXd& q) {
  if (setInitialState(base_pose_world, q) != HalStatus::Ok) return HalStatus::Error;
  // The foot that is lower with respect to the ground under it goes onto the ground: over
  // each sole's contact points (pads, or a grid over the rigid rectangle), the largest
  // height of the ground above the point.
  double lift = -std::numeric_limits<double>::infinity();
  for (Side s : kSides) {
    const auto k = static_cast<size_t>(index(s));
    const int site = sole_site_[k];
    const Eigen::Vector3d p_sole(data_->site_xpos[3 * site], data_->site_xpos[3 * site + 1],
                                 data_->site_xpos[3 * site + 2]);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_sole(data_->site_xmat + 9 * site);
    auto touch = [&](double x, double y, double below) {
      const Eigen::Vector3d p = p_sole + R_sole * Eigen::Vector3d(x, y, -below);
      lift = std::max(lift, sim::groundHeightAt(world_, p.x(), p.y()) - p.z());
    };
    if (!world_.sole_pads[k].empty()) {
      for (const sim::SolePad& pad : world_.sole_pads[k]) touch(pad.x_m, pad.y_m, world_.sole_thickness_m[k]);
    } else {
      constexpr int kGrid = 9;
      const double hl = options_.robot.sole.half_length_m;
      const double hw = options_.robot.sole.half_width_m;
      for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j)
          touch(hl * (2.0 * i / (kGrid - 1) - 1.0), hw * (2.0 * j / (kGrid - 1) - 1.0), 0.0);
    }
  }
  Eigen::Isometry3d shifted = base_pose_world;
  shifted.translation().z() += lift;
  return setInitialState(shifted, q);
}

void MujocoHal::updateServoForceRanges() {
  if (options_.world.servo_damping != sim::ServoDamping::Joint) return;
  // The servo's torque is the actuator's minus kd qd (joint damping): the effort bounds it as
  // a whole when the actuator's range moves with kd qd (qd now, held over the substeps).
  for (size_t a = 0; a < servos_.size(); ++a) {
    const Servo& s = servos_[a];
    if (!(s.effort > 0.0)) continue;
    const double shift = s.kd_now * data_->qvel[s.dof_adr];
    model_->actuator_forcerange[2 * a] = -s.effort + shift;
    model_->actuator_forcerange[2 * a + 1] = s.effort + shift;
  }
}

double MujocoHal::servoTorque(size_t a) const {
  const Servo& s = servos_[a];
  const double actuator = data_->actuator_force[a];
  if (options_.world.servo_damping != sim::ServoDamping::Joint) return actuator;
  return actuator - s.kd_now * data_->qvel[s.dof_adr];
}

bool MujocoHal::scaleServoGains(double kp_factor, double kd_factor) {
  if (!(kp_factor > 0.0 && kp_factor <= 1.0 && kd_factor >= 0.0 && kd_factor <= 1.0) || !model_ ||
      servos_.size() != world_.joints.size())
    return false;
  for (size_t a = 0; a < servos_.size(); ++a) {
    Servo& s = servos_[a];
    s.kp = world_.joints[a].servo.kp_Nm_per_rad * kp_factor;
    s.kd = world_.joints[a].servo.kd_Nms_per_rad * kd_factor;
    setServoGain(a, s.mode);
  }
  return true;
}

void MujocoHal::setServoGains(ServoMode mode) {
  for (size_t a = 0; a < servos_.size(); ++a) setServoGain(a, mode);
}

void MujocoHal::setServoGain(size_t a, ServoMode mode) {
  Servo& s = servos_[a];
  double kp = 0.0;
  double kd = 0.0;
  switch (mode) {
    case ServoMode::Position: kp = s.kp; kd = s.kd; break;
    case ServoMode::DampedHold: kp = s.kp * options_.damped_hold_kp_fraction; kd = s.kd; break;
    case ServoMode::ZeroTorqueDamping: kd = s.kd; break;
    case ServoMode::Off: break;
  }
  // tau = gain * ctrl + bias0 + bias1 * q + bias2 * qd (MuJoCo fixed gain, affine bias), or
  // with ServoDamping::Joint the kd part as joint damping (implicit in the Euler step).
  const bool joint_damping = options_.world.servo_damping == sim::ServoDamping::Joint;
  model_->actuator_gainprm[a * mjNGAIN] = kp;
  model_->actuator_biasprm[a * mjNBIAS + 0] = 0.0;
  model_->actuator_biasprm[a * mjNBIAS + 1] = -kp;
  model_->actuator_biasprm[a * mjNBIAS + 2] = joint_damping ? 0.0 : -kd;
  if (joint_damping) model_->dof_damping[s.dof_adr] = s.damping + kd;
  s.kd_now = kd;
  s.mode = mode;
}

HalStatus MujocoHal::activate() {
  if (lifecycle_ != LifecycleState::Inactive) return fail("activate: call configure() first");
  if (failed_) return fail("activate: the simulation failed; configure() again");
  for (size_t a = 0; a < servos_.size(); ++a) {
    servos_[a].target = data_->qpos[servos_[a].qpos_adr];
    data_->ctrl[a] = servos_[a].target;
  }
  setServoGains(ServoMode::Position);
  lifecycle_ = LifecycleState::Active;
  return HalStatus::Ok;
}

HalStatus MujocoHal::deactivate() {
  if (lifecycle_ != LifecycleState::Active) return fail("deactivate: not active");
  // Safe state: damped hold of the last targets.
  for (Servo& s : servos_)
    if (s.mode == ServoMode::ZeroTorqueDamping || s.mode == ServoMode::Off)
      s.target = data_->qpos[s.qpos_adr];
  for (size_t a = 0; a < servos_.size(); ++a) data_->ctrl[a] = servos_[a].target;
  setServoGains(ServoMode::DampedHold);
  lifecycle_ = LifecycleState::Inactive;
  return HalStatus::Ok;
}

HalStatus MujocoHal::read(RobotState& state) {
  if (lifecycle_ != LifecycleState::Inactive && lifecycle_ != LifecycleState::Active)
    return fail("read: call configure() first");
  const auto n = static_cast<Eigen::Index>(desc_.joint_names.size());
  if (state.joint_position.size() != n || state.joint_velocity.size() != n ||
      state.joint_torque.size() != n || state.joint_stamp_ns.size() != n ||
      state.joint_valid.size() != n || state.joint_status.size() != static_cast<size_t>(n) ||
      state.force_torque.size() != ft_force_adr_.size())
    return fail("read: RobotState not sized with resize(num_joints, num_ft_sensors)");

  const int64_t now = clock_.nowNs();
  state.stamp_ns = now;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto a = static_cast<size_t>(controlled_actuator_[static_cast<size_t>(i)]);
    state.joint_position[i] =
        data_->qpos[servos_[a].qpos_adr] + noise_.gaussian(options_.noise.joint_position_std_rad);
    state.joint_velocity[i] =
        data_->qvel[servos_[a].dof_adr] + noise_.gaussian(options_.noise.joint_velocity_std_radps);
    state.joint_torque[i] = servoTorque(a);
    state.joint_stamp_ns[i] = now;
    state.joint_valid[i] = true;
    state.joint_status[static_cast<size_t>(i)] = JointStatus::Ok;
  }
  const mjtNum* sd = data_->sensordata;
  for (size_t k = 0; k < ft_force_adr_.size(); ++k) {
    // MuJoCo's force/torque sensors report the wrench the parent body (ankle side) exerts
    // on the sensor body's subtree (foot side), in the site frame. The HAL wants the
    // wrench the environment exerts on the robot through the foot, i.e. foot side on
    // ankle side: the opposite sign.
    ForceTorqueSample& ft = state.force_torque[k];
    const mjtNum* f = sd + ft_force_adr_[k];
    const mjtNum* t = sd + ft_torque_adr_[k];
    ft.force_sensor = -Eigen::Vector3d(f[0], f[1], f[2]) + ft_force_bias_[k];
    ft.torque_sensor = -Eigen::Vector3d(t[0], t[1], t[2]) + ft_torque_bias_[k];
    for (int a = 0; a < 3; ++a) {
      ft.force_sensor[a] += noise_.gaussian(options_.noise.ft_force_std_N);
      ft.torque_sensor[a] += noise_.gaussian(options_.noise.ft_torque_std_Nm);
    }
    ft.stamp_ns = now;
    ft.valid = true;
  }
  const mjtNum* quat = sd + imu_quat_adr_;
  state.imu.orientation_world_imu = Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]);
  state.imu.angular_velocity_imu = Eigen::Vector3d(sd[imu_gyro_adr_], sd[imu_gyro_adr_ + 1],
                                                   sd[imu_gyro_adr_ + 2]);
  // MuJoCo's accelerometer reports the specific force (a - g) in the site frame: +g up at rest.
  state.imu.linear_acceleration_imu = Eigen::Vector3d(
      sd[imu_accel_adr_], sd[imu_accel_adr_ + 1], sd[imu_accel_adr_ + 2]);
  if (options_.noise.imu_orientation_std_rad > 0.0) {
    // A small rotation vector in the IMU frame, applied on the IMU side.
    const Eigen::Vector3d rv(noise_.gaussian(options_.noise.imu_orientation_std_rad),
                             noise_.gaussian(options_.noise.imu_orientation_std_rad),
                             noise_.gaussian(options_.noise.imu_orientation_std_rad));
    const double angle = rv.norm();
    if (angle > 0.0)
      state.imu.orientation_world_imu =
          (state.imu.orientation_world_imu * Eigen::Quaterniond(Eigen::AngleAxisd(angle, rv / angle))).normalized();
  }
  for (int a = 0; a < 3; ++a) {
    state.imu.angular_velocity_imu[a] += gyro_bias_[a] + noise_.gaussian(options_.noise.imu_gyro_std_radps);
    state.imu.linear_acceleration_imu[a] += noise_.gaussian(options_.noise.imu_accel_std_mps2);
  }
  state.imu.stamp_ns = now;
  state.imu.valid = true;
  return failed_ ? HalStatus::Error : HalStatus::Ok;
}

HalStatus MujocoHal::write(const JointCommand& desired, JointCommand& applied) {
  return writeModes(desired, nullptr, applied);
}

HalStatus MujocoHal::writePerJointModes(const JointCommand& desired, const ServoMode* joint_modes,
                                        JointCommand& applied) {
  if (joint_modes == nullptr) return fail("writePerJointModes: no modes");
  return writeModes(desired, joint_modes, applied);
}

HalStatus MujocoHal::writeModes(const JointCommand& desired, const ServoMode* joint_modes,
                                JointCommand& applied) {
  if (lifecycle_ != LifecycleState::Active) return fail("write: not active");
  if (failed_) return HalStatus::Error;
  const auto n = static_cast<Eigen::Index>(desc_.joint_names.size());
  if (desired.position.size() != n || desired.velocity_ff.size() != n ||
      desired.torque_ff.size() != n || applied.position.size() != n ||
      applied.velocity_ff.size() != n || applied.torque_ff.size() != n)
    return fail("write: JointCommand not sized with resize(num_joints)");
  if (!desired.position.allFinite() || !desired.velocity_ff.allFinite() ||
      !desired.torque_ff.allFinite())
    return fail("write: non-finite value in the command; command not applied");

  const auto known = [](ServoMode m) {
    return static_cast<uint8_t>(m) <= static_cast<uint8_t>(ServoMode::Off);
  };
  bool modes_known = known(desired.mode);
  for (Eigen::Index i = 0; joint_modes != nullptr && i < n; ++i) modes_known &= known(joint_modes[i]);
  if (!modes_known) return fail("write: unknown servo mode; command not applied");

  for (size_t a = 0; a < servos_.size(); ++a) {
    Servo& s = servos_[a];
    const int i = s.controlled_index;
    const ServoMode mode = joint_modes != nullptr && i >= 0 ? joint_modes[i] : desired.mode;
    if (mode != s.mode) {
      // The position to hold in DampedHold: the last target, or where the joint is when
      // it was not under position control.
      if (mode == ServoMode::DampedHold &&
          (s.mode == ServoMode::ZeroTorqueDamping || s.mode == ServoMode::Off))
        s.target = data_->qpos[s.qpos_adr];
      setServoGain(a, mode);
    }
    double p = s.target;
    double v = 0.0;
    double t = 0.0;
    switch (mode) {
      case ServoMode::Position:
        if (i >= 0) {
          p = desired.position[i];
          if (s.limited) p = std::clamp(p, s.lower, s.upper);
          v = clampTo(desired.velocity_ff[i], s.velocity);
          t = clampTo(desired.torque_ff[i], s.effort);
        }
        s.target = p;
        // gain kp, bias -kp q - kd qd: ctrl carries the target and both feed-forwards so
        // that tau = kp (p - q) + kd (v - qd) + t, clamped as a whole at the effort.
        data_->ctrl[a] = p + (s.kd * v + t) / s.kp;
        break;
      case ServoMode::DampedHold:
        data_->ctrl[a] = p;
        break;
      case ServoMode::ZeroTorqueDamping:
      case ServoMode::Off:
        p = data_->qpos[s.qpos_adr];  // no position target: report where the joint is
        data_->ctrl[a] = 0.0;
        break;
    }
    if (i >= 0) {
      applied.position[i] = p;
      applied.velocity_ff[i] = v;
      applied.torque_ff[i] = t;
    }
  }
  applied.mode = desired.mode;
  applied.stamp_ns = clock_.nowNs();

  updateServoForceRanges();

  SinkScope scope(messages_);
  const auto wall_start = std::chrono::steady_clock::now();
  // Sensors are read only after the final forward pass: the substeps skip them.
  const int disable_flags = model_->opt.disableflags;
  model_->opt.disableflags = disable_flags | mjDSBL_SENSOR;
  try {
    for (int k = 0; k < substeps_; ++k) {
      if (k == 0 && model_->opt.integrator == mjINT_EULER) {
        // The state has not moved since the forward pass that ended the previous write()
        // (or configure/setInitialState): only ctrl and the servo gains changed, which
        // enter at the acceleration stage. Reuse the position and velocity stages
        // (kinematics, collision detection) and integrate as mj_step would.
        mj_forwardSkip(model_, data_, mjSTAGE_VEL, 1);
        mj_checkAcc(model_, data_);
        mj_Euler(model_, data_);
      } else {
        mj_step(model_, data_);
      }
      ++physics_steps_;
      ++stats_.steps;
      stats_.contacts_sum += data_->ncon;
      stats_.contacts_max = std::max(stats_.contacts_max, data_->ncon);
      stats_.rows_sum += data_->nefc;
      stats_.rows_max = std::max(stats_.rows_max, data_->nefc);
      for (int c = 0; c < data_->ncon; ++c) {
        const int adr = data_->contact[c].efc_address;
        stats_.sliding_sum += adr >= 0 && data_->efc_state[adr] == mjCNSTRSTATE_CONE;
      }
      stats_.iterations_sum += data_->solver_iter;
      stats_.iterations_max = std::max(stats_.iterations_max, data_->solver_iter);
    }
    // Sensors for the next read(): mj_step would evaluate them before integrating, i.e. one
    // physics step stale; one more forward pass makes them match the state read() reports.
    // (The next write() reuses its position and velocity stages.)
    model_->opt.disableflags = disable_flags;
    updateServoForceRanges();
    mj_forward(model_, data_);
    // The next write()'s constraint solve is at this same state with only the command
    // changed: this solution is a closer start than the last step's.
    mju_copy(data_->qacc_warmstart, data_->qacc, model_->nv);
    ++stats_.forward_passes;
    stats_.iterations_sum += data_->solver_iter;
    stats_.iterations_max = std::max(stats_.iterations_max, data_->solver_iter);
  } catch (const std::exception& e) {
    model_->opt.disableflags = disable_flags;
    failed_ = true;
    error_.set("write: %s", e.what());
    return HalStatus::Error;
  }
  stats_.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  // MuJoCo resets the state itself when the accelerations blow up: a failed simulation.
  if (data_->warning[mjWARN_BADQACC].number != bad_qacc_count_) {
    bad_qacc_count_ = data_->warning[mjWARN_BADQACC].number;
    failed_ = true;
    error_.set("write: physics diverged (MuJoCo reset the state after a bad acceleration) at "
               "t = %.4f s",
               static_cast<double>(clock_.nowNs()) * 1e-9);
    return HalStatus::Error;
  }
  return HalStatus::Ok;
}

void MujocoHal::groundTruth(SimGroundTruth& out) const {
  out.stamp_ns = clock_.nowNs();
  if (!model_ || !data_) return;
  const mjtNum* xp = data_->xpos + 3 * base_body_;
  const mjtNum* xq = data_->xquat + 4 * base_body_;
  out.base_pose_world.setIdentity();
  out.base_pose_world.translation() = Eigen::Vector3d(xp[0], xp[1], xp[2]);
  out.base_pose_world.linear() = Eigen::Quaterniond(xq[0], xq[1], xq[2], xq[3]).toRotationMatrix();
  mjtNum vel[6];
  // [angular; linear] of the base frame origin, world orientation.
  mj_objectVelocity(model_, data_, mjOBJ_BODY, base_body_, vel, 0);
  out.base_angular_velocity_world = Eigen::Vector3d(vel[0], vel[1], vel[2]);
  out.base_linear_velocity_world = Eigen::Vector3d(vel[3], vel[4], vel[5]);
  const mjtNum* sd = data_->sensordata;
  out.com_pos_world = Eigen::Vector3d(sd[com_pos_adr_], sd[com_pos_adr_ + 1], sd[com_pos_adr_ + 2]);
  out.com_vel_world = Eigen::Vector3d(sd[com_vel_adr_], sd[com_vel_adr_ + 1], sd[com_vel_adr_ + 2]);
  out.external_force_world.setZero();
  for (int b = 1; b < model_->nbody; ++b)
    out.external_force_world += Eigen::Vector3d(data_->xfrc_applied[6 * b], data_->xfrc_applied[6 * b + 1],
                                                data_->xfrc_applied[6 * b + 2]);
  for (size_t k = 0; k < 2; ++k) {
    const mjtNum* sp = data_->site_xpos + 3 * sole_site_[k];
    const mjtNum* sm = data_->site_xmat + 9 * sole_site_[k];
    out.sole_pose_world[k].setIdentity();
    out.sole_pose_world[k].translation() = Eigen::Vector3d(sp[0], sp[1], sp[2]);
    out.sole_pose_world[k].linear() =
        Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(sm);
    out.contact_force_world[k].setZero();
    out.contact_count[k] = 0;
    out.pads_in_contact[k] = 0;
  }
  // Pad compression: the penetration of its deepest contact (the pad's spring is the
  // contact's), zero for a pad touching nothing.
  for (size_t k = 0; k < 2; ++k)
    for (int g : pad_geoms_[k]) pad_compression_[static_cast<size_t>(g)] = 0.0;
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    for (int g : {con.geom1, con.geom2})
      if (geom_is_pad_[static_cast<size_t>(g)])
        pad_compression_[static_cast<size_t>(g)] = std::max(pad_compression_[static_cast<size_t>(g)], -con.dist);
  }
  for (size_t k = 0; k < 2; ++k) {
    double sum = 0.0;
    double largest = 0.0;
    for (int g : pad_geoms_[k]) {
      sum += pad_compression_[static_cast<size_t>(g)];
      largest = std::max(largest, pad_compression_[static_cast<size_t>(g)]);
    }
    out.sole_mean_compression_m[k] =
        pad_geoms_[k].empty() ? 0.0 : sum / static_cast<double>(pad_geoms_[k].size());
    out.sole_max_compression_m[k] = largest;
  }
  // Pads touching: count each pad geom once, however many contact points it has.
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    for (int g : {con.geom1, con.geom2}) {
      if (!geom_is_pad_[static_cast<size_t>(g)]) continue;
      bool first = true;
      for (int e = 0; e < c && first; ++e)
        first = data_->contact[e].geom1 != g && data_->contact[e].geom2 != g;
      if (first) ++out.pads_in_contact[static_cast<size_t>(geom_side_[static_cast<size_t>(g)])];
    }
  }
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    const int side1 = geom_side_[static_cast<size_t>(con.geom1)];
    const int side2 = geom_side_[static_cast<size_t>(con.geom2)];
    if (side1 < 0 && side2 < 0) continue;
    mjtNum f_contact[6];
    mj_contactForce(model_, data_, c, f_contact);
    // Contact frame rows: normal (from geom1 towards geom2), then two tangents. The force
    // in that frame acts on geom2; geom1 receives the opposite.
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> frame(con.frame);
    const Eigen::Vector3d f_on_geom2_world = frame.transpose() * Eigen::Vector3d(f_contact[0], f_contact[1], f_contact[2]);
    if (side2 >= 0) {
      out.contact_force_world[static_cast<size_t>(side2)] += f_on_geom2_world;
      ++out.contact_count[static_cast<size_t>(side2)];
    }
    if (side1 >= 0) {
      out.contact_force_world[static_cast<size_t>(side1)] -= f_on_geom2_world;
      ++out.contact_count[static_cast<size_t>(side1)];
    }
  }
}

}  // namespace softwalk::hal
