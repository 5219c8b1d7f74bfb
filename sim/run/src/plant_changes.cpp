#include "softwalk/run/plant_changes.hpp"

namespace softwalk::run {

void PlantChangeSchedule::init(const sim::SimScenario& scenario, hal::MujocoHal& sim) {
  changes_.clear();
  sim_ = &sim;
  period_s_ = scenario.timing.control_period_s;
  const sim::PlantOptions& plant = scenario.world.plant;
  for (const auto& c : plant.servo_changes) {
    Change ch;
    ch.config = c;
    // The world was built with the initial scales: the factors are relative to those.
    ch.kp_factor = c.stiffness_scale / plant.servo_stiffness_scale;
    ch.kd_factor = plant.servo_damping_scale > 0.0 ? c.damping_scale / plant.servo_damping_scale : 0.0;
    changes_.push_back(ch);
  }
}

void PlantChangeSchedule::beforeTick(double sim_time_s) {
  for (Change& c : changes_) {
    if (c.applied_at_s >= 0.0 || c.refused || sim_time_s < c.config.at_s - 0.5 * period_s_) continue;
    if (sim_->scaleServoGains(c.kp_factor, c.kd_factor))
      c.applied_at_s = sim_time_s;
    else
      c.refused = true;
  }
}

void PlantChangeSchedule::summarize(JsonSummary& summary) const {
  if (changes_.empty()) return;
  std::string json = "[";
  for (size_t i = 0; i < changes_.size(); ++i) {
    const Change& c = changes_[i];
    json += std::string(i ? ", " : "") + "{\"at_s\": " + jsonNumber(c.config.at_s) +
            ", \"stiffness_scale\": " + jsonNumber(c.config.stiffness_scale) +
            ", \"damping_scale\": " + jsonNumber(c.config.damping_scale) +
            ", \"applied_at_s\": " + (c.applied_at_s >= 0.0 ? jsonNumber(c.applied_at_s) : "null") +
            (c.refused ? ", \"refused\": true}" : "}");
  }
  summary.setJson("servo_changes", json + "]");
}

}  // namespace softwalk::run
