#include "softwalk/hal/lcm_bridge.hpp"

#include "lcm_wire.hpp"

#include <lcm/lcm-cpp.hpp>
#include <lcm/lcm.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

namespace softwalk::hal {

using lcm_wire::Reject;
using softwalk_lcm::hal_command_t;
using softwalk_lcm::hal_state_t;

// See LcmHalCallbacks (lcm_hal.cpp): the C API avoids a std::string per message.
struct LcmBridgeCallbacks {
  static void onCommand(const lcm_recv_buf_t* rbuf, const char* /*channel*/, void* user) {
    static_cast<LcmBridge*>(user)->onCommandMessage(rbuf->data, rbuf->data_size);
  }
};

namespace {

/// v if finite, else 0 and one more sanitized value.
double finiteOrZero(double v, bool& ok, uint64_t& sanitized) {
  if (std::isfinite(v)) return v;
  ok = false;
  ++sanitized;
  return 0.0;
}

}  // namespace

LcmBridge::LcmBridge(RobotHal& backend, const HalDescription& desc, LcmBridgeOptions options)
    : backend_(backend), desc_(desc), options_(std::move(options)) {}

LcmBridge::~LcmBridge() {
  if (subscription_ != nullptr && lcm_ != nullptr)
    lcm_unsubscribe(lcm_->getUnderlyingLCM(), subscription_);
}

int LcmBridge::fileno() const { return lcm_ != nullptr ? lcm_get_fileno(lcm_->getUnderlyingLCM()) : -1; }

HalStatus LcmBridge::open() {
  if (open_) return HalStatus::Ok;
  error_.clear();
  if (desc_.joint_names.empty() || desc_.joint_names.size() > 4096) {
    error_.set("open: %zu joints (1 to 4096)", desc_.joint_names.size());
    return HalStatus::Error;
  }
  if (desc_.ft_sensor_frames.size() > 2) {
    error_.set("open: %zu F/T sensors, hal_state_t carries at most 2", desc_.ft_sensor_frames.size());
    return HalStatus::Error;
  }
  if (!lcm_wire::validChannelPrefix(options_.channel_prefix) || options_.channel_prefix.size() > 50) {
    error_.set("open: channel_prefix must be 1 to 50 letters, digits or '_'");
    return HalStatus::Error;
  }
  if (options_.watchdog_periods < 1 || options_.max_messages_per_service < 1 ||
      options_.command_queue < 1) {
    error_.set("open: watchdog_periods, max_messages_per_service and command_queue must be >= 1");
    return HalStatus::Error;
  }
  if (options_.lcm != nullptr) {
    lcm_ = options_.lcm;
  } else {
    if (options_.lcm_url.empty()) {
      error_.set("open: no LCM: give a shared instance (lcm) or a URL (lcm_url)");
      return HalStatus::Error;
    }
    owned_lcm_ = std::make_unique<lcm::LCM>(options_.lcm_url);
    if (!owned_lcm_->good()) {
      owned_lcm_.reset();
      error_.set("open: cannot open LCM URL \"%.100s\"", options_.lcm_url.c_str());
      return HalStatus::Error;
    }
    lcm_ = owned_lcm_.get();
  }

  n_ = static_cast<int>(desc_.joint_names.size());
  n_ft_ = static_cast<int>(desc_.ft_sensor_frames.size());
  command_channel_ = options_.channel_prefix + "_COMMAND";
  state_channel_ = options_.channel_prefix + "_STATE";
  description_hash_ = static_cast<int64_t>(lcm_wire::descriptionHash(desc_));

  // Everything service() touches is sized here, once.
  lcm_wire::sizeCommand(rx_, n_);
  queue_.resize(static_cast<size_t>(options_.command_queue));
  for (hal_command_t& c : queue_) lcm_wire::sizeCommand(c, n_);
  command_size_ = static_cast<uint32_t>(rx_.getEncodedSize());
  command_fingerprint_ = hal_command_t::getHash();
  lcm_wire::sizeState(tx_, n_);
  tx_buffer_.assign(static_cast<size_t>(tx_.getEncodedSize()), 0);
  (void)hal_state_t::getHash();  // its function-local static, initialised outside service()
  state_.resize(n_, n_ft_);
  command_.resize(n_);
  applied_.resize(n_);
  hold_.resize(n_);

  subscription_ = lcm_subscribe(lcm_->getUnderlyingLCM(), command_channel_.c_str(),
                                &LcmBridgeCallbacks::onCommand, this);
  if (subscription_ == nullptr) {
    error_.set("open: cannot subscribe to %.60s", command_channel_.c_str());
    return HalStatus::Error;
  }
  open_ = true;
  return HalStatus::Ok;
}

// ---- incoming ----------------------------------------------------------------------------

void LcmBridge::onCommandMessage(const void* data, uint32_t size) {
  Reject r = lcm_wire::checkRaw(data, size, command_fingerprint_, n_, command_size_);
  if (r == Reject::None) {
    // Cannot fail after the raw checks; nothing may unwind through LCM's C frames.
    try {
      if (rx_.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) r = Reject::Size;
    } catch (...) {
      r = Reject::Size;
    }
  }
  if (r == Reject::None) r = lcm_wire::checkCommandValues(rx_);
  if (r == Reject::None && rx_.description_hash != description_hash_) r = Reject::Description;
  bool new_session = false;
  if (r == Reject::None && rx_.session != session_) {
    // A host announces itself with a request (its configure()); a joint command from a
    // session that never did is not obeyed.
    if (rx_.request == hal_command_t::REQUEST_NONE)
      r = Reject::Session;
    else
      new_session = true;
  }
  if (r == Reject::None && !new_session && have_command_) {
    if (rx_.sequence == counters_.last_command_sequence) r = Reject::Duplicate;
    else if (rx_.sequence < counters_.last_command_sequence) r = Reject::Old;
  }
  // A host configured for another robot hears the bridge's state once per period (no echo):
  // its configure() then says why instead of timing out.
  if (r == Reject::Length || r == Reject::Description) announce_ = true;
  if (lcm_wire::countRejection(r, counters_, &LcmBridgeCounters::rejected_session)) return;
  if (new_session) session_ = rx_.session;
  have_command_ = true;
  counters_.last_command_sequence = rx_.sequence;

  const int cap = static_cast<int>(queue_.size());
  if (queue_count_ == cap) {
    queue_head_ = (queue_head_ + 1) % cap;
    --queue_count_;
    ++counters_.queue_overflows;
  }
  // Swapping keeps both sized (vectors exchange their buffers).
  std::swap(queue_[static_cast<size_t>((queue_head_ + queue_count_) % cap)], rx_);
  ++queue_count_;
}

// ---- service -----------------------------------------------------------------------------

int LcmBridge::receive() {
  if (!open_) return -1;
  bool limit_hit = false;
  lcm_wire::pump(lcm_->getUnderlyingLCM(), options_.max_messages_per_service, limit_hit, tuned_fd_, tuned_tcp_);
  return queue_count_;
}

int LcmBridge::service() {
  if (!open_) return -1;
  receive();

  int handled = 0;
  bool got_command = false;
  bool stepped = false;
  const int cap = static_cast<int>(queue_.size());
  while (queue_count_ > 0) {
    const hal_command_t& c = queue_[static_cast<size_t>(queue_head_)];
    queue_head_ = (queue_head_ + 1) % cap;
    --queue_count_;
    if (c.request == hal_command_t::REQUEST_NONE) got_command = true;
    handle(c, stepped);
    ++handled;
  }

  if (announce_) {
    announce_ = false;
    if (handled == 0) readAndPublish();
  }

  if (backend_.lifecycleState() == LifecycleState::Active) {
    if (got_command)
      idle_periods_ = 0;
    else if (idle_periods_ < options_.watchdog_periods)
      ++idle_periods_;
    if (!watchdog_hold_ && idle_periods_ >= options_.watchdog_periods) {
      watchdog_hold_ = true;
      ++counters_.watchdog_trips;
      error_.set("watchdog: no valid command for %d periods; holding (DampedHold) until the next activate",
                 options_.watchdog_periods);
    }
    // The servos get their command every period, the hold's included.
    if (watchdog_hold_ && !stepped) {
      holdCommand();
      step(hold_);
      ++counters_.watchdog_hold_periods;
    } else if (options_.repeat_last_command && !stepped && have_last_command_) {
      step(command_);
      ++counters_.commands_repeated;
    }
  } else {
    idle_periods_ = 0;
  }
  return handled;
}

void LcmBridge::handle(const hal_command_t& c, bool& stepped) {
  echo_session_ = c.session;
  echo_sequence_ = c.sequence;
  echo_stamp_ns_ = c.stamp_ns;
  switch (c.request) {
    case hal_command_t::REQUEST_NONE: {
      if (backend_.lifecycleState() != LifecycleState::Active) {
        ++counters_.commands_not_active;
        error_.set("a joint command arrived while the backend was %s; not applied",
                   toString(backend_.lifecycleState()));
        readAndPublish();
        return;
      }
      if (watchdog_hold_) {
        holdCommand();
        step(hold_);
        ++counters_.commands_held;
        stepped = true;
        return;
      }
      command_.stamp_ns = c.stamp_ns;
      command_.mode = static_cast<ServoMode>(c.mode);
      for (int i = 0; i < n_; ++i) {
        const auto k = static_cast<size_t>(i);
        command_.position[i] = c.position[k];
        command_.velocity_ff[i] = c.velocity_ff[k];
        command_.torque_ff[i] = c.torque_ff[k];
      }
      step(command_);
      have_last_command_ = true;
      ++counters_.commands_applied;
      stepped = true;
      return;
    }
    case hal_command_t::REQUEST_ACTIVATE:
      ++counters_.requests_handled;
      error_.clear();  // the bridge's own first error since the last activate request
      if (backend_.lifecycleState() == LifecycleState::Inactive) {
        noteStatus(backend_.activate());
        have_applied_ = false;  // the backend holds where it is; no command applied yet
      }
      have_last_command_ = false;
      watchdog_hold_ = false;
      idle_periods_ = 0;
      readAndPublish();
      return;
    case hal_command_t::REQUEST_DEACTIVATE:
      ++counters_.requests_handled;
      if (backend_.lifecycleState() == LifecycleState::Active) noteStatus(backend_.deactivate());
      have_last_command_ = false;
      watchdog_hold_ = false;
      idle_periods_ = 0;
      readAndPublish();
      return;
    default:  // REQUEST_STATE (values were range-checked on arrival)
      ++counters_.requests_handled;
      readAndPublish();
      return;
  }
}

void LcmBridge::holdCommand() {
  hold_.stamp_ns = backend_.clock().nowNs();
  hold_.mode = ServoMode::DampedHold;
  // Hold the last target the backend applied, or where the joints are if none was.
  if (have_applied_)
    hold_.position = applied_.position;
  else
    hold_.position = state_.joint_position;
  hold_.velocity_ff.setZero();
  hold_.torque_ff.setZero();
}

void LcmBridge::step(const JointCommand& command) {
  const HalStatus st = backend_.write(command, applied_);
  noteStatus(st);
  if (st != HalStatus::Error) have_applied_ = true;
  readAndPublish();
}

void LcmBridge::noteStatus(HalStatus st) {
  if (st == HalStatus::Error) {
    ++counters_.backend_errors;
    last_status_ = HalStatus::Error;
  } else if (st == HalStatus::Deactivate && last_status_ != HalStatus::Error) {
    last_status_ = HalStatus::Deactivate;
  }
}

HalStatus LcmBridge::publishState() {
  if (!open_) {
    error_.set("publishState: call open() first");
    return HalStatus::Error;
  }
  const uint64_t errors = counters_.publish_errors;
  readAndPublish();
  return counters_.publish_errors == errors ? HalStatus::Ok : HalStatus::Error;
}

// ---- outgoing ----------------------------------------------------------------------------

void LcmBridge::readAndPublish() {
  const LifecycleState lc = backend_.lifecycleState();
  const bool readable = lc == LifecycleState::Inactive || lc == LifecycleState::Active;
  if (readable) noteStatus(backend_.read(state_));

  hal_state_t& m = tx_;
  uint64_t& sanitized = counters_.sanitized_values;
  m.sequence = counters_.last_state_sequence + 1;
  m.stamp_ns = readable ? state_.stamp_ns : backend_.clock().nowNs();
  m.utime = m.stamp_ns / 1000;
  m.description_hash = description_hash_;
  m.command_session = echo_session_;
  m.command_sequence = echo_sequence_;
  m.command_stamp_ns = echo_stamp_ns_;
  m.lifecycle = lcm_wire::lifecycleCode(lc);
  m.backend_status = static_cast<int8_t>(last_status_);
  m.watchdog_hold = watchdog_hold_ ? 1 : 0;
  m.rejected_commands = static_cast<int32_t>(
      std::min<uint64_t>(counters_.rejected(), static_cast<uint64_t>(std::numeric_limits<int32_t>::max())));
  const char* text = backend_.lastError();
  if (text == nullptr || text[0] == '\0') text = error_.c_str();
  if (!readable && text[0] == '\0') text = "the backend is not configured";
  std::memset(m.last_error, 0, sizeof m.last_error);
  std::memcpy(m.last_error, text, strnlen(text, sizeof m.last_error - 1));

  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    bool ok = readable && state_.joint_valid[i];
    m.joint_position[k] = finiteOrZero(state_.joint_position[i], ok, sanitized);
    m.joint_velocity[k] = finiteOrZero(state_.joint_velocity[i], ok, sanitized);
    m.joint_torque[k] = finiteOrZero(state_.joint_torque[i], ok, sanitized);
    m.joint_stamp_ns[k] = state_.joint_stamp_ns[i];
    m.joint_valid[k] = ok ? 1 : 0;
    JointStatus status = readable ? state_.joint_status[k] : JointStatus::Stale;
    if (!lcm_wire::validJointStatusCode(static_cast<int>(status))) {
      status = JointStatus::ServoFault;  // a status this build does not know: assume the worst
      ++sanitized;
    }
    if (watchdog_hold_ && (status == JointStatus::Ok || status == JointStatus::Stale ||
                           status == JointStatus::LinkErrors))
      status = JointStatus::ServoHold;
    m.joint_status[k] = static_cast<int8_t>(status);
    bool applied_ok = true;
    m.applied_position[k] = finiteOrZero(applied_.position[i], applied_ok, sanitized);
    m.applied_velocity_ff[k] = finiteOrZero(applied_.velocity_ff[i], applied_ok, sanitized);
    m.applied_torque_ff[k] = finiteOrZero(applied_.torque_ff[i], applied_ok, sanitized);
  }
  m.applied_mode = lcm_wire::validModeCode(static_cast<int>(applied_.mode))
                       ? static_cast<int8_t>(applied_.mode)
                       : hal_state_t::MODE_OFF;

