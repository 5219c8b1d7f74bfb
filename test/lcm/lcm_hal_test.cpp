// The LCM HAL and its bridge over memq around a fake backend: lifecycle and its errors,
// values bit for bit through the link, sequence numbers and echoes, duplicates and old
// states dropped, late echoes, stale detection (and the safety filter's events on it), the
// bridge's watchdog (and the filter's event), a state without a command, backend errors,
// sessions, lockstep determinism, and waitForState() (one state of a backlog per read).
#include "lcm_rig.hpp"

#include "softwalk/hal/safety_filter.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace softwalk::hal::test {
namespace {

using softwalk_lcm::hal_command_t;
using softwalk_lcm::hal_state_t;

TEST(LcmWire, NumJointsSitsAtByte24InBothTypes) {
  // The raw checks read num_joints there before decoding (lcmtypes/README.md rule).
  hal_state_t s;
  s.num_joints = 7;
  s.joint_position.assign(7, 0.0);
  s.joint_velocity.assign(7, 0.0);
  s.joint_torque.assign(7, 0.0);
  s.joint_stamp_ns.assign(7, 0);
  s.joint_valid.assign(7, 0);
  s.joint_status.assign(7, 0);
  s.applied_position.assign(7, 0.0);
  s.applied_velocity_ff.assign(7, 0.0);
  s.applied_torque_ff.assign(7, 0.0);
  const std::vector<uint8_t> sb = encode(s);
  hal_command_t c;
  c.num_joints = 7;
  c.position.assign(7, 0.0);
  c.velocity_ff.assign(7, 0.0);
  c.torque_ff.assign(7, 0.0);
  const std::vector<uint8_t> cb = encode(c);
  for (const auto* b : {&sb, &cb}) {
    EXPECT_EQ((*b)[24], 0);
    EXPECT_EQ((*b)[25], 0);
    EXPECT_EQ((*b)[26], 0);
    EXPECT_EQ((*b)[27], 7);
  }
}

TEST(LcmHal, LifecycleThroughTheBridge) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), r.bridgeOptions(), /*activate=*/false));
  EXPECT_EQ(r.hal->lifecycleState(), LifecycleState::Inactive);
  EXPECT_EQ(r.hal->bridgeLifecycle(), LifecycleState::Inactive);
  EXPECT_EQ(r.backend.lifecycleState(), LifecycleState::Inactive);
  // write() only when Active.
  EXPECT_EQ(r.hal->write(r.command, r.applied), HalStatus::Error);
  EXPECT_NE(std::string(r.hal->lastError()).find("not active"), std::string::npos);

  // Reads while Inactive poll the bridge: fresh, valid, nothing moves.
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
    EXPECT_TRUE(r.state.joint_valid.all()) << k;
    r.bridge->service();
  }
  EXPECT_EQ(r.backend.writes(), 0);
  EXPECT_EQ(r.hal->counters().stale_reads, 0u);

  ASSERT_EQ(r.hal->activate(), HalStatus::Ok) << r.hal->lastError();
  EXPECT_EQ(r.backend.lifecycleState(), LifecycleState::Active);
  EXPECT_EQ(r.hal->activate(), HalStatus::Error);  // already active
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  r.command.position = r.state.joint_position;
  for (int k = 0; k < 5; ++k) ASSERT_NO_FATAL_FAILURE(r.tick());
  EXPECT_EQ(r.backend.writes(), 5);

  ASSERT_EQ(r.hal->deactivate(), HalStatus::Ok) << r.hal->lastError();
  EXPECT_EQ(r.backend.lifecycleState(), LifecycleState::Inactive);
  EXPECT_EQ(r.hal->write(r.command, r.applied), HalStatus::Error);
  ASSERT_EQ(r.hal->activate(), HalStatus::Ok) << r.hal->lastError();
  ASSERT_NO_FATAL_FAILURE(r.tick());
  EXPECT_EQ(r.backend.writes(), 6);
  EXPECT_EQ(r.hal->counters().rejected(), 0u);
  EXPECT_EQ(r.bridge->counters().rejected(), 0u);
}

