// What the CAN HAL writes into each servo at configure(), from the robot: the servo gains
// of the robot description (the ones the simulator's servos have too) and the URDF's
// limits, clipped to the protocol's ranges (PROTOCOL.md s3.7).
#pragma once

#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/robot_description.hpp"

#include <string>
#include <utility>
#include <vector>

namespace softwalk::hal::can {

/// One entry per joint of `model`, in its order (CanHalOptions::servos).
std::vector<std::pair<std::string, ServoSettings>> servoSettings(const KinematicModel& model,
                                                                 const RobotDescription& robot);

}  // namespace softwalk::hal::can
