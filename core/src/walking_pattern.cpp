#include "softwalk/walking_pattern.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace softwalk {

namespace {

[[noreturn]] void failConfig(const std::string& field, const std::string& expected, double got) {
  std::ostringstream os;
  os << "walking pattern config: " << field << " must be " << expected << " (got " << got << ")";
  throw std::invalid_argument(os.str());
}

void requirePositive(double value, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) failConfig(field, "finite and > 0", value);
}

bool finitePose(const FootPose& pose) {
  return pose.position_world.allFinite() && std::isfinite(pose.yaw_rad);
}

// Longest preview accepted: 10 s. Beyond that the gains are zero to machine precision
// anyway and the buffer only costs time.
constexpr double kMaxPreviewHorizonS = 10.0;
constexpr int kMaxFootstepCapacity = 100000;

}  // namespace

void validateWalkingPatternConfig(const WalkingPatternConfig& c) {
  requirePositive(c.com_height_m, "com_height_m");
  requirePositive(c.gravity_m_s2, "gravity_m_s2");
  requirePositive(c.dt_s, "dt_s");
  if (c.dt_s > 0.1) failConfig("dt_s", "<= 0.1 s", c.dt_s);
  requirePositive(c.preview_horizon_s, "preview_horizon_s");
  if (c.preview_horizon_s > kMaxPreviewHorizonS)
    failConfig("preview_horizon_s", "<= 10 s", c.preview_horizon_s);
  if (c.preview_horizon_s < c.dt_s)
    failConfig("preview_horizon_s", "at least one control period dt_s", c.preview_horizon_s);
  requirePositive(c.zmp_error_weight, "zmp_error_weight");
  requirePositive(c.jerk_weight, "jerk_weight");
  if (c.dsp_interpolation != DspZmpInterpolation::Linear &&
      c.dsp_interpolation != DspZmpInterpolation::Cubic)
    failConfig("dsp_interpolation", "Linear or Cubic", static_cast<double>(c.dsp_interpolation));
  if (!std::isfinite(c.start_lead_s) || c.start_lead_s < 0.0)
    failConfig("start_lead_s", "finite and >= 0", c.start_lead_s);
  validateSwingTrajectoryConfig(c.swing);
  if (c.footstep_capacity < 2 || c.footstep_capacity > kMaxFootstepCapacity)
    failConfig("footstep_capacity", "in [2, 100000]", c.footstep_capacity);
  requirePositive(c.settle_position_tolerance_m, "settle_position_tolerance_m");
  requirePositive(c.settle_velocity_tolerance_m_s, "settle_velocity_tolerance_m_s");
  requirePositive(c.settle_acceleration_tolerance_m_s2, "settle_acceleration_tolerance_m_s2");
}

