#include "softwalk/hal/lcm_hal.hpp"

#include "lcm_wire.hpp"

#include <lcm/lcm-cpp.hpp>
#include <lcm/lcm.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <utility>

namespace softwalk::hal {

using lcm_wire::Reject;
using softwalk_lcm::hal_command_t;
using softwalk_lcm::hal_state_t;

int64_t MonotonicClock::nowNs() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// LCM calls C function pointers; this is the one place that turns the user pointer back
// into the HAL. The C API is used rather than lcm::LCM::subscribeFunction because the C++
// wrapper builds a std::string from the channel name for every message, which allocates for
// names longer than the small-string buffer (ours are).
struct LcmHalCallbacks {
  static void onState(const lcm_recv_buf_t* rbuf, const char* /*channel*/, void* user) {
    static_cast<LcmHal*>(user)->onStateMessage(rbuf->data, rbuf->data_size);
  }
};

namespace {

int64_t makeSession() {
  const auto t = static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const uint64_t v = t ^ (static_cast<uint64_t>(::getpid()) << 40);
  return static_cast<int64_t>((v & 0x7fffffffffffffffULL) | 1ULL);
}

}  // namespace

LcmHal::LcmHal(LcmHalOptions options) : options_(std::move(options)) {
  if (options_.clock != nullptr) clock_ = options_.clock;
}

LcmHal::~LcmHal() {
  if (subscription_ != nullptr && lcm_ != nullptr)
    lcm_unsubscribe(lcm_->getUnderlyingLCM(), subscription_);
}

HalStatus LcmHal::fail(const char* what) {
  error_.set("%s", what);
  return HalStatus::Error;
}

LifecycleState LcmHal::bridgeLifecycle() const {
  return lcm_wire::validLifecycleCode(latest_.lifecycle) ? static_cast<LifecycleState>(latest_.lifecycle)
                                                         : LifecycleState::Unconfigured;
}

int LcmHal::fileno() const { return lcm_ != nullptr ? lcm_get_fileno(lcm_->getUnderlyingLCM()) : -1; }

// ---- lifecycle ---------------------------------------------------------------------------

HalStatus LcmHal::init(const HalDescription& desc) {
  if (lifecycle_ == LifecycleState::Active) return fail("init: deactivate() first");
  error_.clear();
  if (desc.joint_names.empty()) return fail("init: no joints");
  // hal_state_t is encoded into an int-sized buffer: keep far from that bound.
  if (desc.joint_names.size() > 4096) return fail("init: more than 4096 joints");
  if (desc.ft_sensor_frames.size() > 2) {
    error_.set("init: %zu F/T sensors, hal_state_t carries at most 2", desc.ft_sensor_frames.size());
    return HalStatus::Error;
  }
  if (!std::isfinite(desc.control_period_s) || desc.control_period_s <= 0.0)
    return fail("init: control_period_s must be finite and > 0");
  if (!lcm_wire::validChannelPrefix(options_.channel_prefix))
    return fail("init: channel_prefix must be letters, digits and '_' (LCM subscribes by regex)");
  if (options_.channel_prefix.size() > 50) return fail("init: channel_prefix longer than 50 characters");
  if (options_.stale_ticks < 1) return fail("init: stale_ticks must be >= 1");
  if (options_.echo_lag_tolerance < 0) return fail("init: echo_lag_tolerance must be >= 0");
  if (options_.max_messages_per_read < 1) return fail("init: max_messages_per_read must be >= 1");
  if (!(options_.handshake_timeout_s > 0.0) || !(options_.handshake_resend_s > 0.0))
    return fail("init: handshake_timeout_s and handshake_resend_s must be > 0");
  if (options_.lcm == nullptr && options_.lcm_url.empty())
    return fail("init: no LCM: give a shared instance (lcm) or a URL (lcm_url)");

  desc_ = desc;
  n_ = static_cast<int>(desc.joint_names.size());
  n_ft_ = static_cast<int>(desc.ft_sensor_frames.size());
  command_channel_ = options_.channel_prefix + "_COMMAND";
  state_channel_ = options_.channel_prefix + "_STATE";
  description_hash_ = static_cast<int64_t>(lcm_wire::descriptionHash(desc));
  lifecycle_ = LifecycleState::Initialized;
  return HalStatus::Ok;
}

HalStatus LcmHal::configure() {
  if (lifecycle_ != LifecycleState::Initialized && lifecycle_ != LifecycleState::Inactive)
    return fail("configure: call init() first");
  error_.clear();
  lifecycle_ = LifecycleState::Initialized;  // until the handshake succeeds

  if (lcm_ == nullptr) {
    if (options_.lcm != nullptr) {
      lcm_ = options_.lcm;
    } else {
      owned_lcm_ = std::make_unique<lcm::LCM>(options_.lcm_url);
      if (!owned_lcm_->good()) {
        owned_lcm_.reset();
        error_.set("configure: cannot open LCM URL \"%.100s\"", options_.lcm_url.c_str());
        return HalStatus::Error;
      }
      lcm_ = owned_lcm_.get();
    }
  }

  // Everything read()/write() touch is sized here, once.
  lcm_wire::sizeState(rx_, n_);
  lcm_wire::sizeState(latest_, n_);
  lcm_wire::sizeCommand(tx_, n_);
  tx_buffer_.assign(static_cast<size_t>(tx_.getEncodedSize()), 0);
  state_size_ = static_cast<uint32_t>(latest_.getEncodedSize());
  state_fingerprint_ = hal_state_t::getHash();
  (void)hal_command_t::getHash();  // its function-local static, initialised outside the tick
  bridge_applied_.resize(n_);
  session_ = options_.session != 0 ? options_.session : makeSession();
  // The command sequence keeps increasing over the HAL's life: a bridge that served this
  // session before refuses anything not newer.
  const int64_t last_command_sequence = counters_.last_command_sequence;
  counters_ = LcmHalCounters{};
  counters_.last_command_sequence = last_command_sequence;
  have_state_ = fresh_ = latest_late_ = waited_ = false;
  reads_without_state_ = 0;

  if (subscription_ == nullptr) {
    subscription_ = lcm_subscribe(lcm_->getUnderlyingLCM(), state_channel_.c_str(),
                                  &LcmHalCallbacks::onState, this);
    if (subscription_ == nullptr) return fail("configure: cannot subscribe to the state channel");
  }

  if (!handshake(hal_command_t::REQUEST_STATE, "configure")) return HalStatus::Error;
  const LifecycleState b = bridgeLifecycle();
  if (b != LifecycleState::Inactive && b != LifecycleState::Active) {
    error_.set("configure: the bridge's backend is %s; the bridge configures it before serving",
               toString(b));
    return HalStatus::Error;
  }
  if (latest_.backend_status == hal_state_t::STATUS_ERROR) {
    latest_.last_error[sizeof latest_.last_error - 1] = 0;
    error_.set("configure: the bridge's backend reports an error: %.100s",
               reinterpret_cast<const char*>(latest_.last_error));
    return HalStatus::Error;
  }
  lifecycle_ = LifecycleState::Inactive;
  return HalStatus::Ok;
}

HalStatus LcmHal::activate() {
  if (lifecycle_ != LifecycleState::Inactive) return fail("activate: call configure() first");
  if (!handshake(hal_command_t::REQUEST_ACTIVATE, "activate")) {
    // The bridge may have activated and only its answer been lost: ask it, best effort, to
    // leave the servos in its safe state rather than energised with nobody commanding.
    publishCommand(hal_command_t::REQUEST_DEACTIVATE, hal_command_t::MODE_DAMPED_HOLD, clock_->nowNs());
    return HalStatus::Error;
  }
  if (bridgeLifecycle() != LifecycleState::Active) {
    latest_.last_error[sizeof latest_.last_error - 1] = 0;
    error_.set("activate: the bridge's backend did not activate (%s): %.100s",
               toString(bridgeLifecycle()), reinterpret_cast<const char*>(latest_.last_error));
    return HalStatus::Error;
  }
  lifecycle_ = LifecycleState::Active;
  // The state that answered the request is the first read().
  fresh_ = true;
  reads_without_state_ = 0;
  return HalStatus::Ok;
}

HalStatus LcmHal::deactivate() {
  if (lifecycle_ != LifecycleState::Active) return fail("deactivate: not active");
  lifecycle_ = LifecycleState::Inactive;  // no write() from here, whatever the bridge answers
  if (!handshake(hal_command_t::REQUEST_DEACTIVATE, "deactivate")) return HalStatus::Error;
  if (bridgeLifecycle() == LifecycleState::Active)
    return fail("deactivate: the bridge's backend is still active");
  return HalStatus::Ok;
}

bool LcmHal::handshake(int8_t request, const char* what) {
  using Steady = std::chrono::steady_clock;
  const auto start = Steady::now();
  const auto deadline = start + std::chrono::duration_cast<Steady::duration>(
                                    std::chrono::duration<double>(options_.handshake_timeout_s));
  const auto resend = std::chrono::duration_cast<Steady::duration>(
      std::chrono::duration<double>(options_.handshake_resend_s));
  const LcmHalCounters before = counters_;
  auto next_send = start;
  int64_t first_sequence = 0;
  bool publish_failed = false;
  for (;;) {
    // Look for the answer before deciding to send again: a harness whose wait_hook serves
    // the bridge synchronously then sends exactly one request, however slow the machine.
    bool limit_hit = false;
    lcm_wire::pump(lcm_->getUnderlyingLCM(), options_.max_messages_per_read, limit_hit, tuned_fd_, tuned_tcp_);
    // Any answer to this request or a later resend of it will do.
    if (first_sequence != 0 && have_state_ && latest_.command_sequence >= first_sequence) return true;
    const auto now = Steady::now();
    if (now >= deadline) break;
    if (now >= next_send) {
      if (publishCommand(request, hal_command_t::MODE_DAMPED_HOLD, clock_->nowNs())) {
        if (first_sequence == 0) first_sequence = counters_.last_command_sequence;
      } else {
        publish_failed = true;  // tcpq may be reconnecting: try again at the next resend
      }
      next_send = now + resend;
    }
    if (options_.wait_hook)
      options_.wait_hook();
    else
      lcm_wire::waitReadable(lcm_->getUnderlyingLCM(), 1);
  }

  // The likeliest cause first.
  const char* why = "no answer (is the bridge running on this LCM URL and prefix?)";
  if (counters_.rejected_description > before.rejected_description)
    why = "the bridge has another HalDescription (joints, order, sensors)";
  else if (counters_.rejected_length > before.rejected_length)
    why = "the bridge has another joint or F/T sensor count";
  else if (counters_.rejected() > before.rejected())
    why = "the bridge's states were refused (see counters())";
  else if (counters_.ignored_other_session > before.ignored_other_session)
    why = "the bridge answers another session (another host?)";
  else if (first_sequence == 0 && publish_failed)
    why = "publishing the request failed (is the LCM relay up?)";
  error_.set("%.12s: no state on %.40s within %.3g s: %.64s", what, state_channel_.c_str(),
             options_.handshake_timeout_s, why);
  return false;
}

// ---- messages ----------------------------------------------------------------------------

bool LcmHal::publishCommand(int8_t request, int8_t mode, int64_t stamp_ns) {
  const int64_t sequence = counters_.last_command_sequence + 1;
  tx_.sequence = sequence;
  tx_.session = session_;
  tx_.description_hash = description_hash_;
  tx_.stamp_ns = stamp_ns;
  tx_.utime = stamp_ns / 1000;
  tx_.request = request;
  tx_.mode = mode;
  if (request != hal_command_t::REQUEST_NONE) {
    // A request moves nothing; zeros keep the message free of stale targets.
    std::fill(tx_.position.begin(), tx_.position.end(), 0.0);
    std::fill(tx_.velocity_ff.begin(), tx_.velocity_ff.end(), 0.0);
    std::fill(tx_.torque_ff.begin(), tx_.torque_ff.end(), 0.0);
  }
  const int size = static_cast<int>(tx_buffer_.size());
  if (tx_.encode(tx_buffer_.data(), 0, size) != size) {
    ++counters_.publish_errors;
    return false;
  }
  // The sequence is used up even if the publish fails: the bridge only needs it increasing.
  counters_.last_command_sequence = sequence;
  if (lcm_publish(lcm_->getUnderlyingLCM(), command_channel_.c_str(), tx_buffer_.data(),
                  static_cast<unsigned int>(size)) != 0) {
    ++counters_.publish_errors;
    return false;
  }
  ++counters_.commands_sent;
  return true;
}

void LcmHal::onStateMessage(const void* data, uint32_t size) {
  Reject r = lcm_wire::checkRaw(data, size, state_fingerprint_, n_, state_size_);
  if (r == Reject::None) {
    // After the raw checks the decoder neither throws nor allocates (every array is already
    // num_joints long); the guard is for a decoder that disagrees with the checks, because
    // nothing may unwind through LCM's C frames.
    try {
      if (rx_.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) r = Reject::Size;
    } catch (...) {
      r = Reject::Size;
    }
  }
  if (r == Reject::None) r = lcm_wire::checkStateValues(rx_, n_ft_);
  if (r == Reject::None && rx_.description_hash != description_hash_) r = Reject::Description;
  if (r == Reject::None && rx_.command_session != session_) {
    ++counters_.ignored_other_session;
    return;
  }
  if (r == Reject::None && have_state_) {
    if (rx_.sequence == counters_.last_state_sequence) r = Reject::Duplicate;
    else if (rx_.sequence < counters_.last_state_sequence) r = Reject::Old;
  }
  if (lcm_wire::countRejection(r, counters_, &LcmHalCounters::ignored_other_session)) return;

  // Accepted. Swapping keeps both messages sized (vectors exchange their buffers).
  std::swap(rx_, latest_);
  ++counters_.states_accepted;
  counters_.last_state_sequence = latest_.sequence;
  counters_.last_echo = latest_.command_sequence;
  counters_.last_echo_lag = counters_.last_command_sequence - latest_.command_sequence;
  latest_late_ = counters_.last_echo_lag > options_.echo_lag_tolerance;
  if (latest_late_) ++counters_.late_states;
  have_state_ = true;
  fresh_ = true;

  bridge_applied_.stamp_ns = latest_.command_stamp_ns;
  bridge_applied_.mode = static_cast<ServoMode>(latest_.applied_mode);
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    bridge_applied_.position[i] = latest_.applied_position[k];
    bridge_applied_.velocity_ff[i] = latest_.applied_velocity_ff[k];
    bridge_applied_.torque_ff[i] = latest_.applied_torque_ff[k];
  }
}

