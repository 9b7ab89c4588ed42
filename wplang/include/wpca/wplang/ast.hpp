#pragma once
// The AST of the WP language: small value types (DESIGN.md §4, docs/language.md).
// A WP expression is an immutable list of groups, read left to right
// (A ≀ B ≀ C = (A ≀ B) ≀ C); the rightmost group is the root of its tree.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "wpca/core/units.hpp"
#include "wpca/wplang/source.hpp"

namespace wpca::lang {

// The unit enum is core's (SI conversion: wpca/core/units.hpp).
using Unit = units::Unit;

struct WpExpr;
struct Expr;

// A literal or reference in a property, annotation, argument or condition.
struct Value {
  enum class Kind {
    Number,  // number (+ unit)
    Bool,    // flag
    Inf,     // inf
    String,  // text
    Name,    // text: identifier or dotted path a.b.c
    Tuple,   // (items) + unit applied to every item
    List,    // [items] + unit
    Size,    // items[0] x items[1]
    Call,    // text(items)
    Chain,   // items[0] then items[1] then ...
    Wp,      // wp[0]
    Arith,   // items[0] text items[1], text one of + - * / (plan arguments and comparisons)
  };
  Kind kind = Kind::Number;
  double number = 0.0;
  bool flag = false;
  Unit unit = Unit::None;
  std::string text;
  std::vector<Value> items;
  std::vector<WpExpr> wp;  // exactly one element when kind == Wp
  std::vector<Expr> where;  // Wp: an inline query's `where` condition (none or one)
  SourceRange range;

  bool operator==(const Value&) const;
};

struct Annotation {
  std::string key;
  Value value;
  SourceRange range;
  bool operator==(const Annotation&) const = default;
};

enum class GroupKind {
  Identity,           // e
  Translation,        // R
  Translation2,       // R2
  Cyclic,             // Zn
  Rotation,           // O
  FiniteTranslation,  // T (§2.1.1)
  Product,            // [A x B x ...]
};

struct WpGroup {
  GroupKind kind = GroupKind::Identity;
  std::string digits;             // Cyclic: the order as written (checked by sema)
  std::vector<WpGroup> factors;   // Product
  std::string tag;                // Z2:Ref, Z2:Rot
  std::vector<Annotation> annotations;
  SourceRange range;
  bool operator==(const WpGroup&) const = default;

  [[nodiscard]] const Annotation* find(const std::string& key) const {
    for (const auto& a : annotations)
      if (a.key == key) return &a;
    return nullptr;
  }
};

struct WpExpr {
  std::vector<WpGroup> groups;  // at least one
  SourceRange range;
  bool operator==(const WpExpr&) const = default;
};

// Conditions of plans, goals and queries.
struct Expr {
  enum class Kind { Value, Not, And, Or, Compare };
  Kind kind = Kind::Value;
  std::vector<Value> operands;  // Value: [a call]; Compare: [lhs, rhs]
  std::string op;               // Compare: < <= > >= == != perp parallel
  std::vector<Expr> args;       // Not: 1, And/Or: 2 or more (flattened: a and b and c is one And)
  std::uint32_t depth = 1;      // nesting depth of not/and/or (the parser bounds it)
  SourceRange range;
  // Structure only: `depth` is derived from it.
  bool operator==(const Expr& o) const { return kind == o.kind && operands == o.operands && op == o.op && args == o.args; }

  [[nodiscard]] const Value& value() const { return operands.at(0); }
  [[nodiscard]] const Value& lhs() const { return operands.at(0); }
  [[nodiscard]] const Value& rhs() const { return operands.at(1); }
};

inline bool Value::operator==(const Value& o) const {
  return kind == o.kind && number == o.number && flag == o.flag && unit == o.unit && text == o.text &&
         items == o.items && wp == o.wp && where == o.where;
}

struct Action {
  // Call: a skill, or a plan (which runs to its end before the next action);
  // Repeat: `repeat N { actions }`, the actions N times in a row.
  enum class Kind { Call, Trace, Repeat };
  Kind kind = Kind::Call;
  Value call;  // Call: a Value of kind Call; Repeat: the count
  std::vector<WpExpr> wp;  // Trace: exactly one, or none when `shape` names a declared shape
  std::string shape;       // Trace: `trace NAME with ...`
  SourceRange shape_range;
  std::string actuator;    // Trace: base, camera, arm
  std::vector<Action> body;  // Repeat
  SourceRange range;
  bool operator==(const Action&) const = default;
};

struct Branch {
  std::vector<Action> actions;
  std::string target;  // a state name or "done"
  SourceRange target_range;
  SourceRange range;
  bool operator==(const Branch&) const = default;
};

struct Guard {
  Expr condition;
  Branch branch;
  bool operator==(const Guard&) const = default;
};

// `timeout 5 s -> s9` or `timeout 8 cycles -> s9` after a state's body.
struct Timeout {
  Value limit;
  std::string unit;  // "s" or "cycles" (checked by sema)
  SourceRange unit_range;
  std::string target;
  SourceRange target_range;
  SourceRange range;
  bool operator==(const Timeout&) const = default;
};

struct State {
  std::string name;
  std::vector<Guard> guards;  // if ... else if ...
  Branch otherwise;
  std::optional<Timeout> timeout;
  SourceRange range;
  bool operator==(const State&) const = default;
};

struct Property {
  std::string key;
  Value value;
  SourceRange range;
  bool operator==(const Property&) const = default;
};

// A robot component (base, sensor, camera, arm) or a world item (room, box, ...).
struct Component {
  std::string kind;
  std::string name;
  std::string type;  // empty when not given
  std::vector<Property> properties;
  SourceRange range;
  bool operator==(const Component&) const = default;

