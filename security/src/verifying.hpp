#pragma once
// A fleet folder checked on disk (internal to wpca_security; issue 22 §5,
// `wpca fleet list --verify`): what fleet.json says against what the files
// are, with OpenSSL's verifiers (crypto.hpp). Each problem is a sentence
// that names the file at fault, relative to the folder. Only public files
// are read: a robot's copy of the folder without ca.key.pem verifies too.
#include <filesystem>
#include <string>
#include <vector>

#include "crypto.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;

// The fleet's own files: the CA (ca.pem, verified as its own trust anchor:
// self-signed, within its dates), the CRL (crl.pem: signed by the CA, not past
// its next update) and the governance (governance.p7s: S/MIME signed by the CA).
struct FleetTrust {
  X509Ptr ca;   // null when ca.pem is missing or not a certificate
  CrlPtr crl;   // null when crl.pem is missing, not a CRL or not signed by the CA
  std::vector<std::string> problems;
};
[[nodiscard]] FleetTrust check_fleet_files(const fs::path& dir);

// members/<name>/: cert.pem (a certificate signed by the CA, within its dates,
// with fleet.json's subject and serial, not in the CRL, revoked exactly when
// fleet.json says so), key.pem (the certificate's private key) and
// permissions.p7s (S/MIME signed by the CA, naming the certificate's subject).
[[nodiscard]] std::vector<std::string> check_member(const fs::path& dir, const FleetTrust& trust, const MemberInfo& m);

}  // namespace wpca::security::detail