void LcmHal::fillState(RobotState& state, bool stale) const {
  const hal_state_t& m = latest_;
  state.stamp_ns = m.stamp_ns;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    state.joint_position[i] = m.joint_position[k];
    state.joint_velocity[i] = m.joint_velocity[k];
    state.joint_torque[i] = m.joint_torque[k];
    state.joint_stamp_ns[i] = m.joint_stamp_ns[k];
    JointStatus status = static_cast<JointStatus>(m.joint_status[k]);
    if (latest_late_ && status == JointStatus::Ok) status = JointStatus::LinkErrors;
    state.joint_valid[i] = !stale && m.joint_valid[k] != 0;
    // No state at all is the link's failure (transport or bridge), every joint at once, not
    // a servo's: LinkErrors, so that the safety filter holds and does not presume the
    // servos dead and switch them off after servo_fault_ticks.
    state.joint_status[k] = stale ? JointStatus::LinkErrors : status;
  }
  for (int s = 0; s < n_ft_; ++s) {
    ForceTorqueSample& ft = state.force_torque[static_cast<size_t>(s)];
    ft.force_sensor = Eigen::Vector3d(m.ft_force[s][0], m.ft_force[s][1], m.ft_force[s][2]);
    ft.torque_sensor = Eigen::Vector3d(m.ft_torque[s][0], m.ft_torque[s][1], m.ft_torque[s][2]);
    ft.stamp_ns = m.ft_stamp_ns[s];
    ft.valid = !stale && m.ft_valid[s] != 0;
  }
  ImuSample& imu = state.imu;
  imu.orientation_world_imu = Eigen::Quaterniond(m.imu_orientation_wxyz[0], m.imu_orientation_wxyz[1],
                                                 m.imu_orientation_wxyz[2], m.imu_orientation_wxyz[3]);
  imu.angular_velocity_imu = Eigen::Vector3d(m.imu_angular_velocity[0], m.imu_angular_velocity[1],
                                             m.imu_angular_velocity[2]);
  imu.linear_acceleration_imu = Eigen::Vector3d(
      m.imu_linear_acceleration[0], m.imu_linear_acceleration[1], m.imu_linear_acceleration[2]);
  imu.stamp_ns = m.imu_stamp_ns;
  imu.valid = !stale && m.imu_valid != 0;
}

