// Identification on synthetic data with known parameters and noise, refusals, and the
// round trip into the controller's configuration.
#include "identification.hpp"

#include "softwalk/sole_admittance.hpp"
#include "softwalk/zmp_com_tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace softwalk::identify {
namespace {

constexpr double kDt = 0.005;
constexpr double kPi = 3.14159265358979323846;

/// Control ZMP: a sum of sines and steps per axis (rich enough for T_p and the delay),
/// around a point far from the origin. Measured ZMP: the continuous first-order lag with a
/// pure delay, integrated finely (not with the fitted discretisation), plus an offset and
/// white noise.
IdentificationData syntheticZmp(double tx, double ty, double delay, double noise_m, unsigned seed,
                                double amplitude = 0.03, double seconds = 40.0) {
  IdentificationData d;
  d.dt_s = kDt;
  const auto n = static_cast<size_t>(seconds / kDt);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  const double origin[2] = {12.3, -4.56};
  const double offset[2] = {0.004, -0.002};
  const double lags[2] = {tx, ty};
  auto control = [&](int a, double t) {
    const double phase = a == 0 ? 0.0 : 1.3;
    double u = amplitude * (0.6 * std::sin(2 * kPi * 0.31 * t + phase) + 0.3 * std::sin(2 * kPi * 1.7 * t + 2 * phase));
    u += amplitude * 0.5 * (std::fmod(t + 0.7 * a, 2.5) < 1.25 ? 1.0 : -1.0);
    return origin[a] + u;
  };
  d.time_s.resize(n);
  d.zmp_valid.assign(n, 1);
  for (int a = 0; a < 2; ++a) {
    auto& u = d.zmp_control_m[static_cast<size_t>(a)];
    auto& z = d.zmp_measured_m[static_cast<size_t>(a)];
    u.resize(n);
    z.resize(n);
    double state = control(a, 0.0) + offset[a];
    const int sub = 50;
    for (size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * kDt;
      d.time_s[k] = t;
      u[k] = control(a, t);
      z[k] = state + noise(rng);
      // Control sample-and-hold: tick k's u acts from t_k on, plus the pure delay.
      for (int i = 0; i < sub; ++i) {
        const double ts = t + (i + 0.5) * kDt / sub - delay;
        const double held = ts < 0 ? u[0] : control(a, std::floor(ts / kDt + 1e-9) * kDt);
        state += (kDt / sub) * (held + offset[a] - state) / lags[a];
      }
    }
  }
  return d;
}

TEST(ZmpLagFit, RecoversLagsAndDelayWithin3PercentFromNoisyData) {
  const double tx = 0.11, ty = 0.07, delay = 0.015;
  const IdentificationData d = syntheticZmp(tx, ty, delay, 0.001, 3);
  const ZmpLagFit fit = fitZmpLag(d);
  ASSERT_TRUE(fit.lag_s[0].determined) << fit.lag_s[0].reason;
  ASSERT_TRUE(fit.lag_s[1].determined) << fit.lag_s[1].reason;
  ASSERT_TRUE(fit.delay_s.determined) << fit.delay_s.reason;
  EXPECT_NEAR(fit.lag_s[0].value, tx, 0.03 * tx);
  EXPECT_NEAR(fit.lag_s[1].value, ty, 0.03 * ty);
  EXPECT_NEAR(fit.delay_s.value, delay, 0.03 * delay);
  EXPECT_NEAR(fit.offset_m[0], 0.004, 5e-4);
  EXPECT_NEAR(fit.offset_m[1], -0.002, 5e-4);
  // The residual is the noise, and the stated uncertainty covers the error.
  EXPECT_NEAR(fit.residual_rms_m[0], 0.001, 3e-4);
  EXPECT_GT(fit.r2[1], 0.95);
  EXPECT_LT(std::abs(fit.lag_s[0].value - tx), 4 * fit.lag_s[0].std + 1e-4);
}

TEST(ZmpLagFit, WithoutDelayGivesZeroDelayAndTheLag) {
  const IdentificationData d = syntheticZmp(0.05, 0.2, 0.0, 0.0005, 5);
  const ZmpLagFit fit = fitZmpLag(d);
  ASSERT_TRUE(fit.lag_s[0].determined && fit.lag_s[1].determined && fit.delay_s.determined);
  EXPECT_NEAR(fit.lag_s[0].value, 0.05, 0.03 * 0.05);
  EXPECT_NEAR(fit.lag_s[1].value, 0.2, 0.03 * 0.2);
  EXPECT_LT(fit.delay_s.value, 0.002);
}

TEST(ZmpLagFit, RefusesWithoutExcitation) {
  // The control ZMP barely moves: noise only.
  const IdentificationData d = syntheticZmp(0.11, 0.11, 0.0, 0.002, 7, 1e-4);
  const ZmpLagFit fit = fitZmpLag(d);
  EXPECT_FALSE(fit.lag_s[0].determined);
  EXPECT_FALSE(fit.lag_s[1].determined);
  EXPECT_NE(fit.lag_s[0].reason.find("excitation"), std::string::npos) << fit.lag_s[0].reason;
}

TEST(ZmpLagFit, RefusesAnAxisTheLagDoesNotExplain) {
  IdentificationData d = syntheticZmp(0.11, 0.11, 0.0, 0.001, 9);
  // y: measured ZMP unrelated to the control ZMP.
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 0.03);
  for (double& z : d.zmp_measured_m[1]) z = -4.56 + g(rng);
  const ZmpLagFit fit = fitZmpLag(d);
  EXPECT_TRUE(fit.lag_s[0].determined) << fit.lag_s[0].reason;
  EXPECT_FALSE(fit.lag_s[1].determined);
}

