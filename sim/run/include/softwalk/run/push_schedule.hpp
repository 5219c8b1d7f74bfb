// Pushes (scenario key disturbances.pushes): forces the simulator applies to the robot's
// bodies, triggered at a time or at a point of the walk, and what became of each. The
// controller never sees them: they act through mjData::xfrc_applied only.
#pragma once

#include "softwalk/controller.hpp"
#include "softwalk/run/summary.hpp"
#include "softwalk/sim/mujoco_hal.hpp"
#include "softwalk/sim/scenario.hpp"

#include <string>
#include <vector>

namespace softwalk::run {

class PushSchedule {
 public:
  /// Resolves each push's body in the simulator's model (every URDF link is a body of the
  /// same name; empty: the robot's torso frame) and its force, constant over whole control
  /// ticks: n = max(1, round(duration / period)) ticks of impulse / (n period). False with
  /// `error` naming the push and the body when a body does not exist.
  bool init(const sim::SimScenario& scenario, hal::MujocoHal& sim, std::string& error);

  /// Before each tick: starts the pushes whose trigger the last tick's reference (time,
  /// step, phase) has reached, ends those whose ticks are done, and writes the sum of the
  /// active forces to each body's xfrc_applied. `sim_time_s` is the simulator's time.
  void beforeTick(const ControllerTelemetry& last, double sim_time_s);

  /// After the episode: clears the forces.
  void clear();

  /// "push_count", "pushes_applied", "pushes_survived" and "pushes": one object per push
  /// (its trigger, body, impulse, the duration applied, when it started, whether the robot
  /// was still up at the end of the episode: a fall, whenever, means not survived; a fall
  /// after it adds fell_after_s, the time from the push's start to the fall).
  void summarize(bool fell, double fell_at_s, JsonSummary& summary) const;

  bool empty() const { return pushes_.empty(); }

 private:
  struct Push {
    sim::PushConfig config;
    int body = -1;
    std::string body_name;
    int ticks = 1;
    double force_world[3] = {0.0, 0.0, 0.0};
    double dsp_duration_s = 0.0;  ///< walk triggers in DSP: the phase's planned length
    double dsp_start_s = -1.0;    ///< when the DSP before its step was first seen
    bool started = false;
    double started_at_s = -1.0;
    int ticks_left = 0;
  };
  std::vector<Push> pushes_;
  hal::MujocoHal* sim_ = nullptr;
  double period_s_ = 0.005;
};

}  // namespace softwalk::run
