// The CA and the members' documents on disk (issuing.hpp).
#include "issuing.hpp"

#include <fmt/format.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <tuple>

#include "documents.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

std::string organization_of(std::string_view fleet) { return fmt::format("WPCA fleet {}", fleet); }


Expected<X509Ptr> parse_certificate(const fs::path& dir, const fs::path& rel, const std::string& text) {
  BioPtr bio = memory_bio(text);
  X509Ptr cert(bio ? PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!cert)
    return fleet_error(ErrorCode::Parse, dir,
                       fmt::format("{} is not a PEM certificate ({})", rel.string(), openssl_error()));
  return cert;
}

Expected<PkeyPtr> parse_private_key(const fs::path& dir, const fs::path& rel, const std::string& text) {
  BioPtr bio = memory_bio(text);
  PkeyPtr key(bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!key)
    return fleet_error(ErrorCode::Parse, dir,
                       fmt::format("{} is not a PEM private key ({})", rel.string(), openssl_error()));
  return key;
}

Expected<Ca> load_ca(const fs::path& dir) {
  auto cert_text = read_file(dir, "ca.pem");
  if (!cert_text) return cert_text.error();
  auto cert = parse_certificate(dir, "ca.pem", *cert_text);
  if (!cert) return cert.error();
  auto key_text = read_file(dir, "ca.key.pem");
  if (!key_text) return key_text.error();
  auto parsed_key = parse_private_key(dir, "ca.key.pem", *key_text);
  if (!parsed_key) return parsed_key.error();
  PkeyPtr key = std::move(*parsed_key);
  if (X509_check_private_key(cert->get(), key.get()) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Invalid, dir, "ca.key.pem is not the key of ca.pem");
  }
  const auto not_after = from_asn1(X509_get0_notAfter(cert->get()));
  if (!not_after) return fleet_error(ErrorCode::Parse, dir, "ca.pem has an unreadable notAfter");
  return Ca{std::move(*cert), std::move(key), *not_after};
}

Expected<CrlPtr> load_crl(const fs::path& dir, X509* ca) {
  auto text = read_file(dir, "crl.pem");
  if (!text) return text.error();
  BioPtr bio = memory_bio(*text);
  CrlPtr crl(bio ? PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!crl) return fleet_error(ErrorCode::Parse, dir, fmt::format("crl.pem is not a PEM CRL ({})", openssl_error()));
  if (X509_CRL_verify(crl.get(), X509_get0_pubkey(ca)) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Invalid, dir, "crl.pem is not signed by ca.pem");
  }
  return crl;
}

Expected<std::uint64_t> crl_number(const fs::path& dir, const Ca& ca) {
  auto loaded = load_crl(dir, ca.cert.get());
  if (!loaded) return loaded.error();
  const CrlPtr& crl = *loaded;
  IntPtr number(static_cast<ASN1_INTEGER*>(X509_CRL_get_ext_d2i(crl.get(), NID_crl_number, nullptr, nullptr)));
  std::uint64_t value = 0;
  if (!number || ASN1_INTEGER_get_uint64(&value, number.get()) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Parse, dir, "crl.pem has no CRL number");
  }
  return value;
}

Expected<SelfSigned> make_self_signed(const std::string& common_name, const std::string& organization, Clock::time_point not_before,
                                      Clock::time_point not_after) {
  auto key = make_key();
  if (!key) return key.error();
  auto subject = make_name(common_name, organization);
  if (!subject) return subject.error();
  CertificateSpec spec;
  spec.subject = subject->get();
  spec.subject_key = key->get();
  spec.serial = 1;
  spec.not_before = not_before;
  spec.not_after = not_after;
  spec.ca = true;
  auto cert = make_certificate(spec);
  if (!cert) return cert.error();
  return SelfSigned{std::move(*key), std::move(*cert)};
}


