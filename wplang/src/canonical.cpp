// The canonical form (--emit=canonical): one text for programs that mean the
// same (docs/language.md §5). Lengths are in metres and angles in degrees;
// direct products are flat, with R2 inside a product written R x R.
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>
#include <type_traits>

#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::lang {

namespace {

// value / 10^places, computed on the decimal digits so that 50 cm is exactly
// the 0.5 m a user would write (not 50 * 0.01).
double shift_decimal(double value, int places) {
  if (value == 0.0 || !std::isfinite(value)) return value;
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific);
  if (ec != std::errc()) return value / std::pow(10.0, places);
  std::string text(buffer, end);  // d.ddde±XX
  const std::size_t e = text.find('e');
  const int exponent = std::atoi(text.c_str() + e + 1) - places;
  text = text.substr(0, e + 1) + std::to_string(exponent);
  return std::strtod(text.c_str(), nullptr);
}

Unit canonical_unit(Unit u) { return is_length(u) ? Unit::Metre : is_angle(u) ? Unit::Degree : Unit::None; }

double to_canonical(double x, Unit u) {
  switch (u) {
    case Unit::Centimetre: return shift_decimal(x, 2);
    case Unit::Millimetre: return shift_decimal(x, 3);
    case Unit::Radian: return x * (180.0 / M_PI);
    default: return x;
  }
}

// Whether the plain numbers among `v`'s items take the unit of their siblings
// (sema's collective_unit): in tuples and lists, and in the pose calls.
bool items_share_unit(const Value& v) {
  if (v.kind == Value::Kind::Tuple || v.kind == Value::Kind::List) return true;
  return v.kind == Value::Kind::Call && (v.text == "rot_x" || v.text == "rot_y" || v.text == "rot_z" || v.text == "translate");
}

void canonical_value(Value& v, Unit outer);
void canonical_wp(WpExpr& wp);

void canonical_expr(Expr& e) {
  for (auto& o : e.operands) canonical_value(o, Unit::None);
  for (auto& a : e.args) canonical_expr(a);
}

void canonical_value(Value& v, Unit outer) {
  if (v.kind == Value::Kind::Number) {
    v.number = to_canonical(v.number, v.unit != Unit::None ? v.unit : outer);
    v.unit = canonical_unit(v.unit);
    return;
  }
  if (v.kind == Value::Kind::Wp) {
    for (auto& w : v.wp) canonical_wp(w);
    for (auto& e : v.where) canonical_expr(e);
    return;
  }
  Unit inner = Unit::None;
  if (items_share_unit(v)) {
    const Unit own = collective_unit(v);  // the written unit, or the one its items agree on
    inner = own != Unit::None ? own : (v.kind == Value::Kind::Call ? Unit::None : outer);
  }
  for (auto& i : v.items) canonical_value(i, inner);
  v.unit = canonical_unit(v.unit);
}

bool plain(const WpGroup& g) { return g.tag.empty() && g.annotations.empty(); }

void canonical_group(WpGroup& g) {
  for (auto& a : g.annotations) canonical_value(a.value, Unit::None);
  if (g.kind != GroupKind::Product) return;
  std::vector<WpGroup> flat;
  for (auto& f : g.factors) {
    canonical_group(f);
    if (plain(f) && f.kind == GroupKind::Product) {
      for (auto& inner : f.factors) flat.push_back(std::move(inner));
    } else if (plain(f) && f.kind == GroupKind::Translation2) {
      WpGroup r;
      r.kind = GroupKind::Translation;
      r.range = f.range;
      flat.push_back(r);
      flat.push_back(r);
    } else {
      flat.push_back(std::move(f));
    }
  }
  const auto plain_r = [](const WpGroup& f) { return f.kind == GroupKind::Translation && plain(f); };
  if (flat.size() == 2 && plain_r(flat[0]) && plain_r(flat[1])) {
    g.kind = GroupKind::Translation2;  // [R x R] is R2, as the parser reads it
    g.factors.clear();
  } else {
    g.factors = std::move(flat);
  }
}

void canonical_wp(WpExpr& wp) {
  for (auto& g : wp.groups) canonical_group(g);
}

void canonical_components(std::vector<Component>& list) {
  for (auto& c : list)
    for (auto& p : c.properties) canonical_value(p.value, Unit::None);
}

void canonical_actions(std::vector<Action>& actions) {
  for (auto& a : actions) {
    canonical_value(a.call, Unit::None);
    for (auto& w : a.wp) canonical_wp(w);
    canonical_actions(a.body);
  }
}

void canonical_branch(Branch& b) { canonical_actions(b.actions); }

}  // namespace

Program canonicalize(Program program) {
  for (auto& d : program.decls) {
    std::visit(
        [&](auto& body) {
          using T = std::decay_t<decltype(body)>;
          if constexpr (std::is_same_v<T, ShapeDecl>) {
            canonical_wp(body.wp);
          } else if constexpr (std::is_same_v<T, QueryDecl>) {
            canonical_wp(body.wp);
            canonical_expr(body.where);
          } else if constexpr (std::is_same_v<T, BeliefDecl>) {
            canonical_value(body.value, Unit::None);
            if (body.uncertainty) canonical_value(*body.uncertainty, Unit::None);
          } else if constexpr (std::is_same_v<T, RobotDecl>) {
            canonical_components(body.components);
          } else if constexpr (std::is_same_v<T, WorldDecl>) {
            canonical_components(body.items);
          } else if constexpr (std::is_same_v<T, PlanDecl>) {
            if (body.priority) canonical_value(*body.priority, Unit::None);
            for (auto& p : body.params)
              if (p.fallback) canonical_value(*p.fallback, Unit::None);
            for (auto& l : body.lets) canonical_value(l.value, Unit::None);
            if (body.when) canonical_expr(*body.when);
            for (auto& s : body.states) {
              if (s.timeout) canonical_value(s.timeout->limit, Unit::None);
              for (auto& g : s.guards) {
                canonical_expr(g.condition);
                canonical_branch(g.branch);
              }
              canonical_branch(s.otherwise);
            }
          } else if constexpr (std::is_same_v<T, GoalDecl>) {
            canonical_value(body.priority, Unit::None);
            if (body.when) canonical_expr(*body.when);
          }
        },
        d.body);
  }
  return program;
}

ExprUnit canonicalize(ExprUnit unit) {
  if (unit.wp) canonical_wp(*unit.wp);
  return unit;
}

WpExpr canonicalize(WpExpr wp) {
  canonical_wp(wp);
  return wp;
}

}  // namespace wpca::lang
