// Semantic analysis (docs/language.md §2-3). One pass per concern: names,
// WP attributes (Table 2.2, annotations), schemas, plans and skills.
#include "wpca/wplang/sema.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <type_traits>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"

namespace wpca::lang {

// ---------------------------------------------------------------- units ----

double si_scale(Unit unit) {
  switch (unit) {
    case Unit::Centimetre: return 0.01;
    case Unit::Millimetre: return 0.001;
    case Unit::Degree: return M_PI / 180.0;
    default: return 1.0;
  }
}
bool is_length(Unit u) { return u == Unit::Metre || u == Unit::Centimetre || u == Unit::Millimetre; }
bool is_angle(Unit u) { return u == Unit::Degree || u == Unit::Radian; }

std::optional<double> number_si(const Value& v, Unit outer) {
  if (v.kind == Value::Kind::Inf) return INFINITY;
  if (v.kind != Value::Kind::Number) return std::nullopt;
  return v.number * si_scale(v.unit != Unit::None ? v.unit : outer);
}

Unit collective_unit(const Value& v) {
  if (v.unit != Unit::None) return v.unit;
  Unit found = Unit::None;
  for (const auto& i : v.items) {
    if (i.kind != Value::Kind::Number || i.unit == Unit::None) continue;
    if (found != Unit::None && found != i.unit) return Unit::None;
    found = i.unit;
  }
  return found;
}

std::optional<std::uint64_t> cyclic_order(const std::string& digits) {
  if (digits.empty() || digits.size() > 7 || digits[0] == '0') return std::nullopt;
  const std::uint64_t n = std::stoull(digits);
  if (n < 1 || n > kMaxCyclicOrder) return std::nullopt;
  return n;
}

namespace {

// --------------------------------------------------------- value types ----

enum class Type {
  Number,       // plain number
  Integer,      // whole number >= 0
  Count,        // whole number >= 1
  PositiveLength,
  Probability,  // number in [0, 1]
  Length,
  Angle,
  LengthOrAngle,
  Direction,    // tuple of 2-3 plain numbers
  Point,        // tuple of 2-3 lengths
  Lengths,      // tuple of lengths (any count)
  Numbers,      // tuple of plain numbers (any count)
  Probabilities2,
  Range,        // [a, b] of lengths or angles
  LengthRange,  // [a, b] of lengths
  Points,       // list of points
  Colour,       // (r, g, b) in [0, 1]
  Colours,      // list of colours
  Size,         // a x b
  Pose,         // identity, a transform chain or a reference to one
  Name,
  Axis,         // x | y | z | direction
  Text,
  Texts,
  Bool,
  Wp,
  Uncertainty,  // number >= 0, inf, or a tuple of those
  Any,
};

const char* describe(Type t) {
  switch (t) {
    case Type::Number: return "a number";
    case Type::Integer: return "a whole number >= 0 (0, 1, 2, ...)";
    case Type::Count: return "a whole number >= 1 (1, 2, 3, ...)";
    case Type::PositiveLength: return "a length greater than zero (m, cm, mm)";
    case Type::Probability: return "a probability in [0, 1]";
    case Type::Length: return "a length (m, cm, mm)";
    case Type::Angle: return "an angle (deg, rad)";
    case Type::LengthOrAngle: return "a length or an angle";
    case Type::Direction: return "a direction vector like (0, 1)";
    case Type::Point: return "a point like (1, 2) m";
    case Type::Lengths: return "a tuple of lengths like (1.6, 0.8, 0.75) m";
    case Type::Numbers: return "a tuple of numbers";
    case Type::Probabilities2: return "a pair of probabilities (p_if_parent, p_if_not_parent)";
    case Type::Range: return "a range [a, b] of lengths or angles";
    case Type::LengthRange: return "a range [a, b] of lengths";
    case Type::Points: return "a list of points like [(0,0), (5,0), (5,4)] m";
    case Type::Colour: return "a colour (r, g, b) with components in [0, 1]";
    case Type::Colours: return "a list of colours";
    case Type::Size: return "a size like 512 x 424";
    case Type::Pose: return "a pose (identity, rot_x(a) then translate(x, y, z), or a reference)";
    case Type::Name: return "a name";
    case Type::Axis: return "an axis (x, y, z or a direction vector)";
    case Type::Text: return "a string";
    case Type::Texts: return "a list of strings";
    case Type::Bool: return "true or false";
    case Type::Wp: return "a WP expression";
    case Type::Uncertainty: return "an uncertainty (a number >= 0, inf, or a tuple of those)";
    case Type::Any: return "a value";
  }
  return "a value";
}

std::string describe_value(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Number:
      if (is_length(v.unit)) return fmt::format("the length '{}'", print(v));
      if (is_angle(v.unit)) return fmt::format("the angle '{}'", print(v));
      return fmt::format("the plain number '{}'", print(v));
    case Value::Kind::Bool: return fmt::format("'{}'", print(v));
    case Value::Kind::Inf: return "'inf'";
    case Value::Kind::String: return "a string";
    case Value::Kind::Name: return fmt::format("the name '{}'", v.text);
    case Value::Kind::Tuple: return fmt::format("the tuple '{}'", print(v));
    case Value::Kind::List: return fmt::format("the list '{}'", print(v));
    case Value::Kind::Size: return fmt::format("the size '{}'", print(v));
    case Value::Kind::Call: return fmt::format("the call '{}'", print(v));
    case Value::Kind::Chain: return fmt::format("the chain '{}'", print(v));
    case Value::Kind::Wp: return fmt::format("the WP '{}'", print(v));
  }
  return "a value";
}

Unit effective_unit(const Value& item, Unit outer) { return item.unit != Unit::None ? item.unit : outer; }

bool all_items(const Value& v, std::size_t min, std::size_t max, bool (*ok)(const Value&, Unit)) {
  if (v.items.size() < min || v.items.size() > max) return false;
  for (const auto& i : v.items)
    if (!ok(i, collective_unit(v))) return false;
  return true;
}

bool plain_number(const Value& i, Unit outer) { return i.kind == Value::Kind::Number && effective_unit(i, outer) == Unit::None; }
bool length_number(const Value& i, Unit outer) { return i.kind == Value::Kind::Number && is_length(effective_unit(i, outer)); }
bool angle_number(const Value& i, Unit outer) { return i.kind == Value::Kind::Number && is_angle(effective_unit(i, outer)); }
bool unit_number(const Value& i, Unit outer) {
  return plain_number(i, outer) && i.number >= 0.0 && i.number <= 1.0;
}
bool uncertainty_item(const Value& i, Unit) {
  return i.kind == Value::Kind::Inf || (i.kind == Value::Kind::Number && i.number >= 0.0);
}
bool point_tuple(const Value& i, Unit outer) {
  if (i.kind != Value::Kind::Tuple) return false;
  const Unit u = collective_unit(i) != Unit::None ? collective_unit(i) : outer;
  if (i.items.size() < 2 || i.items.size() > 3) return false;
  for (const auto& c : i.items)
    if (!length_number(c, u)) return false;
  return true;
}
bool colour_tuple(const Value& i, Unit) { return i.kind == Value::Kind::Tuple && all_items(i, 3, 3, unit_number); }

class Checker {
 public:
  Checker(const Program& program, const SkillManifest& skills, DiagnosticSink& sink)
      : program_(program), skills_(skills), sink_(sink) {}