TEST(LcmHal, MisuseAndConfigurationErrors) {
  lcm::LCM lcm("memq://");
  const HalDescription desc = fakeDescription();
  {
    LcmHalOptions o;
    o.lcm = &lcm;
    LcmHal hal(o);
    RobotState state;
    state.resize(4, 2);
    EXPECT_EQ(hal.read(state), HalStatus::Error);
    EXPECT_EQ(hal.configure(), HalStatus::Error);
  }
  {
    LcmHal hal(LcmHalOptions{});  // neither a shared instance nor a URL
    EXPECT_EQ(hal.init(desc), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find("no LCM"), std::string::npos);
  }
  {
    LcmHalOptions o;
    o.lcm = &lcm;
    o.channel_prefix = "BAD.PREFIX*";
    LcmHal hal(o);
    EXPECT_EQ(hal.init(desc), HalStatus::Error);
  }
  {
    LcmHalOptions o;
    o.lcm = &lcm;
    LcmHal hal(o);
    EXPECT_EQ(hal.init(fakeDescription(4, 3)), HalStatus::Error);  // 3 F/T sensors
    EXPECT_EQ(hal.init(fakeDescription(0, 2)), HalStatus::Error);
  }
}

TEST(LcmHal, ConfigureFailsClearlyWithoutABridge) {
  lcm::LCM lcm("memq://");
  LcmHalOptions o;
  o.lcm = &lcm;
  o.handshake_timeout_s = 0.1;
  LcmHal hal(o);
  ASSERT_EQ(hal.init(fakeDescription()), HalStatus::Ok);
  EXPECT_EQ(hal.configure(), HalStatus::Error);
  const std::string error = hal.lastError();
  EXPECT_NE(error.find("configure: no state on SOFTWALK_HAL_STATE"), std::string::npos) << error;
  EXPECT_NE(error.find("no answer"), std::string::npos) << error;
  EXPECT_EQ(hal.lifecycleState(), LifecycleState::Initialized);
}

TEST(LcmHal, ConfigureRefusesABridgeWithAnotherDescription) {
  struct Case {
    HalDescription bridge_desc;
    const char* expected;
  };
  HalDescription reordered = fakeDescription();
  std::swap(reordered.joint_names[0], reordered.joint_names[1]);
  const std::vector<Case> cases = {{reordered, "another HalDescription"},
                                   {fakeDescription(5, 2), "another joint or F/T sensor count"},
                                   {fakeDescription(4, 1), "another joint or F/T sensor count"}};
  for (const Case& c : cases) {
    lcm::LCM lcm("memq://");
    FakeJointHal backend;
    ASSERT_EQ(backend.init(c.bridge_desc), HalStatus::Ok);
    ASSERT_EQ(backend.configure(), HalStatus::Ok);
    LcmBridgeOptions bo;
    bo.lcm = &lcm;
    LcmBridge bridge(backend, c.bridge_desc, bo);
    ASSERT_EQ(bridge.open(), HalStatus::Ok);
    LcmHalOptions o;
    o.lcm = &lcm;
    o.handshake_timeout_s = 0.1;
    o.wait_hook = [&] { bridge.service(); };
    LcmHal hal(o);
    ASSERT_EQ(hal.init(fakeDescription()), HalStatus::Ok);
    EXPECT_EQ(hal.configure(), HalStatus::Error);
    EXPECT_NE(std::string(hal.lastError()).find(c.expected), std::string::npos) << hal.lastError();
    // The bridge refused the host's requests for the same reason: nothing was served.
    EXPECT_GT(bridge.counters().rejected(), 0u);
    EXPECT_EQ(bridge.counters().requests_handled, 0u);
  }
}

