// The simulated robot of a scenario as a run backend (target softwalk_run_sim, MuJoCo):
//   mujoco  the controller talks to the MuJoCo HAL directly;
//   can     the SocketCAN HAL over socketpairs to emulated servos in front of the simulator
//           (hal/can/PROTOCOL.md), with an optional scheduled fault;
//   lcm     the LCM HAL to the simulator as its bridge process, one memq instance pumped in
//           lockstep (hal/lcm/README.md).
// The same robot, world, soles and noise for a scenario and seed in every case, so that
// each path runs what the others validated.
#pragma once

#include "softwalk/run/backend.hpp"
#include "softwalk/run/episode.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/sim/scenario.hpp"

#include <memory>
#include <string>

namespace softwalk::sim {
class ServoEmulator;
}

namespace softwalk::run {

/// A backend whose robot is simulated: its truth, its world, and the MuJoCo HAL underneath.
class SimBackend : public Backend {
 public:
  const hal::GroundTruthSource* groundTruth() const override { return &simulator(); }
  /// The simulator underneath every simulated backend (renderer, tests).
  virtual hal::MujocoHal& simulator() = 0;
  virtual const hal::MujocoHal& simulator() const = 0;
  /// The servo emulator (kind can), else nullptr.
  virtual const sim::ServoEmulator* emulator() const { return nullptr; }
};

/// The backend `kind` ("mujoco", "can", "lcm") for `scenario` and `seed` (terrain, noise and
/// emulated link noise); `fault` (can only, may be null) is the one fault its emulator
/// injects. `model` is the controller's model (the servos' reflected settings). Not yet
/// brought up (ControlLoop::bringUp does that).
std::unique_ptr<SimBackend> makeSimBackend(const std::string& kind, const sim::SimScenario& scenario,
                                           uint64_t seed, const KinematicModel& model,
                                           const sim::CanFaultConfig* fault = nullptr);

/// The verdict of a fault episode (kind can): detected (the expected event, after the
/// injection), reported, and ended in the documented safe state, with no non-finite value.
/// Writes the fault_* keys, detected, expected_*, non_finite, fell_t_s and passed.
bool judgeFaultEpisode(const ControlLoop& loop, const SimBackend& backend, const sim::CanFaultConfig& fault,
                       const EpisodeResult& result, JsonSummary& summary);

/// --bridge URL: the simulator as the hardware of an LCM bridge process, for a host that
/// runs the controller elsewhere (softwalk-robot with hal.kind lcm). Like hardware, the
/// simulated robot runs on its own clock: one physics period per control period of wall
/// time, with the newest command, or the last one again when none came (the servos keep
/// their setpoint); after a stall of this process it catches up, at most 10 periods at
/// once. Ends when the host deactivates after having been active, or after 30 s of wall
/// time without a command. Writes the bridge's summary; returns the exit code.
struct BridgeOptions {
  std::string url;
  uint64_t seed = 0;
  int watchdog_periods = 10;
  bool quiet = false;
  std::string summary_path;  ///< empty: none
  std::string program = "softwalk-sim";  ///< prefix of its messages
};
int runSimulatorBridge(const sim::SimScenario& scenario, const BridgeOptions& options);

}  // namespace softwalk::run
