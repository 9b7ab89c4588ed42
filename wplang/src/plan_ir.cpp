#include "wpca/wplang/plan_ir.hpp"

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/query_properties.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::lang {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kEpsilon = 1e-9;

// Rounded so the IR is stable text (golden files) and free of -0.
double rounded(double v) {
  const double r = std::round(v * 1e9) / 1e9;
  return r == 0.0 ? 0.0 : r;
}

double wrap_angle(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a <= -M_PI) a += 2 * M_PI;
  return a;
}
}  // namespace

std::vector<BaseCommand> lower_to_base(const GeneratedPoints& points) {
  std::vector<BaseCommand> out;
  if (points.strokes.empty() || points.strokes.front().points.empty()) return out;
  Point3 at = points.strokes.front().points.front();
  double heading = M_PI / 2;  // +Y
  auto go_to = [&](const Point3& p) {
    const double dx = p[0] - at[0], dy = p[1] - at[1];
    const double distance = std::hypot(dx, dy);
    if (distance < kEpsilon) return;
    const double turn = wrap_angle(std::atan2(dy, dx) - heading);
    if (std::abs(turn) > kEpsilon) {
      out.push_back({BaseCommand::Op::Rotate, turn * kRadToDeg});
      heading = wrap_angle(heading + turn);
    }
    // Merge collinear steps into one translation.
    if (!out.empty() && out.back().op == BaseCommand::Op::Translate && std::abs(turn) <= kEpsilon)
      out.back().value += distance;
    else
      out.push_back({BaseCommand::Op::Translate, distance});
    at = p;
  };
  for (const auto& stroke : points.strokes) {
    for (const auto& p : stroke.points) go_to(p);
    if (stroke.closed && !stroke.points.empty()) go_to(stroke.points.front());
  }
  return out;
}

std::vector<std::array<double, 2>> lower_to_camera(const GeneratedPoints& points, const CameraParams& camera) {
  std::vector<std::array<double, 2>> out;
  for (const auto& p : points.points())
    out.push_back({std::atan2(p[0] - camera.position[0], camera.height_m), std::atan2(p[1] - camera.position[1], camera.height_m)});
  return out;
}

std::vector<std::array<double, 2>> lower_to_arm(const GeneratedPoints& points, const ArmParams& arm, std::size_t* unreachable) {
  // §4.5.2 with x = d tan(pan), y = d tan(tilt) relative to the arm's base:
  //   c2 = D = (x² + y² - 2a²) / 2a², s2 = sqrt(1 - D²), θ2 = atan2(s2, c2),
  //   θ1 = atan2(y, x) - atan2(a s2, a + a c2).
  // (The thesis text reads "1 - c2" in the last term; equal-link inverse
  // kinematics needs 1 + c2, which the forward-kinematics test checks.)
  std::vector<std::array<double, 2>> out;
  std::size_t skipped = 0;
  const double a = arm.link_m;
  for (const auto& p : points.points()) {
    const double x = p[0] - arm.base[0], y = p[1] - arm.base[1];
    const double d = (x * x + y * y - 2 * a * a) / (2 * a * a);
    if (d > 1.0 + 1e-12 || d < -1.0 - 1e-12) {
      ++skipped;
      continue;
    }
    const double c2 = std::clamp(d, -1.0, 1.0);
    const double s2 = std::sqrt(1.0 - c2 * c2);
    out.push_back({wrap_angle(std::atan2(y, x) - std::atan2(s2, 1.0 + c2)), std::atan2(s2, c2)});
  }
  if (unreachable) *unreachable = skipped;
  return out;
}

