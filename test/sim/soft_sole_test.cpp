// The soft sole (SoleKind::SoftPads): its calibration against the elastic block, and what
// MuJoCo really does with it.
//
// The rig: a floating block carrying a left foot whose sole frame is the block origin
// (mass at the sole frame, so a vertical load there makes no moment) and a right foot held
// 0.4 m up and 0.6 m aside, never touching. Placed away from the origin and yawed, gravity
// off, loaded through xfrc_applied with a known wrench at the sole frame: every measured
// stiffness is the pads' and MuJoCo contacts' doing, nothing else.
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/sim/world.hpp"

#include "softwalk/config.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace softwalk::sim {
namespace {

constexpr double kG = 9.81;

std::string rigUrdf() {
  auto fixed = [](const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& xyz) {
    return "<joint name=\"" + name + "\" type=\"fixed\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/><origin xyz=\"" + xyz + "\"/></joint>\n";
  };
  auto foot = [](const std::string& name) {
    return "<link name=\"" + name +
           "\"><inertial><origin xyz=\"0 0 0.015\"/><mass value=\"0.578\"/><inertia ixx=\"0.001\" "
           "iyy=\"0.003\" izz=\"0.003\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision>"
           "<origin xyz=\"0 0 0.015\"/><geometry><box size=\"0.224 0.13 0.03\"/></geometry>"
           "</collision></link>\n";
  };
  std::string x = "<?xml version=\"1.0\"?>\n<robot name=\"sole_rig\">\n";
  x += "<link name=\"body\"><inertial><origin xyz=\"0 0 0\"/><mass value=\"1.0\"/><inertia "
       "ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n";
  x += "<link name=\"imu\"/>\n" + fixed("imu_fixed", "body", "imu", "0 0 0.1");
  x += "<link name=\"l_ft\"/>\n" + fixed("l_ft_fixed", "body", "l_ft", "0 0 0");
  x += foot("l_foot") + fixed("l_foot_fixed", "l_ft", "l_foot", "0 0 0");
  x += "<link name=\"l_sole\"/>\n" + fixed("l_sole_fixed", "l_foot", "l_sole", "0 0 0");
  x += "<link name=\"r_ft\"/>\n" + fixed("r_ft_fixed", "body", "r_ft", "0 0.6 0.4");
  x += foot("r_foot") + fixed("r_foot_fixed", "r_ft", "r_foot", "0 0 0");
  x += "<link name=\"r_sole\"/>\n" + fixed("r_sole_fixed", "r_foot", "r_sole", "0 0 0");
  x += "</robot>\n";
  return x;
}

RobotDescription rigDescription() {
  RobotDescription d;
  d.name = "sole_rig";
  d.base_link = "body";
  d.sole_frames = {"l_sole", "r_sole"};
  d.ft_sensor_frames = {"l_ft", "r_ft"};
  d.imu_frame = "imu";
  d.torso_frame = "body";
  d.sole = {0.112, 0.065, 0.7};
  return d;
}

WorldOptions softOptions() {
  WorldOptions o;
  o.sole = SoleKind::SoftPads;
  o.gravity_mps2 = 0.0;
  return o;
}

/// The rig loaded in MuJoCo, left sole frame at (x, y) yawed by yaw, its unloaded pads on
/// the ground below it.
struct Rig {
  WorldModel world;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int sole_body = -1;
  int sole_site = -1;
  Eigen::Vector2d xy{1.2, -0.4};
  double yaw = 0.6;

