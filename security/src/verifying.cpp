// The fleet folder checked on disk (verifying.hpp): every check is one of
// OpenSSL's (X509_verify_cert, X509_CRL_verify, X509_CRL_get0_by_cert,
// X509_check_private_key, PKCS7_verify); this file turns their answers into
// sentences.
#include "verifying.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <openssl/err.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <optional>

#include "documents.hpp"
#include "fleet_folder.hpp"
#include "issuing.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;

namespace {

// DIR/REL's bytes, or nullopt with the problem recorded.
std::optional<std::string> read_checked(const fs::path& dir, const fs::path& rel, std::vector<std::string>& problems) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / rel, ec)) {
    problems.push_back(fmt::format("{} is missing", rel.string()));
    return std::nullopt;
  }
  auto text = read_file(dir, rel);
  if (!text) {
    problems.push_back(error_what(text.error(), dir));
    return std::nullopt;
  }
  return std::move(*text);
}

X509Ptr read_certificate(const fs::path& dir, const fs::path& rel, std::vector<std::string>& problems) {
  const auto text = read_checked(dir, rel, problems);
  if (!text) return nullptr;
  auto cert = parse_certificate(dir, rel, *text);
  if (!cert) {
    problems.push_back(error_what(cert.error(), dir));
    return nullptr;
  }
  return std::move(*cert);
}

std::string time_text(const ASN1_TIME* t) {
  const auto tp = from_asn1(t);
  return tp ? iso8601(*tp) : std::string("an unreadable time");
}

// The codes by which X509_verify_cert says that the fleet CA did not issue the certificate.
bool is_issuer_error(int code) {
  switch (code) {
    case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT:
    case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY:
    case X509_V_ERR_UNABLE_TO_VERIFY_LEAF_SIGNATURE:
    case X509_V_ERR_UNABLE_TO_DECRYPT_CERT_SIGNATURE:
    case X509_V_ERR_UNABLE_TO_DECODE_ISSUER_PUBLIC_KEY:
    case X509_V_ERR_CERT_SIGNATURE_FAILURE:
    case X509_V_ERR_DEPTH_ZERO_SELF_SIGNED_CERT:
    case X509_V_ERR_SELF_SIGNED_CERT_IN_CHAIN:
    case X509_V_ERR_SUBJECT_ISSUER_MISMATCH:
    case X509_V_ERR_AKID_SKID_MISMATCH:
    case X509_V_ERR_AKID_ISSUER_SERIAL_MISMATCH:
    case X509_V_ERR_CERT_UNTRUSTED:
    case X509_V_ERR_CERT_REJECTED: return true;
    default: return false;
  }
}

// X509_verify_cert's errors on `cert` (the file `rel`; `ca` is ca.pem) as sentences.
void verify_against_ca(X509* cert, X509* ca, const std::string& rel, std::vector<std::string>& problems) {
  const auto first = static_cast<std::ptrdiff_t>(problems.size());
  auto errors = verify_certificate(cert, ca);
  if (!errors) {
    problems.push_back(fmt::format("{} could not be verified: {}", rel, errors.error().message));
    return;
  }
  std::vector<std::string> issuer_reasons;
  for (const auto& e : *errors) {
    const std::string reason = verify_error_text(e.code);
    if (e.depth > 0) {
      problems.push_back(fmt::format("{}: its issuer, the fleet CA in ca.pem, fails: {}", rel, reason));
    } else if (is_issuer_error(e.code)) {
      if (std::find(issuer_reasons.begin(), issuer_reasons.end(), reason) == issuer_reasons.end())
        issuer_reasons.push_back(reason);
    } else if (e.code == X509_V_ERR_CERT_HAS_EXPIRED) {
      problems.push_back(fmt::format("{} expired on {}", rel, time_text(X509_get0_notAfter(cert))));
    } else if (e.code == X509_V_ERR_CERT_NOT_YET_VALID) {
      problems.push_back(fmt::format("{} is not valid before {}", rel, time_text(X509_get0_notBefore(cert))));
    } else {
      problems.push_back(fmt::format("{} fails verification against ca.pem: {}", rel, reason));
    }
  }
  if (!issuer_reasons.empty()) {
    problems.insert(problems.begin() + first,
                    fmt::format("{} is not signed by the fleet CA in ca.pem ({})", rel, fmt::join(issuer_reasons, "; ")));
  }
}

}  // namespace

