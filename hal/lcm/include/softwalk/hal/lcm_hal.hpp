// LCM backend of the HAL: the controller's host exchanges commands and states over LCM with
// a bridge process that owns the hardware (softwalk/hal/lcm_bridge.hpp); on the robot the
// bridge wraps the hardware backend, in simulation the MuJoCo backend.
//
// Messages (lcmtypes/hal_command_t.lcm, hal_state_t.lcm; flow and rules in
// hal/lcm/README.md):
//   host -> bridge  <prefix>_COMMAND  hal_command_t: a joint command (write()) or a lifecycle
//                                     request (configure(), activate(), deactivate(), and a
//                                     state poll per read() while Inactive)
//   bridge -> host  <prefix>_STATE    hal_state_t: the state after each handled command,
//                                     with the echo of that command's sequence number
//
// Every incoming message is checked on its raw bytes (size, fingerprint, num_joints against
// the configured count, exact size) before lcm-gen's decoder sees it, then every value
// (finite numbers, enums in range), the description hash, the session echo and the
// sequence (duplicates and older ones are dropped). Refusals are counted by reason
// (counters()).
//
// Stale detection: a read() that finds no new accepted state repeats the last one (same
// stamps); after stale_ticks such reads in a row every joint is reported joint_valid false
// with JointStatus::LinkErrors (the link's failure, not the servos') and the F/T and IMU
// samples invalid, and the stamp does not advance,
// so that the SafetyFilter around this HAL sees the state stale. A state whose echo lags the
// last command sent by more than echo_lag_tolerance is counted late and its joints are
// reported JointStatus::LinkErrors (the values are still the bridge's).
//
// read() returns the bridge's word, once, on the read that brings the state carrying it:
// Error when its backend failed (lastError() has its text) or, while this HAL is Active, is
// no longer Active; Deactivate when the backend asks to stop. write() returns as `applied` the command as sent: the bridge's limits are known
// only when its state comes back (bridgeApplied(), one round trip later).
//
// Triggered by the bridge: waitForState() blocks until the next state (with a timeout), and
// the read() after it returns that state and no later one (see there).
//
// Real time: read() and write() do not block (the LCM fd is polled with a zero timeout, at
// most max_messages_per_read messages per read), allocate nothing after configure() (the
// messages are decoded into members sized at configure(); the transport may allocate, memq
// does: it copies each message), throw nothing, take no lock of ours (LCM's own mutex is
// uncontended when one thread drives the instance).
//
// One process, one thread (tests, a lockstep simulation): the HAL and the bridge must share
// one lcm::LCM object (memq:// is per instance) and whoever pumps it dispatches the other's
// messages too; both sides' handlers only validate and store, nothing runs inside them. The
// exact call order per tick, which gives one command in, one physics step, one state out:
//     hal.read(state);            // the state of the previous step
//     ...controller...
//     hal.write(command, applied);
//     bridge.service();           // applies the command, steps the backend, publishes
// with LcmHalOptions::wait_hook = [&] { bridge.service(); } so that configure(), activate()
// and deactivate() can complete their handshakes.
#pragma once

#include "softwalk/hal/robot_hal.hpp"

#include <softwalk_lcm/hal_command_t.hpp>
#include <softwalk_lcm/hal_state_t.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

struct _lcm_subscription_t;

namespace lcm {
class LCM;
}

