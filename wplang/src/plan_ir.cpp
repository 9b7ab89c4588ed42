#include "wpca/wplang/plan_ir.hpp"

#include <cmath>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"
#include "wpca/wplang/tree.hpp"

namespace wpca::lang {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kEpsilon = 1e-9;

// Rounded so the IR is stable text (golden files) and free of -0.
double rounded(double v) {
  const double r = std::round(v * 1e6) / 1e6;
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

Expected<nlohmann::json> trace_json(const Action& a, const Program& program, const PointOptions& options) {
  const WpExpr& wp = a.wp.front();
  nlohmann::json j;
  j["kind"] = "trace";
  j["wp"] = print(wp);
  j["actuator"] = a.actuator;
  auto points = generate_points(wp, options);
  if (!points) return Error{points.error().message, a.range};
  nlohmann::json commands = nlohmann::json::array();
  if (a.actuator == "base") {
    // §3.6.8.1: rotate [0, ±δθ, 0], translate [0, 0, ±d].
    for (const auto& c : lower_to_base(*points)) {
      if (c.op == BaseCommand::Op::Rotate)
        commands.push_back({{"op", "rotate"}, {"angle_deg", rounded(c.value)}, {"action", {0, rounded(c.value), 0}}});
      else
        commands.push_back({{"op", "translate"}, {"distance_m", rounded(c.value)}, {"action", {0, 0, rounded(c.value)}}});
    }
  } else if (a.actuator == "camera") {
    const Component* cam = find_component(program, "camera");
    CameraParams params{point_property(cam, "position", {0, 0, 0}), number_property(cam, "height", 1.0)};
    j["camera"] = {{"position_m", {rounded(params.position[0]), rounded(params.position[1])}}, {"height_m", rounded(params.height_m)}};
    for (const auto& pt : lower_to_camera(*points, params))
      commands.push_back({{"pan_deg", rounded(pt[0] * kRadToDeg)}, {"tilt_deg", rounded(pt[1] * kRadToDeg)}});
  } else {
    const Component* arm = find_component(program, "arm");
    ArmParams params{number_property(arm, "link", 0.5), point_property(arm, "base", {0, 0, 0})};
    std::size_t unreachable = 0;
    j["arm"] = {{"link_m", rounded(params.link_m)}, {"base_m", {rounded(params.base[0]), rounded(params.base[1])}}};
    for (const auto& q : lower_to_arm(*points, params, &unreachable))
      commands.push_back({{"theta1_deg", rounded(q[0] * kRadToDeg)}, {"theta2_deg", rounded(q[1] * kRadToDeg)}});
    j["unreachable_points"] = unreachable;
  }
  j["commands"] = std::move(commands);
  j["points"] = points->size();
  return j;
}

nlohmann::json call_json(const Value& call) {
  nlohmann::json j;
  j["kind"] = "skill";
  j["skill"] = call.text;
  nlohmann::json args = nlohmann::json::array();
  for (const auto& a : call.items) args.push_back(value_json(a));
  j["args"] = std::move(args);
  // The §3.6.8 action tuples for the three primitive actions.
  auto arg_si = [&](double scale) { return call.items.size() == 1 ? number_si(call.items[0]).value_or(NAN) * scale : NAN; };
  if (call.text == "take_data") j["action"] = {1, 0, 0};
  if (call.text == "rotate" && std::isfinite(arg_si(kRadToDeg))) j["action"] = {0, rounded(arg_si(kRadToDeg)), 0};
  if (call.text == "translate" && std::isfinite(arg_si(1.0))) j["action"] = {0, 0, rounded(arg_si(1.0))};
  return j;
}

Expected<nlohmann::json> branch_json(const Branch& b, const Expr* guard, const Program& program, const PointOptions& options) {
  nlohmann::json j;
  j["guard"] = guard ? nlohmann::json(print(*guard)) : nlohmann::json(nullptr);
  nlohmann::json actions = nlohmann::json::array();
  for (const auto& a : b.actions) {
    if (a.kind == Action::Kind::Trace) {
      auto t = trace_json(a, program, options);
      if (!t) return t.error();
      actions.push_back(std::move(*t));
    } else {
      actions.push_back(call_json(a.call));
    }
  }
  j["actions"] = std::move(actions);
  j["next"] = b.target;
  return j;
}

}  // namespace

Expected<nlohmann::json> plan_ir(const Program& program, const PointOptions& options) {
  nlohmann::json plans = nlohmann::json::array(), goals = nlohmann::json::array();
  for (const auto& d : program.decls) {
    if (const auto* p = std::get_if<PlanDecl>(&d.body)) {
      nlohmann::json plan;
      plan["name"] = d.name;
      plan["priority"] = p->priority ? nlohmann::json(p->priority->number) : nlohmann::json(nullptr);
      plan["when"] = p->when ? nlohmann::json(print(*p->when)) : nlohmann::json(nullptr);
      plan["start"] = "start";
      nlohmann::json states = nlohmann::json::array();
      for (const auto& s : p->states) {
        nlohmann::json transitions = nlohmann::json::array();
        for (const auto& g : s.guards) {
          auto b = branch_json(g.branch, &g.condition, program, options);
          if (!b) return b.error();
          transitions.push_back(std::move(*b));
        }
        auto b = branch_json(s.otherwise, nullptr, program, options);
        if (!b) return b.error();
        transitions.push_back(std::move(*b));
        states.push_back({{"name", s.name}, {"transitions", std::move(transitions)}});
      }
      plan["states"] = std::move(states);
      plans.push_back(std::move(plan));
    } else if (const auto* g = std::get_if<GoalDecl>(&d.body)) {
      goals.push_back({{"name", d.name},
                       {"priority", g->priority.number},
                       {"plan", g->plan},
                       {"when", g->when ? nlohmann::json(print(*g->when)) : nlohmann::json(nullptr)}});
    }
  }
  return nlohmann::json{{"plans", std::move(plans)}, {"goals", std::move(goals)}};
}

namespace {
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
    case Expr::Kind::Value: out.push_back({{"skill", e.value().text}, {"text", print(e)}}); return;
    case Expr::Kind::Compare: {
      nlohmann::json target;
      if (e.rhs().kind == Value::Kind::Name) target = {{"belief", e.rhs().text}};
      else if (e.rhs().kind == Value::Kind::Tuple) {
        nlohmann::json v = nlohmann::json::array();
        for (const auto& i : e.rhs().items) v.push_back(rounded(number_si(i, collective_unit(e.rhs())).value_or(0)));
        target = {{"vector", std::move(v)}};
      } else target = value_json(e.rhs());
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
