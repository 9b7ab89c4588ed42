#pragma once
// The floor map (thesis §5.3): an occupancy grid of the floor in the frame
// of the poses it is given (the robot's world frame), built from every
// frame's FloorScan. Floor cells are free evidence, obstacle edges (the
// floor boundary, Algorithm 8) occupied evidence, in log-odds so one stray
// edge does not undo many sightings of floor. The grid grows as needed.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/core/grid_mask.hpp"
#include "wpca/core/wp_set.hpp"

namespace wpca::mapping {

enum class Occupancy : std::uint8_t { Unknown, Free, Occupied };
[[nodiscard]] const char* occupancy_name(Occupancy o);  // "unknown", "free", "occupied"

// What write_png draws over the map (map-frame coordinates).
struct PngOverlay {
  std::vector<Eigen::Vector2d> path_xy;   // the robot's path, a blue polyline
  std::vector<Eigen::Vector2d> marks_xy;  // points of interest (next points, §5.3.2.4), red dots
  int px_per_cell = 4;
};

class FloorMap {
 public:
  // Log-odds per sighting (one per cell per scan) and its clamp. A cell is
  // free below kFreeBelow and occupied above kOccupiedAbove: the ROS
  // map_server thresholds (free_thresh 0.196, occupied_thresh 0.65) in
  // log-odds, so write_ros_map's image reads back the same. One sighting
  // decides an unknown cell; a cell seen free k times needs about 0.75 k + 1
  // obstacle sightings to turn (the clamp caps k at 4: things move).
  static constexpr float kFreeHit = -1.5f;
  static constexpr float kOccupiedHit = 2.0f;
  static constexpr float kClamp = 6.0f;
  static constexpr float kFreeBelow = -1.4118f;     // log(0.196 / 0.804)
  static constexpr float kOccupiedAbove = 0.6190f;  // log(0.65 / 0.35)

  // Throws std::invalid_argument unless 0 < cell_m <= 10.
  explicit FloorMap(double cell_m = 0.05);

  // One frame's floor (robot frame, z = 0) laid in at its pose: each map cell
  // whose centre lies in a floor cell of the scan gets one free sighting,
  // each cell holding an obstacle edge one occupied sighting (and no free one
  // from the same scan: the edge is the last floor point before the wall).
  // Only the pose's position and heading about z are used. False (and the
  // map unchanged) for a pose that is not finite or would grow the grid past
  // 2^28 cells (a scan hundreds of metres from the rest: a bad pose).
  bool integrate(const Eigen::Isometry3d& world_T_robot, const wp::FloorScan& scan);

  [[nodiscard]] double cell_m() const { return cell_m_; }
  [[nodiscard]] Occupancy at(const Eigen::Vector2d& xy) const;
  [[nodiscard]] float log_odds(const Eigen::Vector2d& xy) const;  // 0 where never seen
  // The cells with any evidence; an empty box when there are none.
  [[nodiscard]] Eigen::AlignedBox2d bounds() const;
  [[nodiscard]] std::size_t count(Occupancy o) const;
  [[nodiscard]] double free_area_m2() const;
  [[nodiscard]] double boundary_length_m() const;  // occupied cells x cell_m
  // The cells of one kind over the whole grid (map frame).
  [[nodiscard]] GridMask mask(Occupancy o) const;

  // A picture of bounds() (north up): free white, occupied black, unknown grey, and the overlay.
  [[nodiscard]] Expected<std::monostate> write_png(const std::string& path, const PngOverlay& overlay = {}) const;
  // STEM.pgm (P5; 0 occupied, 254 free, 205 unknown; top row the largest y)
  // and STEM.yaml for ROS map_server (image relative to the yaml, resolution,
  // origin [x, y, 0.0] of the lower-left pixel's outer corner, negate 0,
  // occupied_thresh 0.65, free_thresh 0.196), over bounds(). An empty map is an Error.
  [[nodiscard]] Expected<std::monostate> write_ros_map(const std::string& path_stem) const;

  // Bytes for a database blob: "WPFM", version, cell size, grid and a
  // checksum, little-endian. deserialise refuses anything else with an
  // Error that says what is wrong (never a crash).
  [[nodiscard]] std::vector<std::uint8_t> serialise() const;
  [[nodiscard]] static Expected<FloorMap> deserialise(std::span<const std::uint8_t> bytes);

  friend bool operator==(const FloorMap&, const FloorMap&) = default;

 private:
  // Cell (ix, iy) of the infinite grid covers [ix, ix + 1) x [iy, iy + 1)
  // cells from the frame's origin; the stored window starts at (min_ix_, min_iy_).
  [[nodiscard]] std::int64_t key(const Eigen::Vector2d& xy) const;
  void ensure(int ix0, int iy0, int ix1, int iy1);  // grows the window to hold cells ix0..ix1, iy0..iy1
  [[nodiscard]] float value(int ix, int iy) const;
  [[nodiscard]] static Occupancy classify(float l);

  double cell_m_;
  int min_ix_ = 0, min_iy_ = 0, width_ = 0, height_ = 0;
  std::vector<float> log_odds_;  // row-major by y
};

// The share of the reference's cells (the floor there is to map, e.g.
// robot/sim's reachable_floor) whose centres the map has as free.
// reference_T_map takes map coordinates (the robot's world frame, a room
// corner) into the reference's (the simulator's origin). 0 for an empty reference.
[[nodiscard]] double coverage(const FloorMap& map, const GridMask& reference,
                              const Eigen::Isometry2d& reference_T_map = Eigen::Isometry2d::Identity());

}  // namespace wpca::mapping
