#include "softwalk/force_distribution.hpp"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace softwalk;

// A DSP stance 100 m from the origin with the control ZMP wandering around and beyond the
// reduced hull, so every branch of the projection runs.
void BM_ForceDistribution(benchmark::State& st) {
  ForceDistributor distributor(ForceDistributionConfig::fromSole(SoleGeometry{}, 0.005));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  std::vector<DistributionInput> inputs(256);
  for (auto& in : inputs) {
    in.phase = StancePhase::DoubleSupport;
    in.feet[index(Side::Left)] = {Eigen::Vector2d(100.02, 50.09), 0.1};
    in.feet[index(Side::Right)] = {Eigen::Vector2d(99.98, 49.91), -0.05};
    in.zmp_control_world = Eigen::Vector2d(100.0 + u(rng), 50.0 + u(rng));
    in.com_pos_world = Eigen::Vector3d(100.0 + 0.1 * u(rng), 50.0 + 0.1 * u(rng), 0.78);
    in.omega_sq = 9.81 / 0.78;
    in.mass_kg = 38.1;
  }
  size_t k = 0;
  for (auto _ : st) {
    DistributionOutput out = distributor.distribute(inputs[k++ & 255]);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_ForceDistribution);

}  // namespace
