#include "softwalk/footstep_plan.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace softwalk {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool finitePose(const FootPose& pose) {
  return pose.position_world.allFinite() && std::isfinite(pose.yaw_rad);
}

[[noreturn]] void fail(const std::string& message) {
  throw std::invalid_argument("footstep plan: " + message);
}

std::string stepName(std::size_t i) { return "step " + std::to_string(i); }

void requirePositive(double value, const std::string& what) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream os;
    os << what << " must be finite and > 0 (got " << value << ")";
    fail(os.str());
  }
}

// Rotation by `yaw` of a planar vector.
Eigen::Vector2d rotate(double yaw, const Eigen::Vector2d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

void validateStance(const InitialStance& initial) {
  for (Side side : kSides)
    if (!finitePose(initial.feet[static_cast<std::size_t>(index(side))]))
      fail(std::string("initial ") + toString(side) + " sole pose is not finite");
}

}  // namespace

double wrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

Eigen::Vector3d InitialStance::midpointWorld() const {
  return 0.5 * (feet[0].position_world + feet[1].position_world);
}

double InitialStance::headingYaw() const {
  return std::atan2(std::sin(feet[0].yaw_rad) + std::sin(feet[1].yaw_rad),
                    std::cos(feet[0].yaw_rad) + std::cos(feet[1].yaw_rad));
}

double FootstepPlan::walkDuration() const {
  double total = 0.0;
  for (const Footstep& step : steps) total += step.dsp_duration_s + step.ssp_duration_s;
  if (!steps.empty()) total += steps.back().dsp_duration_s;  // the ending DSP
  return total;
}

std::array<FootPose, 2> FootstepPlan::finalFeet() const {
  std::array<FootPose, 2> feet = initial.feet;
  for (const Footstep& step : steps) feet[static_cast<std::size_t>(index(step.side))] = step.touchdown;
  return feet;
}

void validateFootstepPlan(const FootstepPlan& plan, double min_foot_separation_m) {
  validateStance(plan.initial);
  std::array<FootPose, 2> feet = plan.initial.feet;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const Footstep& step = plan.steps[i];
    if (step.side != Side::Left && step.side != Side::Right) fail(stepName(i) + ": invalid side");
    if (!finitePose(step.touchdown)) fail(stepName(i) + ": touch-down pose is not finite");
    requirePositive(step.ssp_duration_s, stepName(i) + ": ssp_duration_s");
    requirePositive(step.dsp_duration_s, stepName(i) + ": dsp_duration_s");
    const FootPose& support = feet[static_cast<std::size_t>(index(other(step.side)))];
    const double separation =
        (step.touchdown.position_world.head<2>() - support.position_world.head<2>()).norm();
    if (separation < min_foot_separation_m) {
      std::ostringstream os;
      os << stepName(i) << ": the " << toString(step.side) << " sole lands " << separation
         << " m from the " << toString(other(step.side)) << " sole centre (minimum "
         << min_foot_separation_m << " m)";
      fail(os.str());
    }
    feet[static_cast<std::size_t>(index(step.side))] = step.touchdown;
  }
}

FootstepPlan makeFootstepPlan(const InitialStance& initial, const FootstepPlanParameters& params) {
  validateStance(initial);
  if (params.num_steps < 1) fail("num_steps must be >= 1 (got " + std::to_string(params.num_steps) + ")");
  if (!std::isfinite(params.step_length_m)) fail("step_length_m must be finite");
  if (!(params.step_width_m >= 0.0)) fail("step_width_m must be >= 0 (0: the initial stance's width)");
  requirePositive(params.ssp_duration_s, "ssp_duration_s");
  requirePositive(params.dsp_duration_s, "dsp_duration_s");
  if (params.first_swing_side != Side::Left && params.first_swing_side != Side::Right)
    fail("first_swing_side is invalid");

  // Everything is laid out in the stance frame and mapped to the world once, so a stance
  // far from the origin or rotated gives the same walk.
  const Eigen::Vector3d origin = initial.midpointWorld();
  const double heading = initial.headingYaw();
  // Step width 0: the stance's own, its feet's distance across the heading.
  double width = params.step_width_m;
  if (width == 0.0) {
    const Eigen::Vector2d across = rotate(heading, Eigen::Vector2d(0.0, 1.0));
    width = std::abs(across.dot(initial.feet[static_cast<size_t>(index(Side::Left))].position_world.head<2>() -
                                initial.feet[static_cast<size_t>(index(Side::Right))].position_world.head<2>()));
    if (!(width > 0.0)) fail("step_width_m 0 takes the initial stance's width, which is 0");
  }

  FootstepPlan plan;
  plan.initial = initial;
  plan.steps.reserve(static_cast<std::size_t>(params.num_steps));
  Side side = params.first_swing_side;
  for (int k = 0; k < params.num_steps; ++k) {
    const bool closing = params.close_feet_at_end && k == params.num_steps - 1;
    // Footstep k lands (k + 1) step lengths ahead of the start; a closing last step lands
    // beside the previous footstep instead.
    const double forward = params.step_length_m * static_cast<double>(closing ? k : k + 1);
    const double lateral = (side == Side::Left ? 0.5 : -0.5) * width;
    Footstep step;
    step.side = side;
    const Eigen::Vector2d offset = rotate(heading, Eigen::Vector2d(forward, lateral));
    step.touchdown.position_world =
        Eigen::Vector3d(origin.x() + offset.x(), origin.y() + offset.y(), origin.z());
    step.touchdown.yaw_rad = heading;
    step.ssp_duration_s = params.ssp_duration_s;
    step.dsp_duration_s = params.dsp_duration_s;
    plan.steps.push_back(step);
    side = other(side);
  }
  validateFootstepPlan(plan);
  return plan;
}

FootstepPlan makeFootstepPlan(const InitialStance& initial, const std::vector<FootstepSpec>& specs,
                              FootstepFrame frame, double default_ssp_s, double default_dsp_s) {
  validateStance(initial);
  if (frame != FootstepFrame::World && frame != FootstepFrame::InitialStance)
    fail("invalid footstep frame");
  const Eigen::Vector3d origin = initial.midpointWorld();
  const double heading = initial.headingYaw();

  FootstepPlan plan;
  plan.initial = initial;
  plan.steps.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const FootstepSpec& spec = specs[i];
    Footstep step;
    step.side = spec.side;
    step.ssp_duration_s = spec.ssp_duration_s.value_or(default_ssp_s);
    step.dsp_duration_s = spec.dsp_duration_s.value_or(default_dsp_s);
    if (frame == FootstepFrame::World) {
      step.touchdown.position_world =
          Eigen::Vector3d(spec.x_m, spec.y_m, spec.z_m.value_or(origin.z()));
      step.touchdown.yaw_rad = spec.yaw_rad;
    } else {
      const Eigen::Vector2d offset = rotate(heading, Eigen::Vector2d(spec.x_m, spec.y_m));
      step.touchdown.position_world = Eigen::Vector3d(
          origin.x() + offset.x(), origin.y() + offset.y(), origin.z() + spec.z_m.value_or(0.0));
      step.touchdown.yaw_rad = wrapAngle(heading + spec.yaw_rad);
    }
    plan.steps.push_back(step);
  }
  validateFootstepPlan(plan);
  return plan;
}

}  // namespace softwalk
