// The CAN HAL against the emulated HRP-4 servos on the simulated robot: standing through
// the whole protocol stack, the servo watchdog's latched timeout hold (a fresh command
// stream does not resume it), and the e-stop that deactivate() broadcasts.
#include "servo_emulator.hpp"
#include "softwalk/sim/scenario.hpp"
#include "softwalk/hal/can/can_hal.hpp"
#include "softwalk/hal/can/servo_settings.hpp"
#include "softwalk/kinematics.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <tuple>

namespace softwalk::sim {
namespace {

namespace can = hal::can;

struct Stack {
  explicit Stack(const CanLinkNoiseConfig& noise = {}, uint64_t seed = 0) {
    scenario = loadSimScenario(SOFTWALK_CONFIG_DIR "/scenarios/standing.yaml");
    model = std::make_unique<KinematicModel>(
        KinematicModel::fromUrdfFile(scenario.robot.urdf_path, scenario.robot.base_link));
    hal::MujocoHalOptions mo;
    mo.robot = scenario.robot;
    mo.world.timestep_s = scenario.world.timestep_s;
    sim = std::make_unique<hal::MujocoHal>(mo);
    desc.joint_names = model->jointNames();
    desc.ft_sensor_frames = {scenario.robot.ft_sensor_frames.left, scenario.robot.ft_sensor_frames.right};
    desc.imu_frame = scenario.robot.imu_frame;
    desc.control_period_s = scenario.timing.control_period_s;
    EXPECT_EQ(sim->init(desc), hal::HalStatus::Ok) << sim->lastError();
    EXPECT_EQ(sim->configure(), hal::HalStatus::Ok) << sim->lastError();
    EXPECT_EQ(sim->activate(), hal::HalStatus::Ok) << sim->lastError();

    const can::BusMap map = can::loadBusMap(scenario.can.bus_map_path);
    ServoEmulatorOptions eo;
    eo.map = map;
    eo.robot = scenario.robot;
    eo.noise = noise;
    eo.seed = seed;
    emulator = std::make_unique<ServoEmulator>(*sim, eo);
    std::vector<can::FrameLink> host(map.buses.size()), device(map.buses.size());
    std::string error;
    for (size_t b = 0; b < map.buses.size(); ++b) EXPECT_TRUE(can::makeFramePair(host[b], device[b], "bus", error));
    EXPECT_TRUE(emulator->start(desc, std::move(device), error)) << error;

    can::CanHalOptions co;
    co.map = map;
    co.servos = can::servoSettings(*model, scenario.robot);
    co.clock = &sim->clock();
    ServoEmulator* emu = emulator.get();
    co.wait_hook = [emu] { emu->service(); };
    host_hal = std::make_unique<can::CanHal>(co);
    host_hal->useLinks(std::move(host));
    EXPECT_EQ(host_hal->init(desc), hal::HalStatus::Ok) << host_hal->lastError();
    EXPECT_EQ(host_hal->configure(), hal::HalStatus::Ok) << host_hal->lastError();
    EXPECT_EQ(host_hal->activate(), hal::HalStatus::Ok) << host_hal->lastError();
    state.resize(model->numJoints(), 2);
    command.resize(model->numJoints());
    applied.resize(model->numJoints());
    // Activation's answers: command the posture the servos hold.
    EXPECT_EQ(host_hal->read(state), hal::HalStatus::Ok) << host_hal->lastError();
    command.mode = hal::ServoMode::Position;
    command.position = state.joint_position;
  }
  /// The harness's order: the state was read; write, the servos and the physics run,
  /// read the answers.
  void tick(bool host_writes = true) {
    if (host_writes) {
      ASSERT_EQ(host_hal->write(command, applied), hal::HalStatus::Ok) << host_hal->lastError();
    }
    ASSERT_TRUE(emulator->tick()) << sim->lastError();
    ASSERT_EQ(host_hal->read(state), hal::HalStatus::Ok) << host_hal->lastError();
  }

