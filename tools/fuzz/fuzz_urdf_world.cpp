// libFuzzer target over the path a robot's URDF takes into the simulator: the kinematic
// model the controller builds (KinematicModel::fromRobot), the HAL description from it,
// then MujocoHal: the world built from the URDF (MJCF, soles, terrain), MuJoCo's compile,
// finishLoadedModel's checks, the initial state on the ground, activation, one step.
//
// Input layout: byte 0 picks the world (bit 0: rigid foot boxes instead of soft pads, which
// compile faster; bit 1: a plank on flat ground), the rest is the URDF text, used in place
// of HRP-4's with HRP-4's robot description (frames, legs, half-sitting, sole, servos):
// paper_flat's scenario, so a mutated HRP-4 URDF goes the whole way.
// Oracle: the model builder throws std::runtime_error or std::invalid_argument (what
// softwalk-sim reports and exits on), or returns; the HAL never throws, it returns a status.
// Any other exception, a crash, a sanitizer report or a leak is a bug.
#include "fuzz_support.hpp"

#include "softwalk/controller.hpp"
#include "softwalk/kinematics.hpp"
#include "softwalk/run/backend.hpp"
#include "softwalk/sim/mujoco_scenario.hpp"
#include "softwalk/sim/scenario.hpp"

#include <memory>
#include <stdexcept>
#include <string>

namespace {

using softwalk::fuzz::oracleFailed;
constexpr const char* kTarget = "fuzz_urdf_world";

const softwalk::sim::SimScenario& scenario() {
  static const softwalk::sim::SimScenario s =
      softwalk::sim::loadSimScenario((softwalk::fuzz::configDir() / "scenarios" / "paper_flat.yaml").string());
  return s;
}

template <class F>
void halCall(const char* what, F&& call) {
  try {
    call();
  } catch (const std::exception& e) {
    oracleFailed(kTarget, what, e.what());
  } catch (...) {
    oracleFailed(kTarget, what, "a non-standard exception");
  }
}

void run(const uint8_t* data, size_t size) {
  using namespace softwalk;
  const std::string urdf_path = (fuzz::scratchDir("urdf") / "robot.urdf").string();
  fuzz::writeFile(urdf_path, data + 1, size - 1);
  RobotDescription robot = scenario().robot;
  robot.urdf_path = urdf_path;

  // The controller's side: what softwalk-sim builds first and reports as "cannot load".
  std::unique_ptr<KinematicModel> built;
  Eigen::VectorXd q0;
  try {
    built = std::make_unique<KinematicModel>(KinematicModel::fromRobot(robot));
    q0 = halfSittingPosture(*built, robot);
  } catch (const std::runtime_error& e) {
    fuzz::note(kTarget, e.what());
    return;
  } catch (const std::invalid_argument& e) {
    fuzz::note(kTarget, e.what());
    return;
  } catch (const std::exception& e) {
    oracleFailed(kTarget, "the model builder threw neither runtime_error nor invalid_argument", e.what());
  }
  const KinematicModel& model = *built;
  const hal::HalDescription desc = run::halDescription(model, scenario());

  hal::MujocoHalOptions options = hal::mujocoHalOptions(scenario(), 1);
  options.robot = robot;
  if (data[0] & 1) options.world.sole = sim::SoleKind::RigidFootBox;
  if (data[0] & 2) options.world.terrain = sim::TerrainKind::Plank;

  halCall("MujocoHal threw", [&] {
    hal::MujocoHal sim(options);
    if (sim.init(desc) != hal::HalStatus::Ok || sim.configure() != hal::HalStatus::Ok) {
      fuzz::note(kTarget, sim.lastError());
      return;
    }
    const Eigen::Isometry3d base = run::baseOnGround(model, robot, q0);
    if (sim.setInitialStateOnGround(base, q0) != hal::HalStatus::Ok) return;
    if (sim.activate() != hal::HalStatus::Ok) return;
    hal::RobotState state;
    state.resize(static_cast<int>(desc.joint_names.size()), static_cast<int>(desc.ft_sensor_frames.size()));
    if (sim.read(state) != hal::HalStatus::Ok) return;
    hal::JointCommand hold, applied;
    hold.resize(static_cast<int>(desc.joint_names.size()));
    applied.resize(static_cast<int>(desc.joint_names.size()));
    hold.mode = hal::ServoMode::Position;
    hold.position = state.joint_position;
    if (sim.write(hold, applied) != hal::HalStatus::Ok) return;
    (void)sim.read(state);
    (void)sim.deactivate();
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  run(data, size);
  return 0;
}
