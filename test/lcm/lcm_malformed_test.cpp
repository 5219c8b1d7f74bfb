// Every malformed message is refused without a crash, counted under its reason, and changes
// nothing: truncated and padded buffers, wrong fingerprints, negative, huge and mismatched
// array lengths, NaN and infinite values, enums out of range, a foreign description or
// session, zero sequences; states to the HAL and commands to the bridge alike. Then random
// bytes and random mutations of valid messages: every message is accounted for exactly once.
#include "lcm_rig.hpp"

#include <softwalk_lcm/robot_state_t.hpp>

#include <gtest/gtest.h>

#include <poll.h>

#include <climits>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace softwalk::hal::test {
namespace {

using softwalk_lcm::hal_command_t;
using softwalk_lcm::hal_state_t;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A rig running, with one valid state and one valid command captured as templates.
struct MalformedRig : Rig {
  /// watchdog_periods: the bridge's watchdog steps the backend on its own once commands
  /// stop; tests that count backend steps per message keep it out of the way.
  void SetUp(int watchdog_periods = 10) {
    LcmBridgeOptions bo = bridgeOptions();
    bo.watchdog_periods = watchdog_periods;
    ASSERT_NO_FATAL_FAILURE(start(halOptions(), bo));
    states = std::make_unique<RawCapture>(lcm, hal->stateChannel());
    commands = std::make_unique<RawCapture>(lcm, hal->commandChannel());
    ASSERT_NO_FATAL_FAILURE(tick());
    ASSERT_EQ(states->messages().size(), 1u);
    ASSERT_EQ(commands->messages().size(), 1u);
    state_template = states->last();
    command_template = commands->last();
  }
  /// A valid state newer than anything sent (so that only the corruption can refuse it).
  hal_state_t nextState() {
    hal_state_t m = decode<hal_state_t>(state_template);
    m.sequence = ++crafted_sequence;
    return m;
  }
  hal_command_t nextCommand() {
    hal_command_t m = decode<hal_command_t>(command_template);
    m.sequence = ++crafted_command_sequence;
    return m;
  }
  void publishState(const std::vector<uint8_t>& bytes) {
    lcm.publish(hal->stateChannel(), bytes.data(), static_cast<unsigned>(bytes.size()));
  }
  void publishCommand(const std::vector<uint8_t>& bytes) {
    lcm.publish(hal->commandChannel(), bytes.data(), static_cast<unsigned>(bytes.size()));
  }

