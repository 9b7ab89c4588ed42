#pragma once
// Issuing (internal to wpca_security): the fleet CA read back from ca.pem and
// ca.key.pem, its CRL number, new self-signed CAs, a member's certificate,
// key and signed permissions, and the files a new fleet or member gets.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "crypto.hpp"
#include "fleet_folder.hpp"
#include "wpca/core/expected.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

// "WPCA fleet <fleet>": the O of every certificate of the fleet.
[[nodiscard]] std::string organization_of(std::string_view fleet);

struct Ca {
  X509Ptr cert;
  PkeyPtr key;
  Clock::time_point not_after;
};

// PEM text of the file DIR/REL; the error names REL.
[[nodiscard]] Expected<X509Ptr> parse_certificate(const fs::path& dir, const fs::path& rel, const std::string& text);
[[nodiscard]] Expected<PkeyPtr> parse_private_key(const fs::path& dir, const fs::path& rel, const std::string& text);
[[nodiscard]] Expected<Ca> load_ca(const fs::path& dir);
// crl.pem, which must be signed by `ca`.
[[nodiscard]] Expected<CrlPtr> load_crl(const fs::path& dir, X509* ca);
// The CRL number of crl.pem, which must be signed by the CA.
[[nodiscard]] Expected<std::uint64_t> crl_number(const fs::path& dir, const Ca& ca);

// A self-signed CA certificate (serial 1) and its key: a fleet's CA, or an outsider's own.
struct SelfSigned {
  PkeyPtr key;
  X509Ptr cert;
};
[[nodiscard]] Expected<SelfSigned> make_self_signed(const std::string& common_name, const std::string& organization,
                                                   Clock::time_point not_before, Clock::time_point not_after);

// A member's certificate, key and signed permissions.
struct MemberDocuments {
  MemberInfo info;
  std::string certificate, key, permissions, permissions_p7s;
};
[[nodiscard]] Expected<MemberDocuments> member_documents(std::string_view name, MemberKind kind, X509* cert, EVP_PKEY* key,
                                                         X509* signer, EVP_PKEY* signer_key);
// members/<name>/ written in a hidden temporary folder and renamed into place.
[[nodiscard]] Expected<bool> write_member_folder(const fs::path& dir, const MemberDocuments& docs);
// Everything but members/<name>/ and fleet.json, for a new fleet whose CA is `ca`.
[[nodiscard]] Expected<bool> write_fleet_files(const fs::path& dir, X509* ca, EVP_PKEY* ca_key, Clock::time_point now,
                                               Clock::time_point ca_not_after, Rollback& rollback);

}  // namespace wpca::security::detail
