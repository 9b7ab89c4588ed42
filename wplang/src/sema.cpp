// Semantic analysis (docs/language.md §2-3), one pass per concern: names and
// beliefs here; WPs, values, schemas and plans in sema_*.cpp; WPCS in wpcs.cpp.
#include "sema_internal.hpp"

#include <cmath>
#include <type_traits>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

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

namespace sema_detail {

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
            value(body.priority, PropertyType::Integer, "a goal's priority");
            const Decl* target = lookup(body.plan);
            if (!target)
              sink_.error(body.plan_range, fmt::format("goal '{}' achieves '{}', but no plan has that name", d.name, body.plan));
            else if (!std::holds_alternative<PlanDecl>(target->body))
              sink_.error(body.plan_range,
                          fmt::format("goal '{}' achieves '{}', which is a {}, not a plan", d.name, body.plan, target->keyword()));
            else
              for (const auto& p : std::get<PlanDecl>(target->body).params)
                if (!p.fallback)
                  sink_.error(body.plan_range, fmt::format("goal '{}' achieves '{}', whose parameter '{}' has no default: a goal starts a "
                                                           "plan without arguments (give it one: {}: {} = ...)",
                                                           d.name, body.plan, p.name, p.name, p.type));
            if (body.when) condition(*body.when);
          }
        },
        d.body);
  }
  plan_calls_cycle();
}


// ------------------------------------------------------------ beliefs ----

void Checker::belief(const Decl& d, const BeliefDecl& b) {
  // Appendix A: the belief types of the innate store, plus WP beliefs.
  static const std::map<std::string, PropertyType> types{{"POSE", PropertyType::Pose},  {"VECTOR", PropertyType::Numbers}, {"ACTION", PropertyType::Bool},
                                                 {"FACT", PropertyType::Any},   {"IMAGE2", PropertyType::Text},    {"WP", PropertyType::Wp}};
  const auto it = types.find(b.type);
  if (it == types.end()) {
    sink_.error(b.type_range, fmt::format("unknown belief type '{}' (known: ACTION, FACT, IMAGE2, POSE, VECTOR, WP)", b.type));
  } else if (b.type == "FACT") {
    const bool ok = b.value.kind == Value::Kind::Bool || plain_number(b.value, Unit::None) || b.value.kind == Value::Kind::Name;
    if (!ok) sink_.error(b.value.range, fmt::format("the value of FACT belief '{}' must be true, false, a number or a name, got {}", d.name, describe_value(b.value)));
  } else if (b.type == "VECTOR") {
    value(b.value, PropertyType::Numbers, fmt::format("the value of VECTOR belief '{}'", d.name));
  } else {
    value(b.value, it->second, fmt::format("the value of {} belief '{}'", b.type, d.name));
  }
  if (b.uncertainty) value(*b.uncertainty, PropertyType::Uncertainty, fmt::format("the uncertainty of belief '{}'", d.name));
}


}  // namespace sema_detail

void check_program(const Program& program, const SkillManifest& skills, DiagnosticSink& sink) {
  sema_detail::Checker checker(program, skills, sink);
  checker.run();
}

void check_wp(const WpExpr& wp, DiagnosticSink& sink) {
  const Program empty;
  const SkillManifest no_skills;
  sema_detail::Checker checker(empty, no_skills, sink);
  checker.wp(wp);
}


}  // namespace wpca::lang
