// The standard skills (wplang/standard_skills.hpp), each bound to its
// implementation: conditions over the beliefs and the last percept, actions
// that queue the cycles a plan step asks for (thesis §3.6.7, §3.6.8, §5.3).
#include <cmath>
#include <limits>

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

// A plane named by a PlaneRef: "percept:<i>" (the last WP set) or a belief id "<id>".
Expected<std::optional<wp::Plane>> resolve_plane(const SkillContext& c, const PlaneRef& ref, std::string_view skill) {
  if (ref.name.empty()) return std::optional<wp::Plane>{};  // "no plane in view"
  if (ref.name.rfind(kPerceptPrefix, 0) == 0) {
    if (!c.percept) return no_percept(skill);
    const std::size_t i = std::stoul(ref.name.substr(std::char_traits<char>::length(kPerceptPrefix)));
    if (i >= c.percept->planes.size())
      return Error{ErrorCode::NotFound, fmt::format("{}: plane '{}' is not in the last percept ({} planes)", skill, ref.name, c.percept->planes.size())};
    return std::optional<wp::Plane>(c.percept->planes[i]);
  }
  return Error{ErrorCode::NotFound, fmt::format("{}: '{}' names no plane (expected one from largest_plane())", skill, ref.name)};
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

const Belief* belief_named(const SkillContext& c, const BeliefRef& ref) { return c.beliefs->find(ref.name); }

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
  // §3.6.7 state 1: the robot's Y axis perpendicular to the plane. With no
  // plane in view it turns by search_turn_rad and looks again.
  static auto make(SkillContext& c) {
    return [&c](const PlaneRef& target) -> Expected<Action> {
      auto p = resolve_plane(c, target, "rotate_to");
      if (!p) return p.error();
      c.out.push_back(rotate(*p ? facing_angle(**p) : c.config.search_turn_rad));
      return Action{};
    };
  }
};
WPCA_SKILL("translate_to") {
  // Up to the stand-off distance (§5.3: 1.5 m) along +Y; nothing in view: no move;
  // beyond the sensor's range: one wall step.
  static auto make(SkillContext& c) {
    return [&c](const PlaneRef& target) -> Expected<Action> {
      auto p = resolve_plane(c, target, "translate_to");
      if (!p) return p.error();
      double d = 0.0;
      if (*p) {
        // The same range cap as distance_to_wall(): a plane running almost
        // parallel to the heading meets +Y far beyond what the Kinect can
        // vouch for (§3.4: 4.5 m); then one wall_step_m and look again.
        const double t = ahead_distance(**p);
        if (std::isfinite(t)) d = t > c.config.max_range_m ? c.config.wall_step_m : std::max(0.0, t - c.config.standoff_m);
      }
      c.out.push_back(translate(d));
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
    return [&c](const PlaneRef& target) -> Expected<Length> {
      auto p = resolve_plane(c, target, "distance_to");
      if (!p) return p.error();
      return Length{*p ? std::abs((*p)->offset_m) : 0.0};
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
WPCA_SKILL("localized") {
  static auto make(SkillContext& c) {
    return [&c]() { return flag(c, "ever_localized") != 0.0 || c.beliefs->world_frame_known(); };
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
      const Belief* b = belief_named(c, ref);
      if (!b) return Error{ErrorCode::NotFound, fmt::format("uncertain({}): no belief of that name", ref.name)};
      return beliefs::BeliefStore::uncertainty_level(*b) > c.config.known_threshold;
    };
  }
};
WPCA_SKILL("known") {
  static auto make(SkillContext& c) {
    return [&c](const BeliefRef& ref) -> Expected<bool> {
      const Belief* b = belief_named(c, ref);
      if (!b) return Error{ErrorCode::NotFound, fmt::format("known({}): no belief of that name", ref.name)};
      return beliefs::BeliefStore::uncertainty_level(*b) <= c.config.known_threshold;
    };
  }
};
WPCA_SKILL("obstacle_ahead") {
  // The reactive check (§3.6.6): the bumper fired, or the last frame shows
  // something in the path nearer than obstacle_distance_m.
  static auto make(SkillContext& c) {
    return [&c]() { return c.last_bumped || (c.percept && c.percept->clear_ahead_m < c.config.obstacle_distance_m); };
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
#undef WPCA_SKILL

template <std::size_t I>
Expected<std::monostate> bind_one(lang::SkillRegistry& registry, SkillContext& context) {
  return registry.bind(kStandardSkillNames[I], Impl<I>::make(context));
}

}  // namespace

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
