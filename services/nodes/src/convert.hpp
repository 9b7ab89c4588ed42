#pragma once
// Wire types (idl/wpca.idl) <-> the plain libraries' value types. Every
// conversion from the wire validates: a sample from another participant may
// hold anything (rule 5), and a bad one is rejected with an Error naming the
// field, before it reaches a library.

#include <array>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "wpca/beliefs/belief.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/msg/wpca.h"
#include "wpca/core/wp_set.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::nodes {

[[nodiscard]] std::array<double, 16> to_wire(const Eigen::Isometry3d& pose);
// A rigid transform: finite, the rotation orthonormal within 1e-3, last row 0 0 0 1.
[[nodiscard]] Expected<Eigen::Isometry3d> pose_from_wire(const std::array<double, 16>& m, const std::string& field);

// ActionResult.covariance_m_rad: (x_m, y_m, yaw_rad), 3x3 row-major.
[[nodiscard]] std::array<double, 9> covariance_to_wire(const Eigen::Matrix3d& covariance);
[[nodiscard]] Eigen::Matrix3d covariance_from_wire(const std::array<double, 9>& covariance);

// A depth frame on the wire carries the frame's ground truth (has_true_pose,
// world_T_robot: DepthFrame.has_truth, truth_T_robot) and, apart, what the
// robot believes: its odometry (has_odometry, odom_T_robot).
[[nodiscard]] msg::DepthFrame to_wire(const robot::DepthFrame& frame, const std::string& robot, std::uint64_t seq,
                                      const std::optional<Eigen::Isometry3d>& odom_T_robot);
struct ReceivedFrame {
  robot::DepthFrame frame;                        // has_true_pose / world_T_robot: the truth, when sent
  std::optional<Eigen::Isometry3d> odom_T_robot;  // the odometry, when sent
};
[[nodiscard]] Expected<ReceivedFrame> from_wire(const msg::DepthFrame& frame);

[[nodiscard]] msg::WpSet to_wire(const wp::WpSet& set, const std::string& robot, std::uint64_t seq, double stamp_s,
                                 bool has_odometry, const Eigen::Isometry3d& odom_T_robot);
// Structural checks only (sizes, finite numbers, indexes); the belief store
// validates the geometry (unit normals and axes, radii) itself.
[[nodiscard]] Expected<wp::WpSet> from_wire(const msg::WpSet& set);
// The beliefs stage's input (beliefs::observe) on the wire: the WP set with
// the frame's odometry and, when it holds the world frame, the RGB and the
// camera of belief 11 (§5.5.1); and back, with the same checks as above.
[[nodiscard]] msg::WpSet to_wire(const beliefs::Observation& observation, double stamp_s);
[[nodiscard]] Expected<beliefs::Observation> observation_from_wire(const msg::WpSet& set);

[[nodiscard]] msg::Belief to_wire(const beliefs::Belief& belief, const std::string& robot);
// Why a store could not answer a query (a shape query, a belief-set request).
[[nodiscard]] msg::QueryError query_error(ErrorCode code);
[[nodiscard]] Expected<beliefs::Belief> from_wire(const msg::Belief& belief);

}  // namespace wpca::nodes
