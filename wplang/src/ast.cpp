#include <type_traits>

#include "wpca/wplang/ast.hpp"

namespace wpca::lang {

const char* Decl::keyword() const {
  return std::visit(
      [](const auto& body) -> const char* {
        using T = std::decay_t<decltype(body)>;
        if constexpr (std::is_same_v<T, ImportDecl>) return "import";
        if constexpr (std::is_same_v<T, ShapeDecl>) return "shape";
        if constexpr (std::is_same_v<T, WpcsDecl>) return "wpcs";
        if constexpr (std::is_same_v<T, QueryDecl>) return "query";
        if constexpr (std::is_same_v<T, BeliefDecl>) return "belief";
        if constexpr (std::is_same_v<T, RobotDecl>) return "robot";
        if constexpr (std::is_same_v<T, PlanDecl>) return "plan";
        if constexpr (std::is_same_v<T, GoalDecl>) return "goal";
        if constexpr (std::is_same_v<T, WorldDecl>) return "world";
        return "declaration";
      },
      body);
}

}  // namespace wpca::lang