TEST(ZmpLagFit, InvalidSamplesSplitSegments) {
  IdentificationData d = syntheticZmp(0.09, 0.09, 0.01, 0.001, 11);
  // Gaps (e.g. a foot lifted, ZMP not valid) with garbage in them must not matter.
  for (size_t k = 2000; k < 2100; ++k) {
    d.zmp_valid[k] = 0;
    d.zmp_measured_m[0][k] = 99.0;
  }
  const ZmpLagFit fit = fitZmpLag(d);
  EXPECT_EQ(fit.segments, 2);
  ASSERT_TRUE(fit.lag_s[0].determined);
  EXPECT_NEAR(fit.lag_s[0].value, 0.09, 0.03 * 0.09);
}

/// A Kelvin-Voigt sole loaded by a slowly varying, partly random displacement.
struct SyntheticRow {
  std::vector<double> d, load;
  std::vector<uint8_t> valid;
};
SyntheticRow syntheticRow(double k, double tau, double offset, double sign, double amplitude, double noise,
                          unsigned seed) {
  SyntheticRow r;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  const size_t n = 8000;
  for (size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * kDt;
    const double di = amplitude * (1.0 + 0.5 * std::sin(2 * kPi * 0.4 * t) + 0.3 * std::sin(2 * kPi * 2.3 * t));
    const double ddot = amplitude * (0.5 * 2 * kPi * 0.4 * std::cos(2 * kPi * 0.4 * t) +
                                     0.3 * 2 * kPi * 2.3 * std::cos(2 * kPi * 2.3 * t));
    r.d.push_back(di);
    r.load.push_back(offset + sign * k * (di + tau * ddot) + g(rng));
    r.valid.push_back((i / 400) % 5 != 4);  // swing phases
  }
  return r;
}

