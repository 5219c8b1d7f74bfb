#include "realtime.hpp"

#include <malloc.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <alloca.h>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace softwalk::robot {

namespace {

/// "<call> failed: <strerror> (<ENAME>)" in one place, so every message has the same shape.
std::string callFailed(const std::string& call, int err) {
  return call + " failed: " + std::strerror(err) + " (" + errnoName(err) + ")";
}

/// The soft limit of a resource as text ("unlimited" or the number).
std::string softLimit(int resource, const char* unit) {
  struct rlimit rl {};
  if (::getrlimit(resource, &rl) != 0) return "unknown";
  if (rl.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(static_cast<unsigned long long>(rl.rlim_cur)) + unit;
}

// Writing through a volatile pointer keeps the compiler from dropping the stores, so the
// pages are really touched (faulted in, then locked by MCL_CURRENT / MCL_FUTURE).
__attribute__((noinline)) void prefaultStack(std::size_t bytes) {
  if (bytes == 0) return;
  volatile unsigned char* stack = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page = ::sysconf(_SC_PAGESIZE);
  const std::size_t step = page > 0 ? static_cast<std::size_t>(page) : 4096;
  for (std::size_t i = 0; i < bytes; i += step) stack[i] = 0;
  stack[bytes - 1] = 0;
}

/// Stores sample `index` in its ring (the last ring.size() samples) and keeps the maximum
/// and the tick it came from. No allocation.
void record(std::vector<int64_t>& ring, int64_t index, int64_t value, int64_t tick, int64_t& max, int64_t& max_tick) {
  ring[static_cast<std::size_t>(index) % ring.size()] = value;
  if (value > max || max_tick < 0) {
    max = value;
    max_tick = tick;
  }
}

/// The median of the first n samples of a ring [us] (a copy is sorted: not in the loop).
double medianUs(std::vector<int64_t> v, std::size_t n) {
  if (n == 0) return 0.0;
  v.resize(n);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
  return 1e-3 * static_cast<double>(v[n / 2]);
}

volatile std::sig_atomic_t g_stop_signal = 0;

// Async-signal-safe: one store to a sig_atomic_t, nothing else.
void onStopSignal(int signal_number) { g_stop_signal = signal_number; }

}  // namespace

const char* errnoName(int err) {
  switch (err) {
    case EPERM: return "EPERM";
    case EINVAL: return "EINVAL";
    case ENOMEM: return "ENOMEM";
    case EAGAIN: return "EAGAIN";
    case ESRCH: return "ESRCH";
    case EFAULT: return "EFAULT";
    case EINTR: return "EINTR";
    case EACCES: return "EACCES";
    default: break;
  }
  static thread_local char text[24];
  std::snprintf(text, sizeof(text), "errno %d", err);
  return text;
}

RtResult lockMemory(std::size_t prefault_stack_bytes) {
  // glibc: freed memory is not trimmed back to the system and large blocks come from the
  // heap, not from fresh mmaps, so a later allocation (outside the tick) neither unlocks
  // nor faults in new pages.
  ::mallopt(M_TRIM_THRESHOLD, -1);
  ::mallopt(M_MMAP_MAX, 0);
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    std::string text = callFailed("mlockall(MCL_CURRENT | MCL_FUTURE)", err);
    if (err == ENOMEM || err == EPERM || err == EAGAIN) {
      text += ": this process is larger than the locked-memory limit (RLIMIT_MEMLOCK, `ulimit -l`: " +
              softLimit(RLIMIT_MEMLOCK, " bytes") +
              "); run as root or with CAP_IPC_LOCK, or raise the limit (`ulimit -l unlimited`, or "
              "'<user> - memlock unlimited' in /etc/security/limits.conf)";
    }
    return RtResult::failure(text);
  }
  prefaultStack(prefault_stack_bytes);
  return RtResult::success();
}

RtResult setFifoPriority(int priority) {
  const int lo = ::sched_get_priority_min(SCHED_FIFO);
  const int hi = ::sched_get_priority_max(SCHED_FIFO);
  if (priority < lo || priority > hi) {
    return RtResult::failure("sched_setscheduler(SCHED_FIFO, priority " + std::to_string(priority) +
                             "): the priority must be in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "]");
  }
  struct sched_param param {};
  param.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    const int err = errno;
    std::string text =
        callFailed("sched_setscheduler(SCHED_FIFO, priority " + std::to_string(priority) + ")", err);
    if (err == EPERM) {
      text += ": not permitted for this user; run as root, give the executable CAP_SYS_NICE "
              "(`sudo setcap cap_sys_nice+ep softwalk-robot`), or allow real-time priority " +
              std::to_string(priority) + " for the user (`ulimit -r " + std::to_string(priority) +
              "`, or '<user> - rtprio " + std::to_string(priority) +
              "' in /etc/security/limits.conf; RLIMIT_RTPRIO is now " + softLimit(RLIMIT_RTPRIO, "") +
              "); in a container also --cap-add=SYS_NICE";
    }
    return RtResult::failure(text);
  }
  return RtResult::success();
}

