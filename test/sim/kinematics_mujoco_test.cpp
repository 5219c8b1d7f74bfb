// Cross-check of softwalk's floating-base kinematics against MuJoCo loading the same URDF.
//
// How MuJoCo is made to see the same floating-base tree: the URDF text gets, right after
// its <robot> tag,
//   <mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"
//                     inertiafromgeom="false"/></mujoco>
//   <link name="world"/>
//   <joint type="floating"> world -> (the URDF root) </joint>
// MuJoCo's URDF importer takes the link named "world" for its world body and turns the
// floating joint into a free joint, so every URDF link stays a body (fusestatic off) and
// the root floats. <collision> elements are removed and inertiafromgeom is off so that
// masses come from <inertial> only (as in softwalk) and no mesh file is needed. The text
// is handed to mj_loadXML through a VFS, so nothing is written to disk.
//
// MuJoCo's free joint velocity is [linear velocity of the body origin in world; angular
// velocity in the BODY frame], softwalk's is [same; angular velocity in WORLD]: the base
// angular columns convert as J_softwalk = J_mujoco * R_world_base^T.
#include "softwalk/kinematics.hpp"

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace softwalk {
namespace {

const std::string kFixture = SOFTWALK_TEST_DATA_DIR "/kinematics/branchy_robot.urdf";
const std::string kHrp4 = SOFTWALK_CONFIG_DIR "/robots/hrp4/hrp4.urdf";
constexpr double kTol = 1e-9;
constexpr int kConfigurations = 120;

// MuJoCo must not write MUJOCO_LOG.TXT; its error handler must not return.
std::vector<std::string>& mujocoWarnings() {
  static std::vector<std::string> warnings;
  return warnings;
}
void onMujocoWarning(const char* msg) { mujocoWarnings().emplace_back(msg); }
void onMujocoError(const char* msg) {
  std::fprintf(stderr, "MuJoCo error (aborting the test binary): %s\n", msg);
  std::fflush(stderr);
  std::_Exit(EXIT_FAILURE);
}
// Installs the handlers for one test and puts back whatever was there before, so that
// other tests in the same binary keep their own handling.
class ScopedMujocoHandlers {
 public:
  ScopedMujocoHandlers() : previous_warning_(mju_user_warning), previous_error_(mju_user_error) {
    mju_user_warning = onMujocoWarning;
    mju_user_error = onMujocoError;
  }
  ~ScopedMujocoHandlers() {
    mju_user_warning = previous_warning_;
    mju_user_error = previous_error_;
  }
  ScopedMujocoHandlers(const ScopedMujocoHandlers&) = delete;
  ScopedMujocoHandlers& operator=(const ScopedMujocoHandlers&) = delete;

 private:
  void (*previous_warning_)(const char*);
  void (*previous_error_)(const char*);
};

std::string readFile(const std::string& path) {
  std::ifstream file(path);
  std::stringstream buffer;
  buffer << file.rdbuf();
  return buffer.str();
}

// Removes every <tag ...>...</tag> and <tag .../> element (tags that do not nest).
std::string removeElements(std::string xml, const std::string& tag) {
  const std::string open = "<" + tag;
  const std::string close = "</" + tag + ">";
  for (size_t start = xml.find(open); start != std::string::npos; start = xml.find(open, start)) {
    const char after = xml[start + open.size()];
    if (after != ' ' && after != '>' && after != '/' && after != '\n' && after != '\t' &&
        after != '\r') {
      start += open.size();  // a longer tag name with the same prefix
      continue;
    }
    const size_t tag_end = xml.find('>', start);
    size_t end;
    if (tag_end != std::string::npos && xml[tag_end - 1] == '/') {
      end = tag_end + 1;
    } else {
      end = xml.find(close, start);
      end = end == std::string::npos ? xml.size() : end + close.size();
    }
    xml.erase(start, end - start);
  }
  return xml;
}

std::string urdfForMujoco(const std::string& urdf, const std::string& root_link) {
  std::string xml = removeElements(urdf, "collision");
  const size_t robot = xml.find("<robot");
  const size_t insert_at = xml.find('>', robot) + 1;
  const std::string extra =
      "\n<mujoco><compiler fusestatic=\"false\" discardvisual=\"true\" "
      "balanceinertia=\"false\" inertiafromgeom=\"false\"/></mujoco>\n"
      "<link name=\"world\"/>\n"
      "<joint name=\"softwalk_test_floating_base\" type=\"floating\">"
      "<parent link=\"world\"/><child link=\"" +
      root_link + "\"/></joint>\n";
  xml.insert(insert_at, extra);
  return xml;
}

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

MjModelPtr loadFromText(const std::string& xml, std::string& error) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "softwalk_kinematics_check.urdf";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    error = "mj_makeEmptyFileVFS failed";
    return nullptr;
  }
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs->filedata[mj_findFileVFS(vfs.get(), name)]));
  char err[1000] = "";
  MjModelPtr m(mj_loadXML(name, vfs.get(), err, sizeof(err)));
  mj_deleteVFS(vfs.get());
  error = err;
  return m;
}

