// The gravel bed (world.hpp: GravelOptions, GravelField).
//
// A bed of rounded stones, not white noise: stones are ellipsoids with a random horizontal
// diameter in [d_min, d_max], a vertical semi-axis of 0.6..1 times the horizontal one and a
// random top height (uniform over top_spread_m), dropped at uniformly random places,
// `coverage` layers deep. The surface is the top of the pile, i.e. at each grid point the
// highest ellipsoid there. Between neighbouring stones the surface dips to where their
// flanks meet, which gives the bed its relief (valleys of a few mm between 10-20 mm
// stones); every cell is covered with probability 1 - exp(-coverage) (95 % for 3), the
// rare gaps are filled at the depth of the deepest flank.
//
// Reproducibility: a SplitMix64 generator (fixed arithmetic, no library distribution whose
// algorithm may differ between standard libraries), stones drawn in a fixed order, heights
// in double: the same options give the same field bit for bit.
#include "softwalk/sim/world.hpp"

#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softwalk::sim {

namespace {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  uint64_t state_;
};

void validate(const GravelOptions& o) {
  if (!(o.x_max_m > o.x_min_m && o.y_max_m > o.y_min_m))
    throw std::invalid_argument("world options: gravel patch needs x_max_m > x_min_m and y_max_m > y_min_m");
  if (!(o.cell_m >= 0.0005 && o.cell_m <= 0.003))
    throw std::invalid_argument("world options: gravel.cell_m must be in [0.5, 3] mm (10 mm stones)");
  const double cells = (o.x_max_m - o.x_min_m) / o.cell_m * (o.y_max_m - o.y_min_m) / o.cell_m;
  if (!(cells <= 4.0e6))
    throw std::invalid_argument("world options: gravel patch too large for its cell size (more "
                                "than 4 million height-field points)");
  if (!(o.stone_diameter_min_m > 0.0 && o.stone_diameter_max_m >= o.stone_diameter_min_m &&
        o.stone_diameter_max_m < 0.2))
    throw std::invalid_argument("world options: gravel stone diameters need 0 < min <= max < 0.2 m");
  if (!(o.mean_height_m >= 0.0 && o.mean_height_m < 0.5))
    throw std::invalid_argument("world options: gravel.mean_height_m must be in [0, 0.5) m");
  if (!(o.top_spread_m >= 0.0 && o.top_spread_m < 0.1))
    throw std::invalid_argument("world options: gravel.top_spread_m must be in [0, 0.1) m");
  if (!(o.coverage >= 0.5 && o.coverage <= 20.0))
    throw std::invalid_argument("world options: gravel.coverage must be in [0.5, 20]");
}

}  // namespace

double GravelField::heightAt(double x_m, double y_m) const {
  if (nrow < 2 || ncol < 2) return std::numeric_limits<double>::quiet_NaN();
  const double u_all = (x_m - x_min_m) / cell_x_m;
  const double v_all = (y_m - y_min_m) / cell_y_m;
  if (!(u_all >= 0.0 && v_all >= 0.0 && u_all <= ncol - 1 && v_all <= nrow - 1))
    return std::numeric_limits<double>::quiet_NaN();
  const int c = std::min(static_cast<int>(u_all), ncol - 2);
  const int r = std::min(static_cast<int>(v_all), nrow - 2);
  const double u = u_all - c;
  const double v = v_all - r;
  const auto at = [&](int rr, int cc) { return height_m[static_cast<size_t>(rr) * static_cast<size_t>(ncol) + static_cast<size_t>(cc)]; };
  const double z00 = at(r, c), z10 = at(r, c + 1), z01 = at(r + 1, c), z11 = at(r + 1, c + 1);
  // Each cell is split along its diagonal from (r, c) to (r+1, c+1), as MuJoCo's ray caster
  // (mj_ray) does: tested in test/sim/terrain_test.cpp.
  if (u >= v) return z00 + u * (z10 - z00) + v * (z11 - z10);
  return z00 + v * (z01 - z00) + u * (z11 - z01);
}

