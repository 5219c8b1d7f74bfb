// The other end of the LCM HAL (softwalk/hal/lcm_hal.hpp): serves any RobotHal backend (on
// the robot the hardware backend, in simulation the MujocoHal) to a host over LCM.
//
// The bridge owns nothing but a reference to the backend and the LCM instance it was given
// (or opened from a URL). Its owner inits and configures the backend before the host
// connects (and may set a simulator's initial state then); the host's requests only
// activate and deactivate it.
//
// service() is one bridge period; it never blocks. It dispatches the pending messages
// (commands are checked on their raw bytes, then their values, description hash, session and
// sequence, exactly as the HAL checks states), then handles each accepted one in order:
//   REQUEST_NONE        Active: backend.write(command, applied), backend.read(state),
//                       publish the state with the echo. One command in, one backend step,
//                       one state out: lockstep over memq is deterministic.
//   REQUEST_STATE       backend.read(state), publish (nothing moves).
//   REQUEST_ACTIVATE    backend.activate() if Inactive (clears the watchdog hold if Active),
//                       then read and publish.
//   REQUEST_DEACTIVATE  backend.deactivate() if Active, then read and publish.
// Watchdog: while the backend is Active, watchdog_periods service() calls in a row without a
// valid joint command make the bridge command DampedHold itself, at every following call
// (a servo needs its command every period), and report joint_status ServoHold with
// watchdog_hold set. The hold is latched: commands still arriving are echoed but replaced by
// the hold, until the next activate request (the host's deactivate() then activate()).
//
// So call service() once per control period: in a single-threaded harness after each
// host write(); in a bridge process, in a loop that waits on fileno() until a message comes
// or the period's deadline passes. A new host (another session) is accepted only through a
// request (its configure()), never through a joint command. A host whose messages carry
// another joint count or description hash is refused, and answered with the bridge's state
// (no echo) at the next service() so that its configure() can say why.
//
// The same real-time rules as the HAL: no allocation after open(), no exceptions escaping,
// no locks of ours. Every number published is finite (non-finite samples go out as 0 with
// valid false, counted in sanitized_values).
#pragma once

#include "softwalk/hal/robot_hal.hpp"

#include <softwalk_lcm/hal_command_t.hpp>
#include <softwalk_lcm/hal_state_t.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct _lcm_subscription_t;

namespace lcm {
class LCM;
}

namespace softwalk::hal {

struct LcmBridgeOptions {
  /// Channels are <prefix>_COMMAND and <prefix>_STATE, as for LcmHalOptions.
  std::string channel_prefix = "SOFTWALK_HAL";
  /// An LCM instance to share (not owned, must outlive the bridge), or a URL to open.
  lcm::LCM* lcm = nullptr;
  std::string lcm_url;
  /// service() calls in a row without a valid joint command, while Active, before the bridge
  /// holds the servos itself (>= 1).
  int watchdog_periods = 10;
  /// Messages dispatched per service() at most.
  int max_messages_per_service = 16;
  /// Accepted commands waiting for service(); when full the oldest is dropped.
  int command_queue = 8;
  /// false (lockstep): the backend steps once per command. true (a bridge on its own
  /// clock, as hardware is): a service() that handled no command steps the backend with the
  /// last command again, as servos keep tracking their last setpoint; the owner calls
  /// service() once per period. Use with command_queue = 1 (the newest command wins).
  bool repeat_last_command = false;
};

struct LcmBridgeCounters {
  uint64_t commands_applied = 0;      ///< joint commands written to the backend as sent
  uint64_t commands_repeated = 0;     ///< periods stepped with the last command again (repeat_last_command)
  uint64_t commands_held = 0;         ///< joint commands replaced by the watchdog hold
  uint64_t commands_not_active = 0;   ///< joint commands arriving while the backend is not Active
  uint64_t requests_handled = 0;
  uint64_t states_published = 0;
  uint64_t publish_errors = 0;
  uint64_t rejected_size = 0;
  uint64_t rejected_fingerprint = 0;
  uint64_t rejected_length = 0;
  uint64_t rejected_value = 0;
  uint64_t rejected_description = 0;
  uint64_t rejected_duplicate = 0;
  uint64_t rejected_old = 0;
  uint64_t rejected_session = 0;      ///< a joint command from a session that made no request
  uint64_t queue_overflows = 0;
  uint64_t backend_errors = 0;        ///< backend calls that returned Error
  uint64_t sanitized_values = 0;      ///< non-finite samples sent as 0 / invalid
  uint64_t watchdog_trips = 0;
  uint64_t watchdog_hold_periods = 0; ///< service() calls that stepped the backend in the hold
  int64_t last_command_sequence = 0;  ///< of the last accepted message
  int64_t last_state_sequence = 0;

