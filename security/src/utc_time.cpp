#include "utc_time.hpp"

#include <cstdio>
#include <ctime>

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

Clock::time_point whole_seconds(Clock::time_point t) { return std::chrono::floor<std::chrono::seconds>(t); }

std::string format_utc(Clock::time_point t, const char* format) {
  const std::time_t seconds = Clock::to_time_t(whole_seconds(t));
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buffer[64];
  const std::size_t n = std::strftime(buffer, sizeof buffer, format, &tm);
  return std::string(buffer, n);
}

std::string xml_time(Clock::time_point t) { return format_utc(t, "%Y-%m-%dT%H:%M:%S"); }

std::optional<Clock::time_point> parse_iso8601(const std::string& text) {
  std::tm tm{};
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2dZ%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec, &consumed) != 6 ||
      consumed != static_cast<int>(text.size()) || text.size() != 20) {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return Clock::from_time_t(timegm(&tm));
}

}  // namespace wpca::security::detail
