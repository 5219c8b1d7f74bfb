// libFuzzer target over what the network can bring the LCM HAL and its bridge: any bytes on
// the state channel (to the host's LcmHal) and on the command channel (to the LcmBridge in
// front of the robot), in any order with the two sides' own traffic.
//
// Each input is a fresh rig over memq (the HAL, the bridge and a 4-joint, 2-F/T fake
// backend, test/lcm/fake_robot_hal.hpp, brought up and active), then a program, one
// operation per byte: raw bytes to either side, a valid message of that side's type with a
// few bytes changed or cut (the templates are the last messages each side really sent),
// read() (after waitForState(), as the state-triggered runner reads, or alone), write()
// with any command (NaN included), the bridge's period, a nominal tick.
// Oracles: every message dispatched on a channel went through exactly one of its receiver's
// doors (accepted, refused under a reason, or another session's), as LcmMalformed.* checks
// for random bytes; read() and write() never throw; a state read as valid is finite; the
// backend steps only for accepted commands and the watchdog's hold.
#include "fuzz_support.hpp"

#include "fake_robot_hal.hpp"

#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace softwalk::hal;
using softwalk::fuzz::Bytes;
using softwalk::fuzz::oracleFailed;
constexpr const char* kTarget = "fuzz_lcm_hal";

/// Counts (and keeps the last of) the messages dispatched on one channel.
class Capture {
 public:
  Capture(lcm::LCM& lcm, const std::string& channel) : lcm_(lcm) {
    sub_ = lcm.subscribeFunction(channel, &Capture::onMessage, this);
  }
  ~Capture() { lcm_.unsubscribe(sub_); }
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  uint64_t count = 0;
  std::vector<uint8_t> last;

 private:
  static void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string&, Capture* self) {
    ++self->count;
    const auto* p = static_cast<const uint8_t*>(rbuf->data);
    self->last.assign(p, p + rbuf->data_size);
  }
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
};

struct Rig {
  lcm::LCM lcm{"memq://"};
  HalDescription desc = test::fakeDescription(4, 2);
  test::FakeJointHal backend;
  std::unique_ptr<LcmBridge> bridge;
  std::unique_ptr<LcmHal> hal;
  std::unique_ptr<Capture> states, commands;
  RobotState state;
  JointCommand command, applied;
  LcmHalCounters hal_before;
  LcmBridgeCounters bridge_before;
  int64_t writes_before = 0;

  void up() {
    if (!lcm.good()) oracleFailed(kTarget, "memq:// did not open");
    if (backend.init(desc) != HalStatus::Ok || backend.configure() != HalStatus::Ok)
      oracleFailed(kTarget, "the fake backend did not come up");
    LcmBridgeOptions bo;
    bo.lcm = &lcm;
    bridge = std::make_unique<LcmBridge>(backend, desc, bo);
    if (bridge->open() != HalStatus::Ok) oracleFailed(kTarget, "bridge open", bridge->lastError());
    LcmHalOptions ho;
    ho.lcm = &lcm;
    ho.session = 0x5e55'1011;
    // The bridge answers within the hook's call when it answers at all; a deactivate() it
    // refuses (a fuzzed session) would otherwise spin for the whole default timeout.
    ho.handshake_timeout_s = 0.02;
    ho.wait_hook = [this] { bridge->service(); };
    hal = std::make_unique<LcmHal>(ho);
    if (hal->init(desc) != HalStatus::Ok) oracleFailed(kTarget, "init", hal->lastError());
    if (hal->configure() != HalStatus::Ok) oracleFailed(kTarget, "configure", hal->lastError());
    state.resize(4, 2);
    command.resize(4);
    applied.resize(4);
    if (hal->activate() != HalStatus::Ok) oracleFailed(kTarget, "activate", hal->lastError());
    states = std::make_unique<Capture>(lcm, hal->stateChannel());
    commands = std::make_unique<Capture>(lcm, hal->commandChannel());
    hal_before = hal->counters();
    bridge_before = bridge->counters();
    writes_before = backend.writes();
    // One nominal exchange, so that both templates exist.
    write();
    bridge->service();
    read();
  }

  void read() {
    try {
      (void)hal->read(state);
    } catch (...) {
      oracleFailed(kTarget, "read() threw");
    }
    for (int j = 0; j < 4; ++j)
      if (state.joint_valid[j] && !(std::isfinite(state.joint_position[j]) && std::isfinite(state.joint_velocity[j]) &&
                                    std::isfinite(state.joint_torque[j])))
        oracleFailed(kTarget, "a joint read as valid has a non-finite value");
    for (const ForceTorqueSample& ft : state.force_torque)
      if (ft.valid && !(ft.force_sensor.allFinite() && ft.torque_sensor.allFinite()))
        oracleFailed(kTarget, "a valid F/T sample has a non-finite value");
    if (state.imu.valid && !(state.imu.angular_velocity_imu.allFinite() && state.imu.linear_acceleration_imu.allFinite()))
      oracleFailed(kTarget, "a valid IMU sample has a non-finite value");
    checkAccounting();
  }
  void write() {
    try {
      (void)hal->write(command, applied);
    } catch (...) {
      oracleFailed(kTarget, "write() threw");
    }
  }
  void service() {
    try {
      (void)bridge->service();
    } catch (...) {
      oracleFailed(kTarget, "the bridge's service() threw");
    }
    checkAccounting();
  }

