// Edits of a parsed URDF that the controller's kinematic model and the simulated robot
// both apply (RobotDescription::link_com_offset_m), so that they stay one robot.
#pragma once

#include "softwalk/robot_description.hpp"

#include <urdf_model/model.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace softwalk {

/// Adds each offset to its link's centre of mass (the <inertial> origin, in the link
/// frame). Throws std::invalid_argument naming `what` and the link when a link does not
/// exist or has no <inertial>.
void applyLinkComOffsets(urdf::ModelInterface& model,
                         const std::vector<std::pair<std::string, std::array<double, 3>>>& offsets,
                         const std::string& what);

/// Adds each frame as a massless link (no inertial, visual or collision) on a fixed joint
/// "<name>_fixed" to its link, at its offset. Throws std::invalid_argument naming `what`
/// when the link does not exist or the frame's link or joint name is already taken.
void addFixedFrames(urdf::ModelInterface& model, const std::vector<FixedFrame>& frames,
                    const std::string& what);

}  // namespace softwalk
