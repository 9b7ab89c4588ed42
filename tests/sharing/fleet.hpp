#pragma once
// Two robots in one room for the fleet sharing tests (thesis §5.5.2): bob
// found the world frame at the room's (0,0) corner, alice at another place,
// so alice_world_T_bob_world is a known planar motion.

#include <cmath>
#include <string>
#include <vector>

#include "../beliefs/scenes.hpp"
#include "wpca/beliefs/store.hpp"

namespace wpca::sharing::test {

using beliefs::Belief;
using beliefs::BeliefId;
using beliefs::BeliefStore;
using beliefs::BeliefType;
namespace scenes = beliefs::test;

inline Eigen::Isometry3d planar(double x, double y, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

// alice's world frame seen from bob's: 90° about z and 1 m, -2 m away.
inline Eigen::Isometry3d alice_T_bob() { return planar(1.0, -2.0, 90.0); }

// A plane of bob's world written in alice's world (n' = R n, c' = T c, d' = d + n'·t).
inline scenes::WorldPlane moved(const scenes::WorldPlane& w, const Eigen::Isometry3d& T) {
  scenes::WorldPlane out = w;
  out.normal = T.linear() * w.normal;
  out.centroid = T * w.centroid;
  out.offset_m = w.offset_m + out.normal.dot(T.translation());
  return out;
}

// A symmbot store of `robot` that has found its world frame (§3.2.3) at
// `world_T_robot`, seeing `planes` (given in its world frame) in frame 1.
inline BeliefStore room_store(const std::string& robot, const std::vector<scenes::WorldPlane>& planes, const Eigen::Isometry3d& world_T_robot) {
  BeliefStore store = scenes::symmbot_store(robot);
  auto r = store.revise(scenes::frame(1, planes, world_T_robot, true, true, robot));
  if (!r) throw std::runtime_error(r.error().message);
  return store;
}

// bob: the whole room (floor and four walls).
inline BeliefStore bob_store() {
  return room_store("bob", {scenes::floor_plane(), scenes::west_wall(), scenes::south_wall(), scenes::east_wall(), scenes::north_wall()},
                    scenes::robot_at(2.5, 2.0, 0.3));
}
// alice: the floor, the west and the south wall, in her world frame.
inline BeliefStore alice_store() {
  const Eigen::Isometry3d T = alice_T_bob();
  return room_store("alice", {moved(scenes::floor_plane(), T), moved(scenes::west_wall(), T), moved(scenes::south_wall(), T)},
                    T * scenes::robot_at(2.5, 2.0, 0.3));
}

// A symmbot store that knows its world frame and holds only the innate beliefs.
inline BeliefStore localized_store(const std::string& robot) {
  BeliefStore store = scenes::symmbot_store(robot);
  beliefs::StoreState state = store.state();
  state.world_frame_known = true;
  if (auto ok = store.restore(store.snapshot(), state); !ok) throw std::runtime_error(ok.error().message);
  return store;
}

// Hand-made foreign beliefs of bob's world frame.
inline Belief foreign_plane(BeliefId id, const Eigen::Vector3d& n, double d, const Eigen::Vector3d& c, double area, double sigma_d = 0.01,
                            double sigma_n = 0.005) {
  Belief b;
  b.id = id;
  b.set(beliefs::PlaneValue{n, d, c, area});
  b.set_sigma(beliefs::PlaneSigma{sigma_d, sigma_n});
  // R2{u, v} with u x v = n (wp.cpp's plane_wp); for n = x: u = y, v = z.
  b.wp = "e{at:(2, 1, 1) m} wr R2{u:(0, 1, 0), v:(0, 0, 1)}";
  b.source_robot = "bob";
  b.revision = 3;
  b.observations = 4;
  b.frame = beliefs::Frame::World;
  b.first_seq = 2;
  b.last_seq = 9;
  return b;
}
inline Belief foreign_line(BeliefId id, const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double sigma = 0.02) {
  Belief b;
  b.id = id;
  b.set(beliefs::LineValue{p, dir});
  b.set_sigma(beliefs::PositionSigma{sigma});
  b.wp = "e{at:(0, 3, 0) m} wr R{dir:(0, 0, 1)}";
  b.source_robot = "bob";
  b.revision = 1;
  b.observations = 1;
  b.frame = beliefs::Frame::World;
  return b;
}
inline Belief foreign_point(BeliefId id, const Eigen::Vector3d& p, double sigma = 0.03) {
  Belief b;
  b.id = id;
  b.set(beliefs::PointValue{p, 1.0});  // concave
  b.set_sigma(beliefs::PositionSigma{sigma});
  b.wp = "e{at:(3, 0, 2) m}";
  b.source_robot = "bob";
  b.revision = 2;
  b.observations = 2;
  b.frame = beliefs::Frame::World;
  return b;
}

// A pillar of bob's world: a vertical axis through p (value: axis_point, axis, radius_m, length_m, support).
inline Belief foreign_cylinder(BeliefId id, const Eigen::Vector3d& p, const Eigen::Vector3d& axis, double radius_m, double length_m,
                               double support = 2000, double sigma_m = 0.01, double sigma_rad = 0.005) {
  Belief b;
  b.id = id;
  b.set(beliefs::CylinderValue{p, axis, radius_m, length_m, support});
  b.set_sigma(beliefs::CylinderSigma{sigma_m, sigma_rad});
  b.wp = "e{at:(2, 1, 1) m} wr O{radius:0.3 m, axis:(1, 0, 0)} wr R{dir:(1, 0, 0), range:[-1, 1 m]}";
  b.source_robot = "bob";
  b.revision = 5;
  b.observations = 3;
  b.frame = beliefs::Frame::World;
  return b;
}

}  // namespace wpca::sharing::test