TEST(LcmHal, ConfigureRefusesAnUnconfiguredBackend) {
  lcm::LCM lcm("memq://");
  const HalDescription desc = fakeDescription();
  FakeJointHal backend;
  ASSERT_EQ(backend.init(desc), HalStatus::Ok);  // not configured
  LcmBridgeOptions bo;
  bo.lcm = &lcm;
  LcmBridge bridge(backend, desc, bo);
  ASSERT_EQ(bridge.open(), HalStatus::Ok);
  LcmHalOptions o;
  o.lcm = &lcm;
  o.wait_hook = [&] { bridge.service(); };
  LcmHal hal(o);
  ASSERT_EQ(hal.init(desc), HalStatus::Ok);
  EXPECT_EQ(hal.configure(), HalStatus::Error);
  EXPECT_NE(std::string(hal.lastError()).find("backend is initialized"), std::string::npos)
      << hal.lastError();
}

TEST(LcmHal, ValuesRoundTripBitForBit) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  const int n = 4;
  RobotState direct;
  direct.resize(n, 2);
  for (int k = 0; k < 60; ++k) {
    const double t = 0.005 * k;
    for (int i = 0; i < n; ++i) {
      r.command.position[i] = 0.3 * std::sin(3.0 * t + i);
      r.command.velocity_ff[i] = 0.9 * std::cos(3.0 * t + i);
      r.command.torque_ff[i] = 0.1 * i;
    }
    r.command.position[3] = 2.5;  // beyond the backend's limit: the bridge reports the clamp
    r.command.stamp_ns = 1000 + k;
    ASSERT_NO_FATAL_FAILURE(r.writeAndService());
    // What write() returns is what was sent.
    EXPECT_EQ(r.applied.position, r.command.position);
    ASSERT_EQ(r.backend.read(direct), HalStatus::Ok);
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);

    EXPECT_EQ(r.state.stamp_ns, direct.stamp_ns);
    EXPECT_EQ(r.state.joint_position, direct.joint_position);
    EXPECT_EQ(r.state.joint_velocity, direct.joint_velocity);
    EXPECT_EQ(r.state.joint_torque, direct.joint_torque);
    EXPECT_EQ(r.state.joint_stamp_ns, direct.joint_stamp_ns);
    EXPECT_TRUE((r.state.joint_valid == direct.joint_valid).all());
    EXPECT_EQ(r.state.joint_status, direct.joint_status);
    for (size_t s = 0; s < 2; ++s) {
      EXPECT_EQ(r.state.force_torque[s].force_sensor, direct.force_torque[s].force_sensor);
      EXPECT_EQ(r.state.force_torque[s].torque_sensor, direct.force_torque[s].torque_sensor);
      EXPECT_EQ(r.state.force_torque[s].stamp_ns, direct.force_torque[s].stamp_ns);
      EXPECT_TRUE(r.state.force_torque[s].valid);
    }
    EXPECT_EQ(r.state.imu.orientation_world_imu.coeffs(), direct.imu.orientation_world_imu.coeffs());
    EXPECT_EQ(r.state.imu.angular_velocity_imu, direct.imu.angular_velocity_imu);
    EXPECT_EQ(r.state.imu.linear_acceleration_imu, direct.imu.linear_acceleration_imu);
    EXPECT_EQ(r.state.imu.stamp_ns, direct.imu.stamp_ns);
    EXPECT_TRUE(r.state.imu.valid);

    // The bridge's applied command comes back with the state.
    const JointCommand& ba = r.hal->bridgeApplied();
    EXPECT_EQ(ba.stamp_ns, 1000 + k);
    EXPECT_EQ(ba.mode, ServoMode::Position);
    EXPECT_EQ(ba.position, r.backend.lastApplied().position);
    EXPECT_EQ(ba.position[3], FakeJointHal::kLimit);
    EXPECT_EQ(ba.velocity_ff, r.command.velocity_ff);
    EXPECT_EQ(ba.torque_ff, r.command.torque_ff);
  }
  EXPECT_EQ(r.backend.writes(), 60);
}

