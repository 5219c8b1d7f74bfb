// Property tests of the sole admittance (paper V): J(mu0) against an independent
// distributed-spring (Winkler) sole, decay of the force/CoP error at rate a on linear and
// perturbed soles, k_f saturation per phase, load-scheduled CoP rows on a linear sole,
// CoP rows held while the CoP is not measured, limits, swing return, bad inputs.
#include "softwalk/sole_admittance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace softwalk {
namespace {

constexpr double kFz0 = 0.5 * 39.0 * 9.81;

SoleAdmittanceConfig baseConfig() {
  SoleAdmittanceConfig c;
  c.nominal_force_z_N = kFz0;
  // Wide limits unless a test is about them.
  c.max_position_offset_m = 1.0;
  c.max_angle_offset_rad = 1.0;
  c.max_position_rate_m_per_s = 100.0;
  c.max_angle_rate_rad_per_s = 100.0;
  // The paper's eq. (15) unless a test is about the load-scheduled CoP rows.
  c.load_scheduled_cop = false;
  return c;
}

// A sole as n x n pads on springs (Winkler foundation) in the sole frame, independent of
// the code under test: normal stiffness E/h and shear stiffness G/h per unit area,
// preloaded so that it carries F_z0 at delta = 0. Returns mu = [F, x_CoP, y_CoP, Gamma_z],
// the wrench of the ground on the foot, moments about the sole origin.
struct WinklerSole {
  SoleElasticBlock block;
  int n = 120;
  double preload_m = 0.0;  // compression at delta = 0

