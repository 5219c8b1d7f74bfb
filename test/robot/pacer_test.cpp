// The absolute-time pacer: the release grid, overrun counting, the catch-up policy (serve
// the latest passed release, skip the older ones, never burst) and the statistics. The
// logic is checked exactly on a fake clock; one test on the real clock checks only what a
// slow shared machine cannot break (never faster than the grid, releases on the grid).
#include "realtime.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace {

using softwalk::robot::MonotonicClock;
using softwalk::robot::Pacer;
using softwalk::robot::PacerClock;

constexpr int64_t kPeriod = 5'000'000;  // 5 ms, HRP-4's control period

/// Time stands still except when the pacer sleeps or the test says the work took time.
class FakeClock final : public PacerClock {
 public:
  int64_t now = 123'456'789'000;  // far from zero: nothing may assume t0 = 0
  std::vector<int64_t> sleeps;    // every deadline the pacer slept to

  int64_t nowNs() override { return now; }
  void sleepUntilNs(int64_t t_ns) override {
    sleeps.push_back(t_ns);
    if (t_ns > now) now = t_ns;
  }
};

/// One tick whose work takes `work_ns`; returns the release the pacer served.
int64_t tick(Pacer& pacer, FakeClock& clock, int64_t work_ns) {
  const int64_t release = pacer.waitForRelease();
  clock.now += work_ns;
  pacer.tickDone();
  return release;
}

TEST(Pacer, ReleasesStepByExactlyOnePeriodAndTheWakeUpIsOnTheRelease) {
  FakeClock clock;
  Pacer pacer(kPeriod, 1000, &clock);
  pacer.start();
  const int64_t t0 = clock.now;
  int64_t previous = 0;
  for (int k = 0; k < 500; ++k) {
    const int64_t wake_before = clock.now;
    const int64_t release = tick(pacer, clock, 1'000'000);
    EXPECT_EQ(release, t0 + k * kPeriod) << "tick " << k;
    if (k > 0) {
      EXPECT_EQ(release - previous, kPeriod) << "tick " << k;
    }
    EXPECT_GE(release, wake_before);
    previous = release;
  }
  // Absolute deadlines: the pacer slept to each release, not for a duration.
  ASSERT_EQ(clock.sleeps.size(), 500u);
  for (size_t k = 0; k < clock.sleeps.size(); ++k) {
    EXPECT_EQ(clock.sleeps[k], t0 + static_cast<int64_t>(k) * kPeriod);
  }
  EXPECT_EQ(pacer.ticks(), 500);
  EXPECT_EQ(pacer.overruns(), 0);
  EXPECT_EQ(pacer.missedPeriods(), 0);
  EXPECT_EQ(pacer.latenessMaxUs(), 0.0);
  // N ticks end N - 1 periods plus one tick's work after the start.
  EXPECT_EQ(clock.now - t0, 499 * kPeriod + 1'000'000);
}

TEST(Pacer, ALongTickCountsOneOverrunSkipsTheMissedPeriodsAndDoesNotBurst) {
  FakeClock clock;
  Pacer pacer(kPeriod, 1000, &clock);
  pacer.start();
  const int64_t t0 = clock.now;
  for (int k = 0; k < 10; ++k) tick(pacer, clock, 1'000'000);
  // Tick 10 is released at t0 + 10 T and works for 3.5 T: releases 11, 12 and 13 pass.
  EXPECT_EQ(tick(pacer, clock, 3 * kPeriod + kPeriod / 2), t0 + 10 * kPeriod);
  EXPECT_EQ(pacer.overruns(), 1);
  EXPECT_EQ(pacer.missedPeriods(), 2);  // 11 and 12 skipped, 13 served at once
  // The latest passed release is served without sleeping, late by 0.5 T ...
  const int64_t end_of_long_tick = clock.now;
  EXPECT_EQ(pacer.releaseNs(), t0 + 13 * kPeriod);
  EXPECT_EQ(tick(pacer, clock, 1'000'000), t0 + 13 * kPeriod);
  EXPECT_DOUBLE_EQ(pacer.latenessMaxUs(), 1e-3 * static_cast<double>(end_of_long_tick - (t0 + 13 * kPeriod)));
  // ... and then the grid again: one tick per period, no catch-up burst.
  for (int k = 14; k < 40; ++k) {
    const int64_t before = clock.now;
    const int64_t release = tick(pacer, clock, 1'000'000);
    EXPECT_EQ(release, t0 + k * kPeriod) << "tick at release " << k;
    EXPECT_GE(release, before) << "a tick started before its release (a burst)";
  }
  EXPECT_EQ(pacer.overruns(), 1);
  EXPECT_EQ(pacer.missedPeriods(), 2);
  EXPECT_EQ(pacer.ticks(), 10 + 1 + 1 + 26);
}

