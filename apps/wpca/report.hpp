#pragma once
// What a `wpca run` leaves behind for a reader: the trajectories as TUM text
// (for evo and the like) and a bird's-eye PNG of the true map, the true and
// estimated trajectories and the store's walls. No OpenCV here: the drawing
// stays in report.cpp.

#include <optional>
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

// A position's uncertainty to draw: the 2x2 xy block of a pose covariance
// (m²), in the frame of BirdsEye::estimated (the world frame).
struct CovarianceMark {
  Eigen::Vector2d xy_m = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
};

// The 2-sigma ellipse of a 2x2 covariance: semi-axes (m, major first) and
// the major axis's angle from +x (rad). A covariance that is not symmetric
// positive semi-definite or finite gives nothing.
struct Ellipse {
  double major_m = 0, minor_m = 0, angle_rad = 0;
};
[[nodiscard]] std::optional<Ellipse> sigma_ellipse(const Eigen::Matrix2d& covariance, double sigmas = 2.0);

// The world frame the truth is measured in (issue 23 §3): the simulator's
// frame of the true room corner nearest the adopted origin, with the adopted
// frame's convention (perception, Algorithm 7: x and y the two walls' inward
// normals with x × y = +z, z up, origin on the floor at the corner;
// World::room_corners() gives the same two normals in the same order),
// orthonormalized as Eq. 3.2 does. When no true corner lies within 0.5 m and
// 45° of the adopted frame (sim_T_world, from the truth at the adoption
// cycle), that frame itself stands in, and `source` says so.
struct TrueWorldFrame {
  Eigen::Isometry3d sim_T_true = Eigen::Isometry3d::Identity();
  bool at_true_corner = false;
  std::string source;
  double offset_m = 0, angle_deg = 0;  // the adopted frame against the true corner's (0 when none)
};
[[nodiscard]] TrueWorldFrame true_world_frame(const robot::sim::World& world, const Eigen::Isometry3d& sim_T_world);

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
  // Drawn as 2-sigma ellipses around the estimate (through sim_T_world),
  // their axes times ellipse_scale (a centimetre is a pixel at 100 px/m; the
  // legend gives the factor).
  std::vector<CovarianceMark> covariances;
  double ellipse_scale = 1.0;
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
