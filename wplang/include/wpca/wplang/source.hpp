#pragma once
// Source positions and diagnostics: every AST node carries a SourceRange, and
// every problem the front end finds is a Diagnostic value (STYLE.md §5).

#include <functional>
#include <string>
#include <vector>

#include "wpca/core/error.hpp"

namespace wpca::lang {

struct SourcePoint {
  int line = 1;    // 1-based
  int column = 1;  // 1-based, counted in code points, not bytes
};

struct SourceRange {
  const std::string* file = nullptr;
  SourcePoint begin;
  SourcePoint end;

  // Locations never take part in AST equality: parse(print(x)) == x compares
  // structure, and the printed text has different positions.
  friend bool operator==(const SourceRange&, const SourceRange&) { return true; }

  // bison's lalr1.cc location interface (used by the generated parser).
  void step() { begin = end; }
  void columns(int count = 1) { end.column += count; }
  void lines(int count = 1) {
    end.line += count;
    end.column = 1;
  }
};

// Errors carry core's SourceLocation; diagnostics need a SourceRange pointing
// at the file's name string. The file is left empty: a range's file pointer
// may outlive its SourceFile (an AST kept after parsing), so it is never read
// here; the caller that knows the file names it (World::load, the compiler).
[[nodiscard]] inline SourceLocation to_location(const SourceRange& r) {
  return {std::string(), r.begin.line, r.begin.column, r.end.line, r.end.column};
}
// `file` is the name string the diagnostics sink knows the file by.
[[nodiscard]] inline SourceRange to_range(const SourceLocation& at, const std::string* file) {
  SourceRange r;
  r.file = file;
  r.begin = {at.line, at.column};
  r.end = at.end_line > 0 ? SourcePoint{at.end_line, at.end_column} : r.begin;
  return r;
}

// A UTF-8 byte-order mark (EF BB BF) opens `text`; scanner and renderer skip it.
[[nodiscard]] inline bool has_utf8_bom(const std::string& text) { return text.rfind("\xEF\xBB\xBF", 0) == 0; }

enum class Severity { Error, Warning, Note };

struct Diagnostic {
  Severity severity = Severity::Error;
  SourceRange range;
  std::string message;
};

// Collects diagnostics of one compilation; prints them GNU style with the
// source line and a caret.
class DiagnosticSink {
 public:
  void error(const SourceRange& range, std::string message);
  void warning(const SourceRange& range, std::string message);
  void note(const SourceRange& range, std::string message);

  [[nodiscard]] bool has_errors() const { return error_count_ > 0; }
  [[nodiscard]] int error_count() const { return error_count_; }
  [[nodiscard]] const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

  // Sorted by position (stable for equal positions), rendered with `source`
  // (the whole text of the file the ranges point into).
  [[nodiscard]] std::string render(const std::string& source) const;
  // Several files (imports): `text_of` gives the text of the file a range
  // names, or nullptr when it is unknown. Files keep their order of first
  // appearance; diagnostics are sorted by position within each file.
  using TextOf = std::function<const std::string*(const std::string* file)>;
  [[nodiscard]] std::string render(const TextOf& text_of) const;

 private:
  static constexpr int kMaxShown = 50;  // like compilers: stop listing after this many errors
  std::vector<Diagnostic> diagnostics_;
  int error_count_ = 0;
};

}  // namespace wpca::lang
