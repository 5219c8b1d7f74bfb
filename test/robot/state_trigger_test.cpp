// The state trigger of softwalk-robot's `pacing.mode: state_triggered`: one tick per state
// that arrives, at its arrival, whatever the intervals; a missed state at the deadline and
// then one per period of silence, never in a burst; a backlog served one state per tick;
// the statistics. Exact, on a fake clock and a scripted source.
#include "realtime.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <stdexcept>
#include <vector>

namespace {

using softwalk::robot::PacerClock;
using softwalk::robot::StateSource;
using softwalk::robot::StateTrigger;
using softwalk::robot::Trigger;

constexpr int64_t kPeriod = 5'000'000;    // 5 ms
constexpr int64_t kDeadline = 7'500'000;  // 1.5 periods, the runner's default

class FakeClock final : public PacerClock {
 public:
  int64_t now = 987'654'321'000;
  int64_t nowNs() override { return now; }
  void sleepUntilNs(int64_t t_ns) override {
    if (t_ns > now) now = t_ns;
  }
};

/// States arrive at scripted absolute times; a wait advances the fake clock to the arrival
/// or by the timeout, as a blocking poll would.
class ScriptedSource final : public StateSource {
 public:
  explicit ScriptedSource(FakeClock& clock) : clock_(clock) {}
  std::deque<int64_t> arrivals;   // absolute times, increasing
  std::vector<int64_t> timeouts;  // every timeout asked
  bool error = false;

  Wait waitForState(int64_t timeout_ns) override {
    timeouts.push_back(timeout_ns);
    if (error) return Wait::Error;
    const int64_t until = clock_.now + std::max<int64_t>(timeout_ns, 0);
    if (!arrivals.empty() && arrivals.front() <= until) {
      clock_.now = std::max(clock_.now, arrivals.front());
      arrivals.pop_front();
      return Wait::Arrived;
    }
    clock_.now = until;
    return Wait::Timeout;
  }

