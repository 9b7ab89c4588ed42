// The floor of one frame (thesis §5.3.2): floor points and the floor boundary.
// Algorithm 8 finds the boundary where each plane meets the floor; tracing
// the image's columns (as §5.3.2.4 traces the edge pixels) finds those edges
// and also where the floor meets no plane (a pillar, a chair) or only goes
// out of view, which the boundary must tell apart.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

namespace {

using Edge = wp::FloorScan::Edge;

// The far end of one column's floor run (§5.3.2.4): walked up from the image
// bottom, where the floor is nearest.
std::optional<Edge> column_edge(const Cloud& cloud, const Plane& floor, int column, const PerceptionConfig& config) {
  const double margin = config.floor_map_margin_m;
  bool started = false;
  int gap = 0;
  Eigen::Vector3d far = Eigen::Vector3d::Zero();
  double far_range = -1.0;
  bool obstacle = false;
  for (int row = cloud.height - 1; row >= 0; --row) {
    const std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(cloud.width) + static_cast<std::size_t>(column);
    if (!cloud.valid(i)) {
      // Dropout leaves a few pixels; more is missing depth or out of range, which ends the run with no obstacle.
      if (++gap > config.floor_gap_px) break;
      continue;
    }
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const double height = floor.distance(p);
    if (std::abs(height) < margin) {
      // Its projection on the floor plane, so the boundary lies at z = 0.
      const Eigen::Vector3d on_floor = p - height * floor.normal;
      const double range = on_floor.head<2>().norm();
      if (range > far_range) {
        far_range = range;
        far = on_floor;
      }
      started = true;
      gap = 0;
      continue;
    }
    // The first point off the floor: a wall or furniture standing at the edge
    // rises there; a point below the floor (a drop) or one far beyond the edge
    // (seen across a gap) does not stand on it.
    if (started)
      obstacle = height > margin && (p.head<2>() - far.head<2>()).norm() <= config.floor_obstacle_reach_m;
    break;
  }
  if (!started) return std::nullopt;  // no floor at the image bottom: something stands right in front, or no depth
  Edge e;
  e.xy = far.head<2>().cast<float>();
  e.range_m = static_cast<float>(far_range);
  e.obstacle = obstacle;
  return e;
}

}  // namespace

void measure_floor(WpSet& set, const Cloud& cloud, const PerceptionConfig& config) {
  wp::FloorScan scan;
  scan.cell_m = config.floor_cell_m;
  const bool organized = cloud.width > 0 && cloud.height > 0 &&
                         cloud.points.size() == static_cast<std::size_t>(cloud.width) * static_cast<std::size_t>(cloud.height);
  if (set.floor < 0 || set.floor >= static_cast<int>(set.planes.size()) || !organized || !(scan.cell_m > 0)) {
    set.floor_scan = std::move(scan);
    return;
  }
  const Plane& floor = set.planes[static_cast<std::size_t>(set.floor)];

  // §5.3.2.1-2: every point within the margin of the floor plane is a floor
  // point, whichever plane the segmenter gave it to; one per cell.
  std::vector<std::int64_t> cells;
  constexpr double kMaxIndex = 1e8;  // far beyond any depth camera's range: such a point is garbage
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.valid(i)) continue;
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const double height = floor.distance(p);
    if (!(std::abs(height) < config.floor_map_margin_m)) continue;
    const Eigen::Vector3d on_floor = p - height * floor.normal;
    const double ix = std::floor(on_floor.x() / scan.cell_m), iy = std::floor(on_floor.y() / scan.cell_m);
    if (!(std::abs(ix) < kMaxIndex && std::abs(iy) < kMaxIndex)) continue;
    // Two 32-bit indices in one key (offset to be non-negative), so sorting dedups.
    const auto ux = static_cast<std::uint64_t>(static_cast<std::int64_t>(ix) + (std::int64_t{1} << 31));
    const auto uy = static_cast<std::uint64_t>(static_cast<std::int64_t>(iy) + (std::int64_t{1} << 31));
    cells.push_back(static_cast<std::int64_t>((ux << 32) | uy));
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  scan.floor_xy.reserve(cells.size());
  for (std::int64_t key : cells) {
    const auto u = static_cast<std::uint64_t>(key);
    const double ix = static_cast<double>(static_cast<std::int64_t>(u >> 32) - (std::int64_t{1} << 31));
    const double iy = static_cast<double>(static_cast<std::int64_t>(u & 0xffffffffu) - (std::int64_t{1} << 31));
    scan.floor_xy.emplace_back(static_cast<float>((ix + 0.5) * scan.cell_m), static_cast<float>((iy + 0.5) * scan.cell_m));
  }

  // §5.3.2.3-4: the boundary traced left to right; per band, the column
  // whose run ends at the median range (one noisy column does not move it).
  const int band = std::max(1, config.floor_band_px);
  bool previous = false;
  float previous_range = 0.0f;
  std::vector<Edge> edges;
  for (int first = 0; first < cloud.width; first += band) {
    edges.clear();
    for (int c = first; c < std::min(cloud.width, first + band); ++c)
      if (auto e = column_edge(cloud, floor, c, config)) edges.push_back(*e);
    if (edges.empty()) {
      previous = false;
      continue;
    }
    const auto middle = edges.begin() + static_cast<std::ptrdiff_t>(edges.size() / 2);
    std::nth_element(edges.begin(), middle, edges.end(), [](const Edge& a, const Edge& b) { return a.range_m < b.range_m; });
    Edge e = *middle;
    // A jump edge (§5.3.2.4: 0.15 m) or the first edge after none (or of the image) starts a new piece of boundary.
    e.jump_before = !previous || std::abs(e.range_m - previous_range) > config.floor_jump_m;
    previous = true;
    previous_range = e.range_m;
    scan.boundary.push_back(e);
  }
  set.floor_scan = std::move(scan);
}

}  // namespace wpca::perception