PreviewGains computePreviewGains(double dt_s, double com_height_m, double gravity_m_s2,
                                 double zmp_error_weight, double jerk_weight, int horizon_ticks) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s) || !(com_height_m > 0.0) || !std::isfinite(com_height_m) ||
      !(gravity_m_s2 > 0.0) || !std::isfinite(gravity_m_s2) || !(zmp_error_weight > 0.0) ||
      !std::isfinite(zmp_error_weight) || !(jerk_weight > 0.0) || !std::isfinite(jerk_weight) ||
      horizon_ticks < 1)
    throw std::invalid_argument(
        "preview gains: dt, COM height, gravity and weights must be finite and > 0, horizon >= 1 tick");

  using Mat3 = Eigen::Matrix3d;
  using Vec3 = Eigen::Vector3d;
  PreviewGains g;
  const double dt = dt_s;
  // Exact discretisation of the triple integrator with piecewise-constant jerk.
  g.a << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  g.b << dt * dt * dt / 6.0, 0.5 * dt * dt, dt;
  g.c << 1.0, 0.0, -com_height_m / gravity_m_s2;  // eq. (2): p = c - c'' z_c / g

  const Mat3 q = g.c.transpose() * zmp_error_weight * g.c;
  const double r = jerk_weight;

  // Structured doubling algorithm for X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q (Chu, Fan &
  // Lin 2005): with G = B R^-1 B', H = Q, iterate
  //   W = I + G H,  A <- A W^-1 A,  G <- G + A W^-1 G A',  H <- H + A' H W^-1 A,
  // H converging quadratically to the stabilising X.
  Mat3 ak = g.a;
  Mat3 gk = g.b * (1.0 / r) * g.b.transpose();
  Mat3 hk = q;
  bool converged = false;
  for (int it = 0; it < 200; ++it) {
    const Mat3 w = Mat3::Identity() + gk * hk;
    const Eigen::PartialPivLU<Mat3> lu(w);
    const Mat3 w_inv_a = lu.solve(ak);
    const Mat3 w_inv_g = lu.solve(gk);
    const Mat3 h_next = hk + ak.transpose() * hk * w_inv_a;
    const Mat3 g_next = gk + ak * w_inv_g * ak.transpose();
    const Mat3 a_next = ak * w_inv_a;
    const double change = (h_next - hk).cwiseAbs().maxCoeff();
    const double scale = std::max(1.0, h_next.cwiseAbs().maxCoeff());
    hk = 0.5 * (h_next + h_next.transpose());
    gk = 0.5 * (g_next + g_next.transpose());
    ak = a_next;
    g.doubling_iterations = it + 1;
    if (!hk.allFinite()) break;
    if (change <= 1e-14 * scale) {
      converged = true;
      break;
    }
  }
  if (!converged || !hk.allFinite())
    throw std::runtime_error("preview gains: the Riccati doubling did not converge");

  const Mat3& p = hk;
  g.riccati = p;
  const double denom = r + g.b.dot(p * g.b);
  g.feedback = (g.b.transpose() * p * g.a) / denom;
  g.closed_loop = g.a - g.b * g.feedback;

  const Mat3 residual_m = q + g.a.transpose() * p * g.a -
                          (g.a.transpose() * p * g.b) * (g.b.transpose() * p * g.a) / denom - p;
  g.dare_residual = residual_m.cwiseAbs().maxCoeff() / std::max(1.0, p.cwiseAbs().maxCoeff());
  const double spectral_radius =
      g.closed_loop.eigenvalues().cwiseAbs().maxCoeff();
  if (!(g.dare_residual < 1e-9) || !(spectral_radius < 1.0)) {
    std::ostringstream os;
    os << "preview gains: no stabilising Riccati solution (relative residual " << g.dare_residual
       << ", closed-loop spectral radius " << spectral_radius << ")";
    throw std::runtime_error(os.str());
  }

  // Preview gains f_j = (R + B'PB)^-1 B' (A_c')^(j-1) C' Qe, j = 1..N, and the tail.
  g.preview.resize(static_cast<std::size_t>(horizon_ticks));
  Vec3 v = g.c.transpose() * zmp_error_weight;
  for (int j = 0; j < horizon_ticks; ++j) {
    g.preview[static_cast<std::size_t>(j)] = g.b.dot(v) / denom;
    v = g.closed_loop.transpose() * v;
  }
  const Vec3 tail_v = (Mat3::Identity() - g.closed_loop.transpose()).partialPivLu().solve(v);
  g.preview_tail = g.b.dot(tail_v) / denom;
  return g;
}

// ---------------------------------------------------------------------------------------

void WalkingPatternGenerator::init(const WalkingPatternConfig& config, const InitialStance& stance,
                                   double start_time_s) {
  validateWalkingPatternConfig(config);
  const long horizon = std::lround(config.preview_horizon_s / config.dt_s);
  PreviewGains gains =
      computePreviewGains(config.dt_s, config.com_height_m, config.gravity_m_s2,
                          config.zmp_error_weight, config.jerk_weight, static_cast<int>(horizon));
  config_ = config;
  gains_ = std::move(gains);
  horizon_ = static_cast<int>(horizon);
  omega_sq_ = config.gravity_m_s2 / config.com_height_m;
  queue_.assign(static_cast<std::size_t>(config.footstep_capacity), StepEntry{});
  preview_x_.setZero(2 * (horizon_ + 1));
  preview_y_.setZero(2 * (horizon_ + 1));
  initialised_ = true;
  if (!reset(stance, start_time_s)) {
    initialised_ = false;
    throw std::invalid_argument("walking pattern: initial stance or start time is not finite");
  }
}

double WalkingPatternGenerator::tickTime(std::int64_t tick) const {
  // From the tick count, not accumulated: the same tick always has the same time.
  return start_time_s_ + static_cast<double>(tick) * config_.dt_s;
}

double WalkingPatternGenerator::nextTime() const { return tickTime(tick_); }

const WalkingPatternGenerator::StepEntry& WalkingPatternGenerator::entry(int queue_offset) const {
  return queue_[static_cast<std::size_t>((head_ + queue_offset) % static_cast<int>(queue_.size()))];
}

