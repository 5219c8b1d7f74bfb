// softwalk-robot's state-triggered loop against the LCM HAL: the runner's StateTrigger on
// LcmStateSource, with a fake bridge on another thread publishing states over memq at an
// irregular rate (bursts, jitter, silences longer than the deadline). Each published state
// releases exactly one tick and that tick reads exactly that state, in order, none skipped;
// each silence gives missed ticks that read the last state again (and the HAL then reports
// it stale), never more than one per period.
#include "lcm_rig.hpp"
#include "lcm_state_source.hpp"
#include "realtime.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace softwalk::hal::test {
namespace {

using robot::LcmStateSource;
using robot::StateTrigger;
using robot::Trigger;
using softwalk_lcm::hal_state_t;

constexpr int64_t kPeriod = 5'000'000;
constexpr int64_t kDeadline = 7'500'000;

struct TickRecord {
  Trigger why;
  int64_t stamp_ns;
  bool joints_valid;
};

TEST(StateTriggerLcm, EachStateReleasesOneTickAndASilenceGivesMissedTicks) {
  Rig r;
  RawCapture captured(r.lcm, "SOFTWALK_HAL_STATE");
  ASSERT_NO_FATAL_FAILURE(r.start());
  ASSERT_FALSE(captured.messages().empty());
  // From here the bridge is never serviced: the publisher thread stands for it, sending the
  // last real state with new sequence numbers and stamps. (LCM is thread-safe; the bridge's
  // handler runs only on this thread, which dispatches.)
  const hal_state_t base = decode<hal_state_t>(captured.last());
  ASSERT_EQ(r.state.stamp_ns, base.stamp_ns);
  // Gaps before each state [ms]: jitter within the deadline, a burst (0), and two silences of
  // 30 ms (about five missed ticks each).
  const std::vector<int> gaps_ms = {5, 3, 7, 5, 1, 6, 0, 0, 0, 0, 5, 30, 5, 2, 6, 5, 4, 30, 5, 5, 0, 0, 5, 5};
  const int n = static_cast<int>(gaps_ms.size());
  std::atomic<bool> done{false};
  std::thread bridge([&] {
    hal_state_t m = base;
    for (int i = 1; i <= n; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(gaps_ms[static_cast<size_t>(i - 1)]));
      m.sequence = base.sequence + i;
      m.stamp_ns = base.stamp_ns + i * kPeriod;
      m.utime = m.stamp_ns / 1000;
      for (auto& s : m.joint_stamp_ns) s = m.stamp_ns;
      for (auto& s : m.ft_stamp_ns) s = m.stamp_ns;
      m.imu_stamp_ns = m.stamp_ns;
      r.lcm.publish("SOFTWALK_HAL_STATE", &m);
    }
    done = true;
  });

  LcmStateSource source(*r.hal);
  StateTrigger trigger(source, kPeriod, kDeadline, 4096);
  const uint64_t accepted_before = r.hal->counters().states_accepted;
  const auto t0 = std::chrono::steady_clock::now();
  trigger.start();
  std::vector<TickRecord> ticks;
  // Until every state was ticked on, or a bound far beyond the script's 0.2 s.
  while (trigger.states() < n && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    const Trigger why = trigger.waitForTrigger();
    ASSERT_NE(why, Trigger::Error) << r.hal->lastError();
    ASSERT_EQ(r.hal->read(r.state), HalStatus::Ok) << r.hal->lastError();
    ticks.push_back({why, r.state.stamp_ns, r.state.joint_valid.all()});
    ASSERT_EQ(r.hal->write(r.command, r.applied), HalStatus::Ok);
    trigger.tickDone();
  }
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  bridge.join();
  ASSERT_TRUE(done);

  // One tick per state, reading that state: the stamps step by one period, none skipped
  // (the burst included), none read twice.
  ASSERT_EQ(trigger.states(), n);
  EXPECT_EQ(r.hal->counters().states_accepted - accepted_before, static_cast<uint64_t>(n));
  int64_t expected_stamp = base.stamp_ns;
  int misses_in_a_row = 0;
  for (size_t k = 0; k < ticks.size(); ++k) {
    if (ticks[k].why == Trigger::State) {
      expected_stamp += kPeriod;
      EXPECT_EQ(ticks[k].stamp_ns, expected_stamp) << "tick " << k;
      EXPECT_TRUE(ticks[k].joints_valid) << "tick " << k;
      misses_in_a_row = 0;
    } else {
      // A missed state: the tick ran on the last state; from the HAL's stale_ticks (2) on
      // the joints are reported invalid.
      EXPECT_EQ(ticks[k].stamp_ns, expected_stamp) << "tick " << k;
      ++misses_in_a_row;
      if (misses_in_a_row >= 2) {
        EXPECT_FALSE(ticks[k].joints_valid) << "tick " << k;
      }
    }
  }
  EXPECT_EQ(static_cast<int64_t>(ticks.size()), trigger.ticks());
  EXPECT_EQ(trigger.ticks(), trigger.states() + trigger.missedStates());
  // Each 30 ms silence outlasts the 7.5 ms deadline and then some periods: at least two
  // misses each (a slow machine only lengthens the silences)...
  EXPECT_GE(trigger.missedStates(), 4);
  EXPECT_GE(trigger.longestMissRun(), 2);
  EXPECT_GT(r.hal->counters().stale_reads, 0u);
  // ...and never more than one miss per period of the whole run (no spinning, no bursts).
  EXPECT_LE(trigger.missedStates(),
            std::chrono::duration_cast<std::chrono::nanoseconds>(elapsed).count() / kPeriod);
  EXPECT_GE(trigger.stats().interval_max_us, 30'000.0);
}

}  // namespace
}  // namespace softwalk::hal::test