  explicit WinklerSole(const SoleElasticBlock& b, double fz0) : block(b) {
    const double kz = b.young_modulus_Pa * b.length_m * b.width_m / b.thickness_m;
    preload_m = fz0 / kz;
  }
  SoleWrench6d mu(const SoleOffset6d& d) const {
    const double E = block.young_modulus_Pa;
    const double G = E / (2.0 * (1.0 + block.poisson_ratio));
    const double dA = block.length_m * block.width_m / (n * n);
    const double kn = E / block.thickness_m * dA, ks = G / block.thickness_m * dA;
    double fx = 0, fy = 0, fz = 0, mx = 0, my = 0, mz = 0;
    for (int i = 0; i < n; ++i) {
      const double x = (i + 0.5) / n * block.length_m - 0.5 * block.length_m;
      for (int j = 0; j < n; ++j) {
        const double y = (j + 0.5) / n * block.width_m - 0.5 * block.width_m;
        // Displacement of the foot point (x, y, 0): P + Theta x r.
        const double ux = d[0] - d[5] * y;
        const double uy = d[1] + d[5] * x;
        const double uz = d[2] + d[3] * y - d[4] * x;
        const double pz = std::max(0.0, kn * (preload_m - uz));  // compression pushes up
        const double px = -ks * ux, py = -ks * uy;               // shear resists motion
        fx += px;
        fy += py;
        fz += pz;
        mx += y * pz;            // (r x f)_x with r_z = 0
        my += -x * pz;           // (r x f)_y
        mz += x * py - y * px;   // (r x f)_z
      }
    }
    SoleWrench6d m;
    m << fx, fy, fz, -my / fz, mx / fz, mz;
    return m;
  }
};

TEST(SoleStiffness, ElasticBlockMatchesDesignExample) {
  // DESIGN.md section 3: l = 0.224, w = 0.13, h = 0.03 gives k_z ~ 311 kN/m, and half the
  // weight of a 39 kg robot compresses the sole by ~0.6 mm.
  const SoleStiffness k = soleStiffnessFromElasticBlock(SoleElasticBlock{});
  EXPECT_NEAR(k.vertical_N_per_m, 311e3, 1e3);
  EXPECT_NEAR(kFz0 / k.vertical_N_per_m, 0.6e-3, 0.05e-3);
  EXPECT_NEAR(k.shear_N_per_m, k.vertical_N_per_m / (2 * 1.31), 1e-6 * k.shear_N_per_m);
  EXPECT_GT(k.pitch_Nm_per_rad, k.roll_Nm_per_rad);  // longer than wide
  EXPECT_THROW(soleStiffnessFromElasticBlock(SoleElasticBlock{0.32e6, 0.5, 0.2, 0.1, 0.03}),
               std::invalid_argument);
  EXPECT_THROW(soleStiffnessFromElasticBlock(SoleElasticBlock{0.32e6, 0.3, 0.2, 0.1, 0.0}),
               std::invalid_argument);
}

TEST(SoleStiffness, NominalJacobianMatchesDistributedSpringSole) {
  // Central differences of the pad model at delta = 0 against J(mu0). The midpoint rule
  // under-estimates second moments by 1/n^2 (7e-5 at n = 120): tolerance 1e-3 relative to
  // the column's largest entry. This is the check of every sign and of the CoP rows.
  SoleElasticBlock b;
  b.thickness_m = 0.025;
  b.poisson_ratio = 0.35;
  const WinklerSole sole(b, kFz0);
  SoleAdmittanceConfig c = baseConfig();
  c.elastic = b;
  SoleAdmittance adm;
  adm.init(c);
  const SoleMatrix6d& J = adm.nominalStiffness();
  const SoleWrench6d mu0 = sole.mu(SoleOffset6d::Zero());
  EXPECT_NEAR(mu0[SoleRow::kForceZ], kFz0, 1e-9 * kFz0);
  for (int col = 0; col < 6; ++col) {
    const double h = col < 3 ? 1e-6 : 1e-5;  // well inside the preload (0.5 mm)
    SoleOffset6d d = SoleOffset6d::Zero();
    d[col] = h;
    const SoleWrench6d fd = (sole.mu(d) - sole.mu(-d)) / (2 * h);
    const double scale = std::max(fd.cwiseAbs().maxCoeff(), J.col(col).cwiseAbs().maxCoeff());
    for (int row = 0; row < 6; ++row)
      EXPECT_NEAR(J(row, col), fd[row], 1e-3 * scale) << "row " << row << " col " << col;
  }
}

// Runs the admittance on the linear sole mu = mu0 + J_plant delta, measuring after each
// update (the response of the ideal sole within the tick). Returns the per-tick ratio
// e_{k+1} / e_k of each row, which must be constant.
struct LinearSoleRun {
  SoleAdmittance adm;
  SoleMatrix6d J_plant;
  SoleWrench6d mu0;
  SoleWrench6d meas() const { return mu0 + J_plant * adm.offset(); }
};

TEST(SoleAdmittance, ErrorDecaysByOneMinusADtPerTick) {
  for (double a : {20.0, 50.0, 100.0, 200.0}) {
    SoleAdmittanceConfig c = baseConfig();
    c.decay_rate_per_s = a;
    c.controlled_rows = {{true, true, true, true, true, true}};
    LinearSoleRun r;
    r.adm.init(c);
    r.J_plant = r.adm.stiffnessMatrix(c.kf_single_support);  // SSP: k_f fixed at 0.9
    r.mu0 << 3.0, -2.0, 180.0, 0.012, -0.004, 0.3;
    SoleWrench6d ref;
    ref << -4.0, 6.0, 240.0, 0.031, 0.017, -0.8;
    SoleWrench6d e = ref - r.meas();
    for (int k = 0; k < 5; ++k) {
      const auto out = r.adm.update(SoleContactPhase::SingleSupport, ref, r.meas());
      ASSERT_EQ(out.status, SoleAdmittanceStatus::Ok);
      EXPECT_DOUBLE_EQ(out.stiffness_factor, 0.9);
      const SoleWrench6d e_next = ref - r.meas();
      for (int i = 0; i < 6; ++i)
        // Relative 1e-9, plus rounding of the values themselves (a dt = 1 is deadbeat:
        // the error is then rounding noise).
        EXPECT_NEAR(e_next[i], (1.0 - a * c.dt_s) * e[i],
                    1e-9 * std::abs(e[i]) + 1e-13 * (std::abs(ref[i]) + std::abs(r.mu0[i])))
            << "a " << a << " row " << i << " tick " << k;
      e = e_next;
    }
  }
}

TEST(SoleAdmittance, ContinuousLimitIsExponentialDecay) {
  // dt -> 0: e(t) = e0 exp(-a t). With x = a dt, ln((1 - x)^k) + a t = k (ln(1 - x) + x)
  // lies in [-k x^2 / (2 (1 - x)), 0]: the bound we check against.
  SoleAdmittanceConfig c = baseConfig();
  c.dt_s = 1e-4;
  c.decay_rate_per_s = 60.0;
  LinearSoleRun r;
  r.adm.init(c);
  r.J_plant = r.adm.stiffnessMatrix(0.9);
  r.mu0 << 0, 0, 200.0, -0.01, 0.02, 0;
  SoleWrench6d ref;
  ref << 0, 0, 150.0, 0.04, -0.03, 0;
  const SoleWrench6d e0 = ref - r.meas();
  const int ticks = 500;  // t = 0.05 s, a t = 3
  for (int k = 0; k < ticks; ++k) r.adm.update(SoleContactPhase::SingleSupport, ref, r.meas());
  const double t = ticks * c.dt_s, x = c.decay_rate_per_s * c.dt_s;
  const double bound = ticks * x * x / (2 * (1 - x));
  for (int i : {SoleRow::kForceZ, SoleRow::kCopX, SoleRow::kCopY}) {
    const double log_err = std::log((ref - r.meas())[i] / e0[i]) + c.decay_rate_per_s * t;
    EXPECT_LE(log_err, 1e-9) << "row " << i;
    EXPECT_GE(log_err, -bound * 1.0001) << "row " << i;
  }
}

TEST(SoleAdmittance, StiffnessFactorSaturatesPerPhase) {
  SoleAdmittance adm;
  adm.init(baseConfig());
  using P = SoleContactPhase;
  EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::DoubleSupport, 0.2 * kFz0), 0.5);
  EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::DoubleSupport, -50.0), 0.5);
  EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::DoubleSupport, 1.2 * kFz0), 1.2);
  EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::DoubleSupport, 3.0 * kFz0), 1.5);
  EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::DoubleSupport, std::nan("")), 0.5);
  for (double fz : {0.0, 0.3 * kFz0, kFz0, 4.0 * kFz0})
    EXPECT_DOUBLE_EQ(adm.stiffnessFactor(P::SingleSupport, fz), 0.9);

  // Eq. (15) scales only the rotational columns.
  const SoleMatrix6d J1 = adm.stiffnessMatrix(1.0), J15 = adm.stiffnessMatrix(1.5);
  EXPECT_EQ(J15.leftCols<3>(), J1.leftCols<3>());
  EXPECT_LT((J15.rightCols<3>() - 1.5 * J1.rightCols<3>()).norm(), 1e-12 * J1.norm());
}