  [[nodiscard]] const Property* find(const std::string& key) const {
    for (const auto& p : properties)
      if (p.key == key) return &p;
    return nullptr;
  }
};

// `import "robots/symmbot.wp";` (a path relative to the importing file).
struct ImportDecl {
  std::string path;
  SourceRange path_range;
  bool operator==(const ImportDecl&) const = default;
};
struct ShapeDecl {
  WpExpr wp;
  bool operator==(const ShapeDecl&) const = default;
};
struct WpcsDecl {
  std::string text;
  SourceRange text_range;
  bool operator==(const WpcsDecl&) const = default;
};
struct QueryDecl {
  WpExpr wp;
  Expr where;
  bool operator==(const QueryDecl&) const = default;
};
struct BeliefDecl {
  std::string type;
  SourceRange type_range;
  Value value;
  std::optional<Value> uncertainty;
  bool operator==(const BeliefDecl&) const = default;
};
struct RobotDecl {
  std::vector<Component> components;
  bool operator==(const RobotDecl&) const = default;
};
// `let NAME = VALUE;` in a plan (issue 21 §1): a name for a value, used in
// its states' arguments and conditions (evaluated where used, each time).
struct Binding {
  std::string name;
  SourceRange name_range;
  Value value;
  SourceRange range;
  bool operator==(const Binding&) const = default;
};

// `plan approach(standoff: length = 1 m)`.
struct Param {
  std::string name;
  SourceRange name_range;
  std::string type;  // length, angle, number, bool, belief (checked by sema)
  SourceRange type_range;
  std::optional<Value> fallback;
  SourceRange range;
  bool operator==(const Param&) const = default;
};

// `on bump -> s;`, `on failure -> s;`, `on preempt -> resume;` (or a state).
struct Handler {
  std::string event;
  SourceRange event_range;
  std::string target;
  SourceRange target_range;
  SourceRange range;
  bool operator==(const Handler&) const = default;
};

struct PlanDecl {
  std::vector<Param> params;
  std::optional<Value> priority;
  std::vector<Binding> lets;
  std::vector<Handler> handlers;
  bool urgent = false;
  std::vector<SourceRange> urgent_ranges;  // every `urgent;` (a second one is reported)
  std::optional<Expr> when;
  std::vector<State> states;
  // A second `priority` or `when` (an error): kept so that sema reports it
  // and the rest of the file is still checked.
  std::vector<Value> repeated_priorities;
  std::vector<Expr> repeated_whens;
  bool operator==(const PlanDecl&) const = default;
};
struct GoalDecl {
  Value priority;
  std::string plan;
  SourceRange plan_range;
  std::optional<Expr> when;
  bool operator==(const GoalDecl&) const = default;
};
struct WorldDecl {
  std::vector<Component> items;
  bool operator==(const WorldDecl&) const = default;
};

using DeclBody = std::variant<ImportDecl, ShapeDecl, WpcsDecl, QueryDecl, BeliefDecl, RobotDecl, PlanDecl, GoalDecl, WorldDecl>;

struct Decl {
  std::string name;
  SourceRange name_range;
  SourceRange range;
  DeclBody body;
  // Declared in an imported file (printed and summarised with that file, not this one).
  bool imported = false;
  bool operator==(const Decl&) const = default;

  [[nodiscard]] const char* keyword() const;
};

struct Program {
  std::vector<Decl> decls;
  bool operator==(const Program&) const = default;
};

// What `wpc -e TEXT` compiles: one WP expression, or one WPCS string.
struct ExprUnit {
  std::optional<WpExpr> wp;
  std::optional<std::string> wpcs;
  SourceRange range;
  bool operator==(const ExprUnit&) const = default;
};

}  // namespace wpca::lang
