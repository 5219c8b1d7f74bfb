// softwalk_lcm_two_process: one side of the two-process LCM test (two_process_tcpq.sh).
//
//   softwalk_lcm_two_process bridge URL TICKS   the fake backend behind an LcmBridge, in the
//                                               loop a bridge process runs: wait on the LCM
//                                               fd until a command comes or the period's
//                                               deadline passes, then service()
//   softwalk_lcm_two_process host URL TICKS     an LcmHal: configure, activate, TICKS ticks
//                                               (each waits for the state of the command
//                                               before), then stops commanding so that the
//                                               bridge's watchdog holds, then deactivate
//
// The host checks every state: a new bridge sequence each tick, the echo of the command just
// sent, valid joints, and positions equal bit for bit to a local copy of the fake model fed
// the same commands; read() and write() allocate nothing in steady state (tcpq copies no
// message onto the heap), nor does the bridge's service(). Exit 0 when every check passed.
#include "fake_robot_hal.hpp"

#include "../alloc/alloc_counter.hpp"
#include "softwalk/hal/lcm_bridge.hpp"
#include "softwalk/hal/lcm_hal.hpp"

#include <poll.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace softwalk::hal::test {
namespace {

using Steady = std::chrono::steady_clock;
constexpr int kJoints = 6;
constexpr auto kPeriod = std::chrono::milliseconds(5);
constexpr int kWatchdogPeriods = 40;  // 200 ms: a loaded machine must not trip it mid-run

int failures = 0;
#define CHECK(cond, ...)                           \
  do {                                             \
    if (!(cond)) {                                 \
      ++failures;                                  \
      if (failures <= 20) {                        \
        std::fprintf(stderr, "host: FAIL %s: ", #cond); \
        std::fprintf(stderr, __VA_ARGS__);         \
        std::fprintf(stderr, "\n");                \
      }                                            \
    }                                              \
  } while (0)

bool waitReadable(int fd, int timeout_ms) {
  if (fd < 0) return false;
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

int runBridge(const std::string& url) {
  const HalDescription desc = fakeDescription(kJoints, 2);
  FakeJointHal backend;
  if (backend.init(desc) != HalStatus::Ok || backend.configure() != HalStatus::Ok) {
    std::fprintf(stderr, "bridge: backend: %s\n", backend.lastError());
    return 1;
  }
  LcmBridgeOptions options;
  options.lcm_url = url;
  options.watchdog_periods = kWatchdogPeriods;
  LcmBridge bridge(backend, desc, options);
  if (bridge.open() != HalStatus::Ok) {
    std::fprintf(stderr, "bridge: %s\n", bridge.lastError());
    return 1;
  }
  if (bridge.fileno() < 0) {
    // tcpq reconnects only when it publishes or handles: an idle bridge would wait forever.
    std::fprintf(stderr, "bridge: not connected to the LCM relay at %s\n", url.c_str());
    return 1;
  }
  std::printf("bridge: serving on %s\n", url.c_str());
  std::fflush(stdout);

  const auto give_up = Steady::now() + std::chrono::seconds(60);
  auto deadline = Steady::now() + kPeriod;
  bool was_active = false;
  int after_done = 0;
  std::size_t allocations = 0;  // in service(), once warm
  while (Steady::now() < give_up) {
    // service() counts one bridge period per call without a command (the watchdog), so it
    // runs only when a message is there or the deadline has passed; the timeout is rounded
    // up, or the last fraction of a millisecond would spin through many "periods".
    const auto left = deadline - Steady::now();
    if (left > Steady::duration::zero()) {
      const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left).count();
      if (!waitReadable(bridge.fileno(), static_cast<int>(ms)) && Steady::now() < deadline) continue;
    }
    int handled = 0;
    {
      softwalk::test::CountAllocations scope;
      handled = bridge.service();
      if (bridge.counters().commands_applied > 20) allocations += scope.count();
    }
    const auto now = Steady::now();
    // A message starts a new period; otherwise the call above was the deadline's.
    if (handled > 0 || now >= deadline) deadline = now + kPeriod;
    if (backend.lifecycleState() == LifecycleState::Active) was_active = true;
    if (was_active && backend.lifecycleState() == LifecycleState::Inactive &&
        bridge.counters().watchdog_trips > 0) {
      // The host deactivated at the end: answer anything late, then leave.
      if (++after_done > 40) break;
    }
  }
  const LcmBridgeCounters& c = bridge.counters();
  std::printf(
      "bridge: %llu commands applied, %llu held, %llu requests, %llu states, %llu refused, "
      "%llu watchdog trips, %lld backend steps, %zu allocations in service() once warm\n",
      static_cast<unsigned long long>(c.commands_applied), static_cast<unsigned long long>(c.commands_held),
      static_cast<unsigned long long>(c.requests_handled), static_cast<unsigned long long>(c.states_published),
      static_cast<unsigned long long>(c.rejected()), static_cast<unsigned long long>(c.watchdog_trips),
      static_cast<long long>(backend.writes()), allocations);
  return (was_active && after_done > 0 && c.rejected() == 0 && allocations == 0) ? 0 : 1;
}

int runHost(const std::string& url, int ticks) {
  const HalDescription desc = fakeDescription(kJoints, 2);
  LcmHalOptions options;
  options.lcm_url = url;
  options.handshake_timeout_s = 10.0;
  options.stale_ticks = 1;  // every read must find the state of the command before it
  options.echo_lag_tolerance = 0;
  LcmHal hal(options);
  const auto t0 = Steady::now();
  if (hal.init(desc) != HalStatus::Ok || hal.configure() != HalStatus::Ok) {
    std::fprintf(stderr, "host: %s\n", hal.lastError());
    return 1;
  }
  const auto t1 = Steady::now();
  if (hal.activate() != HalStatus::Ok) {
    std::fprintf(stderr, "host: %s\n", hal.lastError());
    return 1;
  }
  const auto t2 = Steady::now();
  using Ms = std::chrono::duration<double, std::milli>;
  std::printf("host: configured in %.1f ms, active in %.1f ms over %s (session %lld)\n",
              Ms(t1 - t0).count(), Ms(t2 - t1).count(), url.c_str(), static_cast<long long>(hal.session()));

  // The same model, fed the same commands, predicts every state bit for bit.
  FakeJointHal model;
  model.init(desc);
  model.configure();
  model.activate();

  RobotState state, predicted;
  state.resize(kJoints, 2);
  predicted.resize(kJoints, 2);
  JointCommand command, applied, model_applied;
  command.resize(kJoints);
  applied.resize(kJoints);
  model_applied.resize(kJoints);

  constexpr int kWarmup = 20;
  std::size_t allocations = 0;
  int64_t last_state_sequence = 0;
  double max_round_trip_ms = 0.0, first_round_trip_ms = 0.0;
  auto sent_at = Steady::now();
  for (int k = 0; k < ticks; ++k) {
    // The state answering the previous command (the first one answered activate()).
    if (k > 0) {
      CHECK(waitReadable(hal.fileno(), 2000), "tick %d: no state within 2 s", k);
      const double rtt = std::chrono::duration<double, std::milli>(Steady::now() - sent_at).count();
      max_round_trip_ms = std::max(max_round_trip_ms, rtt);
      if (k == 1) first_round_trip_ms = rtt;
    }
    HalStatus st;
    {
      softwalk::test::CountAllocations scope;
      st = hal.read(state);
      if (k >= kWarmup) allocations += scope.count();
    }
    CHECK(st == HalStatus::Ok, "tick %d: read: %s", k, hal.lastError());
    const LcmHalCounters& c = hal.counters();
    CHECK(c.last_echo == c.last_command_sequence, "tick %d: echo %lld, sent %lld", k,
          static_cast<long long>(c.last_echo), static_cast<long long>(c.last_command_sequence));
    if (k > 0)
      CHECK(c.last_state_sequence == last_state_sequence + 1, "tick %d: state sequence %lld after %lld", k,
            static_cast<long long>(c.last_state_sequence), static_cast<long long>(last_state_sequence));
    last_state_sequence = c.last_state_sequence;
    model.read(predicted);
    CHECK(state.joint_valid.all(), "tick %d: invalid joints", k);
    CHECK(state.joint_position == predicted.joint_position, "tick %d: positions differ from the model", k);
    CHECK(state.stamp_ns == predicted.stamp_ns, "tick %d: stamp %lld, model %lld", k,
          static_cast<long long>(state.stamp_ns), static_cast<long long>(predicted.stamp_ns));
    for (JointStatus s : state.joint_status) CHECK(s == JointStatus::Ok, "tick %d: status %s", k, toString(s));

    for (int i = 0; i < kJoints; ++i) command.position[i] = 0.5 * std::sin(0.02 * k * (i + 1));
    command.stamp_ns = state.stamp_ns;
    {
      softwalk::test::CountAllocations scope;
      st = hal.write(command, applied);
      if (k >= kWarmup) allocations += scope.count();
    }
    CHECK(st == HalStatus::Ok, "tick %d: write: %s", k, hal.lastError());
    sent_at = Steady::now();
    model.write(command, model_applied);
  }
  const LcmHalCounters c = hal.counters();
  CHECK(allocations == 0, "%zu allocations in read()/write() in steady state", allocations);
  CHECK(c.rejected() == 0 && c.stale_reads == 0 && c.late_states == 0,
        "refused %llu, stale %llu, late %llu", static_cast<unsigned long long>(c.rejected()),
        static_cast<unsigned long long>(c.stale_reads), static_cast<unsigned long long>(c.late_states));

  // Wait for the last command's state, then fall silent: the bridge's watchdog holds.
  CHECK(waitReadable(hal.fileno(), 2000), "no state for the last command");
  CHECK(hal.read(state) == HalStatus::Ok, "read: %s", hal.lastError());
  std::this_thread::sleep_for(kPeriod * (kWatchdogPeriods * 3));
  hal.read(state);
  CHECK(hal.bridgeWatchdogHold(), "the bridge's watchdog did not hold");
  for (JointStatus s : state.joint_status) CHECK(s == JointStatus::ServoHold, "status %s", toString(s));
  CHECK(hal.bridgeApplied().mode == ServoMode::DampedHold, "bridge applied mode %s",
        toString(hal.bridgeApplied().mode));

  const bool hold_seen = hal.bridgeWatchdogHold();
  CHECK(hal.deactivate() == HalStatus::Ok, "deactivate: %s", hal.lastError());
  std::printf("host: round trip (write to state) first %.2f ms, max %.2f ms\n", first_round_trip_ms,
              max_round_trip_ms);
  std::printf("host: %d ticks, %llu states accepted, %llu refused, %llu stale reads, echo lag %lld, "
              "%zu steady-state allocations, watchdog hold %s\n",
              ticks, static_cast<unsigned long long>(hal.counters().states_accepted),
              static_cast<unsigned long long>(hal.counters().rejected()),
              static_cast<unsigned long long>(hal.counters().stale_reads),
              static_cast<long long>(hal.counters().last_echo_lag), allocations,
              hold_seen ? "seen" : "NOT seen");
  if (failures > 0) std::fprintf(stderr, "host: %d checks failed\n", failures);
  return failures == 0 ? 0 : 1;
}

}  // namespace
}  // namespace softwalk::hal::test

int main(int argc, char** argv) {
  if (argc != 4 || (std::strcmp(argv[1], "bridge") != 0 && std::strcmp(argv[1], "host") != 0)) {
    std::fprintf(stderr, "usage: %s bridge|host LCM_URL TICKS\n", argv[0]);
    return 2;
  }
  const std::string url = argv[2];
  if (url.rfind("udpm", 0) == 0) {
    std::fprintf(stderr, "%s: no multicast in tests; use tcpq:// (or memq:// in one process)\n", argv[0]);
    return 2;
  }
  const int ticks = std::atoi(argv[3]);
  if (std::strcmp(argv[1], "bridge") == 0) return softwalk::hal::test::runBridge(url);
  return softwalk::hal::test::runHost(url, ticks);
}