std::string allowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof(set), &set) != 0) return "unknown";
  std::string out;
  for (int cpu = 0; cpu < CPU_SETSIZE;) {
    if (!CPU_ISSET(cpu, &set)) {
      ++cpu;
      continue;
    }
    int last = cpu;
    while (last + 1 < CPU_SETSIZE && CPU_ISSET(last + 1, &set)) ++last;
    if (!out.empty()) out += ",";
    out += std::to_string(cpu);
    if (last > cpu) out += "-" + std::to_string(last);
    cpu = last + 1;
  }
  return out.empty() ? "none" : out;
}

RtResult setCpuAffinity(int cpu) {
  const std::string call = "sched_setaffinity(CPU " + std::to_string(cpu) + ")";
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof(allowed), &allowed) != 0) {
    return RtResult::failure(callFailed("sched_getaffinity", errno));
  }
  if (cpu < 0 || cpu >= CPU_SETSIZE || !CPU_ISSET(cpu, &allowed)) {
    const long configured = ::sysconf(_SC_NPROCESSORS_CONF);
    std::string why;
    if (cpu < 0 || (configured > 0 && cpu >= configured)) {
      why = "this machine has no CPU " + std::to_string(cpu) +
            (configured > 0 ? " (CPUs 0-" + std::to_string(configured - 1) + ")" : std::string());
    } else {
      why = "it is outside this process's CPU set (taskset, cgroup cpuset, container limits)";
    }
    return RtResult::failure(call + ": CPU " + std::to_string(cpu) + " is not allowed for this process: " +
                             why + "; allowed CPUs: " + allowedCpus());
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (::sched_setaffinity(0, sizeof(set), &set) != 0) {
    const int err = errno;
    return RtResult::failure(callFailed(call, err) + "; allowed CPUs: " + allowedCpus());
  }
  return RtResult::success();
}

RtResult installStopSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  // No SA_RESTART: an interrupted sleep returns early, which the pacer re-enters anyway,
  // and the loop sees the flag no later than the next release.
  action.sa_flags = 0;
  for (int signal_number : {SIGINT, SIGTERM}) {
    if (::sigaction(signal_number, &action, nullptr) != 0) {
      const char* name = signal_number == SIGINT ? "SIGINT" : "SIGTERM";
      return RtResult::failure(callFailed(std::string("sigaction(") + name + ")", errno));
    }
  }
  return RtResult::success();
}

int stopSignal() { return g_stop_signal; }

void clearStopSignal() { g_stop_signal = 0; }

// ---- pacing ----------------------------------------------------------------------------

