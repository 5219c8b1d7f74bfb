// What the CAN HAL's counters say, for the summary and the log (PROTOCOL.md s8): shared by
// every backend that drives servos through softwalk::hal::can::CanHal.
#pragma once

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/run/summary.hpp"

#include <softwalk_lcm/can_status_t.hpp>

namespace softwalk::run {

/// The CAN HAL's counters as a telemetry message (fixed arrays, no allocation).
void fillCanStatus(const hal::can::CanHal& can, const hal::RobotState& state, int64_t tick, int64_t stamp_ns,
                   softwalk_lcm::can_status_t& m);

/// The summary's can_buses (per bus) and can_joint_totals (summed over the joints).
void summarizeCan(const hal::can::CanHal& can, JsonSummary& summary);

}  // namespace softwalk::run