TEST(LcmHal, SequencesAndEchoesInLockstep) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  const int64_t seq0 = r.hal->counters().last_state_sequence;
  for (int k = 1; k <= 100; ++k) {
    ASSERT_NO_FATAL_FAILURE(r.tick());
    const LcmHalCounters& c = r.hal->counters();
    EXPECT_EQ(c.last_state_sequence, seq0 + k);       // one state per command
    EXPECT_EQ(c.last_echo, c.last_command_sequence);  // echoing the command just sent
    EXPECT_EQ(c.last_echo_lag, 0);
  }
  const LcmHalCounters& c = r.hal->counters();
  EXPECT_EQ(c.rejected(), 0u);
  EXPECT_EQ(c.late_states, 0u);
  EXPECT_EQ(c.stale_reads, 0u);
  EXPECT_EQ(c.ignored_other_session, 0u);
  EXPECT_EQ(r.bridge->counters().commands_applied, 100u);
  EXPECT_EQ(r.bridge->counters().rejected(), 0u);
  EXPECT_EQ(r.backend.writes(), 100);
}

TEST(LcmHal, DuplicateAndOldStatesAreDropped) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  RawCapture states(r.lcm, r.hal->stateChannel());
  for (int k = 0; k < 3; ++k) ASSERT_NO_FATAL_FAILURE(r.tick());
  ASSERT_EQ(states.messages().size(), 3u);
  const int64_t stamp = r.state.stamp_ns;

  // The last state again, then an older one: neither is a new state.
  r.lcm.publish(r.hal->stateChannel(), states.messages()[2].data(),
                static_cast<unsigned>(states.messages()[2].size()));
  r.lcm.publish(r.hal->stateChannel(), states.messages()[0].data(),
                static_cast<unsigned>(states.messages()[0].size()));
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().rejected_duplicate, 1u);
  EXPECT_EQ(r.hal->counters().rejected_old, 1u);
  EXPECT_EQ(r.state.stamp_ns, stamp);
  EXPECT_EQ(r.hal->counters().states_accepted, 3u + 2u);  // + configure's and activate's
}

TEST(LcmHal, LateEchoIsCountedAndReportedAsLinkErrors) {
  Rig r;
  LcmHalOptions o = r.halOptions();
  o.echo_lag_tolerance = 1;
  ASSERT_NO_FATAL_FAILURE(r.start(o, r.bridgeOptions()));
  RawCapture states(r.lcm, r.hal->stateChannel());
  ASSERT_NO_FATAL_FAILURE(r.tick());

  // Three commands before the bridge runs: it applies all three in order, one state each.
  for (int k = 0; k < 3; ++k) ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.backend.writes(), 4);
  // Echo lags 2, 1, 0: only the first beyond the tolerance; the newest is not late.
  EXPECT_EQ(r.hal->counters().late_states, 1u);
  for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::Ok);

  // A newer state that still echoes an old command: late, joints flagged, values valid.
  hal_state_t late = decode<hal_state_t>(states.last());
  late.sequence += 1;
  late.command_sequence -= 3;
  const std::vector<uint8_t> bytes = encode(late);
  r.lcm.publish(r.hal->stateChannel(), bytes.data(), static_cast<unsigned>(bytes.size()));
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().late_states, 2u);
  EXPECT_EQ(r.hal->counters().last_echo_lag, 3);
  for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::LinkErrors);
  EXPECT_TRUE(r.state.joint_valid.all());
}

