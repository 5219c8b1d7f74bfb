// Uses an installed softwalk the way an outside project would: loads a robot description
// (softwalk::config, yaml-cpp underneath), builds the kinematic model from its URDF
// (softwalk::core, urdfdom underneath) and its workspace, and prints the robot's mass.
// It also loads the installed HRP-4 CAN bus map and passes a frame over a socketpair
// (softwalk::hal_can). With the sim component it also builds the MuJoCo world from the
// same description.
//
// Usage: softwalk_consumer [ROBOT_YAML]   (default: the installed HRP-4 description)
#include <softwalk/config.hpp>
#include <softwalk/hal/can/bus_map.hpp>
#include <softwalk/hal/can/frame_link.hpp>
#include <softwalk/kinematics.hpp>
#include <softwalk/robot_description.hpp>

#ifdef SOFTWALK_CONSUMER_SIM
#include <softwalk/sim/world.hpp>
// Installed flat headers of the telemetry and renderer libraries, and the lcm-gen types.
#include "renderer.hpp"
#include "softwalk/telemetry/telemetry_log.hpp"
#endif

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

int main(int argc, char** argv) {
  const std::string robot_yaml =
      argc > 1 ? argv[1] : std::string(SOFTWALK_INSTALLED_CONFIG_DIR) + "/robots/hrp4/robot.yaml";
  try {
    const softwalk::RobotDescription desc = softwalk::loadRobotDescription(robot_yaml);
    const softwalk::KinematicModel model =
        softwalk::KinematicModel::fromUrdfFile(desc.urdf_path, desc.base_link);
    softwalk::KinematicData data(model);
    (void)data;
    std::printf("robot %s urdf %s joints %d mass_kg %.4f\n", desc.name.c_str(),
                desc.urdf_path.c_str(), model.numJoints(), model.totalMass());
    const softwalk::hal::can::BusMap map = softwalk::hal::can::loadBusMap(
        std::string(SOFTWALK_INSTALLED_CONFIG_DIR) + "/robots/hrp4/can_bus.yaml");
    softwalk::hal::can::FrameLink a, b;
    std::string error;
    softwalk::hal::can::CanFrame frame, got;
    frame.id = 0x103;
    frame.dlc = 8;
    uint32_t error_classes = 0;
    if (!softwalk::hal::can::makeFramePair(a, b, "consumer", error) ||
        a.send(frame) != softwalk::hal::can::IoResult::Frame ||
        b.receive(got, error_classes) != softwalk::hal::can::IoResult::Frame || got.id != 0x103) {
      std::fprintf(stderr, "softwalk_consumer: CAN frame link failed %s\n", error.c_str());
      return 1;
    }
    std::printf("can buses %zu joints %zu\n", map.buses.size(), map.joints.size());
#ifdef SOFTWALK_CONSUMER_SIM
    const softwalk::sim::WorldModel world =
        softwalk::sim::buildWorld(desc, softwalk::sim::WorldOptions{});
    std::printf("world mass_kg %.4f mjcf_bytes %zu\n", world.total_mass_kg, world.mjcf.size());
    if (!(std::fabs(world.total_mass_kg - model.totalMass()) < 1e-9)) {
      std::fprintf(stderr, "world and kinematic model disagree on the mass\n");
      return 1;
    }
#endif
  } catch (const std::exception& e) {
    std::fprintf(stderr, "softwalk_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
