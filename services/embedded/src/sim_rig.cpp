#include "wpca/embedded/sim_rig.hpp"

#include <fmt/format.h>

#include "wpca/beliefs/observe.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/sensor/source.hpp"
#include "wpca/wplang/ast.hpp"

namespace wpca::embedded {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Expected<std::unique_ptr<SimRig>> SimRig::create(const lang::Program& program, const RigOptions& options) {
  std::unique_ptr<SimRig> rig(new SimRig());
  rig->options_ = options;
  auto world = robot::sim::World::load(options.world_path, options.world_name);
  if (!world) return world.error();
  rig->world_ = std::make_unique<robot::sim::World>(std::move(*world));
  if (auto ok = robot::sim::check_start(*rig->world_, options.start, options.motion.model.robot_radius_m); !ok) return ok.error();
  auto store = beliefs::BeliefStore::from_program(options.robot_id, program, [] {
    beliefs::RevisionConfig c;
    c.adopt_world_frame_on_sight = false;  // state 14 adopts it (§3.6.7)
    return c;
  }());
  if (!store) return store.error();
  rig->store_ = std::make_unique<beliefs::BeliefStore>(std::move(*store));
  // The Kinect mount is belief 6 (camera_pose, Appendix A.1).
  Eigen::Isometry3d mount = robot::kinect_mount();
  if (const auto* pose = rig->store_->find("camera_pose"); pose && pose->type == beliefs::BeliefType::Pose)
    mount = beliefs::pose(*pose);
  robot::sim::KinectNoise noise;
  noise.enabled = options.noise;
  rig->kinect_ = std::make_unique<robot::sim::KinectSimulator>(*rig->world_, robot::CameraIntrinsics::kinect_v2(), mount, noise);
  auto drive = std::make_unique<robot::sim::DifferentialDrive>(rig->world_.get(), options.start, options.seed, options.motion.model);
  rig->motion_ = std::make_unique<motion::MotionService>(std::make_unique<motion::SimBase>(std::move(drive)), options.motion);
  for (const auto& b : rig->store_->all()) rig->view_.upsert(b);
  rig->track(0);
  return rig;
}

const robot::sim::DifferentialDrive& SimRig::drive() const { return static_cast<const motion::SimBase&>(motion_->base()).drive(); }

bool SimRig::kidnap(const robot::sim::Pose2& to) {
  if (!robot::sim::check_start(*world_, to, options_.motion.model.robot_radius_m)) return false;
  auto& drive = static_cast<motion::SimBase&>(motion_->base()).drive();
  robot::sim::DriveState state = drive.state();
  state.pose = to;
  drive.restore(state);
  return true;
}

void SimRig::track(std::uint64_t seq) {
  const double t = drive().time_s();
  truth_.push_back({seq, t, motion_->base().truth()});
  odometry_.push_back({seq, t, motion_->odometry().isometry()});
}

void SimRig::refresh(const beliefs::FrameReport& report) {
  for (const auto& c : report.changes) {
    if (c.kind == beliefs::Change::Kind::Removed)
      view_.erase(c.id);
    else if (const auto* b = store_->find(c.id))
      view_.upsert(*b);
  }
}

Expected<executor::CycleResult> SimRig::run(std::uint64_t seq, const executor::Command& command) {
  using Kind = executor::Command::Kind;
  executor::CycleResult result;
  Expected<beliefs::FrameReport> report = Error{ErrorCode::Internal, "no report"};
  switch (command.kind) {
    case Kind::TakeData: {
      auto t0 = std::chrono::steady_clock::now();
      const Eigen::Isometry3d truth = motion_->base().truth();
      robot::DepthFrame frame = sensor::sense(*kinect_, truth, options_.seed, seq, drive().time_s());
      times_.render_s += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
      wp::WpSet wps = perception::perceive(frame, options_.perception);
      times_.perceive_s += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
      beliefs::Observation o = beliefs::observe(options_.robot_id, seq, wps, frame, motion_->odometry().isometry());
      if (!o.rgb.empty()) {  // the world frame image, belief 11, as sharing matches it (§5.5.1)
        sharing::CornerImage image;
        image.width = frame.camera.width;
        image.height = frame.camera.height;
        image.fx = frame.camera.fx;
        image.fy = frame.camera.fy;
        image.cx = frame.camera.cx;
        image.cy = frame.camera.cy;
        image.camera_T_world = frame.robot_T_camera.inverse() * wps.world_frame->robot_T_world;
        image.rgb = frame.rgb;
        result.corner_image = std::move(image);
      }
      report = store_->revise(o);
      times_.revise_s += seconds_since(t0);
      ++times_.frames;
      last_frame_truth_ = truth;
      for (auto& p : wps.planes) p.pixels.clear();  // the executor needs the geometry, not the pixels
      for (auto& c : wps.cylinders) c.pixels.clear();
      result.percept = std::move(wps);
      break;
    }
    case Kind::Rotate:
    case Kind::Translate: {
      auto t0 = std::chrono::steady_clock::now();
      const motion::Control control{command.kind == Kind::Rotate ? motion::Control::Kind::Rotate : motion::Control::Kind::Translate,
                                    command.value};
      auto acted = motion::act(*motion_, control);
      if (!acted) return acted.error();
      times_.act_s += seconds_since(t0);
      ++times_.motions;
      result.bumped = acted->bumped;
      result.executed_rad = acted->executed_rad;
      result.executed_m = acted->executed_m;
      t0 = std::chrono::steady_clock::now();
      report = store_->motion_update(seq, acted->odometry.isometry(), acted->odometry.covariance);
      times_.revise_s += seconds_since(t0);
      break;
    }
    case Kind::Store: {
      auto t0 = std::chrono::steady_clock::now();
      const bool was_known = store_->world_frame_known();
      report = store_->apply(command.store, seq);
      times_.revise_s += seconds_since(t0);
      ++times_.store_commands;
      if (report && !was_known && store_->world_frame_known()) {
        for (const auto& b : store_->all())
          if (b.type == beliefs::BeliefType::WorldFrame) {
            sim_T_world_ = last_frame_truth_ * beliefs::pose(b);
            adopted_ = true;
          }
      }
      break;
    }
  }
  if (!report) return report.error();
  refresh(*report);
  track(seq);
  result.world_frame_known = report->world_frame_known;
  result.belief_count = report->belief_count;
  result.landmarks_matched = report->landmarks_matched;
  result.lost = report->lost;
  result.store_note = report->note;
  result.floor_free_m2 = report->floor_free_m2;
  result.floor_boundary_m = report->floor_boundary_m;
  return result;
}

bool SimRig::world_frame_in_sim(Eigen::Isometry3d& sim_T_world) const {
  if (adopted_) sim_T_world = sim_T_world_;
  return adopted_;
}

}  // namespace wpca::embedded
