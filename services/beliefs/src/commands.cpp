// The plan actions that change beliefs (thesis §3.6.7, Appendix A.1) and the
// motion update of the pose belief (§5.4.1): one acknowledged cycle each.
#include <fmt/format.h>

#include <limits>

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
}  // namespace

const char* store_command_name(StoreCommand command) {
  switch (command) {
    case StoreCommand::Nothing: return "nothing";
    case StoreCommand::ForgetNonFloor: return "forget_non_floor";
    case StoreCommand::FindFloor: return "find_floor";
    case StoreCommand::AdoptWorldFrame: return "adopt_world_frame";
    case StoreCommand::SetPlanDone: return "set_plan_done";
    case StoreCommand::CombineWps: return "combine_wps";
    case StoreCommand::ExtendWps: return "extend_wps";
    case StoreCommand::Terminate: return "terminate";
  }
  return "?";
}

bool BeliefStore::world_frame_pending() const { return impl_->pending_world_frame.has_value(); }

double BeliefStore::uncertainty_level(const Belief& b) {
  if (b.uncertainty.empty()) return std::numeric_limits<double>::infinity();
  if (b.uncertainty.size() == 9) {  // a 3x3 covariance (the pose belief)
    const double v = std::max({b.uncertainty[0], b.uncertainty[4], b.uncertainty[8]});
    return std::isnan(v) ? std::numeric_limits<double>::infinity() : std::sqrt(std::max(0.0, v));
  }
  double level = 0.0;
  for (double u : b.uncertainty) {
    if (std::isnan(u)) return std::numeric_limits<double>::infinity();
    level = std::max(level, u);
  }
  return level;
}