WalkingPatternGenerator::StepEntry& WalkingPatternGenerator::entryAt(int queue_offset) {
  return const_cast<StepEntry&>(entry(queue_offset));
}

bool WalkingPatternGenerator::resyncCom(const Eigen::Vector2d& com_world, const Eigen::Vector2d& com_vel_world) noexcept {
  if (!initialised_ || !com_world.allFinite() || !com_vel_world.allFinite()) return false;
  state_x_(0) = com_world.x() - origin_world_.x();
  state_y_(0) = com_world.y() - origin_world_.y();
  state_x_(1) = com_vel_world.x();
  state_y_(1) = com_vel_world.y();
  return true;
}

bool WalkingPatternGenerator::currentSwing(Footstep& step, FootPose& support, double& time_remaining_s) const noexcept {
  if (!initialised_ || count_ == 0 || head_landed_) return false;
  const StepEntry& h = entry(0);
  const double t = tickTime(tick_);
  if (t < h.ssp_start_s || t >= h.ssp_end_s) return false;
  step = h.step;
  support = h.support;
  time_remaining_s = h.ssp_end_s - t;
  return true;
}

bool WalkingPatternGenerator::shiftCurrentLanding(const Eigen::Vector2d& delta_xy, double min_remaining_s,
                                                  double max_duration_s) noexcept {
  if (!initialised_ || count_ == 0 || head_landed_ || !delta_xy.allFinite()) return false;
  StepEntry& h = entryAt(0);
  const double t = tickTime(tick_);
  if (t < h.ssp_start_s || t >= h.ssp_end_s) return false;
  const Eigen::Vector2d landing = h.step.touchdown.position_world.head<2>() + delta_xy;
  if (!h.swing.retarget(t - h.ssp_start_s, landing, min_remaining_s, max_duration_s)) return false;
  moveHeadLanding(delta_xy);
  refillPreview();
  return true;
}

bool WalkingPatternGenerator::touchdownNow(const Eigen::Vector2d& landing_xy, Eigen::Vector2d* landing_shift_xy) noexcept {
  if (!initialised_ || count_ == 0 || head_landed_ || !landing_xy.allFinite()) return false;
  StepEntry& h = entryAt(0);
  const double t = tickTime(tick_);
  if (t < h.ssp_start_s || t >= h.ssp_end_s) return false;
  const Eigen::Vector2d delta_xy = landing_xy - h.step.touchdown.position_world.head<2>();
  moveHeadLanding(delta_xy);
  if (landing_shift_xy) *landing_shift_xy = delta_xy;
  // The walk goes on from here: this step's DSP and every later step come earlier by the
  // swing time left.
  const double early = h.ssp_end_s - t;
  h.ssp_end_s = t;
  h.settle_end_s -= early;
  for (int i = 1; i < count_; ++i) {
    StepEntry& e = entryAt(i);
    e.dsp_start_s -= early;
    e.ssp_start_s -= early;
    e.ssp_end_s -= early;
    e.settle_end_s -= early;
  }
  refillPreview();
  return true;
}

void WalkingPatternGenerator::moveHeadLanding(const Eigen::Vector2d& delta_xy) noexcept {
  StepEntry& h = entryAt(0);
  const Eigen::Vector2d landing = h.step.touchdown.position_world.head<2>() + delta_xy;
  const Eigen::Vector2d old_rest = h.zmp_rest_world;
  h.step.touchdown.position_world.head<2>() = landing;
  h.zmp_rest_world = 0.5 * (landing + h.zmp_support_world);
  // Every later step moves with the landing; only what refers to the current support foot
  // stays: the next step's lift-off (that foot) and the start of its DSP when it starts
  // from the support foot's ZMP.
  bool other_side_moved = false;
  for (int i = 1; i < count_; ++i) {
    StepEntry& e = entryAt(i);
    FootPose liftoff = e.swing.liftoff();
    if (i >= 2) liftoff.position_world.head<2>() += delta_xy;
    e.step.touchdown.position_world.head<2>() += delta_xy;
    e.support.position_world.head<2>() += delta_xy;
    if (i >= 2) {
      e.zmp_start_world += delta_xy;
    } else if (e.zmp_start_world == old_rest) {
      e.zmp_start_world = h.zmp_rest_world;  // a pause at the middle of the feet first
    }
    e.zmp_support_world += delta_xy;
    e.zmp_rest_world += delta_xy;
    e.swing.set(liftoff, e.step.touchdown, e.step.ssp_duration_s, config_.swing);
    if (e.step.side != h.step.side) other_side_moved = true;
  }
  planned_feet_[static_cast<std::size_t>(index(h.step.side))].position_world.head<2>() += delta_xy;
  if (other_side_moved)
    planned_feet_[static_cast<std::size_t>(index(other(h.step.side)))].position_world.head<2>() += delta_xy;
}

