#pragma once
// Wire types (idl/wpca.idl) <-> the plain libraries' value types. Every
// conversion from the wire validates: a sample from another participant may
// hold anything (rule 5), and a bad one is rejected with an Error naming the
// field, before it reaches a library.

#include <array>
#include <string>

#include <Eigen/Geometry>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/msg/wpca.h"
#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::nodes {

[[nodiscard]] std::array<double, 16> to_wire(const Eigen::Isometry3d& pose);
// A rigid transform: finite, the rotation orthonormal within 1e-3, last row 0 0 0 1.
[[nodiscard]] Expected<Eigen::Isometry3d> pose_from_wire(const std::array<double, 16>& m, const std::string& field);

[[nodiscard]] msg::DepthFrame to_wire(const robot::DepthFrame& frame, const std::string& robot, std::uint64_t seq);
[[nodiscard]] Expected<robot::DepthFrame> from_wire(const msg::DepthFrame& frame);

[[nodiscard]] msg::WpSet to_wire(const perception::WpSet& set, const std::string& robot, std::uint64_t seq, double stamp_s,
                                 bool has_odometry, const Eigen::Isometry3d& odom_T_robot);
// Structural checks only (sizes, finite numbers, indexes); the belief store
// validates the geometry (unit normals and axes, radii) itself.
[[nodiscard]] Expected<perception::WpSet> from_wire(const msg::WpSet& set);

[[nodiscard]] msg::Belief to_wire(const beliefs::Belief& belief, const std::string& robot);
// Why a store could not answer a query (a shape query, a belief-set request).
[[nodiscard]] msg::QueryError query_error(ErrorCode code);
[[nodiscard]] Expected<beliefs::Belief> from_wire(const msg::Belief& belief);

}  // namespace wpca::nodes