  explicit Rig(const WorldOptions& o, Eigen::Vector2d at = {1.2, -0.4}, double yaw_rad = 0.6)
      : xy(at), yaw(yaw_rad) {
    world = buildWorldFromUrdfString(rigUrdf(), "sole_rig.urdf", rigDescription(), o);
    std::unique_ptr<mjVFS> vfs(new mjVFS);
    mj_defaultVFS(vfs.get());
    mj_makeEmptyFileVFS(vfs.get(), "rig.xml", static_cast<int>(world.mjcf.size()));
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "rig.xml")], world.mjcf.data(), world.mjcf.size());
    char err[512] = "";
    m = mj_loadXML("rig.xml", vfs.get(), err, sizeof(err));
    mj_deleteVFS(vfs.get());
    if (!m) throw std::runtime_error(std::string("rig: ") + err);
    finishLoadedModel(world, m);
    d = mj_makeData(m);
    sole_body = mj_name2id(m, mjOBJ_BODY, "l_sole");
    sole_site = mj_name2id(m, mjOBJ_SITE, "l_sole");
    // Rest the highest terrain point under the pads on the pads.
    double lift = -1e9;
    const Eigen::Matrix3d R = yawRotation();
    for (const SolePad& p : world.sole_pads[0]) {
      const Eigen::Vector3d q = Eigen::Vector3d(xy.x(), xy.y(), 0.0) + R * Eigen::Vector3d(p.x_m, p.y_m, 0.0);
      lift = std::max(lift, groundHeightAt(world, q.x(), q.y()));
    }
    d->qpos[0] = xy.x();
    d->qpos[1] = xy.y();
    d->qpos[2] = lift + world.sole_thickness_m[0];
    d->qpos[3] = std::cos(yaw / 2);
    d->qpos[6] = std::sin(yaw / 2);
    mj_forward(m, d);
  }
  ~Rig() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  Eigen::Matrix3d yawRotation() const { return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

  /// Applies force_sole (in the sole frame, at the sole frame origin) and torque_sole (sole
  /// frame) and steps until still.
  void load(const Eigen::Vector3d& force_sole, const Eigen::Vector3d& torque_sole, double seconds = 0.6) {
    const int steps = static_cast<int>(seconds / m->opt.timestep);
    for (int k = 0; k < steps; ++k) {
      const Eigen::Matrix3d R = soleRotation();
      const Eigen::Vector3d f = R * force_sole;
      const Eigen::Vector3d t = R * torque_sole;
      for (int a = 0; a < 3; ++a) {
        d->xfrc_applied[6 * sole_body + a] = f[a];
        d->xfrc_applied[6 * sole_body + 3 + a] = t[a];
      }
      mj_step(m, d);
    }
    mj_forward(m, d);
  }
  Eigen::Matrix3d soleRotation() const {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * sole_site);
  }
  Eigen::Vector3d solePosition() const {
    return Eigen::Vector3d(d->site_xpos[3 * sole_site], d->site_xpos[3 * sole_site + 1], d->site_xpos[3 * sole_site + 2]);
  }
  /// A pad's compression: the penetration of its deepest contact (0 when it touches nothing).
  double padCompression(const SolePad& p) const {
    const int g = mj_name2id(m, mjOBJ_GEOM, p.geom.c_str());
    double c = 0.0;
    for (int k = 0; k < d->ncon; ++k)
      if (d->contact[k].geom1 == g || d->contact[k].geom2 == g) c = std::max(c, -d->contact[k].dist);
    return c;
  }
  int padContacts(const SolePad& p) const {
    const int g = mj_name2id(m, mjOBJ_GEOM, p.geom.c_str());
    int n = 0;
    for (int k = 0; k < d->ncon; ++k) n += d->contact[k].geom1 == g || d->contact[k].geom2 == g;
    return n;
  }
  /// Force the ground exerts on one pad along its contact normal [N].
  double padNormalForce(const SolePad& p) const {
    const int g = mj_name2id(m, mjOBJ_GEOM, p.geom.c_str());
    double f = 0.0;
    for (int c = 0; c < d->ncon; ++c)
      if (d->contact[c].geom1 == g || d->contact[c].geom2 == g) {
        mjtNum fc[6];
        mj_contactForce(m, d, c, fc);
        f += fc[0];
      }
    return f;
  }
  /// Vertical (world z) force the ground exerts on one pad [N].
  double padForce(const SolePad& p) const {
    const int g = mj_name2id(m, mjOBJ_GEOM, p.geom.c_str());
    double f = 0.0;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      if (con.geom1 != g && con.geom2 != g) continue;
      mjtNum fc[6];
      mj_contactForce(m, d, c, fc);
      // Contact frame rows: normal (geom1 -> geom2), two tangents; the force acts on geom2.
      double fz = 0.0;
      for (int r = 0; r < 3; ++r) fz += con.frame[3 * r + 2] * fc[r];
      f += con.geom2 == g ? fz : -fz;
    }
    return f;
  }
  /// Rotation of the sole about its own x (roll) and y (pitch) axes [rad].
  Eigen::Vector2d rollPitch() const {
    const Eigen::Matrix3d rel = yawRotation().transpose() * soleRotation();
    const Eigen::AngleAxisd aa(rel);
    const Eigen::Vector3d rv = aa.angle() * aa.axis();
    return rv.head<2>();
  }
};