namespace {

nlohmann::json value_json(const Value& v) {
  nlohmann::json j;
  j["text"] = print(v);
  if (auto si = number_si(v); si && std::isfinite(*si)) j["si"] = rounded(*si);
  return j;
}

// ------------------------------------------------------------ lowering ----

constexpr double kFloorTolerance_m = 1e-9;

const Component* find_component(const Program& program, const std::string& kind) {
  for (const auto& d : program.decls)
    if (const auto* r = std::get_if<RobotDecl>(&d.body))
      for (const auto& c : r->components)
        if (c.kind == kind) return &c;
  return nullptr;
}

Point3 point_property(const Component* c, const char* key, Point3 fallback) {
  if (!c) return fallback;
  const Property* p = c->find(key);
  if (!p || p->value.kind != Value::Kind::Tuple) return fallback;
  Point3 out{0, 0, 0};
  for (std::size_t i = 0; i < p->value.items.size() && i < 3; ++i) out[i] = number_si(p->value.items[i], collective_unit(p->value)).value_or(0);
  return out;
}

double number_property(const Component* c, const char* key, double fallback) {
  if (!c) return fallback;
  const Property* p = c->find(key);
  return p ? number_si(p->value).value_or(fallback) : fallback;
}

Condition::Op compare_op(const std::string& op) {
  if (op == "<") return Condition::Op::Less;
  if (op == "<=") return Condition::Op::LessEqual;
  if (op == ">") return Condition::Op::Greater;
  if (op == ">=") return Condition::Op::GreaterEqual;
  if (op == "!=") return Condition::Op::NotEqual;
  if (op == "perp") return Condition::Op::Perpendicular;
  if (op == "parallel") return Condition::Op::Parallel;
  return Condition::Op::Equal;
}

const char* op_name(Condition::Op op) {
  switch (op) {
    case Condition::Op::Less: return "<";
    case Condition::Op::LessEqual: return "<=";
    case Condition::Op::Greater: return ">";
    case Condition::Op::GreaterEqual: return ">=";
    case Condition::Op::Equal: return "==";
    case Condition::Op::NotEqual: return "!=";
    case Condition::Op::Perpendicular: return "perp";
    case Condition::Op::Parallel: return "parallel";
  }
  return "==";
}

class Lowering {
 public:
  Lowering(const Program& program, const SkillManifest& skills, const PointOptions& options, DiagnosticSink& sink)
      : program_(program), skills_(skills), options_(options), sink_(sink) {
    for (const auto& d : program.decls)
      if (!std::holds_alternative<ImportDecl>(d.body)) decls_.emplace(d.name, &d);
  }

  PlanProgram run() {
    PlanProgram out;
    std::map<std::string, std::int32_t> plan_index;
    for (const auto& d : program_.decls)
      if (const auto* p = std::get_if<PlanDecl>(&d.body)) {
        plan_index.emplace(d.name, static_cast<std::int32_t>(out.plans.size()));
        out.plans.push_back(plan(d, *p));
      }
    for (const auto& d : program_.decls) {
      const auto* g = std::get_if<GoalDecl>(&d.body);
      if (!g) continue;
      Goal goal;
      goal.name = d.name;
      goal.priority = static_cast<std::int64_t>(g->priority.number);
      goal.plan = g->plan;
      if (const auto it = plan_index.find(g->plan); it != plan_index.end()) goal.plan_index = it->second;
      if (g->when) goal.when = condition(*g->when);
      goal.range = d.range;
      out.goals.push_back(std::move(goal));
    }
    return out;
  }

 private:
  Plan plan(const Decl& d, const PlanDecl& p) {
    Plan out;
    out.name = d.name;
    out.range = d.range;
    if (p.priority) out.priority = static_cast<std::int64_t>(p.priority->number);
    if (p.when) out.when = condition(*p.when);
    std::map<std::string, std::int32_t> index;
    for (const auto& s : p.states) index.emplace(s.name, static_cast<std::int32_t>(index.size()));
    out.start = index.count("start") ? index["start"] : 0;
    auto state_index = [&](const std::string& name) { return name == "done" ? kDone : index.count(name) ? index[name] : kDone; };
    auto transition = [&](const Branch& b, const Expr* guard) {
      Transition t;
      if (guard) t.guard = condition(*guard);
      steps(b.actions, t.steps);
      t.target = state_index(b.target);
      t.range = b.range;
      return t;
    };
    // Parameters: defaults evaluated when the plan starts (no other parameter is bound yet).
    for (const auto& prm : p.params) {
      PlanParam param;
      param.name = prm.name;
      param.type = parse_value_type(prm.type).value_or(ValueType::Any);
      if (prm.fallback) param.fallback = operand(*prm.fallback);
      param.range = prm.range;
      out.params.push_back(std::move(param));
    }
    for (const auto& prm : p.params) params_[prm.name] = parse_value_type(prm.type).value_or(ValueType::Any);
    // The plan's lets hold in its states only (not in `when`, nor in goals).
    for (const auto& l : p.lets) lets_[l.name] = &l.value;
    for (const auto& s : p.states) {
      PlanState state;
      state.name = s.name;
      state.range = s.range;
      for (const auto& g : s.guards) state.transitions.push_back(transition(g.branch, &g.condition));
      state.transitions.push_back(transition(s.otherwise, nullptr));
      if (s.timeout)
        state.timeout = StateTimeout{s.timeout->limit.number, s.timeout->unit != "s", state_index(s.timeout->target), s.timeout->range};
      out.states.push_back(std::move(state));
    }
    for (const auto& h : p.handlers) {
      if (h.event == "bump") out.on_bump = state_index(h.target);
      else if (h.event == "failure") out.on_failure = state_index(h.target);
      else if (h.event == "preempt") out.on_preempt = h.target == "resume" ? kResume : state_index(h.target);
    }
    out.urgent = p.urgent;
    lets_.clear();
    params_.clear();
    return out;
  }

