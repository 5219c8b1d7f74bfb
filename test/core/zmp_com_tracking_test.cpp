// Property tests of the ZMP-COM tracking layer (paper III): the closed loop built from the
// model (4) and the gains has the requested eigenvalues; the linear closed loop converges
// at the rate the poles promise, continuous and sampled; the integrator and its sliding
// window behave as documented; run-time changes take effect; bad inputs are contained.
#include "softwalk/zmp_com_tracking.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <vector>

namespace softwalk {
namespace {

constexpr double kG = 9.81;
using Cplx = std::complex<double>;

// ---------------------------------------------------------------------------------------
// The model of eq. (4) and the augmented loop of eqs. (5)-(8), built here from the paper
// (with +C, DESIGN.md section 3), independent of the gain formula under test.
struct AxisModel {
  Eigen::Matrix3d A;
  Eigen::Vector3d B;
};

AxisModel axisModel(double com_height_m, double zmp_lag_s) {
  const double w2 = kG / com_height_m;
  AxisModel m;
  m.A << 0, 1, 0, w2, 0, -w2, 0, 0, -1.0 / zmp_lag_s;
  m.B << 0, 0, 1.0 / zmp_lag_s;
  return m;
}

Eigen::Matrix4d closedLoop(const ZmpComGains& g, double com_height_m, double zmp_lag_s) {
  const AxisModel m = axisModel(com_height_m, zmp_lag_s);
  Eigen::Matrix4d Abar = Eigen::Matrix4d::Zero();
  Abar.topLeftCorner<3, 3>() = m.A;
  Abar(3, 0) = 1.0;  // v' = x_com - x_com^d: +C
  Eigen::Vector4d Bbar = Eigen::Vector4d::Zero();
  Bbar.head<3>() = m.B;
  Eigen::RowVector4d Kbar(g.kr1, g.kr2, g.kr3, g.ki);
  return Abar - Bbar * Kbar;
}

// Characteristic polynomial det(sI - M) = s^4 + c[3] s^3 + ... + c[0], by
// Faddeev-LeVerrier (traces only, no eigen-decomposition).
Eigen::Vector4d charPoly(const Eigen::Matrix4d& M) {
  Eigen::Vector4d c;
  Eigen::Matrix4d Mk = Eigen::Matrix4d::Zero();
  double c_prev = 1.0;
  for (int k = 1; k <= 4; ++k) {
    Mk = M * Mk + c_prev * Eigen::Matrix4d::Identity();
    c_prev = -(M * Mk).trace() / k;
    c[4 - k] = c_prev;
  }
  return c;
}

Eigen::Vector4d polyFromRoots(const ZmpComPoles& p) {
  std::vector<Cplx> coeff{Cplx(1.0)};  // highest degree first
  for (const auto& r : p) {
    std::vector<Cplx> next(coeff.size() + 1, Cplx(0.0));
    for (size_t i = 0; i < coeff.size(); ++i) {
      next[i] += coeff[i];
      next[i + 1] -= coeff[i] * r;
    }
    coeff = next;
  }
  Eigen::Vector4d c;
  for (int k = 0; k < 4; ++k) c[k] = coeff[static_cast<size_t>(4 - k)].real();
  return c;
}

// Accuracy to expect of a computed eigenvalue near the requested pole p_i. A simple root
// is found to ~eps * ||M||: we ask 1e-6, as the issue does. A root of multiplicity m is
// ill-conditioned: a perturbation dp of the characteristic polynomial moves it by
// (|dp(p)| / |prod_{j outside the cluster} (p - p_j)|)^(1/m). With dp(p) of the order of
// eps * sum_k |c_k| |p|^k (rounding on the coefficients) this is ~1e-6 for the double
// poles of the grid and ~1e-3 for the quadruple one; factor 10 for the constants.
double poleTolerance(const ZmpComPoles& poles, size_t i) {
  const Cplx p = poles[i];
  int m = 0;
  Cplx others(1.0);
  for (const auto& q : poles) {
    if (std::abs(q - p) < 1e-12)
      ++m;
    else
      others *= (p - q);
  }
  if (m == 1) return 1e-6;
  const Eigen::Vector4d c = polyFromRoots(poles);
  double size = std::pow(std::abs(p), 4);
  for (int k = 0; k < 4; ++k) size += std::abs(c[k]) * std::pow(std::abs(p), k);
  const double eps = std::numeric_limits<double>::epsilon();
  return 10.0 * std::pow(eps * size / std::abs(others), 1.0 / m);
}

// Multiset match: every requested pole paired with a distinct eigenvalue within its
// tolerance.
::testing::AssertionResult eigenvaluesMatch(const Eigen::Vector4cd& eig, const ZmpComPoles& p) {
  std::array<bool, 4> used{};
  for (size_t k = 0; k < 4; ++k) {
    const Cplx r = p[k];
    const double tol = poleTolerance(p, k);
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i) {
      if (used[static_cast<size_t>(i)]) continue;
      const double d = std::abs(eig[i] - r);
      if (d < best_d) best_d = d, best = i;
    }
    if (best < 0 || best_d > tol)
      return ::testing::AssertionFailure()
             << "pole " << r << " has no eigenvalue within " << tol << " (nearest " << best_d
             << "); eigenvalues " << eig.transpose();
    used[static_cast<size_t>(best)] = true;
  }
  return ::testing::AssertionSuccess();
}

double slowestRate(const ZmpComPoles& p) {
  double s = -std::numeric_limits<double>::infinity();
  for (const auto& r : p) s = std::max(s, r.real());
  return s;
}

std::vector<ZmpComPoles> poleGrid(double com_height_m) {
  const double w = std::sqrt(kG / com_height_m);
  return {
      // real distinct
      {{{-1.0, 0}, {-2.0, 0}, {-3.5, 0}, {-6.0, 0}}},
      {{{-3.0, 0}, {-w, 0}, {-7.0, 0}, {-12.0, 0}}},
      {{{-0.5, 0}, {-2.5, 0}, {-9.0, 0}, {-20.0, 0}}},
      // repeated
      paperZmpComPoles(com_height_m, kG),
      {{{-5.0, 0}, {-5.0, 0}, {-2.0, 0}, {-2.0, 0}}},
      {{{-3.0, 0}, {-3.0, 0}, {-3.0, 0}, {-8.0, 0}}},
      {{{-4.0, 0}, {-4.0, 0}, {-4.0, 0}, {-4.0, 0}}},
      // complex-conjugate pairs
      {{{-2.0, 3.0}, {-2.0, -3.0}, {-4.0, 0}, {-6.0, 0}}},
      {{{-3.0, 1.0}, {-5.0, 2.0}, {-3.0, -1.0}, {-5.0, -2.0}}},
      {{{-1.5, 0.5}, {-w, 0}, {-1.5, -0.5}, {-10.0, 0}}},
  };
}

// ---------------------------------------------------------------------------------------
// Gains

TEST(ZmpComGains, DesignNoteValuesForPaperPoles) {
  const double zc = 0.78, tp = 0.11;
  ZmpComGains g;
  ASSERT_EQ(computeZmpComGains(paperZmpComPoles(zc, kG), zc, tp, kG, g), ZmpComStatus::Ok);
  // DESIGN.md section 3 quotes these to four decimals.
  EXPECT_NEAR(g.kr1, -3.2606, 5e-5);
  EXPECT_NEAR(g.kr2, -0.8010, 5e-5);
  EXPECT_NEAR(g.kr3, 0.6001, 5e-5);
  EXPECT_NEAR(g.ki, -1.4888, 5e-5);
}

TEST(ZmpComGains, ClosedLoopEigenvaluesEqualRequestedPolesOverGrid) {
  int checked = 0;
  for (double zc : {0.5, 0.65, 0.78, 1.0}) {
    for (double tp : {0.02, 0.05, 0.11, 0.2, 0.3}) {
      for (const auto& poles : poleGrid(zc)) {
        SCOPED_TRACE(::testing::Message() << "zc " << zc << " tp " << tp << " poles "
                                          << poles[0] << poles[1] << poles[2] << poles[3]);
        ZmpComGains g;
        ASSERT_EQ(computeZmpComGains(poles, zc, tp, kG, g), ZmpComStatus::Ok);
        const Eigen::Matrix4d M = closedLoop(g, zc, tp);

        // Characteristic polynomial: well conditioned even for repeated poles. Relative
        // to the size of the coefficient (up to ~1.6e5 for the fastest set).
        const Eigen::Vector4d c_loop = charPoly(M);
        const Eigen::Vector4d c_req = polyFromRoots(poles);
        for (int k = 0; k < 4; ++k)
          EXPECT_NEAR(c_loop[k], c_req[k], 1e-10 * (1.0 + std::abs(c_req[k]))) << "coef " << k;

        // Eigenvalues as a multiset: 1e-6 for simple poles; repeated ones are
        // ill-conditioned (see poleTolerance) and the coefficient check above is the
        // exact statement for them. The mean of a cluster is well conditioned, so the
        // trace (sum of all eigenvalues) is checked to 1e-9 relative in every case.
        Eigen::EigenSolver<Eigen::Matrix4d> es(M);
        ASSERT_EQ(es.info(), Eigen::Success);
        EXPECT_TRUE(eigenvaluesMatch(es.eigenvalues(), poles));
        Cplx sum_req(0.0);
        for (const auto& r : poles) sum_req += r;
        EXPECT_NEAR(es.eigenvalues().sum().real(), sum_req.real(), 1e-9 * std::abs(sum_req));
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 4 * 5 * 10);
}

TEST(ZmpComGains, FeedforwardMakesConstantReferenceAnEquilibrium) {
  // K_l = [k_r1, k_r2, 1 + k_r3] and, as the property it stands for: with the COM over
  // the ZMP at rest at x* and v = 0, the augmented loop (8) is at rest.
  for (double zc : {0.5, 0.78, 1.0}) {
    for (double tp : {0.02, 0.11, 0.3}) {
      ZmpComGains g;
      ASSERT_EQ(computeZmpComGains(poleGrid(zc)[7], zc, tp, kG, g), ZmpComStatus::Ok);
      EXPECT_DOUBLE_EQ(g.kl1, g.kr1);
      EXPECT_DOUBLE_EQ(g.kl2, g.kr2);
      EXPECT_DOUBLE_EQ(g.kl3, 1.0 + g.kr3);
      const double x_star = 1.37;
      const Eigen::Vector3d xd(x_star, 0.0, x_star);
      const Eigen::Vector4d xbar(x_star, 0.0, x_star, 0.0);
      const AxisModel mdl = axisModel(zc, tp);
      Eigen::Vector4d Bbar = Eigen::Vector4d::Zero();
      Bbar.head<3>() = mdl.B;
      Eigen::Vector4d Cbar(0, 0, 0, -1.0);  // v' = C x - C x^d
      const Eigen::RowVector3d Kl(g.kl1, g.kl2, g.kl3);
      const Eigen::Vector4d rate = closedLoop(g, zc, tp) * xbar + Bbar * (Kl * xd) + Cbar * x_star;
      EXPECT_LT(rate.norm(), 1e-12);
    }
  }
}

TEST(ZmpComGains, PrintedPaperSignsWouldBeUnstable) {
  // The sign note of DESIGN.md: with the -C row of eq. (7) and the same closed-form gains,
  // the loop has an eigenvalue in the right half plane.
  const double zc = 0.78, tp = 0.11;
  ZmpComGains g;
  ASSERT_EQ(computeZmpComGains(paperZmpComPoles(zc, kG), zc, tp, kG, g), ZmpComStatus::Ok);
  Eigen::Matrix4d M = closedLoop(g, zc, tp);
  M(3, 0) = -1.0;
  Eigen::EigenSolver<Eigen::Matrix4d> es(M);
  double max_re = -1e9;
  for (int i = 0; i < 4; ++i) max_re = std::max(max_re, es.eigenvalues()[i].real());
  EXPECT_GT(max_re, 0.1);
}

TEST(ZmpComGains, RejectsInvalidPoleSets) {
  ZmpComGains g;
  g.kr1 = 42.0;
  const double zc = 0.78, tp = 0.11;
  // not conjugate-symmetric
  EXPECT_EQ(computeZmpComGains({{{-2, 1}, {-2, 1}, {-3, 0}, {-4, 0}}}, zc, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  EXPECT_EQ(computeZmpComGains({{{-2, 1}, {-3, 0}, {-4, 0}, {-5, 0}}}, zc, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  // not strictly stable
  EXPECT_EQ(computeZmpComGains({{{0, 0}, {-3, 0}, {-4, 0}, {-5, 0}}}, zc, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  EXPECT_EQ(computeZmpComGains({{{1, 2}, {1, -2}, {-4, 0}, {-5, 0}}}, zc, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  EXPECT_EQ(computeZmpComGains({{{std::nan(""), 0}, {-3, 0}, {-4, 0}, {-5, 0}}}, zc, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  // bad model parameters
  EXPECT_EQ(computeZmpComGains(paperZmpComPoles(zc), zc, 0.0, kG, g),
            ZmpComStatus::InvalidParameter);
  EXPECT_EQ(computeZmpComGains(paperZmpComPoles(zc), -1.0, tp, kG, g),
            ZmpComStatus::InvalidParameter);
  EXPECT_EQ(g.kr1, 42.0);  // untouched on failure
  // a pair given in any order is accepted
  EXPECT_EQ(computeZmpComGains({{{-2, 1}, {-3, 0}, {-2, -1}, {-5, 0}}}, zc, tp, kG, g),
            ZmpComStatus::Ok);
}

// ---------------------------------------------------------------------------------------
// Closed-loop simulations

// Continuous closed loop of one axis with the integrator as a state, RK4. Optional ZMP
// offset disturbance d: the real ZMP follows x_zmp^c + d (model mismatch).
struct ContinuousLoop {
  Eigen::Matrix3d A;
  Eigen::Vector3d B;
  ZmpComGains g;
  Eigen::Vector3d xd;
  double d = 0.0;
  Eigen::Vector4d f(const Eigen::Vector4d& s) const {
    const Eigen::Vector3d x = s.head<3>();
    const double u = g.kl1 * xd[0] + g.kl2 * xd[1] + g.kl3 * xd[2] - g.kr1 * x[0] -
                     g.kr2 * x[1] - g.kr3 * x[2] - g.ki * s[3];
    Eigen::Vector4d ds;
    ds.head<3>() = A * x + B * (u + d);
    ds[3] = x[0] - xd[0];
    return ds;
  }
  void step(Eigen::Vector4d& s, double h) const {
    const Eigen::Vector4d k1 = f(s), k2 = f(s + 0.5 * h * k1), k3 = f(s + 0.5 * h * k2),
                          k4 = f(s + h * k3);
    s += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
};

// Exact zero-order-hold discretisation of (4) at dt through the matrix exponential of
// [[A, B], [0, 0]] dt.
void zohDiscretise(const AxisModel& m, double dt, Eigen::Matrix3d& Ad, Eigen::Vector3d& Bd) {
  Eigen::Matrix4d aug = Eigen::Matrix4d::Zero();
  aug.topLeftCorner<3, 3>() = m.A * dt;
  aug.topRightCorner<3, 1>() = m.B * dt;
  const Eigen::Matrix4d e = aug.exp();
  Ad = e.topLeftCorner<3, 3>();
  Bd = e.topRightCorner<3, 1>();
}

// The sampled closed loop as a matrix, from the model and the law as specified (not from
// the tracker): ZOH plant, u_k = K_l x^d - K_r x_k - k_i v_k with v_k = dt sum of the last
// N COM errors including e_k (N = 0: plain integrator v_k = v_{k-1} + dt e_k). Error
// coordinates about the resting equilibrium. State: x_k and the N - 1 previous
// increments (or v_{k-1}).
Eigen::MatrixXd sampledLoopMatrix(const ZmpComGains& g, double zc, double tp, double dt, int N) {
  Eigen::Matrix3d Ad;
  Eigen::Vector3d Bd;
  zohDiscretise(axisModel(zc, tp), dt, Ad, Bd);
  const int n = 3 + (N > 0 ? N - 1 : 1);
  Eigen::RowVectorXd K = Eigen::RowVectorXd::Zero(n);  // u_k = -K s_k
  K(0) = g.kr1 + g.ki * dt;
  K(1) = g.kr2;
  K(2) = g.kr3;
  for (int j = 3; j < n; ++j) K(j) = g.ki;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  M.topRows(3) = -Bd * K;
  M.topLeftCorner<3, 3>() += Ad;
  if (N == 0) {
    M(3, 0) = dt;
    M(3, 3) = 1.0;
  } else if (N > 1) {
    M(3, 0) = dt;                                 // newest stored increment
    for (int j = 4; j < n; ++j) M(j, j - 1) = 1.0;  // shift; the oldest drops out
  }
  return M;
}

double spectralRate(const Eigen::MatrixXd& M, double dt) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  double rho = 0.0;
  for (int i = 0; i < M.rows(); ++i) rho = std::max(rho, std::abs(es.eigenvalues()[i]));
  return std::log(rho) / dt;
}

// Sampled loop: the tracker itself at dt, both axes, plant stepped exactly with ZOH.
struct SampledLoop {
  ZmpComTracker tracker;
  Eigen::Matrix3d Ad;
  Eigen::Vector3d Bd;
  std::array<Eigen::Vector3d, 2> x;  // per axis [com, comd, zmp]
  ZmpComState2d ref;
  Eigen::Vector2d zmp_offset = Eigen::Vector2d::Zero();
  double dt;

  SampledLoop(const ZmpComTrackingConfig& cfg, const ZmpComState2d& reference,
              const Eigen::Vector2d& com0, const Eigen::Vector2d& zmp0)
      : ref(reference), dt(cfg.dt_s) {
    tracker.init(cfg);
    zohDiscretise(axisModel(cfg.com_height_m, cfg.zmp_lag_s), cfg.dt_s, Ad, Bd);
    for (int a = 0; a < 2; ++a) x[static_cast<size_t>(a)] = Eigen::Vector3d(com0[a], 0.0, zmp0[a]);
  }
  ZmpComState2d measured() const {
    ZmpComState2d m;
    for (int a = 0; a < 2; ++a) {
      m.com_pos_world[a] = x[static_cast<size_t>(a)][0];
      m.com_vel_world[a] = x[static_cast<size_t>(a)][1];
      m.zmp_pos_world[a] = x[static_cast<size_t>(a)][2];
    }
    return m;
  }
  ZmpComResult step() {
    const ZmpComResult r = tracker.update(ref, measured());
    for (int a = 0; a < 2; ++a)
      x[static_cast<size_t>(a)] =
          Ad * x[static_cast<size_t>(a)] + Bd * (r.zmp_control_world[a] + zmp_offset[a]);
    return r;
  }
  // Error of the augmented state of axis a from its equilibrium (v* = 0 without offset).
  double error(int a) const {
    const auto& s = x[static_cast<size_t>(a)];
    const Eigen::Vector4d e(s[0] - ref.com_pos_world[a], s[1], s[2] - ref.zmp_pos_world[a],
                            tracker.integral()[a]);
    return e.norm();
  }
};

ZmpComState2d restingReference(const Eigen::Vector2d& p) {
  ZmpComState2d r;
  r.com_pos_world = p;
  r.com_vel_world.setZero();
  r.zmp_pos_world = p;
  return r;
}

// Continuous loop: converges to a constant reference far from the origin, at the rate of
// the slowest pole. Poles chosen with a well separated slowest pole so the rate can be
// read off: after 4 s the other modes are below exp(-2.5 * 4) ~ 5e-5 of it, so the log-
// slope between 4 s and 8 s equals Re(slowest) to ~1e-4; we allow 2e-3.
TEST(ZmpComClosedLoop, ContinuousConvergesAtSlowestPoleRate) {
  const double zc = 0.8, tp = 0.09;
  const ZmpComPoles poles{{{-1.5, 0}, {-4.0, 0}, {-5.0, 2.0}, {-5.0, -2.0}}};
  ContinuousLoop L;
  const AxisModel m = axisModel(zc, tp);
  L.A = m.A;
  L.B = m.B;
  ASSERT_EQ(computeZmpComGains(poles, zc, tp, kG, L.g), ZmpComStatus::Ok);
  L.xd = Eigen::Vector3d(2.4, 0.0, 2.4);
  Eigen::Vector4d s(2.43, -0.05, 2.38, 0.0);
  const double h = 1e-4;
  auto err = [&](const Eigen::Vector4d& st) {
    return Eigen::Vector4d(st[0] - 2.4, st[1], st[2] - 2.4, st[3]).norm();
  };
  std::vector<double> e_at;  // at t = 0, 1, ..., 10 s
  e_at.push_back(err(s));
  for (int sec = 1; sec <= 10; ++sec) {
    for (int k = 0; k < 10000; ++k) L.step(s, h);
    e_at.push_back(err(s));
  }
  const double rate = std::log(e_at[8] / e_at[4]) / 4.0;
  EXPECT_NEAR(rate, slowestRate(poles), 2e-3);
  // Envelope: |e(t)| <= K exp(-1.5 t), K fixed by t = 4 s, holds at every later second.
  const double K = e_at[4] * std::exp(1.5 * 4.0);
  for (int t = 5; t <= 10; ++t) EXPECT_LE(e_at[static_cast<size_t>(t)], 1.01 * K * std::exp(-1.5 * t));
  // No steady-state error.
  EXPECT_LT(std::abs(s[0] - 2.4), 1e-7);
  EXPECT_LT(std::abs(s[2] - 2.4), 1e-7);
}

// The paper's set (-4, -4, -3, -w): the slowest pole -3 is simple, so r(t) = |e(t)| e^{3t}
// tends to a constant; its log-increments d(t) = ln r(t+1) - ln r(t) then shrink like
// e^{-(w - 3) t} (the next pole, -w = -3.55). A slowest pole slower than -3 by s would
// make d(t) tend to s > 0 instead. The clustered poles give a large transient first
// (|e(1 s)| is ~12 times e^{-3} |e0|), which is why the rate is not read at small t.
TEST(ZmpComClosedLoop, ContinuousPaperPolesRate) {
  const double zc = 0.78, tp = 0.11;
  const ZmpComPoles poles = paperZmpComPoles(zc, kG);
  ContinuousLoop L;
  const AxisModel m = axisModel(zc, tp);
  L.A = m.A;
  L.B = m.B;
  ASSERT_EQ(computeZmpComGains(poles, zc, tp, kG, L.g), ZmpComStatus::Ok);
  L.xd = Eigen::Vector3d(-3.1, 0.0, -3.1);
  Eigen::Vector4d s(-3.05, 0.1, -3.12, 0.0);
  std::vector<double> e_at;
  auto err = [&](const Eigen::Vector4d& st) {
    return Eigen::Vector4d(st[0] + 3.1, st[1], st[2] + 3.1, st[3]).norm();
  };
  e_at.push_back(err(s));
  for (int sec = 1; sec <= 9; ++sec) {
    for (int k = 0; k < 10000; ++k) L.step(s, 1e-4);
    e_at.push_back(err(s));
  }
  std::vector<double> d;
  for (size_t t = 0; t + 1 < e_at.size(); ++t)
    d.push_back(std::log(e_at[t + 1] / e_at[t]) + 3.0);
  for (size_t t = 4; t + 1 < d.size(); ++t) EXPECT_LT(d[t + 1], d[t]) << "t " << t;
  EXPECT_LT(d.back(), 0.05);
  EXPECT_GT(d.back(), -0.05);  // and not faster than -3: the -3 mode is excited
  for (size_t t = 2; t < e_at.size(); ++t) EXPECT_LT(e_at[t], e_at[t - 1]);
}

// Sampled loop with the tracker at 5 ms (integrator included, no window): the same
// convergence. Sampling a loop designed in continuous time moves its poles (by O(dt) for
// well separated poles): the sampled rate must be within 3 % of the slowest pole, and
// the tracker's measured rate within 0.5 % of the sampled loop's spectral rate.
TEST(ZmpComClosedLoop, SampledConvergesAtSlowestPoleRate) {
  ZmpComTrackingConfig cfg;
  cfg.com_height_m = 0.8;
  cfg.zmp_lag_s = 0.09;
  cfg.poles = {{{-1.5, 0}, {-4.0, 0}, {-5.0, 2.0}, {-5.0, -2.0}}};
  cfg.anti_windup = ZmpComAntiWindup::Clamp;  // plain integrator, unbounded
  const Eigen::Vector2d p_ref(2.4, -1.7);
  SampledLoop L(cfg, restingReference(p_ref), p_ref + Eigen::Vector2d(0.03, -0.02),
                p_ref + Eigen::Vector2d(-0.01, 0.015));
  const int per_s = 200;
  std::array<std::vector<double>, 2> e_at;
  for (int a = 0; a < 2; ++a) e_at[static_cast<size_t>(a)].push_back(L.error(a));
  for (int sec = 1; sec <= 12; ++sec) {
    for (int k = 0; k < per_s; ++k) ASSERT_EQ(L.step().status, ZmpComStatus::Ok);
    for (int a = 0; a < 2; ++a) e_at[static_cast<size_t>(a)].push_back(L.error(a));
  }
  ZmpComGains g;
  ASSERT_EQ(computeZmpComGains(cfg.poles, cfg.com_height_m, cfg.zmp_lag_s, kG, g),
            ZmpComStatus::Ok);
  const double sampled_rate =
      spectralRate(sampledLoopMatrix(g, cfg.com_height_m, cfg.zmp_lag_s, cfg.dt_s, 0), cfg.dt_s);
  EXPECT_NEAR(sampled_rate, -1.5, 0.03 * 1.5);
  for (int a = 0; a < 2; ++a) {
    const auto& e = e_at[static_cast<size_t>(a)];
    const double rate = std::log(e[8] / e[4]) / 4.0;
    EXPECT_NEAR(rate, sampled_rate, 0.005 * 1.5) << "axis " << a;
    EXPECT_LT(std::abs(L.x[static_cast<size_t>(a)][0] - p_ref[a]), 1e-6) << "axis " << a;
    EXPECT_LT(std::abs(L.x[static_cast<size_t>(a)][2] - p_ref[a]), 1e-6) << "axis " << a;
  }
}

// The paper's configuration as it will run: poles (-4,-4,-3,-w), T_p 0.11 s, 200 Hz,
// 400 ms window. Two facts the poles alone do not say: sampling moves the clustered
// poles by O(sqrt(dt)) (the plain-integrator sampled loop decays at about -2.4 /s, not
// -3), and the window is not an integrator: it adds N - 1 states and the dominant mode
// becomes a lightly damped pair (about -1.9 +- 4.0i /s at 400 ms). The tracker must
// follow the sampled windowed loop's spectral rate (read off the peaks of |e| over
// 2 s intervals, more than one period; 10 %) and converge to the reference.
TEST(ZmpComClosedLoop, SampledPaperSetupConvergesWithWindow) {
  ZmpComTrackingConfig cfg;
  const Eigen::Vector2d p_ref(-0.9, 3.2);
  SampledLoop L(cfg, restingReference(p_ref), p_ref + Eigen::Vector2d(0.02, 0.02),
                p_ref + Eigen::Vector2d(-0.02, 0.0));
  const ZmpComGains& g = L.tracker.gains(0);
  const int N = L.tracker.windowTicks();
  const double rate_window =
      spectralRate(sampledLoopMatrix(g, cfg.com_height_m, cfg.zmp_lag_s, cfg.dt_s, N), cfg.dt_s);
  const double rate_plain =
      spectralRate(sampledLoopMatrix(g, cfg.com_height_m, cfg.zmp_lag_s, cfg.dt_s, 0), cfg.dt_s);
  EXPECT_LT(rate_plain, -2.0);
  EXPECT_GT(rate_plain, -3.0);
  EXPECT_LT(rate_window, -1.5);
  double peak_a = 0.0, peak_b = 0.0;
  for (int k = 1; k <= 200 * 12; ++k) {
    ASSERT_EQ(L.step().status, ZmpComStatus::Ok);
    if (k > 400 && k <= 800) peak_a = std::max(peak_a, L.error(0));
    if (k > 1200 && k <= 1600) peak_b = std::max(peak_b, L.error(0));
  }
  EXPECT_NEAR(std::log(peak_b / peak_a) / 4.0, rate_window, 0.1 * std::abs(rate_window));
  for (int a = 0; a < 2; ++a)
    EXPECT_LT(std::abs(L.x[static_cast<size_t>(a)][0] - p_ref[a]), 1e-8);
}

// ---------------------------------------------------------------------------------------
// Integrator and window

// Steady state of the loop under a ZMP offset d, from (4) and (6) at rest (x_com = x_zmp,
// velocities zero): (1 + k_r1 + k_r3)(x_com - x_com^d) = d - k_i v.
TEST(ZmpComIntegrator, PlainIntegratorRejectsZmpOffset) {
  ZmpComTrackingConfig cfg;
  cfg.anti_windup = ZmpComAntiWindup::Clamp;
  cfg.integral_limit_m_s = 0.1;  // not reached: |v*| = d / |k_i| ~ 0.013 m s
  const Eigen::Vector2d p_ref(1.3, -0.7);
  SampledLoop L(cfg, restingReference(p_ref), p_ref, p_ref);
  L.zmp_offset = Eigen::Vector2d(0.02, -0.015);  // the paper's ~2 cm static mismatch
  for (int k = 0; k < 200 * 15; ++k) L.step();
  const ZmpComGains& g = L.tracker.gains(0);
  for (int a = 0; a < 2; ++a) {
    EXPECT_LT(std::abs(L.x[static_cast<size_t>(a)][0] - p_ref[a]), 1e-6) << "axis " << a;
    EXPECT_NEAR(L.tracker.integral()[a], L.zmp_offset[a] / g.ki, 1e-6) << "axis " << a;
  }
}

TEST(ZmpComIntegrator, SlidingWindowReducesButCannotRemoveZmpOffset) {
  // A windowed integral of a constant error e is W e, so the steady state error is
  // d / (1 + k_r1 + k_r3 + k_i W): smaller than without integrator, not zero.
  for (double window : {0.2, 0.4, 1.0}) {
    ZmpComTrackingConfig cfg;
    cfg.window_s = window;
    const Eigen::Vector2d p_ref(1.3, -0.7);
    SampledLoop L(cfg, restingReference(p_ref), p_ref, p_ref);
    L.zmp_offset = Eigen::Vector2d(0.02, -0.015);
    std::vector<double> err_hist;
    for (int k = 0; k < 200 * 40; ++k) {  // slowest window mode: -0.67 /s at 1 s
      err_hist.push_back(L.x[0][0] - p_ref[0]);  // the error this tick integrates
      L.step();
      // |v| <= W max|e| over the window.
      const int n = L.tracker.windowTicks();
      double m = 0.0;
      for (int j = std::max(0, static_cast<int>(err_hist.size()) - n);
           j < static_cast<int>(err_hist.size()); ++j)
        m = std::max(m, std::abs(err_hist[static_cast<size_t>(j)]));
      ASSERT_LE(std::abs(L.tracker.integral()[0]), L.tracker.window() * m + 1e-15);
    }
    const ZmpComGains& g = L.tracker.gains(0);
    const double W = L.tracker.window();
    for (int a = 0; a < 2; ++a) {
      const double e_ss = L.zmp_offset[a] / (1.0 + g.kr1 + g.kr3 + g.ki * W);
      const double e_no_int = L.zmp_offset[a] / (1.0 + g.kr1 + g.kr3);
      const double e = L.x[static_cast<size_t>(a)][0] - p_ref[a];
      EXPECT_NEAR(e, e_ss, 1e-7) << "window " << window << " axis " << a;
      EXPECT_LT(std::abs(e), std::abs(e_no_int));
    }
  }
}

TEST(ZmpComIntegrator, WindowSumEqualsBruteForceAndDoesNotDrift) {
  ZmpComTrackingConfig cfg;
  cfg.window_s = 0.4;
  cfg.max_window_s = 1.0;
  ZmpComTracker t;
  t.init(cfg);
  const int n = t.windowTicks();
  ASSERT_EQ(n, 80);
  ZmpComState2d des = restingReference(Eigen::Vector2d(812.25, -377.5));  // large offsets
  std::vector<Eigen::Vector2d> inc;
  const int ticks = 400000;  // ~33 min at 200 Hz
  double worst = 0.0;
  for (int k = 0; k < ticks; ++k) {
    ZmpComState2d meas = des;
    const double s = 0.01 * std::sin(0.0137 * k) + 0.003 * std::cos(0.71 * k + 0.2) +
                     ((k / 997) % 2 ? 0.02 : -0.02);
    meas.com_pos_world += Eigen::Vector2d(s, -0.7 * s + 1e-3);
    ASSERT_EQ(t.update(des, meas).status, ZmpComStatus::Ok);
    inc.emplace_back(cfg.dt_s * (meas.com_pos_world - des.com_pos_world));
    if (k % 9973 == 0 || k == ticks - 1) {
      Eigen::Vector2d brute = Eigen::Vector2d::Zero();
      for (int j = std::max(0, k - n + 1); j <= k; ++j) brute += inc[static_cast<size_t>(j)];
      worst = std::max(worst, (t.integral() - brute).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-15);
}

// ---------------------------------------------------------------------------------------
// Run-time changes

TEST(ZmpComRuntime, ChangesTakeEffectWithoutReallocation) {
  ZmpComTrackingConfig cfg;
  cfg.max_window_s = 1.0;
  ZmpComTracker t;
  t.init(cfg);
  const double* storage = t.windowStorage();
  ZmpComState2d des = restingReference(Eigen::Vector2d(0.5, 2.0));
  ZmpComState2d meas = des;
  meas.com_pos_world += Eigen::Vector2d(0.01, -0.02);
  meas.com_vel_world = Eigen::Vector2d(0.03, 0.01);
  meas.zmp_pos_world += Eigen::Vector2d(-0.005, 0.004);
  std::vector<Eigen::Vector2d> inc;
  auto tick = [&](double drift) {
    meas.com_pos_world.x() += drift;
    inc.emplace_back(cfg.dt_s * (meas.com_pos_world - des.com_pos_world));
    return t.update(des, meas);
  };
  for (int k = 0; k < 150; ++k) tick(1e-4);

  // Window: shrinking and growing, the sum covers exactly the new window of stored history
  // (before any gain change: after one, v is rescaled, ZmpComRuntime.GainChangesAreBumpless).
  for (double w : {0.1, 0.75, 0.4}) {
    ASSERT_EQ(t.setWindow(w), ZmpComStatus::Ok);
    const int n = t.windowTicks();
    EXPECT_EQ(n, static_cast<int>(std::lround(w / cfg.dt_s)));
    tick(2e-4);
    tick(-1e-4);
    Eigen::Vector2d brute = Eigen::Vector2d::Zero();
    for (int j = static_cast<int>(inc.size()) - n; j < static_cast<int>(inc.size()); ++j)
      brute += inc[static_cast<size_t>(j)];
    EXPECT_LT((t.integral() - brute).cwiseAbs().maxCoeff(), 1e-15) << "window " << w;
  }

  // T_p on one axis: the gains are those of the new T_p and the law uses them.
  ASSERT_EQ(t.setZmpLag(ZmpComTracker::kAxisY, 0.05), ZmpComStatus::Ok);
  ZmpComGains gy;
  ASSERT_EQ(computeZmpComGains(t.poles(), cfg.com_height_m, 0.05, kG, gy), ZmpComStatus::Ok);
  EXPECT_DOUBLE_EQ(t.gains(ZmpComTracker::kAxisY).ki, gy.ki);
  EXPECT_DOUBLE_EQ(t.zmpLag(ZmpComTracker::kAxisX), 0.11);
  // And its closed loop has the requested poles.
  {
    const Eigen::Matrix4d M = closedLoop(t.gains(ZmpComTracker::kAxisY), cfg.com_height_m, 0.05);
    Eigen::EigenSolver<Eigen::Matrix4d> es(M);
    EXPECT_TRUE(eigenvaluesMatch(es.eigenvalues(), t.poles()));
    EXPECT_LT((charPoly(M) - polyFromRoots(t.poles())).norm(), 1e-9 * polyFromRoots(t.poles()).norm());
  }
  ZmpComResult r = tick(0.0);
  {
    const double v = t.integral().y();
    const double expect = gy.kl1 * des.com_pos_world.y() + gy.kl3 * des.zmp_pos_world.y() -
                          gy.kr1 * meas.com_pos_world.y() - gy.kr2 * meas.com_vel_world.y() -
                          gy.kr3 * meas.zmp_pos_world.y() - gy.ki * v;
    EXPECT_NEAR(r.zmp_control_world.y(), expect, 1e-12);
  }

  // Poles: new gains on both axes.
  const ZmpComPoles fast{{{-6, 1}, {-6, -1}, {-5, 0}, {-7, 0}}};
  ASSERT_EQ(t.setPoles(fast), ZmpComStatus::Ok);
  for (int a : {ZmpComTracker::kAxisX, ZmpComTracker::kAxisY}) {
    Eigen::EigenSolver<Eigen::Matrix4d> es2(closedLoop(t.gains(a), cfg.com_height_m, t.zmpLag(a)));
    EXPECT_TRUE(eigenvaluesMatch(es2.eigenvalues(), fast)) << "axis " << a;
  }

  // Refused changes leave everything as it was.
  const ZmpComGains before = t.gains(ZmpComTracker::kAxisX);
  EXPECT_EQ(t.setWindow(1.5), ZmpComStatus::InvalidParameter);
  EXPECT_EQ(t.setWindow(0.0), ZmpComStatus::InvalidParameter);
  EXPECT_EQ(t.setZmpLag(-0.1), ZmpComStatus::InvalidParameter);
  EXPECT_EQ(t.setZmpLag(std::nan("")), ZmpComStatus::InvalidParameter);
  EXPECT_EQ(t.setPoles({{{-1, 1}, {-1, 1}, {-2, 0}, {-3, 0}}}), ZmpComStatus::InvalidParameter);
  EXPECT_EQ(t.setComHeight(0.0), ZmpComStatus::InvalidParameter);
  EXPECT_DOUBLE_EQ(t.gains(ZmpComTracker::kAxisX).kr1, before.kr1);
  EXPECT_DOUBLE_EQ(t.window(), 0.4);

  // The window storage never moved (sized once at init).
  EXPECT_EQ(t.windowStorage(), storage);
  EXPECT_EQ(t.maxWindowTicks(), 200);
}

// A change of T_p (online adaptation changes it every tick) keeps the integral term k_i v
// of eq. (6) continuous: with the state on its reference, the control ZMP is the reference
// minus k_i v, the same before and after a T_p that doubles k_i; and later increments
// still add at the new gain's scale.
TEST(ZmpComRuntime, GainChangesAreBumpless) {
  for (const auto mode : {ZmpComAntiWindup::SlidingWindow, ZmpComAntiWindup::Clamp}) {
    const char* name = mode == ZmpComAntiWindup::Clamp ? "clamp" : "sliding window";
    ZmpComTrackingConfig cfg;
    cfg.anti_windup = mode;
    cfg.window_s = 1.0;  // 200 ticks: nothing leaves the window in this test
    ZmpComTracker t;
    t.init(cfg);
    const ZmpComState2d des = restingReference(Eigen::Vector2d(0.3, -0.1));
    ZmpComState2d meas = des;
    meas.com_pos_world += Eigen::Vector2d(0.01, -0.02);
    for (int k = 0; k < 50; ++k) t.update(des, meas);
    const ZmpComResult before = t.update(des, des);  // on the reference: -k_i v only
    const Eigen::Vector2d term_before = before.zmp_control_world - des.zmp_pos_world;
    ASSERT_GT(term_before.cwiseAbs().minCoeff(), 1e-4);  // the integral acts
    const double ki_before = t.gains(ZmpComTracker::kAxisX).ki;
    ASSERT_EQ(t.setZmpLag(0.22), ZmpComStatus::Ok);
    ASSERT_NEAR(t.gains(ZmpComTracker::kAxisX).ki, 2.0 * ki_before, 1e-12);  // a real change
    const ZmpComResult after = t.update(des, des);
    EXPECT_LT((after.zmp_control_world - before.zmp_control_world).norm(), 1e-12) << name;
    // v was halved, so that k_i v stayed.
    EXPECT_NEAR(t.integral().x() * t.gains(ZmpComTracker::kAxisX).ki, -term_before.x(), 1e-12);
    // A new increment adds dt e to v, at the new gain.
    const Eigen::Vector2d v0 = t.integral();
    t.update(des, meas);
    EXPECT_LT((t.integral() - v0 - cfg.dt_s * (meas.com_pos_world - des.com_pos_world)).norm(), 1e-12) << name;
    // Back and forth many times: the integral term comes back to where it was.
    const ZmpComResult pre = t.update(des, des);
    for (int k = 0; k < 1000; ++k) ASSERT_EQ(t.setZmpLag(k % 2 ? 0.0275 : 1.0), ZmpComStatus::Ok);
    ASSERT_EQ(t.setZmpLag(0.22), ZmpComStatus::Ok);
    const ZmpComResult back = t.update(des, des);
    EXPECT_LT((back.zmp_control_world - pre.zmp_control_world).norm(), 1e-12) << name;
  }
}

// ---------------------------------------------------------------------------------------
// Frames and robustness

TEST(ZmpComTracker, EquivariantUnderPlanarRigidMotions) {
  // Both axes with the same gains: translating and rotating every input about a point far
  // from the origin translates and rotates the control ZMP, over a whole run (integrator
  // history included). Catches axis mix-ups and a K_l that breaks translation invariance.
  ZmpComTrackingConfig cfg;
  ZmpComTracker a, b;
  a.init(cfg);
  b.init(cfg);
  const double th = 0.83;
  Eigen::Matrix2d R;
  R << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
  const Eigen::Vector2d shift(-41.0, 17.5);
  auto move = [&](const ZmpComState2d& s) {
    ZmpComState2d m;
    m.com_pos_world = R * s.com_pos_world + shift;
    m.com_vel_world = R * s.com_vel_world;
    m.zmp_pos_world = R * s.zmp_pos_world + shift;
    return m;
  };
  for (int k = 0; k < 300; ++k) {
    const double t = k * cfg.dt_s;
    ZmpComState2d des;
    des.com_pos_world = Eigen::Vector2d(0.3 + 0.1 * t, 0.05 * std::sin(3 * t));
    des.com_vel_world = Eigen::Vector2d(0.1, 0.15 * std::cos(3 * t));
    des.zmp_pos_world = des.com_pos_world + Eigen::Vector2d(0.0, -0.02 * std::sin(3 * t));
    ZmpComState2d meas = des;
    meas.com_pos_world += Eigen::Vector2d(0.01 * std::cos(5 * t), 0.004);
    meas.com_vel_world += Eigen::Vector2d(-0.02, 0.01 * t);
    meas.zmp_pos_world += Eigen::Vector2d(0.003, -0.006 * std::sin(t));
    const ZmpComResult ra = a.update(des, meas);
    const ZmpComResult rb = b.update(move(des), move(meas));
    ASSERT_EQ(ra.status, ZmpComStatus::Ok);
    EXPECT_LT((rb.zmp_control_world - (R * ra.zmp_control_world + shift)).norm(), 1e-10);
  }
}

TEST(ZmpComTracker, NonFiniteInputsDoNotPoisonTheIntegrator) {
  ZmpComTrackingConfig cfg;
  ZmpComTracker t, ref_t;
  t.init(cfg);
  ref_t.init(cfg);
  ZmpComState2d des = restingReference(Eigen::Vector2d(1.1, -0.4));
  ZmpComState2d meas = des;
  meas.com_pos_world += Eigen::Vector2d(0.02, 0.01);
  for (int k = 0; k < 10; ++k) {
    t.update(des, meas);
    ref_t.update(des, meas);
  }
  const Eigen::Vector2d v_before = t.integral();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  ZmpComState2d bad = meas;
  bad.com_vel_world.y() = nan;
  ZmpComResult r = t.update(des, bad);
  EXPECT_EQ(r.status, ZmpComStatus::InvalidMeasurement);
  EXPECT_EQ(r.zmp_control_world, des.zmp_pos_world);  // open loop on the reference
  EXPECT_EQ(t.integral(), v_before);

  bad = meas;
  bad.zmp_pos_world.x() = inf;
  r = t.update(des, bad);
  EXPECT_EQ(r.status, ZmpComStatus::InvalidMeasurement);
  EXPECT_TRUE(r.zmp_control_world.allFinite());

  ZmpComState2d bad_des = des;
  bad_des.com_pos_world.x() = nan;
  r = t.update(bad_des, meas);
  EXPECT_EQ(r.status, ZmpComStatus::InvalidReference);
  EXPECT_EQ(r.zmp_control_world, meas.zmp_pos_world);
  r = t.update(bad_des, bad);  // nothing usable: the last valid command is held
  EXPECT_EQ(r.status, ZmpComStatus::InvalidReference);
  EXPECT_TRUE(r.zmp_control_world.allFinite());
  EXPECT_EQ(t.integral(), v_before);

  // Back to valid data: identical to a tracker that never saw the bad ticks.
  const ZmpComResult ra = t.update(des, meas);
  const ZmpComResult rb = ref_t.update(des, meas);
  EXPECT_EQ(ra.status, ZmpComStatus::Ok);
  EXPECT_EQ(ra.zmp_control_world, rb.zmp_control_world);
  EXPECT_EQ(t.integral(), ref_t.integral());
}

TEST(ZmpComTracker, InitRejectsInvalidConfig) {
  auto bad = [](auto edit) {
    ZmpComTrackingConfig c;
    edit(c);
    ZmpComTracker t;
    EXPECT_THROW(t.init(c), std::invalid_argument);
  };
  bad([](ZmpComTrackingConfig& c) { c.zmp_lag_s = 0.0; });
  bad([](ZmpComTrackingConfig& c) { c.com_height_m = -0.78; });
  bad([](ZmpComTrackingConfig& c) { c.dt_s = 0.0; });
  bad([](ZmpComTrackingConfig& c) { c.window_s = 3.0; });
  bad([](ZmpComTrackingConfig& c) { c.integral_limit_m_s = 0.0; });
  bad([](ZmpComTrackingConfig& c) { c.poles[0] = {-2.0, 1.0}; });
  bad([](ZmpComTrackingConfig& c) { c.poles[1] = {0.5, 0.0}; });
  ZmpComTracker t;
  EXPECT_EQ(t.update({}, {}).status, ZmpComStatus::NotInitialised);
  EXPECT_EQ(t.setZmpLag(0.1), ZmpComStatus::NotInitialised);
}

}  // namespace
}  // namespace softwalk
