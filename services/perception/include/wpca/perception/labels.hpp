#pragma once
// What each plane is, given which way is down: its orientation and a
// surface label (floor, wall, ceiling). docs/perception-output.md states the
// rules.

#include <vector>

#include <Eigen/Core>

#include "wpca/perception/types.hpp"

namespace wpca::perception {

enum class Orientation { Horizontal, Vertical, Slanted };
enum class SurfaceLabel { Floor, Wall, Ceiling, Other };

[[nodiscard]] const char* orientation_name(Orientation o);  // "horizontal", "vertical", "slanted"
[[nodiscard]] const char* surface_label_name(SurfaceLabel l);  // "floor", "wall", "ceiling", "other"

struct PlaneLabel {
  Orientation orientation = Orientation::Slanted;
  SurfaceLabel label = SurfaceLabel::Other;
};

struct LabelConfig {
  double orientation_tolerance_deg = 10.0;  // horizontal: normal within this of gravity; vertical: of perpendicular
  double min_ceiling_rise_m = 0.3;          // a ceiling is this far above the camera at least
  double min_wall_area_m2 = 0.5;
  double min_wall_height_m = 0.5;           // the plane's vertical extent (Plane::extent_m along up)
};

[[nodiscard]] Orientation orientation_of(const Plane& plane, const Eigen::Vector3d& down_robot, const LabelConfig& config = {});
// The plane's extent along gravity: its in-plane extent box (extent_m,
// extent_axis) projected on the vertical.
[[nodiscard]] double vertical_extent_m(const Plane& plane, const Eigen::Vector3d& down_robot);

// One label per plane of `set` (same order): Floor = set.floor; Ceiling =
// horizontal, normal pointing down, at least min_ceiling_rise_m above the
// camera centre `viewpoint_robot`; Wall = vertical, at least min_wall_area_m2
// and min_wall_height_m tall; else Other.
[[nodiscard]] std::vector<PlaneLabel> label_planes(const WpSet& set, const Eigen::Vector3d& down_robot, const Eigen::Vector3d& viewpoint_robot,
                                                   const LabelConfig& config = {});

}  // namespace wpca::perception