  void run();
  void wp(const WpExpr& wp);
  bool value(const Value& v, Type t, const std::string& what);

 private:
  void names();
  void group(const WpGroup& g);
  void annotations(const WpGroup& g);
  void belief(const Decl& d, const BeliefDecl& b);
  void components(const std::string& owner, const std::vector<Component>& list, bool robot);
  void plan(const Decl& d, const PlanDecl& p);
  void condition(const Expr& e);
  void query_condition(const Expr& e);
  // Checks a skill call; returns the skill's return type ("" when unknown).
  std::string call(const Value& call);
  std::string argument_type(const Value& arg);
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
  enum class PoseState { Acyclic, Cyclic };
  std::map<std::string, PoseState> pose_states_;
};

// -------------------------------------------------------------- names ----

void Checker::names() {
  for (const auto& d : program_.decls) {
    if (std::holds_alternative<ImportDecl>(d.body)) continue;
    auto [it, inserted] = decls_.emplace(d.name, &d);
    if (!inserted) {
      sink_.error(d.name_range, fmt::format("duplicate name '{}': a {} with this name is already declared", d.name,
                                            it->second->keyword()));
      sink_.note(it->second->name_range, fmt::format("'{}' was first declared here", d.name));
    }
  }
}

void Checker::run() {
  names();
  for (const auto& d : program_.decls) {
    std::visit(
        [&](const auto& body) {
          using T = std::decay_t<decltype(body)>;
          if constexpr (std::is_same_v<T, ShapeDecl>) {
            wp(body.wp);
          } else if constexpr (std::is_same_v<T, ImportDecl>) {
            // resolved by the loader (loader.cpp) before checking
          } else if constexpr (std::is_same_v<T, WpcsDecl>) {
            for (const auto& w : parse_wpcs(body.text, body.text_range, sink_)) wp(w);
          } else if constexpr (std::is_same_v<T, QueryDecl>) {
            wp(body.wp);
            query_condition(body.where);
          } else if constexpr (std::is_same_v<T, BeliefDecl>) {
            belief(d, body);
          } else if constexpr (std::is_same_v<T, RobotDecl>) {
            components(d.name, body.components, true);
          } else if constexpr (std::is_same_v<T, WorldDecl>) {
            components(d.name, body.items, false);
          } else if constexpr (std::is_same_v<T, PlanDecl>) {
            plan(d, body);
          } else if constexpr (std::is_same_v<T, GoalDecl>) {
            value(body.priority, Type::Integer, "a goal's priority");
            const Decl* target = lookup(body.plan);
            if (!target)
              sink_.error(body.plan_range, fmt::format("goal '{}' achieves '{}', but no plan has that name", d.name, body.plan));
            else if (!std::holds_alternative<PlanDecl>(target->body))
              sink_.error(body.plan_range,
                          fmt::format("goal '{}' achieves '{}', which is a {}, not a plan", d.name, body.plan, target->keyword()));
            if (body.when) condition(*body.when);
          }
        },
        d.body);
  }
}

// ----------------------------------------------------------------- WPs ----

void Checker::wp(const WpExpr& w) {
  for (const auto& g : w.groups) group(g);
}

void Checker::group(const WpGroup& g) {
  if (g.kind == GroupKind::Cyclic) {
    const std::string& d = g.digits;
    if (d.size() > 1 && d[0] == '0')
      sink_.error(g.range, fmt::format("'Z{}': the order of a cyclic group is written without leading zeros", d));
    else if (d == "0")
      sink_.error(g.range, "'Z0': the order of a cyclic group must be at least 1");
    else if (!cyclic_order(d))
      sink_.error(g.range, fmt::format("'Z{}': the order of a cyclic group must be at most {}", d, kMaxCyclicOrder));
  }
  if (!g.tag.empty()) {
    if (g.kind != GroupKind::Cyclic)
      sink_.error(g.range, fmt::format("the tag ':{}' applies only to cyclic groups (Z2:Ref, Zn:Rot)", g.tag));
    else if (g.tag != "Ref" && g.tag != "Rot")
      sink_.error(g.range, fmt::format("unknown tag ':{}': use ':Ref' (reflection) or ':Rot' (rotation)", g.tag));
    else if (g.tag == "Ref" && g.digits != "2")
      sink_.error(g.range, fmt::format("':Ref' (a reflection) needs Z2, not Z{}", g.digits));
  }
  if (g.kind == GroupKind::Product)
    for (const auto& f : g.factors) group(f);
  annotations(g);
}

struct AnnotationSpec {
  const char* key;
  Type type;
};

std::vector<AnnotationSpec> annotation_specs(const WpGroup& g) {
  std::vector<AnnotationSpec> specs{{"p", Type::Probability}, {"cpt", Type::Probabilities2}};
  auto add = [&](std::initializer_list<AnnotationSpec> more) { specs.insert(specs.end(), more); };
  switch (g.kind) {
    case GroupKind::Identity: add({{"at", Type::Point}, {"frame", Type::Name}}); break;
    case GroupKind::Translation:
      add({{"dir", Type::Direction}, {"to", Type::Point}, {"step", Type::PositiveLength}, {"range", Type::LengthRange}});
      break;
    case GroupKind::Translation2:
      add({{"u", Type::Direction}, {"v", Type::Direction}, {"step", Type::PositiveLength}, {"range", Type::LengthRange}});
      break;
    case GroupKind::FiniteTranslation:
      add({{"dir", Type::Direction}, {"step", Type::PositiveLength}, {"count", Type::Count}});
      break;
    case GroupKind::Rotation:
      add({{"center", Type::Point}, {"radius", Type::PositiveLength}, {"axis", Type::Axis}, {"step", Type::Angle}});
      break;
    case GroupKind::Cyclic:
      add({{"center", Type::Point}, {"axis", Type::Axis}});
      if (g.digits == "2") add({{"range", Type::Range}, {"normal", Type::Direction}});  // Z2 only
      break;
    case GroupKind::Product: break;
  }
  return specs;
}

void Checker::annotations(const WpGroup& g) {
  const auto specs = annotation_specs(g);
  std::set<std::string> seen;
  for (const auto& a : g.annotations) {
    if (!seen.insert(a.key).second) {
      sink_.error(a.range, fmt::format("annotation '{}' is given twice", a.key));
      continue;
    }
    const AnnotationSpec* spec = nullptr;
    for (const auto& s : specs)
      if (a.key == s.key) spec = &s;
    if (!spec) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + std::string(s.key);
      sink_.error(a.range, fmt::format("unknown annotation '{}' for {} (known: {})", a.key, group_symbol(g), known));
      continue;
    }
    value(a.value, spec->type, fmt::format("annotation '{}' of {}", a.key, group_symbol(g)));
  }
  if (g.find("dir") && g.find("to"))
    sink_.error(g.find("to")->range, "give R either 'dir' or 'to', not both ('to' sets the direction)");
}

