// HRP-4's description and kinematic model, loaded once per test binary, and the text of a
// file (to derive variants of the URDF).
#pragma once

#include "softwalk/config.hpp"
#include "softwalk/kinematics.hpp"

#include <fstream>
#include <sstream>
#include <string>

namespace softwalk::test {

struct Hrp4 {
  RobotDescription robot = loadRobotDescription(SOFTWALK_CONFIG_DIR "/robots/hrp4/robot.yaml");
  KinematicModel model = KinematicModel::fromUrdfFile(robot.urdf_path, robot.base_link);
};

inline const Hrp4& hrp4() {
  static const Hrp4 robot;
  return robot;
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace softwalk::test
