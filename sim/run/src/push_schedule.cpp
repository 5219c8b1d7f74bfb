#include "softwalk/run/push_schedule.hpp"

#include <cmath>

namespace softwalk::run {

namespace {

const char* triggerName(sim::PushTrigger t) {
  switch (t) {
    case sim::PushTrigger::Time: return "time";
    case sim::PushTrigger::SingleSupport: return "ssp";
    case sim::PushTrigger::DoubleSupport: return "dsp";
  }
  return "unknown";
}

}  // namespace

bool PushSchedule::init(const sim::SimScenario& scenario, hal::MujocoHal& sim, std::string& error) {
  pushes_.clear();
  sim_ = &sim;
  period_s_ = scenario.timing.control_period_s;
  const WalkPlan& walk = scenario.controller.walk;
  for (size_t i = 0; i < scenario.pushes.size(); ++i) {
    Push p;
    p.config = scenario.pushes[i];
    p.body_name = p.config.body.empty() ? scenario.robot.torso_frame : p.config.body;
    p.body = mj_name2id(sim.model(), mjOBJ_BODY, p.body_name.c_str());
    if (p.body <= 0) {
      error = scenario.path + ": disturbances.pushes[" + std::to_string(i) + "].body: no link named \"" +
              p.body_name + "\" in the simulated robot";
      return false;
    }
    p.ticks = std::max(1, static_cast<int>(std::lround(p.config.duration_s / period_s_)));
    for (int a = 0; a < 3; ++a) p.force_world[a] = p.config.impulse_Ns[static_cast<size_t>(a)] / (p.ticks * period_s_);
    p.dsp_duration_s = walk.parameters.dsp_duration_s;
    const auto step = static_cast<size_t>(p.config.step);
    if (step < walk.footsteps.size() && walk.footsteps[step].dsp_duration_s)
      p.dsp_duration_s = *walk.footsteps[step].dsp_duration_s;
    pushes_.push_back(p);
  }
  return true;
}

void PushSchedule::beforeTick(const ControllerTelemetry& last, double sim_time_s) {
  if (pushes_.empty()) return;
  const WalkingReference& ref = last.reference;
  const bool walking = last.state == ControllerState::Walking;
  for (Push& p : pushes_) {
    if (p.started) {
      if (p.ticks_left > 0) --p.ticks_left;
      continue;
    }
    bool go = false;
    switch (p.config.trigger) {
      case sim::PushTrigger::Time:
        // Within half a period: the tick that starts nearest at_s.
        go = sim_time_s >= p.config.at_s - 0.5 * period_s_;
        break;
      case sim::PushTrigger::SingleSupport:
        go = walking && ref.step_index == p.config.step && ref.swinging && ref.swing_progress >= p.config.fraction;
        break;
      case sim::PushTrigger::DoubleSupport:
        if (walking && ref.step_index == p.config.step && !ref.swinging) {
          if (p.dsp_start_s < 0.0) p.dsp_start_s = ref.time_s;
          go = ref.time_s - p.dsp_start_s >= p.config.fraction * p.dsp_duration_s;
        }
        break;
    }
    if (!go) continue;
    p.started = true;
    p.started_at_s = sim_time_s;
    p.ticks_left = p.ticks;
  }
  // The forces of this tick: every push with ticks left (several may overlap).
  mjData* d = sim_->data();
  for (const Push& p : pushes_)
    for (int a = 0; a < 3; ++a) d->xfrc_applied[6 * p.body + a] = 0.0;
  for (const Push& p : pushes_)
    if (p.started && p.ticks_left > 0)
      for (int a = 0; a < 3; ++a) d->xfrc_applied[6 * p.body + a] += p.force_world[a];
}

void PushSchedule::clear() {
  if (!sim_) return;
  mjData* d = sim_->data();
  for (const Push& p : pushes_)
    for (int a = 0; a < 6; ++a) d->xfrc_applied[6 * p.body + a] = 0.0;
}

void PushSchedule::summarize(bool fell, double fell_at_s, JsonSummary& summary) const {
  if (pushes_.empty()) return;
  int applied = 0;
  int survived = 0;
  std::string json = "[";
  for (size_t i = 0; i < pushes_.size(); ++i) {
    const Push& p = pushes_[i];
    // Survived: applied, and the robot still up at the end (episodes stop at a fall, so a
    // push that started was applied to a standing robot).
    const bool up = p.started && !fell;
    applied += p.started ? 1 : 0;
    survived += up ? 1 : 0;
    const auto& J = p.config.impulse_Ns;
    json += std::string(i ? ", " : "") + "{\"index\": " + std::to_string(i) + ", \"trigger\": \"" +
            triggerName(p.config.trigger) + "\"";
    if (p.config.trigger == sim::PushTrigger::Time) {
      json += ", \"at_s\": " + jsonNumber(p.config.at_s);
    } else {
      json += ", \"step\": " + std::to_string(p.config.step) + ", \"fraction\": " + jsonNumber(p.config.fraction);
    }
    json += ", \"body\": " + jsonString(p.body_name) + ", \"impulse_Ns\": [" + jsonNumber(J[0]) + ", " + jsonNumber(J[1]) + ", " +
            jsonNumber(J[2]) + "], \"duration_s\": " + jsonNumber(p.ticks * period_s_) +
            ", \"applied\": " + (p.started ? "true" : "false") +
            ", \"started_at_s\": " + (p.started ? jsonNumber(p.started_at_s) : "null") +
            ", \"survived\": " + (up ? "true" : "false");
    if (p.started && fell && fell_at_s >= p.started_at_s)
      json += ", \"fell_after_s\": " + jsonNumber(fell_at_s - p.started_at_s);
    json += "}";
  }
  json += "]";
  summary.set("push_count", static_cast<long long>(pushes_.size()));
  summary.set("pushes_applied", static_cast<long long>(applied));
  summary.set("pushes_survived", static_cast<long long>(survived));
  summary.setJson("pushes", json);
}

}  // namespace softwalk::run