  // `repeat N { ... }` is its actions N times over (the checker bounds N).
  void steps(const std::vector<Action>& actions, std::vector<Step>& out) {
    for (const auto& a : actions) {
      if (a.kind == Action::Kind::Repeat) {
        const auto n = static_cast<long>(a.call.number);
        for (long i = 0; i < n && i < 1000; ++i) steps(a.body, out);
        continue;
      }
      out.push_back(step(a));
    }
  }

  // Conditions are bounded in depth by the parser (not/and/or nest at most 200 deep).
  Condition condition(const Expr& e) {
    Condition c;
    c.range = e.range;
    switch (e.kind) {
      case Expr::Kind::Value:
        if (e.value().items.empty() && (params_.count(e.value().text) || lets_.count(e.value().text))) {
          // A bool parameter or let: it is true.
          Value name = e.value();
          name.kind = Value::Kind::Name;
          Operand yes;
          yes.kind = Operand::Kind::Bool;
          yes.type = ValueType::Bool;
          yes.flag = true;
          yes.range = e.range;
          c.kind = Condition::Kind::Compare;
          c.op = Condition::Op::Equal;
          c.sides.push_back(operand(name));
          c.sides.push_back(yes);
          break;
        }
        c.kind = Condition::Kind::Call;
        c.call.push_back(call(e.value()));
        break;
      case Expr::Kind::Not:
      case Expr::Kind::And:
      case Expr::Kind::Or:
        c.kind = e.kind == Expr::Kind::Not ? Condition::Kind::Not : e.kind == Expr::Kind::And ? Condition::Kind::And : Condition::Kind::Or;
        for (const auto& a : e.args) c.operands.push_back(condition(a));
        break;
      case Expr::Kind::Compare:
        c.kind = Condition::Kind::Compare;
        c.op = compare_op(e.op);
        c.sides.push_back(operand(e.lhs()));
        c.sides.push_back(operand(e.rhs()));
        break;
    }
    return c;
  }

  SkillCall call(const Value& v) {
    SkillCall c;
    c.skill = v.text;
    c.range = v.range;
    const Skill* skill = skills_.find(v.text);
    if (skill) c.returns = parse_value_type(skill->returns).value_or(ValueType::Any);
    for (std::size_t i = 0; i < v.items.size(); ++i) {
      Argument a;
      if (skill && i < skill->params.size()) {
        a.param = skill->params[i].name;
        a.param_type = parse_value_type(skill->params[i].type).value_or(ValueType::Any);
      }
      a.value = operand(v.items[i]);
      // An inline WP pattern given for a query is one (issue 21 §2).
      if (a.param_type == ValueType::Query && a.value.kind == Operand::Kind::Wp) {
        a.value.kind = Operand::Kind::Query;
        a.value.type = ValueType::Query;
      }
      c.args.push_back(std::move(a));
    }
    return c;
  }

  // A plan run as an action: its arguments by parameter (the missing ones
  // take the defaults when the plan starts).
  SkillCall plan_call(const Value& v, const PlanDecl& callee) {
    SkillCall c;
    c.skill = v.text;
    c.range = v.range;
    for (std::size_t i = 0; i < v.items.size() && i < callee.params.size(); ++i) {
      Argument a;
      a.param = callee.params[i].name;
      a.param_type = parse_value_type(callee.params[i].type).value_or(ValueType::Any);
      a.value = operand(v.items[i]);
      c.args.push_back(std::move(a));
    }
    return c;
  }