  SimScenario scenario;
  std::unique_ptr<KinematicModel> model;
  std::unique_ptr<hal::MujocoHal> sim;
  std::unique_ptr<ServoEmulator> emulator;
  std::unique_ptr<can::CanHal> host_hal;
  hal::HalDescription desc;
  hal::RobotState state;
  hal::JointCommand command, applied;
};

TEST(CanEmulator, RobotHoldsItsPostureThroughTheProtocolStack) {
  Stack s;
  const Eigen::VectorXd q_start = s.state.joint_position;
  for (int k = 0; k < 400; ++k) s.tick();  // 2 s
  for (int i = 0; i < s.model->numJoints(); ++i) {
    EXPECT_TRUE(s.state.joint_valid[i]) << i;
    EXPECT_EQ(s.state.joint_status[static_cast<size_t>(i)], hal::JointStatus::Ok)
        << s.model->jointNames()[static_cast<size_t>(i)] << " fault code "
        << s.host_hal->jointCounters()[static_cast<size_t>(i)].fault_code;
    EXPECT_NEAR(s.state.joint_position[i], q_start[i], 0.02) << s.model->jointNames()[static_cast<size_t>(i)];
  }
  EXPECT_TRUE(s.state.force_torque[0].valid && s.state.force_torque[1].valid && s.state.imu.valid);
  // The robot's weight on the two F/T sensors (about 38 kg below the pelvis, minus the feet).
  const double fz = s.state.force_torque[0].force_sensor.z() + s.state.force_torque[1].force_sensor.z();
  EXPECT_GT(fz, 300.0);
  EXPECT_LT(fz, 400.0);
  hal::SimGroundTruth truth;
  s.sim->groundTruth(truth);
  EXPECT_GT(truth.com_pos_world.z(), 0.7);
  for (const can::JointCounters& c : s.host_hal->jointCounters())
    EXPECT_EQ(c.bad_crc + c.duplicates + c.late + c.stale_events + c.bad_field, 0)
        << c.bad_crc << " " << c.duplicates << " " << c.late << " " << c.stale_events << " " << c.bad_field;
}

TEST(CanEmulator, WatchdogLatchesTimeoutHoldThatFreshCommandsDoNotResume) {
  Stack s;
  for (int k = 0; k < 10; ++k) s.tick();
  // The host stops writing (a crashed controller); the servos' 15 ms watchdog expires.
  for (int k = 0; k < 6; ++k) s.tick(false);
  for (const can::JointCounters& c : s.host_hal->jointCounters()) {
    EXPECT_EQ(c.servo_state, can::ServoState::TimeoutHold);
    EXPECT_TRUE(c.fault_bits & can::fault_bit::kWatchdog);
  }
  // Commands resume: the servos stay in their latched hold (a Clear is needed).
  for (int k = 0; k < 10; ++k) s.tick();
  for (size_t i = 0; i < s.state.joint_status.size(); ++i)
    EXPECT_EQ(s.state.joint_status[i], hal::JointStatus::ServoHold) << i;
  for (const can::JointCounters& c : s.host_hal->jointCounters())
    EXPECT_EQ(c.servo_state, can::ServoState::TimeoutHold);
}

TEST(CanEmulator, DeactivateBroadcastsTheEStop) {
  Stack s;
  for (int k = 0; k < 5; ++k) s.tick();
  ASSERT_EQ(s.host_hal->deactivate(), hal::HalStatus::Ok);
  ASSERT_EQ(s.host_hal->read(s.state), hal::HalStatus::Ok);  // Inactive: still readable
  for (const can::JointCounters& c : s.host_hal->jointCounters()) {
    EXPECT_EQ(c.servo_state, can::ServoState::EStopHold);
    EXPECT_TRUE(c.fault_bits & can::fault_bit::kEStop);
  }
  ASSERT_EQ(s.host_hal->configure(), hal::HalStatus::Ok) << "a Clear re-arms the e-stopped servos";
  ASSERT_EQ(s.host_hal->activate(), hal::HalStatus::Ok) << s.host_hal->lastError();
  s.tick();
  for (const can::JointCounters& c : s.host_hal->jointCounters()) EXPECT_EQ(c.servo_state, can::ServoState::Position);
}

TEST(CanEmulator, SeededRandomLinkFaultsAreSeenByTheHostAndReproducible) {
  CanLinkNoiseConfig noise;
  noise.drop_probability = 0.02;
  noise.corrupt_probability = 0.01;
  auto run = [&](uint64_t seed) {
    Stack s(noise, seed);
    for (int k = 0; k < 200; ++k) s.tick();
    int64_t crc = 0, stale = 0;
    for (const can::JointCounters& c : s.host_hal->jointCounters()) {
      crc += c.bad_crc + c.bad_field;
      stale += c.stale_events;
    }
    EXPECT_GT(s.emulator->randomDrops(), 0);
    EXPECT_GT(s.emulator->randomCorruptions(), 0);
    // Corrupted joint frames are caught by the CRC or the field checks (the rest were
    // sensor frames, refused by their decoder).
    EXPECT_GT(crc, 0);
    EXPECT_LE(crc, s.emulator->randomCorruptions());
    return std::make_tuple(s.emulator->randomDrops(), s.emulator->randomCorruptions(), crc, stale,
                           s.state.joint_position);
  };
  const auto a = run(7);
  const auto b = run(7);
  const auto c = run(8);
  EXPECT_EQ(a, b) << "the same seed gives the same faults and the same state";
  EXPECT_NE(std::get<0>(a), std::get<0>(c));
}

}  // namespace
}  // namespace softwalk::sim