// ------------------------------------------------------------- values ----

bool Checker::value(const Value& v, Type t, const std::string& what) {
  bool ok = true;
  std::string detail;
  switch (t) {
    case Type::Any: break;
    case Type::Number: ok = plain_number(v, Unit::None); break;
    case Type::Integer:
      ok = plain_number(v, Unit::None) && v.number >= 0 && std::floor(v.number) == v.number;
      break;
    case Type::Count:
      ok = plain_number(v, Unit::None) && v.number >= 1 && std::floor(v.number) == v.number;
      break;
    case Type::PositiveLength: ok = length_number(v, Unit::None) && v.number > 0; break;
    case Type::Probability: ok = unit_number(v, Unit::None); break;
    case Type::Length: ok = length_number(v, Unit::None); break;
    case Type::Angle: ok = angle_number(v, Unit::None); break;
    case Type::LengthOrAngle: ok = length_number(v, Unit::None) || angle_number(v, Unit::None); break;
    case Type::Direction:
      ok = v.kind == Value::Kind::Tuple && all_items(v, 2, 3, plain_number);
      if (ok) {
        double norm = 0;
        for (const auto& i : v.items) norm += i.number * i.number;
        if (norm == 0) {
          ok = false;
          detail = " (a direction cannot be the zero vector)";
        }
      }
      break;
    case Type::Point: ok = point_tuple(v, Unit::None); break;
    case Type::Lengths: ok = v.kind == Value::Kind::Tuple && all_items(v, 1, 64, length_number); break;
    case Type::Numbers: ok = v.kind == Value::Kind::Tuple && all_items(v, 1, 64, plain_number); break;
    case Type::Probabilities2: ok = v.kind == Value::Kind::Tuple && all_items(v, 2, 2, unit_number); break;
    case Type::Range:
      ok = v.kind == Value::Kind::List && (all_items(v, 2, 2, length_number) || all_items(v, 2, 2, angle_number));
      if (!ok && v.kind == Value::Kind::List && all_items(v, 2, 2, plain_number))
        detail = " (give the range a unit, e.g. [0, 1 m] or [0, 90 deg])";
      break;
    case Type::LengthRange:
      ok = v.kind == Value::Kind::List && all_items(v, 2, 2, length_number);
      break;
    case Type::Points: ok = v.kind == Value::Kind::List && all_items(v, 1, 4096, point_tuple); break;
    case Type::Colour: ok = colour_tuple(v, Unit::None); break;
    case Type::Colours: ok = v.kind == Value::Kind::List && all_items(v, 1, 256, colour_tuple); break;
    case Type::Size:
      ok = v.kind == Value::Kind::Size && v.items.size() == 2 && plain_number(v.items[0], Unit::None) &&
           plain_number(v.items[1], Unit::None) && v.items[0].number > 0 && v.items[1].number > 0;
      break;
    case Type::Pose: return pose(v) || (sink_.error(v.range, fmt::format("{} must be {}, got {}", what, describe(t), describe_value(v))), false);
    case Type::Name: ok = v.kind == Value::Kind::Name && v.text.find('.') == std::string::npos; break;
    case Type::Axis:
      ok = (v.kind == Value::Kind::Name && (v.text == "x" || v.text == "y" || v.text == "z")) ||
           (v.kind == Value::Kind::Tuple && all_items(v, 3, 3, plain_number));
      break;
    case Type::Text: ok = v.kind == Value::Kind::String; break;
    case Type::Texts:
      ok = v.kind == Value::Kind::List && !v.items.empty();
      for (const auto& i : v.items) ok = ok && i.kind == Value::Kind::String;
      break;
    case Type::Bool: ok = v.kind == Value::Kind::Bool; break;
    case Type::Wp:
      ok = v.kind == Value::Kind::Wp;
      if (ok) wp(v.wp.front());
      break;
    case Type::Uncertainty:
      ok = uncertainty_item(v, Unit::None) || (v.kind == Value::Kind::Tuple && all_items(v, 1, 16, uncertainty_item));
      break;
  }
  if (!ok) sink_.error(v.range, fmt::format("{} must be {}, got {}{}", what, describe(t), describe_value(v), detail));
  return ok;
}