double WalkingPatternGenerator::blend(double s) const {
  s = std::clamp(s, 0.0, 1.0);
  if (config_.dsp_interpolation == DspZmpInterpolation::Linear) return s;
  return s * s * (3.0 - 2.0 * s);
}

bool WalkingPatternGenerator::reset(const InitialStance& stance, double start_time_s) noexcept {
  if (!initialised_ || !finitePose(stance.feet[0]) || !finitePose(stance.feet[1])) return false;
  return resetFrom(stance, start_time_s, stance.midpointWorld().head<2>(), 0.0);
}

bool WalkingPatternGenerator::resetFrom(const InitialStance& stance, double start_time_s,
                                        const Eigen::Vector2d& com_world, double blend_s) noexcept {
  if (!initialised_) return false;
  if (!finitePose(stance.feet[0]) || !finitePose(stance.feet[1]) || !std::isfinite(start_time_s) ||
      !com_world.allFinite() || !std::isfinite(blend_s) || blend_s < 0.0)
    return false;
  const Eigen::Vector3d mid = stance.midpointWorld();
  origin_world_ = mid.head<2>();
  com_z_world_ = mid.z() + config_.com_height_m;
  initial_rest_world_ = origin_world_;
  // At rest where the COM is (relative to the origin, the middle of the feet); without a
  // blend the reference ZMP is the middle from the start.
  start_offset_ = blend_s > 0.0 ? Eigen::Vector2d(com_world - origin_world_) : Eigen::Vector2d::Zero();
  start_blend_s_ = blend_s;
  state_x_ << com_world.x() - origin_world_.x(), 0.0, 0.0;
  state_y_ << com_world.y() - origin_world_.y(), 0.0, 0.0;
  tick_ = 0;
  start_time_s_ = start_time_s;
  head_ = 0;
  count_ = 0;
  head_landed_ = false;
  next_index_ = 0;
  landed_feet_ = stance.feet;
  planned_feet_ = stance.feet;
  refillPreview();
  compose(tickTime(tick_));
  return true;
}

bool WalkingPatternGenerator::appendFootstep(const Footstep& step) noexcept {
  if (!initialised_ || count_ >= static_cast<int>(queue_.size())) return false;
  if (step.side != Side::Left && step.side != Side::Right) return false;
  if (!finitePose(step.touchdown)) return false;
  const double dt = config_.dt_s;
  const double eps = 1e-9 * dt;
  if (!std::isfinite(step.ssp_duration_s) || step.ssp_duration_s < 2.0 * dt - eps) return false;
  if (!std::isfinite(step.dsp_duration_s) || step.dsp_duration_s < dt - eps) return false;

  const std::size_t swing_i = static_cast<std::size_t>(index(step.side));
  const std::size_t support_i = static_cast<std::size_t>(index(other(step.side)));
  const FootPose& liftoff = planned_feet_[swing_i];

  StepEntry e;
  e.step = step;
  // Yaw continuous with the lift-off yaw, so the foot yaw never jumps by 2 pi.
  e.step.touchdown.yaw_rad = liftoff.yaw_rad + wrapAngle(step.touchdown.yaw_rad - liftoff.yaw_rad);
  e.index = next_index_;
  e.support = planned_feet_[support_i];
  e.zmp_support_world = e.support.position_world.head<2>();
  e.zmp_rest_world =
      0.5 * (e.step.touchdown.position_world.head<2>() + e.zmp_support_world);

  const double t_next = tickTime(tick_);
  if (count_ == 0) {
    e.dsp_start_s = t_next + config_.start_lead_s;
    e.zmp_start_world = initial_rest_world_;
  } else {
    const StepEntry& last = entry(count_ - 1);
    if (tickTime(tick_ + horizon_) <= last.ssp_end_s) {
      // The preview has not yet seen the walk stop after the previous step: follow on
      // without stopping. Every previewed sample is unchanged, so the walk is exactly the
      // one that would have been generated with this step known from the start.
      e.dsp_start_s = last.ssp_end_s;
      e.zmp_start_world = last.zmp_support_world;
    } else {
      // The preview already steers the COM to rest: changing the reference inside the
      // window would pull the cart-table ZMP away from it (by cm when late). Keep the
      // previewed stop, and start again with the usual lead, which the preview sees whole.
      e.dsp_start_s = std::max(last.settle_end_s, t_next + config_.start_lead_s);
      e.zmp_start_world = last.zmp_rest_world;
    }
  }
  e.ssp_start_s = e.dsp_start_s + step.dsp_duration_s;
  e.ssp_end_s = e.ssp_start_s + step.ssp_duration_s;
  e.settle_end_s = e.ssp_end_s + step.dsp_duration_s;
  if (!e.swing.set(liftoff, e.step.touchdown, step.ssp_duration_s, config_.swing)) return false;

  queue_[static_cast<std::size_t>((head_ + count_) % static_cast<int>(queue_.size()))] = e;
  ++count_;
  ++next_index_;
  planned_feet_[swing_i] = e.step.touchdown;
  // The previewed samples assumed the walk ended before this step: recompute them all.
  // Samples before the step's influence come out bit-identical (same function of time).
  refillPreview();
  return true;
}

