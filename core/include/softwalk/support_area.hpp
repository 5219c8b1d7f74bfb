// The support area of the feet the walking reference has on the ground, and the two
// attitude angles read off a rotation matrix, in one place for the controller's safety
// check, the simulator's ZMP metric and the telemetry log.
//
// Frames and units: world frame of the controller (z up, the estimator's frame); poses
// are the estimator's sole poses (sole frame origin at the centre of the contact
// rectangle, x forward, y left); lengths in metres, angles as stated per function.
// Which feet count: those `inContact(phase, side)` for the WPG's support phase, i.e. the
// planned contacts, not the contact detector's (the feet the robot is meant to stand on).
//
// Everything here is allocation-free and exception-free: it runs inside the control tick.
#pragma once

#include "softwalk/estimator.hpp"
#include "softwalk/geometry2d.hpp"
#include "softwalk/robot_description.hpp"
#include "softwalk/stance.hpp"

#include <Eigen/Core>

namespace softwalk {

/// Angle between the body z axis and the world vertical [deg], in [0, 180], from the
/// world-to-body rotation R_world_body: acos(R(2, 2)) (clamped against rounding).
double tiltDeg(const Eigen::Matrix3d& R_world_body) noexcept;

/// Heading of a frame [rad], in (-pi, pi]: the angle of its x axis projected on the
/// world's horizontal plane, atan2(R(1, 0), R(0, 0)).
double yawOf(const Eigen::Matrix3d& R) noexcept;

/// Support polygon in the world ground plane (x, y) [m]: convex hull, counter-clockwise,
/// of the sole rectangles (sole.half_length_m along the sole's x, sole.half_width_m across)
/// at the estimated sole poses est[side].sole_pose_world (horizontal position, heading
/// yawOf) of the feet in contact in `phase`. Empty when no foot is in contact.
geometry2d::ConvexPolygon supportPolygon(StancePhase phase, const EstimatorOutput& est,
                                         const SoleGeometry& sole) noexcept;

/// Axis-aligned bounding box of the same sole rectangles in the world ground plane [m].
struct SupportBox {
  Eigen::Vector2d min_world = Eigen::Vector2d::Zero();  ///< lower bound along world x, y
  Eigen::Vector2d max_world = Eigen::Vector2d::Zero();  ///< upper bound along world x, y
  /// True when both axes have bounds. An axis without (no foot in contact, or only
  /// non-finite poses) has NaN as both its bounds.
  bool valid = false;
};

/// Bounding box of supportPolygon()'s rectangles, from each rectangle's centre and its
/// analytic half extents (|cos yaw| hl + |sin yaw| hw, |sin yaw| hl + |cos yaw| hw) rather
/// than from the polygon's vertices: the telemetry log records exactly these values.
SupportBox supportBoundingBox(StancePhase phase, const EstimatorOutput& est,
                              const SoleGeometry& sole) noexcept;

}  // namespace softwalk
