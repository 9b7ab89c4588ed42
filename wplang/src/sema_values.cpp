// Value types: the predicates, value(v, type) and poses (references, cycles).
#include "sema_internal.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang::sema_detail {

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
    case Value::Kind::Arith: return fmt::format("the arithmetic '{}' (allowed in plan arguments and comparisons only)", print(v));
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

// ------------------------------------------------------------- values ----

bool Checker::value(const Value& v, PropertyType t, const std::string& what) {
  bool ok = true;
  std::string detail;
  switch (t) {
    case PropertyType::Any: break;
    case PropertyType::Number: ok = plain_number(v, Unit::None); break;
    case PropertyType::Integer:
      ok = plain_number(v, Unit::None) && v.number >= 0 && std::floor(v.number) == v.number;
      break;
    case PropertyType::Count:
      ok = plain_number(v, Unit::None) && v.number >= 1 && std::floor(v.number) == v.number;
      break;
    case PropertyType::PositiveLength: ok = length_number(v, Unit::None) && v.number > 0; break;
    case PropertyType::Probability: ok = unit_number(v, Unit::None); break;
    case PropertyType::Length: ok = length_number(v, Unit::None); break;
    case PropertyType::Angle: ok = angle_number(v, Unit::None); break;
    case PropertyType::LengthOrAngle: ok = length_number(v, Unit::None) || angle_number(v, Unit::None); break;
    case PropertyType::Direction:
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
    case PropertyType::Point: ok = point_tuple(v, Unit::None); break;
    case PropertyType::Lengths: ok = v.kind == Value::Kind::Tuple && all_items(v, 1, 64, length_number); break;
    case PropertyType::Numbers: ok = v.kind == Value::Kind::Tuple && all_items(v, 1, 64, plain_number); break;
    case PropertyType::Probabilities2: ok = v.kind == Value::Kind::Tuple && all_items(v, 2, 2, unit_number); break;
    case PropertyType::Range:
      ok = v.kind == Value::Kind::List && (all_items(v, 2, 2, length_number) || all_items(v, 2, 2, angle_number));
      if (!ok && v.kind == Value::Kind::List && all_items(v, 2, 2, plain_number))
        detail = " (give the range a unit, e.g. [0, 1 m] or [0, 90 deg])";
      break;
    case PropertyType::LengthRange:
      ok = v.kind == Value::Kind::List && all_items(v, 2, 2, length_number);
      break;
    case PropertyType::Points: ok = v.kind == Value::Kind::List && all_items(v, 1, 4096, point_tuple); break;
    case PropertyType::Colour: ok = colour_tuple(v, Unit::None); break;
    case PropertyType::Colours: ok = v.kind == Value::Kind::List && all_items(v, 1, 256, colour_tuple); break;
    case PropertyType::Size:
      ok = v.kind == Value::Kind::Size && v.items.size() == 2 && plain_number(v.items[0], Unit::None) &&
           plain_number(v.items[1], Unit::None) && v.items[0].number > 0 && v.items[1].number > 0;
      break;
    case PropertyType::Pose: return pose(v) || (sink_.error(v.range, fmt::format("{} must be {}, got {}", what, describe(t), describe_value(v))), false);
    case PropertyType::Name: ok = v.kind == Value::Kind::Name && v.text.find('.') == std::string::npos; break;
    case PropertyType::Axis:
      ok = (v.kind == Value::Kind::Name && (v.text == "x" || v.text == "y" || v.text == "z")) ||
           (v.kind == Value::Kind::Tuple && all_items(v, 3, 3, plain_number));
      break;
    case PropertyType::Text: ok = v.kind == Value::Kind::String; break;
    case PropertyType::Texts:
      ok = v.kind == Value::Kind::List && !v.items.empty();
      for (const auto& i : v.items) ok = ok && i.kind == Value::Kind::String;
      break;
    case PropertyType::Bool: ok = v.kind == Value::Kind::Bool; break;
    case PropertyType::Wp:
      ok = v.kind == Value::Kind::Wp;
      if (ok) wp(v.wp.front());
      break;
    case PropertyType::Uncertainty:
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


}  // namespace wpca::lang::sema_detail