LcmHal::StateWait LcmHal::waitForState(int64_t timeout_ns) {
  if (lifecycle_ != LifecycleState::Inactive && lifecycle_ != LifecycleState::Active) {
    error_.set("waitForState: call configure() first");
    return StateWait::Error;
  }
  const int64_t deadline_ns = monotonic_.nowNs() + std::max<int64_t>(timeout_ns, 0);
  lcm_t* lcm = lcm_->getUnderlyingLCM();
  for (;;) {
    if (fresh_) {
      waited_ = true;
      return StateWait::Arrived;
    }
    // One message at a time: the wait ends at the first accepted state, the rest stay queued
    // for the next waits.
    bool limit_hit = false;
    if (lcm_wire::pump(lcm, 1, limit_hit, tuned_fd_, tuned_tcp_) > 0) continue;
    const int64_t left_ns = deadline_ns - monotonic_.nowNs();
    if (left_ns <= 0) return StateWait::Timeout;
    const int fd = lcm_get_fileno(lcm);
    timespec ts{static_cast<time_t>(left_ns / 1000000000), static_cast<long>(left_ns % 1000000000)};
    if (fd < 0) {
      ::nanosleep(&ts, nullptr);
      continue;
    }
    pollfd p{fd, POLLIN, 0};
    ::ppoll(&p, 1, &ts, nullptr);  // EINTR (a stop signal): the loop looks again
  }
}

