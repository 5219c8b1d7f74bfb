// Terrain: the gravel bed is reproducible and looks like 10-20 mm stones, the height field
// MuJoCo collides with is where groundHeightAt() says, the plank meets the gravel at its
// mean level, and the sphere-vs-height-field collider agrees with the surface.
#include "softwalk/sim/world.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace softwalk::sim::test_robot {
RobotDescription description();  // world_test.cpp
}  // namespace softwalk::sim::test_robot

namespace softwalk::sim {
namespace {

struct Loaded {
  WorldModel world;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit Loaded(const WorldOptions& o) {
    world = buildWorld(test_robot::description(), o);
    std::unique_ptr<mjVFS> vfs(new mjVFS);
    mj_defaultVFS(vfs.get());
    mj_makeEmptyFileVFS(vfs.get(), "t.xml", static_cast<int>(world.mjcf.size()));
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "t.xml")], world.mjcf.data(), world.mjcf.size());
    char err[512] = "";
    m = mj_loadXML("t.xml", vfs.get(), err, sizeof(err));
    mj_deleteVFS(vfs.get());
    if (!m) throw std::runtime_error(err);
    finishLoadedModel(world, m);
    d = mj_makeData(m);
    mj_forward(m, d);
  }
  ~Loaded() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Loaded(const Loaded&) = delete;
  Loaded& operator=(const Loaded&) = delete;

  /// Height of the first terrain geom hit by a vertical ray from above (MuJoCo's own ray
  /// caster, independent of the collider), or NaN.
  double rayHeight(double x, double y) const {
    const mjtNum from[3] = {x, y, 1.0};
    const mjtNum dir[3] = {0.0, 0.0, -1.0};
    int geom = -1;
    // Robot geoms are excluded by starting above everything but hitting only static geoms
    // (bodyexclude = -1, flg_static = 1); the robot is moved away below.
    const mjtNum dist = mj_ray(m, d, from, dir, nullptr, 1, -1, &geom);
    return geom < 0 ? std::nan("") : 1.0 - dist;
  }
};

GravelOptions smallPatch(uint64_t seed) {
  GravelOptions g;
  g.seed = seed;
  g.x_min_m = 2.0;  // away from the origin
  g.x_max_m = 2.4;
  g.y_min_m = -1.3;
  g.y_max_m = -1.0;
  return g;
}

TEST(Terrain, GravelIsReproducibleAndSeeded) {
  const GravelField a = generateGravel(smallPatch(11));
  const GravelField b = generateGravel(smallPatch(11));
  const GravelField c = generateGravel(smallPatch(12));
  ASSERT_EQ(a.height_m.size(), b.height_m.size());
  EXPECT_EQ(std::memcmp(a.height_m.data(), b.height_m.data(), a.height_m.size() * sizeof(double)), 0);
  ASSERT_EQ(a.height_m.size(), c.height_m.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.height_m.size(); ++i) differ += a.height_m[i] != c.height_m[i];
  EXPECT_GT(differ, a.height_m.size() / 2);
}