TEST(SoleAdmittance, DoubleSupportUsesSaturatedFactor) {
  // In DSP with no vertical-force error (F_z stays where it is), the CoP error decays at
  // (1 - a dt) on a sole whose rotational stiffness really is k_f J(mu0), for k_f inside
  // and beyond the saturation; and the rotation rate for a given CoP error is 1 / k_f.
  SoleAdmittanceConfig c = baseConfig();
  double rate_at[3] = {0, 0, 0};
  int idx = 0;
  for (double fz_ratio : {0.2, 1.2, 3.0}) {
    LinearSoleRun r;
    r.adm.init(c);
    const double kf = std::clamp(fz_ratio, 0.5, 1.5);
    r.J_plant = r.adm.stiffnessMatrix(kf);
    r.mu0 << 0, 0, fz_ratio * kFz0, 0.005, -0.002, 0;
    SoleWrench6d ref = r.mu0;
    ref[SoleRow::kCopX] = 0.035;
    ref[SoleRow::kCopY] = -0.025;
    SoleWrench6d e = ref - r.meas();
    for (int k = 0; k < 4; ++k) {
      const auto out = r.adm.update(SoleContactPhase::DoubleSupport, ref, r.meas());
      EXPECT_DOUBLE_EQ(out.stiffness_factor, kf);
      if (k == 0) rate_at[idx] = out.rate_sole[SoleRow::kRotY];
      const SoleWrench6d e_next = ref - r.meas();
      for (int i : {SoleRow::kCopX, SoleRow::kCopY})
        EXPECT_NEAR(e_next[i], (1.0 - c.decay_rate_per_s * c.dt_s) * e[i], 1e-12);
      EXPECT_NEAR(e_next[SoleRow::kForceZ], 0.0, 1e-9);
      e = e_next;
    }
    ++idx;
  }
  // Same CoP error (0.03 m forward) in each case: rate proportional to 1 / k_f.
  EXPECT_NEAR(rate_at[0] / rate_at[2], 1.5 / 0.5, 1e-9);
  EXPECT_NEAR(rate_at[1] / rate_at[2], 1.5 / 1.2, 1e-9);
}

TEST(SoleAdmittance, ConvergesOnPerturbedLinearSole) {
  // The real sole is stiffer or softer than the model: e_{k+1} = (1 - s a dt) e_k.
  for (double s : {0.5, 0.8, 1.3, 1.9}) {
    SoleAdmittanceConfig c = baseConfig();
    LinearSoleRun r;
    r.adm.init(c);
    r.J_plant = s * r.adm.stiffnessMatrix(0.9);
    r.mu0 << 0, 0, 170.0, 0.0, 0.0, 0;
    SoleWrench6d ref;
    ref << 0, 0, 210.0, -0.02, 0.01, 0;
    SoleWrench6d e = ref - r.meas();
    for (int k = 0; k < 100; ++k) {
      r.adm.update(SoleContactPhase::SingleSupport, ref, r.meas());
      const SoleWrench6d e_next = ref - r.meas();
      for (int i : {SoleRow::kForceZ, SoleRow::kCopX, SoleRow::kCopY})
        EXPECT_NEAR(e_next[i], (1.0 - s * c.decay_rate_per_s * c.dt_s) * e[i],
                    1e-9 * std::abs(e[i]) + 1e-13 * (std::abs(ref[i]) + std::abs(r.mu0[i])));
      e = e_next;
    }
    EXPECT_LT(e.cwiseAbs().maxCoeff(), 1e-3 * 40.0);
  }
}