// ---- read / write ------------------------------------------------------------------------

HalStatus LcmHal::read(RobotState& state) {
  if (lifecycle_ != LifecycleState::Inactive && lifecycle_ != LifecycleState::Active)
    return fail("read: call configure() first");
  if (state.joint_position.size() != n_ || state.joint_velocity.size() != n_ ||
      state.joint_torque.size() != n_ || state.joint_stamp_ns.size() != n_ ||
      state.joint_valid.size() != n_ || state.joint_status.size() != static_cast<size_t>(n_) ||
      state.force_torque.size() != static_cast<size_t>(n_ft_))
    return fail("read: RobotState not sized with resize(num_joints, num_ft_sensors)");

  // The state waitForState() stopped at is this read's: pumping on would replace it by a
  // later one, and a triggered loop would skip a state of its backlog.
  const bool waited = waited_;
  waited_ = false;
  if (!(waited && fresh_)) {
    bool limit_hit = false;
    lcm_wire::pump(lcm_->getUnderlyingLCM(), options_.max_messages_per_read, limit_hit, tuned_fd_, tuned_tcp_);
    if (limit_hit) ++counters_.read_limit_hits;
  }
  // While Inactive the bridge steps nothing and sends states only on request: poll, so that
  // the next read has a fresh one.
  if (lifecycle_ == LifecycleState::Inactive)
    publishCommand(hal_command_t::REQUEST_STATE, hal_command_t::MODE_DAMPED_HOLD, clock_->nowNs());

  bool stale = false;
  const bool new_state = fresh_;
  if (fresh_) {
    fresh_ = false;
    reads_without_state_ = 0;
  } else {
    if (reads_without_state_ < options_.stale_ticks) ++reads_without_state_;
    stale = reads_without_state_ >= options_.stale_ticks;
    if (stale) ++counters_.stale_reads;
  }
  fillState(state, stale);

  // The bridge's word comes once, with the state that carries it: a caller that stops on
  // it can still read (and command the safe state) afterwards.
  if (new_state && latest_.backend_status == hal_state_t::STATUS_ERROR) {
    latest_.last_error[sizeof latest_.last_error - 1] = 0;
    error_.set("bridge: %.150s", reinterpret_cast<const char*>(latest_.last_error));
    return HalStatus::Error;
  }
  if (new_state && latest_.backend_status == hal_state_t::STATUS_DEACTIVATE) return HalStatus::Deactivate;
  if (new_state && lifecycle_ == LifecycleState::Active && bridgeLifecycle() != LifecycleState::Active) {
    // Nobody applies our commands any more (the backend dropped out on its own).
    error_.set("bridge: its backend is %s, no longer active", toString(bridgeLifecycle()));
    return HalStatus::Error;
  }
  return HalStatus::Ok;
}

