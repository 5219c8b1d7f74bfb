// What the CAN HAL costs the control tick on HRP-4 (30 joints, 4 buses, 3 sensor nodes):
// write() (encode 30 commands + 4 SYNC, send) and read() (drain and decode ~70 frames)
// over socketpairs; the emulated servos and the physics run outside the timed region.
#include "servo_emulator.hpp"
#include "softwalk/config.hpp"
#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/hal/mujoco_scenario.hpp"

#include <benchmark/benchmark.h>

#include <stdexcept>

namespace {

using namespace softwalk;

void BM_CanHalReadWrite(benchmark::State& bench) {
  const Scenario scenario = loadScenario(SOFTWALK_CONFIG_DIR "/scenarios/standing.yaml");
  const KinematicModel model = KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link);
  hal::MujocoHal sim(hal::mujocoHalOptions(scenario, 0));
  const hal::HalDescription desc = hal::halDescription(model, scenario);
  if (sim.init(desc) != hal::HalStatus::Ok || sim.configure() != hal::HalStatus::Ok ||
      sim.activate() != hal::HalStatus::Ok)
    throw std::runtime_error(sim.lastError());
  const hal::can::BusMap map = hal::can::loadBusMap(scenario.can.bus_map_path);
  sim::ServoEmulatorOptions eo;
  eo.map = map;
  eo.robot = scenario.robot;
  sim::ServoEmulator emulator(sim, eo);
  std::vector<hal::can::FrameLink> host(map.buses.size()), device(map.buses.size());
  std::string error;
  for (size_t b = 0; b < map.buses.size(); ++b) hal::can::makeFramePair(host[b], device[b], "bus", error);
  if (!emulator.start(desc, std::move(device), error)) throw std::runtime_error(error);
  hal::can::CanHalOptions co;
  co.map = map;
  co.servos = hal::can::servoSettings(model, scenario.robot);
  co.clock = &sim.clock();
  co.wait_hook = [&emulator] { emulator.service(); };
  hal::can::CanHal can(co);
  can.useLinks(std::move(host));
  if (can.init(desc) != hal::HalStatus::Ok || can.configure() != hal::HalStatus::Ok ||
      can.activate() != hal::HalStatus::Ok)
    throw std::runtime_error(can.lastError());
  hal::RobotState state;
  state.resize(model.numJoints(), 2);
  hal::JointCommand command, applied;
  command.resize(model.numJoints());
  applied.resize(model.numJoints());
  can.read(state);
  command.position = state.joint_position;
  for (auto _ : bench) {
    can.write(command, applied);
    bench.PauseTiming();
    emulator.tick();
    bench.ResumeTiming();
    can.read(state);
    benchmark::DoNotOptimize(state.joint_position.data());
  }
  if (!state.joint_valid.all()) bench.SkipWithError("joints went stale during the benchmark");
}
BENCHMARK(BM_CanHalReadWrite)->Unit(benchmark::kMicrosecond);

}  // namespace
