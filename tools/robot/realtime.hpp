// Real-time plumbing of the robot runner: memory locking, SCHED_FIFO, CPU affinity, an
// absolute-time pacer and stop signals. Linux only.
//
// The setup functions return a result with a message meant for the operator (which call
// failed, errno, and what to do about it); they never exit and never throw, so that the
// runner decides whether a failed step is fatal (realtime.required) or a warning.
//
// The Pacer and the signal flag are used inside the tick: no allocation, no exceptions,
// no I/O there. Everything the Pacer records goes into buffers sized at construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace softwalk::robot {

/// Outcome of a real-time setup step. ok, or a one-line message naming the call, the
/// errno and the remedy.
struct RtResult {
  bool ok = true;
  std::string message;

  static RtResult success() { return {}; }
  static RtResult failure(std::string text) { return {false, std::move(text)}; }
  explicit operator bool() const { return ok; }
};

/// mlockall(MCL_CURRENT | MCL_FUTURE), then touches `prefault_stack_bytes` of stack so
/// that the pages the tick will use are resident before the first tick (a page fault in
/// the loop costs tens of microseconds). Also tells malloc never to give memory back to
/// the system or to serve large blocks by mmap, so that freed and reallocated memory stays
/// locked. Call after the allocations of init(): MCL_FUTURE covers later ones, but a low
/// RLIMIT_MEMLOCK is better reported here than as a failed allocation later.
RtResult lockMemory(std::size_t prefault_stack_bytes = 256 * 1024);

/// sched_setscheduler(SCHED_FIFO, priority) for the calling thread. priority must be in
/// [sched_get_priority_min, sched_get_priority_max] (1..99 on Linux).
RtResult setFifoPriority(int priority);

/// sched_setaffinity to the single CPU `cpu`. Fails, listing the allowed set, when the
/// CPU does not exist or is not in this process's allowed set (taskset, cgroup cpuset).
RtResult setCpuAffinity(int cpu);

/// The CPUs this process may run on, as "0-3,6" (sched_getaffinity), or "unknown".
std::string allowedCpus();

/// "EPERM", "EINVAL", ... for the errno values these calls return; "errno N" otherwise.
const char* errnoName(int err);

// ---- stop signals ----------------------------------------------------------------------

/// Installs handlers for SIGINT and SIGTERM (sigaction) that only record the signal
/// number in a sig_atomic_t: the loop polls stopSignal() and runs the stop sequence
/// itself, outside the handler. A second signal does nothing more.
RtResult installStopSignalHandlers();
/// The signal that asked for a stop (SIGINT, SIGTERM), or 0.
int stopSignal();
/// Forgets a recorded signal (tests).
void clearStopSignal();

// ---- pacing ----------------------------------------------------------------------------

/// Time source of the Pacer. The real one is CLOCK_MONOTONIC; tests inject a fake one to
/// check the pacing logic exactly.
class PacerClock {
 public:
  virtual ~PacerClock() = default;
  virtual int64_t nowNs() = 0;
  /// Returns at (or after) absolute time t_ns.
  virtual void sleepUntilNs(int64_t t_ns) = 0;
};

/// CLOCK_MONOTONIC and clock_nanosleep(TIMER_ABSTIME): a sleep to an absolute deadline does
/// not accumulate the wake-up latency of earlier ticks, and an interrupted sleep (EINTR) is
/// simply re-entered with the same deadline.
class MonotonicClock final : public PacerClock {
 public:
  int64_t nowNs() override;
  void sleepUntilNs(int64_t t_ns) override;
};

/// Timing of a run. Medians are over the last `capacity` ticks (the buffers are fixed),
/// maxima and counts over the whole run.
struct PacerStats {
  int64_t ticks = 0;           ///< ticks completed (tickDone() calls)
  int64_t overruns = 0;        ///< ticks whose work ended after their deadline
  int64_t missed_periods = 0;  ///< releases skipped, never served
  double work_median_us = 0.0;      ///< wake-up to tickDone()
  double work_max_us = 0.0;
  int64_t work_max_tick = -1;       ///< the tick (0-based) of the maximum
  double lateness_median_us = 0.0;  ///< wake-up after the release time
  double lateness_max_us = 0.0;
  int64_t lateness_max_tick = -1;
};

/// Releases ticks on an absolute grid t0 + k * period.
///
///   release r_k         the tick may start (the pacer sleeps until then)
///   deadline r_k + T    the tick's work must have ended (tickDone()) by then
///
/// A tick that ends after its deadline is an overrun. Catch-up policy: the latest release
/// that has already passed is served at once (late: its lateness says by how much), every
/// older one is skipped and counted as missed. So an overrun shorter than one period loses
/// no period, a longer one loses the periods it covered, and ticks never come in a burst;
/// the grid, hence the phase, is kept.
///
/// waitForRelease() and tickDone() allocate nothing.
class Pacer {
 public:
  /// `clock` must outlive the pacer (null: a MonotonicClock of its own). capacity >= 1.
  Pacer(int64_t period_ns, std::size_t capacity, PacerClock* clock = nullptr);

  /// The first release is now: tick 0 starts without waiting.
  void start();
  /// Sleeps until the current release; returns the release time.
  int64_t waitForRelease();
  /// Marks the end of the tick's work: records its duration, counts an overrun, and moves
  /// the release to the next one to serve.
  void tickDone();

  int64_t periodNs() const { return period_ns_; }
  int64_t releaseNs() const { return release_ns_; }  ///< the current (next) release
  int64_t deadlineNs() const { return release_ns_ + period_ns_; }
  int64_t ticks() const { return ticks_; }
  int64_t overruns() const { return overruns_; }
  int64_t missedPeriods() const { return missed_; }
  double workMaxUs() const { return 1e-3 * static_cast<double>(work_max_ns_); }
  double latenessMaxUs() const { return 1e-3 * static_cast<double>(lateness_max_ns_); }
  /// Sorts copies of the buffers: call it at the end of a run, not in the loop.
  PacerStats stats() const;

