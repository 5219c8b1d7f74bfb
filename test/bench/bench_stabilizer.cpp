// The paper's three layers, one at a time and chained, on an HRP-4-sized problem 100 m from
// the origin, with inputs that change every iteration so no branch is predicted for free.
#include "softwalk/stabilizer.hpp"
#include "softwalk/zmp_lag_estimator.hpp"

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace {

using namespace softwalk;

constexpr double kMass = 38.13;

StabilizerConfig benchConfig() {
  StabilizerConfig c;
  c.mass_kg = kMass;
  c.admittance.nominal_force_z_N = 0.5 * kMass * 9.81;
  c.distribution.sole_margin_m = 0.005;
  return c;
}

std::vector<StabilizerInput> benchInputs() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<StabilizerInput> inputs(256);
  const Eigen::Vector2d origin(100.0, -40.0);
  for (size_t k = 0; k < inputs.size(); ++k) {
    StabilizerInput& in = inputs[k];
    in.phase = (k % 3 == 0) ? StancePhase::LeftSupport : StancePhase::DoubleSupport;
    in.feet[0] = {origin + Eigen::Vector2d(0.02, 0.09), 0.05};
    in.feet[1] = {origin + Eigen::Vector2d(-0.02, -0.09), -0.02};
    in.desired.com_pos_world = origin + 0.03 * Eigen::Vector2d(u(rng), u(rng));
    in.desired.com_vel_world = 0.05 * Eigen::Vector2d(u(rng), u(rng));
    in.desired.zmp_pos_world = origin + 0.05 * Eigen::Vector2d(u(rng), u(rng));
    in.measured.com_pos_world = in.desired.com_pos_world + 0.01 * Eigen::Vector2d(u(rng), u(rng));
    in.measured.com_vel_world = in.desired.com_vel_world + 0.02 * Eigen::Vector2d(u(rng), u(rng));
    in.measured.zmp_pos_world = in.desired.zmp_pos_world + 0.01 * Eigen::Vector2d(u(rng), u(rng));
    in.com_pos_world << in.measured.com_pos_world, 0.78;
    for (auto& mu : in.mu_measured_sole) {
      mu << 2.0 * u(rng), 2.0 * u(rng), 187.0 + 30.0 * u(rng), 0.02 * u(rng), 0.02 * u(rng), 0.1 * u(rng);
    }
  }
  return inputs;
}

void BM_ZmpComTracking(benchmark::State& st) {
  ZmpComTracker tracker;
  tracker.init(benchConfig().zmp_com);
  const auto inputs = benchInputs();
  size_t k = 0;
  for (auto _ : st) {
    const StabilizerInput& in = inputs[k++ & 255];
    ZmpComResult r = tracker.update(in.desired, in.measured);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ZmpComTracking);

// The controller's per-tick cost of the online lag estimate: both axes (issue 15 allows
// 2 us for estimate and adaptation together).
void BM_ZmpLagEstimatorBothAxes(benchmark::State& st) {
  std::array<ZmpLagEstimator, 2> lag;
  for (auto& l : lag) l.configure(ZmpLagEstimatorConfig{});
  const auto inputs = benchInputs();
  size_t k = 0;
  for (auto _ : st) {
    const StabilizerInput& in = inputs[k++ & 255];
    for (int axis = 0; axis < 2; ++axis) {
      const ZmpLagSample sample = lag[static_cast<size_t>(axis)].update(
          in.measured.zmp_pos_world[axis], in.desired.zmp_pos_world[axis], (k & 63) != 0);
      benchmark::DoNotOptimize(sample);
    }
    benchmark::DoNotOptimize(lag[0].lag_s());
  }
}
BENCHMARK(BM_ZmpLagEstimatorBothAxes);

// The estimate and the adaptation together, as the tick runs them with
// zmp_lag_adaptation on: per axis the estimator's update, the law, and the tracker's
// closed-form gains for the new T_p (bumpless).
void BM_ZmpLagAdaptationBothAxes(benchmark::State& st) {
  std::array<ZmpLagEstimator, 2> lag;
  for (auto& l : lag) l.configure(ZmpLagEstimatorConfig{});
  ZmpComTracker tracker;
  tracker.init(benchConfig().zmp_com);
  ZmpLagAdaptationConfig adaptation;
  adaptation.enabled = true;
  const auto inputs = benchInputs();
  size_t k = 0;
  for (auto _ : st) {
    const StabilizerInput& in = inputs[k++ & 255];
    for (int axis = 0; axis < 2; ++axis) {
      ZmpLagEstimator& l = lag[static_cast<size_t>(axis)];
      l.update(in.measured.zmp_pos_world[axis], in.desired.zmp_pos_world[axis], (k & 63) != 0);
      const double design = adaptZmpLag(adaptation, axis, tracker.zmpLag(axis), l.lag_s(), l.confident(), 0.005);
      if (design != tracker.zmpLag(axis)) tracker.setZmpLag(axis, design);
    }
    benchmark::DoNotOptimize(tracker.gains(0));
  }
}
BENCHMARK(BM_ZmpLagAdaptationBothAxes);

void BM_SoleAdmittance(benchmark::State& st) {
  SoleAdmittance admittance;
  admittance.init(benchConfig().admittance);
  const auto inputs = benchInputs();
  SoleWrench6d ref;
  ref << 0.0, 0.0, 187.0, 0.0, 0.0, 0.0;
  size_t k = 0;
  for (auto _ : st) {
    SoleAdmittanceOutput o =
        admittance.update(SoleContactPhase::DoubleSupport, ref, inputs[k++ & 255].mu_measured_sole[0]);
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_SoleAdmittance);

void BM_StabilizerChain(benchmark::State& st) {
  Stabilizer stabilizer;
  stabilizer.init(benchConfig());
  const auto inputs = benchInputs();
  StabilizerOutput out;
  StabilizerTelemetry tel;
  size_t k = 0;
  for (auto _ : st) {
    stabilizer.update(inputs[k++ & 255], out, tel);
    benchmark::DoNotOptimize(out);
    benchmark::DoNotOptimize(tel);
  }
}
BENCHMARK(BM_StabilizerChain);

}  // namespace