  Operand operand(const Value& v) {
    Operand o;
    o.range = v.range;
    switch (v.kind) {
      case Value::Kind::Number:
      case Value::Kind::Inf:
        o.kind = Operand::Kind::Number;
        o.type = is_length(v.unit) ? ValueType::Length : is_angle(v.unit) ? ValueType::Angle : ValueType::Number;
        o.si = number_si(v).value_or(0.0);
        break;
      case Value::Kind::Bool:
        o.kind = Operand::Kind::Bool;
        o.type = ValueType::Bool;
        o.flag = v.flag;
        break;
      case Value::Kind::String:
        o.kind = Operand::Kind::String;
        o.type = ValueType::String;
        o.text = v.text;
        break;
      case Value::Kind::Arith: {
        o.kind = Operand::Kind::Arith;
        o.text = v.text;
        o.operands.push_back(operand(v.items.at(0)));
        o.operands.push_back(operand(v.items.at(1)));
        // The checker's rules (sema_plans.cpp, arithmetic_type): the quantity that results.
        const ValueType l = o.operands[0].type, r = o.operands[1].type;
        if (v.text == "+" || v.text == "-") o.type = l;
        else if (v.text == "*") o.type = l == ValueType::Number ? r : l;
        else o.type = r == ValueType::Number ? l : ValueType::Number;
        break;
      }
      case Value::Kind::Tuple:
        if (v.items.size() == 1 && v.unit == Unit::None) return operand(v.items.front());  // parentheses: (a - b) * 2
        o.kind = Operand::Kind::Vector;
        o.type = ValueType::Vector;
        for (const auto& i : v.items) o.vector.push_back(number_si(i, collective_unit(v)).value_or(0.0));
        break;
      case Value::Kind::Wp:
        o.kind = v.where.empty() ? Operand::Kind::Wp : Operand::Kind::Query;
        o.type = v.where.empty() ? ValueType::Wp : ValueType::Query;
        o.text = print(v);  // with `where`: the text the store's query() takes
        break;
      case Value::Kind::Call:
        o.kind = Operand::Kind::Call;
        o.call.push_back(call(v));
        o.type = o.call.front().returns;
        break;
      case Value::Kind::Name: {
        if (auto let = lets_.find(v.text); let != lets_.end()) return operand(*let->second);  // evaluated where used
        o.text = v.text;
        if (auto param = params_.find(v.text); param != params_.end()) {
          o.kind = Operand::Kind::Param;
          o.type = param->second;
          break;
        }
        const auto it = decls_.find(v.text);
        if (it != decls_.end() && std::holds_alternative<QueryDecl>(it->second->body)) {
          const auto& q = std::get<QueryDecl>(it->second->body);
          o.kind = Operand::Kind::Query;
          o.type = ValueType::Query;
          o.text = print(q.wp) + " where " + print(q.where);
        } else if (it != decls_.end() && std::holds_alternative<ShapeDecl>(it->second->body)) {
          o.kind = Operand::Kind::Shape;
          o.type = ValueType::Wp;
          o.wp = print(std::get<ShapeDecl>(it->second->body).wp);
        } else {
          o.kind = Operand::Kind::Belief;
          o.type = ValueType::Belief;
        }
        break;
      }
      default:
        // The checker only lets the kinds above through to skills and conditions.
        sink_.error(v.range, fmt::format("{} cannot be an argument or operand", print(v)));
        break;
    }
    return o;
  }

  Step step(const Action& a) {
    Step s;
    if (a.kind == Action::Kind::Call) {
      const auto it = skills_.find(a.call.text) ? decls_.end() : decls_.find(a.call.text);
      if (it != decls_.end() && std::holds_alternative<PlanDecl>(it->second->body)) {
        s.kind = Step::Kind::Plan;
        s.skill = plan_call(a.call, std::get<PlanDecl>(it->second->body));
        return s;
      }
      s.kind = Step::Kind::Skill;
      s.skill = call(a.call);
      return s;
    }
    s.kind = Step::Kind::Trace;
    s.trace = trace(a);
    return s;
  }