  std::unique_ptr<RawCapture> states, commands;
  std::vector<uint8_t> state_template, command_template;
  int64_t crafted_sequence = 1000;
  int64_t crafted_command_sequence = 1000;
};

using Counter = std::function<uint64_t(const LcmHalCounters&)>;

struct StateCase {
  const char* name;
  std::function<std::vector<uint8_t>(MalformedRig&)> make;
  Counter counter;
};

std::vector<StateCase> stateCases() {
  const Counter size = [](const LcmHalCounters& c) { return c.rejected_size; };
  const Counter fingerprint = [](const LcmHalCounters& c) { return c.rejected_fingerprint; };
  const Counter length = [](const LcmHalCounters& c) { return c.rejected_length; };
  const Counter value = [](const LcmHalCounters& c) { return c.rejected_value; };
  const Counter description = [](const LcmHalCounters& c) { return c.rejected_description; };
  const Counter other_session = [](const LcmHalCounters& c) { return c.ignored_other_session; };
  auto with = [](std::function<void(hal_state_t&)> edit) {
    return [edit](MalformedRig& r) {
      hal_state_t m = r.nextState();
      edit(m);
      return encode(m);
    };
  };
  auto lyingLength = [](int32_t n) {
    return [n](MalformedRig& r) {
      std::vector<uint8_t> b = encode(r.nextState());
      patchInt32(b, 24, n);
      return b;
    };
  };
  auto resized = [](int n) {
    return [n](MalformedRig& r) {
      hal_state_t m = r.nextState();
      m.num_joints = n;
      for (auto* v : {&m.joint_position, &m.joint_velocity, &m.joint_torque, &m.applied_position,
                      &m.applied_velocity_ff, &m.applied_torque_ff})
        v->resize(static_cast<size_t>(n), 0.0);
      m.joint_stamp_ns.resize(static_cast<size_t>(n), 0);
      m.joint_valid.resize(static_cast<size_t>(n), 1);
      m.joint_status.resize(static_cast<size_t>(n), 0);
      return encode(m);
    };
  };
  return {
      {"empty", [](MalformedRig&) { return std::vector<uint8_t>{}; }, size},
      {"3 bytes", [](MalformedRig& r) { return std::vector<uint8_t>(r.state_template.begin(), r.state_template.begin() + 3); }, size},
      {"27 bytes: no num_joints", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextState()); b.resize(27); return b; }, size},
      {"truncated by one byte", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextState()); b.pop_back(); return b; }, size},
      {"header only", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextState()); b.resize(28); return b; }, size},
      {"one byte too many", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextState()); b.push_back(0); return b; }, size},
      {"fingerprint flipped", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextState()); b[3] ^= 0x40; return b; }, fingerprint},
      {"another type", [](MalformedRig&) { softwalk_lcm::robot_state_t o{}; o.num_joints = 0; return encode(o); }, fingerprint},
      {"num_joints -1", lyingLength(-1), length},
      {"num_joints INT_MIN", lyingLength(INT_MIN), length},
      {"num_joints huge", lyingLength(0x7fffffff), length},
      {"num_joints 0", lyingLength(0), length},
      {"num_joints n+1 (same bytes)", lyingLength(5), length},
      {"well-formed for 5 joints", resized(5), length},
      {"well-formed for 3 joints", resized(3), length},
      {"one F/T sensor", with([](hal_state_t& m) { m.num_ft_sensors = 1; }), length},
      {"NaN joint position", with([](hal_state_t& m) { m.joint_position[1] = kNaN; }), value},
      {"inf joint velocity", with([](hal_state_t& m) { m.joint_velocity[0] = kInf; }), value},
      {"-inf joint torque", with([](hal_state_t& m) { m.joint_torque[3] = -kInf; }), value},
      {"NaN applied position", with([](hal_state_t& m) { m.applied_position[2] = kNaN; }), value},
      {"NaN F/T force", with([](hal_state_t& m) { m.ft_force[1][2] = kNaN; }), value},
      {"inf F/T torque", with([](hal_state_t& m) { m.ft_torque[0][0] = kInf; }), value},
      {"NaN IMU quaternion", with([](hal_state_t& m) { m.imu_orientation_wxyz[0] = kNaN; }), value},
      {"NaN IMU gyro", with([](hal_state_t& m) { m.imu_angular_velocity[1] = kNaN; }), value},
      {"inf IMU accel", with([](hal_state_t& m) { m.imu_linear_acceleration[2] = kInf; }), value},
      {"joint status 7", with([](hal_state_t& m) { m.joint_status[0] = 7; }), value},
      {"joint status -1", with([](hal_state_t& m) { m.joint_status[2] = -1; }), value},
      {"applied mode 4", with([](hal_state_t& m) { m.applied_mode = 4; }), value},
      {"lifecycle 9", with([](hal_state_t& m) { m.lifecycle = 9; }), value},
      {"backend status 3", with([](hal_state_t& m) { m.backend_status = 3; }), value},
      {"sequence 0", with([](hal_state_t& m) { m.sequence = 0; }), value},
      {"negative sequence", with([](hal_state_t& m) { m.sequence = -5; }), value},
      {"negative echo", with([](hal_state_t& m) { m.command_sequence = -1; }), value},
      {"another description", with([](hal_state_t& m) { m.description_hash ^= 1; }), description},
      {"another session", with([](hal_state_t& m) { m.command_session += 1; }), other_session},
  };
}

TEST(LcmMalformed, StatesAreRefusedCountedAndChangeNothing) {
  MalformedRig r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp());
  for (const StateCase& c : stateCases()) {
    SCOPED_TRACE(c.name);
    const LcmHalCounters before = r.hal->counters();
    const RobotState state_before = r.state;
    r.publishState(c.make(r));
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok) << r.hal->lastError();
    const LcmHalCounters& after = r.hal->counters();
    EXPECT_EQ(c.counter(after), c.counter(before) + 1);
    EXPECT_EQ(after.states_accepted, before.states_accepted);
    EXPECT_EQ(after.rejected() + after.ignored_other_session,
              before.rejected() + before.ignored_other_session + 1);
    // The last good state is what read() still reports (stale rules aside).
    EXPECT_EQ(r.state.stamp_ns, state_before.stamp_ns);
    EXPECT_EQ(r.state.joint_position, state_before.joint_position);
    // Keep the link fresh between cases.
    ASSERT_NO_FATAL_FAILURE(r.tick());
  }
  // A valid crafted state is accepted: the cases above failed for their corruption only.
  const LcmHalCounters before = r.hal->counters();
  hal_state_t good = r.nextState();
  good.sequence = before.last_state_sequence + 1;
  good.command_sequence = before.last_command_sequence;
  r.publishState(encode(good));
  ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok);
  EXPECT_EQ(r.hal->counters().states_accepted, before.states_accepted + 1);
}