bool Checker::pose(const Value& v) {
  switch (v.kind) {
    case Value::Kind::Name: {
      if (v.text == "identity") return true;
      // robot.component.property
      const auto first_dot = v.text.find('.');
      const auto last_dot = v.text.rfind('.');
      if (first_dot == std::string::npos || first_dot == last_dot) return false;
      const std::string robot = v.text.substr(0, first_dot);
      const std::string component = v.text.substr(first_dot + 1, last_dot - first_dot - 1);
      const std::string property = v.text.substr(last_dot + 1);
      const Decl* d = lookup(robot);
      if (!d || !std::holds_alternative<RobotDecl>(d->body)) {
        sink_.error(v.range, fmt::format("'{}' refers to robot '{}', which is not declared", v.text, robot));
        return true;  // reported
      }
      for (const auto& c : std::get<RobotDecl>(d->body).components)
        if (c.name == component) {
          const Property* p = c.find(property);
          if (!p) sink_.error(v.range, fmt::format("component '{}' of robot '{}' has no property '{}'", component, robot, property));
          else pose_cycle(v.text, v.range);
          return true;
        }
      sink_.error(v.range, fmt::format("robot '{}' has no component '{}'", robot, component));
      return true;
    }
    case Value::Kind::Call: {
      const std::string& f = v.text;
      if (f == "rot_x" || f == "rot_y" || f == "rot_z") {
        if (v.items.size() != 1 || !angle_number(v.items[0], collective_unit(v))) {
          sink_.error(v.range, fmt::format("{} takes one angle, like {}(-117.864 deg)", f, f));
        }
        return true;
      }
      if (f == "translate") {
        if (v.items.size() != 3 || !std::all_of(v.items.begin(), v.items.end(), [&](const Value& i) { return length_number(i, collective_unit(v)); }))
          sink_.error(v.range, "translate takes three lengths, like translate(0, 0.2032 m, 0.82 m)");
        return true;
      }
      if (f == "matrix") {
        if (v.items.size() != 16 || !std::all_of(v.items.begin(), v.items.end(), [](const Value& i) { return plain_number(i, Unit::None); }))
          sink_.error(v.range, "matrix takes 16 numbers (a 4x4 rigid transform, row by row)");
        return true;
      }
      return false;
    }
    case Value::Kind::Chain:
      for (const auto& i : v.items)
        if (!pose(i)) {
          sink_.error(i.range, fmt::format("a pose chain may contain rot_x, rot_y, rot_z, translate and matrix, not {}", describe_value(i)));
        }
      return true;
    default: return false;
  }
}

const Value* Checker::pose_target(const std::string& ref) const {
  const auto first_dot = ref.find('.');
  const auto last_dot = ref.rfind('.');
  if (first_dot == std::string::npos || first_dot == last_dot) return nullptr;
  const Decl* d = lookup(ref.substr(0, first_dot));
  if (!d || !std::holds_alternative<RobotDecl>(d->body)) return nullptr;
  const std::string component = ref.substr(first_dot + 1, last_dot - first_dot - 1);
  for (const auto& c : std::get<RobotDecl>(d->body).components)
    if (c.name == component) {
      const Property* p = c.find(ref.substr(last_dot + 1));
      return p ? &p->value : nullptr;
    }
  return nullptr;
}

std::vector<std::string> Checker::pose_references(const std::string& ref) const {
  std::vector<std::string> out;
  const Value* v = pose_target(ref);
  if (!v) return out;
  auto add = [&](const Value& item) {
    if (item.kind == Value::Kind::Name && item.text.find('.') != std::string::npos) out.push_back(item.text);
  };
  add(*v);
  if (v->kind == Value::Kind::Chain)
    for (const auto& item : v->items) add(item);
  return out;
}

