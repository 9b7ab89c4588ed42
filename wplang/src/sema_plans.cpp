// Plans (FSM checks), conditions, shape-query constraints and skill calls.
#include "sema_internal.hpp"
#include "wpca/wplang/query_properties.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang::sema_detail {

// --------------------------------------------------------------- plans ----

void Checker::plan(const Decl& d, const PlanDecl& p) {
  if (p.priority) value(*p.priority, PropertyType::Integer, "a plan's priority");
  if (p.when) condition(*p.when);
  for (const auto& extra : p.repeated_priorities) {
    sink_.error(extra.range, fmt::format("plan '{}' has one 'priority'; this one repeats it", d.name));
    value(extra, PropertyType::Integer, "a plan's priority");
  }
  for (const auto& extra : p.repeated_whens) {
    sink_.error(extra.range, fmt::format("plan '{}' has one 'when' condition; combine them with 'and'", d.name));
    condition(extra);
  }
  // `let` names (issue 21 §1), in order: a later one may use an earlier one.
  struct ForgetLets {
    std::map<std::string, std::string>& lets;
    ~ForgetLets() { lets.clear(); }
  } forget{lets_};
  lets_.clear();
  // Parameters (issue 21 §1) are names like lets, bound when the plan starts.
  static const std::set<std::string> param_types{"length", "angle", "number", "bool", "belief"};
  for (const auto& prm : p.params) {
    if (lets_.count(prm.name)) {
      sink_.error(prm.name_range, fmt::format("plan '{}' has two parameters called '{}'", d.name, prm.name));
      continue;
    }
    if (const Decl* hidden = lookup(prm.name))
      sink_.error(prm.name_range, fmt::format("parameter '{}' would hide the {} '{}' declared in this file: choose another name", prm.name,
                                              hidden->keyword(), prm.name));
    if (!param_types.count(prm.type)) {
      sink_.error(prm.type_range, fmt::format("parameter '{}' has the unknown type '{}' (a plan parameter is a length, angle, number, "
                                              "bool or belief)", prm.name, prm.type));
    } else if (prm.fallback) {
      const std::string given = argument_type(*prm.fallback);
      if (!given.empty() && given != prm.type)
        sink_.error(prm.fallback->range, fmt::format("the default of '{}: {}' is {} ({})", prm.name, prm.type,
                                                     given == "angle" ? "an angle" : "a " + given, print(*prm.fallback)));
    }
    lets_[prm.name] = prm.type;
  }
  for (const auto& l : p.lets) {
    if (lets_.count(l.name)) {
      sink_.error(l.name_range, fmt::format("'{}' is bound twice in plan '{}'", l.name, d.name));
      continue;
    }
    if (const Decl* hidden = lookup(l.name))
      sink_.error(l.name_range, fmt::format("let '{}' would hide the {} '{}' declared in this file: choose another name", l.name,
                                            hidden->keyword(), l.name));
    lets_[l.name] = argument_type(l.value);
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
  // The steps a branch's actions expand to (repeat is written out in full).
  constexpr double kMaxSteps = 10000;
  std::function<double(const std::vector<Action>&)> expanded = [&](const std::vector<Action>& list) {
    double n = 0;
    for (const auto& a : list) n += a.kind == Action::Kind::Repeat ? std::max(0.0, a.call.number) * expanded(a.body) : 1;
    return n;
  };
  std::function<void(const std::vector<Action>&, int)> actions = [&](const std::vector<Action>& list, int depth) {
    if (depth == 0 && expanded(list) > kMaxSteps)
      sink_.error(list.front().range, fmt::format("these actions repeat into {:.0f} steps; a transition has at most {:.0f} (use a state that loops "
                                                  "to itself instead)", expanded(list), kMaxSteps));
    for (const auto& a : list) {
      if (a.kind == Action::Kind::Repeat) {
        const double n = a.call.number;
        if (a.call.kind != Value::Kind::Number || a.call.unit != Unit::None || n < 1 || n > 1000 || n != static_cast<double>(static_cast<long>(n)))
          sink_.error(a.call.range, fmt::format("repeat takes a whole number of times from 1 to 1000, not {}", print(a.call)));
        if (depth >= 4) sink_.error(a.range, "repeat nested more than 4 deep");
        else actions(a.body, depth + 1);
        continue;
      }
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
        else
          actuator_on_robot(a);
      } else if (const Decl* callee = skills_.find(a.call.text) ? nullptr : lookup(a.call.text);
                 callee && std::holds_alternative<PlanDecl>(callee->body)) {
        plan_call(a.call, *callee);
      } else {
        const std::string returns = call(a.call);
        if (!returns.empty() && returns != "action")
          sink_.error(a.range, fmt::format("skill '{}' returns {}, so it cannot be an action", a.call.text, returns));
      }
    }
  };
  auto target_exists = [&](const std::string& target, const SourceRange& at, const char* what) {
    if (target == "done" || states.count(target)) return true;
    sink_.error(at, fmt::format("{} to undefined state '{}' in plan '{}'", what, target, d.name));
    undefined_target = true;
    return false;
  };
  auto branch = [&](const Branch& b) {
    actions(b.actions, 0);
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
    if (s.timeout) {
      const Timeout& t = *s.timeout;
      if (t.unit != "s" && t.unit != "cycles" && t.unit != "cycle")
        sink_.error(t.unit_range, fmt::format("a timeout is in s (simulated seconds) or cycles, not '{}'", t.unit));
      if (t.limit.number <= 0) sink_.error(t.limit.range, fmt::format("a timeout must be longer than 0, not {}", print(t.limit)));
      else if (t.unit != "s" && std::floor(t.limit.number) != t.limit.number)
        sink_.error(t.limit.range, fmt::format("a timeout in cycles is a whole number, not {}", print(t.limit)));
      target_exists(t.target, t.target_range, "timeout");
    }
  }
  // Handlers (issue 21 §3): after a bump, a failure, or a preemption.
  std::map<std::string, const Handler*> handlers;
  for (const auto& h : p.handlers) {
    if (h.event != "bump" && h.event != "failure" && h.event != "preempt") {
      sink_.error(h.event_range, fmt::format("unknown event '{}': a plan handles 'on bump -> STATE;', 'on failure -> STATE;' and "
                                             "'on preempt -> resume;' (or -> STATE)", h.event));
      continue;
    }
    if (auto [it, fresh] = handlers.emplace(h.event, &h); !fresh) {
      sink_.error(h.range, fmt::format("plan '{}' handles '{}' twice", d.name, h.event));
      sink_.note(it->second->range, "the first handler is here");
      continue;
    }
    if (h.event == "preempt" && h.target == "resume") continue;
    if (h.target == "done") {
      sink_.error(h.target_range, fmt::format("'on {}' goes to a state of the plan{}, not to done", h.event,
                                              h.event == "preempt" ? " or 'resume'" : ""));
      continue;
    }
    target_exists(h.target, h.target_range, fmt::format("'on {}' goes", h.event).c_str());
  }
  if (p.urgent_ranges.size() > 1) sink_.error(p.urgent_ranges[1], fmt::format("plan '{}' is marked urgent twice", d.name));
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
    if (s->timeout) visit(Branch{{}, s->timeout->target, {}, {}});
    for (const auto& h : p.handlers) visit(Branch{{}, h.target, {}, {}});
  }
  bool reaches_done = false;
  for (const auto& s : p.states) {
    if (!reached.count(s.name)) {
      sink_.warning(s.range, fmt::format("state '{}' of plan '{}' is unreachable from 'start'", s.name, d.name));
      continue;
    }
    reaches_done = reaches_done || s.otherwise.target == "done" || (s.timeout && s.timeout->target == "done");
    for (const auto& g : s.guards) reaches_done = reaches_done || g.branch.target == "done";
  }
  // Issue 21 §4: a plan that loops for ever is legitimate (a patrol, a
  // drive): a goal of higher priority preempts it, a timeout or a handler
  // leaves it, or the run's cycle limit ends it. Worth a warning all the same.
  if (!reaches_done && !undefined_target)
    sink_.warning(d.name_range, fmt::format("plan '{}' never reaches 'done' (no state reachable from 'start' goes there): it runs until a "
                                            "goal of higher priority preempts it or the run ends", d.name));
}

}  // namespace wpca::lang::sema_detail