TEST(StiffnessFit, RecoversVerticalRollPitchWithin3Percent) {
  struct Case {
    double k, tau, offset, sign, amplitude, noise;
  };
  // Vertical: 3e5 N/m, 1 mm compressions, 1 N noise; roll, pitch: 420 and 1280 Nm/rad,
  // 5 mrad tilts, 0.05 Nm noise (the sensor noise of the scenarios).
  for (const Case& c : {Case{3.1e5, 0.01, 0.0, 1.0, 1e-3, 1.0}, Case{420.0, 0.01, 0.3, -1.0, 5e-3, 0.05},
                        Case{1280.0, 0.0, -0.2, -1.0, 5e-3, 0.05}}) {
    const SyntheticRow r = syntheticRow(c.k, c.tau, c.offset, c.sign, c.amplitude, c.noise, 21);
    const StiffnessRowFit f = fitStiffnessRow(r.d, r.load, r.valid, c.sign, kDt);
    ASSERT_TRUE(f.stiffness.determined) << f.stiffness.reason;
    EXPECT_NEAR(f.stiffness.value, c.k, 0.03 * c.k);
    EXPECT_NEAR(f.retardation_s, c.tau, 2e-3);
    EXPECT_NEAR(f.offset, c.offset, 0.03 * std::abs(c.k * c.amplitude));
    EXPECT_GT(f.r2, 0.99);
    EXPECT_LT(f.stiffness.std, 0.01 * c.k);
  }
}

TEST(StiffnessFit, RefusesConstantDisplacementAndPureNoise) {
  SyntheticRow r = syntheticRow(3e5, 0.0, 0.0, 1.0, 1e-3, 1.0, 4);
  std::vector<double> flat(r.d.size(), 1e-3);
  EXPECT_FALSE(fitStiffnessRow(flat, r.load, r.valid, 1.0, kDt).stiffness.determined);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 50.0);
  for (double& l : r.load) l = 300.0 + g(rng);
  const StiffnessRowFit f = fitStiffnessRow(r.d, r.load, r.valid, 1.0, kDt);
  EXPECT_FALSE(f.stiffness.determined);
  EXPECT_FALSE(f.stiffness.reason.empty());
  std::vector<uint8_t> none(r.d.size(), 0);
  EXPECT_FALSE(fitStiffnessRow(r.d, r.load, none, 1.0, kDt).stiffness.determined);
}

