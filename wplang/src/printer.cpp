#include "wpca/wplang/printer.hpp"

#include <charconv>
#include <cmath>
#include <type_traits>

namespace wpca::lang {

std::string format_number(double value) {
  if (value == 0.0) return "0";  // also -0
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : value < 0 ? "-inf" : "inf";
  // Shortest text that reads back to the same double: fixed while the digits
  // fit the scanner's 18 characters, otherwise with an exponent ("1e18").
  char buffer[400];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed);
  if (ec == std::errc() && end - buffer - (value < 0 ? 1 : 0) <= 18) return std::string(buffer, end);
  const auto sci = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific);
  if (sci.ec != std::errc()) return "0";
  std::string text(buffer, sci.ptr);  // "1.5e+20", "1e-07"
  const std::size_t e = text.find('e');
  std::string exponent = text.substr(e + 1);
  const bool negative = exponent[0] == '-';
  exponent.erase(0, exponent.find_first_not_of("+-0"));
  if (exponent.empty()) exponent = "0";
  return text.substr(0, e + 1) + (negative ? "-" : "") + exponent;
}

namespace {

bool unicode(Spelling s) { return s == Spelling::Unicode; }

std::string unit_suffix(Unit unit, Spelling s) {
  if (unit == Unit::None) return "";
  if (unit == Unit::Degree && unicode(s)) return "°";
  return std::string(" ") + units::symbol(unit);
}

std::string quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

template <typename T, typename F>
std::string join(const std::vector<T>& items, const char* separator, F&& each) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += separator;
    out += each(items[i]);
  }
  return out;
}

std::string print_branch(const Branch& b, Spelling s) {
  std::string out = join(b.actions, ", ", [&](const Action& a) { return print(a, s); });
  if (!out.empty()) out += ' ';
  return out + "-> " + b.target;
}

void print_properties(std::string& out, const std::vector<Property>& properties, Spelling s, const char* indent) {
  for (const auto& p : properties) out += std::string(indent) + p.key + ": " + print(p.value, s) + ";\n";
}

void print_components(std::string& out, const std::vector<Component>& components, Spelling s) {
  for (const auto& c : components) {
    out += "  " + c.kind + " " + c.name;
    if (!c.type.empty()) out += " : " + c.type;
    out += " {\n";
    print_properties(out, c.properties, s, "    ");
    out += "  }\n";
  }
}

}  // namespace

std::string group_symbol(const WpGroup& g, Spelling s) {
  switch (g.kind) {
    case GroupKind::Identity: return "e";
    case GroupKind::Translation: return unicode(s) ? "ℜ" : "R";
    case GroupKind::Translation2: return unicode(s) ? "ℜ²" : "R2";
    case GroupKind::Rotation: return "O";
    case GroupKind::FiniteTranslation: return "T";
    case GroupKind::Cyclic: {
      if (!unicode(s)) return "Z" + g.digits;
      std::string out = "Z";
      for (char d : g.digits) {
        out += "\xE2\x82";
        out += static_cast<char>(0x80 + (d - '0'));
      }
      return out;
    }
    case GroupKind::Product:
      return "[" + join(g.factors, unicode(s) ? " × " : " x ", [&](const WpGroup& f) { return print(f, s); }) + "]";
  }
  return "?";
}

std::string print(const WpGroup& g, Spelling s) {
  std::string out = group_symbol(g, s);
  if (!g.tag.empty()) out += ":" + g.tag;
  if (!g.annotations.empty())
    out += "{" + join(g.annotations, ", ", [&](const Annotation& a) { return a.key + ": " + print(a.value, s); }) + "}";
  return out;
}

std::string print(const WpExpr& wp, Spelling s) {
  return join(wp.groups, unicode(s) ? " ≀ " : " wr ", [&](const WpGroup& g) { return print(g, s); });
}

std::string print(const Value& v, Spelling s) {
  auto items = [&](const char* sep) { return join(v.items, sep, [&](const Value& i) { return print(i, s); }); };
  switch (v.kind) {
    case Value::Kind::Number: return format_number(v.number) + unit_suffix(v.unit, s);
    case Value::Kind::Bool: return v.flag ? "true" : "false";
    case Value::Kind::Inf: return unicode(s) ? "∞" : "inf";
    case Value::Kind::String: return quote(v.text);
    case Value::Kind::Name: return v.text;
    case Value::Kind::Tuple: return "(" + items(", ") + ")" + unit_suffix(v.unit, s);
    case Value::Kind::List: return "[" + items(", ") + "]" + unit_suffix(v.unit, s);
    case Value::Kind::Size: return items(" x ");
    case Value::Kind::Call: return v.text + "(" + items(", ") + ")";
    case Value::Kind::Chain: return items(" then ");
    case Value::Kind::Wp:
      if (v.wp.empty()) return "";
      return v.where.empty() ? print(v.wp.front(), s) : print(v.wp.front(), s) + " where " + print(v.where.front(), s);
    // The parser's precedence built the tree; parentheses written in the
    // source are a one-item tuple, printed as such.
    case Value::Kind::Arith: return v.items.size() == 2 ? print(v.items[0], s) + " " + v.text + " " + print(v.items[1], s) : "";
  }
  return "";
}