 private:
  MonotonicClock own_clock_;
  PacerClock* clock_;
  int64_t period_ns_;
  int64_t release_ns_ = 0;
  int64_t wake_ns_ = 0;
  int64_t ticks_ = 0;
  int64_t overruns_ = 0;
  int64_t missed_ = 0;
  int64_t work_max_ns_ = 0;
  int64_t lateness_max_ns_ = 0;
  int64_t work_max_tick_ = -1;
  int64_t lateness_max_tick_ = -1;
  // Rings of the last `capacity` ticks [ns].
  std::vector<int64_t> work_ns_;
  std::vector<int64_t> lateness_ns_;
};

// ---- triggered by the robot's states -----------------------------------------------------

/// What a state-triggered loop waits on: in softwalk-robot the LCM HAL (LcmHal::waitForState),
/// in tests a fake.
class StateSource {
 public:
  enum class Wait { Arrived, Timeout, Error };
  virtual ~StateSource() = default;
  /// Blocks until a new state is there (Arrived) or timeout_ns has passed (Timeout;
  /// timeout_ns <= 0: look, do not wait). Error: the source cannot be waited on.
  virtual Wait waitForState(int64_t timeout_ns) = 0;
};

/// Why a state-triggered tick runs.
enum class Trigger {
  State,   ///< a new state arrived
  Missed,  ///< the deadline passed without one: the tick runs on the last state
  Error,   ///< the source failed
};

/// Timing of a state-triggered run, as PacerStats: medians over the last `capacity` ticks,
/// maxima and counts over the whole run.
struct TriggerStats {
  int64_t ticks = 0;          ///< ticks completed (tickDone() calls)
  int64_t states = 0;         ///< ticks on a new state
  int64_t missed_states = 0;  ///< ticks on a deadline without a new state
  int64_t longest_miss_run = 0;  ///< most missed states in a row
  int64_t overruns = 0;       ///< ticks whose work took longer than a period
  double work_median_us = 0.0;  ///< trigger (state or deadline) to tickDone()
  double work_max_us = 0.0;
  int64_t work_max_tick = -1;
  /// From one state's arrival to the next (the robot's period plus its and the link's
  /// jitter, and this process's own stalls).
  double interval_median_us = 0.0;
  double interval_max_us = 0.0;
  int64_t interval_max_tick = -1;  ///< the tick of the state that ended the longest interval
};

/// Runs the loop on the robot's clock instead of its own: each tick is released by the
/// arrival of a new state, so the loop cannot drift in phase against the robot's period (two
/// free-running loops at the same nominal rate do, and then a read now and then finds no new
/// state, or two).
///
///   a state arrives      -> Trigger::State, at once
///   none by the deadline -> Trigger::Missed: the tick runs on the last state, so that the
///                           HAL's and the safety filter's staleness checks count it
///
/// The first deadline is `deadline_ns` after the last state's arrival (more than a period:
/// the robot's jitter); after a miss the next is one period later, so that a silence of N
/// periods is about N missed ticks, as with a clock of the loop's own. Never in a burst: a
/// deadline already past when a miss is served moves to a period from then. A backlog of
/// states (this process was descheduled) is served one state per tick, in order.
///
/// waitForTrigger() and tickDone() allocate nothing.
class StateTrigger {
 public:
  /// `source` and `clock` must outlive the trigger (clock null: a MonotonicClock of its own).
  /// period_ns > 0, deadline_ns >= period_ns, capacity >= 1.
  StateTrigger(StateSource& source, int64_t period_ns, int64_t deadline_ns, std::size_t capacity,
               PacerClock* clock = nullptr);

  /// The last state counts as arrived now (the activation state, still to be read).
  void start();
  /// Blocks until the next tick is due; says why.
  Trigger waitForTrigger();
  /// Marks the end of the tick's work.
  void tickDone();

  int64_t periodNs() const { return period_ns_; }
  int64_t deadlineNs() const { return deadline_ns_; }  ///< the current absolute deadline
  int64_t ticks() const { return ticks_; }
  int64_t states() const { return states_; }
  int64_t missedStates() const { return missed_; }
  int64_t longestMissRun() const { return longest_miss_run_; }
  int64_t overruns() const { return overruns_; }
  double workMaxUs() const { return 1e-3 * static_cast<double>(work_max_ns_); }
  double intervalMaxUs() const { return 1e-3 * static_cast<double>(interval_max_ns_); }
  /// Sorts copies of the buffers: call it at the end of a run, not in the loop.
  TriggerStats stats() const;

 private:
  MonotonicClock own_clock_;
  StateSource& source_;
  PacerClock* clock_;
  int64_t period_ns_;
  int64_t first_deadline_ns_;  ///< after a state
  int64_t deadline_ns_ = 0;
  int64_t last_state_ns_ = 0;
  int64_t wake_ns_ = 0;
  int64_t ticks_ = 0;
  int64_t states_ = 0;
  int64_t intervals_ = 0;  ///< entries in interval_ns_
  int64_t missed_ = 0;
  int64_t miss_run_ = 0;
  int64_t longest_miss_run_ = 0;
  int64_t overruns_ = 0;
  int64_t work_max_ns_ = 0;
  int64_t interval_max_ns_ = 0;
  int64_t work_max_tick_ = -1;
  int64_t interval_max_tick_ = -1;
  std::vector<int64_t> work_ns_;
  std::vector<int64_t> interval_ns_;
};

}  // namespace softwalk::robot
