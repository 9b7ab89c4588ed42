#pragma once
// Ground truth for plane detection on simulated frames: the world's planes
// in the robot frame, their visible areas from the simulator's labels, and a
// recall / precision / accuracy score. Shared by the tests and bench/.

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::truth {

struct TruePlane {
  Eigen::Vector3d normal;  // robot frame
  double offset_m = 0.0;
  double visible_area_m2 = 0.0;
  int primitive = -1;
};

inline double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// A world plane n·x = d seen from the robot: (Rᵀn)·x = d - n·t.
inline TruePlane in_robot(const robot::sim::Polygon& p, const Eigen::Isometry3d& world_T_robot) {
  const Eigen::Vector3d n = world_T_robot.linear().transpose() * p.normal;
  return {n, p.offset_m - p.normal.dot(world_T_robot.translation()), 0.0, -1};
}

// Every polygon of the world in the robot frame, with the area of it in view
// (each labelled pixel covers z² / (fx fy cos θ)).
inline std::vector<TruePlane> true_planes(const robot::sim::World& world, const robot::DepthFrame& frame, const std::vector<int>& labels) {
  std::vector<TruePlane> out;
  for (std::size_t i = 0; i < world.polygons().size(); ++i) {
    out.push_back(in_robot(world.polygons()[i], frame.world_T_robot));
    out.back().primitive = static_cast<int>(i);
  }
  const perception::Cloud cloud = perception::back_project(frame);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] < 0 || labels[i] >= static_cast<int>(out.size()) || !cloud.valid(i)) continue;
    TruePlane& t = out[static_cast<std::size_t>(labels[i])];
    const Eigen::Vector3d ray = (cloud.points[i] - cloud.viewpoint).cast<double>().normalized();
    const double z = frame.depth_m[i];
    t.visible_area_m2 += z * z / (frame.camera.fx * frame.camera.fy) / std::max(0.2, std::abs(t.normal.dot(ray)));
  }
  return out;
}

struct Score {
  int truths = 0, found = 0, detected = 0, correct = 0;
  double angle_error_sum_deg = 0.0, offset_error_sum_m = 0.0;
  [[nodiscard]] double recall() const { return truths ? static_cast<double>(found) / truths : 1.0; }
  [[nodiscard]] double precision() const { return detected ? static_cast<double>(correct) / detected : 1.0; }
  [[nodiscard]] double mean_angle_deg() const { return found ? angle_error_sum_deg / found : 0.0; }
  [[nodiscard]] double mean_offset_m() const { return found ? offset_error_sum_m / found : 0.0; }
  void add(const Score& s) {
    truths += s.truths, found += s.found, detected += s.detected, correct += s.correct;
    angle_error_sum_deg += s.angle_error_sum_deg, offset_error_sum_m += s.offset_error_sum_m;
  }
};

// Planes above `min_area_m2` (in view, resp. detected) count; a match is
// within `max_angle_deg` and `max_offset_m`.
inline Score score(const std::vector<wp::Plane>& detected, const std::vector<TruePlane>& truths, double min_area_m2 = 0.5,
                   double max_angle_deg = 5.0, double max_offset_m = 0.05) {
  Score s;
  auto matches = [&](const wp::Plane& p, const TruePlane& t) {
    return angle_deg(p.normal, t.normal) < max_angle_deg && std::abs(p.offset_m - t.offset_m) < max_offset_m;
  };
  for (const auto& t : truths) {
    if (t.visible_area_m2 < min_area_m2) continue;
    ++s.truths;
    const wp::Plane* best = nullptr;
    for (const auto& p : detected)
      if (matches(p, t) && (!best || angle_deg(p.normal, t.normal) < angle_deg(best->normal, t.normal))) best = &p;
    if (!best) continue;
    ++s.found;
    s.angle_error_sum_deg += angle_deg(best->normal, t.normal);
    s.offset_error_sum_m += std::abs(best->offset_m - t.offset_m);
  }
  for (const auto& p : detected) {
    if (p.area_m2 < min_area_m2) continue;
    ++s.detected;
    s.correct += std::any_of(truths.begin(), truths.end(), [&](const TruePlane& t) { return matches(p, t); });
  }
  return s;
}

}  // namespace wpca::truth
