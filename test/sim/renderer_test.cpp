// The offscreen renderer (sim/renderer.hpp): rendering leaves the simulation bit-identical,
// frames come at the requested rate of simulated time, the camera follows the robot and
// sees both soles on the gravel, bad options are refused, close() assembles a GIF.
// HRP-4 from config/ on soft soles and gravel, away from the origin and yawed.
//
// Built only where the renderer library is (SOFTWALK_HAVE_RENDERER).
#ifdef SOFTWALK_HAVE_RENDERER

#include "renderer.hpp"

#include "softwalk/config.hpp"
#include "softwalk/sim/mujoco_hal.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace softwalk::sim {
namespace {

namespace fs = std::filesystem;
using hal::HalStatus;

/// Away from the origin, yawed; the gravel patch is laid around it.
Eigen::Isometry3d basePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(2.4, -1.1, 0.8);
  pose.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

/// Gravel, or flat ground where the test is about the camera and not the terrain (the
/// gravel's half a million triangles make a frame several times slower on a software GL).
WorldOptions world(bool gravel) {
  WorldOptions w;
  w.terrain = gravel ? TerrainKind::Gravel : TerrainKind::Flat;
  w.gravel.x_min_m = 1.9;
  w.gravel.x_max_m = 2.9;
  w.gravel.y_min_m = -1.6;
  w.gravel.y_max_m = -0.6;
  w.gravel.seed = 7;
  w.sole = SoleKind::SoftPads;
  return w;
}

/// A temporary directory removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() /
           ("softwalk_renderer_" + tag + "_" +
            std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  int count(const std::string& extension) const {
    int n = 0;
    if (!fs::exists(path)) return 0;
    for (const auto& e : fs::directory_iterator(path))
      if (e.path().extension() == extension) ++n;
    return n;
  }
};

/// HRP-4 standing in half-sitting on the gravel, commanded through a slow squat-and-sway
/// so that the state changes every tick.
struct Hrp4OnGravel {
  RobotDescription desc;
  std::vector<std::string> joints;
  std::unique_ptr<hal::MujocoHal> hal;
  hal::RobotState state;
  hal::JointCommand desired, applied;
  Eigen::VectorXd q_half_sitting;

  bool start(bool gravel, std::string& why) {
    const std::string yaml = std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml";
    try {
      desc = loadRobotDescription(yaml);
    } catch (const std::exception& e) {
      why = e.what();
      return false;
    }
    joints = desc.leg_joints[0];
    for (const auto& j : desc.leg_joints[1]) joints.push_back(j);
    hal::MujocoHalOptions o;
    o.robot = desc;
    o.world = world(gravel);
    hal = std::make_unique<hal::MujocoHal>(o);
    hal::HalDescription h;
    h.joint_names = joints;
    h.ft_sensor_frames = {desc.ft_sensor_frames.left, desc.ft_sensor_frames.right};
    h.imu_frame = desc.imu_frame;
    h.control_period_s = 0.005;
    const int n = static_cast<int>(joints.size());
    q_half_sitting = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i)
      for (const auto& [name, value] : desc.half_sitting)
        if (name == joints[static_cast<size_t>(i)]) q_half_sitting[i] = value;
    if (hal->init(h) != HalStatus::Ok || hal->configure() != HalStatus::Ok ||
        hal->setInitialStateOnGround(basePose(), q_half_sitting) != HalStatus::Ok ||
        hal->activate() != HalStatus::Ok) {
      why = hal->lastError();
      return false;
    }
    state.resize(n, 2);
    desired.resize(n);
    applied.resize(n);
    desired.position = q_half_sitting;
    return true;
  }

