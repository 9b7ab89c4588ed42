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

// The canonical form of what a program means (--emit=canonical): lengths in
// metres, angles in degrees, flat direct products (R2 inside a product is
// R x R). print(canonicalize(x)) is one text for 50 cm and 0.5 m, for
// [R x [R x R]] and [R x R x R]; canonicalize is idempotent.
[[nodiscard]] Program canonicalize(Program program);
[[nodiscard]] ExprUnit canonicalize(ExprUnit unit);
[[nodiscard]] WpExpr canonicalize(WpExpr wp);

// Shortest decimal that reads back to the same double: fixed when it has at
// most 18 characters (the scanner's limit), else with an exponent ("1e18").
[[nodiscard]] std::string format_number(double value);
// The group's symbol alone (no tag or annotations): "Z4", "ℜ²".
[[nodiscard]] std::string group_symbol(const WpGroup& group, Spelling spelling = Spelling::Ascii);

// An indented structural dump of the AST with source positions (--emit=ast).
[[nodiscard]] std::string dump_ast(const Program& program);
[[nodiscard]] std::string dump_ast(const ExprUnit& unit);

}  // namespace wpca::lang