TEST(SoleAdmittance, ConvergesOnDistributedSpringSole) {
  // Closed loop on the pad model (not the linear J): vertical force and CoP reach their
  // references. A wrong sign anywhere in J would drive the sole away instead. The
  // references keep every pad in compression (linear pressure: 6 (|x|/l + |y|/w) < 1).
  SoleElasticBlock b;
  const WinklerSole sole(b, kFz0);
  SoleAdmittanceConfig c = baseConfig();
  c.elastic = b;
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref;
  ref << 0, 0, 1.25 * kFz0, 0.015, -0.008, 0;
  SoleWrench6d meas = sole.mu(SoleOffset6d::Zero());
  double prev = (ref - meas).segment<3>(2).cwiseQuotient(Eigen::Vector3d(kFz0, 0.1, 0.1)).norm();
  for (int k = 0; k < 200; ++k) {  // 1 s
    adm.update(SoleContactPhase::SingleSupport, ref, meas);
    meas = sole.mu(adm.offset());
    const double err =
        (ref - meas).segment<3>(2).cwiseQuotient(Eigen::Vector3d(kFz0, 0.1, 0.1)).norm();
    EXPECT_LT(err, prev + 1e-12) << "tick " << k;
    prev = err;
  }
  EXPECT_NEAR(meas[SoleRow::kForceZ], ref[SoleRow::kForceZ], 1e-3);
  EXPECT_NEAR(meas[SoleRow::kCopX], ref[SoleRow::kCopX], 1e-6);
  EXPECT_NEAR(meas[SoleRow::kCopY], ref[SoleRow::kCopY], 1e-6);
  // Physical direction: more load means the foot went down; CoP forward means toes down
  // (Theta_y > 0); CoP to the right means roll Theta_x > 0 (left edge up).
  EXPECT_LT(adm.offset()[SoleRow::kPosZ], 0.0);
  EXPECT_GT(adm.offset()[SoleRow::kRotY], 0.0);
  EXPECT_GT(adm.offset()[SoleRow::kRotX], 0.0);
}

TEST(SoleAdmittance, DefaultGainToleratesOneTickOfForceLag) {
  // Measured force one tick late: e_{k+1} = e_k - a dt e_{k-1}. a = 50 /s at 200 Hz
  // (a dt = 1/4) is critically damped: the error decays without changing sign. The
  // paper's a = 200 /s (a dt = 1) gives |z| = 1: no decay.
  for (double a : {50.0, 200.0}) {
    SoleAdmittanceConfig c = baseConfig();
    c.decay_rate_per_s = a;
    SoleAdmittance adm;
    adm.init(c);
    const SoleMatrix6d J = adm.stiffnessMatrix(0.9);
    SoleWrench6d mu0;
    mu0 << 0, 0, kFz0, 0, 0, 0;
    SoleWrench6d ref = mu0;
    ref[SoleRow::kCopX] = 0.03;
    SoleOffset6d delayed = SoleOffset6d::Zero();
    double late_max = 0.0;
    bool sign_change = false;
    for (int k = 0; k < 200; ++k) {
      const SoleWrench6d meas = mu0 + J * delayed;
      delayed = adm.offset();
      adm.update(SoleContactPhase::SingleSupport, ref, meas);
      const double e = ref[SoleRow::kCopX] - meas[SoleRow::kCopX];
      if (e < 0.0) sign_change = true;
      if (k >= 190) late_max = std::max(late_max, std::abs(e));
    }
    if (a == 50.0) {
      EXPECT_FALSE(sign_change);
      EXPECT_LT(late_max, 1e-12);
    } else {
      EXPECT_TRUE(sign_change);
      EXPECT_GT(late_max, 0.5 * 0.03);
    }
  }
}

