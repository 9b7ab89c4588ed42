#pragma once
// The ground truth for floor mapping (thesis §5.3): the floor a robot can
// reach in a simulated world, to score a floor map against (mapping's
// coverage). The thesis fences the atrium's corridors with virtual walls
// (Figure 5.10(b)); they are segments here.

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "wpca/core/grid_mask.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::robot::sim {

using VirtualWall = std::pair<Eigen::Vector2d, Eigen::Vector2d>;  // a segment on the floor (world frame)

// The floor a disc of `robot_radius_m` (the Create: 0.17 m,
// MotionModel::robot_radius_m) covers while driving from `start_xy`: the cells
// (of `cell_m`, in the world frame) where the disc fits (inside the room, no
// wall or obstacle within the radius, no virtual wall within the radius),
// flood-filled 4-connected from the start without the centre crossing a
// virtual wall, then dilated by the radius (the floor the disc sweeps; a
// cell counts when its centre is covered and on the floor). The grid spans
// the room outline. All zeros when the disc does not fit at the start.
[[nodiscard]] GridMask reachable_floor(const World& world, const Eigen::Vector2d& start_xy, double robot_radius_m, double cell_m,
                                       const std::vector<VirtualWall>& virtual_walls = {});

}  // namespace wpca::robot::sim
