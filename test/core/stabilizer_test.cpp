// The three layers chained: signs through the whole chain, force equilibrium, telemetry
// that tells the truth, safe handling of bad input, invariance to the stance's position.
#include "softwalk/stabilizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace softwalk {
namespace {

constexpr double kMass = 38.13;
constexpr double kG = 9.81;
const size_t L = static_cast<size_t>(index(Side::Left));
const size_t R = static_cast<size_t>(index(Side::Right));

StabilizerConfig paperConfig() {
  StabilizerConfig c;
  c.mass_kg = kMass;
  c.zmp_com.com_height_m = 0.78;
  c.zmp_com.zmp_lag_s = 0.11;
  c.zmp_com.poles = paperZmpComPoles(0.78);
  c.zmp_com.window_s = 0.4;
  c.admittance.nominal_force_z_N = 0.5 * kMass * kG;
  return c;
}

// Double support, feet side by side at `origin`, yawed by `yaw`; the robot at rest over
// their middle, measured exactly as desired, each foot loaded with half the weight at its
// centre.
StabilizerInput restingDsp(const Eigen::Vector2d& origin, double yaw) {
  StabilizerInput in;
  in.phase = StancePhase::DoubleSupport;
  const Eigen::Vector2d lateral(-std::sin(yaw), std::cos(yaw));
  in.feet[L] = {origin + 0.09 * lateral, yaw};
  in.feet[R] = {origin - 0.09 * lateral, yaw};
  in.desired.com_pos_world = origin;
  in.desired.zmp_pos_world = origin;
  in.measured = in.desired;
  in.com_pos_world = Eigen::Vector3d(origin.x(), origin.y(), 0.78);
  for (size_t i : {L, R}) {
    in.mu_measured_sole[i].setZero();
    in.mu_measured_sole[i](SoleRow::kForceZ) = 0.5 * kMass * kG;
  }
  return in;
}

TEST(Stabilizer, AtRestTheChainAsksForNothing) {
  Stabilizer st;
  st.init(paperConfig());
  StabilizerInput in = restingDsp({0.3, -0.2}, 0.0);
  StabilizerOutput out;
  StabilizerTelemetry tel;
  for (int k = 0; k < 50; ++k) st.update(in, out, tel);
  EXPECT_TRUE(out.ok);
  EXPECT_LT((tel.zmp_control_world - in.desired.zmp_pos_world).norm(), 1e-12);
  EXPECT_NEAR(tel.feet[L].force_ref_world.z(), 0.5 * kMass * kG, 1e-9);
  EXPECT_NEAR(tel.feet[R].force_ref_world.z(), 0.5 * kMass * kG, 1e-9);
  for (size_t i : {L, R}) {
    EXPECT_LT(out.offset_sole[i].norm(), 1e-12) << "no error, no offset";
    EXPECT_EQ(tel.feet[i].contact, SoleContactPhase::DoubleSupport);
  }
}

TEST(Stabilizer, ForcesBalanceTheWeightAndTheZmpEquationsHold) {
  Stabilizer st;
  st.init(paperConfig());
  StabilizerInput in = restingDsp({2.0, 1.0}, 0.4);
  in.measured.com_pos_world += Eigen::Vector2d(0.01, 0.015);  // a COM error
  in.measured.com_vel_world = Eigen::Vector2d(0.02, -0.01);
  StabilizerOutput out;
  StabilizerTelemetry tel;
  st.update(in, out, tel);
  const Eigen::Vector3d sum = tel.feet[L].force_ref_world + tel.feet[R].force_ref_world;
  EXPECT_NEAR(sum.z(), kMass * kG, 1e-9);
  EXPECT_LT((sum - tel.force_world).norm(), 1e-9);
  // The force-weighted CoP mean is the feasible ZMP (IV-B).
  const Eigen::Vector2d mean = (tel.feet[L].force_ref_world.z() * tel.feet[L].cop_ref_world +
                                tel.feet[R].force_ref_world.z() * tel.feet[R].cop_ref_world) /
                               sum.z();
  EXPECT_LT((mean - tel.zmp_feasible_world).norm(), 1e-9);
}

// The signs through the whole chain: the measured COM is left of its reference, so the
// control ZMP moves further left (to push the COM back, LIPM), the left foot is asked for
// more force, and with the forces still measured at the nominal split the left foot goes
// down into its sole and the right foot comes up.
TEST(Stabilizer, ComErrorLeftLoadsTheLeftFootAndPressesItDown) {
  Stabilizer st;
  st.init(paperConfig());
  StabilizerInput in = restingDsp({0.0, 0.0}, 0.0);
  in.measured.com_pos_world.y() += 0.01;
  StabilizerOutput out;
  StabilizerTelemetry tel;
  st.update(in, out, tel);
  EXPECT_GT(tel.zmp_control_world.y(), in.measured.com_pos_world.y());
  EXPECT_GT(tel.feet[L].force_ref_world.z(), tel.feet[R].force_ref_world.z());
  for (int k = 0; k < 20; ++k) st.update(in, out, tel);
  EXPECT_LT(out.offset_sole[L](SoleRow::kPosZ), 0.0) << "left foot presses into its sole";
  EXPECT_GT(out.offset_sole[R](SoleRow::kPosZ), 0.0) << "right foot unloads";
}

TEST(Stabilizer, SingleSupportPutsEverythingOnTheSupportFoot) {
  Stabilizer st;
  st.init(paperConfig());
  StabilizerInput in = restingDsp({0.0, 0.0}, 0.0);
  in.phase = StancePhase::RightSupport;
  in.desired.com_pos_world = in.feet[R].center_world;
  in.desired.zmp_pos_world = in.feet[R].center_world;
  in.measured = in.desired;
  StabilizerOutput out;
  StabilizerTelemetry tel;
  st.update(in, out, tel);
  EXPECT_EQ(tel.feet[R].contact, SoleContactPhase::SingleSupport);
  EXPECT_EQ(tel.feet[L].contact, SoleContactPhase::Swing);
  EXPECT_NEAR(tel.feet[R].force_ref_world.z(), kMass * kG, 1e-9);
  EXPECT_NEAR(tel.feet[L].force_ref_world.z(), 0.0, 1e-12);
  // The swing foot is not force-controlled: a force error on it changes nothing.
  in.mu_measured_sole[L](SoleRow::kForceZ) = 300.0;
  for (int k = 0; k < 20; ++k) st.update(in, out, tel);
  EXPECT_LT(out.offset_sole[L].norm(), 1e-12);
}

TEST(Stabilizer, ResultsDoNotDependOnWhereTheStanceIs) {
  Stabilizer near_origin, far_away;
  near_origin.init(paperConfig());
  far_away.init(paperConfig());
  const Eigen::Vector2d far(100.0, -70.0);
  StabilizerInput a = restingDsp({0.0, 0.0}, 0.3);
  StabilizerInput b = restingDsp(far, 0.3);
  for (StabilizerInput* in : {&a, &b}) {
    in->measured.com_pos_world += Eigen::Vector2d(0.012, -0.02);
    in->measured.zmp_pos_world += Eigen::Vector2d(-0.01, 0.004);
    in->mu_measured_sole[L](SoleRow::kCopX) = 0.01;
  }
  b.com_pos_world.head<2>() = b.measured.com_pos_world;
  a.com_pos_world.head<2>() = a.measured.com_pos_world;
  StabilizerOutput oa, ob;
  StabilizerTelemetry ta, tb;
  for (int k = 0; k < 100; ++k) {
    near_origin.update(a, oa, ta);
    far_away.update(b, ob, tb);
  }
  EXPECT_LT((ta.zmp_control_world + far - tb.zmp_control_world).norm(), 1e-9);
  for (size_t i : {L, R}) {
    EXPECT_LT((ta.feet[i].force_ref_world - tb.feet[i].force_ref_world).norm(), 1e-7);
    EXPECT_LT((oa.offset_sole[i] - ob.offset_sole[i]).norm(), 1e-9);
  }
}

// Double support on two linear vertical springs: the sum of the true forces is the weight
// whatever the offsets (the COM is at rest), the split depends on the difference of the z
// offsets, F_L - F_R = 2 d0 - k_z (p_L - p_R); each sensor reads 2 N too much, so the
// measured sum is 4 N above the reference sum. Returns the differential and common-mode
// F_z errors and z offsets per tick.
struct DspVerticalRun {
  std::vector<double> diff_error, common_offset;
};
DspVerticalRun runDspWithBiasedSum(SoleCommonModeZ mode, double tau_s, double start_common_m) {
  StabilizerConfig c = paperConfig();
  c.admittance.dsp_common_mode_z = mode;
  c.admittance.common_mode_z_time_constant_s = tau_s;
  c.admittance.controlled_rows = {{false, false, true, false, false, false}};
  Stabilizer st;
  st.init(c);
  const double k_z = -st.admittance(Side::Left).nominalStiffness()(SoleRow::kForceZ, SoleRow::kPosZ);
  SoleOffset6d start = SoleOffset6d::Zero();
  start[SoleRow::kPosZ] = start_common_m;
  st.admittance(Side::Left).setOffset(start);
  st.admittance(Side::Right).setOffset(start);
  StabilizerInput in = restingDsp({0.4, 0.1}, 0.3);
  const double weight = kMass * kG, d0 = 15.0, bias = 2.0;
  DspVerticalRun run;
  StabilizerOutput out;
  StabilizerTelemetry tel;
  for (int k = 0; k < 600; ++k) {  // 3 s
    const double pl = st.admittance(Side::Left).offset()[SoleRow::kPosZ];
    const double pr = st.admittance(Side::Right).offset()[SoleRow::kPosZ];
    const double half_diff = d0 - 0.5 * k_z * (pl - pr);
    in.mu_measured_sole[L](SoleRow::kForceZ) = 0.5 * weight + half_diff + bias;
    in.mu_measured_sole[R](SoleRow::kForceZ) = 0.5 * weight - half_diff + bias;
    st.update(in, out, tel);
    EXPECT_TRUE(out.ok);
    const double el = tel.feet[L].mu_ref_sole(SoleRow::kForceZ) - in.mu_measured_sole[L](SoleRow::kForceZ);
    const double er = tel.feet[R].mu_ref_sole(SoleRow::kForceZ) - in.mu_measured_sole[R](SoleRow::kForceZ);
    run.diff_error.push_back(0.5 * (el - er));
    run.common_offset.push_back(0.5 * (out.offset_sole[L](SoleRow::kPosZ) + out.offset_sole[R](SoleRow::kPosZ)));
  }
  return run;
}

TEST(Stabilizer, DoubleSupportCommonModeZDecaysWhileTheDifferenceIsControlled) {
  // A bias on the measured vertical sum is not something the foot offsets can correct:
  // integrated per foot it would walk both z offsets away at a k_z^-1 2 N = 0.3 mm/s.
  // With the common mode left out, the mean z offset decays as exp(-t / tau) from where
  // it started, and the differential error still decays by 1 - a dt per tick.
  const double tau = 0.2, start = 0.002, dt = 0.005, a_dt = 50.0 * dt;
  const DspVerticalRun run = runDspWithBiasedSum(SoleCommonModeZ::Differential, tau, start);
  for (size_t k = 0; k < run.common_offset.size(); ++k) {
    const double expected = start * std::exp(-static_cast<double>(k + 1) * dt / tau);
    EXPECT_NEAR(run.common_offset[k], expected, 1e-9) << "tick " << k;
  }
  for (size_t k = 1; k < 10; ++k)
    EXPECT_NEAR(run.diff_error[k] / run.diff_error[k - 1], 1.0 - a_dt, 1e-9) << "tick " << k;
  EXPECT_LT(std::abs(run.diff_error.back()), 1e-9);

  // Leak: the per-foot law integrates the common-mode error e_c = -2 N at the rate
  // r = -a e_c / k_z, the leak pulls p_c back: p_c -> dt r / (1 - exp(-dt / tau)), about
  // a tau 2 N / k_z = 0.06 mm, from any start. The difference is corrected as before.
  const double k_z = 0.32e6 * 0.224 * 0.13 / 0.03;
  const double r = 50.0 * 2.0 / k_z;
  const double bound = dt * r / (1.0 - std::exp(-dt / tau));
  const DspVerticalRun leak = runDspWithBiasedSum(SoleCommonModeZ::Leak, tau, start);
  EXPECT_NEAR(leak.common_offset.back(), bound, 1e-3 * bound);
  for (size_t k = 1; k < 10; ++k)
    EXPECT_NEAR(leak.diff_error[k] / leak.diff_error[k - 1], 1.0 - a_dt, 1e-9) << "tick " << k;
  const DspVerticalRun leak0 = runDspWithBiasedSum(SoleCommonModeZ::Leak, tau, 0.0);
  for (double p : leak0.common_offset) EXPECT_LE(p, bound * (1.0 + 1e-9));

  // The paper's per-foot law: the common mode integrates the bias without end.
  const DspVerticalRun paper = runDspWithBiasedSum(SoleCommonModeZ::PerFoot, tau, start);
  EXPECT_GT(std::abs(paper.common_offset.back() - start), 0.5e-3);
}

TEST(Stabilizer, InvalidCopHoldsThatFootsRotations) {
  // The estimator's cop_valid reaches the admittance: a foot whose CoP is not measured
  // keeps its rotational offsets; the other foot is controlled as usual.
  StabilizerConfig c = paperConfig();
  c.admittance.hold_unmeasured_cop = true;
  Stabilizer st;
  st.init(c);
  StabilizerInput in = restingDsp({0.0, 0.0}, 0.0);
  for (size_t i : {L, R}) in.mu_measured_sole[i](SoleRow::kCopX) = -0.03;  // CoP ref: 0
  in.cop_valid[L] = false;
  StabilizerOutput out;
  StabilizerTelemetry tel;
  for (int k = 0; k < 10; ++k) st.update(in, out, tel);
  EXPECT_TRUE(tel.feet[L].cop_rows_held);
  EXPECT_FALSE(tel.feet[R].cop_rows_held);
  EXPECT_EQ(out.offset_sole[L].tail<3>(), Eigen::Vector3d::Zero());
  EXPECT_GT(out.offset_sole[R](SoleRow::kRotY), 0.0);  // CoP behind: toes down
}

TEST(Stabilizer, NonFiniteMeasurementGivesFiniteFlaggedOutput) {
  Stabilizer st;
  st.init(paperConfig());
  StabilizerInput in = restingDsp({0.0, 0.0}, 0.0);
  StabilizerOutput out;
  StabilizerTelemetry tel;
  st.update(in, out, tel);
  in.measured.com_pos_world.x() = std::nan("");
  in.mu_measured_sole[R](SoleRow::kForceZ) = std::numeric_limits<double>::infinity();
  st.update(in, out, tel);
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(tel.zmp_control_world.allFinite());
  for (size_t i : {L, R}) {
    EXPECT_TRUE(out.offset_sole[i].allFinite());
    EXPECT_TRUE(tel.feet[i].force_ref_world.allFinite());
  }
}

}  // namespace
}  // namespace softwalk
