#pragma once
// What the skills read and write during one decision (src/skills.cpp).
#include <optional>
#include <string>
#include <vector>

#include "floor_mapping.hpp"
#include "wpca/executor/executor.hpp"
#include "wpca/wplang/skill_registry.hpp"

namespace wpca::executor {

struct SkillContext {
  const BeliefView* beliefs = nullptr;
  std::optional<wp::WpSet> percept;  // the last take_data's WP set (robot frame)
  bool last_bumped = false;                  // the last translation hit something
  // bumped(): the last plan translation hit something, and the robot has not
  // moved for the plan since (the reactive back-off does not count).
  bool bumped_since_move = false;
  std::vector<Command> out;                  // action skills append the cycles they ask for
  std::vector<std::string> notes;            // progress lines for the cycle's report (CycleReport::events)
  SkillConfig config;
  // Floor mapping (§5.3): the first next point (near_start's), the last one
  // (where the next trace starts), and how far the robot went in between.
  struct Mapping {
    std::size_t points = 0;
    Eigen::Vector2d first = Eigen::Vector2d::Zero(), last = Eigen::Vector2d::Zero();
    Eigen::Vector2d robot_at_last = Eigen::Vector2d::Zero();
    double travelled_m = 0.0;
    // The boundary's direction turns by -360° over one lap of a room followed
    // on the left (clockwise seen from above): the sum of its turns between
    // next points, each in -180..180°.
    double turned_rad = 0.0;
    std::optional<NextPoint> next;
    bool lap_closed = false;  // near_start() held once
    bool lap_given_up = false;  // ... because the lap was given up (FloorMappingConfig::give_up_turn_rad)
    // After the lap: the floor map of every frame at its localized pose (the
    // store keeps the same one; this is the executor's view of it, as
    // BeliefView is of the beliefs), the views taken and what they counted.
    mapping::FloorMap floor_map;
    TriedCells tried;
    std::size_t views = 0;
    std::optional<NextPoint> view;  // unmapped_floor()'s, for next_view()
    bool mapped = false;            // floor_mapped()
  };
  Mapping mapping;
};

// A take_data's frame into the floor mapping's map at the pose belief (once
// the world frame is known and the robot is not lost).
void observe_floor(SkillContext& context, const CycleResult& result);

// Binds every standard skill (standard_skills.hpp) to its implementation
// over `context`; a skill without one does not compile.
[[nodiscard]] Expected<std::monostate> bind_standard_skills(lang::SkillRegistry& registry, SkillContext& context);

}  // namespace wpca::executor
