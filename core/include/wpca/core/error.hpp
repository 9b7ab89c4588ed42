#pragma once
// Structured errors (DESIGN §2, STYLE §6): a code, a message and, when the
// problem is in a user's file, where in it. Expected failures return
// wpca::Expected<T> (expected.hpp) carrying one of these.

#include <optional>
#include <string>
#include <utility>

namespace wpca {

enum class ErrorCode {
  Io,           // a file or device could not be read or written
  Parse,        // input text or bytes are malformed (JSON, PNG, WP source)
  Invalid,      // well-formed input with a bad value (out of range, wrong type, missing field)
  NotFound,     // a named thing (world, belief, skill, node) does not exist
  Unsupported,  // a valid request this build or model cannot do
  Internal,     // a bug: an invariant of our own code does not hold
};

[[nodiscard]] const char* error_code_name(ErrorCode code);

// A place in a text file: 1-based line and column (columns in code points).
// end_line/end_column mark the end of the range when known (0: a point).
// Its own type, so that core does not depend on the compiler (wplang converts
// its SourceRange to and from it: wpca/wplang/source.hpp).
struct SourceLocation {
  std::string file;  // may be empty when the caller names the file itself
  int line = 0;
  int column = 0;
  int end_line = 0;
  int end_column = 0;

  // "file:line:col", "line:col" without a file, "" when line is unknown.
  [[nodiscard]] std::string to_string() const;
  friend bool operator==(const SourceLocation&, const SourceLocation&) = default;
};

struct Error {
  Error() = default;
  Error(ErrorCode error_code, std::string text, std::optional<SourceLocation> at = std::nullopt)
      : code(error_code), message(std::move(text)), where(std::move(at)) {}

  ErrorCode code = ErrorCode::Invalid;
  std::string message;
  std::optional<SourceLocation> where;  // in the input, when known

  // "file:line:col: message" when the location is known, else the message.
  [[nodiscard]] std::string to_string() const;
};

}  // namespace wpca