// A linear sole whose CoP is the moment over the load: x_CoP = k_pitch Theta_y / F_z,
// y_CoP = -k_roll Theta_x / F_z (no stiffening with load), at a fixed F_z. k_roll and
// k_pitch come from J(mu0) = k / F_z0 (checked against the pad model above).
SoleWrench6d linearSoleMu(const SoleAdmittance& adm, double force_z, const SoleOffset6d& d) {
  const SoleMatrix6d& J0 = adm.nominalStiffness();
  const double fz0 = adm.config().nominal_force_z_N;
  const double k_pitch = J0(SoleRow::kCopX, SoleRow::kRotY) * fz0;
  const double k_roll = -J0(SoleRow::kCopY, SoleRow::kRotX) * fz0;
  SoleWrench6d mu = SoleWrench6d::Zero();
  mu[SoleRow::kForceZ] = force_z;
  mu[SoleRow::kCopX] = 0.004 + k_pitch * d[SoleRow::kRotY] / force_z;
  mu[SoleRow::kCopY] = -0.003 - k_roll * d[SoleRow::kRotX] / force_z;
  return mu;
}

// Contraction e_{k+1} / e_k of the CoP rows on the linear sole over `ticks` ticks: the
// ratio of the last tick, and NaN if a tick's ratio differs from the first one's.
Eigen::Vector2d copContraction(bool load_scheduled, SoleContactPhase phase, double force_z,
                               int ticks) {
  SoleAdmittanceConfig c = baseConfig();
  c.load_scheduled_cop = load_scheduled;
  c.controlled_rows = {{false, false, false, true, true, false}};
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref = linearSoleMu(adm, force_z, SoleOffset6d::Zero());
  ref[SoleRow::kCopX] += 0.02;
  ref[SoleRow::kCopY] -= 0.012;
  Eigen::Vector2d ratio(0.0, 0.0);
  SoleWrench6d meas = linearSoleMu(adm, force_z, adm.offset());
  for (int k = 0; k < ticks; ++k) {
    const Eigen::Vector2d e = (ref - meas).segment<2>(SoleRow::kCopX);
    adm.update(phase, ref, meas);
    meas = linearSoleMu(adm, force_z, adm.offset());
    const Eigen::Vector2d e_next = (ref - meas).segment<2>(SoleRow::kCopX);
    const Eigen::Vector2d r = e_next.cwiseQuotient(e);
    if (k > 0 && (r - ratio).cwiseAbs().maxCoeff() > 1e-9) return Eigen::Vector2d::Constant(std::nan(""));
    ratio = r;
  }
  return ratio;
}

TEST(SoleAdmittance, LoadScheduledCopRowsKeepTheDesignedRateAtAnyLoad) {
  // On the linear sole the CoP row is k / F_z: with the CoP rows on the measured F_z the
  // closed CoP loop contracts by 1 - a dt per tick whatever the load and the phase.
  // Eq. (15) keeps F_z0 and scales by k_f: its contraction is 1 - a dt F_z0 / (k_f F_z),
  // 1 - 4 a dt = 0 on a half-loaded DSP foot (the marginal case under one tick of lag).
  const double a_dt = baseConfig().decay_rate_per_s * baseConfig().dt_s;
  using P = SoleContactPhase;
  struct Case { P phase; double fz_ratio; double kf; };
  for (const Case& cs : {Case{P::DoubleSupport, 0.5, 0.5}, Case{P::DoubleSupport, 1.0, 1.0},
                         Case{P::DoubleSupport, 0.3, 0.5}, Case{P::DoubleSupport, 1.8, 1.5},
                         Case{P::SingleSupport, 1.0, 0.9}, Case{P::SingleSupport, 2.0, 0.9}}) {
    const double fz = cs.fz_ratio * kFz0;
    const Eigen::Vector2d scheduled = copContraction(true, cs.phase, fz, 5);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(scheduled[i], 1.0 - a_dt, 1e-9) << "F_z/F_z0 " << cs.fz_ratio << " row " << i;
    // One tick: 1 - 4 a dt = 0 is deadbeat, and a ratio after it is 0 / 0.
    const Eigen::Vector2d paper = copContraction(false, cs.phase, fz, 1);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(paper[i], 1.0 - a_dt / (cs.kf * cs.fz_ratio), 1e-9)
          << "F_z/F_z0 " << cs.fz_ratio << " row " << i;
  }
}