Expected<FrameReport> BeliefStore::apply(StoreCommand command, std::uint64_t seq) {
  Impl& s = *impl_;
  if (done(s.state, seq)) return duplicate_report(s, seq);
  switch (command) {
    case StoreCommand::Nothing: break;
    case StoreCommand::ForgetNonFloor: {
      // §3.6.7 even states: only the floor stays fixed relative to the robot
      // as it moves, so every other robot-frame WP is dropped.
      const Belief* floor = s.named("floor", 9);
      const BeliefId floor_id = floor && !floor->value.empty() && floor->value[0] > 0 ? static_cast<BeliefId>(floor->value[0]) : 0;
      std::vector<BeliefId> stale;
      for (BeliefType t : kWpTypes)
        for (BeliefId id : s.by_type[static_cast<std::size_t>(t)])
          if (id != floor_id && s.beliefs.at(id).frame == Frame::Robot) stale.push_back(id);
      for (BeliefId id : stale) s.remove(id);
      s.pending_world_frame.reset();  // its planes are gone
      s.pending_placement.reset();
      break;
    }
    case StoreCommand::FindFloor: {
      // Belief 9 names the plane perception found opposite gravity; finding
      // the floor makes it (and gravity, belief 2) as certain as that plane.
      const Belief* floor = s.named("floor", 9);
      if (!floor || floor->value.empty() || floor->value[0] <= 0) break;  // none in view: floor_found() stays false
      const Belief* plane = find(static_cast<BeliefId>(floor->value[0]));
      if (!plane || plane->type != BeliefType::Plane) break;
      const Eigen::Vector3d n = plane_normal(*plane);
      const double sigma_d = plane->uncertainty.at(0), sigma_n = plane->uncertainty.at(1);
      if (floor->uncertainty != std::vector<double>{sigma_d}) {
        Belief& f = s.modify_begin(floor->id);
        f.uncertainty = {sigma_d};
        s.modify_end(f.id, Change::Kind::Updated);
      }
      if (const Belief* g = s.named("gravity", 2); g && g->type == BeliefType::Vector) {
        Belief& m = s.modify_begin(g->id);
        m.value = {-n.x(), -n.y(), -n.z()};
        m.uncertainty = {sigma_n, sigma_n, sigma_n};
        s.modify_end(m.id, Change::Kind::Updated);
      }
      break;
    }
    case StoreCommand::AdoptWorldFrame: {
      if (s.state.world_frame_known) break;  // already adopted: nothing to do
      if (!s.pending_world_frame)
        return Error{ErrorCode::NotFound, fmt::format("adopt_world_frame (cycle {}): the last frame has no world frame candidate", seq)};
      Observation o = *s.pending_world_frame;
      o.seq = seq;
      return s.revise(o, true);
    }
    case StoreCommand::SetPlanDone: s.set_innate("plan_done", 12, {1.0}); break;
    case StoreCommand::Terminate: s.set_innate("terminate", 7, {1.0}); break;
    case StoreCommand::ExtendWps: {
      // Merged beliefs move: two plane beliefs that did not match when they
      // were made may match now. The later one is merged into the earlier.
      std::vector<BeliefId> planes(s.by_type[static_cast<std::size_t>(BeliefType::Plane)].begin(),
                                   s.by_type[static_cast<std::size_t>(BeliefType::Plane)].end());
      std::set<BeliefId> changed;
      for (BeliefId id : planes) {
        auto it = s.beliefs.find(id);
        if (it == s.beliefs.end()) continue;
        const Belief later = it->second;
        const BeliefId into = s.match_plane(plane_normal(later), plane_offset(later), later.frame, later.id);
        if (into == 0 || into > later.id) continue;
        perception::Plane p;
        p.normal = plane_normal(later);
        p.offset_m = plane_offset(later);
        p.centroid = plane_centroid(later);
        p.area_m2 = plane_area(later);
        p.rms_m = later.uncertainty.at(0);
        s.remove(later.id);
        const BeliefId merged = s.revise_plane(p, later.frame, later.last_seq, later.source_robot);
        changed.insert(merged);
        if (const Belief* floor = s.named("floor", 9); floor && !floor->value.empty() && floor->value[0] == later.id)
          s.set_innate("floor", 9, {static_cast<double>(merged)});
      }
      // The same for cylinders: a pillar seen in two halves that first fit apart.
      const std::vector<BeliefId> cylinders(s.by_type[static_cast<std::size_t>(BeliefType::Cylinder)].begin(),
                                            s.by_type[static_cast<std::size_t>(BeliefType::Cylinder)].end());
      for (BeliefId id : cylinders) {
        auto it = s.beliefs.find(id);
        if (it == s.beliefs.end()) continue;
        const Belief later = it->second;
        const perception::Cylinder c = cylinder_of(later);
        const BeliefId into = s.match_cylinder(c, later.frame, later.id);
        if (into == 0 || into > later.id) continue;
        s.remove(later.id);
        s.revise_cylinder(c, later.uncertainty.at(0), later.uncertainty.at(1), later.frame, later.last_seq, later.source_robot);
      }
      s.set_innate("extend_wp", 4, {1.0});
      s.combine(changed, seq);
      break;
    }
    case StoreCommand::CombineWps: {
      const auto& planes = s.by_type[static_cast<std::size_t>(BeliefType::Plane)];
      s.combine(std::set<BeliefId>(planes.begin(), planes.end()), seq);
      s.set_innate("wps_combined", 10, {1.0});
      break;
    }
  }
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
  const Eigen::Isometry3d world_T_robot = s.state.world_frame_known ? s.state.world_T_odom * odom_T_robot : odom_T_robot;
  if (const Belief* pose = s.named("robot_pose", 1); pose && pose->type == BeliefType::Pose) {
    Belief& m = s.modify_begin(pose->id);
    m.value = pose_value(world_T_robot);
    m.uncertainty.assign(covariance.data(), covariance.data() + 9);
    s.modify_end(m.id, Change::Kind::Updated);
  }
  s.state.has_last_seq = true;
  s.state.last_seq = seq;
  return s.finish(seq, 0);
}

}  // namespace wpca::beliefs
