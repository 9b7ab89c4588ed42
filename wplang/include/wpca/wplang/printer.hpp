#pragma once
// The canonical printer: one spelling of everything, so parse(print(x)) == x.

#include <string>

#include "wpca/wplang/ast.hpp"

namespace wpca::lang {

enum class Spelling { Ascii, Unicode };

[[nodiscard]] std::string print(const Program& program, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const ExprUnit& unit, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const WpExpr& wp, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const WpGroup& group, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const Value& value, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const Expr& expr, Spelling spelling = Spelling::Ascii);
[[nodiscard]] std::string print(const Action& action, Spelling spelling = Spelling::Ascii);

// Shortest decimal that reads back to the same double, never in exponent form.
[[nodiscard]] std::string format_number(double value);
[[nodiscard]] const char* unit_name(Unit unit);
// The group's symbol alone (no tag or annotations): "Z4", "ℜ²".
[[nodiscard]] std::string group_symbol(const WpGroup& group, Spelling spelling = Spelling::Ascii);

// An indented structural dump of the AST with source positions (--emit=ast).
[[nodiscard]] std::string dump_ast(const Program& program);
[[nodiscard]] std::string dump_ast(const ExprUnit& unit);

}  // namespace wpca::lang
