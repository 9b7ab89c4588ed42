// The standard skills (wplang/standard_skills.hpp), each bound to its
// implementation: conditions over the beliefs and the last percept, actions
// that queue the cycles a plan step asks for (thesis §3.6.7, §3.6.8, §5.3).
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "context.hpp"

namespace wpca::executor {

namespace {
using namespace lang::skill;
using beliefs::Belief;
using beliefs::BeliefType;

constexpr const char* kPerceptPrefix = "percept:";

Error no_percept(std::string_view skill) {
  return Error{ErrorCode::Invalid, fmt::format("{}(): no data taken yet (the plan must take_data first)", skill)};
}

// A whole non-negative number ("12" of "percept:12", "#12"); nullopt if `text` is not one.
std::optional<std::size_t> whole_number(std::string_view text) {
  std::size_t n = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return n;
}

// A belief as the plans name it: by its name, or "#<id>" (what nearest() returns).
const Belief* find_belief(const SkillContext& c, std::string_view name) {
  if (name.size() > 1 && name.front() == '#') {
    const auto id = whole_number(name.substr(1));
    return id && *id <= std::numeric_limits<beliefs::BeliefId>::max() ? c.beliefs->find(static_cast<beliefs::BeliefId>(*id)) : nullptr;
  }
  return c.beliefs->find(name);
}

// The robot frame (+Y forward, x right, z up) from the store's: the robot
// pose belief (1, "robot_pose") is world_T_robot once the world frame is
// known, else odom_T_robot (BeliefStore::motion_update), the frame the
// store's beliefs are in. Without one (a store that never moved) the two
// frames are one.
Eigen::Isometry3d robot_T_store(const SkillContext& c) {
  const Belief* pose = c.beliefs->find("robot_pose");
  if (!pose || pose->type != BeliefType::Pose) return Eigen::Isometry3d::Identity();
  return beliefs::pose(*pose).inverse();
}

// What rotate_to, translate_to, distance_to and go_to drive towards, in the
// robot frame.
struct Target {
  enum class Kind { None, Plane, Cylinder, Point };
  Kind kind = Kind::None;
  std::string name;
  wp::Plane plane;  // Plane: its normal points back at the robot (offset <= 0)
  // Cylinder: the point of its axis nearest the robot; Point: the point (or corner).
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  double radius_m = 0.0;  // Cylinder
};

// The heading of a pose: its rotation about z (the robot drives on the floor).
double yaw_of(const Eigen::Isometry3d& store_T_robot) { return std::atan2(store_T_robot.linear()(1, 0), store_T_robot.linear()(0, 0)); }

// The turn (-π..π, + counter-clockwise) from the robot's heading in the store's frame to `heading`.
Expected<double> turn_to_heading(const SkillContext& c, Angle heading, std::string_view skill) {
  const double turn = std::remainder(heading.radians - yaw_of(robot_T_store(c).inverse()), 2 * M_PI);
  if (!std::isfinite(turn)) return Error{ErrorCode::Invalid, fmt::format("{}(): the heading is not finite", skill)};
  return turn;
}

double horizontal(const Eigen::Vector3d& v) { return std::hypot(v.x(), v.y()); }
// The angle to turn so that +Y points at `v`: a counter-clockwise turn by θ
// takes +Y to (-sin θ, cos θ).
double bearing(const Eigen::Vector3d& v) { return std::atan2(-v.x(), v.y()); }

// A belief as a target in the robot frame (robot_T_store: see above); nullopt
// for a type that is none (a fact, a pose, a line, a pair, a cube).
std::optional<Target> target_of(const Belief& b, const Eigen::Isometry3d& robot_T_store) {
  Target t;
  t.name = b.name.empty() ? fmt::format("#{}", b.id) : b.name;
  switch (b.type) {
    case BeliefType::Plane: {
      const auto v = b.as<beliefs::PlaneValue>();
      t.kind = Target::Kind::Plane;
      static_cast<geom::Plane&>(t.plane) = geom::Plane{v.normal, v.offset_m}.transformed(robot_T_store);
      if (t.plane.offset_m > 0) t.plane.normal = -t.plane.normal, t.plane.offset_m = -t.plane.offset_m;  // towards the robot
      t.plane.centroid = robot_T_store * v.centroid;
      t.plane.area_m2 = v.area_m2;
      return t;
    }
    case BeliefType::Cylinder: {
      const auto v = b.as<beliefs::CylinderValue>();
      const Eigen::Vector3d p = robot_T_store * v.axis_point, axis = (robot_T_store.linear() * v.axis).normalized();
      t.kind = Target::Kind::Cylinder;
      t.at = p - p.dot(axis) * axis;
      t.radius_m = v.radius_m;
      return t;
    }
    case BeliefType::Point:
      t.kind = Target::Kind::Point;
      t.at = robot_T_store * b.as<beliefs::PointValue>().position;
      return t;
    case BeliefType::Corner:
      t.kind = Target::Kind::Point;
      t.at = robot_T_store * b.as<beliefs::CornerValue>().position;
      return t;
    default: return std::nullopt;
  }
}

// A TargetRef: "" (nothing in view), "percept:<i>" (a plane of the last WP
// set, robot frame: largest_plane()), a belief's name or "#<id>" (nearest()).
Expected<Target> resolve_target(const SkillContext& c, const TargetRef& ref, std::string_view skill) {
  if (ref.name.empty()) return Target{};
  if (ref.name.rfind(kPerceptPrefix, 0) == 0) {
    if (!c.percept) return no_percept(skill);
    const auto i = whole_number(std::string_view(ref.name).substr(std::char_traits<char>::length(kPerceptPrefix)));
    if (!i || *i >= c.percept->planes.size())
      return Error{ErrorCode::NotFound, fmt::format("{}: plane '{}' is not in the last percept ({} planes)", skill, ref.name, c.percept->planes.size())};
    Target t;
    t.kind = Target::Kind::Plane;
    t.name = ref.name;
    t.plane = c.percept->planes[*i];
    return t;
  }
  const Belief* b = find_belief(c, ref.name);
  if (!b)
    return Error{ErrorCode::NotFound,
                 fmt::format("{}: '{}' names no belief (a target is a belief's name, '#<id>' or a plane in view from largest_plane())", skill, ref.name)};
  auto t = target_of(*b, robot_T_store(c));
  if (!t)
    return Error{ErrorCode::Unsupported, fmt::format("{}: '{}' is a {} belief; a target is a plane, cylinder, point or corner", skill, ref.name,
                                                     beliefs::type_name(b->type))};
  return *t;
}

// The angle to turn so that the robot's +Y faces the plane (its normal
// points back at the robot): a counter-clockwise turn by θ takes +Y to (-sin θ, cos θ).
double facing_angle(const wp::Plane& p) {
  const Eigen::Vector2d f(-p.normal.x(), -p.normal.y());
  return std::atan2(-f.x(), f.y());
}

bool is_wall(const wp::Plane& p, const SkillConfig& config) {
  return std::abs(p.normal.z()) < config.vertical_tolerance && p.area_m2 >= config.wall_min_area_m2;
}

// How far the robot drives along +Y before it reaches the plane (infinite if never).
double ahead_distance(const wp::Plane& p) {
  // n·(0, t, 0) = d  ->  t = d / n_y (n faces the robot, so n_y < 0 in front)
  if (std::abs(p.normal.y()) < 1e-6) return std::numeric_limits<double>::infinity();
  const double t = p.offset_m / p.normal.y();
  return t > 0 ? t : std::numeric_limits<double>::infinity();
}

// rotate_to: a plane is faced (+Y along its -normal), anything else pointed
// at (+Y towards it, horizontally); nothing in view: the search turn.
double turn_to(const Target& t, const SkillConfig& config) {
  switch (t.kind) {
    case Target::Kind::None: return config.search_turn_rad;
    case Target::Kind::Plane: return facing_angle(t.plane);
    case Target::Kind::Cylinder:
    case Target::Kind::Point: return bearing(t.at);
  }
  return 0.0;
}

// distance_to: to a plane, its offset; to a cylinder, its surface (the
// horizontal distance to the axis less the radius); to a point, the
// horizontal distance (the robot's on the floor, the point may be above).
double distance_of(const Target& t) {
  switch (t.kind) {
    case Target::Kind::None: return 0.0;
    case Target::Kind::Plane: return std::abs(t.plane.offset_m);
    case Target::Kind::Cylinder: return std::max(0.0, horizontal(t.at) - t.radius_m);
    case Target::Kind::Point: return horizontal(t.at);
  }
  return 0.0;
}

// translate_to: how far to drive along +Y, up to the stand-off distance.
// A plane: where +Y meets it. A cylinder, a point: straight at it, so it
// must be ahead. Beyond the sensor's range (the same cap as
// distance_to_wall(): a plane running almost parallel to the heading meets
// +Y far beyond what the Kinect can vouch for, §3.4: 4.5 m) one wall_step_m,
// then look again. Nothing in view: no move.
Expected<double> drive_to(const Target& t, const SkillConfig& config, std::string_view skill) {
  double ahead = std::numeric_limits<double>::infinity();
  switch (t.kind) {
    case Target::Kind::None: return 0.0;
    case Target::Kind::Plane: ahead = ahead_distance(t.plane); break;
    case Target::Kind::Cylinder:
    case Target::Kind::Point: {
      const double off = bearing(t.at);
      if (std::abs(off) > config.ahead_tolerance_rad)
        return Error{ErrorCode::Invalid, fmt::format("{}({}): not ahead: rotate_to first ({:.1f} deg off the heading)", skill, t.name,
                                                     off * 180.0 / M_PI)};
      ahead = distance_of(t);
      break;
    }
  }
  if (!std::isfinite(ahead)) return 0.0;
  return ahead > config.max_range_m ? config.wall_step_m : std::max(0.0, ahead - config.standoff_m);
}

// The target as the robot sees it after turning by `radians` (counter-clockwise) in place.
Target turned(Target t, double radians) {
  const Eigen::Isometry3d turned_T_robot(Eigen::AngleAxisd(-radians, Eigen::Vector3d::UnitZ()));
  static_cast<geom::Plane&>(t.plane) = t.plane.transformed(turned_T_robot);
  t.plane.centroid = turned_T_robot * t.plane.centroid;
  t.at = turned_T_robot * t.at;
  return t;
}

// nearest(): how far a match is from the robot (a plane: the robot's
// distance to it; a cylinder: to its axis; a point, a corner: to it,
// horizontally); nullopt for the other kinds.
std::optional<double> nearness(const Belief& b, const Eigen::Isometry3d& robot_T_store) {
  const auto t = target_of(b, robot_T_store);
  if (!t) return std::nullopt;
  return t->kind == Target::Kind::Plane ? std::abs(t->plane.offset_m) : horizontal(t->at);
}

Expected<beliefs::QueryResult> run_query(const SkillContext& c, const QueryRef& q, std::size_t max_results) {
  return beliefs::query_beliefs(c.beliefs->all(), q.text, c.config.query, max_results);
}

double flag(const SkillContext& c, std::string_view name) {
  const Belief* b = c.beliefs->find(name);
  if (b && b->type == beliefs::BeliefType::Fact) return b->as<beliefs::FactValue>().value;
  if (b && b->type == beliefs::BeliefType::Action) return b->as<beliefs::ActionValue>().state;
  return 0.0;
}

template <std::size_t I>
struct Impl;  // one per standard skill, by its index; a missing one does not compile

#define WPCA_SKILL(NAME) \
  template <>            \
  struct Impl<standard_index(NAME)>

WPCA_SKILL("take_data") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(take_data());
      return Action{};
    };
  }
};
WPCA_SKILL("rotate") {
  static auto make(SkillContext& c) {
    return [&c](Angle a) {
      c.out.push_back(rotate(a.radians));
      return Action{};
    };
  }
};
WPCA_SKILL("translate") {
  static auto make(SkillContext& c) {
    return [&c](Length d) {
      c.out.push_back(translate(d.metres));
      return Action{};
    };
  }
};
WPCA_SKILL("rotate_to") {
  // §3.6.7 state 1: the robot's Y axis perpendicular to the plane; a
  // cylinder, point or corner: +Y pointing at it. With nothing in view it
  // turns by search_turn_rad and looks again.
  static auto make(SkillContext& c) {
    return [&c](const TargetRef& target) -> Expected<Action> {
      auto t = resolve_target(c, target, "rotate_to");
      if (!t) return t.error();
      c.out.push_back(rotate(turn_to(*t, c.config)));
      return Action{};
    };
  }
};
WPCA_SKILL("translate_to") {
  // Up to the stand-off distance (§5.3: 1.5 m) along +Y (drive_to); a
  // cylinder, point or corner must be ahead (rotate_to first).
  static auto make(SkillContext& c) {
    return [&c](const TargetRef& target) -> Expected<Action> {
      auto t = resolve_target(c, target, "translate_to");
      if (!t) return t.error();
      auto d = drive_to(*t, c.config, "translate_to");
      if (!d) return d.error();
      c.out.push_back(translate(*d));
      return Action{};
    };
  }
};
WPCA_SKILL("go_to") {
  // rotate_to then translate_to as one step: two cycles, a turn to face the
  // target and a straight drive up to the stand-off distance. No path
  // planning: whatever is in between is the reactive check's (§3.6.6);
  // issue 24 adds path planning. Nothing in view: the search turn alone.
  static auto make(SkillContext& c) {
    return [&c](const TargetRef& target) -> Expected<Action> {
      auto t = resolve_target(c, target, "go_to");
      if (!t) return t.error();
      const double turn = turn_to(*t, c.config);
      if (t->kind == Target::Kind::None) {
        c.out.push_back(rotate(turn));
        return Action{};
      }
      auto d = drive_to(turned(*t, turn), c.config, "go_to");
      if (!d) return d.error();
      c.out.push_back(rotate(turn));
      c.out.push_back(translate(*d));
      return Action{};
    };
  }
};
WPCA_SKILL("nothing") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::Nothing));
      return Action{};
    };
  }
};
WPCA_SKILL("corner_visible") {
  // Algorithms 5-6 ran in perception: the last frame holds a concave room corner.
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<bool> {
      if (!c.percept) return no_percept("corner_visible");
      return c.percept->world_frame.has_value();
    };
  }
};
WPCA_SKILL("largest_plane") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<PlaneRef> {
      if (!c.percept) return no_percept("largest_plane");
      int best = -1;
      for (std::size_t i = 0; i < c.percept->planes.size(); ++i) {
        if (static_cast<int>(i) == c.percept->floor) continue;
        if (best < 0 || c.percept->planes[i].area_m2 > c.percept->planes[static_cast<std::size_t>(best)].area_m2) best = static_cast<int>(i);
      }
      return PlaneRef{best < 0 ? std::string() : fmt::format("{}{}", kPerceptPrefix, best)};
    };
  }
};
WPCA_SKILL("distance_to") {
  static auto make(SkillContext& c) {
    return [&c](const TargetRef& target) -> Expected<Length> {
      auto t = resolve_target(c, target, "distance_to");
      if (!t) return t.error();
      return Length{distance_of(*t)};
    };
  }
};
WPCA_SKILL("distance_to_wall") {
  // §3.6.7 state 11: drive to the wall in front, stopping at the stand-off;
  // a wall out of the Kinect's range: 1 m steps.
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Length> {
      if (!c.percept) return no_percept("distance_to_wall");
      double nearest = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < c.percept->planes.size(); ++i)
        if (static_cast<int>(i) != c.percept->floor && is_wall(c.percept->planes[i], c.config))
          nearest = std::min(nearest, ahead_distance(c.percept->planes[i]));
      if (!std::isfinite(nearest) || nearest > c.config.max_range_m) return Length{c.config.wall_step_m};
      return Length{std::max(0.0, nearest - c.config.standoff_m)};
    };
  }
};
WPCA_SKILL("forget_non_floor") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::ForgetNonFloor));
      return Action{};
    };
  }
};
WPCA_SKILL("adopt_world_frame") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Action> {
      if (!c.percept || !c.percept->world_frame)
        return Error{ErrorCode::Invalid, "adopt_world_frame(): the last frame holds no world frame (guard it with corner_visible())"};
      c.out.push_back(store_command(beliefs::StoreCommand::AdoptWorldFrame));
      return Action{};
    };
  }
};
WPCA_SKILL("set_plan_done") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::SetPlanDone));
      return Action{};
    };
  }
};
// The pose belief's position sigma beyond SkillConfig::lost_sigma_m: the
// store inflated it (RevisionConfig::lost_after_frames, issue 23 §2).
bool pose_lost(const SkillContext& c) {
  const Belief* pose = c.beliefs->find("robot_pose");
  if (!c.beliefs->world_frame_known() || !pose || pose->type != BeliefType::Pose || pose->flat_sigma().size() != 9) return false;
  const Eigen::Matrix3d cov = pose->sigma<beliefs::PoseCovariance>().covariance;
  return std::sqrt(std::max(cov(0, 0), cov(1, 1))) > c.config.lost_sigma_m;
}
WPCA_SKILL("localized") {
  static auto make(SkillContext& c) {
    return [&c]() { return (flag(c, "ever_localized") != 0.0 || c.beliefs->world_frame_known()) && !pose_lost(c); };
  }
};
WPCA_SKILL("lost") {
  static auto make(SkillContext& c) {
    return [&c]() { return pose_lost(c); };
  }
};
WPCA_SKILL("floor_found") {
  // Belief 9 holds the id of a plane belief.
  static auto make(SkillContext& c) {
    return [&c]() {
      const double id = flag(c, "floor");
      const Belief* plane = id > 0 ? c.beliefs->find(static_cast<beliefs::BeliefId>(id)) : nullptr;
      return plane != nullptr && plane->type == BeliefType::Plane;
    };
  }
};
WPCA_SKILL("find_floor") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::FindFloor));
      return Action{};
    };
  }
};
WPCA_SKILL("uncertain") {
  static auto make(SkillContext& c) {
    return [&c](const BeliefRef& ref) -> Expected<bool> {
      const Belief* b = find_belief(c, ref.name);
      if (!b) return Error{ErrorCode::NotFound, fmt::format("uncertain({}): no belief of that name", ref.name)};
      return beliefs::BeliefStore::uncertainty_level(*b) > c.config.known_threshold;
    };
  }
};
WPCA_SKILL("known") {
  static auto make(SkillContext& c) {
    return [&c](const BeliefRef& ref) -> Expected<bool> {
      const Belief* b = find_belief(c, ref.name);
      if (!b) return Error{ErrorCode::NotFound, fmt::format("known({}): no belief of that name", ref.name)};
      return beliefs::BeliefStore::uncertainty_level(*b) <= c.config.known_threshold;
    };
  }
};
// How far the path ahead is known to be clear in the last frame: to the
// first obstacle in it, and no further than the floor is seen to go on. A
// wall nearer than the Kinect's minimum range (§3.4: 0.5-0.6 m) gives no
// depth at all, so "no obstacle seen" alone would call it clear.
double known_clear_m(const wp::WpSet& w) { return std::min(w.clear_ahead_m, w.floor_ahead_m); }

