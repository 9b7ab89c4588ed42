#pragma once
// The fleet's PKI for DDS Security (issue 11): one CA per fleet that is both
// the identity CA and the permissions CA, a CRL, the signed governance and one
// certificate, key and signed permissions document per member. No DDS here:
// the Fast DDS adapter turns MemberFiles into file:// properties.
//
// A fleet folder DIR holds (paths relative to it):
//   fleet.json                  the registry (schema 1): fleet name, created,
//                               ca_not_after, next_serial, members[]
//   ca.pem, ca.key.pem (0600)   the CA: self-signed, EC P-256, ECDSA-SHA256,
//                               subject CN=<fleet> CA,O=WPCA fleet <fleet>
//   crl.pem                     the CA's CRL (v2, CRL number, AKI)
//   governance.xml, .p7s        OMG DDS Security 1.1 governance, S/MIME signed
//                               by the CA (clear-signed, text/plain, like
//                               `openssl smime -sign -text`)
//   members/<name>/cert.pem, key.pem (0600), permissions.xml, permissions.p7s
//
// Every function takes the lock on DIR (flock) while it reads or writes, and
// every file is written to a temporary name and renamed: a failed add or
// revoke leaves fleet.json and crl.pem as they were. Errors name the fleet
// folder and the file at fault.

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/core/expected.hpp"

namespace wpca::security {

enum class MemberKind {
  Robot,   // publishes everything in partition wpca/<name> (its query replies too), plus query requests and proposals
  Client,  // query clients, `wpca fleet` observers, tools: publishes wpca/query_requests only
};

// "robot" or "client" (as in fleet.json).
[[nodiscard]] const char* member_kind_name(MemberKind kind);

// UTC, seconds: "2026-12-18T10:00:00Z".
[[nodiscard]] std::string iso8601(std::chrono::system_clock::time_point t);

struct InitOptions {
  std::string fleet_name = "wpca";  // same rule as member names (below)
  int ca_days = 3650;               // 1..36500
};

struct FleetInfo {
  std::string fleet_name;
  std::filesystem::path dir;  // absolute
  std::chrono::system_clock::time_point ca_not_after;
};

// Creates DIR if missing and writes a new CA, an empty CRL, the signed
// governance, an empty members/ folder and fleet.json (last). Refuses a DIR
// that already holds a fleet (fleet.json, ca.pem or ca.key.pem).
[[nodiscard]] Expected<FleetInfo> init_fleet(const std::filesystem::path& dir, const InitOptions& options);

struct IssueOptions {
  MemberKind kind = MemberKind::Robot;
  int days = 365;  // 1.., and the certificate may not outlive the CA
  // Defaults to now. Tests set both to the past for an already expired certificate.
  std::optional<std::chrono::system_clock::time_point> not_before;
  std::optional<std::chrono::system_clock::time_point> not_after;  // overrides days; after not_before
};

struct MemberInfo {
  std::string name;
  MemberKind kind = MemberKind::Robot;
  std::string serial;           // the certificate's serial number, decimal
  std::string subject_rfc2253;  // as X509_NAME_print_ex(XN_FLAG_RFC2253): "O=WPCA fleet <fleet>,CN=<name>"
  std::chrono::system_clock::time_point not_before, not_after;  // the certificate's, whole seconds
  bool revoked = false;
  std::optional<std::chrono::system_clock::time_point> revoked_at;
};

// Member names are DDS partition names: 1..63 characters among letters,
// digits, '_', '-' and '.', not starting with '.'. The error says why not.
[[nodiscard]] Expected<bool> check_member_name(std::string_view name);

// Issues a certificate (serial = fleet.json's next_serial) and the signed
// permissions of `name`. A name already in the fleet is refused, revoked or
// not (the message then says it was revoked: pick a new name).
[[nodiscard]] Expected<MemberInfo> add_member(const std::filesystem::path& dir, std::string_view name,
                                              const IssueOptions& options);

// Adds the member's serial to crl.pem (re-signed: lastUpdate now, CRL number
// + 1) and marks it revoked in fleet.json; the member's files stay. Revoking
// an unknown name is a NotFound error; revoking a member twice is an Invalid
// error (nothing is written).
[[nodiscard]] Expected<MemberInfo> revoke_member(const std::filesystem::path& dir, std::string_view name);

// The registry, in the order members were added (reads fleet.json only).
[[nodiscard]] Expected<std::vector<MemberInfo>> list_members(const std::filesystem::path& dir);

// The registry checked against the files on disk (issue 22 §5, `wpca fleet
// list --verify`), with OpenSSL's verifiers, reading only public files (no
// ca.key.pem). For the fleet: ca.pem is a self-signed certificate within its
// dates, crl.pem is signed by it and not past its next update, and
// governance.p7s verifies as S/MIME signed by it. For each member:
// members/<name>/cert.pem parses, is signed by the CA, is within its dates,
// has fleet.json's subject and serial and is in crl.pem exactly when
// fleet.json says it is revoked (a revoked member is not verified); key.pem
// is the certificate's private key; permissions.p7s verifies as S/MIME signed
// by the CA and its <subject_name> is the certificate's subject. Each problem
// is a sentence that names the file at fault (relative to DIR).
struct MemberVerification {
  MemberInfo member;                  // as fleet.json lists it
  std::vector<std::string> problems;  // empty: verified
  [[nodiscard]] bool verified() const { return problems.empty(); }
};
struct FleetVerification {
  std::vector<std::string> problems;         // the fleet's own files: ca.pem, crl.pem, governance.p7s
  std::vector<MemberVerification> members;   // in fleet.json's order
  // No problem with the fleet's files or any member.
  [[nodiscard]] bool verified() const;
};
// An error only when DIR or its fleet.json cannot be read: every other fault
// is a problem in the result.
[[nodiscard]] Expected<FleetVerification> verify_members(const std::filesystem::path& dir);

// What a DDS participant of member `name` needs, as absolute paths, each
// checked to exist. Revoked members still get their files (so tests can show
// that the others refuse them); list_members tells who is revoked.
struct MemberFiles {
  std::filesystem::path identity_ca;     // ca.pem
  std::filesystem::path certificate;     // members/<name>/cert.pem
  std::filesystem::path private_key;     // members/<name>/key.pem
  std::filesystem::path crl;             // crl.pem
  std::filesystem::path permissions_ca;  // ca.pem
  std::filesystem::path governance;      // governance.p7s
  std::filesystem::path permissions;     // members/<name>/permissions.p7s
};
[[nodiscard]] Expected<MemberFiles> member_files(const std::filesystem::path& dir, std::string_view name);

// For tests: an identity nobody in a real fleet trusts. A self-signed
// certificate for `name` (subject CN=<name>,O=WPCA fleet <claimed_fleet>, so
// that it looks like a member of that fleet) with governance and robot
// permissions signed by itself, laid out in out_dir as a one-member fleet
// whose CA is that certificate: member_files(out_dir, name) works on it.
[[nodiscard]] Expected<FleetInfo> make_outsider(const std::filesystem::path& out_dir, std::string_view name,
                                                std::string_view claimed_fleet = "wpca");

}  // namespace wpca::security
