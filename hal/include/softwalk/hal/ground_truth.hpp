// What a simulator knows and a real robot would not: the true pose, COM and contacts of the
// simulated robot. For the harness (fall test, metrics, the log's SOFTWALK_SIM_TRUTH) and for
// tests, never for the controller. A plain type beside the HAL types: code that records or
// judges a run needs no simulator to name it (on the robot it stays zero).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace softwalk::hal {

struct SimGroundTruth {
  int64_t stamp_ns = 0;
  Eigen::Isometry3d base_pose_world = Eigen::Isometry3d::Identity();  ///< base_link frame
  Eigen::Vector3d base_linear_velocity_world = Eigen::Vector3d::Zero();   ///< of the base origin
  Eigen::Vector3d base_angular_velocity_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();  ///< whole robot (root subtree)
  Eigen::Vector3d com_vel_world = Eigen::Vector3d::Zero();
  std::array<Eigen::Isometry3d, 2> sole_pose_world{
      {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}};  ///< per Side index
  /// Sum of the ground contact forces on each foot (all geoms below its F/T sensor), world
  /// frame, exerted by the ground on the foot [N].
  std::array<Eigen::Vector3d, 2> contact_force_world{{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  std::array<int, 2> contact_count{{0, 0}};
  /// Soft soles, per Side index; zeros for rigid soles. Mean and largest compression of the
  /// pads [m] (> 0 compressed), and how many pads touch the ground.
  std::array<double, 2> sole_mean_compression_m{{0.0, 0.0}};
  std::array<double, 2> sole_max_compression_m{{0.0, 0.0}};
  std::array<int, 2> pads_in_contact{{0, 0}};
  /// Sum of the external forces the simulator applies to the robot's bodies (pushes), world
  /// frame [N]; zero when none.
  Eigen::Vector3d external_force_world = Eigen::Vector3d::Zero();
};

/// Something that can tell the truth about the robot: a simulator. Real-time safe.
class GroundTruthSource {
 public:
  virtual ~GroundTruthSource() = default;
  /// Fills `out` from the current state (no allocation).
  virtual void groundTruth(SimGroundTruth& out) const = 0;
};

}  // namespace softwalk::hal