TEST(LcmHal, StaleAfterStaleTicksReadsWithoutState) {
  Rig r;
  LcmHalOptions o = r.halOptions();
  o.stale_ticks = 3;
  ASSERT_NO_FATAL_FAILURE(r.start(o, r.bridgeOptions()));
  for (int k = 0; k < 5; ++k) ASSERT_NO_FATAL_FAILURE(r.tick());
  const int64_t stamp = r.state.stamp_ns;
  const Eigen::VectorXd q = r.state.joint_position;

  // The bridge stops answering. Two reads repeat the last state, the third is stale.
  for (int k = 1; k <= 2; ++k) {
    ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
    EXPECT_TRUE(r.state.joint_valid.all()) << k;
    EXPECT_EQ(r.state.stamp_ns, stamp);
  }
  for (int k = 3; k <= 6; ++k) {
    ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
    EXPECT_FALSE(r.state.joint_valid.any()) << k;
    for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::LinkErrors);
    EXPECT_FALSE(r.state.force_torque[0].valid);
    EXPECT_FALSE(r.state.force_torque[1].valid);
    EXPECT_FALSE(r.state.imu.valid);
    EXPECT_EQ(r.state.stamp_ns, stamp);  // not advanced
    EXPECT_EQ(r.state.joint_position, q);
  }
  EXPECT_EQ(r.hal->counters().stale_reads, 4u);

  // The bridge comes back: it applies what queued up, the next read is fresh.
  r.bridge->service();
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_TRUE(r.state.joint_valid.all());
  EXPECT_GT(r.state.stamp_ns, stamp);
  for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::Ok);
}

TEST(LcmHal, WaitForStateHandsOutABacklogOneStatePerRead) {
  {
    LcmHal unconfigured{LcmHalOptions{}};
    EXPECT_EQ(unconfigured.waitForState(0), LcmHal::StateWait::Error);
  }
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  // The activation state was read by start(): nothing waits now, and the wait lasts its timeout.
  const int64_t seq = r.hal->counters().last_state_sequence;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(r.hal->waitForState(3'000'000), LcmHal::StateWait::Timeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(3));

  // Three commands, then the bridge runs: three states wait. Each wait ends at one of them
  // and the read after it returns that one, not the newest.
  for (int k = 0; k < 3; ++k) ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  int64_t stamp = r.state.stamp_ns;
  for (int k = 1; k <= 3; ++k) {
    ASSERT_EQ(r.hal->waitForState(0), LcmHal::StateWait::Arrived) << k;
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
    EXPECT_EQ(r.hal->counters().last_state_sequence, seq + k);
    EXPECT_GT(r.state.stamp_ns, stamp) << k;
    EXPECT_TRUE(r.state.joint_valid.all()) << k;
    stamp = r.state.stamp_ns;
  }
  EXPECT_EQ(r.hal->waitForState(0), LcmHal::StateWait::Timeout);
  EXPECT_EQ(r.hal->counters().stale_reads, 0u);

  // A refused message does not end the wait; the good state behind it does.
  RawCapture states(r.lcm, r.hal->stateChannel());
  ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  ASSERT_EQ(r.hal->waitForState(0), LcmHal::StateWait::Arrived);
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  ASSERT_EQ(states.messages().size(), 1u);
  const std::vector<uint8_t> again = states.last();  // a duplicate, then a new state
  ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.lcm.publish(r.hal->stateChannel(), again.data(), static_cast<unsigned>(again.size()));
  r.bridge->service();
  ASSERT_EQ(r.hal->waitForState(0), LcmHal::StateWait::Arrived);
  EXPECT_EQ(r.hal->counters().rejected_duplicate, 1u);
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().last_state_sequence, seq + 5);

  // Without the wait, read() takes the newest of a backlog (the free-running loop's way).
  for (int k = 0; k < 3; ++k) ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().last_state_sequence, seq + 8);
}

SafetyLimits fakeLimits(int n) {
  const Eigen::VectorXd lim = Eigen::VectorXd::Constant(n, 3.0);
  return SafetyLimits::fromJointLimits(-lim, lim, Eigen::VectorXd::Constant(n, 10.0),
                                       Eigen::VectorXd::Constant(n, 500.0));
}