namespace {
int precedence(const Expr& e) {
  switch (e.kind) {
    case Expr::Kind::Or: return 1;
    case Expr::Kind::And: return 2;
    case Expr::Kind::Not: return 3;
    default: return 4;
  }
}
std::string print_operand(const Expr& e, int parent, Spelling s) {
  std::string text = print(e, s);
  return precedence(e) < parent ? "(" + text + ")" : text;
}
}  // namespace

std::string print(const Expr& e, Spelling s) {
  switch (e.kind) {
    case Expr::Kind::Value: return print(e.value(), s);
    case Expr::Kind::Not: return "not " + print_operand(e.args[0], 3, s);
    // n-ary and flat (the parser merges chains): an operand of the same kind was parenthesized.
    case Expr::Kind::And: return join(e.args, " and ", [&](const Expr& a) { return print_operand(a, 3, s); });
    case Expr::Kind::Or: return join(e.args, " or ", [&](const Expr& a) { return print_operand(a, 2, s); });
    case Expr::Kind::Compare: {
      std::string op = e.op;
      if (unicode(s) && op == "perp") op = "⟂";
      if (unicode(s) && op == "parallel") op = "∥";
      return print(e.lhs(), s) + " " + op + " " + print(e.rhs(), s);
    }
  }
  return "";
}

std::string print(const Action& a, Spelling s) {
  if (a.kind == Action::Kind::Trace)
    return "trace " + (a.wp.empty() ? a.shape : print(a.wp.front(), s)) + " with " + a.actuator;
  if (a.kind == Action::Kind::Repeat)
    return "repeat " + print(a.call, s) + " { " + join(a.body, ", ", [&](const Action& b) { return print(b, s); }) + " }";
  return print(a.call, s);
}

std::string print(const ExprUnit& unit, Spelling s) {
  if (unit.wp) return print(*unit.wp, s) + "\n";
  if (unit.wpcs) return quote(*unit.wpcs) + "\n";
  return "\n";
}

std::string print(const Program& program, Spelling s) {
  std::string out;
  bool first = true;
  for (const Decl& d : program.decls) {
    if (d.imported) continue;  // printed with its own file
    if (!first) out += "\n";
    first = false;
    std::visit(
        [&](const auto& body) {
          using T = std::decay_t<decltype(body)>;
          if constexpr (std::is_same_v<T, ImportDecl>) {
            out += "import " + quote(body.path) + ";\n";
          } else if constexpr (std::is_same_v<T, ShapeDecl>) {
            out += "shape " + d.name + " = " + print(body.wp, s) + ";\n";
          } else if constexpr (std::is_same_v<T, WpcsDecl>) {
            out += "wpcs " + d.name + " = " + quote(body.text) + ";\n";
          } else if constexpr (std::is_same_v<T, QueryDecl>) {
            out += "query " + d.name + " = " + print(body.wp, s) + " where " + print(body.where, s) + ";\n";
          } else if constexpr (std::is_same_v<T, BeliefDecl>) {
            out += "belief " + d.name + " : " + body.type + " = " + print(body.value, s);
            if (body.uncertainty) out += " uncertainty " + print(*body.uncertainty, s);
            out += ";\n";
          } else if constexpr (std::is_same_v<T, RobotDecl>) {
            out += "robot " + d.name + " {\n";
            print_components(out, body.components, s);
            out += "}\n";
          } else if constexpr (std::is_same_v<T, WorldDecl>) {
            out += "world " + d.name + " {\n";
            print_components(out, body.items, s);
            out += "}\n";
          } else if constexpr (std::is_same_v<T, PlanDecl>) {
            out += "plan " + d.name;
            if (!body.params.empty())
              out += "(" + join(body.params, ", ", [&](const Param& p) {
                       return p.name + ": " + p.type + (p.fallback ? " = " + print(*p.fallback, s) : std::string());
                     }) + ")";
            out += " {\n";
            if (body.priority) out += "  priority " + print(*body.priority, s) + ";\n";
            for (const auto& p : body.repeated_priorities) out += "  priority " + print(p, s) + ";\n";  // an error, kept
            if (body.when) out += "  when " + print(*body.when, s) + ";\n";
            for (const auto& w : body.repeated_whens) out += "  when " + print(w, s) + ";\n";
            for (const auto& l : body.lets) out += "  let " + l.name + " = " + print(l.value, s) + ";\n";
            for (std::size_t i = 0; i < body.urgent_ranges.size(); ++i) out += "  urgent;\n";
            for (const auto& h : body.handlers) out += "  on " + h.event + " -> " + h.target + ";\n";
            for (const auto& st : body.states) {
              out += "  " + st.name + ": ";
              for (const auto& g : st.guards) out += "if " + print(g.condition, s) + " " + print_branch(g.branch, s) + " else ";
              out += print_branch(st.otherwise, s);
              if (st.timeout) out += " timeout " + print(st.timeout->limit, s) + " " + st.timeout->unit + " -> " + st.timeout->target;
              out += ";\n";
            }
            out += "}\n";
          } else if constexpr (std::is_same_v<T, GoalDecl>) {
            out += "goal " + d.name + " priority " + print(body.priority, s) + " achieve " + body.plan;
            if (body.when) out += " when " + print(*body.when, s);
            out += ";\n";
          }
        },
        d.body);
  }
  return out;
}

}  // namespace wpca::lang