  uint64_t rejected() const {
    return rejected_size + rejected_fingerprint + rejected_length + rejected_value +
           rejected_description + rejected_duplicate + rejected_old + rejected_session;
  }
};

class LcmBridge {
 public:
  /// `desc` is the description the backend was (or will be) init'ed with; the host must use
  /// the same (checked through its hash).
  LcmBridge(RobotHal& backend, const HalDescription& desc, LcmBridgeOptions options = {});
  ~LcmBridge();
  LcmBridge(const LcmBridge&) = delete;
  LcmBridge& operator=(const LcmBridge&) = delete;

  /// Opens (or takes) the LCM instance, subscribes to the command channel, sizes everything.
  HalStatus open();
  /// One bridge period (see above). Returns the number of accepted messages handled, or -1
  /// before open().
  int service();
  /// Takes what has arrived into the command queue (validated, newest kept when full)
  /// without applying anything: for an owner on its own clock that wakes when a message
  /// comes and applies it at the period's deadline with service(). Returns the queue length,
  /// or -1 before open().
  int receive();
  /// Reads the backend (if configured) and publishes its state with the current echo,
  /// without a command: e.g. to announce the state after the owner configured the backend.
  HalStatus publishState();

  const LcmBridgeCounters& counters() const { return counters_; }
  bool watchdogHold() const { return watchdog_hold_; }
  /// Session of the host being served (0: none yet).
  int64_t session() const { return session_; }
  /// The bridge's own first error since open() or the last activate request ("" if
  /// none); the backend keeps its own.
  const char* lastError() const { return error_.c_str(); }
  int fileno() const;
  const std::string& commandChannel() const { return command_channel_; }
  const std::string& stateChannel() const { return state_channel_; }

 private:
  friend struct LcmBridgeCallbacks;

  void onCommandMessage(const void* data, uint32_t size);
  void handle(const softwalk_lcm::hal_command_t& command, bool& stepped);
  /// backend.write(command) then read and publish; records the status.
  void step(const JointCommand& command);
  void readAndPublish();
  void noteStatus(HalStatus st);
  void holdCommand();

  RobotHal& backend_;
  HalDescription desc_;
  LcmBridgeOptions options_;
  int n_ = 0;
  int n_ft_ = 0;
  bool open_ = false;
  ErrorText error_;

  std::unique_ptr<lcm::LCM> owned_lcm_;
  lcm::LCM* lcm_ = nullptr;
  _lcm_subscription_t* subscription_ = nullptr;
  int tuned_fd_ = -1;       ///< the LCM fd last tuned for TCP (tcpq reconnects on a new one)
  bool tuned_tcp_ = false;  ///< that fd is a TCP socket
  std::string command_channel_;
  std::string state_channel_;
  int64_t description_hash_ = 0;
  int64_t command_fingerprint_ = 0;
  uint32_t command_size_ = 0;

  softwalk_lcm::hal_command_t rx_{};               ///< decode target
  std::vector<softwalk_lcm::hal_command_t> queue_;  ///< ring of accepted commands
  int queue_head_ = 0;
  int queue_count_ = 0;
  softwalk_lcm::hal_state_t tx_{};
  std::vector<uint8_t> tx_buffer_;

  RobotState state_;
  JointCommand command_;
  JointCommand applied_;
  JointCommand hold_;
  HalStatus last_status_ = HalStatus::Ok;

  int64_t session_ = 0;
  int64_t echo_session_ = 0;
  int64_t echo_sequence_ = 0;
  int64_t echo_stamp_ns_ = 0;
  bool have_command_ = false;  ///< a message of the current session was accepted
  bool have_applied_ = false;  ///< applied_ holds a command written since activation
  int idle_periods_ = 0;
  bool watchdog_hold_ = false;
  bool have_last_command_ = false;  ///< command_ holds a joint command applied since the last activate
  bool announce_ = false;  ///< a host with another description or joint count was refused
  LcmBridgeCounters counters_;
};

}  // namespace softwalk::hal