TEST(LcmHal, SafetyFilterAroundItSeesTheStaleState) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), r.bridgeOptions(), /*activate=*/false));
  // Re-wire: the filter wraps the configured LcmHal.
  SafetyFilter filter(*r.hal, fakeLimits(4));
  ASSERT_EQ(filter.init(r.desc), HalStatus::Ok) << filter.lastError();
  ASSERT_EQ(filter.configure(), HalStatus::Ok) << filter.lastError();
  ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  r.bridge->service();
  ASSERT_EQ(filter.activate(), HalStatus::Ok) << filter.lastError();
  ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  r.command.position = r.state.joint_position;
  for (int k = 0; k < 50; ++k) {
    ASSERT_NE(filter.write(r.command, r.applied), HalStatus::Error) << filter.lastError();
    r.bridge->service();
    ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  }
  EXPECT_FALSE(filter.faulted()) << filter.lastError();

  // No more bridge: the LCM HAL reports the state stale, the filter trips.
  for (int k = 0; k < 10; ++k) {
    ASSERT_NE(filter.write(r.command, r.applied), HalStatus::Error);
    ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  }
  EXPECT_EQ(filter.level(), SafeLevel::DampedHold);
  const SafetyEventKind first = filter.status().first_event.kind;
  EXPECT_TRUE(first == SafetyEventKind::LinkErrors || first == SafetyEventKind::JointStale ||
              first == SafetyEventKind::StateStale)
      << toString(first);
  EXPECT_GT(filter.status().event_counts[static_cast<size_t>(SafetyEventKind::LinkErrors)], 0);
  EXPECT_GT(filter.status().event_counts[static_cast<size_t>(SafetyEventKind::StateStale)], 0);
  EXPECT_GT(filter.status().event_counts[static_cast<size_t>(SafetyEventKind::JointStale)], 0);
  // A long silence (a stalled or dead bridge) is the link's: the hold stays, the servos
  // are never switched off for it (servo_fault_ticks is long past).
  for (int k = 0; k < 300; ++k) {
    ASSERT_NE(filter.write(r.command, r.applied), HalStatus::Error);
    ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  }
  EXPECT_NE(filter.level(), SafeLevel::ServoOff) << toString(filter.status().last_event.kind);
  EXPECT_EQ(filter.status().event_counts[static_cast<size_t>(SafetyEventKind::ServoFault)], 0);
}

TEST(LcmBridge, WatchdogHoldsWhenCommandsStop) {
  Rig r;
  LcmBridgeOptions bo = r.bridgeOptions();
  bo.watchdog_periods = 5;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), bo));
  r.command.position[0] = 0.5;
  for (int k = 0; k < 20; ++k) ASSERT_NO_FATAL_FAILURE(r.tick());
  const int64_t writes = r.backend.writes();

  // The host goes silent; the bridge keeps its period.
  for (int k = 1; k <= 4; ++k) {
    r.bridge->service();
    EXPECT_FALSE(r.bridge->watchdogHold()) << k;
  }
  EXPECT_EQ(r.backend.writes(), writes);  // lockstep: nothing moves without a command
  r.bridge->service();
  EXPECT_TRUE(r.bridge->watchdogHold());
  EXPECT_EQ(r.bridge->counters().watchdog_trips, 1u);
  EXPECT_EQ(r.backend.writes(), writes + 1);
  EXPECT_EQ(r.backend.mode(), ServoMode::DampedHold);
  for (int k = 0; k < 3; ++k) r.bridge->service();  // the hold is commanded every period
  EXPECT_EQ(r.backend.writes(), writes + 4);
  EXPECT_EQ(r.bridge->counters().watchdog_hold_periods, 4u);

  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_TRUE(r.hal->bridgeWatchdogHold());
  for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::ServoHold);
  EXPECT_TRUE(r.state.joint_valid.all());
  EXPECT_EQ(r.hal->bridgeApplied().mode, ServoMode::DampedHold);

  // Latched: a command that arrives now is echoed but replaced by the hold.
  r.command.position[0] = -0.5;
  ASSERT_NO_FATAL_FAILURE(r.tick());
  EXPECT_EQ(r.bridge->counters().commands_held, 1u);
  EXPECT_EQ(r.backend.mode(), ServoMode::DampedHold);
  EXPECT_EQ(r.hal->counters().last_echo, r.hal->counters().last_command_sequence);

  // deactivate() + activate() clear it.
  ASSERT_EQ(r.hal->deactivate(), HalStatus::Ok) << r.hal->lastError();
  ASSERT_EQ(r.hal->activate(), HalStatus::Ok) << r.hal->lastError();
  EXPECT_FALSE(r.bridge->watchdogHold());
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  r.command.position = r.state.joint_position;
  ASSERT_NO_FATAL_FAILURE(r.tick());
  EXPECT_EQ(r.backend.mode(), ServoMode::Position);
  for (JointStatus s : r.state.joint_status) EXPECT_EQ(s, JointStatus::Ok);
}

