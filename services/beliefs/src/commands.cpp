// The plan actions that change beliefs (thesis §3.6.7, Appendix A.1) and the
// motion update of the pose belief (§5.4.1): one acknowledged cycle each.
#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <optional>

#include "store_impl.hpp"

namespace wpca::beliefs {

namespace {
constexpr BeliefType kWpTypes[] = {BeliefType::Plane,  BeliefType::Line, BeliefType::Point,   BeliefType::PlanePair,
                                   BeliefType::Corner, BeliefType::Cube, BeliefType::Cylinder};

FrameReport duplicate_report(const BeliefStore::Impl& s, std::uint64_t seq) {
  FrameReport r;
  r.seq = seq;
  r.duplicate = true;
  r.world_frame_known = s.state.world_frame_known;
  r.belief_count = s.beliefs.size();
  return r;
}

bool done(const StoreState& state, std::uint64_t seq) { return state.has_last_seq && seq <= state.last_seq; }

// --- the commands, one handler each ------------------------------------------

// A handler changes the store for its command; a result it returns is the
// command's (AdoptWorldFrame: the revision's), else the cycle is finished
// as an ordinary acknowledged one.
using CommandResult = std::optional<Expected<FrameReport>>;
using CommandHandler = CommandResult (*)(BeliefStore::Impl& s, std::uint64_t seq);

// The plane belief 9 (the floor fact) names, if any.
BeliefId floor_plane(const BeliefStore::Impl& s) {
  const Belief* floor = s.named("floor", 9);
  return floor && floor->type == BeliefType::Fact ? floor->as<FactValue>().id() : 0;
}

CommandResult nothing(BeliefStore::Impl&, std::uint64_t) { return std::nullopt; }

// §3.6.7 even states: only the floor stays fixed relative to the robot as it
// moves, so every other robot-frame WP is dropped.
CommandResult forget_non_floor(BeliefStore::Impl& s, std::uint64_t) {
  const BeliefId floor_id = floor_plane(s);
  std::vector<BeliefId> stale;
  for (BeliefType t : kWpTypes)
    for (BeliefId id : s.by_type[static_cast<std::size_t>(t)])
      if (id != floor_id && s.beliefs.at(id).frame == Frame::Robot) stale.push_back(id);
  for (BeliefId id : stale) s.remove(id);
  s.pending_world_frame.reset();  // its planes are gone
  s.pending_placement.reset();
  return std::nullopt;
}

// Belief 9 names the plane perception found opposite gravity; finding the
// floor makes it (and gravity, belief 2) as certain as that plane.
CommandResult find_floor(BeliefStore::Impl& s, std::uint64_t) {
  const BeliefId plane_id = floor_plane(s);
  if (plane_id == 0) return std::nullopt;  // none in view: floor_found() stays false
  const auto it = s.beliefs.find(plane_id);
  if (it == s.beliefs.end() || it->second.type != BeliefType::Plane) return std::nullopt;
  const Belief& plane = it->second;
  const Belief* floor = s.named("floor", 9);
  const Eigen::Vector3d n = plane_normal(plane);
  const PlaneSigma sigma = plane.sigma<PlaneSigma>();
  const DeclaredSigma floor_sigma{{sigma.offset_m}};  // belief 9 declares one number
  if (floor->sigma<DeclaredSigma>().numbers != floor_sigma.numbers) {
    Belief& f = s.modify_begin(floor->id);
    f.set_sigma(floor_sigma);
    s.modify_end(f.id, Change::Kind::Updated);
  }
  if (const Belief* g = s.named("gravity", 2); g && g->type == BeliefType::Vector) {
    Belief& m = s.modify_begin(g->id);
    m.set(VectorValue{-n});
    m.set_sigma(DeclaredSigma{{sigma.normal_rad, sigma.normal_rad, sigma.normal_rad}});  // the declared (x, y, z) of belief 2
    s.modify_end(m.id, Change::Kind::Updated);
  }
  return std::nullopt;
}

CommandResult adopt_world_frame(BeliefStore::Impl& s, std::uint64_t seq) {
  if (s.state.world_frame_known) {
    // Already adopted. A lost robot (§3.7) rediscovers its pose from the
    // corner in view: which of the map's corners it is (relocalize). One
    // it cannot tell apart leaves it lost: the plans look on.
    if (!s.has_pose_belief() || !s.lost(s.pose_covariance()) || !s.pending_world_frame) return std::nullopt;
    auto found = s.relocalize(s.pending_world_frame->wps);
    const Eigen::Isometry3d odom_T_robot = s.pending_world_frame->odom_T_robot;
    s.pending_world_frame.reset();
    if (!found) {
      s.report_note = fmt::format("still lost: {}", found.error().message);
      return std::nullopt;
    }
    const Eigen::Isometry3d& at = found->world_T_robot;
    s.report_note = fmt::format("relocalized at ({:.2f}, {:.2f}) m, {:.1f} deg: one corner of the map explains the view by {} walls and pillars",
                                at.translation().x(), at.translation().y(), std::atan2(at.linear()(1, 0), at.linear()(0, 0)) * 180 / M_PI, found->score);
    s.state.world_T_odom = found->world_T_robot * odom_T_robot.inverse();
    s.state.unmatched_frames = 0;
    const double m = 2 * s.config.adopt_sigma_m, r = 2 * s.config.adopt_sigma_rad;
    s.set_pose(found->world_T_robot, Eigen::Vector3d(m * m, m * m, r * r).asDiagonal());
    return std::nullopt;
  }
  if (!s.pending_world_frame)
    return Expected<FrameReport>(Error{ErrorCode::NotFound, fmt::format("adopt_world_frame (cycle {}): the last frame has no world frame candidate", seq)});
  Observation o = *s.pending_world_frame;
  o.seq = seq;
  return s.revise(o, true);
}

CommandResult set_plan_done(BeliefStore::Impl& s, std::uint64_t) {
  s.set_innate("plan_done", 12, FactValue{1.0});
  return std::nullopt;
}

CommandResult terminate(BeliefStore::Impl& s, std::uint64_t) {
  s.set_innate("terminate", 7, FactValue{1.0});
  return std::nullopt;
}

// Merged beliefs move: two plane beliefs that did not match when they were
// made may match now. The later one is merged into the earlier.
CommandResult extend_wps(BeliefStore::Impl& s, std::uint64_t seq) {
  std::vector<BeliefId> planes(s.by_type[static_cast<std::size_t>(BeliefType::Plane)].begin(),
                               s.by_type[static_cast<std::size_t>(BeliefType::Plane)].end());
  std::set<BeliefId> changed;
  for (BeliefId id : planes) {
    auto it = s.beliefs.find(id);
    if (it == s.beliefs.end()) continue;
    const Belief later = it->second;
    const PlaneValue v = later.as<PlaneValue>();
    const BeliefId into = s.match_plane(v.normal, v.offset_m, later.frame, later.id);
    if (into == 0 || into > later.id) continue;
    wp::Plane p;
    p.normal = v.normal;
    p.offset_m = v.offset_m;
    p.centroid = v.centroid;
    p.area_m2 = v.area_m2;
    p.rms_m = later.sigma<PlaneSigma>().offset_m;
    s.remove(later.id);
    const BeliefId merged = s.revise_plane(p, later.frame, later.last_seq, later.source_robot);
    changed.insert(merged);
    if (const Belief* floor = s.named("floor", 9); floor && floor->type == BeliefType::Fact && floor->as<FactValue>().value == later.id)
      s.set_innate("floor", 9, FactValue{static_cast<double>(merged)});
  }
  // The same for cylinders: a pillar seen in two halves that first fit apart.
  const std::vector<BeliefId> cylinders(s.by_type[static_cast<std::size_t>(BeliefType::Cylinder)].begin(),
                                        s.by_type[static_cast<std::size_t>(BeliefType::Cylinder)].end());
  for (BeliefId id : cylinders) {
    auto it = s.beliefs.find(id);
    if (it == s.beliefs.end()) continue;
    const Belief later = it->second;
    const wp::Cylinder c = cylinder_of(later);
    const BeliefId into = s.match_cylinder(c, later.frame, later.id);
    if (into == 0 || into > later.id) continue;
    s.remove(later.id);
    const CylinderSigma sigma = later.sigma<CylinderSigma>();
    s.revise_cylinder(c, sigma.radial_m, sigma.axis_rad, later.frame, later.last_seq, later.source_robot);
  }
  s.set_innate("extend_wp", 4, FactValue{1.0});
  s.combine(changed, seq);
  return std::nullopt;
}

CommandResult combine_wps(BeliefStore::Impl& s, std::uint64_t seq) {
  const auto& planes = s.by_type[static_cast<std::size_t>(BeliefType::Plane)];
  s.combine(std::set<BeliefId>(planes.begin(), planes.end()), seq);
  s.set_innate("wps_combined", 10, FactValue{1.0});
  return std::nullopt;
}

// The registry: one entry per StoreCommand, in its order.
struct CommandEntry {
  StoreCommand command;
  const char* name;
  CommandHandler run;
};
constexpr CommandEntry kCommands[] = {
    {StoreCommand::Nothing, "nothing", nothing},
    {StoreCommand::ForgetNonFloor, "forget_non_floor", forget_non_floor},
    {StoreCommand::FindFloor, "find_floor", find_floor},
    {StoreCommand::AdoptWorldFrame, "adopt_world_frame", adopt_world_frame},
    {StoreCommand::SetPlanDone, "set_plan_done", set_plan_done},
    {StoreCommand::CombineWps, "combine_wps", combine_wps},
    {StoreCommand::ExtendWps, "extend_wps", extend_wps},
    {StoreCommand::Terminate, "terminate", terminate},
};
constexpr bool registry_in_order() {
  for (std::size_t i = 0; i < std::size(kCommands); ++i)
    if (static_cast<std::size_t>(kCommands[i].command) != i) return false;
  return true;
}
static_assert(registry_in_order(), "kCommands lists every StoreCommand once, in the enum's order");

const CommandEntry* command_entry(StoreCommand command) {
  const auto i = static_cast<std::size_t>(command);
  return i < std::size(kCommands) ? &kCommands[i] : nullptr;
}

}  // namespace

const char* store_command_name(StoreCommand command) {
  const CommandEntry* e = command_entry(command);
  return e ? e->name : "?";
}

bool BeliefStore::world_frame_pending() const { return impl_->pending_world_frame.has_value(); }

double BeliefStore::uncertainty_level(const Belief& b) {
  if (!b.has_sigma()) return std::numeric_limits<double>::infinity();
  const double level = b.largest_sigma();  // a pose covariance: its largest standard deviation
  return std::isnan(level) ? std::numeric_limits<double>::infinity() : level;
}

Expected<FrameReport> BeliefStore::apply(StoreCommand command, std::uint64_t seq) {
  Impl& s = *impl_;
  if (done(s.state, seq)) return duplicate_report(s, seq);
  if (const CommandEntry* e = command_entry(command))
    if (auto result = e->run(s, seq)) return std::move(*result);
  s.state.has_last_seq = true;
  s.state.last_seq = seq;
  return s.finish(seq, 0);
}

Expected<FrameReport> BeliefStore::motion_update(std::uint64_t seq, const Eigen::Isometry3d& odom_T_robot, const Eigen::Matrix3d& covariance) {
  Impl& s = *impl_;
  if (done(s.state, seq)) return duplicate_report(s, seq);
  if (!odom_T_robot.matrix().allFinite()) return Error{ErrorCode::Invalid, fmt::format("motion update {}: odom_T_robot is not finite", seq)};
  if (!covariance.allFinite() || (covariance - covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 || covariance.diagonal().minCoeff() < 0)
    return Error{ErrorCode::Invalid, fmt::format("motion update {}: the covariance is not a finite symmetric matrix with a non-negative diagonal", seq)};
  // The pose in the frame the beliefs are in: before the world frame is known
  // world_T_odom is the drift correction that re-seen walls gave
  // (register_in_odometry_frame), after it the world frame's; either way the
  // plans' targets and the pose agree (issue 21 §2: nearest(), drive_to()).
  const Eigen::Isometry3d world_T_robot = s.state.world_T_odom * odom_T_robot;
  if (const Belief* pose = s.named("robot_pose", 1); pose && pose->type == BeliefType::Pose) {
    // Before the world frame the pose is odometry's, with its covariance;
    // after it the EKF predicts (Algorithm 9) from its own covariance.
    Eigen::Matrix3d sigma = covariance;
    if (s.state.world_frame_known && s.config.localize && s.has_pose_belief()) {
      const Eigen::Isometry3d odom_before = s.state.world_T_odom.inverse() * beliefs::pose(*pose);
      sigma = s.predict_pose(odom_before, odom_T_robot, covariance, s.pose_covariance());
    }
    s.set_pose(world_T_robot, sigma);
  }
  s.state.odom_covariance = covariance;
  s.state.has_last_seq = true;
  s.state.last_seq = seq;
  return s.finish(seq, 0);
}

}  // namespace wpca::beliefs