  TraceProgram trace(const Action& a) {
    TraceProgram t;
    t.range = a.range;
    t.actuator = a.actuator == "camera" ? Actuator::Camera : a.actuator == "arm" ? Actuator::Arm : Actuator::Base;
    const WpExpr* wp = a.wp.empty() ? nullptr : &a.wp.front();
    if (!wp) {
      const auto it = decls_.find(a.shape);
      if (it == decls_.end() || !std::holds_alternative<ShapeDecl>(it->second->body)) return t;  // reported by the checker
      wp = &std::get<ShapeDecl>(it->second->body).wp;
      t.shape = a.shape;
    }
    t.wp = print(*wp);
    auto points = generate_points(*wp, options_);
    if (!points) {
      sink_.error(a.range, points.error().message);
      return t;
    }
    t.points = points->size();
    const std::string what = t.shape.empty() ? fmt::format("'{}'", t.wp) : fmt::format("shape '{}'", t.shape);
    switch (t.actuator) {
      case Actuator::Base: {
        // The base drives in the floor plane (§3.6.8.1): a WP off z = 0 cannot be driven.
        for (const auto& p : points->points())
          if (std::abs(p[2]) > kFloorTolerance_m) {
            sink_.error(a.range, fmt::format("trace with base: {} is not in the floor plane (it generates ({}, {}, {}) m); "
                                             "the base drives only in x and y",
                                             what, rounded(p[0]), rounded(p[1]), rounded(p[2])));
            return t;
          }
        for (const auto& c : lower_to_base(*points)) {
          if (c.op == BaseCommand::Op::Rotate) t.commands.push_back({MotionCommand::Op::Rotate, c.value / kRadToDeg, 0.0});
          else t.commands.push_back({MotionCommand::Op::Translate, c.value, 0.0});
        }
        break;
      }
      case Actuator::Camera: {
        const Component* cam = find_component(program_, "camera");
        t.camera = CameraParams{point_property(cam, "position", {0, 0, 0}), number_property(cam, "height", 1.0)};
        for (const auto& pt : lower_to_camera(*points, t.camera)) t.commands.push_back({MotionCommand::Op::Aim, pt[0], pt[1]});
        break;
      }
      case Actuator::Arm: {
        const Component* arm = find_component(program_, "arm");
        t.arm = ArmParams{number_property(arm, "link", 0.5), point_property(arm, "base", {0, 0, 0})};
        std::size_t unreachable = 0;
        for (const auto& q : lower_to_arm(*points, t.arm, &unreachable)) t.commands.push_back({MotionCommand::Op::Joints, q[0], q[1]});
        if (unreachable > 0) {
          sink_.error(a.range, fmt::format("trace with arm: {} of the {} points of {} are out of reach (two {} m links at ({}, {}) m "
                                           "reach at most {} m)",
                                           unreachable, t.points, what, rounded(t.arm.link_m), rounded(t.arm.base[0]),
                                           rounded(t.arm.base[1]), rounded(2 * t.arm.link_m)));
          return t;
        }
        break;
      }
    }
    if (t.commands.empty())
      sink_.error(a.range, fmt::format("trace with {}: {} yields no commands ({} point{} that do{} not move the {})", a.actuator, what,
                                       t.points, t.points == 1 ? "" : "s", t.points == 1 ? "es" : "", a.actuator));
    return t;
  }