TEST(Terrain, GravelLooksLikeABedOfTenToTwentyMillimetreStones) {
  const GravelOptions o = smallPatch(3);
  const GravelField f = generateGravel(o);
  // Mean level where asked; a relief of 5-15 mm; never below the floor.
  double sum = 0.0;
  for (double z : f.height_m) sum += z;
  const double mean = sum / static_cast<double>(f.height_m.size());
  EXPECT_NEAR(mean, o.mean_height_m, 1e-9);
  std::vector<double> sorted = f.height_m;
  std::sort(sorted.begin(), sorted.end());
  const double p02 = sorted[sorted.size() / 50], p98 = sorted[sorted.size() - sorted.size() / 50];
  EXPECT_GE(sorted.front(), 0.0);
  EXPECT_GT(p98 - p02, 0.005);
  EXPECT_LT(p98 - p02, 0.015);
  // Rounded stones, not white noise: neighbouring cells (2.5 mm apart) differ far less than
  // the relief, and the surface decorrelates over about a stone radius.
  double step = 0.0, lag4 = 0.0, var = 0.0;
  int n = 0;
  for (int r = 0; r < f.nrow; ++r)
    for (int c = 0; c + 4 < f.ncol; ++c) {
      const double z = f.height_m[static_cast<size_t>(r * f.ncol + c)] - mean;
      const double z1 = f.height_m[static_cast<size_t>(r * f.ncol + c + 1)] - mean;
      const double z4 = f.height_m[static_cast<size_t>(r * f.ncol + c + 4)] - mean;
      step += (z1 - z) * (z1 - z);
      lag4 += z * z4;
      var += z * z;
      ++n;
    }
  // (Steps at the rims where a higher stone meets a lower one are real; the surface is
  // still far smoother than noise, whose neighbours differ by sqrt(2) rms.)
  const double rms_step = std::sqrt(step / n), rms = std::sqrt(var / n);
  EXPECT_LT(rms_step, 0.9 * rms);
  EXPECT_LT(lag4 / var, 0.7);  // 10 mm apart: another stone, mostly
  std::printf("[ GRAVEL   ] %d stones on %.2f x %.2f m, mean %.1f mm, 2-98 %% range %.1f mm, rms "
              "%.1f mm\n",
              f.num_stones, o.x_max_m - o.x_min_m, o.y_max_m - o.y_min_m, 1e3 * mean,
              1e3 * (p98 - p02), 1e3 * rms);
}

TEST(Terrain, MujocoSurfaceIsWhereGroundHeightAtSaysIt) {
  WorldOptions o;
  o.terrain = TerrainKind::Gravel;
  o.gravel = smallPatch(5);
  o.flat.height_m = 0.1;  // raised floor: heights are above it
  Loaded w(o);
  // Park the robot far away so that rays only meet the terrain.
  w.d->qpos[0] = -20.0;
  mj_forward(w.m, w.d);
  int checked = 0;
  double worst = 0.0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 30; ++j) {
      const double x = 2.0 + 0.0037 + i * 0.0099, y = -1.3 + 0.0041 + j * 0.0099;
      const double ray = w.rayHeight(x, y);
      ASSERT_TRUE(std::isfinite(ray));
      worst = std::max(worst, std::abs(ray - groundHeightAt(w.world, x, y)));
      ++checked;
    }
  EXPECT_LT(worst, 1e-6) << "over " << checked << " points";
  // Outside the patch: the floor.
  EXPECT_DOUBLE_EQ(groundHeightAt(w.world, 0.0, 0.0), 0.1);
  EXPECT_NEAR(w.rayHeight(0.0, 0.0), 0.1, 1e-9);
}

TEST(Terrain, PlankMeetsTheGravelAtItsMeanLevel) {
  WorldOptions o;
  o.terrain = TerrainKind::PlankToGravel;
  o.gravel = smallPatch(9);
  o.plank = {0.02, 1.0, 2.2, -1.5, -0.8};
  Loaded w(o);
  w.d->qpos[0] = -20.0;
  mj_forward(w.m, w.d);
  // On the board: its top. Beyond its front end: stones around the board's top.
  EXPECT_DOUBLE_EQ(groundHeightAt(w.world, 1.5, -1.1), 0.02);
  EXPECT_DOUBLE_EQ(groundHeightAt(w.world, 2.1, -1.1), 0.02);
  EXPECT_NEAR(w.rayHeight(2.1, -1.1), 0.02, 1e-9);
  double sum = 0.0;
  int n = 0;
  for (double x = 2.22; x < 2.39; x += 0.003)
    for (double y = -1.29; y < -1.01; y += 0.003) {
      sum += groundHeightAt(w.world, x, y);
      ++n;
    }
  EXPECT_NEAR(sum / n, 0.02, 0.002);
}