  /// One control tick; k is the tick index.
  bool tick(long long k) {
    // Knees and hips bend together (the feet stay flat): about 2 cm of squat at 0.5 Hz.
    const double s = 0.08 * std::sin(2.0 * M_PI * 0.5 * 0.005 * static_cast<double>(k));
    desired.position = q_half_sitting;
    for (size_t i = 0; i < joints.size(); ++i) {
      const std::string& j = joints[i];
      const auto ends = [&](const char* suffix) {
        return j.size() >= std::strlen(suffix) && j.compare(j.size() - std::strlen(suffix), std::string::npos, suffix) == 0;
      };
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      if (ends("KNEE_P")) desired.position[ii] += 2.0 * s;
      if (ends("HIP_P") || ends("ANKLE_P")) desired.position[ii] -= s;
    }
    return hal->read(state) == HalStatus::Ok && hal->write(desired, applied) == HalStatus::Ok;
  }
};

#define START_HRP4(robot, gravel)                                                  \
  Hrp4OnGravel robot;                                                        \
  do {                                                                       \
    std::string why_;                                                        \
    if (!fs::exists(std::string(SOFTWALK_CONFIG_DIR) + "/robots/hrp4/robot.yaml")) \
      FAIL() << "config/robots/hrp4/robot.yaml must be in the tree";         \
    ASSERT_TRUE(robot.start(gravel, why_)) << why_;                               \
  } while (0)

TEST(Renderer, RenderingLeavesTheSimulationBitIdentical) {
  START_HRP4(plain, true);
  START_HRP4(rendered, true);
  TempDir dir("identical");
  Renderer renderer;
  RenderOptions ro;
  ro.out_dir = dir.path.string();
  ro.width_px = 160;
  ro.height_px = 120;
  ro.fps = 5.0;  // every 40th tick
  ro.write_gif = false;
  renderer.open(rendered.hal->model(), ro);

  const mjModel* m = plain.hal->model();
  const std::vector<mjtNum> qpos_start(plain.hal->data()->qpos, plain.hal->data()->qpos + m->nq);
  const long long ticks = 200;  // 1 s
  int written = 0;
  for (long long k = 0; k < ticks; ++k) {
    ASSERT_TRUE(plain.tick(k)) << plain.hal->lastError();
    ASSERT_TRUE(rendered.tick(k)) << rendered.hal->lastError();
    const CaptureStatus st = renderer.capture(rendered.hal->model(), rendered.hal->data());
    ASSERT_NE(st, CaptureStatus::Failed) << renderer.lastError();
    if (st == CaptureStatus::Written) ++written;
  }
  const mjData* a = plain.hal->data();
  const mjData* b = rendered.hal->data();
  ASSERT_EQ(a->time, b->time);
  // Bit for bit: memcmp, not a tolerance.
  EXPECT_EQ(std::memcmp(a->qpos, b->qpos, sizeof(mjtNum) * static_cast<size_t>(m->nq)), 0);
  EXPECT_EQ(std::memcmp(a->qvel, b->qvel, sizeof(mjtNum) * static_cast<size_t>(m->nv)), 0);
  EXPECT_EQ(std::memcmp(a->act, b->act, sizeof(mjtNum) * static_cast<size_t>(m->na)), 0);
  EXPECT_EQ(std::memcmp(a->sensordata, b->sensordata, sizeof(mjtNum) * static_cast<size_t>(m->nsensordata)), 0);
  EXPECT_EQ(std::memcmp(plain.state.joint_position.data(), rendered.state.joint_position.data(),
                        sizeof(double) * static_cast<size_t>(plain.state.joint_position.size())),
            0);
  // The robot really moved, so the comparison means something.
  EXPECT_GT(std::abs(a->qpos[2] - qpos_start[2]), 1e-3);

  // Frames at t = t0, t0 + 0.2, ...: 1 s of ticks at 5 fps gives 5 frames.
  EXPECT_EQ(written, 5);
  EXPECT_EQ(renderer.frameCount(), 5);
  EXPECT_EQ(dir.count(".png"), 5);
  const RenderSummary s = renderer.close();
  EXPECT_EQ(s.frames, 5);
  EXPECT_TRUE(s.gif_path.empty());
  EXPECT_GT(s.render_wall_s, 0.0);
}