bool Checker::pose_cycle(const std::string& start, const SourceRange& at) {
  // Depth-first over references without recursion (a chain may be very long).
  struct Frame {
    std::string ref;
    std::vector<std::string> next;
    std::size_t i = 0;
  };
  if (auto it = pose_states_.find(start); it != pose_states_.end()) return it->second == PoseState::Cyclic;
  std::vector<Frame> stack;
  std::set<std::string> on_stack{start};
  stack.push_back({start, pose_references(start)});
  auto mark_cyclic = [&] {
    for (const auto& f : stack) pose_states_[f.ref] = PoseState::Cyclic;
  };
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.i == f.next.size()) {
      pose_states_[f.ref] = PoseState::Acyclic;
      on_stack.erase(f.ref);
      stack.pop_back();
      continue;
    }
    const std::string next = f.next[f.i++];
    if (on_stack.count(next)) {
      std::string path;
      bool in_cycle = false;
      for (const auto& g : stack) {
        in_cycle = in_cycle || g.ref == next;
        if (in_cycle) path += g.ref + " -> ";
      }
      sink_.error(at, fmt::format("pose reference cycle: {}{} (a pose cannot be defined by itself)", path, next));
      mark_cyclic();
      return true;
    }
    if (auto it = pose_states_.find(next); it != pose_states_.end()) {
      if (it->second == PoseState::Cyclic) {
        mark_cyclic();
        return true;  // that cycle is reported where it was found
      }
      continue;
    }
    on_stack.insert(next);
    stack.push_back({next, pose_references(next)});
  }
  return false;
}

// ------------------------------------------------------------ beliefs ----

void Checker::belief(const Decl& d, const BeliefDecl& b) {
  // Appendix A: the belief types of the innate store, plus WP beliefs.
  static const std::map<std::string, Type> types{{"POSE", Type::Pose},  {"VECTOR", Type::Numbers}, {"ACTION", Type::Bool},
                                                 {"FACT", Type::Any},   {"IMAGE2", Type::Text},    {"WP", Type::Wp}};
  const auto it = types.find(b.type);
  if (it == types.end()) {
    sink_.error(b.type_range, fmt::format("unknown belief type '{}' (known: ACTION, FACT, IMAGE2, POSE, VECTOR, WP)", b.type));
  } else if (b.type == "FACT") {
    const bool ok = b.value.kind == Value::Kind::Bool || plain_number(b.value, Unit::None) || b.value.kind == Value::Kind::Name;
    if (!ok) sink_.error(b.value.range, fmt::format("the value of FACT belief '{}' must be true, false, a number or a name, got {}", d.name, describe_value(b.value)));
  } else if (b.type == "VECTOR") {
    value(b.value, Type::Numbers, fmt::format("the value of VECTOR belief '{}'", d.name));
  } else {
    value(b.value, it->second, fmt::format("the value of {} belief '{}'", b.type, d.name));
  }
  if (b.uncertainty) value(*b.uncertainty, Type::Uncertainty, fmt::format("the uncertainty of belief '{}'", d.name));
}

// ------------------------------------------------- robots and worlds ----

struct PropertySpec {
  const char* key;
  Type type;
  bool required;
};
struct ComponentSpec {
  const char* kind;
  std::vector<std::string> types;  // empty: no type allowed
  std::vector<PropertySpec> properties;
};

const std::vector<ComponentSpec>& robot_specs() {
  static const std::vector<ComponentSpec> specs{
      // §3.6.8.1: the iRobot Create differential base.
      {"base", {"differential"},
       {{"axle", Type::Length, false}, {"wheel_radius", Type::Length, false}, {"translate_gain", Type::Number, false},
        {"bias", Type::Name, false}, {"max_speed", Type::Number, false}, {"radius", Type::Length, false}}},
      // §3.4: the Kinect v2.
      {"sensor", {"depth", "rgb", "rgbd"},
       {{"size", Type::Size, false}, {"fx", Type::Number, false}, {"fy", Type::Number, false}, {"cx", Type::Number, false},
        {"cy", Type::Number, false}, {"distortion", Type::Numbers, false}, {"range", Type::LengthRange, false},
        {"fps", Type::Number, false}, {"fov", Type::Any, false}, {"mount", Type::Pose, false}}},
      // §4.5.1: the virtual pan-tilt camera above the drawing.
      {"camera", {"pan_tilt"}, {{"position", Type::Point, false}, {"height", Type::PositiveLength, true}, {"mount", Type::Pose, false}}},
      // §4.5.2: the RR hand with equal links.
      {"arm", {"rr"}, {{"link", Type::PositiveLength, true}, {"base", Type::Point, false}}},
  };
  return specs;
}

const std::vector<ComponentSpec>& world_specs() {
  static const std::vector<PropertySpec> surface{
      {"colour", Type::Colour, false}, {"texture", Type::Text, false}};
  auto with_surface = [&](std::vector<PropertySpec> p) {
    p.insert(p.end(), surface.begin(), surface.end());
    return p;
  };
  static const std::vector<ComponentSpec> specs{
      {"room", {}, with_surface({{"corners", Type::Points, true}, {"height", Type::Length, true}, {"colours", Type::Colours, false},
                                 {"textures", Type::Texts, false}, {"floor_colour", Type::Colour, false},
                                 {"ceiling", Type::Bool, false}})},
      {"wall", {}, with_surface({{"from", Type::Point, true}, {"to", Type::Point, true}, {"height", Type::Length, true},
                                 {"thickness", Type::Length, false}})},
      {"box", {}, with_surface({{"size", Type::Lengths, true}, {"at", Type::Point, true}, {"yaw", Type::Angle, false}})},
      {"cylinder", {}, with_surface({{"at", Type::Point, true}, {"radius", Type::Length, true}, {"height", Type::Length, true}})},
      {"plane", {}, with_surface({{"corners", Type::Points, true}})},
      {"shape", {}, with_surface({{"wp", Type::Wp, true}, {"at", Type::Point, false}, {"yaw", Type::Angle, false}})},
  };
  return specs;
}

