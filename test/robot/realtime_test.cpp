// The real-time setup helpers return Ok or a message naming the call, the errno and the
// remedy; the stop-signal handlers only record the signal. Steps that change the process
// (scheduler, memory locks, user) run in a forked child so that the test binary is left
// as it was.
#include "realtime.hpp"

#include <gtest/gtest.h>

#include <grp.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <functional>
#include <string>

namespace {

using softwalk::robot::RtResult;
namespace rt = softwalk::robot;

/// Runs `step` in a child process (after `prepare`, e.g. dropping privileges) and returns
/// "ok" or the failure message. "prepare failed" if the child could not get ready.
std::string inChild(const std::function<bool()>& prepare, const std::function<RtResult()>& step) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string out = "prepare failed";
    if (prepare()) {
      const RtResult r = step();
      out = r ? "ok" : r.message;
    }
    const ssize_t written = ::write(fds[1], out.data(), out.size());
    ::_exit(written == static_cast<ssize_t>(out.size()) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string text;
  char buf[512];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof(buf))) > 0) text.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return text;
}

/// Without privileges: as root, become nobody (which drops every capability); then no
/// real-time priority and almost no lockable memory allowed.
bool dropPrivileges() {
  if (::geteuid() == 0) {
    if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) return false;
  }
  struct rlimit rtprio {0, 0};
  struct rlimit memlock {4096, 4096};
  return ::setrlimit(RLIMIT_RTPRIO, &rtprio) == 0 && ::setrlimit(RLIMIT_MEMLOCK, &memlock) == 0;
}

bool nothing() { return true; }

TEST(Realtime, ErrnoNames) {
  EXPECT_STREQ(rt::errnoName(EPERM), "EPERM");
  EXPECT_STREQ(rt::errnoName(EINVAL), "EINVAL");
  EXPECT_STREQ(rt::errnoName(ENOMEM), "ENOMEM");
  EXPECT_STREQ(rt::errnoName(ENOSPC), "errno 28");
}

TEST(Realtime, AllowedCpusListsThisProcessesSet) {
  const std::string allowed = rt::allowedCpus();
  ASSERT_FALSE(allowed.empty());
  EXPECT_NE(allowed, "unknown");
  EXPECT_NE(allowed, "none");
  EXPECT_EQ(allowed.find_first_not_of("0123456789,-"), std::string::npos) << allowed;
}

TEST(Realtime, AnImpossibleCpuIsNotAllowedAndTheMessageListsTheAllowedSet) {
  for (int cpu : {CPU_SETSIZE - 1, 100000, -3}) {
    const RtResult r = rt::setCpuAffinity(cpu);
    ASSERT_FALSE(r.ok) << cpu;
    EXPECT_NE(r.message.find("sched_setaffinity(CPU " + std::to_string(cpu) + ")"), std::string::npos)
        << r.message;
    EXPECT_NE(r.message.find("is not allowed"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("allowed CPUs: " + rt::allowedCpus()), std::string::npos) << r.message;
  }
}

TEST(Realtime, PinningToAnAllowedCpuWorks) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(::sched_getaffinity(0, sizeof(allowed), &allowed), 0);
  int cpu = 0;
  while (!CPU_ISSET(cpu, &allowed)) ++cpu;
  const std::string result = inChild(nothing, [cpu] {
    const RtResult r = rt::setCpuAffinity(cpu);
    if (r && rt::allowedCpus() != std::to_string(cpu)) {
      return RtResult::failure("not pinned: " + rt::allowedCpus());
    }
    return r;
  });
  EXPECT_EQ(result, "ok");
}

TEST(Realtime, AFifoPriorityOutOfRangeNamesTheCallAndTheRange) {
  for (int priority : {0, 100, -1}) {
    const RtResult r = rt::setFifoPriority(priority);
    ASSERT_FALSE(r.ok);
    EXPECT_NE(r.message.find("sched_setscheduler(SCHED_FIFO, priority " + std::to_string(priority) + ")"),
              std::string::npos)
        << r.message;
    EXPECT_NE(r.message.find("[1, 99]"), std::string::npos) << r.message;
  }
}

TEST(Realtime, FifoPriorityNotPermittedSaysWhatToDo) {
  const std::string message = inChild(dropPrivileges, [] { return rt::setFifoPriority(99); });
  if (message == "ok") GTEST_SKIP() << "SCHED_FIFO is permitted even without privileges here";
  ASSERT_NE(message, "prepare failed");
  EXPECT_NE(message.find("sched_setscheduler(SCHED_FIFO, priority 99) failed"), std::string::npos) << message;
  EXPECT_NE(message.find("(EPERM)"), std::string::npos) << message;
  for (const char* remedy :
       {"root", "CAP_SYS_NICE", "ulimit -r 99", "rtprio 99", "limits.conf", "RLIMIT_RTPRIO is now 0"}) {
    EXPECT_NE(message.find(remedy), std::string::npos) << remedy << " missing in: " << message;
  }
}

TEST(Realtime, FifoPriorityWhenPermitted) {
  // Either it works (then the child really is SCHED_FIFO) or the message names the call
  // and the errno: both are correct answers, depending on the machine.
  const std::string message = inChild(nothing, [] {
    const RtResult r = rt::setFifoPriority(1);
    if (r && ::sched_getscheduler(0) != SCHED_FIFO) return RtResult::failure("not SCHED_FIFO");
    return r;
  });
  if (message != "ok") {
    EXPECT_NE(message.find("sched_setscheduler(SCHED_FIFO, priority 1) failed"), std::string::npos)
        << message;
    EXPECT_NE(message.find("(E"), std::string::npos) << message;
  }
}

TEST(Realtime, LockMemoryBeyondTheLimitNamesMlockallAndTheLimit) {
  const std::string message = inChild(dropPrivileges, [] { return rt::lockMemory(); });
  if (message == "ok") GTEST_SKIP() << "mlockall is permitted even without privileges here";
  ASSERT_NE(message, "prepare failed");
  EXPECT_NE(message.find("mlockall(MCL_CURRENT | MCL_FUTURE) failed"), std::string::npos) << message;
  EXPECT_TRUE(message.find("(ENOMEM)") != std::string::npos || message.find("(EPERM)") != std::string::npos)
      << message;
  EXPECT_NE(message.find("RLIMIT_MEMLOCK"), std::string::npos) << message;
  EXPECT_NE(message.find("4096 bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("CAP_IPC_LOCK"), std::string::npos) << message;
}

TEST(Realtime, LockMemoryWhenPermitted) {
  const std::string message = inChild(nothing, [] { return rt::lockMemory(1 << 20); });
  if (message != "ok") {
    EXPECT_NE(message.find("mlockall(MCL_CURRENT | MCL_FUTURE) failed"), std::string::npos) << message;
  }
}

TEST(Realtime, StopSignalsOnlySetTheFlag) {
  ASSERT_TRUE(rt::installStopSignalHandlers().ok);
  rt::clearStopSignal();
  EXPECT_EQ(rt::stopSignal(), 0);
  ASSERT_EQ(std::raise(SIGTERM), 0);  // handled: the process goes on
  EXPECT_EQ(rt::stopSignal(), SIGTERM);
  rt::clearStopSignal();
  ASSERT_EQ(std::raise(SIGINT), 0);
  EXPECT_EQ(rt::stopSignal(), SIGINT);
  rt::clearStopSignal();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

}  // namespace
