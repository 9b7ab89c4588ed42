#pragma once
// Motion (thesis §3.6.8.1, §5.4.1): the robot's two discrete motions,
// compensated for the measured bias (Table 3.1 interpolation for rotations,
// Eq. 3.3 for translations), and the odometry they give: the motion update of
// Algorithm 9 (pose mean and covariance). No DDS here; services/nodes wraps
// MotionService in the motion node.

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "wpca/core/expected.hpp"
#include "wpca/robot/sim/drive.hpp"

namespace wpca::motion {

using robot::sim::MotionModel;

// A planar pose estimate: x, y in metres, yaw in radians (the robot's +Y is
// its forward axis, §3.4, so the heading is yaw + 90°), and its 3x3
// covariance in (x, y, yaw).
struct PoseEstimate {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  [[nodiscard]] Eigen::Isometry3d isometry() const;  // odom_T_robot (z = 0)
};

// The command to send so that the expected executed rotation is `wanted_deg`:
// c with c + mean_error(c) = wanted (Table 3.1, interpolated as
// MotionModel::rotation_error does). 0 gives 0.
[[nodiscard]] double compensate_rotation_deg(double wanted_deg, const MotionModel& model);
// Eq. 3.3: the base moves 0.9706 of the command, so command wanted / 0.9706
// (more precisely wanted / (1 - along_error_per_m)).
[[nodiscard]] double compensate_translation_m(double wanted_m, const MotionModel& model);

// One control of Algorithm 9: a rotation in place or a straight translation
// (the Create does one or the other, never both).
struct Control {
  enum class Kind { Rotate, Translate };
  Kind kind = Kind::Rotate;
  double value = 0.0;  // radians (+ counter-clockwise) or metres (+ forward)
};

// Algorithm 9 (§5.4.1) for one control: the mean moves by the control, the
// covariance grows by G Σ Gᵀ + R, with R from the model's variances (Table 3.1
// for rotations; Eq. 3.3 and the drift for translations: along and across the
// heading, scaled by the distance).
[[nodiscard]] PoseEstimate update_pose(const PoseEstimate& prior, const Control& control, const MotionModel& model);

// What a base did with one command, in the base's own units (the Create
// turns in degrees; it reports bumps and, on a bump, the distance its
// encoders measured). Only the field of the command's kind is set.
struct BaseReport {
  bool bumped = false;
  double executed_deg = 0.0;  // rotate_deg: the rotation done (+ counter-clockwise)
  double executed_m = 0.0;    // translate_m: the distance driven (+ forward)
};

// A differential base: the simulated one (SimBase) or, later, the Create's
// serial driver, behind the same interface.
class Base {
 public:
  virtual ~Base() = default;
  virtual BaseReport rotate_deg(double command_deg) = 0;
  virtual BaseReport translate_m(double command_m) = 0;
  // The true pose where the base knows it (a simulator), as world_T_robot.
  [[nodiscard]] virtual bool has_truth() const { return false; }
  [[nodiscard]] virtual Eigen::Isometry3d truth() const { return Eigen::Isometry3d::Identity(); }
};

// The simulated iRobot Create (robot/sim DifferentialDrive) as a Base.
class SimBase final : public Base {
 public:
  explicit SimBase(std::unique_ptr<robot::sim::DifferentialDrive> drive) : drive_(std::move(drive)) {}
  BaseReport rotate_deg(double command_deg) override;
  BaseReport translate_m(double command_m) override;
  [[nodiscard]] bool has_truth() const override { return true; }
  [[nodiscard]] Eigen::Isometry3d truth() const override { return drive_->pose().isometry(); }
  [[nodiscard]] const robot::sim::DifferentialDrive& drive() const { return *drive_; }
  [[nodiscard]] robot::sim::DifferentialDrive& drive() { return *drive_; }

 private:
  std::unique_ptr<robot::sim::DifferentialDrive> drive_;
};

struct MotionConfig {
  MotionModel model;
  bool compensate = true;  // false: send commands as requested (to measure the bias)
  // A rotation beyond this is sent as equal turns of at most this much: in
  // Table 3.1 (§3.6.8.1) a 180° turn errs with 6.6-23.4 deg² of variance, two
  // 90° turns with 2 x 0.46-0.86. 0: every rotation in one turn.
  double max_turn_deg = 90.0;
};

// The result of one motion: what was asked, what was sent, what happened,
// and the odometry after it (Algorithm 9).
struct MotionOutcome {
  Control requested;
  double sent_deg = 0.0;  // Rotate: the compensated command sent to the base
  double sent_m = 0.0;    // Translate: the compensated command sent to the base
  BaseReport report;      // in the base's units (degrees, metres)
  // What the base did, in the units of Control: radians for a rotation,
  // metres for a translation (the other one 0).
  double executed_rad = 0.0;
  double executed_m = 0.0;
  PoseEstimate odometry;  // after the motion, in the odometry frame (the start pose is its origin)
};

// Executes rotations and translations on a Base and keeps the odometry.
// Odometry assumes the compensated motion happened as requested (its mean),
// except after a bump, when the base's reported distance is used.
class MotionService {
 public:
  MotionService(std::unique_ptr<Base> base, MotionConfig config = {});
  // Rejects non-finite values and magnitudes beyond 2π rad or 20 m (Error).
  [[nodiscard]] Expected<MotionOutcome> execute(const Control& control);
  [[nodiscard]] const PoseEstimate& odometry() const { return odometry_; }
  // Restores the odometry (resuming a run).
  void set_odometry(const PoseEstimate& odometry) { odometry_ = odometry; }
  [[nodiscard]] const Base& base() const { return *base_; }
  [[nodiscard]] Base& base() { return *base_; }

 private:
  std::unique_ptr<Base> base_;
  MotionConfig config_;
  PoseEstimate odometry_;
};

// The motion stage of one cycle, the same in process (services/embedded
// SimRig) and over DDS (the motion node): one control on the service, and
// what the cycle reports of it. Units are SI and in the names.
struct ActResult {
  bool bumped = false;
  double executed_rad = 0.0;  // Rotate: the rotation the base did (+ counter-clockwise)
  double executed_m = 0.0;    // Translate: the distance the base drove (+ forward)
  PoseEstimate odometry;      // odom_T_robot after the motion, with its covariance (x_m, y_m, yaw_rad)
  // The base's ground truth after the motion (a simulator), world_T_robot.
  bool has_truth = false;
  Eigen::Isometry3d truth_T_robot = Eigen::Isometry3d::Identity();
};
// MotionService::execute, then the base's truth. An Error: the control was refused.
[[nodiscard]] Expected<ActResult> act(MotionService& service, const Control& control);

}  // namespace wpca::motion