void Checker::components(const std::string& owner, const std::vector<Component>& list, bool robot) {
  const auto& specs = robot ? robot_specs() : world_specs();
  std::set<std::string> names;
  for (const auto& c : list) {
    if (!names.insert(c.name).second)
      sink_.error(c.range, fmt::format("'{}' already has a {} named '{}'", owner, robot ? "component" : "item", c.name));
    const ComponentSpec* spec = nullptr;
    for (const auto& s : specs)
      if (c.kind == s.kind) spec = &s;
    if (!spec) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + std::string(s.kind);
      sink_.error(c.range, fmt::format("unknown {} kind '{}' (known: {})", robot ? "component" : "world item", c.kind, known));
      continue;
    }
    if (robot) {
      bool type_ok = false;
      for (const auto& t : spec->types) type_ok = type_ok || t == c.type;
      if (!type_ok) {
        std::string known;
        for (const auto& t : spec->types) known += (known.empty() ? "" : ", ") + t;
        sink_.error(c.range, c.type.empty() ? fmt::format("{} '{}' needs a type: '{} {} : {}'", c.kind, c.name, c.kind, c.name, spec->types.front())
                                            : fmt::format("unknown {} type '{}' (known: {})", c.kind, c.type, known));
      }
    } else if (!c.type.empty()) {
      sink_.error(c.range, fmt::format("world item '{}' takes no type (': {}')", c.name, c.type));
    }
    std::set<std::string> seen;
    for (const auto& p : c.properties) {
      if (!seen.insert(p.key).second) {
        sink_.error(p.range, fmt::format("property '{}' is given twice", p.key));
        continue;
      }
      const PropertySpec* ps = nullptr;
      for (const auto& s : spec->properties)
        if (p.key == s.key) ps = &s;
      if (!ps) {
        std::string known;
        for (const auto& s : spec->properties) known += (known.empty() ? "" : ", ") + std::string(s.key);
        sink_.error(p.range, fmt::format("unknown property '{}' for {} (known: {})", p.key, c.kind, known));
        continue;
      }
      value(p.value, ps->type, fmt::format("property '{}' of {} '{}'", p.key, c.kind, c.name));
    }
    for (const auto& s : spec->properties)
      if (s.required && !seen.count(s.key))
        sink_.error(c.range, fmt::format("{} '{}' needs the property '{}' ({})", c.kind, c.name, s.key, describe(s.type)));
  }
}

// --------------------------------------------------------------- plans ----

void Checker::plan(const Decl& d, const PlanDecl& p) {
  if (p.priority) value(*p.priority, Type::Integer, "a plan's priority");
  if (p.when) condition(*p.when);
  for (const auto& extra : p.repeated_priorities) {
    sink_.error(extra.range, fmt::format("plan '{}' has one 'priority'; this one repeats it", d.name));
    value(extra, Type::Integer, "a plan's priority");
  }
  for (const auto& extra : p.repeated_whens) {
    sink_.error(extra.range, fmt::format("plan '{}' has one 'when' condition; combine them with 'and'", d.name));
    condition(extra);
  }
  std::map<std::string, const State*> states;
  for (const auto& s : p.states) {
    auto [it, inserted] = states.emplace(s.name, &s);
    if (!inserted) {
      sink_.error(s.range, fmt::format("plan '{}' already has a state '{}'", d.name, s.name));
      sink_.note(it->second->range, "the first one is here");
    }
  }
  if (p.states.empty()) {
    sink_.error(d.name_range, fmt::format("plan '{}' has no states", d.name));
    return;
  }
  const bool has_start = states.count("start") > 0;
  if (!has_start) sink_.error(d.name_range, fmt::format("plan '{}' has no 'start' state", d.name));

  bool undefined_target = false;  // reported; then "never done" would only repeat it
  auto branch = [&](const Branch& b) {
    for (const auto& a : b.actions) {
      if (a.kind == Action::Kind::Trace) {
        if (!a.wp.empty()) {
          wp(a.wp.front());
        } else if (const Decl* shape = lookup(a.shape); !shape) {
          sink_.error(a.shape_range, fmt::format("trace of '{}': no shape has that name", a.shape));
        } else if (!std::holds_alternative<ShapeDecl>(shape->body)) {
          sink_.error(a.shape_range, fmt::format("trace of '{}', which is a {}, not a shape", a.shape, shape->keyword()));
          sink_.note(shape->name_range, fmt::format("'{}' is declared here", a.shape));
        }
        if (a.actuator != "base" && a.actuator != "camera" && a.actuator != "arm")
          sink_.error(a.range, fmt::format("unknown actuator '{}': trace with base, camera or arm", a.actuator));
      } else {
        const std::string returns = call(a.call);
        if (!returns.empty() && returns != "action")
          sink_.error(a.range, fmt::format("skill '{}' returns {}, so it cannot be an action", a.call.text, returns));
      }
    }
    if (b.target != "done" && !states.count(b.target)) undefined_target = true;
    if (b.target != "done" && !states.count(b.target))
      sink_.error(b.target_range, fmt::format("transition to undefined state '{}' in plan '{}'", b.target, d.name));
  };
  for (const auto& s : p.states) {
    for (const auto& g : s.guards) {
      condition(g.condition);
      branch(g.branch);
    }
    branch(s.otherwise);
  }
  if (!has_start) return;
  // Reachability from start (breadth first).
  std::set<std::string> reached{"start"};
  std::vector<const State*> frontier{states["start"]};
  while (!frontier.empty()) {
    const State* s = frontier.back();
    frontier.pop_back();
    auto visit = [&](const Branch& b) {
      auto it = states.find(b.target);
      if (it != states.end() && reached.insert(b.target).second) frontier.push_back(it->second);
    };
    for (const auto& g : s->guards) visit(g.branch);
    visit(s->otherwise);
  }
  bool reaches_done = false;
  for (const auto& s : p.states) {
    if (!reached.count(s.name)) {
      sink_.warning(s.range, fmt::format("state '{}' of plan '{}' is unreachable from 'start'", s.name, d.name));
      continue;
    }
    reaches_done = reaches_done || s.otherwise.target == "done";
    for (const auto& g : s.guards) reaches_done = reaches_done || g.branch.target == "done";
  }
  if (!reaches_done && !undefined_target)
    sink_.error(d.name_range, fmt::format("plan '{}' can never reach 'done': no state reachable from 'start' has a transition to done", d.name));
}