TEST(SoleAdmittance, LoadScheduledCopRowsFloorTheForce) {
  // A measured F_z at or below zero (a biased sensor on a lifting foot) must not give a
  // zero, negative or infinite gain: the CoP rows use the floor.
  SoleAdmittanceConfig c = baseConfig();
  c.load_scheduled_cop = true;
  c.cop_force_floor_N = 20.0;
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref = SoleWrench6d::Zero();
  ref[SoleRow::kCopX] = 0.01;
  for (double fz : {-30.0, 0.0, 1e-12, 20.0}) {
    adm.reset();
    SoleWrench6d meas = SoleWrench6d::Zero();
    meas[SoleRow::kForceZ] = fz;
    const auto out = adm.update(SoleContactPhase::DoubleSupport, ref, meas);
    ASSERT_EQ(out.status, SoleAdmittanceStatus::Ok);
    // Theta_y' = a F_s / k_pitch * e_x with F_s = 20 N.
    const double k_pitch = adm.nominalStiffness()(SoleRow::kCopX, SoleRow::kRotY) * kFz0;
    EXPECT_NEAR(out.rate_sole[SoleRow::kRotY], c.decay_rate_per_s * 20.0 / k_pitch * 0.01, 1e-12)
        << "F_z " << fz;
    EXPECT_NEAR(out.stiffness_factor, kFz0 / 20.0, 1e-9);
  }
  c.cop_force_floor_N = 0.0;
  EXPECT_THROW(adm.init(c), std::invalid_argument);
  c.cop_force_floor_N = std::nan("");
  EXPECT_THROW(adm.init(c), std::invalid_argument);
}

TEST(SoleAdmittance, UnmeasuredCopHoldsTheRotationsAndResumesWhenMeasured) {
  // The estimator holds the CoP from lift-off while the foot carries less than
  // min_cop_force_N. At touchdown that held CoP is not a measurement: the rotational
  // offsets must stay where they are (the vertical row, which is measured, still works),
  // and the CoP loop resumes at its design rate once the CoP is measured again.
  for (bool scheduled : {false, true}) {
    SoleAdmittanceConfig c = baseConfig();
    c.load_scheduled_cop = scheduled;
    c.hold_unmeasured_cop = true;
    c.controlled_rows = {{false, false, true, true, true, true}};
    LinearSoleRun r;
    r.adm.init(c);
    r.J_plant = r.adm.stiffnessMatrix(1.0);
    r.mu0 << 0, 0, kFz0, 0.0, 0.0, 0.0;
    SoleOffset6d start = SoleOffset6d::Zero();
    start[SoleRow::kRotX] = 0.01;
    start[SoleRow::kRotY] = -0.02;
    start[SoleRow::kRotZ] = 0.005;
    r.adm.setOffset(start);
    SoleWrench6d ref = r.mu0;
    ref[SoleRow::kForceZ] = 1.2 * kFz0;
    ref[SoleRow::kCopX] = 0.03;  // far from the held CoP
    ref[SoleRow::kCopY] = -0.02;
    ref[SoleRow::kTorsionZ] = 0.4;
    SoleAdmittanceAux aux;
    aux.cop_valid = false;
    const double fz_err0 = (ref - r.meas())[SoleRow::kForceZ];
    for (int k = 0; k < 20; ++k) {
      const auto out = r.adm.update(SoleContactPhase::DoubleSupport, ref, r.meas(), aux);
      ASSERT_EQ(out.status, SoleAdmittanceStatus::Ok);
      EXPECT_TRUE(out.cop_rows_held);
      for (int i : {SoleRow::kRotX, SoleRow::kRotY, SoleRow::kRotZ})
        EXPECT_EQ(r.adm.offset()[i], start[i]) << "tick " << k << " component " << i;
    }
    // The measured vertical row kept converging meanwhile.
    EXPECT_LT(std::abs((ref - r.meas())[SoleRow::kForceZ]), 0.01 * std::abs(fz_err0));
    // Measured again: the CoP rows move and their error decays.
    aux.cop_valid = true;
    const double e0 = (ref - r.meas())[SoleRow::kCopX];
    const auto out = r.adm.update(SoleContactPhase::DoubleSupport, ref, r.meas(), aux);
    EXPECT_FALSE(out.cop_rows_held);
    EXPECT_NE(r.adm.offset()[SoleRow::kRotY], start[SoleRow::kRotY]);
    const double e1 = (ref - r.meas())[SoleRow::kCopX];
    EXPECT_LT(std::abs(e1), 0.9 * std::abs(e0)) << "scheduled " << scheduled;
  }
  // Switched off, the held CoP is integrated (the paper's law, for comparison).
  SoleAdmittanceConfig c = baseConfig();
  c.hold_unmeasured_cop = false;
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref = SoleWrench6d::Zero(), meas = SoleWrench6d::Zero();
  ref[SoleRow::kForceZ] = meas[SoleRow::kForceZ] = kFz0;
  ref[SoleRow::kCopX] = 0.03;
  SoleAdmittanceAux aux;
  aux.cop_valid = false;
  adm.update(SoleContactPhase::DoubleSupport, ref, meas, aux);
  EXPECT_GT(adm.offset()[SoleRow::kRotY], 0.0);
}