HalStatus LcmHal::write(const JointCommand& desired, JointCommand& applied) {
  if (lifecycle_ != LifecycleState::Active) return fail("write: not active");
  if (desired.position.size() != n_ || desired.velocity_ff.size() != n_ ||
      desired.torque_ff.size() != n_ || applied.position.size() != n_ ||
      applied.velocity_ff.size() != n_ || applied.torque_ff.size() != n_)
    return fail("write: JointCommand not sized with resize(num_joints)");
  if (!desired.position.allFinite() || !desired.velocity_ff.allFinite() ||
      !desired.torque_ff.allFinite())
    return fail("write: non-finite value in the command; not sent");
  if (!lcm_wire::validModeCode(static_cast<int>(desired.mode)))
    return fail("write: unknown servo mode; not sent");

  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<size_t>(i);
    tx_.position[k] = desired.position[i];
    tx_.velocity_ff[k] = desired.velocity_ff[i];
    tx_.torque_ff[k] = desired.torque_ff[i];
  }
  if (!publishCommand(hal_command_t::REQUEST_NONE, static_cast<int8_t>(desired.mode), desired.stamp_ns))
    return fail("write: publishing the command failed");
  if (&applied != &desired) {
    applied.stamp_ns = desired.stamp_ns;
    applied.mode = desired.mode;
    applied.position = desired.position;
    applied.velocity_ff = desired.velocity_ff;
    applied.torque_ff = desired.torque_ff;
  }
  return HalStatus::Ok;
}

}  // namespace softwalk::hal