FleetTrust check_fleet_files(const fs::path& dir) {
  FleetTrust trust;
  auto& problems = trust.problems;
  trust.ca = read_certificate(dir, "ca.pem", problems);
  if (!trust.ca) return trust;  // nothing else can be checked without the CA

  // The CA as its own trust anchor: its self-signature and its dates.
  if (auto errors = verify_certificate(trust.ca.get(), trust.ca.get()); !errors) {
    problems.push_back(fmt::format("ca.pem could not be verified: {}", errors.error().message));
  } else {
    for (const auto& e : *errors) {
      if (e.code == X509_V_ERR_CERT_HAS_EXPIRED) {
        problems.push_back(fmt::format("ca.pem (the fleet CA) expired on {}", time_text(X509_get0_notAfter(trust.ca.get()))));
      } else if (e.code == X509_V_ERR_CERT_NOT_YET_VALID) {
        problems.push_back(
            fmt::format("ca.pem (the fleet CA) is not valid before {}", time_text(X509_get0_notBefore(trust.ca.get()))));
      } else {
        problems.push_back(fmt::format("ca.pem (the fleet CA) fails verification: {}", verify_error_text(e.code)));
      }
    }
  }

  std::error_code ec;
  if (!fs::is_regular_file(dir / "crl.pem", ec)) {
    problems.push_back("crl.pem is missing");
  } else if (auto crl = load_crl(dir, trust.ca.get()); !crl) {
    problems.push_back(error_what(crl.error(), dir));
  } else {
    trust.crl = std::move(*crl);
    const ASN1_TIME* next = X509_CRL_get0_nextUpdate(trust.crl.get());
    if (next != nullptr && X509_cmp_current_time(next) < 0)
      problems.push_back(fmt::format("crl.pem is out of date: its next update was due {}", time_text(next)));
  }

  if (const auto governance = read_checked(dir, "governance.p7s", problems)) {
    if (auto text = smime_verify(*governance, trust.ca.get()); !text) {
      problems.push_back(text.error().code == ErrorCode::Parse
                             ? fmt::format("governance.p7s is {}", text.error().message)
                             : fmt::format("governance.p7s does not verify as signed by the fleet CA in ca.pem ({})",
                                           text.error().message));
    }
  }
  return trust;
}

std::vector<std::string> check_member(const fs::path& dir, const FleetTrust& trust, const MemberInfo& m) {
  std::vector<std::string> problems;
  const fs::path folder = fs::path("members") / m.name;
  const std::string cert_rel = (folder / "cert.pem").string();
  const std::string key_rel = (folder / "key.pem").string();
  const std::string permissions_rel = (folder / "permissions.p7s").string();
  if (!trust.ca) problems.push_back(fmt::format("{} cannot be verified: the fleet CA in ca.pem is unusable", folder.string()));

  // The certificate: the CA's, within its dates, the one fleet.json lists, revoked exactly when fleet.json says so.
  X509Ptr cert = read_certificate(dir, cert_rel, problems);
  if (cert) {
    if (trust.ca) verify_against_ca(cert.get(), trust.ca.get(), cert_rel, problems);
    const std::string subject = subject_rfc2253(cert.get());
    if (subject != m.subject_rfc2253)
      problems.push_back(fmt::format("{} has the subject '{}', fleet.json lists '{}'", cert_rel, subject, m.subject_rfc2253));
    const std::string serial = serial_decimal(cert.get());
    if (serial != m.serial)
      problems.push_back(fmt::format("{} has the serial {}, fleet.json lists {}", cert_rel, serial, m.serial));
    if (trust.crl) {
      const bool in_crl = is_revoked(trust.crl.get(), cert.get());
      if (in_crl) {
        problems.push_back(fmt::format("{} is revoked: crl.pem lists its serial {}{}", cert_rel, serial,
                                       m.revoked ? "" : " (fleet.json does not say so)"));
      } else if (m.revoked) {
        problems.push_back(
            fmt::format("fleet.json says '{}' is revoked, but crl.pem does not list the serial {} of {}", m.name, serial, cert_rel));
      }
    } else if (trust.ca) {
      problems.push_back(fmt::format("{}: revocation not checked, crl.pem is unusable", cert_rel));
    }
  }

  // The private key: the certificate's.
  if (const auto text = read_checked(dir, key_rel, problems)) {
    auto key = parse_private_key(dir, key_rel, *text);
    if (!key) {
      problems.push_back(error_what(key.error(), dir));
    } else if (cert && X509_check_private_key(cert.get(), key->get()) != 1) {
      ERR_clear_error();
      problems.push_back(fmt::format("{} is not the private key of {}", key_rel, cert_rel));
    }
  }

  // The permissions: signed by the CA, for the certificate's subject.
  if (const auto text = read_checked(dir, permissions_rel, problems); text && trust.ca) {
    auto xml = smime_verify(*text, trust.ca.get());
    if (!xml) {
      problems.push_back(xml.error().code == ErrorCode::Parse
                             ? fmt::format("{} is {}", permissions_rel, xml.error().message)
                             : fmt::format("{} does not verify as signed by the fleet CA in ca.pem ({})", permissions_rel,
                                           xml.error().message));
    } else if (const auto named = permissions_subject(*xml); !named) {
      problems.push_back(fmt::format("{} names no <subject_name>", permissions_rel));
    } else if (cert && *named != xml_escape(subject_rfc2253(cert.get()))) {
      problems.push_back(fmt::format("{} grants the subject '{}', not '{}' of {}", permissions_rel, *named,
                                     subject_rfc2253(cert.get()), cert_rel));
    }
  }
  return problems;
}

}  // namespace wpca::security::detail