TEST(Pacer, AnOverrunShorterThanAPeriodLosesNoPeriod) {
  FakeClock clock;
  Pacer pacer(kPeriod, 100, &clock);
  pacer.start();
  const int64_t t0 = clock.now;
  tick(pacer, clock, kPeriod + kPeriod / 5);  // ends 0.2 T after its deadline
  EXPECT_EQ(pacer.overruns(), 1);
  EXPECT_EQ(pacer.missedPeriods(), 0);
  EXPECT_EQ(tick(pacer, clock, 1000), t0 + kPeriod);  // served at once, late
  EXPECT_EQ(tick(pacer, clock, 1000), t0 + 2 * kPeriod);
  EXPECT_EQ(pacer.overruns(), 1);
}

TEST(Pacer, WorkEndingExactlyAtTheDeadlineIsNotAnOverrun) {
  FakeClock clock;
  Pacer pacer(kPeriod, 100, &clock);
  pacer.start();
  const int64_t t0 = clock.now;
  tick(pacer, clock, kPeriod);
  EXPECT_EQ(pacer.overruns(), 0);
  tick(pacer, clock, kPeriod + 1);
  EXPECT_EQ(pacer.overruns(), 1);
  EXPECT_EQ(pacer.missedPeriods(), 0);
  EXPECT_EQ(pacer.releaseNs(), t0 + 2 * kPeriod);
}

TEST(Pacer, ALateWakeUpIsLatenessAndAnOverrunOnlyIfTheWorkEndsLate) {
  // The sleep returns 2 ms late (preemption): lateness, but the work still fits.
  class LateClock final : public PacerClock {
   public:
    int64_t now = 0;
    int64_t nowNs() override { return now; }
    void sleepUntilNs(int64_t t_ns) override { now = std::max(now, t_ns + 2'000'000); }
  } clock;
  Pacer pacer(kPeriod, 100, &clock);
  pacer.start();
  for (int k = 0; k < 10; ++k) {
    pacer.waitForRelease();
    clock.now += 1'000'000;
    pacer.tickDone();
  }
  EXPECT_EQ(pacer.overruns(), 0);
  EXPECT_DOUBLE_EQ(pacer.stats().lateness_median_us, 2000.0);
  EXPECT_DOUBLE_EQ(pacer.stats().lateness_max_us, 2000.0);
}

TEST(Pacer, StatisticsAreTheMedianAndMaximumOfTheTicks) {
  FakeClock clock;
  Pacer pacer(kPeriod, 1000, &clock);
  pacer.start();
  // Work 100, 200, ..., 900 us in a scrambled order: median 500 us, max 900 us at tick 3.
  for (int us : {300, 100, 700, 900, 500, 200, 800, 400, 600}) tick(pacer, clock, us * 1000LL);
  const auto s = pacer.stats();
  EXPECT_EQ(s.ticks, 9);
  EXPECT_DOUBLE_EQ(s.work_median_us, 500.0);
  EXPECT_DOUBLE_EQ(s.work_max_us, 900.0);
  EXPECT_EQ(s.work_max_tick, 3);
  EXPECT_DOUBLE_EQ(s.lateness_max_us, 0.0);
}

TEST(Pacer, MediansCoverTheLastCapacityTicksMaximaTheWholeRun) {
  FakeClock clock;
  Pacer pacer(kPeriod, 10, &clock);
  pacer.start();
  tick(pacer, clock, 4'000'000);                            // the maximum, early
  for (int k = 0; k < 50; ++k) tick(pacer, clock, 1'000'000);  // then 1 ms ticks only
  const auto s = pacer.stats();
  EXPECT_EQ(s.ticks, 51);
  EXPECT_DOUBLE_EQ(s.work_median_us, 1000.0);
  EXPECT_DOUBLE_EQ(s.work_max_us, 4000.0);
  EXPECT_EQ(s.work_max_tick, 0);
}

TEST(Pacer, RejectsANonPositivePeriod) {
  EXPECT_THROW(Pacer(0, 10), std::invalid_argument);
  EXPECT_THROW(Pacer(-5, 10), std::invalid_argument);
}

TEST(Pacer, RealClockNeverRunsAheadOfTheGrid) {
  // 2 ms ticks with almost no work. A loaded machine may make ticks late, never early: N
  // ticks cannot end before N - 1 periods, and every release is on the grid.
  MonotonicClock clock;
  constexpr int64_t period = 2'000'000;
  constexpr int n = 100;
  Pacer pacer(period, n, &clock);
  pacer.start();
  const int64_t t0 = pacer.releaseNs();
  int64_t previous = t0 - period;
  for (int k = 0; k < n; ++k) {
    const int64_t release = pacer.waitForRelease();
    EXPECT_GE(clock.nowNs(), release);
    EXPECT_EQ((release - t0) % period, 0) << "tick " << k;
    EXPECT_GE(release - previous, period) << "tick " << k;
    previous = release;
    pacer.tickDone();
  }
  const int64_t elapsed = clock.nowNs() - t0;
  EXPECT_GE(elapsed, (n - 1) * period);
  EXPECT_LT(elapsed, (n - 1) * period + 10'000'000'000LL);  // generous: a shared machine
  EXPECT_EQ(pacer.ticks(), n);
  // Every release of the grid was served or counted as missed.
  EXPECT_EQ((pacer.releaseNs() - t0) / period, n + pacer.missedPeriods());
}

}  // namespace