void Checker::condition(const Expr& e) {
  switch (e.kind) {
    case Expr::Kind::Value: {
      const std::string returns = call(e.value());
      if (!returns.empty() && returns != "bool")
        sink_.error(e.range, fmt::format("skill '{}' returns {}, but a condition needs a bool", e.value().text, returns));
      break;
    }
    case Expr::Kind::Not:
    case Expr::Kind::And:
    case Expr::Kind::Or:
      for (const auto& a : e.args) condition(a);
      break;
    case Expr::Kind::Compare: {
      std::string left = e.lhs().kind == Value::Kind::Call ? call(e.lhs()) : argument_type(e.lhs());
      std::string right = argument_type(e.rhs());
      const bool numeric = e.op != "perp" && e.op != "parallel";
      auto numeric_type = [](const std::string& t) { return t == "number" || t == "length" || t == "angle"; };
      if (numeric && !left.empty() && !right.empty()) {
        if (!numeric_type(left) || !numeric_type(right))
          sink_.error(e.range, fmt::format("'{}' compares {} with {}; both sides must be numbers", e.op, left, right));
        else if (left != right)
          sink_.error(e.rhs().range, fmt::format("'{}' compares {} {} with {} {}: the units do not match", e.op,
                                               left == "angle" ? "an" : "a", left, right == "angle" ? "an" : "a", right));
      }
      break;
    }
  }
}

void Checker::query_condition(const Expr& e) {
  // §3.6.4 / DESIGN §4.2: the properties a shape query can constrain.
  static const std::map<std::string, std::string> properties{
      {"normal", "vector"}, {"dir", "vector"}, {"axis", "vector"}, {"distance", "length"}, {"area", "number"},
      {"length", "length"}, {"radius", "length"}, {"height", "length"}, {"angle", "angle"}, {"uncertainty", "number"},
      {"count", "number"}, {"support", "number"}};
  switch (e.kind) {
    case Expr::Kind::Not:
    case Expr::Kind::And:
    case Expr::Kind::Or:
      for (const auto& a : e.args) query_condition(a);
      return;
    case Expr::Kind::Value: condition(e); return;
    case Expr::Kind::Compare: break;
  }
  if (e.lhs().kind != Value::Kind::Name) {
    condition(e);
    return;
  }
  const auto it = properties.find(e.lhs().text);
  if (it == properties.end()) {
    std::string known;
    for (const auto& [k, _] : properties) known += (known.empty() ? "" : ", ") + k;
    sink_.error(e.lhs().range, fmt::format("unknown query property '{}' (known: {})", e.lhs().text, known));
    return;
  }
  const bool geometric = e.op == "perp" || e.op == "parallel";
  if (geometric) {
    if (it->second != "vector") {
      sink_.error(e.range, fmt::format("'{}' needs a direction property (normal, dir, axis), not '{}'", e.op, e.lhs().text));
      return;
    }
    if (e.rhs().kind == Value::Kind::Tuple) {
      value(e.rhs(), Type::Direction, fmt::format("the target of '{}'", e.op));
    } else if (e.rhs().kind == Value::Kind::Name) {
      const Decl* d = lookup(e.rhs().text);
      if (!d)
        sink_.error(e.rhs().range, fmt::format("unknown name '{}': '{}' needs a VECTOR belief or a direction", e.rhs().text, e.op));
      else if (!std::holds_alternative<BeliefDecl>(d->body) || std::get<BeliefDecl>(d->body).type != "VECTOR")
        sink_.error(e.rhs().range, fmt::format("'{}' is a {}, but '{}' needs a VECTOR belief or a direction", e.rhs().text,
                                             std::holds_alternative<BeliefDecl>(d->body) ? std::get<BeliefDecl>(d->body).type + " belief" : std::string(d->keyword()), e.op));
    } else {
      sink_.error(e.rhs().range, fmt::format("'{}' needs a VECTOR belief or a direction, got {}", e.op, describe_value(e.rhs())));
    }
    return;
  }
  if (it->second == "vector") {
    sink_.error(e.range, fmt::format("'{}' is a direction; compare it with perp or parallel", e.lhs().text));
    return;
  }
  const std::string right = argument_type(e.rhs());
  if (!right.empty() && right != it->second)
    sink_.error(e.rhs().range, fmt::format("'{}' is a {}, so it cannot be compared with {}", e.lhs().text, it->second, describe_value(e.rhs())));
}

std::string Checker::argument_type(const Value& arg) {
  switch (arg.kind) {
    case Value::Kind::Number:
      return is_length(arg.unit) ? "length" : is_angle(arg.unit) ? "angle" : "number";
    case Value::Kind::Inf: return "number";
    case Value::Kind::Bool: return "bool";
    case Value::Kind::String: return "string";
    case Value::Kind::Tuple: return "vector";
    case Value::Kind::Wp: wp(arg.wp.front()); return "wp";
    case Value::Kind::Call: return call(arg);
    case Value::Kind::Name: {
      const Decl* d = lookup(arg.text);
      if (!d) {
        sink_.error(arg.range, fmt::format("unknown name '{}' (not a belief, shape or other declaration in this file)", arg.text));
        return "";
      }
      if (std::holds_alternative<BeliefDecl>(d->body)) return "belief";
      if (std::holds_alternative<ShapeDecl>(d->body)) return "wp";
      sink_.error(arg.range, fmt::format("'{}' is a {}; only beliefs and shapes can be passed to skills", arg.text, d->keyword()));
      return "";
    }
    default:
      sink_.error(arg.range, fmt::format("{} cannot be passed to a skill", describe_value(arg)));
      return "";
  }
}

