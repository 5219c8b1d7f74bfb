// Which feet support the robot. Shared by the walking pattern generator, the force
// distribution, the admittance layer, the estimator and the controller.
#pragma once

#include "softwalk/robot_description.hpp"

#include <cstdint>

namespace softwalk {

enum class StancePhase : std::uint8_t { DoubleSupport = 0, LeftSupport = 1, RightSupport = 2 };

inline const char* toString(StancePhase phase) {
  switch (phase) {
    case StancePhase::DoubleSupport: return "double_support";
    case StancePhase::LeftSupport: return "left_support";
    case StancePhase::RightSupport: return "right_support";
  }
  return "unknown";
}

/// The support phase with only `side` on the ground.
inline StancePhase singleSupport(Side side) {
  return side == Side::Left ? StancePhase::LeftSupport : StancePhase::RightSupport;
}

/// Whether `side` carries load in `phase`.
inline bool inContact(StancePhase phase, Side side) {
  return phase == StancePhase::DoubleSupport || phase == singleSupport(side);
}

}  // namespace softwalk