Eigen::Isometry3d randomFarBase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double heading = M_PI * u(rng);
  T.translation() = Eigen::Vector3d(100.0 * std::cos(heading), 100.0 * std::sin(heading),
                                    0.75 + 0.2 * u(rng));
  const Eigen::Vector3d tilt_axis(u(rng), u(rng), 0.0);
  T.linear() = (Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(0.5 * u(rng), tilt_axis.normalized()))
                   .toRotationMatrix();
  return T;
}

void compareWithMujoco(const std::string& urdf_path) {
  const ScopedMujocoHandlers handlers;
  mujocoWarnings().clear();
  const KinematicModel model = KinematicModel::fromUrdfFile(urdf_path, "");
  std::string error;
  MjModelPtr m = loadFromText(urdfForMujoco(readFile(urdf_path), model.baseFrameName()), error);
  ASSERT_TRUE(m) << "MuJoCo could not load " << urdf_path << ": " << error;
  MjDataPtr d(mj_makeData(m.get()));
  ASSERT_TRUE(d);

  // Same tree: one free joint plus ours, one world body plus ours, same velocity size.
  ASSERT_EQ(m->njnt, model.numJoints() + 1);
  ASSERT_EQ(m->nbody, model.numFrames() + 1);
  ASSERT_EQ(m->nv, model.nv());
  const int root_body = mj_name2id(m.get(), mjOBJ_BODY, model.baseFrameName().c_str());
  ASSERT_GE(root_body, 1);
  const int free_joint = m->body_jntadr[root_body];
  ASSERT_EQ(m->jnt_type[free_joint], mjJNT_FREE);
  const int free_qpos = m->jnt_qposadr[free_joint];
  const int free_dof = m->jnt_dofadr[free_joint];
  EXPECT_NEAR(m->body_subtreemass[root_body], model.totalMass(), 1e-12);

  std::vector<int> body_of_frame(static_cast<size_t>(model.numFrames()));
  for (int f = 0; f < model.numFrames(); ++f) {
    const std::string& name = model.frameNames()[static_cast<size_t>(f)];
    body_of_frame[static_cast<size_t>(f)] = mj_name2id(m.get(), mjOBJ_BODY, name.c_str());
    ASSERT_GE(body_of_frame[static_cast<size_t>(f)], 0) << "no MuJoCo body " << name;
  }
  std::vector<int> qpos_of_joint(static_cast<size_t>(model.numJoints()));
  std::vector<int> dof_of_joint(static_cast<size_t>(model.numJoints()));
  for (int j = 0; j < model.numJoints(); ++j) {
    const std::string& name = model.jointNames()[static_cast<size_t>(j)];
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, name.c_str());
    ASSERT_GE(id, 0) << "no MuJoCo joint " << name;
    const bool prismatic = model.jointType(j) == KinematicModel::JointType::Prismatic;
    EXPECT_EQ(m->jnt_type[id], prismatic ? mjJNT_SLIDE : mjJNT_HINGE) << name;
    // Limits read independently by both parsers.
    const bool limited = std::isfinite(model.jointLower()[j]);
    EXPECT_EQ(m->jnt_limited[id] != 0, limited) << name;
    if (limited) {
      EXPECT_DOUBLE_EQ(m->jnt_range[2 * id], model.jointLower()[j]) << name;
      EXPECT_DOUBLE_EQ(m->jnt_range[2 * id + 1], model.jointUpper()[j]) << name;
    }
    qpos_of_joint[static_cast<size_t>(j)] = m->jnt_qposadr[id];
    dof_of_joint[static_cast<size_t>(j)] = m->jnt_dofadr[id];
  }

  KinematicData data(model);
  using RowMajor3N = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor3N jacp(3, m->nv), jacr(3, m->nv), jac_com(3, m->nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv()), J_mj(6, model.nv());
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jc(3, model.nv()), Jc_mj(3, model.nv());
  std::mt19937 rng(2017);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst_pos = 0, worst_rot = 0, worst_com = 0, worst_jac = 0, worst_jcom = 0;

  for (int trial = 0; trial < kConfigurations; ++trial) {
    const Eigen::Isometry3d base = randomFarBase(rng);
    Eigen::VectorXd q(model.numJoints());
    for (int j = 0; j < model.numJoints(); ++j) {
      const double lo = std::isfinite(model.jointLower()[j]) ? model.jointLower()[j] : -M_PI;
      const double hi = std::isfinite(model.jointUpper()[j]) ? model.jointUpper()[j] : M_PI;
      q[j] = lo + (hi - lo) * unit(rng);
    }
    ASSERT_TRUE(forwardKinematics(model, data, base, q));

    const Eigen::Quaterniond base_quat(base.linear());
    for (int i = 0; i < 3; ++i) d->qpos[free_qpos + i] = base.translation()[i];
    d->qpos[free_qpos + 3] = base_quat.w();
    d->qpos[free_qpos + 4] = base_quat.x();
    d->qpos[free_qpos + 5] = base_quat.y();
    d->qpos[free_qpos + 6] = base_quat.z();
    for (int j = 0; j < model.numJoints(); ++j)
      d->qpos[qpos_of_joint[static_cast<size_t>(j)]] = q[j];
    mj_kinematics(m.get(), d.get());
    mj_comPos(m.get(), d.get());

    // Map a MuJoCo Jacobian column set to softwalk's velocity order and convention.
    const Eigen::Matrix3d R_base_T = base.linear().transpose();
    auto toSoftwalk = [&](const RowMajor3N& src, auto&& dst) {
      dst.template leftCols<3>() = src.middleCols<3>(free_dof);
      dst.template middleCols<3>(3) = src.middleCols<3>(free_dof + 3) * R_base_T;
      for (int j = 0; j < model.numJoints(); ++j)
        dst.col(6 + j) = src.col(dof_of_joint[static_cast<size_t>(j)]);
    };

    for (int f = 0; f < model.numFrames(); ++f) {
      const int b = body_of_frame[static_cast<size_t>(f)];
      const std::string& name = model.frameNames()[static_cast<size_t>(f)];
      const Eigen::Map<const Eigen::Vector3d> xpos(d->xpos + 3 * b);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> xmat(d->xmat + 9 * b);
      const double pos_err = (framePose(data, f).translation() - xpos).cwiseAbs().maxCoeff();
      const double rot_err = (framePose(data, f).linear() - xmat).cwiseAbs().maxCoeff();
      worst_pos = std::max(worst_pos, pos_err);
      worst_rot = std::max(worst_rot, rot_err);
      ASSERT_LT(pos_err, kTol) << "position of " << name << " at trial " << trial;
      ASSERT_LT(rot_err, kTol) << "rotation of " << name << " at trial " << trial;

      mj_jacBody(m.get(), d.get(), jacp.data(), jacr.data(), b);
      toSoftwalk(jacp, J_mj.topRows<3>());
      toSoftwalk(jacr, J_mj.bottomRows<3>());
      ASSERT_TRUE(frameJacobian(model, data, f, J));
      const double jac_err = (J - J_mj).cwiseAbs().maxCoeff();
      worst_jac = std::max(worst_jac, jac_err);
      ASSERT_LT(jac_err, kTol) << "Jacobian of " << name << " at trial " << trial << "\nours\n"
                               << J << "\nMuJoCo\n" << J_mj;
    }

    const Eigen::Map<const Eigen::Vector3d> com_mj(d->subtree_com + 3 * root_body);
    const double com_err = (centerOfMass(data) - com_mj).cwiseAbs().maxCoeff();
    worst_com = std::max(worst_com, com_err);
    ASSERT_LT(com_err, kTol) << "COM at trial " << trial;

    mj_jacSubtreeCom(m.get(), d.get(), jac_com.data(), root_body);
    toSoftwalk(jac_com, Jc_mj);
    ASSERT_TRUE(comJacobian(model, data, Jc));
    const double jcom_err = (Jc - Jc_mj).cwiseAbs().maxCoeff();
    worst_jcom = std::max(worst_jcom, jcom_err);
    ASSERT_LT(jcom_err, kTol) << "COM Jacobian at trial " << trial;
  }
  for (const std::string& w : mujocoWarnings()) ADD_FAILURE() << "MuJoCo warning: " << w;
  std::printf("%s: %d configurations, worst |diff|: pose %.1e m / %.1e, COM %.1e m, "
              "frame J %.1e, COM J %.1e\n",
              urdf_path.c_str(), kConfigurations, worst_pos, worst_rot, worst_com, worst_jac,
              worst_jcom);
}

TEST(KinematicsVsMujoco, FixtureRobot) { compareWithMujoco(kFixture); }

TEST(KinematicsVsMujoco, Hrp4) {
  ASSERT_TRUE(std::ifstream(kHrp4).good()) << kHrp4 << " must be in the tree";
  compareWithMujoco(kHrp4);
}

}  // namespace
}  // namespace softwalk
