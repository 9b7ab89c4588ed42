#include <type_traits>

#include <fmt/format.h>

#include "wpca/wplang/printer.hpp"

namespace wpca::lang {

namespace {

class Dumper {
 public:
  std::string out;

  void line(int depth, const std::string& text, const SourceRange& r) {
    out += fmt::format("{}{} @{}:{}\n", std::string(2 * static_cast<std::size_t>(depth), ' '), text, r.begin.line, r.begin.column);
  }

  void value(int d, const Value& v, const std::string& label = "") {
    const std::string prefix = label.empty() ? "" : label + " ";
    const char* unit = units::symbol(v.unit);
    const std::string u = *unit ? fmt::format(" [{}]", unit) : "";
    switch (v.kind) {
      case Value::Kind::Number: line(d, fmt::format("{}number {}{}", prefix, format_number(v.number), u), v.range); return;
      case Value::Kind::Bool: line(d, fmt::format("{}bool {}", prefix, v.flag), v.range); return;
      case Value::Kind::Inf: line(d, prefix + "inf", v.range); return;
      case Value::Kind::String: line(d, fmt::format("{}string {:?}", prefix, v.text), v.range); return;
      case Value::Kind::Name: line(d, fmt::format("{}name {}", prefix, v.text), v.range); return;
      case Value::Kind::Wp:
        line(d, prefix + "wp", v.range);
        wp(d + 1, v.wp.front());
        for (const auto& w : v.where) {
          line(d + 1, "where", w.range);
          expr(d + 2, w);
        }
        return;
      default: break;
    }
    const char* kind = v.kind == Value::Kind::Tuple ? "tuple" : v.kind == Value::Kind::List ? "list"
                     : v.kind == Value::Kind::Size ? "size" : v.kind == Value::Kind::Call ? "call"
                     : v.kind == Value::Kind::Arith ? "arith" : "chain";
    const bool named = v.kind == Value::Kind::Call || v.kind == Value::Kind::Arith;
    line(d, fmt::format("{}{}{}{}", prefix, kind, named ? " " + v.text : "", u), v.range);
    for (const auto& i : v.items) value(d + 1, i);
  }

  void group(int d, const WpGroup& g) {
    static const char* names[] = {"identity e", "translation R", "translation R2", "cyclic Z", "rotation O", "finite-translation T", "product"};
    std::string text = std::string("group ") + names[static_cast<int>(g.kind)];
    if (g.kind == GroupKind::Cyclic) text += g.digits;
    if (!g.tag.empty()) text += " :" + g.tag;
    line(d, text, g.range);
    for (const auto& f : g.factors) group(d + 1, f);
    for (const auto& a : g.annotations) value(d + 1, a.value, "annotation " + a.key + ":");
  }

  void wp(int d, const WpExpr& w) {
    line(d, fmt::format("wreath ({} group{}, root {})", w.groups.size(), w.groups.size() == 1 ? "" : "s", print(w.groups.back())), w.range);
    for (const auto& g : w.groups) group(d + 1, g);
  }

  void expr(int d, const Expr& e) {
    switch (e.kind) {
      case Expr::Kind::Value: value(d, e.value()); return;
      case Expr::Kind::Not: line(d, "not", e.range); break;
      case Expr::Kind::And: line(d, "and", e.range); break;
      case Expr::Kind::Or: line(d, "or", e.range); break;
      case Expr::Kind::Compare:
        line(d, "compare " + e.op, e.range);
        value(d + 1, e.lhs());
        value(d + 1, e.rhs());
        return;
    }
    for (const auto& a : e.args) expr(d + 1, a);
  }

  void actions(int d, const std::vector<Action>& list) {
    for (const auto& a : list) {
      if (a.kind == Action::Kind::Trace) {
        line(d, "trace with " + a.actuator, a.range);
        if (a.wp.empty()) line(d + 1, "shape " + a.shape, a.shape_range);
        else wp(d + 1, a.wp.front());
      } else if (a.kind == Action::Kind::Repeat) {
        value(d, a.call, "repeat");
        actions(d + 1, a.body);
      } else {
        value(d, a.call, "action");
      }
    }
  }

