#pragma once
// The front end: scanning and parsing WP text into an AST. The driver that
// owns the reentrant flex scanner and the bison parser is internal.

#include <optional>
#include <string>
#include <vector>

#include "wpca/wplang/ast.hpp"
#include "wpca/wplang/source.hpp"

namespace wpca::lang {

struct SourceFile {
  std::string name;  // as shown in diagnostics
  std::string text;
};

struct Token {
  std::string kind;  // the grammar's name of the token
  std::string text;  // the bytes it was scanned from
  SourceRange range;
};

// Lexical and syntax errors go to `sink`; the result is empty only when the
// input could not be parsed at all, otherwise it holds what was recovered.
[[nodiscard]] std::optional<Program> parse_program(const SourceFile& file, DiagnosticSink& sink);
[[nodiscard]] std::optional<ExprUnit> parse_expression(const SourceFile& file, DiagnosticSink& sink);
[[nodiscard]] std::vector<Token> tokenize(const SourceFile& file, DiagnosticSink& sink);

}  // namespace wpca::lang