  void checkAccounting() {
    // Commands the bridge accepted wait in its queue until its next period: receive()
    // takes in what has arrived and says how many wait.
    const int queued = bridge->receive();
    if (queued < 0) oracleFailed(kTarget, "the bridge's receive() failed after open()");
    const LcmHalCounters& h = hal->counters();
    const LcmBridgeCounters& g = bridge->counters();
    const uint64_t hal_seen = (h.states_accepted - hal_before.states_accepted) + (h.rejected() - hal_before.rejected()) +
                              (h.ignored_other_session - hal_before.ignored_other_session);
    if (hal_seen != states->count) oracleFailed(kTarget, "a state message not accounted for exactly once");
    const uint64_t bridge_seen =
        (g.commands_applied - bridge_before.commands_applied) + (g.commands_held - bridge_before.commands_held) +
        (g.commands_not_active - bridge_before.commands_not_active) +
        (g.requests_handled - bridge_before.requests_handled) + (g.queue_overflows - bridge_before.queue_overflows) +
        (g.rejected() - bridge_before.rejected()) + static_cast<uint64_t>(queued);
    if (bridge_seen != commands->count) oracleFailed(kTarget, "a command message not accounted for exactly once");
    const auto steps = static_cast<uint64_t>(backend.writes() - writes_before);
    if (steps != (g.commands_applied - bridge_before.commands_applied) + (g.commands_held - bridge_before.commands_held) +
                     (g.watchdog_hold_periods - bridge_before.watchdog_hold_periods) +
                     (g.commands_repeated - bridge_before.commands_repeated))
      oracleFailed(kTarget, "the backend stepped for something other than a command or the hold");
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Rig rig;
  rig.up();
  Bytes in(data, size);
  std::vector<uint8_t> msg;
  int ops = 0;
  while (!in.empty() && ops++ < 1024) {
    const uint8_t op = in.u8();
    const bool to_hal = (op & 0x80) != 0;
    const std::string& channel = to_hal ? rig.hal->stateChannel() : rig.hal->commandChannel();
    switch (op % 8) {
      case 0: {  // raw bytes
        size_t n = static_cast<size_t>(in.u8()) * 4 + (in.u8() % 4);
        const uint8_t* p = in.take(n);
        msg.assign(p, p + n);
        rig.lcm.publish(channel, msg.data(), static_cast<unsigned>(msg.size()));
        break;
      }
      case 1: {  // a real message with up to 8 bytes changed, then maybe cut or extended
        msg = to_hal ? rig.states->last : rig.commands->last;
        if (msg.empty()) break;
        const int changes = in.u8() % 9;
        for (int c = 0; c < changes; ++c) msg[in.u16() % msg.size()] = in.u8();
        const uint8_t cut = in.u8();
        if (cut & 1) msg.resize(in.u16() % (msg.size() + 16), cut);
        rig.lcm.publish(channel, msg.data(), static_cast<unsigned>(msg.size()));
        break;
      }
      case 2:
        // The state-triggered runner's path: wait (here without blocking) for the next
        // accepted state, then read exactly that one.
        if (op & 0x40) {
          try {
            (void)rig.hal->waitForState(0);
          } catch (...) {
            oracleFailed(kTarget, "waitForState() threw");
          }
        }
        rig.read();
        break;
      case 3: {
        softwalk::fuzz::fuzzCommand(in, rig.command);
        rig.write();
        break;
      }
      case 4: rig.service(); break;
      case 5: {  // a nominal tick
        rig.command.mode = ServoMode::Position;
        rig.command.position.setConstant(0.1);
        rig.command.velocity_ff.setZero();
        rig.command.torque_ff.setZero();
        rig.write();
        rig.service();
        rig.read();
        break;
      }
      case 6: {  // a real message again as it was (a duplicate, or old after others)
        msg = to_hal ? rig.states->last : rig.commands->last;
        if (!msg.empty()) rig.lcm.publish(channel, msg.data(), static_cast<unsigned>(msg.size()));
        break;
      }
      default:
        try {
          (void)rig.hal->deactivate();
        } catch (...) {
          oracleFailed(kTarget, "deactivate() threw");
        }
        rig.service();
        return 0;
    }
  }
  return 0;
}
