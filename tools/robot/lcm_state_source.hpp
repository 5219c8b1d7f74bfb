// The LCM HAL as the StateTrigger's source: softwalk-robot's `pacing.mode: state_triggered`
// waits on the bridge's states through it (realtime.hpp, StateTrigger).
#pragma once

#include "realtime.hpp"

#include "softwalk/hal/lcm_hal.hpp"

namespace softwalk::robot {

class LcmStateSource final : public StateSource {
 public:
  explicit LcmStateSource(hal::LcmHal& lcm_hal) : hal_(lcm_hal) {}
  Wait waitForState(int64_t timeout_ns) override {
    switch (hal_.waitForState(timeout_ns)) {
      case hal::LcmHal::StateWait::Arrived: return Wait::Arrived;
      case hal::LcmHal::StateWait::Timeout: return Wait::Timeout;
      case hal::LcmHal::StateWait::Error: break;
    }
    return Wait::Error;
  }

 private:
  hal::LcmHal& hal_;
};

}  // namespace softwalk::robot