  void branch(int d, const Branch& b) {
    line(d, "-> " + b.target, b.target_range);
    actions(d + 1, b.actions);
  }

  void components(int d, const std::vector<Component>& list) {
    for (const auto& c : list) {
      line(d, fmt::format("{} {}{}", c.kind, c.name, c.type.empty() ? "" : " : " + c.type), c.range);
      for (const auto& p : c.properties) value(d + 1, p.value, p.key + ":");
    }
  }

  void decl(const Decl& decl) {
    line(0, decl.name.empty() ? std::string(decl.keyword()) : fmt::format("{} {}", decl.keyword(), decl.name), decl.range);
    std::visit(
        [&](const auto& b) {
          using T = std::decay_t<decltype(b)>;
          if constexpr (std::is_same_v<T, ImportDecl>) line(1, fmt::format("path {:?}", b.path), b.path_range);
          else if constexpr (std::is_same_v<T, ShapeDecl>) wp(1, b.wp);
          else if constexpr (std::is_same_v<T, WpcsDecl>) line(1, fmt::format("wpcs {:?}", b.text), b.text_range);
          else if constexpr (std::is_same_v<T, QueryDecl>) {
            wp(1, b.wp);
            line(1, "where", b.where.range);
            expr(2, b.where);
          } else if constexpr (std::is_same_v<T, BeliefDecl>) {
            line(1, "type " + b.type, b.type_range);
            value(1, b.value, "value");
            if (b.uncertainty) value(1, *b.uncertainty, "uncertainty");
          } else if constexpr (std::is_same_v<T, RobotDecl>) components(1, b.components);
          else if constexpr (std::is_same_v<T, WorldDecl>) components(1, b.items);
          else if constexpr (std::is_same_v<T, PlanDecl>) {
            for (const auto& p : b.params) {
              line(1, fmt::format("param {} : {}", p.name, p.type), p.range);
              if (p.fallback) value(2, *p.fallback, "default");
            }
            if (b.priority) value(1, *b.priority, "priority");
            for (const auto& l : b.lets) value(1, l.value, "let " + l.name + " =");
            for (const auto& r : b.urgent_ranges) line(1, "urgent", r);
            for (const auto& h : b.handlers) line(1, fmt::format("on {} -> {}", h.event, h.target), h.range);
            if (b.when) {
              line(1, "when", b.when->range);
              expr(2, *b.when);
            }
            for (const auto& s : b.states) {
              line(1, "state " + s.name, s.range);
              for (const auto& g : s.guards) {
                line(2, "if", g.condition.range);
                expr(3, g.condition);
                branch(3, g.branch);
              }
              line(2, "else", s.otherwise.range);
              branch(3, s.otherwise);
              if (s.timeout) {
                line(2, fmt::format("timeout {} -> {}", s.timeout->unit, s.timeout->target), s.timeout->range);
                value(3, s.timeout->limit, "limit");
              }
            }
          } else if constexpr (std::is_same_v<T, GoalDecl>) {
            value(1, b.priority, "priority");
            line(1, "achieve " + b.plan, b.plan_range);
            if (b.when) {
              line(1, "when", b.when->range);
              expr(2, *b.when);
            }
          }
        },
        decl.body);
  }
};

}  // namespace

std::string dump_ast(const Program& program) {
  Dumper d;
  for (const auto& decl : program.decls)
    if (!decl.imported) d.decl(decl);
  return d.out;
}

std::string dump_ast(const ExprUnit& unit) {
  Dumper d;
  if (unit.wp) d.wp(0, *unit.wp);
  if (unit.wpcs) d.line(0, fmt::format("wpcs {:?}", *unit.wpcs), unit.range);
  return d.out;
}

}  // namespace wpca::lang