TEST(Identification, YamlRoundTripIntoTheControllerConfiguration) {
  // The full pipeline on synthetic data for both feet, then the YAML read back and given
  // to the controller's components exactly as the scenario loader will.
  IdentificationData d = syntheticZmp(0.1, 0.08, 0.01, 0.001, 13);
  const size_t n = d.time_s.size();
  const double k_true[2][3] = {{3.0e5, 400.0, 1250.0}, {3.2e5, 440.0, 1300.0}};
  d.displacement_source = "sim_truth";
  for (int s = 0; s < 2; ++s) {
    FootSeries& f = d.feet[static_cast<size_t>(s)];
    const SyntheticRow v = syntheticRow(k_true[s][0], 0.0, 0.0, 1.0, 1e-3, 1.0, 30 + s);
    const SyntheticRow rr = syntheticRow(k_true[s][1], 0.0, 0.0, -1.0, 5e-3, 0.05, 40 + s);
    const SyntheticRow pr = syntheticRow(k_true[s][2], 0.0, 0.0, -1.0, 5e-3, 0.05, 50 + s);
    f.compression_m.assign(v.d.begin(), v.d.begin() + static_cast<long>(n));
    f.force_z_N.assign(v.load.begin(), v.load.begin() + static_cast<long>(n));
    f.roll_rad.assign(rr.d.begin(), rr.d.begin() + static_cast<long>(n));
    f.moment_x_Nm.assign(rr.load.begin(), rr.load.begin() + static_cast<long>(n));
    f.pitch_rad.assign(pr.d.begin(), pr.d.begin() + static_cast<long>(n));
    f.moment_y_Nm.assign(pr.load.begin(), pr.load.begin() + static_cast<long>(n));
    f.valid.assign(n, 1);
  }
  const IdentificationResult res = identify(d, 0.112, 0.065);
  ASSERT_TRUE(res.complete());
  const IdentifiedParameters p = parseIdentifiedYaml(toYaml(res, "synthetic.lcmlog", d));
  ASSERT_TRUE(p.zmp_lag_x_s && p.zmp_lag_y_s && p.zmp_delay_s);
  EXPECT_NEAR(*p.zmp_lag_x_s, 0.1, 0.003);
  EXPECT_NEAR(*p.zmp_lag_y_s, 0.08, 0.0024);

  // zmp_lag -> ZmpComTrackingConfig::zmp_lag_s (x) and setZmpLag(axis, ...) per axis.
  ZmpComTrackingConfig zc;
  zc.zmp_lag_s = *p.zmp_lag_x_s;
  ZmpComTracker tracker;
  tracker.init(zc);
  ASSERT_EQ(tracker.setZmpLag(ZmpComTracker::kAxisY, *p.zmp_lag_y_s), ZmpComStatus::Ok);
  EXPECT_DOUBLE_EQ(tracker.zmpLag(ZmpComTracker::kAxisX), *p.zmp_lag_x_s);
  EXPECT_DOUBLE_EQ(tracker.zmpLag(ZmpComTracker::kAxisY), *p.zmp_lag_y_s);
  // Gains follow the lag (k_r3 = -T_p e1 - 1 depends on T_p).
  EXPECT_NE(tracker.gains(ZmpComTracker::kAxisX).kr3, tracker.gains(ZmpComTracker::kAxisY).kr3);

  // sole_stiffness -> SoleAdmittanceConfig{Identified}; shear and torsion from the block.
  for (int s = 0; s < 2; ++s) {
    const auto& id = p.soles[static_cast<size_t>(s)];
    ASSERT_TRUE(id.vertical_N_per_m && id.roll_Nm_per_rad && id.pitch_Nm_per_rad);
    SoleAdmittanceConfig ac;
    const SoleStiffness block = soleStiffnessFromElasticBlock(ac.elastic);
    ac.stiffness_source = SoleStiffnessSource::Identified;
    ac.identified = block;
    ac.identified.vertical_N_per_m = *id.vertical_N_per_m;
    ac.identified.roll_Nm_per_rad = *id.roll_Nm_per_rad;
    ac.identified.pitch_Nm_per_rad = *id.pitch_Nm_per_rad;
    SoleAdmittance adm;
    adm.init(ac);
    const SoleMatrix6d& j = adm.nominalStiffness();
    const double fz0 = ac.nominal_force_z_N;
    EXPECT_NEAR(-j(SoleRow::kForceZ, SoleRow::kPosZ), k_true[s][0], 0.03 * k_true[s][0]);
    EXPECT_NEAR(-j(SoleRow::kCopY, SoleRow::kRotX) * fz0, k_true[s][1], 0.03 * k_true[s][1]);
    EXPECT_NEAR(j(SoleRow::kCopX, SoleRow::kRotY) * fz0, k_true[s][2], 0.03 * k_true[s][2]);
    EXPECT_NEAR(-j(SoleRow::kForceX, SoleRow::kPosX), block.shear_N_per_m, 1e-6 * block.shear_N_per_m);
  }
}

TEST(Identification, ParseRejectsMalformedValues) {
  EXPECT_THROW(parseIdentifiedYaml("zmp_lag: {x_s: fast}"), std::runtime_error);
  EXPECT_THROW(parseIdentifiedYaml("sole_stiffness: {left: {vertical_N_per_m: 0}}"), std::runtime_error);
  EXPECT_THROW(parseIdentifiedYaml("zmp_lag: [1, 2"), std::runtime_error);
  const IdentifiedParameters p = parseIdentifiedYaml("zmp_lag: {y_s: 0.05}");
  EXPECT_FALSE(p.zmp_lag_x_s);
  EXPECT_DOUBLE_EQ(*p.zmp_lag_y_s, 0.05);
}

}  // namespace
}  // namespace softwalk::identify
