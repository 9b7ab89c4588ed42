#pragma once
// Internal to the checker (sema*.cpp): the Checker class and the value
// predicates its passes share. Not installed; include only from wplang/src.

#include <map>
#include <string>
#include <vector>

#include "wpca/wplang/ast.hpp"
#include "wpca/wplang/schema.hpp"
#include "wpca/wplang/skills.hpp"
#include "wpca/wplang/source.hpp"

namespace wpca::lang::sema_detail {

// "the length '2 m'": what a value is, for diagnostics.
std::string describe_value(const Value& v);

Unit effective_unit(const Value& item, Unit outer);
bool all_items(const Value& v, std::size_t min, std::size_t max, bool (*ok)(const Value&, Unit));
bool plain_number(const Value& i, Unit outer);
bool length_number(const Value& i, Unit outer);
bool angle_number(const Value& i, Unit outer);
bool unit_number(const Value& i, Unit outer);
bool uncertainty_item(const Value& i, Unit);
bool point_tuple(const Value& i, Unit outer);
bool colour_tuple(const Value& i, Unit);

// One checker per program; its passes live in sema.cpp (names, beliefs),
// sema_wps.cpp (groups, annotations), sema_values.cpp (value types, poses),
// sema_schemas.cpp (robots and worlds, against schema.hpp) and sema_plans.cpp
// (plans, conditions, skill calls).
class Checker {
 public:
  Checker(const Program& program, const SkillManifest& skills, DiagnosticSink& sink)
      : program_(program), skills_(skills), sink_(sink) {}

  void run();
  void wp(const WpExpr& wp);
  bool value(const Value& v, PropertyType t, const std::string& what);

 private:
  void names();
  void group(const WpGroup& g);
  void annotations(const WpGroup& g);
  void belief(const Decl& d, const BeliefDecl& b);
  void components(const std::string& owner, const std::vector<Component>& list, bool robot);
  void plan(const Decl& d, const PlanDecl& p);
  void condition(const Expr& e);
  // top_level: `e` is the where or a conjunct of its top-level `and` (where nearest_to may stand).
  void query_condition(const Expr& e, bool top_level = true);
  void query_point_argument(const Value& call);
  // Checks a skill call; returns the skill's return type ("" when unknown).
  std::string call(const Value& call);
  std::string argument_type(const Value& arg);
  std::string arithmetic_type(const Value& arith);
  void actuator_on_robot(const Action& trace);
  // A plan called as an action (issue 21 §3): its arguments against its parameters.
  void plan_call(const Value& call, const Decl& callee);
  void plan_calls_cycle();
  bool pose(const Value& v);
  // Follows pose references (robot.component.property); reports a cycle once.
  bool pose_cycle(const std::string& ref, const SourceRange& at);
  const Value* pose_target(const std::string& ref) const;
  std::vector<std::string> pose_references(const std::string& ref) const;
  const Decl* lookup(const std::string& name) const {
    auto it = decls_.find(name);
    return it == decls_.end() ? nullptr : it->second;
  }

  const Program& program_;
  const SkillManifest& skills_;
  DiagnosticSink& sink_;
  std::map<std::string, const Decl*> decls_;
  std::map<std::string, std::string> lets_;  // the plan being checked: its `let` names and their types
  enum class PoseState { Acyclic, Cyclic };
  std::map<std::string, PoseState> pose_states_;
};

}  // namespace wpca::lang::sema_detail
