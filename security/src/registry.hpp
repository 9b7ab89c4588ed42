#pragma once
// The fleet's registry, fleet.json (internal to wpca_security): schema 1 with
// fleet, created, ca_not_after, next_serial and members[] (name, kind,
// serial, subject, validity, revocation). Member and fleet names are checked
// here too: they are DDS partition names and folder names.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

using Json = nlohmann::ordered_json;  // fleet.json keeps the order written

constexpr int kSchema = 1;
constexpr std::size_t kMaxNameLength = 63;

// 1..63 of letters, digits, '_', '-', '.', not starting with '.'; `what` names it in the error.
[[nodiscard]] Expected<bool> check_name(std::string_view name, std::string_view what);

struct Registry {
  Json doc;
  std::string fleet;
  std::uint64_t next_serial = 0;
  std::vector<MemberInfo> members;  // in doc["members"] order
};

[[nodiscard]] Json member_json(const MemberInfo& m);
[[nodiscard]] Expected<MemberInfo> member_from_json(const fs::path& dir, const Json& j, std::size_t index);
[[nodiscard]] Expected<Registry> load_registry(const fs::path& dir);
[[nodiscard]] Expected<bool> save_registry(const fs::path& dir, const Json& doc);
[[nodiscard]] Json new_registry(std::string_view fleet, Clock::time_point created, Clock::time_point ca_not_after,
                                std::uint64_t next_serial);
// next_serial, but never a serial the CA (1) or a listed member already has,
// should fleet.json have been edited by hand.
[[nodiscard]] std::uint64_t next_serial(const Registry& reg);
[[nodiscard]] const MemberInfo* find_member(const Registry& reg, std::string_view name);

}  // namespace wpca::security::detail
