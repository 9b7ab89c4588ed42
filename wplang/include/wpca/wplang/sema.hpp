#pragma once
// Semantic analysis: the attribute grammar of Table 2.2 (Zn orders),
// annotation types and units, names, robot/world schemas, FSM checks and
// skill calls against the manifest. Reports into the sink; never throws.

#include <cstdint>
#include <optional>
#include <string>

#include "wpca/wplang/ast.hpp"
#include "wpca/wplang/skills.hpp"

namespace wpca::lang {

inline constexpr std::uint64_t kMaxCyclicOrder = 1'000'000;

void check_program(const Program& program, const SkillManifest& skills, DiagnosticSink& sink);
void check_wp(const WpExpr& wp, DiagnosticSink& sink);

// The order of Zn from its digits (Table 2.2: v(N) := 10N + D), or empty
// when the digits are not a valid order (0, leading zero, too large).
[[nodiscard]] std::optional<std::uint64_t> cyclic_order(const std::string& digits);

// WPCS strings (§4.9): "R;R;R;Z2R;" is a list of WPs; "Z2R" is R ≀ Z2.
// Errors point into the string, whose first character is at `at`.
[[nodiscard]] std::vector<WpExpr> parse_wpcs(const std::string& text, const SourceRange& at, DiagnosticSink& sink);

// Unit conversion (si_scale, is_length, is_angle) is core's: wpca/core/units.hpp.
// The unit that applies to a tuple's or list's plain items: its own unit, or
// else the one unit its items are written with ("[0, 1 m]" is [0 m, 1 m]).
[[nodiscard]] Unit collective_unit(const Value& value);
// A number's value in SI units, using the value's own unit or else `outer`.
[[nodiscard]] std::optional<double> number_si(const Value& value, Unit outer = Unit::None);

}  // namespace wpca::lang
