#include "softwalk/step_adjustment.hpp"

#include "softwalk/geometry2d.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace softwalk {

void validateStepAdjustmentConfig(const StepAdjustmentConfig& c) {
  auto nonneg = [](double v, const char* name) {
    if (!std::isfinite(v) || v < 0.0)
      throw std::invalid_argument(std::string("step_adjustment.") + name + " must be finite and >= 0");
  };
  nonneg(c.ankle_margin_m, "ankle_margin_m");
  nonneg(c.max_forward_m, "max_forward_m");
  nonneg(c.max_backward_m, "max_backward_m");
  nonneg(c.max_outward_m, "max_outward_m");
  nonneg(c.max_inward_m, "max_inward_m");
  nonneg(c.min_step_width_m, "min_step_width_m");
  nonneg(c.freeze_before_touchdown_s, "freeze_before_touchdown_s");
  nonneg(c.min_change_m, "min_change_m");
  nonneg(c.capture_margin_m, "capture_margin_m");
  nonneg(c.swing_retarget_s, "swing_retarget_s");
  nonneg(c.resync_min_shift_m, "resync_min_shift_m");
  if (!(c.early_touchdown_min_progress >= 0.0 && c.early_touchdown_min_progress <= 1.0))
    throw std::invalid_argument("step_adjustment.early_touchdown_min_progress must be in [0, 1]");
}

Eigen::Vector2d stepAdjustment(const StepAdjustmentConfig& c, const Eigen::Vector2d& dcm_world,
                               const Eigen::Vector2d& dcm_ref_world, double omega, double time_remaining_s,
                               Side swing_side, const FootPose& support, const FootPose& planned,
                               const SoleGeometry& sole) noexcept {
  if (!dcm_world.allFinite() || !dcm_ref_world.allFinite() || !std::isfinite(omega) || !std::isfinite(time_remaining_s) ||
      !std::isfinite(support.yaw_rad) || !planned.position_world.allFinite())
    return Eigen::Vector2d::Zero();
  // The support foot's heading frame: x forward, y left.
  const double cy = std::cos(support.yaw_rad), sy = std::sin(support.yaw_rad);
  auto toLocal = [&](const Eigen::Vector2d& v) { return Eigen::Vector2d(cy * v.x() + sy * v.y(), -sy * v.x() + cy * v.y()); };
  auto toWorld = [&](const Eigen::Vector2d& v) { return Eigen::Vector2d(cy * v.x() - sy * v.y(), sy * v.x() + cy * v.y()); };
  // The DCM in the support foot's frame. While it stays on the sole (less the margin) the
  // ankles bring it back: no step. Beyond, the ZMP at best sits at the sole's nearest
  // point and the DCM runs away from it, exp(omega t), until touch-down.
  const Eigen::Vector2d xi = toLocal(dcm_world - support.position_world.head<2>());
  const geometry2d::ConvexPolygon ankle_rect = geometry2d::makeRectangle(
      Eigen::Vector2d::Zero(), 0.0, std::max(0.0, sole.half_length_m - c.ankle_margin_m),
      std::max(0.0, sole.half_width_m - c.ankle_margin_m));
  bool on_sole = false;
  const Eigen::Vector2d zmp_edge = geometry2d::nearestPoint(ankle_rect, xi, &on_sole);
  if (on_sole) return Eigen::Vector2d::Zero();
  const double growth = std::exp(omega * std::max(0.0, time_remaining_s));
  const Eigen::Vector2d dcm_td = zmp_edge + (xi - zmp_edge) * growth;
  // The landing moves by how far the DCM will be from where the plan has it.
  Eigen::Vector2d d = dcm_td - toLocal(dcm_ref_world - support.position_world.head<2>());
  d.x() = std::clamp(d.x(), -c.max_backward_m, c.max_forward_m);
  // Outward is +y for a left swing foot, -y for a right one.
  const double out = swing_side == Side::Left ? 1.0 : -1.0;
  const Eigen::Vector2d planned_rel = toLocal(planned.position_world.head<2>() - support.position_world.head<2>());
  const double width = out * planned_rel.y();
  // Never closer to the support foot than the minimum width (legs crossing).
  const double outward_min = std::max(-c.max_inward_m, c.min_step_width_m - width);
  double outward = std::max(std::clamp(out * d.y(), -c.max_inward_m, c.max_outward_m), outward_min);
  // The DCM where the landing is computed for, in the support foot's frame: the support
  // foot and the landing foot must hold it between them. A step far forward or back puts
  // the feet on a diagonal whose edge passes close to the support foot's line: move the
  // landing inward (towards the DCM) until the DCM sits inside their hull by the margin.
  const geometry2d::ConvexPolygon support_rect =
      geometry2d::makeRectangle(Eigen::Vector2d::Zero(), 0.0, sole.half_length_m, sole.half_width_m);
  const double yaw_rel = planned.yaw_rad - support.yaw_rad;
  auto holds = [&](double dx, double outward_try) {
    const Eigen::Vector2d landing(planned_rel.x() + dx, planned_rel.y() + out * outward_try);
    const geometry2d::ConvexPolygon hull = geometry2d::convexHull(
        support_rect, geometry2d::makeRectangle(landing, yaw_rel, sole.half_length_m, sole.half_width_m));
    return geometry2d::contains(hull, dcm_td, -c.capture_margin_m);
  };
  if (c.minimal_step) {
    // Step only as far as capture needs: nothing if the planned landing already holds the
    // DCM (a push towards the swing side, whose foot is to land there anyway), else the
    // smallest share of the move that does (bisection; the share is monotone in practice).
    if (holds(0.0, std::max(0.0, outward_min))) return Eigen::Vector2d::Zero();
    if (holds(d.x(), outward)) {
      double lo = 0.0, hi = 1.0;
      for (int it = 0; it < 10; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (holds(mid * d.x(), std::max(mid * outward, outward_min))) hi = mid; else lo = mid;
      }
      d.x() *= hi;
      outward = std::max(hi * outward, outward_min);
    }
  }
  constexpr int kTries = 8;
  if (c.capture_inward && !holds(d.x(), outward)) {
    for (int k = 1; k <= kTries; ++k) {
      const double o = outward + (outward_min - outward) * k / kTries;
      if (holds(d.x(), o) || k == kTries) {
        outward = o;
        break;
      }
    }
  }
  d.y() = out * outward;
  return toWorld(d);
}

}  // namespace softwalk