namespace wpca::lang {

const std::vector<QueryProperty>& query_properties() {
  using T = QueryProperty::Type;
  static const std::vector<QueryProperty> table{
      {"normal", T::Direction, "a plane's normal (also a line's direction, a cylinder's axis)"},
      {"dir", T::Direction, "a line's direction (the same as normal)"},
      {"axis", T::Direction, "a cylinder's axis (the same as normal)"},
      {"offset", T::Length, "a plane's signed distance from the frame's origin"},
      {"distance", T::Length, "how far from the frame's origin: a plane's |offset|, a line's or a point's distance, a plane pair's separation"},
      {"separation", T::Length, "the distance between a plane pair's two planes"},
      {"height", T::Length, "the z of a point, corner or cylinder axis point"},
      {"radius", T::Length, "a cylinder's radius"},
      {"length", T::Length, "a cylinder's length"},
      {"area", T::Number, "a plane's area in square metres"},
      {"uncertainty", T::Number, "the belief's largest sigma (m or rad)"},
      {"support", T::Number, "the observations fused into the belief"},
      {"observations", T::Number, "the same as support"},
      {"count", T::Number, "the same as support"},
      {"position", T::Point, "a point's or corner's position"},
      {"at", T::Point, "the same as position"},
      {"kind", T::CornerKind, "a corner's or point's kind: concave, convex or unknown"},
      {"distance_from", T::PointDistance,
       "the distance from a point, distance_from((x, y, z) m): to a wall's extent (not its infinite plane), a point's or corner's "
       "position, a line's or cylinder's axis"},
  };
  return table;
}

const QueryProperty* find_query_property(std::string_view name) {
  for (const auto& p : query_properties())
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace wpca::lang

namespace wpca::lang::sema_detail {

// Issue 21 §5: a program that declares one robot runs on it, so a trace
// with an actuator it lacks cannot run (`wpca run` would fail at that step):
// an error here, naming what the robot has. Without a robot (a program for
// wpc only) any actuator may be traced.
void Checker::actuator_on_robot(const Action& a) {
  const Decl* robot = nullptr;
  for (const auto& d : program_.decls) {
    if (!std::holds_alternative<RobotDecl>(d.body)) continue;
    if (robot) return;  // several robots: the one that runs is chosen later
    robot = &d;
  }
  if (!robot) return;
  std::string has;
  for (const auto& c : std::get<RobotDecl>(robot->body).components) {
    if (c.kind == a.actuator) return;
    has += fmt::format("{}{} {}", has.empty() ? "" : ", ", c.kind, c.name);
  }
  sink_.error(a.range, fmt::format("robot '{}' has no {} (it has: {}), so this trace cannot run on it: trace with an actuator it has, or "
                                   "declare one in the robot (e.g. `{}`)",
                                   robot->name, a.actuator, has.empty() ? "nothing" : has,
                                   a.actuator == "camera" ? "camera head : pan_tilt { position: (0, 0) m; height: 1 m; }"
                                   : a.actuator == "arm"  ? "arm hand : rr { link: 0.5 m; base: (0, 0) m; }"
                                                          : "base create : differential { axle: 0.258 m; }"));
}

void Checker::condition(const Expr& e) {
  switch (e.kind) {
    case Expr::Kind::Value: {
      // `if ready` with a bool parameter or let (issue 21 §1).
      if (const auto let = lets_.find(e.value().text); let != lets_.end() && e.value().items.empty()) {
        if (let->second != "bool" && !let->second.empty())
          sink_.error(e.range, fmt::format("'{}' is {} {}, but a condition needs a bool", e.value().text, let->second == "angle" ? "an" : "a", let->second));
        break;
      }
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
      if (e.lhs().kind == Value::Kind::Name && !lets_.count(e.lhs().text) && !lookup(e.lhs().text) && find_query_property(e.lhs().text)) {
        // `if uncertainty < 0.1` in a plan: a property of a query's beliefs, not of the plan.
        sink_.error(e.lhs().range, fmt::format("'{}' is a property of the beliefs a query matches (query NAME = WP where {} ...;); in a plan "
                                               "condition ask about one belief: uncertain(NAME), known(NAME), or a skill that measures it",
                                               e.lhs().text, e.lhs().text));
        break;
      }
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

// The point of distance_from(P) and nearest_to(P): one point (x, y) m or (x, y, z) m.
void Checker::query_point_argument(const Value& call) {
  if (call.items.size() != 1 || call.items.front().kind != Value::Kind::Tuple) {
    sink_.error(call.range, fmt::format("{}() takes one point, like {}((1, 2, 0) m)", call.text, call.text));
    return;
  }
  value(call.items.front(), PropertyType::Point, fmt::format("the point of {}()", call.text));
}

void Checker::query_condition(const Expr& e, bool top_level) {
  using T = QueryProperty::Type;
  switch (e.kind) {
    case Expr::Kind::And: {
      std::size_t nearest = 0;
      for (const auto& a : e.args) {
        if (top_level && a.kind == Expr::Kind::Value && a.value().text == kNearestTo && ++nearest == 2)
          sink_.error(a.range, fmt::format("a query picks one nearest belief: one {}() in its where", kNearestTo));
        query_condition(a, top_level);
      }
      return;
    }
    case Expr::Kind::Not:
    case Expr::Kind::Or:
      for (const auto& a : e.args) query_condition(a, false);
      return;
    case Expr::Kind::Value:
      if (e.value().text == kNearestTo) {
        // Issue 23 §4: of the beliefs the rest of `where` matches, the one nearest a point.
        if (!top_level)
          sink_.error(e.range, fmt::format("{}() picks one belief of those the rest matches: put it alone in `where` or join it to the "
                                           "rest with a top-level `and`, not inside `or` or `not`",
                                           kNearestTo));
        query_point_argument(e.value());
        return;
      }
      condition(e);
      return;
    case Expr::Kind::Compare: break;
  }
  if (e.lhs().kind == Value::Kind::Call && e.lhs().text == "distance_from") {
    query_point_argument(e.lhs());
    if (e.op == "perp" || e.op == "parallel") {
      sink_.error(e.range, fmt::format("'{}' needs a direction property (normal, dir, axis), not 'distance_from'", e.op));
      return;
    }
    if (e.rhs().kind == Value::Kind::Arith) {
      sink_.error(e.rhs().range, fmt::format("a query compares 'distance_from' with a literal, not with arithmetic ({})", print(e.rhs())));
      return;
    }
    const std::string right = argument_type(e.rhs());
    if (!right.empty() && right != "length")
      sink_.error(e.rhs().range, fmt::format("'distance_from' is a length, so it cannot be compared with {}", describe_value(e.rhs())));
    return;
  }
  if (e.lhs().kind != Value::Kind::Name) {
    condition(e);
    return;
  }
  const QueryProperty* property = find_query_property(e.lhs().text);
  if (property && property->type == T::PointDistance) {
    sink_.error(e.lhs().range, fmt::format("'{}' is measured from a point: write {}((x, y, z) m) {} ...", e.lhs().text, e.lhs().text, e.op));
    return;
  }
  if (property && e.rhs().kind == Value::Kind::Arith) {
    sink_.error(e.rhs().range, fmt::format("a query compares '{}' with a literal, not with arithmetic ({})", e.lhs().text, print(e.rhs())));
    return;
  }
  if (!property) {
    std::string known;
    for (const auto& p : query_properties()) known += fmt::format("{}{}", known.empty() ? "" : ", ", p.name);
    sink_.error(e.lhs().range, fmt::format("unknown query property '{}' (known: {})", e.lhs().text, known));
    return;
  }
  const bool geometric = e.op == "perp" || e.op == "parallel";
  if (geometric) {
    if (property->type != T::Direction) {
      sink_.error(e.range, fmt::format("'{}' needs a direction property (normal, dir, axis), not '{}'", e.op, e.lhs().text));
      return;
    }
    if (e.rhs().kind == Value::Kind::Tuple) {
      value(e.rhs(), PropertyType::Direction, fmt::format("the target of '{}'", e.op));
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
  switch (property->type) {
    case T::Direction:
      sink_.error(e.range, fmt::format("'{}' is a direction; compare it with perp or parallel", e.lhs().text));
      return;
    case T::Point:
      if (e.op != "==" && e.op != "!=")
        sink_.error(e.range, fmt::format("'{}' is a point: compare it with == or != (within the point match distance)", e.lhs().text));
      else if (e.rhs().kind != Value::Kind::Tuple)
        sink_.error(e.rhs().range, fmt::format("'{}' is a point, so it is compared with a point like (1, 2, 0) m, not {}", e.lhs().text,
                                               describe_value(e.rhs())));
      else
        value(e.rhs(), PropertyType::Point, fmt::format("the point '{}' is compared with", e.lhs().text));
      return;
    case T::CornerKind:
      if (e.op != "==" && e.op != "!=")
        sink_.error(e.range, "'kind' is concave, convex or unknown: compare it with == or !=");
      else if (e.rhs().kind != Value::Kind::Name || (e.rhs().text != "concave" && e.rhs().text != "convex" && e.rhs().text != "unknown"))
        sink_.error(e.rhs().range, fmt::format("'kind' is concave, convex or unknown, not {}", describe_value(e.rhs())));
      return;
    case T::PointDistance: return;  // refused above: it needs its point
    case T::Length:
    case T::Number: {
      const std::string want = property->type == T::Length ? "length" : "number";
      const std::string right = argument_type(e.rhs());
      if (!right.empty() && right != want)
        sink_.error(e.rhs().range, fmt::format("'{}' is a {}, so it cannot be compared with {}", e.lhs().text, want, describe_value(e.rhs())));
      return;
    }
  }
}

// Issue 21 §1: the type of `lhs op rhs` from its sides' types, with the
// units checked: + and - need the same quantity; * scales a quantity by a
// plain number; / divides by a plain number or by the same quantity (a ratio).
std::string Checker::arithmetic_type(const Value& arith) {
  const std::string left = argument_type(arith.items.at(0)), right = argument_type(arith.items.at(1));
  if (left.empty() || right.empty()) return "";
  auto quantity = [](const std::string& t) { return t == "number" || t == "length" || t == "angle"; };
  auto a = [](const std::string& t) { return t == "angle" ? "an angle" : "a " + t; };
  const std::string& op = arith.text;
  if (!quantity(left) || !quantity(right)) {
    sink_.error(arith.range, fmt::format("'{}' needs numbers, lengths or angles; '{}' is {} and '{}' is {}", op, print(arith.items[0]), a(left),
                                         print(arith.items[1]), a(right)));
    return "";
  }
  if (op == "+" || op == "-") {
    if (left == right) return left;
    const bool plain = left == "number" || right == "number";
    const std::string other = left == "number" ? right : left;
    sink_.error(arith.range, fmt::format("'{}' of {} and {}: the units do not match{}", op, a(left), a(right),
                                         plain ? fmt::format(" (give '{}' a unit: {})", print(left == "number" ? arith.items[0] : arith.items[1]),
                                                             other == "length" ? "m, cm or mm" : "deg or rad")
                                               : ""));
    return "";
  }
  if (op == "*") {
    if (left == "number") return right;
    if (right == "number") return left;
    sink_.error(arith.range, fmt::format("'*' of {} and {}: one side must be a plain number (areas and the like are not a type here)", a(left), a(right)));
    return "";
  }
  // "/"
  if (right == "number") return left;
  if (left == right) return "number";
  sink_.error(arith.range, fmt::format("'/' of {} by {}: divide by a plain number or by {} (a ratio)", a(left), a(right), a(left)));
  return "";
}

std::string Checker::argument_type(const Value& arg) {
  switch (arg.kind) {
    case Value::Kind::Arith: return arithmetic_type(arg);
    case Value::Kind::Number:
      return is_length(arg.unit) ? "length" : is_angle(arg.unit) ? "angle" : "number";
    case Value::Kind::Inf: return "number";
    case Value::Kind::Bool: return "bool";
    case Value::Kind::String: return "string";
    case Value::Kind::Tuple:
      // One item without a unit: parentheses around arithmetic, `(a - b) * 2`.
      if (arg.items.size() == 1 && arg.unit == Unit::None) return argument_type(arg.items.front());
      return "vector";
    case Value::Kind::Wp:
      wp(arg.wp.front());
      if (arg.where.empty()) return "wp";
      query_condition(arg.where.front());
      return "query";
    case Value::Kind::Call: return call(arg);
    case Value::Kind::Name: {
      if (auto let = lets_.find(arg.text); let != lets_.end()) return let->second;
      const Decl* d = lookup(arg.text);
      if (!d) {
        sink_.error(arg.range, fmt::format("unknown name '{}' (not a belief, shape or other declaration in this file)", arg.text));
        return "";
      }
      if (std::holds_alternative<BeliefDecl>(d->body)) return "belief";
      if (std::holds_alternative<ShapeDecl>(d->body)) return "wp";
      if (std::holds_alternative<QueryDecl>(d->body)) return "query";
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
  if (const Decl* d = skill ? nullptr : lookup(c.text); d && std::holds_alternative<PlanDecl>(d->body)) {
    sink_.error(c.range, fmt::format("'{}' is a plan, not a skill: a plan is an action of a state (`s1: {}() -> s2;` runs it to its end, "
                                     "then goes on), it gives no value to a condition or an argument",
                                     c.text, c.text));
    return "";
  }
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
    // Issue 21 §2: a target is a plane in view or a belief (a plane, cylinder, point or corner).
    if (p.type == "target") ok = ok || given == "plane" || given == "point" || given == "line" || given == "belief";
    // A query: a declared one by name, or an inline WP pattern (with `where`).
    if (p.type == "query") ok = ok || given == "wp";
    if (given == "query" && p.type != "query") {
      sink_.error(c.items[i].range, fmt::format("'{}' is a query: pass it to exists(), count() or nearest() (argument {} of '{}' must be {} {})",
                                                print(c.items[i]), i + 1, c.text, p.type == "angle" ? "an" : "a", p.type));
      continue;
    }
    if (!ok)
      sink_.error(c.items[i].range, fmt::format("argument {} ('{}') of skill '{}' must be {} {}, got {} ({})", i + 1, p.name, c.text,
                                                p.type == "angle" ? "an" : "a", p.type, given, print(c.items[i])));
  }
  return skill->returns;
}


}  // namespace wpca::lang::sema_detail

namespace wpca::lang::sema_detail {

void Checker::plan_call(const Value& c, const Decl& callee) {
  const auto& params = std::get<PlanDecl>(callee.body).params;
  std::size_t required = 0;
  for (const auto& p : params) required += p.fallback ? 0 : 1;
  auto listing = [&] {
    std::string out;
    for (const auto& p : params) out += fmt::format("{}{}: {}{}", out.empty() ? "" : ", ", p.name, p.type, p.fallback ? " = " + print(*p.fallback) : "");
    return fmt::format("{}({})", callee.name, out);
  };
  if (c.items.size() < required || c.items.size() > params.size()) {
    sink_.error(c.range, fmt::format("plan '{}' takes {} argument{}{}, {} given: {}", callee.name,
                                     required == params.size() ? fmt::format("{}", params.size()) : fmt::format("{} to {}", required, params.size()),
                                     params.size() == 1 ? "" : "s", "", c.items.size(), listing()));
    for (const auto& a : c.items) argument_type(a);
    return;
  }
  for (std::size_t i = 0; i < c.items.size(); ++i) {
    const std::string given = argument_type(c.items[i]);
    if (!given.empty() && given != params[i].type)
      sink_.error(c.items[i].range, fmt::format("argument {} ('{}') of plan '{}' must be {} {}, got {} ({})", i + 1, params[i].name, callee.name,
                                                params[i].type == "angle" ? "an" : "a", params[i].type, given, print(c.items[i])));
  }
}

// A plan that calls itself, directly or through others, never ends (each
// call waits for the next): an error naming the cycle.
void Checker::plan_calls_cycle() {
  std::map<std::string, std::vector<std::pair<std::string, SourceRange>>> calls;
  std::function<void(const std::string&, const std::vector<Action>&)> collect = [&](const std::string& from, const std::vector<Action>& list) {
    for (const auto& a : list) {
      if (a.kind == Action::Kind::Repeat) collect(from, a.body);
      if (a.kind != Action::Kind::Call || skills_.find(a.call.text)) continue;
      if (const Decl* d = lookup(a.call.text); d && std::holds_alternative<PlanDecl>(d->body)) calls[from].emplace_back(a.call.text, a.range);
    }
  };
  for (const auto& d : program_.decls)
    if (const auto* p = std::get_if<PlanDecl>(&d.body))
      for (const auto& s : p->states) {
        for (const auto& g : s.guards) collect(d.name, g.branch.actions);
        collect(d.name, s.otherwise.actions);
      }
  std::map<std::string, int> colour;  // 0 unseen, 1 on the path, 2 done
  std::vector<std::string> path;
  bool reported = false;
  std::function<void(const std::string&)> visit = [&](const std::string& plan) {
    colour[plan] = 1;
    path.push_back(plan);
    for (const auto& [next, at] : calls[plan]) {
      if (reported) break;
      if (colour[next] == 1) {
        std::string cycle;
        bool in = false;
        for (const auto& q : path) {
          in = in || q == next;
          if (in) cycle += q + " -> ";
        }
        sink_.error(at, fmt::format("plan calls form a cycle ({}{}): a plan cannot call itself, not even through another plan (use a state "
                                    "that loops back instead)", cycle, next));
        reported = true;
      } else if (colour[next] == 0) {
        visit(next);
      }
    }
    path.pop_back();
    colour[plan] = 2;
  };
  for (const auto& [plan, list] : calls)
    if (colour[plan] == 0 && !reported) visit(plan);
}

}  // namespace wpca::lang::sema_detail