namespace softwalk::hal {

/// CLOCK_MONOTONIC (std::chrono::steady_clock) in nanoseconds.
class MonotonicClock final : public Clock {
 public:
  int64_t nowNs() const override;
};

struct LcmHalOptions {
  /// Channels are <prefix>_COMMAND and <prefix>_STATE. Letters, digits and '_' only (LCM
  /// subscribes by regular expression).
  std::string channel_prefix = "SOFTWALK_HAL";
  /// An LCM instance to share (not owned; it must outlive the HAL). In one process the HAL
  /// and the bridge must share one instance: memq:// is per instance.
  lcm::LCM* lcm = nullptr;
  /// Otherwise the HAL opens its own at configure(), e.g. "tcpq://127.0.0.1:7700". No
  /// default: an empty URL with no shared instance is a configuration error (LCM's own
  /// default would be multicast).
  std::string lcm_url;
  /// The host's clock (clock(), request stamps); nullptr: a MonotonicClock owned by the HAL.
  /// In a one-process simulation pass the simulator's clock. RobotState stamps are the
  /// bridge's (its backend's clock).
  const Clock* clock = nullptr;
  /// Reads without a new state before the state is reported stale (>= 1).
  int stale_ticks = 2;
  /// Commands the echo may lag behind the last one sent before a state counts as late.
  int echo_lag_tolerance = 2;
  /// Messages dispatched per read() at most (the rest wait for the next read).
  int max_messages_per_read = 16;
  /// How long configure(), activate() and deactivate() wait for the bridge's answer [s].
  double handshake_timeout_s = 2.0;
  /// How often a request is sent again while waiting (the bridge may not be subscribed
  /// yet; a tcpq relay drops messages nobody subscribed to) [s].
  double handshake_resend_s = 0.05;
  /// Called repeatedly while configure()/activate()/deactivate() wait. A single-threaded
  /// harness pumps the bridge here; empty: wait up to 1 ms for the LCM fd.
  std::function<void()> wait_hook;
  /// Session id sent with every command; 0: chosen at configure() from the monotonic clock
  /// and the process id. Fixed only in tests that craft messages: a new LcmHal must not
  /// reuse a session a bridge has served (its sequence starts again at 1, which the bridge
  /// refuses as old).
  int64_t session = 0;
};

/// Messages counted since configure() (last_command_sequence over the HAL's life): the
/// link's health, for telemetry.
struct LcmHalCounters {
  uint64_t states_accepted = 0;
  uint64_t rejected_size = 0;         ///< too short for a header, or not the exact size
  uint64_t rejected_fingerprint = 0;  ///< not a hal_state_t
  uint64_t rejected_length = 0;       ///< num_joints or num_ft_sensors not the configured count
  uint64_t rejected_value = 0;        ///< non-finite number, enum out of range, sequence <= 0
  uint64_t rejected_description = 0;  ///< the bridge was given another HalDescription
  uint64_t rejected_duplicate = 0;    ///< the last accepted sequence again
  uint64_t rejected_old = 0;          ///< a sequence below the last accepted one
  uint64_t ignored_other_session = 0; ///< valid, but echoing another session (e.g. before our handshake)
  uint64_t late_states = 0;           ///< accepted with an echo lagging beyond the tolerance
  uint64_t stale_reads = 0;           ///< reads that reported the state stale
  uint64_t read_limit_hits = 0;       ///< reads that left messages pending (max_messages_per_read)
  uint64_t commands_sent = 0;         ///< messages published, requests included
  uint64_t publish_errors = 0;
  int64_t last_state_sequence = 0;    ///< of the last accepted state
  int64_t last_command_sequence = 0;  ///< of the last message sent
  int64_t last_echo = 0;              ///< command sequence echoed by the last accepted state
  int64_t last_echo_lag = 0;          ///< last_command_sequence - last_echo when it was accepted

  uint64_t rejected() const {
    return rejected_size + rejected_fingerprint + rejected_length + rejected_value +
           rejected_description + rejected_duplicate + rejected_old;
  }
};

class LcmHal final : public RobotHal {
 public:
  explicit LcmHal(LcmHalOptions options);
  ~LcmHal() override;
  LcmHal(const LcmHal&) = delete;
  LcmHal& operator=(const LcmHal&) = delete;

  const char* name() const override { return "lcm"; }

  /// Checks the description (at least one joint, at most 2 F/T sensors, a positive period)
  /// and the options. No I/O.
  HalStatus init(const HalDescription& desc) override;
  /// Opens (or takes) the LCM instance, subscribes, sizes everything, then the handshake: a
  /// state request, sent again every handshake_resend_s, until a state echoing it arrives
  /// (the bridge's backend must be configured, Inactive or Active) or the timeout.
  HalStatus configure() override;
  /// Asks the bridge to activate its backend and waits for the state saying it is Active;
  /// that state is the first read().
  HalStatus activate() override;
  HalStatus read(RobotState& state) override;
  HalStatus write(const JointCommand& desired, JointCommand& applied) override;
  /// Asks the bridge to deactivate its backend and waits for its answer; Inactive here
  /// even if the answer does not come (the bridge's watchdog then holds).
  HalStatus deactivate() override;