Expected<MemberDocuments> member_documents(std::string_view name, MemberKind kind, X509* cert, EVP_PKEY* key,
                                           X509* signer, EVP_PKEY* signer_key) {
  MemberDocuments docs;
  docs.info.name = std::string(name);
  docs.info.kind = kind;
  docs.info.serial = serial_decimal(cert);
  docs.info.subject_rfc2253 = subject_rfc2253(cert);
  const auto nb = from_asn1(X509_get0_notBefore(cert));
  const auto na = from_asn1(X509_get0_notAfter(cert));
  if (docs.info.serial.empty() || docs.info.subject_rfc2253.empty() || !nb || !na) {
    return crypto_error("cannot read back the issued certificate");
  }
  docs.info.not_before = *nb;
  docs.info.not_after = *na;
  auto cert_text = certificate_pem(cert);
  if (!cert_text) return cert_text.error();
  auto key_text = key_pem(key);
  if (!key_text) return key_text.error();
  docs.certificate = std::move(*cert_text);
  docs.key = std::move(*key_text);
  docs.permissions = permissions_xml(docs.info);
  auto signed_text = smime_sign(docs.permissions, signer, signer_key);
  if (!signed_text) return signed_text.error();
  docs.permissions_p7s = std::move(*signed_text);
  return docs;
}

Expected<bool> write_member_folder(const fs::path& dir, const MemberDocuments& docs) {
  const fs::path rel = fs::path("members") / docs.info.name;
  const fs::path final_path = dir / rel;
  const fs::path temp = temp_name(final_path);
  std::error_code ec;
  fs::create_directories(dir / "members", ec);
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot create members/: " + ec.message());
  fs::create_directory(temp, ec);
  if (ec) return fleet_error(ErrorCode::Io, dir, fmt::format("cannot create a folder in members/: {}", ec.message()));
  Rollback rollback;
  rollback.add(temp);
  const fs::path temp_rel = fs::path("members") / temp.filename();
  using File = std::tuple<const char*, std::string_view, mode_t>;
  for (const auto& [file, bytes, mode] :
       {File{"cert.pem", docs.certificate, 0644}, File{"key.pem", docs.key, 0600},
        File{"permissions.xml", docs.permissions, 0644}, File{"permissions.p7s", docs.permissions_p7s, 0644}}) {
    if (auto ok = write_file(dir, temp_rel / file, bytes, mode); !ok) return ok.error();
  }
  if (::rename(temp.c_str(), final_path.c_str()) != 0) {
    return fleet_error(ErrorCode::Io, dir,
                       fmt::format("cannot rename a temporary folder to {}: {}", rel.string(), errno_text(errno)));
  }
  rollback.commit();
  return true;
}

Expected<bool> write_fleet_files(const fs::path& dir, X509* ca, EVP_PKEY* ca_key, Clock::time_point now,
                                 Clock::time_point ca_not_after, Rollback& rollback) {
  auto key_text = key_pem(ca_key);
  if (!key_text) return key_text.error();
  auto cert_text = certificate_pem(ca);
  if (!cert_text) return cert_text.error();
  auto crl = make_crl(ca, ca_key, {}, 1, now, ca_not_after);
  if (!crl) return crl.error();
  auto governance = smime_sign(governance_xml(), ca, ca_key);
  if (!governance) return governance.error();
  using File = std::tuple<const char*, std::string_view, mode_t>;
  for (const auto& [file, bytes, mode] :
       {File{"ca.key.pem", *key_text, 0600}, File{"ca.pem", *cert_text, 0644}, File{"crl.pem", *crl, 0644},
        File{"governance.xml", governance_xml(), 0644}, File{"governance.p7s", *governance, 0644}}) {
    if (auto ok = write_file(dir, file, bytes, mode); !ok) return ok.error();
    rollback.add(dir / file);
  }
  std::error_code ec;
  if (fs::create_directory(dir / "members", ec)) rollback.add(dir / "members");
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot create members/: " + ec.message());
  return true;
}

}  // namespace wpca::security::detail
