// The three layers chained: signs through the whole chain, force equilibrium, telemetry
// that tells the truth, safe handling of bad input, invariance to the stance's position.
#include "softwalk/stabilizer.hpp"

#include <gtest/gtest.h>

#include <cmath>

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
