#include "refusal.hpp"

#include <chrono>
#include <filesystem>

#include <fmt/format.h>

#include "wpca/security/fleet_pki.hpp"

namespace wpca::nodes {

std::string local_security_problem(const std::string& fleet_dir, const std::string& member) {
  if (fleet_dir.empty() || member.empty()) return {};
  auto members = security::list_members(fleet_dir);
  if (!members) return {};
  const auto now = std::chrono::system_clock::now();
  for (const auto& m : *members) {
    if (m.name != member) continue;
    if (m.revoked)
      return fmt::format("this member '{}' of fleet {} is revoked{} (its serial {} is in the fleet's crl.pem): the fleet refuses it; "
                         "add a member under a new name (wpca fleet add {} NAME)",
                         member, fleet_dir, m.revoked_at ? " since " + security::iso8601(*m.revoked_at) : std::string(), m.serial, fleet_dir);
    if (m.not_after < now)
      return fmt::format("the certificate of this member '{}' of fleet {} expired at {}: the fleet refuses it", member, fleet_dir,
                         security::iso8601(m.not_after));
    if (m.not_before > now)
      return fmt::format("the certificate of this member '{}' of fleet {} is not valid before {} (is this host's clock right?)", member,
                         fleet_dir, security::iso8601(m.not_before));
    return {};
  }
  return fmt::format("'{}' is not a member of fleet {} (add it: wpca fleet add {} {})", member, fleet_dir, fleet_dir, member);
}

std::string refusal_sentence(const dds::Participant::RefusedPeers& refused, const std::string& fleet_dir, const std::string& member) {
  if (!refused.any()) return {};
  std::string out;
  auto add = [&](const std::string& sentence) { out += (out.empty() ? "" : "; ") + sentence; };
  if (refused.unauthenticated > 0 || refused.unsecured_while_we_are > 0)
    if (auto local = local_security_problem(fleet_dir, member); !local.empty()) add(local);
  if (refused.unauthenticated > 0)
    add(fmt::format("discovery found {} participant(s) that refused this one's authentication{}: this member's certificate may be from "
                    "another fleet (another CA), revoked (a newer crl.pem than this folder's), or expired (check: wpca fleet list {} --verify)",
                    refused.unauthenticated, member.empty() ? std::string() : fmt::format(" as member '{}' of fleet {}", member, fleet_dir),
                    fleet_dir.empty() ? "DIR" : fleet_dir));
  if (refused.unsecured_while_we_are > 0)
    add(fmt::format("{} participant(s) on this domain run without DDS Security: a secured fleet does not let them in (run them with "
                    "--security DIR)",
                    refused.unsecured_while_we_are));
  if (refused.secured_while_we_are_not > 0)
    add(fmt::format("{} participant(s) on this domain use DDS Security: run with --security DIR (a fleet folder from `wpca fleet init`/`add`)",
                    refused.secured_while_we_are_not));
  return out;
}

std::string refusal_hint(const dds::Participant& participant) {
  return refusal_sentence(participant.refused_peers(), participant.fleet_dir(), participant.member());
}

std::string with_refusal_hint(const dds::Participant& participant) {
  const std::string hint = refusal_hint(participant);
  return hint.empty() ? std::string() : "; " + hint;
}

}  // namespace wpca::nodes