TEST(SoftSole, PadLayoutsMatchTheElasticBlock) {
  const SoleGeometry sole{0.112, 0.065, 0.7};
  SoftSoleOptions o;
  const double l = 0.224, w = 0.13, h = o.thickness_m, e = o.young_modulus_Pa;
  // The block (DESIGN.md section 3): k_z = E A / h, roll E l w^3 / (12 h), pitch E w l^3 / (12 h).
  const auto expect_block = [&](const SoleModel& m) {
    EXPECT_NEAR(m.vertical_N_per_m, e * l * w / h, 1e-9 * m.vertical_N_per_m);
    EXPECT_NEAR(m.roll_Nm_per_rad, e * l * w * w * w / (12 * h), 1e-9 * m.roll_Nm_per_rad);
    EXPECT_NEAR(m.pitch_Nm_per_rad, e * w * l * l * l / (12 * h), 1e-9 * m.pitch_Nm_per_rad);
  };
  ASSERT_EQ(o.layout, PadLayout::Nodes);
  // The four corners (1/12 of the sole each) and the centre (2/3): exact for the integrals
  // of 1, x^2 and y^2, and reaching the corners.
  {
    SoftSoleOptions five_pads = o;
    five_pads.layout = PadLayout::CornersCentre;
    const std::vector<SolePad> five = layoutSolePads(sole, five_pads);
    ASSERT_EQ(five.size(), 5u);
    expect_block(computeSoleModel(sole, five_pads, five));
    int corners = 0;
    double kx = 0.0, ky = 0.0, kxy = 0.0;
    for (const SolePad& p : five) {
      const bool corner = std::abs(p.x_m) == 0.112 && std::abs(p.y_m) == 0.065;
      const bool centre = p.x_m == 0.0 && p.y_m == 0.0;
      EXPECT_TRUE(corner || centre) << p.x_m << ", " << p.y_m;
      corners += corner;
      EXPECT_NEAR(p.area_m2, (corner ? 1.0 / 12.0 : 2.0 / 3.0) * l * w, 1e-15);
      kx += p.stiffness_N_per_m * p.x_m;
      ky += p.stiffness_N_per_m * p.y_m;
      kxy += p.stiffness_N_per_m * p.x_m * p.y_m;
    }
    EXPECT_EQ(corners, 4);
    // No coupling: the stiffness centroid at the sole centre, no roll-pitch product.
    EXPECT_NEAR(kx, 0.0, 1e-9);
    EXPECT_NEAR(ky, 0.0, 1e-9);
    EXPECT_NEAR(kxy, 0.0, 1e-9);
  }
  // Default: 3 x 3 nodes on the edges and corners, Simpson weights 1/6, 4/6, 1/6 per axis:
  // exact, since Simpson's rule integrates x^2 exactly.
  const std::vector<SolePad> pads = layoutSolePads(sole, o);
  ASSERT_EQ(pads.size(), 9u);
  const SoleModel sm = computeSoleModel(sole, o, pads);
  EXPECT_NEAR(sm.analytic_vertical_N_per_m, e * l * w / h, 1e-6 * sm.analytic_vertical_N_per_m);
  EXPECT_NEAR(sm.analytic_roll_Nm_per_rad, e * l * w * w * w / (12 * h), 1e-9 * sm.analytic_roll_Nm_per_rad);
  EXPECT_NEAR(sm.analytic_pitch_Nm_per_rad, e * w * l * l * l / (12 * h), 1e-9 * sm.analytic_pitch_Nm_per_rad);
  expect_block(sm);
  // The pads reach the sole's edges and corners (the CoP can too); the corner pad carries
  // 1/36 of the sole, the centre 16/36.
  double x_max = 0.0, y_max = 0.0;
  for (const SolePad& p : pads) {
    x_max = std::max(x_max, std::abs(p.x_m));
    y_max = std::max(y_max, std::abs(p.y_m));
    EXPECT_NEAR(p.stiffness_N_per_m, e * p.area_m2 / h, 1e-9 * p.stiffness_N_per_m);
    EXPECT_NEAR(p.damping_Ns_per_m, o.retardation_time_s * p.stiffness_N_per_m, 1e-12 * p.stiffness_N_per_m);
  }
  EXPECT_DOUBLE_EQ(x_max, 0.112);
  EXPECT_DOUBLE_EQ(y_max, 0.065);
  EXPECT_NEAR(sm.pad_stiffness_N_per_m, sm.vertical_N_per_m * 16.0 / 36.0, 1e-9 * sm.vertical_N_per_m);
  // Today's calibration (8 x 5 equal cells, the model before) is within 5 % of it.
  SoftSoleOptions cells = o;
  cells.layout = PadLayout::Cells;
  cells.pads_x = 8;
  cells.pads_y = 5;
  const SoleModel sc = computeSoleModel(sole, cells, layoutSolePads(sole, cells));
  EXPECT_NEAR(sc.vertical_N_per_m, 310613.3, 0.1);
  EXPECT_NEAR(sc.roll_Nm_per_rad, 419.95, 0.01);
  EXPECT_NEAR(sc.pitch_Nm_per_rad, 1278.48, 0.01);
  EXPECT_NEAR(sm.roll_Nm_per_rad / sc.roll_Nm_per_rad, 1.0, 0.05);
  EXPECT_NEAR(sm.pitch_Nm_per_rad / sc.pitch_Nm_per_rad, 1.0, 0.05);
  // Cells: n equal cells across give exactly (1 - 1/n^2) of the block, the block in the limit.
  EXPECT_NEAR(sc.vertical_N_per_m, sc.analytic_vertical_N_per_m, 1e-9 * sc.vertical_N_per_m);
  EXPECT_NEAR(sc.roll_Nm_per_rad / sc.analytic_roll_Nm_per_rad, 1.0 - 1.0 / 25.0, 1e-9);
  EXPECT_NEAR(sc.pitch_Nm_per_rad / sc.analytic_pitch_Nm_per_rad, 1.0 - 1.0 / 64.0, 1e-9);
  SoftSoleOptions fine = cells;
  fine.pads_x = fine.pads_y = 40;
  const SoleModel sf = computeSoleModel(sole, fine, layoutSolePads(sole, fine));
  EXPECT_NEAR(sf.roll_Nm_per_rad / sf.analytic_roll_Nm_per_rad, 1.0, 1e-3);
  EXPECT_NEAR(sf.pitch_Nm_per_rad / sf.analytic_pitch_Nm_per_rad, 1.0, 1e-3);
  // Composite Simpson on more nodes is exact too.
  SoftSoleOptions nodes5 = o;
  nodes5.pads_x = 7;
  nodes5.pads_y = 5;
  const SoleModel s5 = computeSoleModel(sole, nodes5, layoutSolePads(sole, nodes5));
  EXPECT_NEAR(s5.roll_Nm_per_rad / s5.analytic_roll_Nm_per_rad, 1.0, 1e-12);
  EXPECT_NEAR(s5.pitch_Nm_per_rad / s5.analytic_pitch_Nm_per_rad, 1.0, 1e-12);
  EXPECT_NEAR(s5.vertical_N_per_m / s5.analytic_vertical_N_per_m, 1.0, 1e-12);
}

