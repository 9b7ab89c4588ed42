#pragma once
// What the skills read and write during one decision (src/skills.cpp).
#include <optional>
#include <vector>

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
  SkillConfig config;
};

// Binds every standard skill (standard_skills.hpp) to its implementation
// over `context`; a skill without one does not compile.
[[nodiscard]] Expected<std::monostate> bind_standard_skills(lang::SkillRegistry& registry, SkillContext& context);

}  // namespace wpca::executor