TEST(SoleAdmittance, OffsetsAndRatesStayWithinLimits) {
  SoleAdmittanceConfig c = baseConfig();
  c.controlled_rows = {{true, true, true, true, true, true}};
  c.max_position_offset_m = 0.02;
  c.max_angle_offset_rad = 0.1;
  c.max_position_rate_m_per_s = 0.05;
  c.max_angle_rate_rad_per_s = 0.4;
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref, meas;
  ref << 500.0, -500.0, 5000.0, 0.5, -0.5, 50.0;  // far beyond anything reachable
  meas << 0, 0, kFz0, 0, 0, 0;
  SoleOffset6d prev = adm.offset();
  bool saw_rate_limit = false, saw_offset_limit = false;
  for (int k = 0; k < 400; ++k) {
    const auto out = adm.update(SoleContactPhase::DoubleSupport, ref, meas);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(out.rate_sole[i]), 0.05 + 1e-12);
      EXPECT_LE(std::abs(out.offset_sole[i]), 0.02);
      EXPECT_LE(std::abs(out.rate_sole[i + 3]), 0.4 + 1e-12);
      EXPECT_LE(std::abs(out.offset_sole[i + 3]), 0.1);
    }
    // The reported rate is the one applied.
    EXPECT_LT((out.offset_sole - (prev + c.dt_s * out.rate_sole)).cwiseAbs().maxCoeff(), 1e-15);
    prev = out.offset_sole;
    saw_rate_limit |= out.rate_limited;
    saw_offset_limit |= out.offset_limited;
  }
  EXPECT_TRUE(saw_rate_limit);
  EXPECT_TRUE(saw_offset_limit);
  // Saturated in the direction that reduces the error.
  EXPECT_DOUBLE_EQ(adm.offset()[SoleRow::kPosZ], -0.02);
  EXPECT_DOUBLE_EQ(adm.offset()[SoleRow::kRotY], 0.1);
  EXPECT_DOUBLE_EQ(adm.offset()[SoleRow::kRotX], 0.1);
}

TEST(SoleAdmittance, SwingFootReturnsToZeroIgnoringForces) {
  SoleAdmittanceConfig c = baseConfig();
  c.swing_return_time_s = 0.08;
  SoleAdmittance adm;
  adm.init(c);
  SoleOffset6d d0;
  d0 << 0.004, -0.003, -0.006, 0.05, -0.04, 0.02;
  adm.setOffset(d0);
  SoleWrench6d ref, meas;
  ref << 100, 100, 800, 0.1, 0.1, 10;
  meas.setConstant(std::numeric_limits<double>::quiet_NaN());  // unloaded, garbage
  for (int k = 1; k <= 80; ++k) {  // 0.4 s = 5 tau
    const auto out = adm.update(SoleContactPhase::Swing, ref, meas);
    ASSERT_EQ(out.status, SoleAdmittanceStatus::Ok);
    const SoleOffset6d expect = d0 * std::exp(-k * c.dt_s / c.swing_return_time_s);
    EXPECT_LT((out.offset_sole - expect).cwiseAbs().maxCoeff(), 1e-14) << "tick " << k;
  }
  EXPECT_LT(adm.offset().cwiseAbs().maxCoeff(), 0.01 * d0.cwiseAbs().maxCoeff());

  // Rate limits still apply on the way back.
  SoleAdmittanceConfig c2 = c;
  c2.max_angle_rate_rad_per_s = 0.1;
  SoleAdmittance slow;
  slow.init(c2);
  slow.setOffset(d0);
  const auto out = slow.update(SoleContactPhase::Swing, ref, meas);
  EXPECT_TRUE(out.rate_limited);
  EXPECT_NEAR(out.rate_sole[SoleRow::kRotX], -0.1, 1e-12);
}

TEST(SoleAdmittance, MaskSelectsControlledRows) {
  SoleAdmittanceConfig c = baseConfig();  // default mask: F_z, CoP x, CoP y
  SoleAdmittance adm;
  adm.init(c);
  SoleWrench6d ref, meas;
  meas << 0, 0, kFz0, 0, 0, 0;
  ref << 30.0, -20.0, kFz0, 0, 0, 4.0;  // shear and torsion errors only
  auto out = adm.update(SoleContactPhase::DoubleSupport, ref, meas);
  EXPECT_EQ(out.rate_sole, SoleOffset6d::Zero());
  // Torsion on: Theta_z moves so that Gamma_z rises (J row: -k_torsion).
  std::array<bool, 6> rows = {{false, false, true, true, true, true}};
  ASSERT_EQ(adm.setControlledRows(rows), SoleAdmittanceStatus::Ok);
  out = adm.update(SoleContactPhase::DoubleSupport, ref, meas);
  EXPECT_LT(out.rate_sole[SoleRow::kRotZ], 0.0);
  EXPECT_EQ(out.rate_sole.head<5>(), (Eigen::Matrix<double, 5, 1>::Zero()));
  const double dgamma = (adm.stiffnessMatrix(out.stiffness_factor) * out.rate_sole)[5];
  EXPECT_NEAR(dgamma, c.decay_rate_per_s * 4.0, 1e-9);
}

