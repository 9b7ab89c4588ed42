// fleet.json (registry.hpp), parsed field by field: a hand-edited file gets
// an error naming the field, never a crash.
#include "registry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>

#include "fleet_folder.hpp"
#include "utc_time.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

Expected<bool> check_name(std::string_view name, std::string_view what) {
  if (name.empty()) return Error{ErrorCode::Invalid, fmt::format("{} is empty", what)};
  if (name.size() > kMaxNameLength) {
    return Error{ErrorCode::Invalid, fmt::format("{} '{}' has {} characters, at most {} are allowed", what, name,
                                                 name.size(), kMaxNameLength)};
  }
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!ok) {
      const std::string shown =
          c >= 0x20 && c < 0x7f ? fmt::format("'{}'", static_cast<char>(c)) : fmt::format("byte 0x{:02x}", c);
      return Error{
          ErrorCode::Invalid,
          fmt::format(
              "{} '{}' has {} at position {}: use letters, digits, '_', '-' or '.' (it is a DDS partition name)", what,
              name, shown, i + 1)};
    }
  }
  if (name.front() == '.') {
    return Error{ErrorCode::Invalid,
                 fmt::format("{} '{}' starts with '.' (it names a folder under members/)", what, name)};
  }
  return true;
}


Json member_json(const MemberInfo& m) {
  Json j = {{"name", m.name},
            {"kind", member_kind_name(m.kind)},
            {"serial", m.serial},
            {"subject", m.subject_rfc2253},
            {"not_before", iso8601(m.not_before)},
            {"not_after", iso8601(m.not_after)},
            {"revoked", m.revoked}};
  if (m.revoked_at) j["revoked_at"] = iso8601(*m.revoked_at);
  return j;
}

Expected<MemberInfo> member_from_json(const fs::path& dir, const Json& j, std::size_t index) {
  const auto bad = [&](std::string_view what) {
    return fleet_error(ErrorCode::Parse, dir, fmt::format("fleet.json: members[{}]: {}", index, what));
  };
  if (!j.is_object()) return bad("is not an object");
  const auto text = [&](const char* key) -> std::optional<std::string> {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_string()) return std::nullopt;
    return it->get<std::string>();
  };
  MemberInfo m;
  const auto name = text("name");
  const auto kind = text("kind");
  const auto serial = text("serial");
  const auto subject = text("subject");
  const auto not_before = text("not_before");
  const auto not_after = text("not_after");
  if (!name || !kind || !serial || !subject || !not_before || !not_after) {
    return bad("needs the strings name, kind, serial, subject, not_before and not_after");
  }
  m.name = *name;
  if (*kind == "robot") {
    m.kind = MemberKind::Robot;
  } else if (*kind == "client") {
    m.kind = MemberKind::Client;
  } else {
    return bad(fmt::format("kind '{}' is neither \"robot\" nor \"client\"", *kind));
  }
  m.serial = *serial;
  m.subject_rfc2253 = *subject;
  const auto time_of = [&](const char* key, const std::string& value) -> Expected<Clock::time_point> {
    const auto t = parse_iso8601(value);
    if (!t) return bad(fmt::format("{} '{}' is not a UTC time like 2026-12-18T10:00:00Z", key, value));
    return *t;
  };
  auto nb = time_of("not_before", *not_before);
  if (!nb) return nb.error();
  auto na = time_of("not_after", *not_after);
  if (!na) return na.error();
  m.not_before = *nb;
  m.not_after = *na;
  const auto revoked = j.find("revoked");
  if (revoked == j.end() || !revoked->is_boolean()) return bad("needs the boolean revoked");
  m.revoked = revoked->get<bool>();
  if (const auto at = text("revoked_at")) {
    auto t = time_of("revoked_at", *at);
    if (!t) return t.error();
    m.revoked_at = *t;
  }
  return m;
}

Expected<Registry> load_registry(const fs::path& dir) {
  auto text = read_file(dir, "fleet.json");
  if (!text) return text.error();
  Registry reg;
  try {
    reg.doc = Json::parse(*text);
  } catch (const Json::parse_error& e) {
    return fleet_error(ErrorCode::Parse, dir, fmt::format("fleet.json is not JSON: {}", e.what()));
  }
  const Json& doc = reg.doc;
  if (!doc.is_object()) return fleet_error(ErrorCode::Parse, dir, "fleet.json is not a JSON object");
  const auto schema = doc.find("schema");
  if (schema == doc.end() || !schema->is_number_integer() || schema->get<int>() != kSchema) {
    return fleet_error(ErrorCode::Unsupported, dir, fmt::format("fleet.json: schema is not {}", kSchema));
  }
  const auto fleet = doc.find("fleet");
  const auto next = doc.find("next_serial");
  const auto members = doc.find("members");
  if (fleet == doc.end() || !fleet->is_string())
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: fleet is not a string");
  if (next == doc.end() || !next->is_number_unsigned()) {
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: next_serial is not a positive integer");
  }
  if (members == doc.end() || !members->is_array())
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: members is not an array");
  reg.fleet = fleet->get<std::string>();
  reg.next_serial = next->get<std::uint64_t>();
  for (std::size_t i = 0; i < members->size(); ++i) {
    auto m = member_from_json(dir, (*members)[i], i);
    if (!m) return m.error();
    reg.members.push_back(std::move(*m));
  }
  return reg;
}

Expected<bool> save_registry(const fs::path& dir, const Json& doc) {
  return write_file(dir, "fleet.json", doc.dump(2) + "\n", 0644);
}


Json new_registry(std::string_view fleet, Clock::time_point created, Clock::time_point ca_not_after,
                  std::uint64_t next_serial) {
  return Json{{"schema", kSchema},           {"fleet", std::string(fleet)},
              {"created", iso8601(created)}, {"ca_not_after", iso8601(ca_not_after)},
              {"next_serial", next_serial},  {"members", Json::array()}};
}

std::uint64_t next_serial(const Registry& reg) {
  std::uint64_t serial = std::max<std::uint64_t>(reg.next_serial, 2);
  for (const auto& m : reg.members) {
    std::uint64_t used = 0;
    const auto [end, error] = std::from_chars(m.serial.data(), m.serial.data() + m.serial.size(), used);
    if (error == std::errc() && end == m.serial.data() + m.serial.size() && used >= serial) serial = used + 1;
  }
  return serial;
}

const MemberInfo* find_member(const Registry& reg, std::string_view name) {
  for (const auto& m : reg.members) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace wpca::security::detail
