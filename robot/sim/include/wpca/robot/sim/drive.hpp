#pragma once
// The simulated iRobot Create (thesis §3.6.8.1): rotate and translate as
// separate motions with the measured bias and variance (Table 3.1, Eq. 3.3),
// bumps against walls and obstacles, and the true pose as ground truth.

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/robot/sim/random.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::robot::sim {

// Planar pose; the robot's forward axis is its +Y (§3.4), so heading
// (the world direction of robot +Y) is yaw + 90°.
struct Pose2 {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  [[nodiscard]] Eigen::Isometry3d isometry() const;
  [[nodiscard]] Eigen::Vector2d forward() const { return {-std::sin(yaw_rad), std::cos(yaw_rad)}; }
  [[nodiscard]] Eigen::Vector2d right() const { return {std::cos(yaw_rad), std::sin(yaw_rad)}; }
};

// Whether a robot of `radius_m` can stand at `pose` in `world`; the Error
// says why not, each reason in its own words: a number that is not finite,
// a position "outside the world" (beyond its room outline, with the outline's
// extent), or one "inside a wall or an obstacle".
[[nodiscard]] Expected<std::monostate> check_start(const World& world, const Pose2& pose, double radius_m);

struct RotationErrorRow {
  double command_deg, mean_deg, variance_deg2;
};

struct MotionModel {
  // Table 3.1 (§3.6.8.1), every row: rotation error by commanded angle (mean, variance), interpolated.
  std::vector<RotationErrorRow> rotation{{10, -3.4, 1.82},     {30, -2.75, 1.125},  {60, -1.65, 1.225}, {90, -1.25, 0.4583},
                                         {180, -9.35, 6.5583}, {-10, 1.8, 0.4556},  {-30, 3.3, 4.1778}, {-60, 2.1, 0.71},
                                         {-90, 2.95, 0.8583},  {-180, 9.9, 23.3778}};
  // Eq. 3.3: d_moved = 0.9706 d; the 0.0294 m/m shortfall has variance 0.00004.
  double along_error_per_m = 0.0294, along_variance = 0.00004;
  // Drift towards the robot's +X: 0.0176 m (variance 0.0010) per metre driven.
  double drift_per_m = 0.0176, drift_variance = 0.0010;
  double robot_radius_m = 0.17;  // the Create's footprint, for bumps

  // Mean and variance of the error for a command, by linear interpolation
  // between rows of the same sign (scaled towards 0 below 10°, clamped beyond the table).
  [[nodiscard]] RotationErrorRow rotation_error(double command_deg) const;
};

struct MotionResult {
  bool bumped = false;
  double commanded = 0.0;  // degrees or metres
  double executed = 0.0;   // what the robot really did
};

// What resuming a run needs: the true pose, the clock and how far the
// counter-based generator has gone (the seed is the constructor's).
struct DriveState {
  Pose2 pose;
  double time_s = 0;
  std::uint64_t draws = 0;
};

class DifferentialDrive {
 public:
  DifferentialDrive(const World* world, Pose2 start, std::uint64_t seed, MotionModel model = {});

  MotionResult rotate(double degrees);  // + counter-clockwise
  MotionResult translate(double metres);

  [[nodiscard]] const Pose2& pose() const { return pose_; }
  [[nodiscard]] double time_s() const { return time_s_; }
  // Snapshot and resume: after restore(state()) on a drive built with the
  // same seed, the same commands give the same poses as the uninterrupted run.
  [[nodiscard]] DriveState state() const;
  void restore(const DriveState& state);  // the trajectory restarts at the restored pose
  // Ground truth so far, one TUM line per pose.
  [[nodiscard]] std::string tum_trajectory() const;

 private:
  void log();
  const World* world_;
  Pose2 pose_;
  MotionModel model_;
  CounterNormal normal_;  // counter-based (random.hpp): the same run on every standard library
  double time_s_ = 0.0;
  std::vector<std::pair<double, Pose2>> trajectory_;
};

}  // namespace wpca::robot::sim