TEST(Renderer, CameraFollowsTheRobotAndSeesBothSoles) {
  START_HRP4(robot, true);
  ASSERT_TRUE(robot.tick(0));
  TempDir dir("soles");
  Renderer renderer;
  RenderOptions ro;
  ro.out_dir = dir.path.string();
  ro.write_gif = false;
  renderer.open(robot.hal->model(), ro);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(renderer.capture(robot.hal->model(), robot.hal->data()), CaptureStatus::Written) << renderer.lastError();
  const double frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ FRAME    ] %dx%d: %.3f s (copy, render, read, PNG)\n", ro.width_px, ro.height_px, frame_s);

  hal::SimGroundTruth truth;
  robot.hal->groundTruth(truth);
  // The first frame looks at the base, whatever the low-pass.
  EXPECT_NEAR(renderer.lastLookat()[0], truth.base_pose_world.translation().x(), 1e-9);
  EXPECT_NEAR(renderer.lastLookat()[1], truth.base_pose_world.translation().y(), 1e-9);

  for (int side = 0; side < 2; ++side) {
    SCOPED_TRACE(side == 0 ? "left sole" : "right sole");
    // The middle of the pad layer under the sole: the soft sole touching the stones.
    const Eigen::Isometry3d& X = truth.sole_pose_world[static_cast<size_t>(side)];
    const Eigen::Vector3d p = X * Eigen::Vector3d(0.0, 0.0, -0.5 * robot.hal->world().sole_thickness_m[static_cast<size_t>(side)]);
    double u = 0, v = 0, fwd = 0;
    ASSERT_TRUE(renderer.project(p.data(), u, v, fwd));
    // Inside the picture, in its lower part, with a margin.
    EXPECT_GT(u, 0.1 * ro.width_px);
    EXPECT_LT(u, 0.9 * ro.width_px);
    EXPECT_GT(v, 0.5 * ro.height_px);
    EXPECT_LT(v, 0.95 * ro.height_px);
    // Nothing stands between the camera and the sole: the depth buffer there sees the
    // sole (pads, foot) within its own size, not a leg in front of it nor the ground
    // behind it. This also checks project() against what GL drew.
    int iu = 0, iv = 0, iw = 0, ih = 0;
    renderer.insetRect(iu, iv, iw, ih);
    EXPECT_FALSE(u >= iu && u < iu + iw && v >= iv && v < iv + ih) << "under the close-up";
    const double seen = renderer.lastDepthAt(static_cast<int>(u), static_cast<int>(v));
    EXPECT_GT(seen, fwd - 0.15);
    EXPECT_LT(seen, fwd + 0.05);
  }
  // Gravel: the picture has many colours (lit stones), not a few flat ones.
  std::set<unsigned> colours;
  const auto& rgb = renderer.lastRgb();
  for (size_t i = 0; i + 2 < rgb.size(); i += 3)
    colours.insert((static_cast<unsigned>(rgb[i]) << 16) | (static_cast<unsigned>(rgb[i + 1]) << 8) | rgb[i + 2]);
  EXPECT_GT(colours.size(), 500u);
}

