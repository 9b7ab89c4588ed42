// The fleet PKI (fleet_pki.hpp): the operations on a fleet folder, each
// under the folder's lock. The parts live beside it, one concern a file:
//   crypto.cpp        keys, certificates, the CRL, S/MIME (OpenSSL 3)
//   documents.cpp     governance and permissions XML (templates/*.xml)
//   fleet_folder.cpp  the folder's lock, reads, atomic writes, rollback
//   registry.cpp      fleet.json and the checks of names
//   issuing.cpp       the CA read back, new CAs, a member's documents on disk
//   utc_time.cpp      the UTC times of fleet.json and the permissions
//   verifying.cpp     the folder checked on disk against fleet.json (--verify)
// Files are written to a temporary name and renamed; the registry
// (fleet.json) is written last.
#include "wpca/security/fleet_pki.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <utility>

#include "crypto.hpp"
#include "fleet_folder.hpp"
#include "issuing.hpp"
#include "registry.hpp"
#include "utc_time.hpp"
#include "verifying.hpp"

namespace wpca::security {

using namespace detail;
namespace {

constexpr int kMaxCaDays = 36500;
constexpr int kOutsiderDays = 365;

}  // namespace

const char* member_kind_name(MemberKind kind) {
  switch (kind) {
    case MemberKind::Robot: return "robot";
    case MemberKind::Client: return "client";
  }
  return "robot";
}

std::string iso8601(std::chrono::system_clock::time_point t) { return format_utc(t, "%Y-%m-%dT%H:%M:%SZ"); }

Expected<bool> check_member_name(std::string_view name) { return check_name(name, "member name"); }

Expected<FleetInfo> init_fleet(const std::filesystem::path& dir, const InitOptions& options) {
  if (auto ok = check_name(options.fleet_name, "fleet name"); !ok)
    return fleet_error(ok.error().code, dir, ok.error().message);
  if (options.ca_days < 1 || options.ca_days > kMaxCaDays) {
    return fleet_error(ErrorCode::Invalid, dir,
                       fmt::format("the CA validity must be 1..{} days, not {}", kMaxCaDays, options.ca_days));
  }
  Rollback rollback;
  auto folder = new_fleet_folder(dir, rollback);
  if (!folder) return folder.error();
  const fs::path& root = folder->root;
  const auto now = whole_seconds(Clock::now());
  const auto not_after = now + std::chrono::hours(24) * options.ca_days;
  auto ca = make_self_signed(options.fleet_name + " CA", organization_of(options.fleet_name), now, not_after);
  if (!ca) return ca.error();

  if (auto ok = write_fleet_files(root, ca->cert.get(), ca->key.get(), now, not_after, rollback); !ok) return ok.error();
  if (auto ok = save_registry(root, new_registry(options.fleet_name, now, not_after, 2)); !ok) return ok.error();
  rollback.commit();
  return FleetInfo{options.fleet_name, root, not_after};
}

Expected<MemberInfo> add_member(const std::filesystem::path& dir, std::string_view name, const IssueOptions& options) {
  auto root = existing_folder(dir);
  if (!root) return root.error();
  if (auto ok = check_member_name(name); !ok) return fleet_error(ok.error().code, dir, ok.error().message);
  auto lock = lock_folder(*root, true);
  if (!lock) return lock.error();
  auto reg = load_registry(*root);
  if (!reg) return reg.error();
  auto ca = load_ca(*root);
  if (!ca) return ca.error();

  if (const MemberInfo* known = find_member(*reg, name)) {
    if (known->revoked) {
      return fleet_error(
          ErrorCode::Invalid, dir,
          fmt::format("'{}' was a member and is revoked (serial {}); a revoked name is not reissued, pick another",
                      name, known->serial));
    }
    return fleet_error(ErrorCode::Invalid, dir,
                       fmt::format("'{}' is already a member (serial {})", name, known->serial));
  }
  const fs::path rel = fs::path("members") / std::string(name);
  std::error_code ec;
  if (fs::exists(*root / rel, ec)) {
    return fleet_error(
        ErrorCode::Invalid, dir,
        fmt::format("{} exists but fleet.json does not list '{}' (left over from a failed add?); remove it first",
                    rel.string(), name));
  }

  const auto now = whole_seconds(Clock::now());
  const auto not_before = options.not_before ? whole_seconds(*options.not_before) : now;
  Clock::time_point not_after;
  if (options.not_after) {
    not_after = whole_seconds(*options.not_after);
  } else {
    if (options.days < 1)
      return fleet_error(ErrorCode::Invalid, dir,
                         fmt::format("a certificate must last at least 1 day, not {}", options.days));
    not_after = not_before + std::chrono::hours(24) * options.days;
  }
  if (not_after <= not_before) {
    return fleet_error(ErrorCode::Invalid, dir,
                       fmt::format("not_after {} is not after not_before {}", iso8601(not_after), iso8601(not_before)));
  }
  if (not_after > ca->not_after) {
    return fleet_error(ErrorCode::Invalid, dir,
                       fmt::format("the certificate would end {}, after the CA in ca.pem ({}): issue it for fewer days",
                                   iso8601(not_after), iso8601(ca->not_after)));
  }

  auto key = make_key();
  if (!key) return key.error();
  auto subject = make_name(std::string(name), organization_of(reg->fleet));
  if (!subject) return subject.error();
  CertificateSpec spec;
  spec.subject = subject->get();
  spec.subject_key = key->get();
  spec.issuer = ca->cert.get();
  spec.issuer_key = ca->key.get();
  spec.serial = next_serial(*reg);
  spec.not_before = not_before;
  spec.not_after = not_after;
  auto cert = make_certificate(spec);
  if (!cert) return cert.error();
  auto docs = member_documents(name, options.kind, cert->get(), key->get(), ca->cert.get(), ca->key.get());
  if (!docs) return docs.error();

  if (auto ok = write_member_folder(*root, *docs); !ok) return ok.error();
  Rollback rollback;
  rollback.add(*root / rel);
  reg->doc["members"].push_back(member_json(docs->info));
  reg->doc["next_serial"] = spec.serial + 1;
  if (auto ok = save_registry(*root, reg->doc); !ok) return ok.error();
  rollback.commit();
  return docs->info;
}

Expected<MemberInfo> revoke_member(const std::filesystem::path& dir, std::string_view name) {
  auto root = existing_folder(dir);
  if (!root) return root.error();
  auto lock = lock_folder(*root, true);
  if (!lock) return lock.error();
  auto reg = load_registry(*root);
  if (!reg) return reg.error();
  std::size_t index = 0;
  while (index < reg->members.size() && reg->members[index].name != name) ++index;
  if (index == reg->members.size())
    return fleet_error(ErrorCode::NotFound, dir, fmt::format("no member '{}' in fleet.json", name));
  MemberInfo& member = reg->members[index];
  if (member.revoked) {
    return fleet_error(
        ErrorCode::Invalid, dir,
        fmt::format("'{}' is already revoked (since {})", name, member.revoked_at ? iso8601(*member.revoked_at) : "?"));
  }
  auto ca = load_ca(*root);
  if (!ca) return ca.error();
  auto number = crl_number(*root, *ca);
  if (!number) return number.error();
  auto old_crl = read_file(*root, "crl.pem");
  if (!old_crl) return old_crl.error();

  const auto now = whole_seconds(Clock::now());
  member.revoked = true;
  member.revoked_at = now;
  std::vector<Revocation> revoked;
  for (const auto& m : reg->members) {
    if (m.revoked) revoked.push_back({m.serial, m.revoked_at.value_or(now)});
  }
  auto crl = make_crl(ca->cert.get(), ca->key.get(), revoked, *number + 1, now, ca->not_after);
  if (!crl) return fleet_error(crl.error().code, dir, fmt::format("crl.pem: {}", crl.error().message));
  if (auto ok = write_file(*root, "crl.pem", *crl, 0644); !ok) return ok.error();
  reg->doc["members"][index] = member_json(member);
  if (auto ok = save_registry(*root, reg->doc); !ok) {
    static_cast<void>(write_file(*root, "crl.pem", *old_crl, 0644));  // back to the CRL that matches fleet.json
    return ok.error();
  }
  return member;
}

Expected<std::vector<MemberInfo>> list_members(const std::filesystem::path& dir) {
  auto root = existing_folder(dir);
  if (!root) return root.error();
  auto lock = lock_folder(*root, false);
  if (!lock) return lock.error();
  auto reg = load_registry(*root);
  if (!reg) return reg.error();
  return std::move(reg->members);
}

bool FleetVerification::verified() const {
  return problems.empty() &&
         std::all_of(members.begin(), members.end(), [](const MemberVerification& m) { return m.verified(); });
}

Expected<FleetVerification> verify_members(const std::filesystem::path& dir) {
  auto root = existing_folder(dir);
  if (!root) return root.error();
  auto lock = lock_folder(*root, false);
  if (!lock) return lock.error();
  auto reg = load_registry(*root);
  if (!reg) return reg.error();
  const FleetTrust trust = check_fleet_files(*root);
  FleetVerification out;
  out.problems = trust.problems;
  for (auto& m : reg->members) {
    auto problems = check_member(*root, trust, m);
    out.members.push_back({std::move(m), std::move(problems)});
  }
  return out;
}

Expected<MemberFiles> member_files(const std::filesystem::path& dir, std::string_view name) {
  auto root = existing_folder(dir);
  if (!root) return root.error();
  auto lock = lock_folder(*root, false);
  if (!lock) return lock.error();
  auto reg = load_registry(*root);
  if (!reg) return reg.error();
  if (find_member(*reg, name) == nullptr)
    return fleet_error(ErrorCode::NotFound, dir, fmt::format("no member '{}' in fleet.json", name));
  const fs::path member = fs::path("members") / std::string(name);
  MemberFiles files{*root / "ca.pem", *root / member / "cert.pem", *root / member / "key.pem",        *root / "crl.pem",
                    *root / "ca.pem", *root / "governance.p7s",    *root / member / "permissions.p7s"};
  for (const fs::path* path : {&files.identity_ca, &files.certificate, &files.private_key, &files.crl,
                               &files.governance, &files.permissions}) {
    std::error_code ec;
    if (!fs::is_regular_file(*path, ec)) {
      return fleet_error(ErrorCode::NotFound, dir,
                         fmt::format("{} is missing", path->lexically_relative(*root).string()));
    }
  }
  return files;
}

Expected<FleetInfo> make_outsider(const std::filesystem::path& out_dir, std::string_view name,
                                  std::string_view claimed_fleet) {
  if (auto ok = check_member_name(name); !ok) return fleet_error(ok.error().code, out_dir, ok.error().message);
  if (auto ok = check_name(claimed_fleet, "fleet name"); !ok)
    return fleet_error(ok.error().code, out_dir, ok.error().message);
  Rollback rollback;
  auto folder = new_fleet_folder(out_dir, rollback);
  if (!folder) return folder.error();
  const fs::path& root = folder->root;
  const auto now = whole_seconds(Clock::now());
  const auto not_after = now + std::chrono::hours(24) * kOutsiderDays;
  // Its own CA: it signs its CRL, governance and permissions.
  auto self = make_self_signed(std::string(name), organization_of(claimed_fleet), now, not_after);
  if (!self) return self.error();
  auto docs = member_documents(name, MemberKind::Robot, self->cert.get(), self->key.get(), self->cert.get(), self->key.get());
  if (!docs) return docs.error();

  if (auto ok = write_fleet_files(root, self->cert.get(), self->key.get(), now, not_after, rollback); !ok) return ok.error();
  if (auto ok = write_member_folder(root, *docs); !ok) return ok.error();
  rollback.add(root / "members" / std::string(name));
  Json doc = new_registry(claimed_fleet, now, not_after, 2);
  doc["outsider"] = true;
  doc["members"].push_back(member_json(docs->info));
  if (auto ok = save_registry(root, doc); !ok) return ok.error();
  rollback.commit();
  return FleetInfo{std::string(claimed_fleet), root, not_after};
}

}  // namespace wpca::security