TEST(Terrain, SphereCollisionWithTheGravelMatchesTheSurface) {
  // A free sphere (a pad's size) on a height field holding a gravel bed, put at many places
  // just into the surface: installSphereHfieldCollision() makes one contact (a pad's spring
  // is one spring, also in a valley between two stones), with the depth found by sampling
  // GravelField::heightAt under the sphere, and its normal points up.
  const GravelOptions go = smallPatch(21);
  const GravelField f = generateGravel(go);
  const double top = *std::max_element(f.height_m.begin(), f.height_m.end());
  const double sx = 0.5 * (go.x_max_m - go.x_min_m), sy = 0.5 * (go.y_max_m - go.y_min_m);
  const double cx = go.x_min_m + sx, cy = go.y_min_m + sy;
  const double radius = 0.008;
  char xml[1024];
  std::snprintf(xml, sizeof(xml),
                "<mujoco><asset><hfield name=\"h\" nrow=\"%d\" ncol=\"%d\" size=\"%.17g %.17g %.17g "
                "0.01\"/></asset><worldbody><geom name=\"bed\" type=\"hfield\" hfield=\"h\" "
                "pos=\"%.17g %.17g 0\"/><body name=\"probe\"><freejoint/><geom name=\"ball\" "
                "type=\"sphere\" size=\"%.17g\" mass=\"0.01\"/></body></worldbody></mujoco>",
                f.nrow, f.ncol, sx, sy, top, cx, cy, radius);
  std::unique_ptr<mjVFS> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "s.xml", static_cast<int>(std::strlen(xml)));
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "s.xml")], xml, std::strlen(xml));
  char err[512] = "";
  mjModel* m = mj_loadXML("s.xml", vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  ASSERT_NE(m, nullptr) << err;
  for (size_t i = 0; i < f.height_m.size(); ++i) m->hfield_data[i] = static_cast<float>(f.height_m[i] / top);
  installSphereHfieldCollision();
  mjData* d = mj_makeData(m);
  double worst = 0.0;
  for (int k = 0; k < 60; ++k) {
    const double x = go.x_min_m + 0.03 + 0.0057 * k, y = go.y_min_m + 0.05 + 0.0031 * (k % 13);
    double touch_z = -1.0;  // sphere centre height at first touch, sampled
    for (double ex = -radius; ex <= radius; ex += 0.0002)
      for (double ey = -radius; ey <= radius; ey += 0.0002) {
        const double e2 = ex * ex + ey * ey;
        if (e2 <= radius * radius)
          touch_z = std::max(touch_z, f.heightAt(x + ex, y + ey) + std::sqrt(radius * radius - e2));
      }
    const double depth = 0.0005;
    mj_resetData(m, d);
    d->qpos[0] = x;
    d->qpos[1] = y;
    d->qpos[2] = touch_z - depth;
    mj_forward(m, d);
    ASSERT_EQ(d->ncon, 1) << "at " << x << ", " << y;
    // The exact signed gap: the distance from the centre to the nearest surface point
    // (sampled finely) less the radius.
    const double zc = touch_z - depth;
    double nearest = 1.0;
    for (double ex = -radius; ex <= radius; ex += 0.0001)
      for (double ey = -radius; ey <= radius; ey += 0.0001) {
        const double dz = zc - f.heightAt(x + ex, y + ey);
        nearest = std::min(nearest, std::sqrt(ex * ex + ey * ey + dz * dz));
      }
    EXPECT_GT(d->contact[0].frame[2], 0.2);  // normal from the bed up into the sphere
    EXPECT_LT(d->contact[0].dist, -0.3 * depth);
    worst = std::max(worst, std::abs(d->contact[0].dist - (nearest - radius)));
  }
  // Sampling on a 0.1 mm grid finds the nearest point to a few micrometres.
  EXPECT_LT(worst, 1e-5);
  std::printf("[ GRAVEL   ] sphere-bed contact depth error %.1f um\n", 1e6 * worst);
  mj_deleteData(d);
  mj_deleteModel(m);
}

}  // namespace
}  // namespace softwalk::sim