  m.num_ft_sensors = static_cast<int8_t>(n_ft_);
  for (int s = 0; s < 2; ++s) {
    const bool present = s < n_ft_;
    const ForceTorqueSample* ft = present ? &state_.force_torque[static_cast<size_t>(s)] : nullptr;
    bool ok = readable && present && ft->valid;
    for (int a = 0; a < 3; ++a) {
      m.ft_force[s][a] = present ? finiteOrZero(ft->force_sensor[a], ok, sanitized) : 0.0;
      m.ft_torque[s][a] = present ? finiteOrZero(ft->torque_sensor[a], ok, sanitized) : 0.0;
    }
    m.ft_stamp_ns[s] = present ? ft->stamp_ns : 0;
    m.ft_valid[s] = ok ? 1 : 0;
  }
  const ImuSample& imu = state_.imu;
  bool imu_ok = readable && imu.valid;
  m.imu_orientation_wxyz[0] = finiteOrZero(imu.orientation_world_imu.w(), imu_ok, sanitized);
  m.imu_orientation_wxyz[1] = finiteOrZero(imu.orientation_world_imu.x(), imu_ok, sanitized);
  m.imu_orientation_wxyz[2] = finiteOrZero(imu.orientation_world_imu.y(), imu_ok, sanitized);
  m.imu_orientation_wxyz[3] = finiteOrZero(imu.orientation_world_imu.z(), imu_ok, sanitized);
  for (int a = 0; a < 3; ++a) {
    m.imu_angular_velocity[a] = finiteOrZero(imu.angular_velocity_imu[a], imu_ok, sanitized);
    m.imu_linear_acceleration[a] = finiteOrZero(imu.linear_acceleration_imu[a], imu_ok, sanitized);
  }
  m.imu_stamp_ns = imu.stamp_ns;
  m.imu_valid = imu_ok ? 1 : 0;

  // The status goes out with this state; the next one reports the calls made for it.
  last_status_ = HalStatus::Ok;
  const int size = static_cast<int>(tx_buffer_.size());
  if (m.encode(tx_buffer_.data(), 0, size) != size ||
      lcm_publish(lcm_->getUnderlyingLCM(), state_channel_.c_str(), tx_buffer_.data(),
                  static_cast<unsigned int>(size)) != 0) {
    ++counters_.publish_errors;
    return;
  }
  counters_.last_state_sequence = m.sequence;
  ++counters_.states_published;
}

}  // namespace softwalk::hal
