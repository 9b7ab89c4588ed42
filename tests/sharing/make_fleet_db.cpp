// Writes the belief store file of one robot of a fleet that shares one world
// frame (the room's (0,0) corner, fleet.hpp's room), for the partition and
// restart tests (fleet_sync_test.sh): the floor and the west and south walls,
// seen in frame 1 with the world frame, then `points` corner-free points of
// its own on a 0.5 m grid at height `height_m` (two robots given different
// heights know different points, so each has something the other lacks).
// Usage: sharing_make_fleet_db ROBOT FILE POINTS HEIGHT_M
// Prints the number of beliefs written.
#include <cstdlib>
#include <iostream>

#include "fleet.hpp"
#include "wpca/beliefs/persistence.hpp"

int main(int argc, char** argv) {
  using namespace wpca::sharing::test;
  namespace b = wpca::beliefs;
  if (argc != 5) return std::cerr << "usage: sharing_make_fleet_db ROBOT FILE POINTS HEIGHT_M\n", 2;
  const std::string robot = argv[1];
  const int points = std::atoi(argv[3]);
  const double height_m = std::atof(argv[4]);
  if (points < 0 || points > 100000) return std::cerr << "POINTS must be 0..100000\n", 2;
  const Eigen::Isometry3d at = scenes::robot_at(2.5, 2.0, 0.3);
  BeliefStore store = room_store(robot, {scenes::floor_plane(), scenes::west_wall(), scenes::south_wall()}, at);
  // Frame 2: the points, seen from the same place (robot frame in, world frame kept).
  b::Observation o;
  o.robot_id = robot;
  o.seq = 2;
  o.has_odometry = true;
  o.odom_T_robot = at;
  const int side = 40;  // 40 x 40 cells of 0.5 m: up to 1600 points a layer
  for (int i = 0; i < points; ++i) {
    wpca::wp::Point p;
    const Eigen::Vector3d world(0.25 + 0.5 * (i % side), 0.25 + 0.5 * ((i / side) % side), height_m + 0.5 * (i / (side * side)));
    p.position = at.inverse() * world;
    p.uncertainty = 0.01;
    o.wps.points.push_back(p);
  }
  if (auto r = store.revise(o); !r) return std::cerr << "revise: " << r.error().message << "\n", 1;
  auto db = b::BeliefDb::open(argv[2], robot);
  if (!db) return std::cerr << db.error().message << "\n", 1;
  if (auto ok = db->commit(store.all(), {}, store.state(), {}); !ok) return std::cerr << ok.error().message << "\n", 1;
  std::cout << store.size() << "\n";
  return 0;
}