int64_t MonotonicClock::nowNs() {
  struct timespec ts {};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void MonotonicClock::sleepUntilNs(int64_t t_ns) {
  struct timespec ts {};
  ts.tv_sec = static_cast<time_t>(t_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t_ns % 1000000000LL);
  // clock_nanosleep returns the error number (it does not set errno). A deadline in the
  // past returns at once.
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

Pacer::Pacer(int64_t period_ns, std::size_t capacity, PacerClock* clock)
    : clock_(clock ? clock : &own_clock_),
      period_ns_(period_ns),
      work_ns_(std::max<std::size_t>(capacity, 1), 0),
      lateness_ns_(std::max<std::size_t>(capacity, 1), 0) {
  if (period_ns <= 0) throw std::invalid_argument("Pacer: the period must be positive");
}

void Pacer::start() {
  release_ns_ = clock_->nowNs();
  wake_ns_ = release_ns_;
  ticks_ = overruns_ = missed_ = 0;
  work_max_ns_ = lateness_max_ns_ = 0;
  work_max_tick_ = lateness_max_tick_ = -1;
}

int64_t Pacer::waitForRelease() {
  clock_->sleepUntilNs(release_ns_);
  wake_ns_ = clock_->nowNs();
  const int64_t lateness = std::max<int64_t>(0, wake_ns_ - release_ns_);
  record(lateness_ns_, ticks_, lateness, ticks_, lateness_max_ns_, lateness_max_tick_);
  return release_ns_;
}

void Pacer::tickDone() {
  const int64_t end_ns = clock_->nowNs();
  record(work_ns_, ticks_, std::max<int64_t>(0, end_ns - wake_ns_), ticks_, work_max_ns_, work_max_tick_);
  ++ticks_;

  int64_t next = release_ns_ + period_ns_;  // this tick's deadline, the next release
  if (end_ns > next) {
    ++overruns_;
    // Releases next, next + T, ... up to end_ns have passed: serve the latest at once,
    // skip the others.
    const int64_t passed = (end_ns - next) / period_ns_ + 1;
    missed_ += passed - 1;
    next += (passed - 1) * period_ns_;
  }
  release_ns_ = next;
}

PacerStats Pacer::stats() const {
  PacerStats s;
  s.ticks = ticks_;
  s.overruns = overruns_;
  s.missed_periods = missed_;
  s.work_max_us = workMaxUs();
  s.lateness_max_us = latenessMaxUs();
  s.work_max_tick = work_max_tick_;
  s.lateness_max_tick = lateness_max_tick_;
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(ticks_), work_ns_.size());
  s.work_median_us = medianUs(work_ns_, n);
  s.lateness_median_us = medianUs(lateness_ns_, n);
  return s;
}

// ---- triggered by the robot's states -----------------------------------------------------

StateTrigger::StateTrigger(StateSource& source, int64_t period_ns, int64_t deadline_ns, std::size_t capacity,
                           PacerClock* clock)
    : source_(source),
      clock_(clock ? clock : &own_clock_),
      period_ns_(period_ns),
      first_deadline_ns_(deadline_ns),
      work_ns_(std::max<std::size_t>(capacity, 1), 0),
      interval_ns_(std::max<std::size_t>(capacity, 1), 0) {
  if (period_ns <= 0) throw std::invalid_argument("StateTrigger: the period must be positive");
  if (deadline_ns < period_ns) throw std::invalid_argument("StateTrigger: the deadline must be at least a period");
}

void StateTrigger::start() {
  last_state_ns_ = clock_->nowNs();
  wake_ns_ = last_state_ns_;
  deadline_ns_ = last_state_ns_ + first_deadline_ns_;
  ticks_ = states_ = intervals_ = missed_ = miss_run_ = longest_miss_run_ = overruns_ = 0;
  work_max_ns_ = interval_max_ns_ = 0;
  work_max_tick_ = interval_max_tick_ = -1;
}

Trigger StateTrigger::waitForTrigger() {
  const StateSource::Wait w = source_.waitForState(deadline_ns_ - clock_->nowNs());
  wake_ns_ = clock_->nowNs();
  if (w == StateSource::Wait::Error) return Trigger::Error;
  if (w == StateSource::Wait::Arrived) {
    // The first tick's state came with activation: no interval before it.
    if (ticks_ > 0) {
      record(interval_ns_, intervals_, wake_ns_ - last_state_ns_, ticks_, interval_max_ns_, interval_max_tick_);
      ++intervals_;
    }
    last_state_ns_ = wake_ns_;
    deadline_ns_ = wake_ns_ + first_deadline_ns_;
    ++states_;
    miss_run_ = 0;
    return Trigger::State;
  }
  ++missed_;
  longest_miss_run_ = std::max(longest_miss_run_, ++miss_run_);
  deadline_ns_ += period_ns_;
  if (deadline_ns_ <= wake_ns_) deadline_ns_ = wake_ns_ + period_ns_;
  return Trigger::Missed;
}

void StateTrigger::tickDone() {
  const int64_t end_ns = clock_->nowNs();
  const int64_t work = std::max<int64_t>(0, end_ns - wake_ns_);
  record(work_ns_, ticks_, work, ticks_, work_max_ns_, work_max_tick_);
  if (work > period_ns_) ++overruns_;
  ++ticks_;
}

TriggerStats StateTrigger::stats() const {
  TriggerStats s;
  s.ticks = ticks_;
  s.states = states_;
  s.missed_states = missed_;
  s.longest_miss_run = longest_miss_run_;
  s.overruns = overruns_;
  s.work_max_us = workMaxUs();
  s.work_max_tick = work_max_tick_;
  s.interval_max_us = intervalMaxUs();
  s.interval_max_tick = interval_max_tick_;
  s.work_median_us = medianUs(work_ns_, std::min<std::size_t>(static_cast<std::size_t>(ticks_), work_ns_.size()));
  s.interval_median_us =
      medianUs(interval_ns_, std::min<std::size_t>(static_cast<std::size_t>(intervals_), interval_ns_.size()));
  return s;
}

}  // namespace softwalk::robot
