// The HRP-4 bus map (config/robots/hrp4/can_bus.yaml) against the bus budget of
// hal/can/PROTOCOL.md section 6, and the frame-length bound behind that budget.
#include "softwalk/hal/can/protocol.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace softwalk::hal::can {
namespace {

const std::string kConfigDir = SOFTWALK_CONFIG_DIR;

// ---- frame length: the real stuffed bit stream never exceeds the bound ------------------
// Bits of a base-format data frame from SOF to the end of the CRC field, before stuffing.
std::vector<int> unstuffedBits(const CanFrame& f) {
  std::vector<int> bits;
  auto push = [&bits](uint32_t value, int count) {
    for (int i = count - 1; i >= 0; --i) bits.push_back(static_cast<int>((value >> i) & 1u));
  };
  push(0, 1);          // SOF
  push(f.id, 11);
  push(0, 3);          // RTR, IDE, r0
  push(f.dlc, 4);
  for (int i = 0; i < f.dlc; ++i) push(f.data[i], 8);
  uint32_t crc = 0;    // CAN CRC-15, polynomial 0x4599
  for (int b : bits) {
    const int next = b ^ static_cast<int>((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFFu;
    if (next) crc ^= 0x4599u;
  }
  push(crc, 15);
  return bits;
}

int stuffedFrameBits(const CanFrame& f) {
  const std::vector<int> bits = unstuffedBits(f);
  int stuff = 0;
  int run = 0;
  int last = -1;
  for (int b : bits) {
    if (b == last) {
      ++run;
    } else {
      run = 1;
      last = b;
    }
    if (run == 5) {  // a stuff bit of the opposite value starts the next run
      ++stuff;
      last = 1 - b;
      run = 1;
    }
  }
  return static_cast<int>(bits.size()) + stuff + 13;  // + CRC delim, ACK, ACK delim, EOF, IFS
}

TEST(CanBusBudget, FrameBoundIsTheClassicWorstCase) {
  // Davis, Burns, Bril, Lukkien (2007): 55 + 10 n bit times for an 11-bit ID.
  for (int n = 0; n <= 8; ++n) EXPECT_EQ(worstCaseFrameBits(n), 55 + 10 * n) << n;
}

TEST(CanBusBudget, RealFramesStayWithinTheBound) {
  std::mt19937 rng(5);
  int longest = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    CanFrame f;
    f.id = rng() & 0x7FFu;
    f.dlc = 8;
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    const int bits = stuffedFrameBits(f);
    EXPECT_LE(bits, worstCaseFrameBits(8));
    longest = std::max(longest, bits);
  }
  // A run-heavy payload (all zeros after a zero ID) comes close to the bound.
  CanFrame zeros;
  zeros.id = 0;
  zeros.dlc = 8;
  EXPECT_LE(stuffedFrameBits(zeros), worstCaseFrameBits(8));
  EXPECT_GT(stuffedFrameBits(zeros), 111 + 10);
  EXPECT_GE(longest, 111);
}

// ---- the HRP-4 map ---------------------------------------------------------------------
std::vector<std::string> urdfRevoluteJoints() {
  std::ifstream in(kConfigDir + "/robots/hrp4/hrp4.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::regex re("<joint\\s+name=\"([^\"]+)\"\\s+type=\"(revolute|continuous)\"");
  std::vector<std::string> names;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    names.push_back((*it)[1]);
  }
  return names;
}

struct BusLoad {
  int joints = 0;
  double bits_per_tick = 0.0;
};

TEST(CanBusBudget, Hrp4MapCoversEveryJointOnceAndKeepsEachBusUnderTheLimit) {
  const YAML::Node cfg = YAML::LoadFile(kConfigDir + "/robots/hrp4/can_bus.yaml");
  const double bitrate = cfg["bitrate_bps"].as<double>();
  const double rate = cfg["control_rate_hz"].as<double>();
  const double divider = cfg["slow_feedback_divider"].as<double>();
  const double heartbeat_per_tick = 1.0 / (cfg["heartbeat_period_s"].as<double>() * rate);
  const double max_load = cfg["max_bus_load"].as<double>();
  ASSERT_DOUBLE_EQ(max_load, 0.70);
  ASSERT_EQ(cfg["protocol_version"].as<int>(), kProtocolVersion);

  const double frame = worstCaseFrameBits(8);
  // Per tick: command + feedback, slow feedback 1/divider, heartbeat.
  const double joint_bits = 2.0 * frame + frame / divider + frame * heartbeat_per_tick;
  // Per tick and bus: SYNC, and one configuration request + response kept in reserve.
  const double bus_bits = worstCaseFrameBits(2) + 2.0 * frame;

  std::map<std::string, BusLoad> buses;
  for (const auto& b : cfg["buses"]) {
    buses[b.first.as<std::string>()].bits_per_tick = bus_bits;
  }
  std::map<std::string, std::set<int>> nodes_on_bus;
  std::set<std::string> mapped;
  for (const auto& j : cfg["joints"]) {
    const std::string name = j.first.as<std::string>();
    const std::string bus = j.second["bus"].as<std::string>();
    const int node = j.second["node"].as<int>();
    ASSERT_TRUE(buses.count(bus)) << name << " on unknown bus " << bus;
    EXPECT_TRUE(node >= kMinNode && node <= kMaxNode) << name;
    EXPECT_TRUE(nodes_on_bus[bus].insert(node).second) << "node " << node << " twice on " << bus;
    EXPECT_TRUE(mapped.insert(name).second) << name << " twice";
    buses[bus].joints += 1;
    buses[bus].bits_per_tick += joint_bits;
  }
  for (const auto& s : cfg["sensors"]) {
    const std::string kind = s.second["kind"].as<std::string>();
    const std::string bus = s.second["bus"].as<std::string>();
    const int node = s.second["node"].as<int>();
    ASSERT_TRUE(buses.count(bus));
    EXPECT_TRUE(nodes_on_bus[bus].insert(node).second) << "sensor node " << node << " on " << bus;
    ASSERT_TRUE(kind == "force_torque" || kind == "imu") << kind;
    const int frames = kind == "imu" ? 3 : 2;
    buses[bus].bits_per_tick += frames * frame + frame * heartbeat_per_tick;
  }

  const std::vector<std::string> urdf = urdfRevoluteJoints();
  ASSERT_EQ(urdf.size(), 30u);
  EXPECT_EQ(mapped, std::set<std::string>(urdf.begin(), urdf.end()));

  for (const auto& [name, load] : buses) {
    const double fraction = load.bits_per_tick * rate / bitrate;
    EXPECT_LE(fraction, max_load) << name << " with " << load.joints << " joints";
    std::printf("[ budget ] %s: %d joints, %.1f bit/tick, load %.1f %%\n", name.c_str(),
                load.joints, load.bits_per_tick, 100.0 * fraction);
  }

  // The document's claim: 9 joints is the most one bus carries at this rate.
  const auto load_of = [&](int n) { return (bus_bits + n * joint_bits) * rate / bitrate; };
  EXPECT_LE(load_of(9), max_load);
  EXPECT_GT(load_of(10), max_load);
  EXPECT_GT((worstCaseFrameBits(2) + 10 * joint_bits) * rate / bitrate, max_load);  // even without the reserve
}

}  // namespace
}  // namespace softwalk::hal::can