  const Program& program_;
  const SkillManifest& skills_;
  const PointOptions& options_;
  DiagnosticSink& sink_;
  std::map<std::string, const Decl*> decls_;
  std::map<std::string, const Value*> lets_;  // the plan being lowered
  std::map<std::string, ValueType> params_;   // its parameters
};

// ---------------------------------------------------------------- JSON ----

nlohmann::json si_json(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return rounded(v);
}

nlohmann::json call_json(const SkillCall& c);

nlohmann::json operand_json(const Operand& o) {
  nlohmann::json j;
  switch (o.kind) {
    case Operand::Kind::Number: j = {{"kind", "number"}, {"type", type_name(o.type)}, {"si", si_json(o.si)}}; break;
    case Operand::Kind::Bool: j = {{"kind", "bool"}, {"value", o.flag}}; break;
    case Operand::Kind::String: j = {{"kind", "string"}, {"value", o.text}}; break;
    case Operand::Kind::Vector: {
      nlohmann::json v = nlohmann::json::array();
      for (double x : o.vector) v.push_back(si_json(x));
      j = {{"kind", "vector"}, {"si", std::move(v)}};
      break;
    }
    case Operand::Kind::Belief: j = {{"kind", "belief"}, {"name", o.text}}; break;
    case Operand::Kind::Shape: j = {{"kind", "shape"}, {"name", o.text}, {"wp", o.wp}}; break;
    case Operand::Kind::Wp: j = {{"kind", "wp"}, {"wp", o.text}}; break;
    case Operand::Kind::Call: j = {{"kind", "call"}, {"type", type_name(o.type)}, {"call", call_json(o.call.front())}}; break;
    case Operand::Kind::Arith:
      j = {{"kind", "arith"}, {"op", o.text}, {"type", type_name(o.type)}, {"operands", {operand_json(o.operands.at(0)), operand_json(o.operands.at(1))}}};
      break;
    case Operand::Kind::Param: j = {{"kind", "param"}, {"name", o.text}, {"type", type_name(o.type)}}; break;
    case Operand::Kind::Query: j = {{"kind", "query"}, {"query", o.text}}; break;
  }
  return j;
}

nlohmann::json call_json(const SkillCall& c) {
  nlohmann::json args = nlohmann::json::array();
  for (const auto& a : c.args)
    args.push_back({{"param", a.param}, {"type", type_name(a.param_type)}, {"value", operand_json(a.value)}});
  return {{"skill", c.skill}, {"returns", type_name(c.returns)}, {"args", std::move(args)}};
}

nlohmann::json condition_json(const Condition& c) {
  switch (c.kind) {
    case Condition::Kind::Call: return {{"op", "call"}, {"call", call_json(c.call.front())}};
    case Condition::Kind::Not: return {{"op", "not"}, {"operand", condition_json(c.operands.front())}};
    case Condition::Kind::And:
    case Condition::Kind::Or: {
      nlohmann::json operands = nlohmann::json::array();
      for (const auto& o : c.operands) operands.push_back(condition_json(o));
      return {{"op", c.kind == Condition::Kind::And ? "and" : "or"}, {"operands", std::move(operands)}};
    }
    case Condition::Kind::Compare:
      return {{"op", "compare"}, {"compare", op_name(c.op)}, {"left", operand_json(c.sides[0])}, {"right", operand_json(c.sides[1])}};
  }
  return nullptr;
}

nlohmann::json optional_condition(const std::optional<Condition>& c) { return c ? condition_json(*c) : nlohmann::json(nullptr); }

nlohmann::json trace_json(const TraceProgram& t) {
  nlohmann::json j{{"kind", "trace"}, {"actuator", actuator_name(t.actuator)}, {"wp", t.wp}};
  if (!t.shape.empty()) j["shape"] = t.shape;
  j["points"] = t.points;
  if (t.actuator == Actuator::Camera)
    j["camera"] = {{"position_m", {rounded(t.camera.position[0]), rounded(t.camera.position[1])}}, {"height_m", rounded(t.camera.height_m)}};
  if (t.actuator == Actuator::Arm)
    j["arm"] = {{"link_m", rounded(t.arm.link_m)}, {"base_m", {rounded(t.arm.base[0]), rounded(t.arm.base[1])}}};
  nlohmann::json commands = nlohmann::json::array();
  for (const auto& c : t.commands) {
    switch (c.op) {
      case MotionCommand::Op::Rotate: commands.push_back({{"op", "rotate"}, {"angle_rad", rounded(c.a)}}); break;
      case MotionCommand::Op::Translate: commands.push_back({{"op", "translate"}, {"distance_m", rounded(c.a)}}); break;
      case MotionCommand::Op::Aim: commands.push_back({{"op", "aim"}, {"pan_rad", rounded(c.a)}, {"tilt_rad", rounded(c.b)}}); break;
      case MotionCommand::Op::Joints:
        commands.push_back({{"op", "joints"}, {"theta1_rad", rounded(c.a)}, {"theta2_rad", rounded(c.b)}});
        break;
    }
  }
  j["commands"] = std::move(commands);
  if (t.actuator == Actuator::Base) {
    // Where the trace leaves the robot (issue 21 §5), in the robot frame at
    // its start (X right, Y forward, §3.4): a plan that continues or returns
    // starts from here. heading_deg: the turn from the start, + counter-clockwise.
    double x = 0.0, y = 0.0, heading = 0.0;
    for (const auto& c : t.commands) {
      if (c.op == MotionCommand::Op::Rotate) heading += c.a;
      if (c.op == MotionCommand::Op::Translate) x += -std::sin(heading) * c.a, y += std::cos(heading) * c.a;
    }
    const double deg = std::remainder(heading, 2 * M_PI) * 180.0 / M_PI;
    j["leaves_robot_at"] = {{"x_m", rounded(x)}, {"y_m", rounded(y)}, {"heading_deg", rounded(deg)}};
  }
  return j;
}

}  // namespace

