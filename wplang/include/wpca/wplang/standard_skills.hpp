#pragma once
// THE declarations of the standard skills: the one place that says which
// skills exist, their typed parameters, result and doc. wplang/skills.json
// is generated from this table (`cmake --build build --target update_skills_json`),
// and a test fails when the two differ. Implementations are bound to these
// declarations by the executor through SkillRegistry::bind.

#include <array>
#include <cstddef>
#include <string_view>
#include <tuple>
#include <vector>

#include "wpca/wplang/skill_types.hpp"

namespace wpca::lang::skill {

// In manifest order. Parameter names are what `wpc` prints in signatures.
inline constexpr std::tuple kStandardSkills{
    Def<Action()>{"take_data", {},
                "acquire a Kinect depth+RGB frame: action [1,0,0] (thesis §3.6.8.2)"},
    Def<Action(Angle)>{"rotate", {"angle"},
                "rotate in place: action [0,±dθ,0] (§3.6.8.1)"},
    Def<Action(Length)>{"translate", {"distance"},
                "drive straight: action [0,0,±d] (§3.6.8.1)"},
    Def<Action(TargetRef)>{"rotate_to", {"target"},
                "rotate so the robot's Y axis is perpendicular to the plane (§3.6.7 state 1), or faces a cylinder, point or corner"},
    Def<Action(TargetRef)>{"translate_to", {"target"},
                "drive straight ahead towards the target up to the stand-off distance (1.5 m)"},
    Def<Action()>{"nothing", {},
                "do nothing this cycle (§3.6.7 state 13)"},
    Def<bool()>{"corner_visible", {},
                "three orthogonal planes incl. the floor meet in view (Algorithms 5-6)"},
    Def<PlaneRef()>{"largest_plane", {},
                "the largest plane in view apart from the floor (none: rotate_to turns 45 deg and translate_to stays)"},
    Def<Length(TargetRef)>{"distance_to", {"target"},
                "distance from the robot to the target: a plane's offset, a cylinder's surface, a point's position (on the floor)"},
    Def<Length()>{"distance_to_wall", {},
                "how far to drive to the wall in front, up to the stand-off (§5.3: 1.5 m); 1 m when no wall is in range (§3.6.7 state 11)"},
    Def<Action()>{"forget_non_floor", {},
                "delete current WPs except the floor (§3.6.7 even states)"},
    Def<Action()>{"adopt_world_frame", {},
                "set the world frame and its uncertainty (§3.6.7 state 14, Algorithm 7)"},
    Def<Action()>{"set_plan_done", {},
                "set belief 12, plan done"},
    Def<bool()>{"localized", {},
                "belief 8: the robot has found the world frame, and is not lost()"},
    Def<bool()>{"lost", {},
                "the world frame is known but the pose belief's covariance says the robot is not where it believes (moved without odometry, §3.7: find the world frame again)"},
    Def<bool()>{"floor_found", {},
                "belief 9 points at a floor plane"},
    Def<Action()>{"find_floor", {},
                "pick the plane whose normal opposes gravity as the floor"},
    Def<bool(BeliefRef)>{"uncertain", {"belief"},
                "the belief's uncertainty is above its threshold"},
    Def<bool(BeliefRef)>{"known", {"belief"},
                "the belief's uncertainty is below its threshold"},
    Def<bool()>{"obstacle_ahead", {},
                "the last depth frame shows something in the robot's path nearer than 0.35 m, or the floor ending nearer (not the bumper: bumped())"},
    Def<bool()>{"bumped", {},
                "the bumper stopped the last translation"},
    Def<Action()>{"avoid_obstacle", {},
                "reactive behaviour"},
    Def<Action()>{"terminate", {},
                "belief 7: save the beliefs and stop"},
    Def<Action()>{"combine_wps", {},
                "belief 5: combine WPs into higher WPs"},
    Def<Action()>{"extend_wps", {},
                "belief 4: extend the WPs found so far"},
    Def<bool(Length)>{"jump_edge_ahead", {"threshold"},
                "floor boundary jump edge (§5.3, 0.15 m)"},
    Def<bool(QueryRef)>{"exists", {"query"},
                "some belief in the store matches the query (a declared query, or a WP pattern with where)"},
    Def<double(QueryRef)>{"count", {"query"},
                "how many beliefs in the store match the query"},
    Def<BeliefRef(QueryRef)>{"nearest", {"query"},
                "the matching belief nearest to the robot, for rotate_to, translate_to, distance_to and go_to (none matches: a skill error)"},
    Def<Action(TargetRef)>{"go_to", {"target"},
                "turn to face the target, then drive straight up to the stand-off distance (no path planning yet)"},
    Def<Action(std::string)>{"fail", {"reason"},
                "the plan fails here with this reason: its on failure handler takes over, else the intention fails"},
    Def<Length()>{"clear_ahead", {},
                "how far the path ahead is known clear in the last depth frame: to the first obstacle, at most as far as the floor is seen (inf: no frame yet)"},
    Def<Length()>{"pose_x", {},
                "the robot's x in the store's frame (the world frame once it is known, else odometry)"},
    Def<Length()>{"pose_y", {},
                "the robot's y in the store's frame (the world frame once it is known, else odometry)"},
    Def<Angle()>{"pose_heading", {},
                "the robot's heading (yaw) in the store's frame"},
    Def<Action(Length, Length)>{"drive_to", {"x", "y"},
                "turn towards the point (x, y) of the store's frame, then drive straight to it (no path planning yet)"},
    Def<Action(Length, Length)>{"turn_towards", {"x", "y"},
                "turn in place until the robot faces the point (x, y) of the store's frame"},
    Def<Action(Angle)>{"turn_to", {"heading"},
                "turn in place to this heading of the store's frame"},
    Def<Angle(Angle)>{"heading_to", {"heading"},
                "the turn (-180..180 deg, + counter-clockwise) from the robot's heading to this one"},
    // Floor mapping (thesis §5.3, examples/plans/map_floor.wp).
    Def<bool()>{"clean_floor", {},
                "the last frame has a floor, cleaned of the points other planes claimed (§5.3.2.1)"},
    Def<double()>{"floor_points", {},
                "how many 5 cm cells of floor the last frame saw (§5.3.2.2)"},
    Def<double()>{"floor_boundary", {},
                "how many edges of the last frame's floor boundary stand against a wall or an obstacle (§5.3.2.3, Algorithm 8)"},
    Def<Action()>{"next_point", {},
                "find the next point by left-wall following (§5.3.2.4) and where to stand to face it (§5.3.2.5, Eq. 5.2); fails if no boundary is in view"},
    Def<Length()>{"next_x", {},
                "x of where to stand for the next point (p2 of Eq. 5.2, stand-off 1.5 m)"},
    Def<Length()>{"next_y", {},
                "y of where to stand for the next point"},
    Def<Length()>{"next_distance", {},
                "how far to drive ahead towards where to stand: the distance to it, but short of the first obstacle or floor gap the last frame saw in the robot's path"},
    Def<Angle()>{"next_heading", {},
                "the heading at p2 that faces the next point, square to the boundary (θ2 of Eq. 5.5)"},
    Def<bool()>{"near_start", {},
                "the next point is back near the first one after a lap (§5.3.8), or the lap is given up (3 turns or 80 next points without: an island); once true it stays true"},
    Def<bool()>{"unmapped_floor", {},
                "after the lap: a view in straight reach shows floor the map does not know yet (behind furniture, the middle of a hall); false when none is worth a look (or 40 were taken)"},
    Def<Action()>{"next_view", {},
                "choose that view: next_x, next_y and next_heading become where to stand and which way to look; fails if there is none"},
    Def<bool()>{"floor_mapped", {},
                "the lap is closed and unmapped_floor() found no view left: the floor is mapped"}
};

inline constexpr std::size_t kStandardSkillCount = std::tuple_size_v<decltype(kStandardSkills)>;

// Their names, in the same order.
inline constexpr auto kStandardSkillNames = std::apply(
    [](const auto&... def) { return std::array<std::string_view, sizeof...(def)>{def.name...}; }, kStandardSkills);

// The index of the standard skill called `name`, or kStandardSkillCount.
constexpr std::size_t standard_index(std::string_view name) {
  for (std::size_t i = 0; i < kStandardSkillCount; ++i)
    if (kStandardSkillNames[i] == name) return i;
  return kStandardSkillCount;
}

namespace detail {
constexpr bool standard_names_are_unique() {
  for (std::size_t i = 0; i < kStandardSkillCount; ++i)
    if (kStandardSkillNames[i].empty() || standard_index(kStandardSkillNames[i]) != i) return false;
  return true;
}
}  // namespace detail
static_assert(detail::standard_names_are_unique(), "every standard skill needs a name of its own");

// The declaration of a standard skill, by name, at compile time.
template <Name N>
constexpr const auto& standard() {
  constexpr std::size_t index = standard_index(N.view());
  static_assert(index < kStandardSkillCount, "no standard skill of this name is declared (standard_skills.hpp)");
  return std::get<index < kStandardSkillCount ? index : 0>(kStandardSkills);
}

// The standard declarations as manifest entries, in order.
[[nodiscard]] std::vector<Skill> standard_skills();

}  // namespace wpca::lang::skill
