#pragma once
// The fleet PKI's cryptography (internal to wpca_security): owned OpenSSL
// objects, EC P-256 keys, X.509 certificates, the CRL and clear-signed S/MIME.
// No files here: fleet_folder.hpp reads and writes them.
#include <openssl/bio.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/x509.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/core/expected.hpp"

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

template <auto Free>
struct Deleter {
  template <typename T>
  void operator()(T* p) const noexcept {
    Free(p);
  }
};
inline void free_openssl_string(char* s) { OPENSSL_free(s); }

using BioPtr = std::unique_ptr<BIO, Deleter<BIO_free_all>>;
using PkeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY_free>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509_free>>;
using CrlPtr = std::unique_ptr<X509_CRL, Deleter<X509_CRL_free>>;
using RevokedPtr = std::unique_ptr<X509_REVOKED, Deleter<X509_REVOKED_free>>;
using NamePtr = std::unique_ptr<X509_NAME, Deleter<X509_NAME_free>>;
using ExtPtr = std::unique_ptr<X509_EXTENSION, Deleter<X509_EXTENSION_free>>;
using IntPtr = std::unique_ptr<ASN1_INTEGER, Deleter<ASN1_INTEGER_free>>;
using TimePtr = std::unique_ptr<ASN1_TIME, Deleter<ASN1_TIME_free>>;
using BnPtr = std::unique_ptr<BIGNUM, Deleter<BN_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX_free>>;
using OsslString = std::unique_ptr<char, Deleter<free_openssl_string>>;

// The reasons on OpenSSL's error queue (emptied), "; "-separated.
[[nodiscard]] std::string openssl_error();
// "what: <the queue's reasons>", ErrorCode::Internal.
[[nodiscard]] Error crypto_error(std::string_view what);

[[nodiscard]] std::string bio_text(BIO* bio);
[[nodiscard]] BioPtr memory_bio(std::string_view bytes);
[[nodiscard]] std::optional<Clock::time_point> from_asn1(const ASN1_TIME* t);

[[nodiscard]] Expected<PkeyPtr> make_key();
// CN first, then O: RFC 2253 prints them the other way round.
[[nodiscard]] Expected<NamePtr> make_name(const std::string& common_name, const std::string& organization);

struct CertificateSpec {
  const X509_NAME* subject = nullptr;
  EVP_PKEY* subject_key = nullptr;
  X509* issuer = nullptr;  // nullptr: self-signed with subject_key
  EVP_PKEY* issuer_key = nullptr;
  std::uint64_t serial = 0;
  Clock::time_point not_before, not_after;
  bool ca = false;  // a CA (also signs the S/MIME documents and the CRL) or a member's end-entity certificate
};

[[nodiscard]] Expected<X509Ptr> make_certificate(const CertificateSpec& spec);
[[nodiscard]] Expected<std::string> certificate_pem(X509* cert);
[[nodiscard]] Expected<std::string> key_pem(EVP_PKEY* key);
[[nodiscard]] std::string subject_rfc2253(X509* cert);
[[nodiscard]] std::string serial_decimal(X509* cert);

struct Revocation {
  std::string serial;  // decimal
  Clock::time_point at;
};

[[nodiscard]] Expected<std::string> make_crl(X509* ca, EVP_PKEY* ca_key, const std::vector<Revocation>& revoked,
                                             std::uint64_t number, Clock::time_point last_update,
                                             Clock::time_point next_update);

// Clear-signed (detached) S/MIME with a text/plain part, as
// `openssl smime -sign -text -in FILE -signer CERT -inkey KEY` writes it.
[[nodiscard]] Expected<std::string> smime_sign(std::string_view text, X509* signer, EVP_PKEY* key);

// The checks of `wpca fleet list --verify` (issue 22 §5), OpenSSL's verifiers only.

// One error of X509_verify_cert: an X509_V_ERR_* code, and where in the chain
// (0: the certificate itself, 1: its issuer).
struct VerifyError {
  int code = 0;
  int depth = 0;
};
// X509_verify_cert of `cert` with `ca` as the only trust anchor (no CRL: the
// caller checks revocation with is_revoked). The verifier goes on after an
// error, so every error is listed, each once; empty: verified (chain,
// signatures, validity dates now). Fails only when OpenSSL cannot run it.
[[nodiscard]] Expected<std::vector<VerifyError>> verify_certificate(X509* cert, X509* ca);
// X509_verify_cert_error_string of `code`.
[[nodiscard]] std::string verify_error_text(int code);
// Whether `crl` lists `cert` (its serial, for its issuer): X509_CRL_get0_by_cert.
[[nodiscard]] bool is_revoked(X509_CRL* crl, X509* cert);
// PKCS7_verify of a clear-signed S/MIME document against `ca` as the only
// trust anchor, with PKCS7_TEXT, as Fast DDS checks governance and
// permissions: the signed text, or an Invalid error with OpenSSL's reasons.
[[nodiscard]] Expected<std::string> smime_verify(std::string_view smime, X509* ca);

}  // namespace wpca::security::detail