std::optional<ValueType> parse_value_type(std::string_view name) {
  static const std::pair<std::string_view, ValueType> names[] = {
      {"action", ValueType::Action}, {"bool", ValueType::Bool},     {"number", ValueType::Number}, {"length", ValueType::Length},
      {"angle", ValueType::Angle},   {"string", ValueType::String}, {"vector", ValueType::Vector}, {"belief", ValueType::Belief},
      {"wp", ValueType::Wp},         {"plane", ValueType::Plane},   {"line", ValueType::Line},     {"point", ValueType::Point},
      {"pose", ValueType::Pose},     {"target", ValueType::Target}, {"query", ValueType::Query}, {"any", ValueType::Any}};
  for (const auto& [n, t] : names)
    if (n == name) return t;
  return std::nullopt;
}

const char* type_name(ValueType type) {
  switch (type) {
    case ValueType::Action: return "action";
    case ValueType::Bool: return "bool";
    case ValueType::Number: return "number";
    case ValueType::Length: return "length";
    case ValueType::Angle: return "angle";
    case ValueType::String: return "string";
    case ValueType::Vector: return "vector";
    case ValueType::Belief: return "belief";
    case ValueType::Wp: return "wp";
    case ValueType::Plane: return "plane";
    case ValueType::Line: return "line";
    case ValueType::Point: return "point";
    case ValueType::Pose: return "pose";
    case ValueType::Target: return "target";
    case ValueType::Query: return "query";
    case ValueType::Any: return "any";
  }
  return "any";
}

const char* actuator_name(Actuator actuator) {
  switch (actuator) {
    case Actuator::Base: return "base";
    case Actuator::Camera: return "camera";
    case Actuator::Arm: return "arm";
  }
  return "base";
}

const Plan* PlanProgram::find_plan(const std::string& name) const {
  for (const auto& p : plans)
    if (p.name == name) return &p;
  return nullptr;
}

PlanProgram lower_plans(const Program& program, const SkillManifest& skills, const PointOptions& options, DiagnosticSink& sink) {
  return Lowering(program, skills, options, sink).run();
}

nlohmann::json to_json(const PlanProgram& program) {
  nlohmann::json plans = nlohmann::json::array(), goals = nlohmann::json::array();
  for (const auto& p : program.plans) {
    nlohmann::json states = nlohmann::json::array();
    for (std::size_t i = 0; i < p.states.size(); ++i) {
      const PlanState& s = p.states[i];
      nlohmann::json transitions = nlohmann::json::array();
      for (const auto& t : s.transitions) {
        nlohmann::json steps = nlohmann::json::array();
        for (const auto& step : t.steps) {
          if (step.kind == Step::Kind::Trace) {
            steps.push_back(trace_json(step.trace));
          } else if (step.kind == Step::Kind::Plan) {
            nlohmann::json args = nlohmann::json::array();
            for (const auto& a : step.skill.args)
              args.push_back({{"param", a.param}, {"type", type_name(a.param_type)}, {"value", operand_json(a.value)}});
            steps.push_back({{"kind", "plan"}, {"plan", step.skill.skill}, {"args", std::move(args)}});
          } else {
            nlohmann::json j = call_json(step.skill);
            j["kind"] = "skill";
            steps.push_back(std::move(j));
          }
        }
        transitions.push_back({{"guard", optional_condition(t.guard)},
                               {"steps", std::move(steps)},
                               {"next", t.target},
                               {"next_name", t.target == kDone ? std::string("done") : p.states[static_cast<std::size_t>(t.target)].name}});
      }
      auto state_name = [&](std::int32_t t) { return t == kDone ? std::string("done") : p.states[static_cast<std::size_t>(t)].name; };
      nlohmann::json state{{"index", i}, {"name", s.name}, {"transitions", std::move(transitions)}};
      if (s.timeout)
        state["timeout"] = {{"limit", rounded(s.timeout->limit)}, {"unit", s.timeout->cycles ? "cycles" : "s"}, {"next", s.timeout->target},
                            {"next_name", state_name(s.timeout->target)}};
      states.push_back(std::move(state));
    }
    nlohmann::json plan{{"name", p.name},
                        {"priority", p.priority ? nlohmann::json(*p.priority) : nlohmann::json(nullptr)},
                        {"when", optional_condition(p.when)},
                        {"start", p.start},
                        {"states", std::move(states)}};
    // Issue 21's parts only where a plan has them: older plans' IR is unchanged.
    if (!p.params.empty()) {
      nlohmann::json params = nlohmann::json::array();
      for (const auto& prm : p.params)
        params.push_back({{"name", prm.name}, {"type", type_name(prm.type)}, {"default", prm.fallback ? operand_json(*prm.fallback) : nlohmann::json(nullptr)}});
      plan["params"] = std::move(params);
    }
    auto named = [&](std::int32_t t) { return nlohmann::json{{"next", t}, {"next_name", t == kDone ? std::string("done") : p.states[static_cast<std::size_t>(t)].name}}; };
    if (p.on_bump) plan["on_bump"] = named(*p.on_bump);
    if (p.on_failure) plan["on_failure"] = named(*p.on_failure);
    if (p.on_preempt != kResume) plan["on_preempt"] = named(p.on_preempt);
    if (p.urgent) plan["urgent"] = true;
    plans.push_back(std::move(plan));
  }
  for (const auto& g : program.goals)
    goals.push_back({{"name", g.name}, {"priority", g.priority}, {"plan", g.plan}, {"plan_index", g.plan_index}, {"when", optional_condition(g.when)}});
  return nlohmann::json{{"format", kPlanIrFormat}, {"version", kPlanIrVersion}, {"plans", std::move(plans)}, {"goals", std::move(goals)}};
}

