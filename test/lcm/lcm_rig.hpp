// The LCM HAL and its bridge in one process over memq, around the fake backend, driven in
// lockstep the way a single-threaded harness drives them: read, write, service.
#pragma once

#include "fake_robot_hal.hpp"

#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace softwalk::hal::test {

/// Keeps the raw bytes of every message on one channel (what was really sent).
class RawCapture {
 public:
  RawCapture(lcm::LCM& lcm, const std::string& channel) : lcm_(lcm) {
    sub_ = lcm.subscribeFunction(channel, &RawCapture::onMessage, this);
  }
  ~RawCapture() { lcm_.unsubscribe(sub_); }
  RawCapture(const RawCapture&) = delete;
  RawCapture& operator=(const RawCapture&) = delete;

  const std::vector<std::vector<uint8_t>>& messages() const { return messages_; }
  const std::vector<uint8_t>& last() const { return messages_.back(); }

 private:
  static void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string&, RawCapture* self) {
    const auto* p = static_cast<const uint8_t*>(rbuf->data);
    self->messages_.emplace_back(p, p + rbuf->data_size);
  }
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
  std::vector<std::vector<uint8_t>> messages_;
};

template <typename Message>
std::vector<uint8_t> encode(const Message& m) {
  std::vector<uint8_t> out(static_cast<size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(out.data(), 0, static_cast<int>(out.size())), static_cast<int>(out.size()));
  return out;
}

template <typename Message>
Message decode(const std::vector<uint8_t>& bytes) {
  Message m;
  EXPECT_EQ(m.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  return m;
}

/// Writes a big-endian int32 at `offset` (e.g. a lying num_joints at byte 24).
inline void patchInt32(std::vector<uint8_t>& bytes, size_t offset, int32_t value) {
  uint32_t v;
  std::memcpy(&v, &value, 4);
  for (int i = 0; i < 4; ++i) bytes[offset + static_cast<size_t>(i)] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

constexpr int64_t kTestSession = 0x5e55'1011;

struct Rig {
  explicit Rig(int joints = 4, int ft = 2) : desc(fakeDescription(joints, ft)) {}

  LcmHalOptions halOptions() {
    LcmHalOptions o;
    o.lcm = &lcm;
    o.session = kTestSession;
    o.handshake_timeout_s = 1.0;
    o.wait_hook = [this] {
      if (bridge) bridge->service();
    };
    return o;
  }
  LcmBridgeOptions bridgeOptions() {
    LcmBridgeOptions o;
    o.lcm = &lcm;
    return o;
  }

  /// Backend configured, bridge open, HAL configured and (if `activate`) active.
  void start(LcmHalOptions hal_options, LcmBridgeOptions bridge_options, bool activate = true) {
    ASSERT_EQ(backend.init(desc), HalStatus::Ok);
    ASSERT_EQ(backend.configure(), HalStatus::Ok);
    bridge = std::make_unique<LcmBridge>(backend, desc, std::move(bridge_options));
    ASSERT_EQ(bridge->open(), HalStatus::Ok) << bridge->lastError();
    hal = std::make_unique<LcmHal>(std::move(hal_options));
    ASSERT_EQ(hal->init(desc), HalStatus::Ok) << hal->lastError();
    ASSERT_EQ(hal->configure(), HalStatus::Ok) << hal->lastError();
    state.resize(static_cast<int>(desc.joint_names.size()), static_cast<int>(desc.ft_sensor_frames.size()));
    command.resize(static_cast<int>(desc.joint_names.size()));
    applied.resize(static_cast<int>(desc.joint_names.size()));
    if (activate) {
      ASSERT_EQ(hal->activate(), HalStatus::Ok) << hal->lastError();
      ASSERT_EQ(backend.lifecycleState(), LifecycleState::Active);
      ASSERT_EQ(hal->read(state), HalStatus::Ok) << hal->lastError();
      command.position = state.joint_position;  // hold where the robot is
    }
  }
  void start() { start(halOptions(), bridgeOptions()); }

  /// The rest of one lockstep tick after a read: write, then the bridge's period.
  void writeAndService() {
    ASSERT_EQ(hal->write(command, applied), HalStatus::Ok) << hal->lastError();
    bridge->service();
  }
  /// One tick: write (the read was the previous tick's), service, read.
  void tick() {
    ASSERT_NO_FATAL_FAILURE(writeAndService());
    ASSERT_EQ(hal->read(state), HalStatus::Ok) << hal->lastError();
  }

  lcm::LCM lcm{"memq://"};
  HalDescription desc;
  FakeJointHal backend;
  std::unique_ptr<LcmBridge> bridge;
  std::unique_ptr<LcmHal> hal;
  RobotState state;
  JointCommand command, applied;
};

}  // namespace softwalk::hal::test
