#pragma once
// What a `wpca run` leaves behind for a reader: the trajectories as TUM text
// (for evo and the like) and a bird's-eye PNG of the true map, the true and
// estimated trajectories and the store's walls. No OpenCV here: the drawing
// stays in report.cpp.

#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/beliefs/belief.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::report {

struct Stamped {
  double t_s = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

// TUM trajectory format: a "# comment" header line (newlines in the comment
// become spaces) then "t tx ty tz qx qy qz qw" per pose (%.6f, qw >= 0).
[[nodiscard]] std::string tum_trajectory(const std::vector<Stamped>& poses, const std::string& comment);

struct BirdsEye {
  const robot::sim::World* world = nullptr;  // optional: the true map (outline, walls, obstacles, cylinders, room corners)
  // Where the robot's world frame lies in the simulator's frame: everything
  // estimated is drawn through it (before the world frame is known, pass the
  // robot's start pose: estimates are then in the start frame).
  Eigen::Isometry3d sim_T_world = Eigen::Isometry3d::Identity();
  bool world_frame_known = false;
  // The store: vertical PLANE beliefs (|normal z| < 0.3) as wall segments,
  // CORNER/POINT beliefs as dots; only frame == World ones when the world
  // frame is known, all otherwise.
  std::vector<beliefs::Belief> beliefs;
  std::vector<Stamped> estimated;  // world_T_robot (world frame); heading = robot +y (forward)
  std::vector<Stamped> truth;      // sim_T_robot (simulator frame)
  std::string title;               // top-left caption
};

// Where the map lands in the picture: the simulator's xy plane, y up.
struct Layout {
  double px_per_m = 100;
  Eigen::AlignedBox2d bounds_m;  // the drawn area (content plus a margin), simulator frame
  int left_px = 0, top_px = 0;   // the map's top-left corner in the image
  int width_px = 0, height_px = 0;  // the whole image (map, caption, legend)
  // Sub-pixel (column, row) of a simulator-frame point.
  [[nodiscard]] Eigen::Vector2d pixel_of(const Eigen::Vector2d& sim_xy_m) const;
};

// The layout draw_birds_eye uses: ~100 px per metre (less for rooms beyond
// ~40 m, to bound the image) fitted to the content; an Error when there is
// nothing to draw.
[[nodiscard]] Expected<Layout> birds_eye_layout(const BirdsEye& input);

// A top-down PNG: a 1 m grid and a legend; true map grey, room corners as
// black crosses, truth green, estimate blue with heading ticks, estimated
// walls red, corner/point beliefs as dots, world frame axes (x red, y green).
// An Error naming the path when there is nothing to draw or it cannot be written.
Expected<std::monostate> draw_birds_eye(const BirdsEye& input, const std::string& png_path);

}  // namespace wpca::report