TEST(LcmBridge, OnItsOwnClockItRepeatsTheLastCommandEachPeriod) {
  // A bridge that keeps time like hardware (softwalk-sim --bridge): a period without a new
  // command steps the backend with the last one; the newest command wins a full queue.
  Rig r;
  LcmBridgeOptions bo = r.bridgeOptions();
  bo.repeat_last_command = true;
  bo.command_queue = 1;
  bo.watchdog_periods = 5;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), bo));
  r.bridge->service();
  EXPECT_EQ(r.backend.writes(), 0) << "nothing is repeated before the first command";
  r.command.position[0] = 0.25;
  ASSERT_NO_FATAL_FAILURE(r.tick());
  const int64_t writes = r.backend.writes();
  for (int k = 1; k <= 4; ++k) {
    r.bridge->service();
    EXPECT_EQ(r.backend.writes(), writes + k) << "one step per period";
    EXPECT_EQ(r.backend.mode(), ServoMode::Position);
  }
  EXPECT_EQ(r.bridge->counters().commands_repeated, 4u);
  // The watchdog still counts the periods without a command: the fifth holds.
  r.bridge->service();
  EXPECT_TRUE(r.bridge->watchdogHold());
  EXPECT_EQ(r.backend.mode(), ServoMode::DampedHold);
}

TEST(LcmBridge, WatchdogHoldRaisesTheSafetyFiltersEvent) {
  Rig r;
  LcmBridgeOptions bo = r.bridgeOptions();
  bo.watchdog_periods = 3;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), bo, /*activate=*/false));
  SafetyFilter filter(*r.hal, fakeLimits(4));
  ASSERT_EQ(filter.init(r.desc), HalStatus::Ok);
  ASSERT_EQ(filter.configure(), HalStatus::Ok);
  ASSERT_EQ(filter.activate(), HalStatus::Ok) << filter.lastError();
  ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  r.command.position = r.state.joint_position;
  for (int k = 0; k < 10; ++k) {
    ASSERT_NE(filter.write(r.command, r.applied), HalStatus::Error);
    r.bridge->service();
    ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  }
  ASSERT_FALSE(filter.faulted()) << filter.lastError();
  for (int k = 0; k < 3; ++k) r.bridge->service();  // a stalled host
  ASSERT_TRUE(r.bridge->watchdogHold());
  ASSERT_EQ(filter.read(r.state), HalStatus::Ok);
  EXPECT_EQ(filter.level(), SafeLevel::DampedHold);
  EXPECT_EQ(filter.status().first_event.kind, SafetyEventKind::ServoSafeState)
      << toString(filter.status().first_event.kind);
}

TEST(LcmBridge, PublishesItsStateWithoutACommand) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start(r.halOptions(), r.bridgeOptions(), /*activate=*/false));
  const LcmHalCounters before = r.hal->counters();
  ASSERT_EQ(r.bridge->publishState(), HalStatus::Ok);
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().states_accepted, before.states_accepted + 1);
  EXPECT_EQ(r.hal->counters().last_echo, before.last_echo);  // no command handled
  EXPECT_EQ(r.hal->counters().last_state_sequence, before.last_state_sequence + 1);
  EXPECT_TRUE(r.state.joint_valid.all());
  EXPECT_EQ(r.backend.writes(), 0);
}

