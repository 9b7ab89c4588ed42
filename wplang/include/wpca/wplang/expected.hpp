#pragma once
// A small std::expected stand-in (g++ 12 has no <expected> in C++20 mode).

#include <optional>
#include <string>
#include <utility>

#include "wpca/wplang/source.hpp"

namespace wpca {

struct Error {
  Error() = default;
  Error(std::string text, lang::SourceRange where = {}) : message(std::move(text)), range(where) {}  // NOLINT: implicit
  std::string message;
  lang::SourceRange range;  // where in the input, when known
};

template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : value_(std::move(value)) {}  // NOLINT: implicit like std::expected
  Expected(Error error) : error_(std::move(error)) {}  // NOLINT

  [[nodiscard]] bool has_value() const { return value_.has_value(); }
  explicit operator bool() const { return has_value(); }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T& operator*() { return *value_; }
  const T& operator*() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  [[nodiscard]] const Error& error() const { return error_; }

 private:
  std::optional<T> value_;
  Error error_;
};

}  // namespace wpca