TEST(LcmMalformed, UncheckedDecodeWouldThrow) {
  // Why the raw checks exist: lcm-gen's decoder trusts the length it reads.
  MalformedRig r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp());
  std::vector<uint8_t> b = r.state_template;
  patchInt32(b, 24, -1);
  hal_state_t m;
  EXPECT_ANY_THROW(m.decode(b.data(), 0, static_cast<int>(b.size())));
}

using BridgeCounter = std::function<uint64_t(const LcmBridgeCounters&)>;

struct CommandCase {
  const char* name;
  std::function<std::vector<uint8_t>(MalformedRig&)> make;
  BridgeCounter counter;
};

std::vector<CommandCase> commandCases() {
  const BridgeCounter size = [](const LcmBridgeCounters& c) { return c.rejected_size; };
  const BridgeCounter fingerprint = [](const LcmBridgeCounters& c) { return c.rejected_fingerprint; };
  const BridgeCounter length = [](const LcmBridgeCounters& c) { return c.rejected_length; };
  const BridgeCounter value = [](const LcmBridgeCounters& c) { return c.rejected_value; };
  const BridgeCounter description = [](const LcmBridgeCounters& c) { return c.rejected_description; };
  const BridgeCounter session = [](const LcmBridgeCounters& c) { return c.rejected_session; };
  const BridgeCounter duplicate = [](const LcmBridgeCounters& c) { return c.rejected_duplicate; };
  const BridgeCounter old = [](const LcmBridgeCounters& c) { return c.rejected_old; };
  auto with = [](std::function<void(hal_command_t&)> edit) {
    return [edit](MalformedRig& r) {
      hal_command_t m = r.nextCommand();
      edit(m);
      return encode(m);
    };
  };
  auto lyingLength = [](int32_t n) {
    return [n](MalformedRig& r) {
      std::vector<uint8_t> b = encode(r.nextCommand());
      patchInt32(b, 24, n);
      return b;
    };
  };
  return {
      {"empty", [](MalformedRig&) { return std::vector<uint8_t>{}; }, size},
      {"7 bytes", [](MalformedRig& r) { return std::vector<uint8_t>(r.command_template.begin(), r.command_template.begin() + 7); }, size},
      {"truncated by one byte", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextCommand()); b.pop_back(); return b; }, size},
      {"one byte too many", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextCommand()); b.push_back(1); return b; }, size},
      {"a state on the command channel", [](MalformedRig& r) { return r.state_template; }, fingerprint},
      {"fingerprint flipped", [](MalformedRig& r) { std::vector<uint8_t> b = encode(r.nextCommand()); b[7] ^= 1; return b; }, fingerprint},
      {"num_joints -1", lyingLength(-1), length},
      {"num_joints huge", lyingLength(0x7fffffff), length},
      {"num_joints INT_MIN", lyingLength(INT_MIN), length},
      {"num_joints 3 (same bytes)", lyingLength(3), length},
      {"NaN position", with([](hal_command_t& m) { m.position[0] = kNaN; }), value},
      {"inf velocity_ff", with([](hal_command_t& m) { m.velocity_ff[1] = kInf; }), value},
      {"NaN torque_ff", with([](hal_command_t& m) { m.torque_ff[3] = kNaN; }), value},
      {"mode 4", with([](hal_command_t& m) { m.mode = 4; }), value},
      {"mode -1", with([](hal_command_t& m) { m.mode = -1; }), value},
      {"request 4", with([](hal_command_t& m) { m.request = 4; }), value},
      {"session 0", with([](hal_command_t& m) { m.session = 0; }), value},
      {"sequence 0", with([](hal_command_t& m) { m.sequence = 0; }), value},
      {"another description", with([](hal_command_t& m) { m.description_hash ^= 4; }), description},
      {"a joint command from another session", with([](hal_command_t& m) { m.session += 7; }), session},
      // The only command the bridge accepted so far is the host's own (the template).
      {"the last accepted command again", [](MalformedRig& r) { return r.command_template; }, duplicate},
      {"an older command", [](MalformedRig& r) {
         hal_command_t m = decode<hal_command_t>(r.command_template);
         m.sequence -= 1;
         return encode(m);
       }, old},
  };
}

