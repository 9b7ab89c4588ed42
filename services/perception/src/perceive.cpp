#include <algorithm>
#include "wpca/perception/gravity.hpp"
#include "wpca/perception/perception.hpp"

namespace wpca::perception {

namespace {

// The frame's planes, then (after `before_floor` may change the config, as
// LargestPlane gravity does) the floor, lines, points, world frame and path.
template <class BeforeFloor>
WpSet perceive_with(const robot::DepthFrame& frame, PerceptionConfig config, BeforeFloor&& before_floor) {
  WpSet set;
  if (frame.depth_m.size() != frame.pixels()) {
    set.status = Status::EmptyFrame;
    set.message = "the depth image does not match the camera size";
    return set;
  }
  const Cloud cloud = back_project(frame, true);
  if (cloud.valid_count() < 3) {
    set.status = Status::EmptyFrame;
    return set;
  }
  const SegmenterEntry* segmenter = find_segmenter(config.segmenter);
  if (segmenter == nullptr) {
    set.status = Status::NoPlanes;
    set.message = "no segmenter is called '" + config.segmenter + "' (known: " + segmenter_names() + ")";
    return set;
  }
  auto found = segmenter->segment(cloud, config);
  set.planes = std::move(found.planes);
  set.cylinders = std::move(found.cylinders);
  std::erase_if(set.planes, [&](const Plane& p) { return p.area_m2 < config.min_area_m2; });
  if (set.planes.empty()) {
    set.status = Status::NoPlanes;
    return set;
  }
  before_floor(set, config);
  set.floor = find_floor(set.planes, config, cloud.viewpoint.cast<double>());
  if (set.floor >= 0) {
    // §5.3.2.1: points on the floor that another (infinite) plane claimed go back to the floor.
    Plane& floor = set.planes[static_cast<std::size_t>(set.floor)];
    std::vector<int> floor_pixels = floor.pixels;
    for (std::size_t i = 0; i < set.planes.size(); ++i) {
      if (static_cast<int>(i) == set.floor) continue;
      std::vector<int> kept;
      for (int px : set.planes[i].pixels) {
        if (std::abs(floor.distance(cloud.points[static_cast<std::size_t>(px)].cast<double>())) < config.floor_clean_m)
          floor_pixels.push_back(px);
        else
          kept.push_back(px);
      }
      if (kept.size() != set.planes[i].pixels.size()) set.planes[i] = fit_plane(cloud, kept);
    }
    if (floor_pixels.size() != floor.pixels.size()) floor = fit_plane(cloud, floor_pixels);
    // Planes left with too few points after the cleaning are dropped.
    const std::size_t min_support = segmenter->min_support_after_cleaning(config);
    std::vector<Plane> kept;
    int floor_index = -1;
    for (std::size_t i = 0; i < set.planes.size(); ++i) {
      if (static_cast<int>(i) != set.floor && set.planes[i].support < min_support) continue;
      if (static_cast<int>(i) == set.floor) floor_index = static_cast<int>(kept.size());
      kept.push_back(std::move(set.planes[i]));
    }
    set.planes = std::move(kept);
    set.floor = floor_index;
  } else {
    set.status = Status::NoFloor;
  }
  add_lines_and_points(set, cloud, config);
  set.world_frame = find_world_frame(set, cloud, config, &set.rejected_corners);
  measure_path_ahead(set, cloud, config);
  if (set.floor >= 0) measure_floor(set, cloud, config);
  return set;
}

}  // namespace

WpSet perceive(const robot::DepthFrame& frame, const PerceptionConfig& config) {
  return perceive_with(frame, config, [](const WpSet&, PerceptionConfig&) {});
}

std::optional<Eigen::Vector3d> largest_plane_down(const WpSet& set) {
  const Plane* largest = nullptr;
  for (const auto& p : set.planes)
    if (!largest || p.support > largest->support) largest = &p;
  if (!largest) return std::nullopt;
  return Eigen::Vector3d(-largest->normal);
}

WpSet perceive(const robot::DepthFrame& frame, const PerceptionConfig& config, Gravity& gravity) {
  PerceptionConfig c = config;
  c.gravity = gravity.down_robot;
  c.floor_height_known = gravity.floor_height_known;
  return perceive_with(frame, c, [&](const WpSet& set, PerceptionConfig& cfg) {
    if (gravity.source != GravitySource::LargestPlane) return;
    if (const auto down = largest_plane_down(set)) {
      gravity.down_robot = *down;
      cfg.gravity = *down;
    }
  });
}


void measure_path_ahead(WpSet& set, const Cloud& cloud, const PerceptionConfig& config) {
  // Height over the floor: the floor plane when found, else the robot's z = 0.
  const Plane* floor = set.floor >= 0 ? &set.planes[static_cast<std::size_t>(set.floor)] : nullptr;
  std::vector<double> floor_y;
  double clear = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.valid(i)) continue;
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    if (p.y() <= 0 || std::abs(p.x()) > config.path_half_width_m) continue;
    const double height = floor ? floor->distance(p) : p.z();
    if (std::abs(height) < config.floor_clean_m)
      floor_y.push_back(p.y());
    else if (height >= config.obstacle_min_height_m && height <= config.obstacle_max_height_m)
      clear = std::min(clear, p.y());
  }
  set.clear_ahead_m = clear;
  std::sort(floor_y.begin(), floor_y.end());
  double reach = floor_y.empty() ? 0.0 : floor_y.front();
  for (double y : floor_y) {
    if (y - reach > config.floor_gap_m) break;
    reach = std::max(reach, y);
  }
  set.floor_ahead_m = reach;
}

}  // namespace wpca::perception