TEST(Renderer, CameraFollowsAWalkSmoothly) {
  START_HRP4(robot, false);
  ASSERT_TRUE(robot.tick(0));
  TempDir dir("follow");
  Renderer renderer;
  RenderOptions ro;
  ro.out_dir = dir.path.string();
  ro.width_px = 64;
  ro.height_px = 48;
  ro.fps = 20.0;
  ro.tracking_time_constant_s = 0.5;
  ro.inset_fraction = 0.0;
  ro.write_gif = false;
  renderer.open(robot.hal->model(), ro);
  // The robot is not walking here: move a scratch copy of the state as a walk would (a
  // copy: the renderer only reads what it is given).
  const mjModel* m = robot.hal->model();
  mjData* d = mj_makeData(m);
  mj_copyData(d, m, robot.hal->data());
  const int base = mj_name2id(m, mjOBJ_BODY, robot.hal->world().root_body.c_str());
  ASSERT_GE(base, 0);
  const double x0 = d->xpos[3 * base], y0 = d->xpos[3 * base + 1];
  const double step_m = 0.5;
  double max_gap = 0.0;
  for (int k = 0; k < 60; ++k) {  // 3 s at 20 fps
    d->time = robot.hal->data()->time + k / ro.fps;
    // A 0.5 m jump at k = 1, lateral sway of 5 cm.
    d->xpos[3 * base] = x0 + (k >= 1 ? step_m : 0.0);
    d->xpos[3 * base + 1] = y0 + 0.05 * std::sin(2.0 * M_PI * 1.0 * k / ro.fps);
    ASSERT_EQ(renderer.capture(m, d), CaptureStatus::Written) << renderer.lastError();
    const double gap = x0 + step_m - renderer.lastLookat()[0];
    if (k >= 1) {
      EXPECT_GT(gap, -1e-9) << "no overshoot";
      if (k > 1) {
        EXPECT_LT(gap, max_gap + 1e-12) << "monotone approach";
      }
      max_gap = gap;
    }
    // First-order lag: after one time constant the gap is 1/e of the jump.
    if (k == static_cast<int>(ro.fps * ro.tracking_time_constant_s)) {
      EXPECT_NEAR(gap, step_m * std::exp(-1.0), 1e-6);
    }
    // The sway is filtered: the camera moves much less sideways than the base.
    if (k > 20) {
      EXPECT_LT(std::abs(renderer.lastLookat()[1] - y0), 0.02);
    }
  }
  EXPECT_LT(max_gap, 0.01);  // caught up after 6 time constants
  EXPECT_NEAR(renderer.lastLookat()[2], ro.lookat_height_m, 1e-12);
  mj_deleteData(d);
}

TEST(Renderer, RefusesBadOptions) {
  START_HRP4(robot, false);
  const mjModel* m = robot.hal->model();
  TempDir dir("bad");
  const auto expectInvalid = [&](RenderOptions ro, const char* what) {
    ro.out_dir = dir.path.string();
    Renderer r;
    EXPECT_THROW(r.open(m, ro), std::invalid_argument) << what;
    EXPECT_FALSE(r.isOpen()) << what;
  };
  RenderOptions big;
  big.width_px = 4097;
  expectInvalid(big, "too wide");
  RenderOptions flat;
  flat.height_px = 0;
  expectInvalid(flat, "no height");
  RenderOptions aa;
  aa.multisamples = -1;
  expectInvalid(aa, "negative multisampling");
  RenderOptions slow;
  slow.fps = 0.0;
  expectInvalid(slow, "fps 0");
  RenderOptions nobody;
  nobody.tracked_body = "no_such_body";
  expectInvalid(nobody, "unknown body");
  Renderer r;
  RenderOptions nodir;
  EXPECT_THROW(r.open(m, nodir), std::invalid_argument);
}

TEST(Renderer, CloseWritesAGifOrSaysWhyNot) {
  START_HRP4(robot, false);
  TempDir dir("gif");
  Renderer renderer;
  renderer.open(robot.hal->model(), 96, 72, dir.path.string(), 50.0);
  for (long long k = 0; k < 40; ++k) {  // 0.2 s: 10 frames
    ASSERT_TRUE(robot.tick(k));
    ASSERT_NE(renderer.capture(robot.hal->model(), robot.hal->data()), CaptureStatus::Failed) << renderer.lastError();
  }
  const RenderSummary s = renderer.close();
  EXPECT_FALSE(renderer.isOpen());
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(dir.count(".png"), 10);  // the frames stay either way
  if (s.gif_path.empty()) {
    EXPECT_FALSE(s.message.empty());
    std::printf("[ GIF      ] none: %s\n", s.message.c_str());
    return;
  }
  std::ifstream gif(s.gif_path, std::ios::binary);
  char magic[6] = {};
  gif.read(magic, 6);
  EXPECT_EQ(std::string(magic, 6), "GIF89a");
  // Deterministic output of the renderer's own part: closing again is harmless.
  EXPECT_EQ(renderer.close().frames, 0);
}

}  // namespace
}  // namespace softwalk::sim

#endif  // SOFTWALK_HAVE_RENDERER
