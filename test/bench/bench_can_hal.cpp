// What the CAN HAL costs the control tick on HRP-4 (30 joints, 4 buses, 3 sensor nodes):
// write() (encode 30 commands + 4 SYNC, send) and read() (drain and decode ~70 frames)
// over socketpairs; the emulated servos and the physics run outside the timed region.
#include "sim_rig.hpp"

#include <benchmark/benchmark.h>

#include <stdexcept>

namespace {

using namespace softwalk;

void BM_CanHalReadWrite(benchmark::State& bench) {
  test::SimRig rig("scenarios/standing.yaml");
  if (!rig.start("can")) throw std::runtime_error(rig.error);
  hal::RobotHal& can = rig.backend->hal();  // the CAN HAL itself, without the filter
  hal::RobotState state = rig.loop.state();
  hal::JointCommand command = rig.loop.command();
  hal::JointCommand applied = rig.loop.applied();
  can.read(state);
  command.position = state.joint_position;
  for (auto _ : bench) {
    can.write(command, applied);
    bench.PauseTiming();
    rig.backend->afterWrite();  // the emulated servos and the physics
    bench.ResumeTiming();
    can.read(state);
    benchmark::DoNotOptimize(state.joint_position.data());
  }
  if (!state.joint_valid.all()) bench.SkipWithError("joints went stale during the benchmark");
}
BENCHMARK(BM_CanHalReadWrite)->Unit(benchmark::kMicrosecond);

}  // namespace
