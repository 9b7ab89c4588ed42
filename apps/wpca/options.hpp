#pragma once
// Range checks of numeric command-line options (issue 19 §5). CLI11 runs a
// validator on the text before converting it, so a seed of "-5" is refused
// instead of wrapping to 2^64 - 5, and "inf" or "nan" never reach a number
// that must be finite. CLI11 prefixes the message with the option's name
// ("--seed: ...") and exits with status 2 (usage).

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "wpca/perception/perception.hpp"

namespace wpca::app {

// A whole number lo..hi in decimal digits only: "-5" is refused (CLI11
// alone would wrap it to 2^64 - 5) and leading zeros are dropped (CLI11
// would read "010" as octal).
inline CLI::Validator count_range(std::uint64_t lo, std::uint64_t hi, const std::string& what = "an integer") {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || ec != std::errc() || ptr != end || value < lo || value > hi)
          return fmt::format("must be {}, {}..{}, got '{}'", what, lo, hi, text);
        text = std::to_string(value);
        return {};
      },
      fmt::format("{}..{}", lo, hi), "count range");
}

// A seed: a non-negative integer that fits 64 bits.
inline CLI::Validator seed_validator() { return count_range(0, UINT64_MAX, "a non-negative integer"); }

// A finite number in [lo, hi] (or (lo, hi] with lo_open), e.g. seconds.
inline CLI::Validator finite_range(double lo, double hi, bool lo_open = false) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double value = 0;
        const char* begin = text.data() + (text.rfind('+', 0) == 0 ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(begin, end, value);
        const bool ok = !text.empty() && ec == std::errc() && ptr == end && std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
        if (!ok) return fmt::format("must be a finite number in {}{}, {}], got '{}'", lo_open ? "(" : "[", lo, hi, text);
        return {};
      },
      fmt::format("{}{}..{}]", lo_open ? "(" : "[", lo, hi), "finite range");
}

// --segmenter: a name of perception's table of segmenters (segmenters.cpp).
inline std::string segmenter_help() {
  std::string help = "plane segmenter:";
  for (const auto& s : perception::segmenters()) help += fmt::format(" {} ({});", s.name, s.summary);
  help.back() = '.';
  return help;
}
inline CLI::Validator segmenter_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (perception::find_segmenter(text) != nullptr) return {};
        return fmt::format("must be one of {}, got '{}'", perception::segmenter_names(), text);
      },
      "SEGMENTER", "segmenter");
}

}  // namespace wpca::app
