// Plant changes during an episode (scenario key plant.servo_changes): the simulated servos
// go softer at a given time, a lag change the controller has to notice on its own (issue
// 15). Like the pushes, they act on the simulator only.
#pragma once

#include "softwalk/run/summary.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/sim/scenario.hpp"

#include <string>
#include <vector>

namespace softwalk::run {

class PlantChangeSchedule {
 public:
  /// Takes the scenario's servo changes as factors on the simulated robot's initial servos
  /// (world_options.hpp, PlantOptions::ServoChange).
  void init(const sim::SimScenario& scenario, hal::MujocoHal& sim);

  /// Before each tick: applies every change whose time has come (the tick starting
  /// nearest at_s). One the simulator refuses (the scenario's ranges rule that out) is
  /// summarised as refused.
  void beforeTick(double sim_time_s);

  /// "servo_changes": one object per change (at_s, the scales, applied_at_s or null).
  void summarize(JsonSummary& summary) const;

  bool empty() const { return changes_.empty(); }

 private:
  struct Change {
    sim::PlantOptions::ServoChange config;
    double kp_factor = 1.0;  ///< on the simulated robot's initial kp
    double kd_factor = 1.0;
    double applied_at_s = -1.0;
    bool refused = false;
  };
  std::vector<Change> changes_;
  hal::MujocoHal* sim_ = nullptr;
  double period_s_ = 0.005;
};

}  // namespace softwalk::run
