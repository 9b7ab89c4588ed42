#pragma once
// UTC times of the fleet's files (internal to wpca_security): fleet.json's
// ISO 8601 and the DDS permissions' validity.
#include <chrono>
#include <optional>
#include <string>

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

[[nodiscard]] Clock::time_point whole_seconds(Clock::time_point t);
// strftime in UTC.
[[nodiscard]] std::string format_utc(Clock::time_point t, const char* format);
// The DDS permissions validity format: UTC without a zone letter.
[[nodiscard]] std::string xml_time(Clock::time_point t);
// "2026-12-18T10:00:00Z" exactly, else nullopt.
[[nodiscard]] std::optional<Clock::time_point> parse_iso8601(const std::string& text);

}  // namespace wpca::security::detail