int WalkingPatternGenerator::appendFootsteps(const std::vector<Footstep>& steps) noexcept {
  int n = 0;
  for (const Footstep& step : steps) {
    if (!appendFootstep(step)) break;
    ++n;
  }
  return n;
}

Eigen::Vector2d WalkingPatternGenerator::zmpReference(double t, int* cursor) const {
  // resetFrom()'s start: from the measured COM to the middle, minimum jerk (zero speed and
  // acceleration at both ends), before the steps' references.
  if (start_blend_s_ > 0.0 && t < start_time_s_ + start_blend_s_) {
    const double s = std::clamp((t - start_time_s_) / start_blend_s_, 0.0, 1.0);
    const double left = 1.0 - s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    return zmpReferenceOfSteps(t, cursor) + left * start_offset_;
  }
  return zmpReferenceOfSteps(t, cursor);
}

Eigen::Vector2d WalkingPatternGenerator::zmpReferenceOfSteps(double t, int* cursor) const {
  if (count_ == 0) return initial_rest_world_;
  int i = std::clamp(*cursor, 0, count_ - 1);
  while (i + 1 < count_ && t >= entry(i + 1).dsp_start_s) ++i;
  *cursor = i;
  const StepEntry& e = entry(i);
  if (t < e.dsp_start_s) return e.zmp_start_world;
  if (t < e.ssp_start_s) {
    const double s = blend((t - e.dsp_start_s) / e.step.dsp_duration_s);
    return e.zmp_start_world + s * (e.zmp_support_world - e.zmp_start_world);
  }
  if (t < e.ssp_end_s) return e.zmp_support_world;
  if (t < e.settle_end_s) {
    const double s = blend((t - e.ssp_end_s) / e.step.dsp_duration_s);
    return e.zmp_support_world + s * (e.zmp_rest_world - e.zmp_support_world);
  }
  return e.zmp_rest_world;
}

void WalkingPatternGenerator::refillPreview() {
  const int m = horizon_ + 1;
  int cursor = 0;
  for (int j = 0; j < m; ++j) {
    setPreview((preview_head_ + j) % m, zmpReference(tickTime(tick_ + j), &cursor) - origin_world_);
  }
  preview_cursor_ = cursor;
}

void WalkingPatternGenerator::advanceQueue(double t) {
  // Bounded: each pass lands or drops one entry.
  for (int guard = 0; guard < 2 * static_cast<int>(queue_.size()) && count_ > 0; ++guard) {
    const StepEntry& h = entry(0);
    if (!head_landed_ && t >= h.ssp_end_s) {
      landed_feet_[static_cast<std::size_t>(index(h.step.side))] = h.step.touchdown;
      head_landed_ = true;
      continue;
    }
    if (head_landed_ && count_ >= 2 && t >= entry(1).dsp_start_s) {
      head_ = (head_ + 1) % static_cast<int>(queue_.size());
      --count_;
      head_landed_ = false;
      preview_cursor_ = std::max(0, preview_cursor_ - 1);
      continue;
    }
    break;
  }
}