TEST(SoftSole, BadPadOptionsAreRejectedWithTheirName) {
  const SoleGeometry sole{0.112, 0.065, 0.7};
  auto error = [&](const SoftSoleOptions& o) -> std::string {
    try {
      layoutSolePads(sole, o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  SoftSoleOptions o;
  o.pads_x = 4;  // Simpson needs an odd count
  EXPECT_NE(error(o).find("odd"), std::string::npos) << error(o);
  o = SoftSoleOptions{};
  o.layout = PadLayout::Cells;
  o.pads_y = 1;
  EXPECT_NE(error(o).find("pads_x and pads_y"), std::string::npos) << error(o);
  o = SoftSoleOptions{};
  o.pad_radius_m = 0.05;  // larger than the 30 mm layer
  EXPECT_NE(error(o).find("pad_radius_m"), std::string::npos) << error(o);
  o = SoftSoleOptions{};
  o.contact_impedance = 0.9;
  EXPECT_NE(error(o).find("contact_impedance"), std::string::npos) << error(o);
  o = SoftSoleOptions{};
  o.friction_stiction_speed_mps = 0.0;
  EXPECT_NE(error(o).find("friction_stiction_speed_mps"), std::string::npos) << error(o);
}

TEST(SoftSole, MassIsKeptPadsAddNoDofAndTouchOnlyTheGround) {
  const WorldOptions o = softOptions();
  Rig rig(o);
  const int root = mj_name2id(rig.m, mjOBJ_BODY, "body");
  EXPECT_NEAR(rig.m->body_subtreemass[root], 1.0 + 2 * 0.578, 1e-12);
  EXPECT_NEAR(rig.world.total_mass_kg, 1.0 + 2 * 0.578, 1e-12);
  const int foot = mj_name2id(rig.m, mjOBJ_BODY, "l_foot");
  EXPECT_NEAR(rig.m->body_mass[foot], 0.578, 1e-12);  // the pads weigh nothing
  ASSERT_EQ(rig.world.sole_pads[0].size(), 9u);
  // No DOF, no body: the floating block is the only DOF of the rig, as with rigid soles.
  EXPECT_EQ(rig.m->nv, 6);
  WorldOptions rigid = o;
  rigid.sole = SoleKind::RigidFootBox;
  const WorldModel rw = buildWorldFromUrdfString(rigUrdf(), "sole_rig.urdf", rigDescription(), rigid);
  EXPECT_EQ(static_cast<int>(rw.frames.size()), rig.m->nbody - 1);
  // The pads' geoms touch the ground geoms only: not each other, not the foot.
  const int pad = mj_name2id(rig.m, mjOBJ_GEOM, rig.world.sole_pads[0][0].geom.c_str());
  const int other = mj_name2id(rig.m, mjOBJ_GEOM, rig.world.sole_pads[0][1].geom.c_str());
  const int ground = mj_name2id(rig.m, mjOBJ_GEOM, kGroundGeomName);
  EXPECT_EQ(rig.m->geom_bodyid[pad], rig.sole_body);
  auto collide = [&](int a, int b) {
    return (rig.m->geom_contype[a] & rig.m->geom_conaffinity[b]) ||
           (rig.m->geom_contype[b] & rig.m->geom_conaffinity[a]);
  };
  EXPECT_TRUE(collide(pad, ground));
  EXPECT_FALSE(collide(pad, other));
  for (int g = 0; g < rig.m->ngeom; ++g) {
    if (rig.m->geom_bodyid[g] == foot) {
      EXPECT_FALSE(collide(pad, g));
    }
  }
  // Unloaded: pads just touching, the sole frame one thickness above the ground.
  EXPECT_NEAR(rig.solePosition().z(), o.soft_sole.thickness_m, 1e-12);
}

TEST(SoftSole, EachPadContactIsItsSpringAndDamper) {
  // Loaded and at rest, every pad pushes with k_i times its penetration; moving into the
  // ground at v, with c_i v more (the damper), at the same penetration.
  Rig rig(softOptions());
  rig.load(Eigen::Vector3d(0, 0, -250.0), Eigen::Vector3d(0.5, -1.0, 0.0));
  double total = 0.0;
  for (const SolePad& p : rig.world.sole_pads[0]) {
    ASSERT_EQ(rig.padContacts(p), 1) << p.geom;
    const double f = rig.padNormalForce(p);
    total += f;
    EXPECT_NEAR(f, p.stiffness_N_per_m * rig.padCompression(p), 1e-3 * f + 1e-3) << p.geom;
  }
  EXPECT_NEAR(total, 250.0, 0.01 * 250.0);
  std::vector<double> at_rest;
  for (const SolePad& p : rig.world.sole_pads[0]) at_rest.push_back(rig.padNormalForce(p));
  const double v = 0.01;  // m/s down, along the sole normal (the sole is level)
  const Eigen::Vector3d v_world = rig.soleRotation() * Eigen::Vector3d(0, 0, -v);
  for (int a = 0; a < 3; ++a) rig.d->qvel[a] = v_world[a];
  for (int a = 3; a < 6; ++a) rig.d->qvel[a] = 0.0;
  mj_forward(rig.m, rig.d);
  double worst = 0.0;
  for (size_t i = 0; i < rig.world.sole_pads[0].size(); ++i) {
    const SolePad& p = rig.world.sole_pads[0][i];
    const double df = rig.padNormalForce(p) - at_rest[i];
    EXPECT_NEAR(df, p.damping_Ns_per_m * v, 0.01 * p.damping_Ns_per_m * v) << p.geom;
    worst = std::max(worst, std::abs(df / (p.damping_Ns_per_m * v) - 1.0));
  }
  std::printf("[ PADS     ] force per penetration rate = c_i within %.2f %%\n", 100.0 * worst);
}

TEST(SoftSole, FrictionSticksBelowTheConeAndSlidesBeyond) {
  // 200 N along the sole normal and a sideways force: at 0.3 of the friction cone the sole
  // creeps at about 0.3 of the stiction speed; beyond the cone it slides.
  const WorldOptions o = softOptions();
  const double mu = rigDescription().sole.friction;
  const double v_s = o.soft_sole.friction_stiction_speed_mps;
  for (double ratio : {0.3, 1.2}) {
    Rig rig(o);
    rig.load(Eigen::Vector3d(0, 0, -200.0), Eigen::Vector3d::Zero());
    // The sole's bottom under the sole frame: what slides (the sole frame, one thickness
    // above it, also moves as the sideways force tilts the sole).
    auto bottom = [&]() -> Eigen::Vector3d { return rig.solePosition() + rig.soleRotation() * Eigen::Vector3d(0, 0, -o.soft_sole.thickness_m); };
    const Eigen::Vector3d x0 = bottom();
    const double seconds = 0.5;
    rig.load(Eigen::Vector3d(ratio * mu * 200.0, 0, -200.0), Eigen::Vector3d::Zero(), seconds);
    const Eigen::Vector3d moved = rig.soleRotation().transpose() * (bottom() - x0);
    if (ratio < 1.0) {
      EXPECT_LT(moved.x(), 2.0 * ratio * v_s * seconds) << "creeps faster than regularised Coulomb friction";
      EXPECT_GT(moved.x(), 0.3 * ratio * v_s * seconds);
      EXPECT_LT(std::abs(moved.y()), 0.1 * moved.x());
    } else {
      EXPECT_GT(moved.norm(), 0.1) << "still sticks beyond the friction cone";
    }
    std::printf("[ FRICTION ] %.1f of the cone: %.3f mm in %.1f s\n", ratio, 1e3 * moved.norm(), seconds);
  }
}

TEST(SoftSole, VerticalCompressionIsLoadOverStiffness) {
  Rig rig(softOptions());
  const SoleModel& sm = rig.world.sole_model[0];
  const double h = sm.thickness_m;
  for (double load : {150.0, 400.0}) {
    rig.load(Eigen::Vector3d(0, 0, -load), Eigen::Vector3d::Zero());
    const double sink = h - rig.solePosition().z();  // the pads' penetration is the foam's compression
    EXPECT_NEAR(sink, load / sm.vertical_N_per_m, 0.02 * load / sm.vertical_N_per_m) << load << " N";
    std::printf("[ SOLE     ] %.0f N: sinks %.4f mm, load / k_z = %.4f mm (k_z measured %.0f N/m)\n", load,
                1e3 * sink, 1e3 * load / sm.vertical_N_per_m, load / sink);
    EXPECT_LT(rig.rollPitch().norm(), 1e-4);
  }
}

TEST(SoftSole, RollAndPitchStiffnessMatchTheSoleModel) {
  Rig rig(softOptions());
  const SoleModel& sm = rig.world.sole_model[0];
  // Preloaded so that no pad lifts (CoP inside the middle third: 1 cm of 2.2 across, 2.5 cm
  // of 3.7 along; the pads are on the sole's edges), then a known moment.
  const double preload = 200.0;
  rig.load(Eigen::Vector3d(0, 0, -preload), Eigen::Vector3d::Zero());
  const Eigen::Vector2d rp0 = rig.rollPitch();
  // The load follows the sole (applied along its normal through the sole frame origin): its
  // line of action stays through the centre of the contact plane the sole rotates about,
  // so it adds no geometric stiffness.
  const double roll_moment = 2.0;
  rig.load(Eigen::Vector3d(0, 0, -preload), Eigen::Vector3d(roll_moment, 0, 0));
  const Eigen::Vector2d rp_roll = rig.rollPitch() - rp0;
  const double k_roll = roll_moment / rp_roll.x();
  EXPECT_NEAR(k_roll, sm.roll_Nm_per_rad, 0.025 * sm.roll_Nm_per_rad);
  EXPECT_LT(std::abs(rp_roll.y()), 0.01 * std::abs(rp_roll.x()));
  const double pitch_moment = 5.0;
  rig.load(Eigen::Vector3d(0, 0, -preload), Eigen::Vector3d(0, pitch_moment, 0));
  const Eigen::Vector2d rp_pitch = rig.rollPitch() - rp0;
  const double k_pitch = pitch_moment / rp_pitch.y();
  EXPECT_NEAR(k_pitch, sm.pitch_Nm_per_rad, 0.025 * sm.pitch_Nm_per_rad);
  std::printf("[ SOLE     ] k_z %.0f N/m; roll %.1f Nm/rad (measured %.1f, block %.1f); pitch %.1f "
              "Nm/rad (measured %.1f, block %.1f)\n",
              sm.vertical_N_per_m, sm.roll_Nm_per_rad, k_roll, sm.analytic_roll_Nm_per_rad,
              sm.pitch_Nm_per_rad, k_pitch, sm.analytic_pitch_Nm_per_rad);
}

TEST(SoftSole, OnALedgeOnlyTheSupportedPadsCarry) {
  // A board whose front edge runs under the sole, across it, between two pad rows (the
  // pads' spheres stay clear of the edge): the rear and middle rows on the board, the front
  // row over the floor one board thickness lower. Not yawed: the edge is along world y.
  constexpr double kEdge = 0.028;  // sole frame x of the edge
  WorldOptions o = softOptions();
  o.terrain = TerrainKind::Plank;
  o.plank = {0.02, 0.0, 1.5 + kEdge, -1.0, 1.0};
  Rig rig(o, {1.5, -0.4}, 0.0);
  // The supported pads are a smaller Winkler sole: centroid x_c, pitch stiffness about it.
  double k_sub = 0.0, kx_sub = 0.0;
  for (const SolePad& p : rig.world.sole_pads[0])
    if (p.x_m < kEdge) {
      k_sub += p.stiffness_N_per_m;
      kx_sub += p.stiffness_N_per_m * p.x_m;
    }
  const double x_c = kx_sub / k_sub;
  double k_pitch_sub = 0.0;
  for (const SolePad& p : rig.world.sole_pads[0])
    if (p.x_m < kEdge) k_pitch_sub += p.stiffness_N_per_m * (p.x_m - x_c) * (p.x_m - x_c);
  // A load whose CoP is 1 cm ahead of that centroid (inside its kern: no supported pad
  // lifts): force F down along the sole normal and the moment F x_cop about the sole y axis.
  const double load = 300.0;
  const double x_cop = x_c + 0.01;
  rig.load(Eigen::Vector3d(0, 0, -load), Eigen::Vector3d(0, load * x_cop, 0), 1.0);
  double supported = 0.0, unsupported = 0.0;
  for (const SolePad& p : rig.world.sole_pads[0]) {
    if (p.x_m < kEdge) {
      supported += rig.padForce(p);
      EXPECT_GT(rig.padCompression(p), 0.0) << p.geom;
    } else {
      unsupported += rig.padForce(p);
      EXPECT_EQ(rig.padContacts(p), 0) << p.geom;
    }
  }
  EXPECT_NEAR(supported, load, 0.01 * load);
  EXPECT_EQ(unsupported, 0.0);
  // Sinks by F / k_sub at the centroid and tilts nose-down by F (x_cop - x_c) / k_pitch_sub.
  const double expected_pitch = load * (x_cop - x_c) / k_pitch_sub;
  EXPECT_NEAR(rig.rollPitch().y(), expected_pitch, 0.05 * expected_pitch);
  const Eigen::Vector3d centroid_world =
      rig.solePosition() + rig.soleRotation() * Eigen::Vector3d(x_c, 0.0, -o.soft_sole.thickness_m);
  EXPECT_NEAR(0.02 - centroid_world.z(), load / k_sub, 0.03 * load / k_sub);
}

TEST(SoftSole, OnGravelEachPadMeetsItsOwnStone) {
  for (const PadLayout layout : {PadLayout::Nodes, PadLayout::CornersCentre}) {
    SCOPED_TRACE(toString(layout));
    WorldOptions o = softOptions();
    o.terrain = TerrainKind::Gravel;
    o.soft_sole.layout = layout;
    Rig rig(o, {0.3, 0.1}, 0.4);
    const double load = 200.0;
    rig.load(Eigen::Vector3d(0, 0, -load), Eigen::Vector3d::Zero(), 1.0);
    double total = 0.0, c_min = 1.0, c_max = -1.0;
    int touching = 0;
    for (const SolePad& p : rig.world.sole_pads[0]) {
      const double f = rig.padForce(p);
      total += f;
      touching += f > 0.0;
      c_min = std::min(c_min, rig.padCompression(p));
      c_max = std::max(c_max, rig.padCompression(p));
    }
    EXPECT_NEAR(total, load, 0.01 * load);
    // The stones' relief is several mm: the pads conform, unevenly (level ground would
    // compress every pad by load / k_z, 0.64 mm).
    const double level = load / rig.world.sole_model[0].vertical_N_per_m;
    EXPECT_GT(c_max - c_min, 1.25 * level);
    EXPECT_GT(c_max, 1.3 * level);
    EXPECT_GE(touching, 3);
    std::printf("[ GRAVEL   ] %s, 200 N on one sole: %d of %zu pads touch, compression %.2f .. %.2f mm\n",
                toString(layout), touching, rig.world.sole_pads[0].size(), 1e3 * c_min, 1e3 * c_max);
  }
}

// ---- the HRP-4 on soft soles ----------------------------------------------------------

struct Hrp4 {
  RobotDescription desc;
  std::vector<std::string> joints;
};

bool loadHrp4(Hrp4& out) {
  const std::string yaml = std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml";
  if (!std::filesystem::exists(yaml)) return false;
  out.desc = loadRobotDescription(yaml);
  out.joints = out.desc.leg_joints[0];
  for (const auto& j : out.desc.leg_joints[1]) out.joints.push_back(j);
  return true;
}

struct Standing {
  double rtf = 0.0;
  hal::SimGroundTruth truth;
  double total_mass_kg = 0.0;
  double urdf_mass_kg = 0.0;
  int max_ncon = 0;
  int warnings = 0;
  std::string error;
};

Standing standHrp4(const Hrp4& r, const WorldOptions& w, double seconds, Eigen::Vector2d at = {0.0, 0.0}) {
  Standing out;
  hal::MujocoHal hal(hal::MujocoHalOptions{r.desc, w, 0.1, {}});
  hal::HalDescription hd;
  hd.joint_names = r.joints;
  hd.ft_sensor_frames = {r.desc.ft_sensor_frames.left, r.desc.ft_sensor_frames.right};
  hd.imu_frame = r.desc.imu_frame;
  hd.control_period_s = 0.005;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(r.joints.size()));
  for (size_t i = 0; i < r.joints.size(); ++i)
    for (const auto& [name, value] : r.desc.half_sitting)
      if (name == r.joints[i]) q[static_cast<Eigen::Index>(i)] = value;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() << at.x(), at.y(), 0.8;
  if (hal.init(hd) != hal::HalStatus::Ok || hal.configure() != hal::HalStatus::Ok ||
      hal.setInitialStateOnGround(base, q) != hal::HalStatus::Ok || hal.activate() != hal::HalStatus::Ok) {
    out.error = hal.lastError();
    return out;
  }
  hal::RobotState state;
  state.resize(static_cast<int>(r.joints.size()), 2);
  hal::JointCommand cmd, applied;
  cmd.resize(static_cast<int>(r.joints.size()));
  applied.resize(static_cast<int>(r.joints.size()));
  cmd.position = q;
  const int ticks = static_cast<int>(seconds / 0.005);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < ticks; ++k) {
    if (hal.read(state) != hal::HalStatus::Ok || hal.write(cmd, applied) != hal::HalStatus::Ok) {
      out.error = hal.lastError();
      return out;
    }
    out.max_ncon = std::max(out.max_ncon, hal.data()->ncon);
  }
  out.rtf = seconds / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  hal.groundTruth(out.truth);
  const int root = mj_name2id(hal.model(), mjOBJ_BODY, hal.world().root_body.c_str());
  out.total_mass_kg = hal.model()->body_subtreemass[root];
  out.urdf_mass_kg = hal.world().total_mass_kg;
  out.warnings = hal.warningCount();
  return out;
}

TEST(SoftSole, Hrp4StandsOnSoftSolesOnFlatGround) {
  Hrp4 r;
  ASSERT_TRUE(loadHrp4(r)) << "the HRP-4 robot description must be in the tree (config/robots/hrp4)";
  WorldOptions w;
  w.sole = SoleKind::SoftPads;
  const Standing s = standHrp4(r, w, 3.0, {0.7, -0.3});
  ASSERT_TRUE(s.error.empty()) << s.error;
  EXPECT_EQ(s.warnings, 0);
  EXPECT_NEAR(s.total_mass_kg, s.urdf_mass_kg, 1e-9);
  const WorldModel world = buildWorld(r.desc, w);
  const double k_z = world.sole_model[0].vertical_N_per_m;
  double load = 0.0;
  for (size_t k = 0; k < 2; ++k) {
    load += s.truth.contact_force_world[k].z();
    // Standing still, feet level, each sole compressed by its load over k_z (equal loads
    // to within the stance's asymmetry), the sole frame one thickness above the ground less that.
    const double f = s.truth.contact_force_world[k].z();
    EXPECT_NEAR(s.truth.sole_mean_compression_m[k], f / k_z, 0.03 * f / k_z);
    EXPECT_NEAR(s.truth.sole_pose_world[k].translation().z(), w.soft_sole.thickness_m - f / k_z, 2e-4);
    EXPECT_GT(s.truth.sole_pose_world[k].linear()(2, 2), std::cos(0.01));
    EXPECT_EQ(s.truth.pads_in_contact[k], static_cast<int>(world.sole_pads[k].size()));
  }
  EXPECT_NEAR(load, s.total_mass_kg * kG, 0.01 * s.total_mass_kg * kG);
  EXPECT_NEAR(s.truth.sole_mean_compression_m[0], s.total_mass_kg * kG / 2 / k_z,
              0.15 * s.total_mass_kg * kG / 2 / k_z);
  EXPECT_LT(s.truth.com_vel_world.norm(), 0.01);
  EXPECT_LE(s.max_ncon, world.nconmax);
  std::printf("[ RTF      ] HRP-4 standing on soft soles, flat: %.1fx real time; compression "
              "%.3f / %.3f mm (weight/2/k_z = %.3f mm)\n",
              s.rtf, 1e3 * s.truth.sole_mean_compression_m[0], 1e3 * s.truth.sole_mean_compression_m[1],
              1e3 * s.total_mass_kg * kG / 2 / k_z);
}

TEST(SoftSole, Hrp4StandsOnSoftSolesOnGravel) {
  Hrp4 r;
  ASSERT_TRUE(loadHrp4(r)) << "the HRP-4 robot description must be in the tree (config/robots/hrp4)";
  WorldOptions w;
  w.sole = SoleKind::SoftPads;
  w.terrain = TerrainKind::Gravel;
  w.gravel.seed = 7;
  const Standing s = standHrp4(r, w, 3.0, {0.2, 0.05});
  ASSERT_TRUE(s.error.empty()) << s.error;
  EXPECT_EQ(s.warnings, 0);
  const WorldModel world = buildWorld(r.desc, w);
  double load = 0.0;
  for (size_t k = 0; k < 2; ++k) {
    load += s.truth.contact_force_world[k].z();
    EXPECT_GT(s.truth.pads_in_contact[k], 3);
  }
  EXPECT_NEAR(load, s.total_mass_kg * kG, 0.01 * s.total_mass_kg * kG);
  EXPECT_LT(s.truth.com_vel_world.norm(), 0.01);
  EXPECT_LE(s.max_ncon, world.nconmax);
  std::printf("[ RTF      ] HRP-4 standing on soft soles, gravel: %.1fx real time; %d / %d pads "
              "touch, max contacts %d (sized %d)\n",
              s.rtf, s.truth.pads_in_contact[0], s.truth.pads_in_contact[1], s.max_ncon, world.nconmax);
}

}  // namespace
}  // namespace softwalk::sim
