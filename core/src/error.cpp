#include "wpca/core/error.hpp"

#include <fmt/format.h>

namespace wpca {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::Io: return "io";
    case ErrorCode::Parse: return "parse";
    case ErrorCode::Invalid: return "invalid";
    case ErrorCode::NotFound: return "not-found";
    case ErrorCode::Unsupported: return "unsupported";
    case ErrorCode::Internal: return "internal";
  }
  return "invalid";
}

std::string SourceLocation::to_string() const {
  if (line <= 0) return file;
  return file.empty() ? fmt::format("{}:{}", line, column) : fmt::format("{}:{}:{}", file, line, column);
}

std::string Error::to_string() const {
  if (!where) return message;
  const std::string at = where->to_string();
  return at.empty() ? message : at + ": " + message;
}

}  // namespace wpca
