// Plane orientations and surface labels (labels.hpp).
#include "wpca/perception/labels.hpp"

#include <cmath>

namespace wpca::perception {

const char* orientation_name(Orientation o) {
  switch (o) {
    case Orientation::Horizontal: return "horizontal";
    case Orientation::Vertical: return "vertical";
    case Orientation::Slanted: return "slanted";
  }
  return "?";
}

const char* surface_label_name(SurfaceLabel l) {
  switch (l) {
    case SurfaceLabel::Floor: return "floor";
    case SurfaceLabel::Wall: return "wall";
    case SurfaceLabel::Ceiling: return "ceiling";
    case SurfaceLabel::Other: return "other";
  }
  return "?";
}

Orientation orientation_of(const Plane& plane, const Eigen::Vector3d& down_robot, const LabelConfig& config) {
  const double tolerance_rad = config.orientation_tolerance_deg * M_PI / 180.0;
  const double c = std::abs(plane.normal.normalized().dot(down_robot.normalized()));
  if (c >= std::cos(tolerance_rad)) return Orientation::Horizontal;
  if (c <= std::sin(tolerance_rad)) return Orientation::Vertical;
  return Orientation::Slanted;
}

double vertical_extent_m(const Plane& plane, const Eigen::Vector3d& down_robot) {
  const Eigen::Vector3d up = -down_robot.normalized();
  const Eigen::Vector3d u = plane.extent_axis.normalized();
  const Eigen::Vector3d v = plane.normal.cross(u).normalized();
  return std::abs(u.dot(up)) * plane.extent_m.x() + std::abs(v.dot(up)) * plane.extent_m.y();
}

std::vector<PlaneLabel> label_planes(const WpSet& set, const Eigen::Vector3d& down_robot, const Eigen::Vector3d& viewpoint_robot,
                                     const LabelConfig& config) {
  std::vector<PlaneLabel> labels;
  labels.reserve(set.planes.size());
  for (std::size_t i = 0; i < set.planes.size(); ++i) {
    const Plane& p = set.planes[i];
    PlaneLabel l;
    l.orientation = orientation_of(p, down_robot, config);
    if (static_cast<int>(i) == set.floor) {
      l.label = SurfaceLabel::Floor;
    } else if (l.orientation == Orientation::Horizontal && p.normal.dot(down_robot) > 0 &&
               p.distance(viewpoint_robot) >= config.min_ceiling_rise_m) {
      // Normals face the sensor: one pointing down is seen from below.
      l.label = SurfaceLabel::Ceiling;
    } else if (l.orientation == Orientation::Vertical && p.area_m2 >= config.min_wall_area_m2 &&
               vertical_extent_m(p, down_robot) >= config.min_wall_height_m) {
      l.label = SurfaceLabel::Wall;
    }
    labels.push_back(l);
  }
  return labels;
}

}  // namespace wpca::perception