std::string Checker::call(const Value& c) {
  const Skill* skill = skills_.find(c.text);
  if (!skill) {
    const std::string guess = skills_.closest(c.text);
    sink_.error(c.range, guess.empty() ? fmt::format("unknown skill '{}' (not in the skill manifest)", c.text)
                                       : fmt::format("unknown skill '{}'; did you mean '{}'?", c.text, guess));
    for (const auto& a : c.items) argument_type(a);
    return "";
  }
  if (c.items.size() != skill->params.size()) {
    sink_.error(c.range, fmt::format("skill '{}' takes {} argument{}, {} given: {}", c.text, skill->params.size(),
                                     skill->params.size() == 1 ? "" : "s", c.items.size(), signature(*skill)));
    return skill->returns;
  }
  for (std::size_t i = 0; i < c.items.size(); ++i) {
    const SkillParam& p = skill->params[i];
    const std::string given = argument_type(c.items[i]);
    if (given.empty() || p.type == "any") continue;
    bool ok = given == p.type;
    if (p.type == "wp" || p.type == "plane" || p.type == "line" || p.type == "point")
      ok = ok || given == "belief" || given == "wp";
    if (!ok)
      sink_.error(c.items[i].range, fmt::format("argument {} ('{}') of skill '{}' must be {} {}, got {} ({})", i + 1, p.name, c.text,
                                                p.type == "angle" ? "an" : "a", p.type, given, print(c.items[i])));
  }
  return skill->returns;
}

}  // namespace

void check_program(const Program& program, const SkillManifest& skills, DiagnosticSink& sink) {
  Checker checker(program, skills, sink);
  checker.run();
}

void check_wp(const WpExpr& wp, DiagnosticSink& sink) {
  const Program empty;
  const SkillManifest no_skills;
  Checker checker(empty, no_skills, sink);
  checker.wp(wp);
}

// -------------------------------------------------------------- WPCS ----

std::vector<WpExpr> parse_wpcs(const std::string& text, const SourceRange& at, DiagnosticSink& sink) {
  // Items are separated by ';'. In an item the groups are written outermost
  // first: "Z2R" is the symmetry Z2 acting on R, i.e. R ≀ Z2 (§4.9).
  std::vector<WpExpr> out;
  auto position = [&](std::size_t offset, std::size_t length) {
    SourceRange r = at;
    r.begin.column += static_cast<int>(offset) + 1;  // after the opening quote
    r.end = r.begin;
    r.end.column += static_cast<int>(std::max<std::size_t>(length, 1));
    return r;
  };
  if (text.empty()) {
    sink.error(at, "an empty WPCS string: write items like \"R;O;Z2R;\"");
    return out;
  }
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(';', start);
    if (end == std::string::npos) {
      sink.error(position(text.size(), 1), "a WPCS item must end with ';'");
      end = text.size();
    }
    const std::string item = text.substr(start, end - start);
    if (item.empty()) {
      sink.error(position(start, 1), "an empty WPCS item");
    } else {
      std::vector<WpGroup> outer_first;
      std::size_t i = 0;
      bool ok = true;
      while (i < item.size() && ok) {
        WpGroup g;
        g.range = position(start + i, 1);
        if (item[i] == 'Z') {
          std::size_t j = i + 1;
          while (j < item.size() && std::isdigit(static_cast<unsigned char>(item[j]))) ++j;
          g.kind = GroupKind::Cyclic;
          g.digits = item.substr(i + 1, j - i - 1);
          if (g.digits.empty() || !cyclic_order(g.digits)) {
            sink.error(position(start + i, j - i), fmt::format("'{}' in WPCS item '{}' is not a cyclic group Zn (n from 1 to {})",
                                                               item.substr(i, j - i), item, kMaxCyclicOrder));
            ok = false;
          }
          i = j;
        } else if (item.compare(i, 2, "R2") == 0) {
          g.kind = GroupKind::Translation2;
          i += 2;
        } else if (item[i] == 'R' || item[i] == 'O' || item[i] == 'e' || item[i] == 'T') {
          g.kind = item[i] == 'R' ? GroupKind::Translation : item[i] == 'O' ? GroupKind::Rotation
                   : item[i] == 'e' ? GroupKind::Identity : GroupKind::FiniteTranslation;
          ++i;
        } else {
          // Show the whole character, not one byte of it.
          std::size_t n = 1;
          while (i + n < item.size() && (static_cast<unsigned char>(item[i + n]) & 0xC0) == 0x80) ++n;
          sink.error(position(start + i, 1), fmt::format("unexpected '{}' in WPCS item '{}' (items are made of R, O, R2, e, T and Zn)",
                                                         item.substr(i, n), item));
          ok = false;
        }
        if (ok) outer_first.push_back(std::move(g));
      }
      if (ok && !outer_first.empty()) {
        WpExpr wp;
        wp.range = position(start, item.size());
        wp.groups.assign(outer_first.rbegin(), outer_first.rend());
        out.push_back(std::move(wp));
      }
    }
    start = end + 1;
  }
  return out;
}

}  // namespace wpca::lang