GravelField generateGravel(const GravelOptions& o) {
  validate(o);
  GravelField f;
  f.ncol = static_cast<int>(std::lround((o.x_max_m - o.x_min_m) / o.cell_m)) + 1;
  f.nrow = static_cast<int>(std::lround((o.y_max_m - o.y_min_m) / o.cell_m)) + 1;
  f.x_min_m = o.x_min_m;
  f.y_min_m = o.y_min_m;
  f.cell_x_m = (o.x_max_m - o.x_min_m) / (f.ncol - 1);
  f.cell_y_m = (o.y_max_m - o.y_min_m) / (f.nrow - 1);
  const double unset = -std::numeric_limits<double>::infinity();
  f.height_m.assign(static_cast<size_t>(f.nrow) * static_cast<size_t>(f.ncol), unset);

  const double r_min = 0.5 * o.stone_diameter_min_m;
  const double r_max = 0.5 * o.stone_diameter_max_m;
  const double mean_r2 = (r_min * r_min + r_min * r_max + r_max * r_max) / 3.0;
  // Stones may lie partly outside the patch so that its edges are covered like its middle.
  const double ax = o.x_min_m - r_max, bx = o.x_max_m + r_max;
  const double ay = o.y_min_m - r_max, by = o.y_max_m + r_max;
  const double area = (bx - ax) * (by - ay);
  f.num_stones = static_cast<int>(std::ceil(o.coverage * area / (M_PI * mean_r2)));

  SplitMix64 rng(o.seed);
  double deepest_flank = 0.0;
  for (int s = 0; s < f.num_stones; ++s) {
    const double cx = rng.uniform(ax, bx);
    const double cy = rng.uniform(ay, by);
    const double r = rng.uniform(r_min, r_max);
    const double c = r * rng.uniform(0.6, 1.0);  // vertical semi-axis: rounded, somewhat flat
    const double top = rng.uniform(-0.5, 0.5) * o.top_spread_m;
    deepest_flank = std::min(deepest_flank, top - c);
    const int c0 = std::max(0, static_cast<int>(std::ceil((cx - r - f.x_min_m) / f.cell_x_m)));
    const int c1 = std::min(f.ncol - 1, static_cast<int>(std::floor((cx + r - f.x_min_m) / f.cell_x_m)));
    const int r0 = std::max(0, static_cast<int>(std::ceil((cy - r - f.y_min_m) / f.cell_y_m)));
    const int r1 = std::min(f.nrow - 1, static_cast<int>(std::floor((cy + r - f.y_min_m) / f.cell_y_m)));
    for (int row = r0; row <= r1; ++row) {
      const double dy = f.y_min_m + row * f.cell_y_m - cy;
      for (int col = c0; col <= c1; ++col) {
        const double dx = f.x_min_m + col * f.cell_x_m - cx;
        const double q = 1.0 - (dx * dx + dy * dy) / (r * r);
        if (q < 0.0) continue;
        const double z = top - c + c * std::sqrt(q);  // ellipsoid's upper surface
        double& cell = f.height_m[static_cast<size_t>(row) * static_cast<size_t>(f.ncol) + static_cast<size_t>(col)];
        cell = std::max(cell, z);
      }
    }
  }
  double sum = 0.0;
  for (double& z : f.height_m) {
    if (z == unset) z = deepest_flank;
    sum += z;
  }
  // Level the bed: its mean surface at mean_height_m above the floor, never below the floor.
  const double shift = o.mean_height_m - sum / static_cast<double>(f.height_m.size());
  for (int row = 0; row < f.nrow; ++row)
    for (int col = 0; col < f.ncol; ++col) {
      double& z = f.height_m[static_cast<size_t>(row) * static_cast<size_t>(f.ncol) + static_cast<size_t>(col)];
      z = std::max(0.0, z + shift);
      if (f.x_min_m + col * f.cell_x_m < o.flat_until_x_m) z = o.mean_height_m;
    }
  return f;
}


// ---- sphere against height field -------------------------------------------------------
//
// MuJoCo 2.2 collides a sphere with a height field like any convex geom: one MPR
// penetration query per triangle prism under it and one contact per penetrated prism (up to
// mjMAXCONPAIR). For the soft soles' pad spheres on a 2.5 mm gravel grid that is ~4
// contacts per pad and about 3 ms of collision per step. The sphere needs no MPR: the
// closest point of each triangle to the centre is exact and cheap. This collider makes one
// contact per sphere: at the closest point, or, when the sphere sits in a valley and also
// penetrates another stone (a point at least a radius away from the closest one), one
// contact that stands for both: the depth of the deeper, normal and point the
// penetration-weighted mean of the two (continuous as the second stone comes and goes).
// One contact per pad keeps a pad's spring one spring (a pad's contact is its foam, see
// soft_sole.cpp: two full-stiffness contacts would make a pad in a valley twice as stiff).
// It handles every sphere-hfield pair of the process (not only softwalk's), on the same
// triangles as GravelField::heightAt; the height field's vertical side walls are not
// collided (a sphere beyond the grid's edge falls through to whatever is below: here the
// floor plane).