TEST(LcmBridge, BackendErrorsAndDeactivateReachTheHost) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.tick());

  r.backend.write_status = HalStatus::Deactivate;
  ASSERT_NO_FATAL_FAILURE(r.writeAndService());
  EXPECT_EQ(r.hal->read(r.state), HalStatus::Deactivate);

  r.backend.write_status = HalStatus::Error;
  ASSERT_NO_FATAL_FAILURE(r.writeAndService());
  EXPECT_EQ(r.hal->read(r.state), HalStatus::Error);
  const std::string error = r.hal->lastError();
  EXPECT_NE(error.find("bridge: write: injected failure"), std::string::npos) << error;
  EXPECT_EQ(r.bridge->counters().backend_errors, 1u);

  r.backend.write_status = HalStatus::Ok;
  ASSERT_NO_FATAL_FAILURE(r.writeAndService());
  EXPECT_EQ(r.hal->read(r.state), HalStatus::Ok);

  // The backend drops out on its own: the host's commands are no longer applied.
  ASSERT_EQ(r.backend.deactivate(), HalStatus::Ok);
  ASSERT_NO_FATAL_FAILURE(r.writeAndService());
  EXPECT_EQ(r.hal->read(r.state), HalStatus::Error);
  EXPECT_EQ(r.bridge->counters().commands_not_active, 1u);
}

TEST(LcmBridge, NonFiniteSamplesGoOutAsInvalid) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  r.backend.nan_joint = 2;
  ASSERT_NO_FATAL_FAILURE(r.tick());
  EXPECT_FALSE(r.state.joint_valid[2]);
  EXPECT_EQ(r.state.joint_position[2], 0.0);
  EXPECT_TRUE(r.state.joint_valid[1]);
  EXPECT_GT(r.bridge->counters().sanitized_values, 0u);
  EXPECT_EQ(r.hal->counters().rejected(), 0u);  // an honest message, not a malformed one
}

TEST(LcmBridge, ANewHostTakesOverOnlyThroughARequest) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_NO_FATAL_FAILURE(r.tick());

  // A second host (another session) configures against the same bridge.
  LcmHalOptions o = r.halOptions();
  o.session = kTestSession + 1;
  LcmHal second(o);
  ASSERT_EQ(second.init(r.desc), HalStatus::Ok);
  ASSERT_EQ(second.configure(), HalStatus::Ok) << second.lastError();
  EXPECT_EQ(r.bridge->session(), kTestSession + 1);
  EXPECT_EQ(second.bridgeLifecycle(), LifecycleState::Active);

  // The first host's commands are no longer obeyed, and it ignores the other's states.
  const int64_t writes = r.backend.writes();
  ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  EXPECT_EQ(r.bridge->counters().rejected_session, 1u);
  EXPECT_EQ(r.backend.writes(), writes);
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_GT(r.hal->counters().ignored_other_session, 0u);

  // The second host activates (the backend already is: the request is acknowledged).
  ASSERT_EQ(second.activate(), HalStatus::Ok) << second.lastError();
  RobotState state;
  state.resize(4, 2);
  ASSERT_EQ(second.read(state), HalStatus::Ok);
  r.command.position = state.joint_position;
  ASSERT_EQ(second.write(r.command, r.applied), HalStatus::Ok);
  r.bridge->service();
  EXPECT_EQ(r.backend.writes(), writes + 1);
}

TEST(LcmHal, LockstepRunsAreIdentical) {
  auto run = [](std::vector<double>& trace) {
    Rig r;
    ASSERT_NO_FATAL_FAILURE(r.start());
    for (int k = 0; k < 200; ++k) {
      for (int i = 0; i < 4; ++i) r.command.position[i] = 0.4 * std::sin(0.05 * k * (i + 1));
      ASSERT_NO_FATAL_FAILURE(r.tick());
      for (int i = 0; i < 4; ++i) trace.push_back(r.state.joint_position[i]);
      trace.push_back(static_cast<double>(r.state.stamp_ns));
    }
  };
  std::vector<double> a, b;
  ASSERT_NO_FATAL_FAILURE(run(a));
  ASSERT_NO_FATAL_FAILURE(run(b));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.back(), 200 * 5e6);  // one backend step per tick: the clock is lockstep
}

}  // namespace
}  // namespace softwalk::hal::test
