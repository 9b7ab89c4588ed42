#pragma once
// One simulated Symmbot with its whole brain in one process and no DDS: the
// simulated Kinect and Create (robot/sim), perception, the belief store and
// motion, behind executor::Ports. Each cycle calls the services' stages
// (sensor::sense, perception::perceive, the store's revise / apply /
// motion_update, motion::act), the same ones the DDS nodes call, so it is the
// reference for the DDS run (the same seed gives the same beliefs and the
// same executed_rad / executed_m: tests/nodes/one_cycle_test.cpp), the
// end-to-end tests and the per-stage benchmark (render, perceive, revise, decide, act).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "wpca/beliefs/store.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/motion/motion.hpp"
#include "wpca/perception/perception.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::lang {
struct Program;
}

namespace wpca::embedded {

struct RigOptions {
  std::string robot_id = "symmbot";
  std::string world_path;  // a .wp file with a world
  std::string world_name;  // which world of it; empty: the first
  robot::sim::Pose2 start;
  std::uint64_t seed = 1;  // the drive's noise; frame k is rendered with sensor::frame_seed(seed, k)
  bool noise = true;
  perception::PerceptionConfig perception;
  motion::MotionConfig motion;
};

// Where time went, summed over the run (seconds).
struct StageTimes {
  double render_s = 0, perceive_s = 0, revise_s = 0, act_s = 0;
  std::size_t frames = 0, motions = 0, store_commands = 0;
};

// One pose of a trajectory.
struct Stamped {
  std::uint64_t seq = 0;
  double t_s = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

class SimRig final : public executor::Ports {
 public:
  // The store holds the program's innate beliefs (belief 6 is the Kinect
  // mount); the world frame waits for the plan's adopt_world_frame.
  [[nodiscard]] static Expected<std::unique_ptr<SimRig>> create(const lang::Program& program, const RigOptions& options);

  [[nodiscard]] Expected<executor::CycleResult> run(std::uint64_t seq, const executor::Command& command) override;
  [[nodiscard]] const executor::BeliefView& beliefs() const override { return view_; }

  [[nodiscard]] const beliefs::BeliefStore& store() const { return *store_; }
  [[nodiscard]] beliefs::BeliefStore& store() { return *store_; }
  [[nodiscard]] const robot::sim::World& world() const { return *world_; }
  [[nodiscard]] const robot::sim::DifferentialDrive& drive() const;
  // The kidnapped robot (§3.7): the simulator puts the robot at `to` with no
  // motion the odometry sees. False (nothing moved) where it cannot stand.
  bool kidnap(const robot::sim::Pose2& to);
  [[nodiscard]] const motion::MotionService& motion() const { return *motion_; }
  [[nodiscard]] const StageTimes& times() const { return times_; }
  // Per cycle: the true pose (simulator frame) and the odometry (odometry frame).
  [[nodiscard]] const std::vector<Stamped>& truth() const { return truth_; }
  [[nodiscard]] const std::vector<Stamped>& odometry() const { return odometry_; }
  // Where the adopted world frame lies in the simulator's frame (truth at the
  // frame that held it times its robot_T_world); false before adoption.
  [[nodiscard]] bool world_frame_in_sim(Eigen::Isometry3d& sim_T_world) const;

 private:
  SimRig() = default;
  void track(std::uint64_t seq);
  void refresh(const beliefs::FrameReport& report);

  RigOptions options_;
  std::unique_ptr<robot::sim::World> world_;
  std::unique_ptr<robot::sim::KinectSimulator> kinect_;
  std::unique_ptr<motion::MotionService> motion_;
  std::unique_ptr<beliefs::BeliefStore> store_;
  executor::BeliefView view_;
  StageTimes times_;
  std::vector<Stamped> truth_, odometry_;
  Eigen::Isometry3d last_frame_truth_ = Eigen::Isometry3d::Identity();
  bool adopted_ = false;
  Eigen::Isometry3d sim_T_world_ = Eigen::Isometry3d::Identity();
};

}  // namespace wpca::embedded