void WalkingPatternGenerator::compose(double t) {
  WalkingReference& o = out_;
  o.time_s = t;
  o.com_pos_world = Eigen::Vector3d(origin_world_.x() + state_x_(0),
                                    origin_world_.y() + state_y_(0), com_z_world_);
  o.com_vel_world = Eigen::Vector3d(state_x_(1), state_y_(1), 0.0);
  o.com_acc_world = Eigen::Vector3d(state_x_(2), state_y_(2), 0.0);
  // Eq. (2): the ZMP of the cart-table, p = c - c'' / w^2, from the same state.
  o.zmp_world = Eigen::Vector2d(origin_world_.x() + (state_x_(0) - state_x_(2) / omega_sq_),
                                origin_world_.y() + (state_y_(0) - state_y_(2) / omega_sq_));
  o.zmp_preview_world = origin_world_ + Eigen::Vector2d(preview_x_[preview_head_], preview_y_[preview_head_]);

  o.phase = StancePhase::DoubleSupport;
  o.swinging = false;
  o.swing_progress = 0.0;
  for (Side side : kSides) {
    FootReference& f = o.feet[static_cast<std::size_t>(index(side))];
    f.pose = landed_feet_[static_cast<std::size_t>(index(side))];
    f.linear_velocity_world.setZero();
    f.linear_acceleration_world.setZero();
    f.yaw_rate_rad_s = 0.0;
    f.in_contact = true;
  }

  if (count_ == 0) {
    o.step_index = next_index_ - 1;
    o.pending_steps = 0;
  } else {
    const StepEntry& h = entry(0);
    o.step_index = t < h.dsp_start_s ? h.index - 1 : h.index;
    o.pending_steps = count_ - (head_landed_ ? 1 : 0);
    if (!head_landed_ && t >= h.ssp_start_s && t < h.ssp_end_s) {
      const Side side = h.step.side;
      const SwingSample sample = h.swing.evaluate(t - h.ssp_start_s);
      FootReference& f = o.feet[static_cast<std::size_t>(index(side))];
      f.pose.position_world = sample.position_world;
      f.pose.yaw_rad = sample.yaw_rad;
      f.linear_velocity_world = sample.velocity_world;
      f.linear_acceleration_world = sample.acceleration_world;
      f.yaw_rate_rad_s = sample.yaw_rate_rad_s;
      f.in_contact = false;
      o.phase = singleSupport(other(side));
      o.swinging = true;
      o.swing_side = side;
      o.swing_progress = std::clamp((t - h.ssp_start_s) / h.step.ssp_duration_s, 0.0, 1.0);
    }
  }

  o.finished = false;
  if (o.pending_steps == 0) {
    const bool zmp_at_rest = count_ == 0 || t >= entry(count_ - 1).settle_end_s;
    const Eigen::Vector2d rest_local =
        (count_ == 0 ? initial_rest_world_ : entry(count_ - 1).zmp_rest_world) - origin_world_;
    const Eigen::Vector2d com_local(state_x_(0), state_y_(0));
    const Eigen::Vector2d vel(state_x_(1), state_y_(1));
    const Eigen::Vector2d acc(state_x_(2), state_y_(2));
    o.finished = zmp_at_rest && (com_local - rest_local).norm() <= config_.settle_position_tolerance_m &&
                 vel.norm() <= config_.settle_velocity_tolerance_m_s &&
                 acc.norm() <= config_.settle_acceleration_tolerance_m_s2;
  }
}

const WalkingReference& WalkingPatternGenerator::update() noexcept {
  if (!initialised_) return out_;
  const double t = tickTime(tick_);
  advanceQueue(t);
  compose(t);

  // Preview control law: u_k = -K x_k + sum_j f_j p_ref_{k+j} + f_tail p_ref_{k+N}.
  const int m = horizon_ + 1;
  const Eigen::Map<const Eigen::VectorXd> f(gains_.preview.data(), horizon_);
  const int first = preview_head_ + 1;  // samples k+1 .. k+N, contiguous from here
  const int last_slot = (preview_head_ + horizon_) % m;
  const Eigen::Vector2d preview_sum(
      f.dot(preview_x_.segment(first, horizon_)) + gains_.preview_tail * preview_x_[last_slot],
      f.dot(preview_y_.segment(first, horizon_)) + gains_.preview_tail * preview_y_[last_slot]);
  const double u_x = -gains_.feedback.dot(state_x_) + preview_sum.x();
  const double u_y = -gains_.feedback.dot(state_y_) + preview_sum.y();
  state_x_ = gains_.a * state_x_ + gains_.b * u_x;
  state_y_ = gains_.a * state_y_ + gains_.b * u_y;

  // Shift the preview window by one tick: the slot of p_ref_k now takes p_ref_{k+1+N}.
  const int freed = preview_head_;
  preview_head_ = (preview_head_ + 1) % m;
  ++tick_;
  setPreview(freed, zmpReference(tickTime(tick_ + horizon_), &preview_cursor_) - origin_world_);
  return out_;
}

}  // namespace softwalk