 private:
  FakeClock& clock_;
};

struct Tick {
  Trigger why;
  int64_t at;  // when the tick started
};

/// One tick of `work_ns`.
Tick tick(StateTrigger& trigger, FakeClock& clock, int64_t work_ns = 400'000) {
  const Trigger why = trigger.waitForTrigger();
  const int64_t at = clock.now;
  clock.now += work_ns;
  trigger.tickDone();
  return {why, at};
}

TEST(StateTrigger, TicksOncePerStateAtItsArrivalWhateverTheIntervals) {
  FakeClock clock;
  ScriptedSource source(clock);
  StateTrigger trigger(source, kPeriod, kDeadline, 1000, &clock);
  trigger.start();
  const int64_t t0 = clock.now;
  // The activation state is there at start; then intervals from 1 to 7 ms (all shorter than
  // the deadline), as a bridge on a loaded machine sends them.
  const std::vector<int64_t> gaps_us = {5000, 3100, 6900, 5000, 1000, 7000, 4200, 5800, 5000, 2500, 7400, 5000};
  std::vector<int64_t> expected = {t0};
  for (int64_t g : gaps_us) expected.push_back(expected.back() + g * 1000);
  source.arrivals.assign(expected.begin(), expected.end());

  for (size_t k = 0; k < expected.size(); ++k) {
    const Tick t = tick(trigger, clock);
    EXPECT_EQ(t.why, Trigger::State) << "tick " << k;
    EXPECT_EQ(t.at, expected[k]) << "tick " << k << ": not released by its state's arrival";
  }
  EXPECT_EQ(trigger.ticks(), static_cast<int64_t>(expected.size()));
  EXPECT_EQ(trigger.states(), static_cast<int64_t>(expected.size()));
  EXPECT_EQ(trigger.missedStates(), 0);
  const auto s = trigger.stats();
  EXPECT_DOUBLE_EQ(s.interval_max_us, 7400.0);
  EXPECT_EQ(s.interval_max_tick, 11);  // the tick of the state that ended it
  EXPECT_DOUBLE_EQ(s.interval_median_us, 5000.0);
  EXPECT_DOUBLE_EQ(s.work_max_us, 400.0);
  EXPECT_EQ(s.overruns, 0);
  // Each wait was for the deadline after the last state, less the work since.
  for (size_t k = 1; k < source.timeouts.size(); ++k) EXPECT_EQ(source.timeouts[k], kDeadline - 400'000) << k;
}

TEST(StateTrigger, ASilenceMissesAtTheDeadlineThenOncePerPeriod) {
  FakeClock clock;
  ScriptedSource source(clock);
  StateTrigger trigger(source, kPeriod, kDeadline, 1000, &clock);
  trigger.start();
  const int64_t t0 = clock.now;
  // A state at t0, then nothing for 22 ms, then the periods again.
  source.arrivals = {t0, t0 + 22'000'000, t0 + 27'000'000};
  EXPECT_EQ(tick(trigger, clock).why, Trigger::State);
  const Tick m1 = tick(trigger, clock), m2 = tick(trigger, clock), m3 = tick(trigger, clock);
  EXPECT_EQ(m1.why, Trigger::Missed);
  EXPECT_EQ(m2.why, Trigger::Missed);
  EXPECT_EQ(m3.why, Trigger::Missed);
  EXPECT_EQ(m1.at, t0 + kDeadline);
  EXPECT_EQ(m2.at, t0 + kDeadline + kPeriod);
  EXPECT_EQ(m3.at, t0 + kDeadline + 2 * kPeriod);
  const Tick back = tick(trigger, clock);
  EXPECT_EQ(back.why, Trigger::State);
  EXPECT_EQ(back.at, t0 + 22'000'000);
  EXPECT_EQ(tick(trigger, clock).at, t0 + 27'000'000);
  EXPECT_EQ(trigger.ticks(), 6);
  EXPECT_EQ(trigger.states(), 3);
  EXPECT_EQ(trigger.missedStates(), 3);
  EXPECT_EQ(trigger.longestMissRun(), 3);
  EXPECT_DOUBLE_EQ(trigger.stats().interval_max_us, 22'000.0);

  // A second, shorter silence: the run counter restarts, the longest run stays.
  source.arrivals = {clock.now + 9'000'000};
  EXPECT_EQ(tick(trigger, clock).why, Trigger::Missed);
  EXPECT_EQ(tick(trigger, clock).why, Trigger::State);
  EXPECT_EQ(trigger.missedStates(), 4);
  EXPECT_EQ(trigger.longestMissRun(), 3);
}

TEST(StateTrigger, ABacklogIsServedOneStatePerTickWithoutMisses) {
  FakeClock clock;
  ScriptedSource source(clock);
  StateTrigger trigger(source, kPeriod, kDeadline, 1000, &clock);
  trigger.start();
  const int64_t t0 = clock.now;
  source.arrivals = {t0, t0 + 5'000'000, t0 + 10'000'000, t0 + 15'000'000, t0 + 20'000'000, t0 + 25'000'000};
  EXPECT_EQ(tick(trigger, clock).why, Trigger::State);
  // This process is descheduled for 22 ms during the next tick: four states wait after it.
  const Tick slow = tick(trigger, clock, 22'000'000);
  EXPECT_EQ(slow.why, Trigger::State);
  const int64_t behind = clock.now;  // t0 + 27 ms: the states of 10, 15, 20 and 25 ms wait
  for (int k = 0; k < 4; ++k) {
    const Tick t = tick(trigger, clock, 300'000);
    EXPECT_EQ(t.why, Trigger::State) << "a queued state must not count as missed";
    EXPECT_EQ(t.at, behind + k * 300'000) << "queued states are served at once, back to back";
  }
  EXPECT_EQ(trigger.states(), 6);
  EXPECT_EQ(trigger.missedStates(), 0);
  EXPECT_EQ(trigger.overruns(), 1);  // the 22 ms tick
  EXPECT_EQ(trigger.stats().work_max_tick, 1);
}

TEST(StateTrigger, MissesAfterAStallComeOnePerPeriodNotInABurst) {
  FakeClock clock;
  ScriptedSource source(clock);
  StateTrigger trigger(source, kPeriod, kDeadline, 1000, &clock);
  trigger.start();
  const int64_t t0 = clock.now;
  source.arrivals = {t0};
  tick(trigger, clock, 50'000'000);  // 50 ms of work, no state meanwhile or after
  const Tick m1 = tick(trigger, clock), m2 = tick(trigger, clock);
  EXPECT_EQ(m1.why, Trigger::Missed);
  EXPECT_EQ(m1.at, t0 + 50'000'000);  // the deadline had passed: at once
  EXPECT_EQ(m2.why, Trigger::Missed);
  EXPECT_EQ(m2.at, m1.at + kPeriod);  // then a period later, not the skipped deadlines at once
}

TEST(StateTrigger, ASourceErrorIsReportedAndRejectsBadTiming) {
  FakeClock clock;
  ScriptedSource source(clock);
  StateTrigger trigger(source, kPeriod, kDeadline, 10, &clock);
  trigger.start();
  source.error = true;
  EXPECT_EQ(trigger.waitForTrigger(), Trigger::Error);
  EXPECT_THROW(StateTrigger(source, kPeriod, kPeriod - 1, 10, &clock), std::invalid_argument);
  EXPECT_THROW(StateTrigger(source, 0, kDeadline, 10, &clock), std::invalid_argument);
}

}  // namespace