TEST(LcmMalformed, CommandsAreRefusedCountedAndApplyNothing) {
  MalformedRig r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp(/*watchdog_periods=*/1 << 30));
  // Crafted commands are newer than the host's own.
  r.crafted_command_sequence = r.hal->counters().last_command_sequence + 100;
  for (const CommandCase& c : commandCases()) {
    SCOPED_TRACE(c.name);
    const std::vector<uint8_t> bytes = c.make(r);
    const LcmBridgeCounters before = r.bridge->counters();
    const int64_t writes = r.backend.writes();
    r.publishCommand(bytes);
    r.bridge->service();
    const LcmBridgeCounters& after = r.bridge->counters();
    EXPECT_EQ(c.counter(after), c.counter(before) + 1);
    EXPECT_EQ(after.rejected(), before.rejected() + 1);
    EXPECT_EQ(r.backend.writes(), writes);
    EXPECT_EQ(after.commands_applied, before.commands_applied);
  }
  // A crafted valid one is applied: the cases above failed for their corruption only.
  hal_command_t good = r.nextCommand();
  const int64_t writes = r.backend.writes();
  r.publishCommand(encode(good));
  r.bridge->service();
  EXPECT_EQ(r.backend.writes(), writes + 1);
}

TEST(LcmMalformed, RandomBytesAndMutationsNeverCrashAndAreAllAccountedFor) {
  MalformedRig r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp());
  std::mt19937_64 rng(20240607);
  const size_t state_size = r.state_template.size();
  const size_t command_size = r.command_template.size();
  const LcmHalCounters hal_before = r.hal->counters();
  const LcmBridgeCounters bridge_before = r.bridge->counters();
  const int64_t writes_before = r.backend.writes();
  const int kMessages = 20000;
  for (int k = 0; k < kMessages; ++k) {
    const bool to_hal = (k % 2) == 0;
    std::vector<uint8_t> b;
    switch (rng() % 3) {
      case 0:  // random bytes of a random length
        b.resize(rng() % (2 * (to_hal ? state_size : command_size)));
        for (uint8_t& x : b) x = static_cast<uint8_t>(rng());
        break;
      case 1: {  // a valid message with a few bytes changed
        b = to_hal ? encode(r.nextState()) : encode(r.nextCommand());
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int f = 0; f < flips; ++f) b[rng() % b.size()] = static_cast<uint8_t>(rng());
        break;
      }
      default: {  // valid but cut or extended at a random point
        b = to_hal ? encode(r.nextState()) : encode(r.nextCommand());
        b.resize(rng() % (b.size() + 16), static_cast<uint8_t>(rng()));
        break;
      }
    }
    if (to_hal)
      r.publishState(b);
    else
      r.publishCommand(b);
    if (k % 8 == 7) {
      ASSERT_NE(r.hal->read(r.state), HalStatus::Error) << r.hal->lastError();
      r.bridge->service();
    }
  }
  // Drain: the bridge answers what it accepted, the HAL takes in the answers.
  for (int k = 0; k < 20; ++k) {
    r.bridge->service();
    ASSERT_NE(r.hal->read(r.state), HalStatus::Error);
  }
  pollfd p{r.hal->fileno(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 0), 0) << "messages still pending";

  // Every message went through exactly one door. The HAL also received the bridge's
  // answers to whatever commands got through (one state each).
  const LcmHalCounters& h = r.hal->counters();
  const LcmBridgeCounters& g = r.bridge->counters();
  const uint64_t hal_seen = (h.states_accepted - hal_before.states_accepted) +
                            (h.rejected() - hal_before.rejected()) +
                            (h.ignored_other_session - hal_before.ignored_other_session);
  const uint64_t bridge_accepted = (g.commands_applied - bridge_before.commands_applied) +
                                   (g.commands_held - bridge_before.commands_held) +
                                   (g.commands_not_active - bridge_before.commands_not_active) +
                                   (g.requests_handled - bridge_before.requests_handled) +
                                   g.queue_overflows;
  const uint64_t bridge_seen = bridge_accepted + (g.rejected() - bridge_before.rejected());
  EXPECT_EQ(bridge_seen, static_cast<uint64_t>(kMessages / 2));
  EXPECT_EQ(hal_seen, static_cast<uint64_t>(kMessages / 2) + (g.states_published - bridge_before.states_published));
  // The backend stepped for accepted commands and for the watchdog's hold only.
  EXPECT_EQ(static_cast<uint64_t>(r.backend.writes() - writes_before),
            (g.commands_applied - bridge_before.commands_applied) +
                (g.commands_held - bridge_before.commands_held) +
                (g.watchdog_hold_periods - bridge_before.watchdog_hold_periods));
  std::printf("[ FUZZ     ] HAL: %llu accepted, %llu refused; bridge: %llu accepted, %llu refused\n",
              static_cast<unsigned long long>(h.states_accepted - hal_before.states_accepted),
              static_cast<unsigned long long>(h.rejected() - hal_before.rejected()),
              static_cast<unsigned long long>(bridge_accepted),
              static_cast<unsigned long long>(g.rejected() - bridge_before.rejected()));
}

}  // namespace
}  // namespace softwalk::hal::test