  LifecycleState lifecycleState() const override { return lifecycle_; }
  const Clock& clock() const override { return *clock_; }
  const char* lastError() const override { return error_.c_str(); }

  // ---- LCM specifics --------------------------------------------------------------------

  const LcmHalCounters& counters() const { return counters_; }
  /// What the bridge's backend applied for the last echoed command (stamp_ns: that
  /// command's stamp). Sized at configure().
  const JointCommand& bridgeApplied() const { return bridge_applied_; }
  /// From the last accepted state.
  LifecycleState bridgeLifecycle() const;
  bool bridgeWatchdogHold() const { return latest_.watchdog_hold != 0; }
  int32_t bridgeRejectedCommands() const { return latest_.rejected_commands; }
  /// What waitForState() found.
  enum class StateWait {
    Arrived,  ///< a new accepted state is waiting for the next read()
    Timeout,  ///< none within the timeout
    Error,    ///< not configured (lastError())
  };
  /// For a loop triggered by the bridge's states rather than by a clock of its own
  /// (softwalk-robot's `pacing.mode: state_triggered`): blocks on the LCM fd until a new
  /// state is accepted or `timeout_ns` has passed (CLOCK_MONOTONIC; <= 0: look, do not
  /// wait). Pending messages are dispatched one at a time and the wait stops at the first
  /// accepted state, and the read() after it dispatches nothing more (a read() without a
  /// wait before it takes the newest of what is pending, as always): a backlog (a loop
  /// that was descheduled) gives one state per read, in order, none skipped. Refused
  /// messages are counted as in read() and do not end the wait. Returns Arrived at once
  /// when a state is already waiting (the activation state). Blocks, so not inside a tick;
  /// allocates nothing and throws nothing. While the fd is closed (tcpq reconnecting: the
  /// next publish reconnects) it sleeps the timeout.
  StateWait waitForState(int64_t timeout_ns);
  /// The LCM fd, for a loop that sleeps until a state arrives (-1 before configure()).
  int fileno() const;
  const std::string& commandChannel() const { return command_channel_; }
  const std::string& stateChannel() const { return state_channel_; }
  int64_t session() const { return session_; }

 private:
  friend struct LcmHalCallbacks;

  HalStatus fail(const char* what);
  void onStateMessage(const void* data, uint32_t size);
  bool publishCommand(int8_t request, int8_t mode, int64_t stamp_ns);
  /// Sends `request` and waits until a state echoes it (or a later request); false on timeout.
  bool handshake(int8_t request, const char* what);
  void fillState(RobotState& state, bool stale) const;

  LcmHalOptions options_;
  HalDescription desc_;
  int n_ = 0;
  int n_ft_ = 0;
  LifecycleState lifecycle_ = LifecycleState::Unconfigured;
  ErrorText error_;
  MonotonicClock monotonic_;
  const Clock* clock_ = &monotonic_;

  std::unique_ptr<lcm::LCM> owned_lcm_;
  lcm::LCM* lcm_ = nullptr;
  _lcm_subscription_t* subscription_ = nullptr;
  int tuned_fd_ = -1;       ///< the LCM fd last tuned for TCP (tcpq reconnects on a new one)
  bool tuned_tcp_ = false;  ///< that fd is a TCP socket
  std::string command_channel_;
  std::string state_channel_;
  int64_t description_hash_ = 0;
  int64_t session_ = 0;
  int64_t state_fingerprint_ = 0;
  uint32_t state_size_ = 0;

  softwalk_lcm::hal_state_t rx_{};      ///< decode target, swapped with latest_ when accepted
  softwalk_lcm::hal_state_t latest_{};  ///< the last accepted state
  softwalk_lcm::hal_command_t tx_{};
  std::vector<uint8_t> tx_buffer_;
  JointCommand bridge_applied_;

  bool have_state_ = false;  ///< a state was accepted since configure()
  bool fresh_ = false;       ///< a state was accepted since the last read()
  bool latest_late_ = false;
  bool waited_ = false;      ///< waitForState() returned the fresh state: read() takes it as is
  int reads_without_state_ = 0;
  LcmHalCounters counters_;
};

}  // namespace softwalk::hal