namespace {

/// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct Touch {
  double dist = std::numeric_limits<double>::infinity();  ///< surface gap (< 0: penetration)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();        ///< on the height field, local frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      ///< from the field to the sphere
};

void fillContact(mjContact& con, const Touch& t, double radius, const Eigen::Matrix3d& R,
                 const Eigen::Vector3d& origin) {
  const Eigen::Vector3d n = R * t.normal;
  const Eigen::Vector3d q = origin + R * t.point;
  con.dist = t.dist;
  const Eigen::Vector3d pos = q + 0.5 * t.dist * n;  // midway between the two surfaces
  (void)radius;
  for (int i = 0; i < 3; ++i) con.pos[i] = pos[i];
  // Frame rows: normal, then two tangents (MuJoCo's convention, normal from geom1 to geom2).
  const Eigen::Vector3d t1 = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  const Eigen::Vector3d t2 = n.cross(t1);
  for (int i = 0; i < 3; ++i) {
    con.frame[i] = n[i];
    con.frame[3 + i] = t1[i];
    con.frame[6 + i] = t2[i];
  }
}

int collideHfieldSphere(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                        mjtNum margin) {
  const int hf = m->geom_dataid[g1];
  const double* size = m->hfield_size + 4 * hf;
  const int nrow = m->hfield_nrow[hf], ncol = m->hfield_ncol[hf];
  const float* data = m->hfield_data + m->hfield_adr[hf];
  const double radius = m->geom_size[3 * g2];
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g1);
  const Eigen::Vector3d origin(d->geom_xpos[3 * g1], d->geom_xpos[3 * g1 + 1], d->geom_xpos[3 * g1 + 2]);
  const Eigen::Vector3d centre_world(d->geom_xpos[3 * g2], d->geom_xpos[3 * g2 + 1], d->geom_xpos[3 * g2 + 2]);
  const Eigen::Vector3d p = R.transpose() * (centre_world - origin);
  const double reach = radius + margin;
  if (p.z() - reach > size[2]) return 0;  // above the highest possible point
  const double dx = 2.0 * size[0] / (ncol - 1), dy = 2.0 * size[1] / (nrow - 1);
  const int c0 = std::max(0, static_cast<int>(std::floor((p.x() - reach + size[0]) / dx)));
  const int c1 = std::min(ncol - 2, static_cast<int>(std::floor((p.x() + reach + size[0]) / dx)));
  const int r0 = std::max(0, static_cast<int>(std::floor((p.y() - reach + size[1]) / dy)));
  const int r1 = std::min(nrow - 2, static_cast<int>(std::floor((p.y() + reach + size[1]) / dy)));
  if (c0 > c1 || r0 > r1) return 0;
  auto vertex = [&](int r, int c) {
    return Eigen::Vector3d(-size[0] + c * dx, -size[1] + r * dy,
                           static_cast<double>(data[r * ncol + c]) * size[2]);
  };
  // Centre under the surface (deep penetration, never expected of a pad): push out along
  // the normal of the triangle above the centre.
  Touch best, second;
  {
    const int c = std::clamp(static_cast<int>(std::floor((p.x() + size[0]) / dx)), 0, ncol - 2);
    const int r = std::clamp(static_cast<int>(std::floor((p.y() + size[1]) / dy)), 0, nrow - 2);
    const double u = (p.x() + size[0]) / dx - c, v = (p.y() + size[1]) / dy - r;
    const Eigen::Vector3d a = vertex(r, c), b = vertex(r + 1, c + 1);
    const Eigen::Vector3d e = u >= v ? vertex(r, c + 1) : vertex(r + 1, c);
    Eigen::Vector3d up = (b - a).cross(e - a);
    if (up.z() < 0.0) up = -up;
    up.normalize();
    if (p.x() >= -size[0] && p.x() <= size[0] && p.y() >= -size[1] && p.y() <= size[1] &&
        up.dot(p - a) < 0.0) {
      best.normal = up;
      best.dist = up.dot(p - a) - radius;
      best.point = p - up.dot(p - a) * up;
      fillContact(con[0], best, radius, R, origin);
      return 1;
    }
  }
  // Centre above the surface: the exact distance to each triangle within reach; keep the
  // nearest, and the nearest at least a radius away from it (another stone).
  // Touching triangles (within the margin): a few per sphere. Fixed buffer, left
  // uninitialised: no allocation and no clearing inside the physics step.
  constexpr int kMaxTouches = 64;
  struct Candidate {
    double dist;
    double point[3];
    double normal[3];
  };
  Candidate touches[kMaxTouches];
  int count = 0;
  // Cells are rejected on their heights first (a few instructions), then on the exact lowest
  // point of the sphere over the cell, then per triangle; few cells reach the closest-point
  // computation.
  const double zscale = size[2];
  const double reach2 = reach * reach;
  const double z_bottom = p.z() - reach;  // lowest point of the grown sphere
  for (int r = r0; r <= r1; ++r) {
    const float* row0 = data + r * ncol;
    const float* row1 = row0 + ncol;
    const double y0 = -size[1] + r * dy;
    const double ey = std::max({0.0, y0 - p.y(), p.y() - (y0 + dy)});
    if (ey > reach) continue;
    // Columns whose cells the sphere's disc of radius sqrt(reach^2 - ey^2) can reach.
    const double half = std::sqrt(reach2 - ey * ey);
    const int cr0 = std::max(c0, static_cast<int>(std::floor((p.x() - half + size[0]) / dx)));
    const int cr1 = std::min(c1, static_cast<int>(std::floor((p.x() + half + size[0]) / dx)));
    if (cr0 > cr1) continue;
    // Corner heights slide along the row: each is loaded and scaled once.
    double z00 = row0[cr0] * zscale, z10 = row1[cr0] * zscale;
    for (int c = cr0; c <= cr1; ++c) {
      const double z01 = row0[c + 1] * zscale, z11 = row1[c + 1] * zscale;
      const double zl = std::max(z00, z10), zr = std::max(z01, z11);
      const double zmax = std::max(zl, zr);
      if (zmax < z_bottom) {
        z00 = z01;
        z10 = z11;
        continue;
      }
      // Horizontally too far, or all four corners below the sphere's lowest point over the cell.
      const double x0 = -size[0] + c * dx;
      const double ex = std::max({0.0, x0 - p.x(), p.x() - (x0 + dx)});
      const double exy2 = ex * ex + ey * ey;
      const double lowest = exy2 <= reach2 ? p.z() - std::sqrt(reach2 - exy2) : std::numeric_limits<double>::infinity();
      if (zmax < lowest) {
        z00 = z01;
        z10 = z11;
        continue;
      }
      const Eigen::Vector3d v00(x0, y0, z00), v01(x0 + dx, y0, z01);
      const Eigen::Vector3d v10(x0, y0 + dy, z10), v11(x0 + dx, y0 + dy, z11);
      // The cell's two triangles, split along (r, c)-(r+1, c+1) as GravelField::heightAt.
      const Eigen::Vector3d* tris[2][3] = {{&v00, &v01, &v11}, {&v00, &v11, &v10}};
      for (const auto& tri : tris) {
        if (std::max(std::max(tri[0]->z(), tri[1]->z()), tri[2]->z()) < lowest) continue;
        const Eigen::Vector3d q = closestOnTriangle(p, *tri[0], *tri[1], *tri[2]);
        const Eigen::Vector3d gap = p - q;
        const double len2 = gap.squaredNorm();
        if (len2 > reach2 || len2 < 1e-24) continue;
        const double len = std::sqrt(len2);
        const double dist = len - radius;
        if (count < kMaxTouches) {
          Candidate& t = touches[count++];
          t.dist = dist;
          for (int i = 0; i < 3; ++i) {
            t.point[i] = q[i];
            t.normal[i] = gap[i] / len;
          }
        }
        if (dist < best.dist) {
          best.dist = dist;
          best.point = q;
          best.normal = gap / len;
        }
      }
      z00 = z01;
      z10 = z11;
    }
  }
  if (!std::isfinite(best.dist)) return 0;
  for (int i = 0; i < count; ++i) {
    const Candidate& t = touches[i];
    const Eigen::Vector3d q(t.point[0], t.point[1], t.point[2]);
    if ((q - best.point).norm() >= radius && t.dist < second.dist) {
      second.dist = t.dist;
      second.point = q;
      second.normal = Eigen::Vector3d(t.normal[0], t.normal[1], t.normal[2]);
    }
  }
  if (std::isfinite(second.dist) && second.dist < 0.0 && best.dist < 0.0) {
    const double w1 = -best.dist, w2 = -second.dist;
    Touch both;
    both.dist = best.dist;
    both.normal = (w1 * best.normal + w2 * second.normal).normalized();
    both.point = (w1 * best.point + w2 * second.point) / (w1 + w2);
    fillContact(con[0], both, radius, R, origin);
    return 1;
  }
  fillContact(con[0], best, radius, R, origin);
  return 1;
}

}  // namespace

void installSphereHfieldCollision() {
  mjCOLLISIONFUNC[mjGEOM_HFIELD][mjGEOM_SPHERE] = collideHfieldSphere;
}

}  // namespace softwalk::sim