WPCA_SKILL("obstacle_ahead") {
  // The last depth frame shows something in the path nearer than
  // obstacle_distance_m (or shows the floor no further). Depth only: the bumper is bumped().
  static auto make(SkillContext& c) {
    return [&c]() { return c.percept && known_clear_m(*c.percept) < c.config.obstacle_distance_m; };
  }
};
WPCA_SKILL("bumped") {
  // The bumper stopped the last translation (§3.6.6).
  static auto make(SkillContext& c) {
    return [&c]() { return c.bumped_since_move; };
  }
};
WPCA_SKILL("avoid_obstacle") {
  // The reactive behaviour: back off.
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(translate(-c.config.backoff_m));
      return Action{};
    };
  }
};
WPCA_SKILL("terminate") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::Terminate));
      return Action{};
    };
  }
};
WPCA_SKILL("combine_wps") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::CombineWps));
      return Action{};
    };
  }
};
WPCA_SKILL("extend_wps") {
  static auto make(SkillContext& c) {
    return [&c]() {
      c.out.push_back(store_command(beliefs::StoreCommand::ExtendWps));
      return Action{};
    };
  }
};
WPCA_SKILL("jump_edge_ahead") {
  // §5.3: the floor ends (by more than `threshold`) before anything in the
  // path explains it, within the sensor's range.
  static auto make(SkillContext& c) {
    return [&c](Length threshold) -> Expected<bool> {
      if (!c.percept) return no_percept("jump_edge_ahead");
      const double explained = std::min(c.percept->clear_ahead_m, c.config.max_range_m);
      return c.percept->floor_ahead_m + threshold.metres < explained;
    };
  }
};
WPCA_SKILL("exists") {
  // Issue 21 §2: queries over the executor's copy of the store, with the
  // store's semantics (beliefs::query_beliefs).
  static auto make(SkillContext& c) {
    return [&c](const QueryRef& q) -> Expected<bool> {
      auto r = run_query(c, q, 1);
      if (!r) return r.error();
      return r->total_matches > 0;
    };
  }
};
WPCA_SKILL("count") {
  static auto make(SkillContext& c) {
    return [&c](const QueryRef& q) -> Expected<double> {
      auto r = run_query(c, q, 1);
      if (!r) return r.error();
      return static_cast<double>(r->total_matches);
    };
  }
};
WPCA_SKILL("nearest") {
  // The match nearest the robot (nearness); the lowest id of equally near
  // ones. Matches that are no target (not a plane, cylinder, point or
  // corner) are passed over. As "#<id>", for the target skills.
  static auto make(SkillContext& c) {
    return [&c](const QueryRef& q) -> Expected<BeliefRef> {
      auto r = run_query(c, q, 0);
      if (!r) return r.error();
      const Eigen::Isometry3d T = robot_T_store(c);
      const Belief* best = nullptr;
      double best_d = std::numeric_limits<double>::infinity();
      for (const Belief& b : r->matches) {
        const auto d = nearness(b, T);
        if (d && (!best || *d < best_d)) best = &b, best_d = *d;
      }
      if (!best) {
        if (r->total_matches == 0) return Error{ErrorCode::NotFound, fmt::format("nearest({}): no belief matches", q.text)};
        return Error{ErrorCode::NotFound,
                     fmt::format("nearest({}): no belief matches that is a plane, cylinder, point or corner ({} other)", q.text, r->total_matches)};
      }
      return BeliefRef{fmt::format("#{}", best->id)};
    };
  }
};
WPCA_SKILL("fail") {
  // Issue 21 §3: the plan fails here, saying why: its `on failure` handler
  // takes over, else the intention fails (never a silent `done`).
  static auto make(SkillContext&) {
    return [](const std::string& reason) -> Expected<Action> { return Error{ErrorCode::Invalid, reason}; };
  }
};
WPCA_SKILL("clear_ahead") {
  // The free path ahead from depth (perception's corridor of the robot's
  // width, PerceptionConfig::path_half_width_m); infinite: nothing in the way.
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Length> {
      // No frame yet: nothing seen in the way (as obstacle_ahead()), so that a
      // goal's `when clear_ahead() < ...` holds no earlier than the first frame.
      return Length{c.percept ? known_clear_m(*c.percept) : std::numeric_limits<double>::infinity()};
    };
  }
};
WPCA_SKILL("pose_x") {
  static auto make(SkillContext& c) {
    return [&c]() { return Length{robot_T_store(c).inverse().translation().x()}; };
  }
};
WPCA_SKILL("pose_y") {
  static auto make(SkillContext& c) {
    return [&c]() { return Length{robot_T_store(c).inverse().translation().y()}; };
  }
};
WPCA_SKILL("pose_heading") {
  static auto make(SkillContext& c) {
    return [&c]() { return Angle{yaw_of(robot_T_store(c).inverse())}; };
  }
};
WPCA_SKILL("drive_to") {
  // Straight to a point of the store's frame (no path planning: issue 24):
  // turn towards it, then drive the distance. Already there (within
  // arrive_tolerance_m): no cycle, the plan goes on.
  static auto make(SkillContext& c) {
    return [&c](Length x, Length y) -> Expected<Action> {
      const Eigen::Isometry3d robot_T = robot_T_store(c);
      const Eigen::Isometry3d store_T_robot = robot_T.inverse();
      Eigen::Vector3d v = robot_T * Eigen::Vector3d(x.metres, y.metres, store_T_robot.translation().z());
      v.z() = 0;
      if (!std::isfinite(v.x()) || !std::isfinite(v.y())) return Error{ErrorCode::Invalid, "drive_to(): the point is not finite"};
      if (horizontal(v) < c.config.arrive_tolerance_m) return Action{};
      // A point behind is reached backwards: no half turn (each turn costs heading).
      const double ahead = bearing(v), behind = std::remainder(ahead + M_PI, 2 * M_PI);
      const bool back = std::abs(behind) < std::abs(ahead);
      c.out.push_back(rotate(back ? behind : ahead));
      c.out.push_back(translate(back ? -horizontal(v) : horizontal(v)));
      return Action{};
    };
  }
};
WPCA_SKILL("turn_towards") {
  static auto make(SkillContext& c) {
    return [&c](Length x, Length y) -> Expected<Action> {
      const Eigen::Isometry3d robot_T = robot_T_store(c);
      Eigen::Vector3d v = robot_T * Eigen::Vector3d(x.metres, y.metres, robot_T.inverse().translation().z());
      v.z() = 0;
      if (!std::isfinite(v.x()) || !std::isfinite(v.y())) return Error{ErrorCode::Invalid, "turn_towards(): the point is not finite"};
      if (horizontal(v) < c.config.arrive_tolerance_m) return Action{};  // underfoot: no direction to face
      c.out.push_back(rotate(bearing(v)));
      return Action{};
    };
  }
};
WPCA_SKILL("turn_to") {
  static auto make(SkillContext& c) {
    return [&c](Angle heading) -> Expected<Action> {
      auto turn = turn_to_heading(c, heading, "turn_to");
      if (!turn) return turn.error();
      c.out.push_back(rotate(*turn));
      return Action{};
    };
  }
};
WPCA_SKILL("heading_to") {
  static auto make(SkillContext& c) {
    return [&c](Angle heading) -> Expected<Angle> {
      auto turn = turn_to_heading(c, heading, "heading_to");
      if (!turn) return turn.error();
      return Angle{*turn};
    };
  }
};
// --- floor mapping (§5.3) ------------------------------------------------------
WPCA_SKILL("clean_floor") {
  static auto make(SkillContext& c) {
    return [&c]() { return c.percept && c.percept->floor >= 0; };
  }
};
WPCA_SKILL("floor_points") {
  static auto make(SkillContext& c) {
    return [&c]() { return c.percept ? static_cast<double>(c.percept->floor_scan.floor_xy.size()) : 0.0; };
  }
};
WPCA_SKILL("floor_boundary") {
  static auto make(SkillContext& c) {
    return [&c]() {
      if (!c.percept) return 0.0;
      double n = 0;
      for (const auto& e : c.percept->floor_scan.boundary) n += e.obstacle ? 1.0 : 0.0;
      return n;
    };
  }
};
FloorMappingConfig mapping_config(const SkillConfig& s) {
  FloorMappingConfig m;
  m.standoff_m = s.standoff_m;
  for (const auto& w : s.virtual_walls) m.virtual_walls.emplace_back(Eigen::Vector2d(w[0], w[1]), Eigen::Vector2d(w[2], w[3]));
  return m;
}
WPCA_SKILL("next_point") {
  // No cycle of its own: it decides where the action set goes (next_x,
  // next_y, next_heading), from the last frame and the pose belief.
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Action> {
      if (!c.percept) return Error{ErrorCode::NotFound, "next_point(): no frame yet (take_data first)"};
      if (!c.beliefs->world_frame_known()) return Error{ErrorCode::NotFound, "next_point(): the world frame is not known yet (floor mapping starts at it, §5.3)"};
      const Eigen::Isometry3d world_T_robot = robot_T_store(c).inverse();
      auto& m = c.mapping;
      // The first trace starts at the edge nearest the world origin (§5.3.2.4).
      auto next = find_next_point(c.percept->floor_scan, world_T_robot, m.points == 0 ? Eigen::Vector2d::Zero() : m.last, mapping_config(c.config));
      if (!next) return next.error();
      if (m.points > 0 && (next->point - m.last).norm() < mapping_config(c.config).min_progress_m)
        return Error{ErrorCode::NotFound, fmt::format("next_point(): the boundary beyond ({:.2f}, {:.2f}) is out of view (the trace ends {:.2f} m on)",
                                                      m.last.x(), m.last.y(), (next->point - m.last).norm())};
      const Eigen::Vector2d robot = world_T_robot.translation().head<2>();
      const Eigen::Vector2d along = next->point - next->from;
      if (m.points == 0) {
        m.first = next->point, m.travelled_m = 0, m.turned_rad = 0;
      } else {
        m.travelled_m += (robot - m.robot_at_last).norm();
        const Eigen::Vector2d before = m.next->point - m.next->from;
        m.turned_rad += std::remainder(std::atan2(along.y(), along.x()) - std::atan2(before.y(), before.x()), 2 * M_PI);
      }
      m.robot_at_last = robot;
      m.last = next->point;
      m.next = *next;
      ++m.points;
      c.notes.push_back(fmt::format("next point {}: ({:.2f}, {:.2f}) after {} boundary edges; stand at ({:.2f}, {:.2f}); {:.1f} m driven, the boundary "
                                    "turned {:.0f} deg since the first",
                                    m.points, next->point.x(), next->point.y(), next->traced, next->stand.x(), next->stand.y(), m.travelled_m,
                                    m.turned_rad * 180 / M_PI));
      return Action{};
    };
  }
};
Expected<const NextPoint*> current_next(const SkillContext& c, std::string_view skill) {
  if (!c.mapping.next) return Error{ErrorCode::NotFound, fmt::format("{}(): no next point yet (next_point() first)", skill)};
  return &*c.mapping.next;
}
WPCA_SKILL("next_x") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Length> {
      auto n = current_next(c, "next_x");
      if (!n) return n.error();
      return Length{(*n)->stand.x()};
    };
  }
};
WPCA_SKILL("next_y") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Length> {
      auto n = current_next(c, "next_y");
      if (!n) return n.error();
      return Length{(*n)->stand.y()};
    };
  }
};
WPCA_SKILL("next_distance") {
  // The straight line to p2 may cross furniture the boundary trace did not
  // see (a cluttered office, §5.1.2): the robot drives only as far as the
  // last frame saw its path free, less the back-off distance.
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Length> {
      auto n = current_next(c, "next_distance");
      if (!n) return n.error();
      const Eigen::Vector3d v = robot_T_store(c) * Eigen::Vector3d((*n)->stand.x(), (*n)->stand.y(), 0.0);
      double d = std::max(0.0, v.y());  // ahead, after turn_towards
      if (c.percept) d = std::min(d, std::max(0.0, known_clear_m(*c.percept) - c.config.backoff_m));
      return Length{d};
    };
  }
};
WPCA_SKILL("next_heading") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Angle> {
      auto n = current_next(c, "next_heading");
      if (!n) return n.error();
      return Angle{(*n)->face_yaw_rad};
    };
  }
};
WPCA_SKILL("near_start") {
  static auto make(SkillContext& c) {
    return [&c]() {
      const FloorMappingConfig m = mapping_config(c.config);
      auto& s = c.mapping;
      // A lap: back near the first next point with the boundary turned once round.
      if (s.lap_closed) return true;
      s.lap_closed = s.points >= m.min_points && s.travelled_m >= m.min_travel_m && s.turned_rad <= -m.lap_turn_rad &&
                     (s.last - s.first).norm() <= m.near_start_m;
      if (s.lap_closed) {
        c.notes.push_back(fmt::format("floor mapping: the lap is closed: next point {} is {:.2f} m from the first after {:.1f} m", s.points,
                                      (s.last - s.first).norm(), s.travelled_m));
      } else if (s.points >= m.give_up_points || s.turned_rad <= -m.give_up_turn_rad) {
        s.lap_closed = s.lap_given_up = true;
        c.notes.push_back(fmt::format("floor mapping: the lap is given up after {} next points and {:.0f} deg of boundary without coming back near the "
                                      "first (an island?); views of the floor not mapped yet follow",
                                      s.points, s.turned_rad * 180 / M_PI));
      }
      return s.lap_closed;
    };
  }
};
WPCA_SKILL("unmapped_floor") {
  static auto make(SkillContext& c) {
    return [&c]() {
      const FloorMappingConfig m = mapping_config(c.config);
      auto& s = c.mapping;
      s.view.reset();
      if (!s.lap_closed || s.mapped) return false;
      if (s.views >= m.max_views) {
        c.notes.push_back(fmt::format("floor mapping: {} views after the lap; done", s.views));
        s.mapped = true;
        return false;
      }
      auto view = find_next_view(s.floor_map, robot_T_store(c).inverse(), s.tried, m);
      if (!view) {
        c.notes.push_back(fmt::format("floor mapping: {} after {} view(s) after the lap; done", view.error().message, s.views));
        s.mapped = true;
        return false;
      }
      s.view = *view;
      return true;
    };
  }
};
WPCA_SKILL("next_view") {
  static auto make(SkillContext& c) {
    return [&c]() -> Expected<Action> {
      auto& s = c.mapping;
      if (!s.view) return Error{ErrorCode::NotFound, "next_view(): no view chosen (guard it with unmapped_floor())"};
      const FloorMappingConfig m = mapping_config(c.config);
      for (auto k : view_cells(s.floor_map, *s.view, m)) s.tried.insert(k);
      ++s.views;
      c.notes.push_back(fmt::format("view {} after the lap: stand at ({:.2f}, {:.2f}), look at {:.0f} deg: {:.2f} m2 of unmapped floor in view", s.views,
                                    s.view->stand.x(), s.view->stand.y(), s.view->face_yaw_rad * 180 / M_PI,
                                    static_cast<double>(s.view->traced) * s.floor_map.cell_m() * s.floor_map.cell_m()));
      s.next = *s.view;
      s.view.reset();
      return Action{};
    };
  }
};
WPCA_SKILL("floor_mapped") {
  static auto make(SkillContext& c) {
    return [&c]() { return c.mapping.mapped; };
  }
};
#undef WPCA_SKILL

template <std::size_t I>
Expected<std::monostate> bind_one(lang::SkillRegistry& registry, SkillContext& context) {
  return registry.bind(kStandardSkillNames[I], Impl<I>::make(context));
}

}  // namespace

void observe_floor(SkillContext& context, const CycleResult& result) {
  if (!result.percept || result.lost || !result.world_frame_known || !context.beliefs || !context.beliefs->world_frame_known()) return;
  if (result.percept->floor_scan.empty()) return;
  context.mapping.floor_map.integrate(robot_T_store(context).inverse(), result.percept->floor_scan);
}

Expected<std::monostate> bind_standard_skills(lang::SkillRegistry& registry, SkillContext& context) {
  Expected<std::monostate> result = std::monostate{};
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((result = result ? bind_one<I>(registry, context) : result), ...);
  }(std::make_index_sequence<kStandardSkillCount>{});
  if (!result) return result;
  if (auto unbound = registry.unbound(); !unbound.empty())
    return Error{ErrorCode::Internal, fmt::format("skills without an implementation: {}", fmt::join(unbound, ", "))};
  return std::monostate{};
}

}  // namespace wpca::executor