namespace {
// The point of distance_from(P) / nearest_to(P), in metres ((x, y) m: z = 0).
nlohmann::json query_point_json(const Value& call) {
  nlohmann::json v = nlohmann::json::array();
  if (call.items.size() == 1 && call.items.front().kind == Value::Kind::Tuple) {
    const Value& t = call.items.front();
    for (const auto& i : t.items) v.push_back(rounded(number_si(i, collective_unit(t)).value_or(0)));
    if (v.size() == 2) v.push_back(0.0);
  }
  return v;
}

void constraints_json(const Expr& e, nlohmann::json& out) {
  switch (e.kind) {
    case Expr::Kind::And:
      for (const auto& a : e.args) constraints_json(a, out);
      return;
    case Expr::Kind::Or: {
      nlohmann::json any = nlohmann::json::array();
      for (const auto& a : e.args) {
        nlohmann::json branch = nlohmann::json::array();
        constraints_json(a, branch);
        any.push_back(std::move(branch));
      }
      out.push_back({{"any", std::move(any)}});
      return;
    }
    case Expr::Kind::Not: {
      nlohmann::json inner = nlohmann::json::array();
      constraints_json(e.args[0], inner);
      out.push_back({{"not", std::move(inner)}});
      return;
    }
    case Expr::Kind::Value:
      if (e.value().text == kNearestTo) {
        out.push_back({{"nearest_to", query_point_json(e.value())}});
        return;
      }
      out.push_back({{"skill", e.value().text}, {"text", print(e)}});
      return;
    case Expr::Kind::Compare: {
      nlohmann::json target;
      if (e.rhs().kind == Value::Kind::Name) target = {{"belief", e.rhs().text}};
      else if (e.rhs().kind == Value::Kind::Tuple) {
        nlohmann::json v = nlohmann::json::array();
        for (const auto& i : e.rhs().items) v.push_back(rounded(number_si(i, collective_unit(e.rhs())).value_or(0)));
        target = {{"vector", std::move(v)}};
      } else target = value_json(e.rhs());
      if (e.lhs().kind == Value::Kind::Call && e.lhs().text == "distance_from") {
        out.push_back({{"property", "distance_from"}, {"from", query_point_json(e.lhs())}, {"op", e.op}, {"target", std::move(target)}});
        return;
      }
      out.push_back({{"property", e.lhs().kind == Value::Kind::Name ? e.lhs().text : print(e.lhs())}, {"op", e.op}, {"target", std::move(target)}});
      return;
    }
  }
}
}  // namespace

nlohmann::json query_ir(const Program& program) {
  nlohmann::json queries = nlohmann::json::array();
  for (const auto& d : program.decls) {
    const auto* q = std::get_if<QueryDecl>(&d.body);
    if (!q) continue;
    const WpTree tree = WpTree::build(q->wp);
    nlohmann::json levels = nlohmann::json::array();
    for (const auto& l : tree.levels) levels.push_back({{"group", group_symbol(l.group)}, {"order", l.order.to_string()}});
    nlohmann::json constraints = nlohmann::json::array();
    constraints_json(q->where, constraints);
    queries.push_back({{"name", d.name}, {"pattern", print(q->wp)}, {"tree", std::move(levels)},
                       {"where", print(q->where)}, {"constraints", std::move(constraints)}});
  }
  return nlohmann::json{{"queries", std::move(queries)}};
}

}  // namespace wpca::lang
