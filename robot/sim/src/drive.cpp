#include "wpca/robot/sim/drive.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "wpca/robot/recording.hpp"

namespace wpca::robot::sim {

Expected<std::monostate> check_start(const World& world, const Pose2& pose, double radius_m) {
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.yaw_rad))
    return Error{ErrorCode::Invalid, fmt::format("start pose ({}, {}, {} rad) must be finite numbers", pose.x_m, pose.y_m, pose.yaw_rad)};
  const Eigen::Vector2d xy(pose.x_m, pose.y_m);
  if (!world.inside(xy)) {
    Eigen::AlignedBox2d box;
    for (const auto& p : world.outline()) box.extend(p);
    return Error{ErrorCode::Invalid, fmt::format("start pose ({:.2f}, {:.2f}) is outside the world '{}' (its room spans x {:.2f}..{:.2f}, y {:.2f}..{:.2f} m)",
                                                 pose.x_m, pose.y_m, world.name(), box.min().x(), box.max().x(), box.min().y(), box.max().y())};
  }
  if (world.collides(xy, radius_m))
    return Error{ErrorCode::Invalid, fmt::format("start pose ({:.2f}, {:.2f}) is inside a wall or an obstacle of world '{}' (the robot is {:.2f} m in radius)",
                                                 pose.x_m, pose.y_m, world.name(), radius_m)};
  return std::monostate{};
}

Eigen::Isometry3d Pose2::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(x_m, y_m, 0.0);
  return t;
}

RotationErrorRow MotionModel::rotation_error(double command_deg) const {
  std::vector<RotationErrorRow> side;
  for (const auto& r : rotation)
    if ((r.command_deg > 0) == (command_deg > 0)) side.push_back(r);
  if (side.empty() || command_deg == 0) return {command_deg, 0, 0};
  std::sort(side.begin(), side.end(), [](const auto& a, const auto& b) { return std::abs(a.command_deg) < std::abs(b.command_deg); });
  const double c = std::abs(command_deg);
  if (c <= std::abs(side.front().command_deg)) {
    const double s = c / std::abs(side.front().command_deg);
    return {command_deg, side.front().mean_deg * s, side.front().variance_deg2 * s};
  }
  for (std::size_t i = 1; i < side.size(); ++i) {
    const double lo = std::abs(side[i - 1].command_deg), hi = std::abs(side[i].command_deg);
    if (c <= hi) {
      const double f = (c - lo) / (hi - lo);
      return {command_deg, side[i - 1].mean_deg + f * (side[i].mean_deg - side[i - 1].mean_deg),
              side[i - 1].variance_deg2 + f * (side[i].variance_deg2 - side[i - 1].variance_deg2)};
    }
  }
  return {command_deg, side.back().mean_deg, side.back().variance_deg2};
}

DifferentialDrive::DifferentialDrive(const World* world, Pose2 start, std::uint64_t seed, MotionModel model)
    : world_(world), pose_(start), model_(std::move(model)), normal_(seed) {
  log();
}

DriveState DifferentialDrive::state() const { return {pose_, time_s_, normal_.draws()}; }

void DifferentialDrive::restore(const DriveState& state) {
  pose_ = state.pose;
  time_s_ = state.time_s;
  normal_.set_draws(state.draws);
  trajectory_.clear();  // a resumed run's ground truth starts where it resumes
  log();
}

void DifferentialDrive::log() { trajectory_.emplace_back(time_s_, pose_); }

MotionResult DifferentialDrive::rotate(double degrees) {
  const RotationErrorRow e = model_.rotation_error(degrees);
  const double executed = degrees == 0 ? 0.0 : degrees + normal_(e.mean_deg, e.variance_deg2);
  pose_.yaw_rad = std::remainder(pose_.yaw_rad + executed * M_PI / 180.0, 2 * M_PI);
  time_s_ += std::abs(executed) / 45.0 + 0.1;  // ~45°/s
  log();
  return {false, degrees, executed};
}

MotionResult DifferentialDrive::translate(double metres) {
  const double distance = std::abs(metres);
  // Eq. 3.3 shortfall first, then the drift to +X: two draws per translation, in this order.
  const double shortfall = normal_(model_.along_error_per_m, model_.along_variance);
  const double drift = normal_(model_.drift_per_m, model_.drift_variance);
  const double moved = std::copysign(distance * (1.0 - shortfall), metres);
  const double lateral = distance * drift;
  const Eigen::Vector2d start(pose_.x_m, pose_.y_m);
  const Eigen::Vector2d goal = start + moved * pose_.forward() + lateral * pose_.right();
  // Drive in 1 cm steps and stop at the first contact (the bumper).
  const double length = (goal - start).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / 0.01)));
  Eigen::Vector2d at = start;
  bool bumped = false;
  for (int i = 1; i <= steps; ++i) {
    const Eigen::Vector2d next = start + (goal - start) * (static_cast<double>(i) / steps);
    if (world_ && world_->collides(next, model_.robot_radius_m)) {
      bumped = true;
      break;
    }
    at = next;
  }
  const double executed = std::copysign((at - start).norm(), metres);
  pose_.x_m = at.x();
  pose_.y_m = at.y();
  time_s_ += std::abs(executed) / 0.2 + 0.1;  // ~0.2 m/s
  log();
  return {bumped, metres, executed};
}

std::string DifferentialDrive::tum_trajectory() const {
  std::string out = "# timestamp tx ty tz qx qy qz qw (true world_T_robot, simulator)\n";
  for (const auto& [t, p] : trajectory_) out += tum_pose_line(t, p.isometry());
  return out;
}

}  // namespace wpca::robot::sim