TEST(SoleAdmittance, NonFiniteInputHoldsOffset) {
  SoleAdmittance adm;
  adm.init(baseConfig());
  SoleWrench6d ref, meas;
  ref << 0, 0, 220.0, 0.02, 0.01, 0;
  meas << 0, 0, kFz0, 0, 0, 0;
  for (int k = 0; k < 5; ++k) adm.update(SoleContactPhase::DoubleSupport, ref, meas);
  const SoleOffset6d held = adm.offset();
  ASSERT_GT(held.cwiseAbs().maxCoeff(), 0.0);
  SoleWrench6d bad = meas;
  bad[SoleRow::kCopY] = std::numeric_limits<double>::quiet_NaN();
  auto out = adm.update(SoleContactPhase::DoubleSupport, ref, bad);
  EXPECT_EQ(out.status, SoleAdmittanceStatus::InvalidInput);
  EXPECT_EQ(out.offset_sole, held);
  EXPECT_EQ(out.rate_sole, SoleOffset6d::Zero());
  EXPECT_TRUE(out.offset_sole.allFinite());
  SoleWrench6d bad_ref = ref;
  bad_ref[SoleRow::kForceZ] = std::numeric_limits<double>::infinity();
  out = adm.update(SoleContactPhase::SingleSupport, bad_ref, meas);
  EXPECT_EQ(out.status, SoleAdmittanceStatus::InvalidInput);
  EXPECT_EQ(adm.offset(), held);
  out = adm.update(SoleContactPhase::DoubleSupport, ref, meas);
  EXPECT_EQ(out.status, SoleAdmittanceStatus::Ok);
  EXPECT_TRUE(out.offset_sole.allFinite());
  adm.setOffset(SoleOffset6d::Constant(std::nan("")));  // refused
  EXPECT_TRUE(adm.offset().allFinite());
}

TEST(SoleAdmittance, InitValidatesConfig) {
  auto bad = [](auto edit) {
    SoleAdmittanceConfig c = baseConfig();
    edit(c);
    SoleAdmittance a;
    EXPECT_THROW(a.init(c), std::invalid_argument);
  };
  bad([](SoleAdmittanceConfig& c) { c.decay_rate_per_s = -200.0; });  // the paper's sign
  bad([](SoleAdmittanceConfig& c) { c.decay_rate_per_s = 300.0; });   // a dt > 1
  bad([](SoleAdmittanceConfig& c) { c.nominal_force_z_N = 0.0; });
  bad([](SoleAdmittanceConfig& c) { c.kf_double_support_min = 2.0; });
  bad([](SoleAdmittanceConfig& c) { c.max_angle_rate_rad_per_s = 0.0; });
  bad([](SoleAdmittanceConfig& c) { c.swing_return_time_s = 0.0; });
  bad([](SoleAdmittanceConfig& c) { c.cop_force_floor_N = -1.0; });
  bad([](SoleAdmittanceConfig& c) { c.common_mode_z_time_constant_s = 0.0; });
  bad([](SoleAdmittanceConfig& c) {
    c.common_mode_z_time_constant_s = std::numeric_limits<double>::infinity();
  });
  bad([](SoleAdmittanceConfig& c) {
    c.stiffness_source = SoleStiffnessSource::Identified;  // all zero
  });
  SoleAdmittanceConfig ok = baseConfig();
  ok.stiffness_source = SoleStiffnessSource::Identified;
  ok.identified = SoleStiffness{1e5, 3e5, 400.0, 1200.0, 300.0};
  SoleAdmittance a;
  EXPECT_NO_THROW(a.init(ok));
  EXPECT_DOUBLE_EQ(a.nominalStiffness()(SoleRow::kCopY, SoleRow::kRotX), -400.0 / kFz0);
  EXPECT_DOUBLE_EQ(a.nominalStiffness()(SoleRow::kCopX, SoleRow::kRotY), 1200.0 / kFz0);
  EXPECT_EQ(a.setDecayRate(250.0), SoleAdmittanceStatus::InvalidParameter);
  EXPECT_EQ(a.setDecayRate(80.0), SoleAdmittanceStatus::Ok);
  SoleAdmittance un;
  EXPECT_EQ(un.update(SoleContactPhase::SingleSupport, SoleWrench6d::Zero(),
                      SoleWrench6d::Zero()).status,
            SoleAdmittanceStatus::NotInitialised);
}

}  // namespace
}  // namespace softwalk
