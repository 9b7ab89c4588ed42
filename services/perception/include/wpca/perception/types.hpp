#pragma once
// What perception works on: the organized point cloud of a depth frame.

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/geometry.hpp"
#include "wpca/core/wp_set.hpp"

namespace wpca::perception {

// An organized point cloud: one point per pixel, NaN where there is no depth.
struct Cloud {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  // the camera centre in the cloud's frame
  [[nodiscard]] bool valid(std::size_t i) const { return std::isfinite(points[i].z()); }
  [[nodiscard]] std::size_t valid_count() const;
};

// The WP primitives themselves (Plane, Line, Point, Cylinder, WorldFrame,
// WpSet) are shape values in core (wpca/core/wp_set.hpp); perception names
// them here by their short names.
using wp::Cylinder;
using wp::Line;
using wp::Plane;
using wp::Point;
using wp::RejectedCorner;
using wp::Status;
using wp::WorldFrame;
using wp::WpSet;
using wp::corner_kind_name;
using wp::status_name;

}  // namespace wpca::perception
