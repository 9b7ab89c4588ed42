// Keys, certificates, the CRL and S/MIME signatures on the OpenSSL 3 C API
// (crypto.hpp). Every OpenSSL object is owned by a unique_ptr with its free
// function.
#include "crypto.hpp"

#include <fmt/format.h>
#include <openssl/asn1.h>
#include <openssl/bn.h>
#include <openssl/crypto.h>
#include <openssl/ec.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509v3.h>

#include <algorithm>
#include <ctime>

namespace wpca::security::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;

std::string openssl_error() {
  std::string text;
  while (const unsigned long code = ERR_get_error()) {
    const char* reason = ERR_reason_error_string(code);
    std::string one;
    if (reason != nullptr) {
      one = reason;
    } else {
      char buffer[256];
      ERR_error_string_n(code, buffer, sizeof buffer);
      one = buffer;
    }
    if (text.find(one) != std::string::npos) continue;
    if (!text.empty()) text += "; ";
    text += one;
  }
  return text.empty() ? std::string("no reason given by OpenSSL") : text;
}

Error crypto_error(std::string_view what) {
  return Error{ErrorCode::Internal, fmt::format("{}: {}", what, openssl_error())};
}

std::string bio_text(BIO* bio) {
  char* data = nullptr;
  const long size = BIO_get_mem_data(bio, &data);
  return size > 0 ? std::string(data, static_cast<std::size_t>(size)) : std::string();
}

BioPtr memory_bio(std::string_view bytes) {
  return BioPtr(BIO_new_mem_buf(bytes.data(), static_cast<int>(bytes.size())));
}

std::optional<Clock::time_point> from_asn1(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) return std::nullopt;
  return Clock::from_time_t(timegm(&tm));
}

Expected<PkeyPtr> make_key() {
  PkeyPtr key(EVP_EC_gen("P-256"));
  if (!key) return crypto_error("cannot generate an EC P-256 key");
  return key;
}

// CN first, then O: RFC 2253 prints them the other way round.
Expected<NamePtr> make_name(const std::string& common_name, const std::string& organization) {
  NamePtr name(X509_NAME_new());
  const auto add = [&](const char* field, const std::string& value) {
    return X509_NAME_add_entry_by_txt(name.get(), field, MBSTRING_UTF8,
                                      reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0) == 1;
  };
  if (!name || !add("CN", common_name) || !add("O", organization)) return crypto_error("cannot build a subject name");
  return name;
}


Expected<bool> add_extension(X509* cert, X509V3_CTX* ctx, int nid, const char* value) {
  ExtPtr ext(X509V3_EXT_nconf_nid(nullptr, ctx, nid, value));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1)
    return crypto_error(fmt::format("cannot add the extension {}", value));
  return true;
}

Expected<X509Ptr> make_certificate(const CertificateSpec& spec) {
  X509Ptr cert(X509_new());
  if (!cert) return crypto_error("cannot allocate a certificate");
  X509* x = cert.get();
  X509* issuer = spec.issuer != nullptr ? spec.issuer : x;
  EVP_PKEY* issuer_key = spec.issuer != nullptr ? spec.issuer_key : spec.subject_key;
  if (X509_set_version(x, X509_VERSION_3) != 1 || ASN1_INTEGER_set_uint64(X509_get_serialNumber(x), spec.serial) != 1 ||
      ASN1_TIME_set(X509_getm_notBefore(x), Clock::to_time_t(spec.not_before)) == nullptr ||
      ASN1_TIME_set(X509_getm_notAfter(x), Clock::to_time_t(spec.not_after)) == nullptr ||
      X509_set_subject_name(x, spec.subject) != 1 ||
      X509_set_issuer_name(x, spec.issuer != nullptr ? X509_get_subject_name(spec.issuer) : spec.subject) != 1 ||
      X509_set_pubkey(x, spec.subject_key) != 1) {
    return crypto_error("cannot fill in a certificate");
  }
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, x, nullptr, nullptr, 0);
  if (X509V3_set_issuer_pkey(&ctx, issuer_key) != 1) return crypto_error("cannot set the issuer key");
  // digitalSignature on the CA: it signs governance.p7s and permissions.p7s,
  // and PKCS7_verify (Fast DDS, `openssl smime -verify`) checks the S/MIME
  // signing purpose, which needs it when keyUsage is present.
  const char* key_usage = spec.ca ? "critical,digitalSignature,keyCertSign,cRLSign" : "critical,digitalSignature";
  for (const auto& [nid, value] : {std::pair{NID_basic_constraints, spec.ca ? "critical,CA:TRUE" : "CA:FALSE"},
                                   std::pair{NID_key_usage, key_usage}, std::pair{NID_subject_key_identifier, "hash"},
                                   std::pair{NID_authority_key_identifier, "keyid:always"}}) {
    if (auto ok = add_extension(x, &ctx, nid, value); !ok) return ok.error();
  }
  if (X509_sign(x, issuer_key, EVP_sha256()) <= 0) return crypto_error("cannot sign a certificate");
  return cert;
}

template <typename Write>
Expected<std::string> pem(Write write, std::string_view what) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  if (!bio || write(bio.get()) != 1) return crypto_error(fmt::format("cannot encode {} as PEM", what));
  return bio_text(bio.get());
}

Expected<std::string> certificate_pem(X509* cert) {
  return pem([&](BIO* b) { return PEM_write_bio_X509(b, cert); }, "a certificate");
}
Expected<std::string> key_pem(EVP_PKEY* key) {
  return pem([&](BIO* b) { return PEM_write_bio_PrivateKey(b, key, nullptr, nullptr, 0, nullptr, nullptr); },
             "a private key");
}

std::string subject_rfc2253(X509* cert) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  if (!bio || X509_NAME_print_ex(bio.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253) < 0) return {};
  return bio_text(bio.get());
}

std::string serial_decimal(X509* cert) {
  BnPtr bn(ASN1_INTEGER_to_BN(X509_get0_serialNumber(cert), nullptr));
  if (!bn) return {};
  OsslString text(BN_bn2dec(bn.get()));
  return text ? std::string(text.get()) : std::string();
}


Expected<std::string> make_crl(X509* ca, EVP_PKEY* ca_key, const std::vector<Revocation>& revoked, std::uint64_t number,
                               Clock::time_point last_update, Clock::time_point next_update) {
  CrlPtr crl(X509_CRL_new());
  if (!crl) return crypto_error("cannot allocate a CRL");
  TimePtr last(ASN1_TIME_set(nullptr, Clock::to_time_t(last_update)));
  TimePtr next(ASN1_TIME_set(nullptr, Clock::to_time_t(next_update)));
  if (!last || !next || X509_CRL_set_version(crl.get(), X509_CRL_VERSION_2) != 1 ||
      X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(ca)) != 1 ||
      X509_CRL_set1_lastUpdate(crl.get(), last.get()) != 1 || X509_CRL_set1_nextUpdate(crl.get(), next.get()) != 1) {
    return crypto_error("cannot fill in the CRL");
  }
  for (const auto& r : revoked) {
    BIGNUM* raw = nullptr;
    if (BN_dec2bn(&raw, r.serial.c_str()) == 0)
      return Error{ErrorCode::Invalid, fmt::format("serial '{}' is not a decimal number", r.serial)};
    BnPtr bn(raw);
    IntPtr serial(BN_to_ASN1_INTEGER(bn.get(), nullptr));
    TimePtr at(ASN1_TIME_set(nullptr, Clock::to_time_t(r.at)));
    RevokedPtr entry(X509_REVOKED_new());
    if (!serial || !at || !entry || X509_REVOKED_set_serialNumber(entry.get(), serial.get()) != 1 ||
        X509_REVOKED_set_revocationDate(entry.get(), at.get()) != 1 ||
        X509_CRL_add0_revoked(crl.get(), entry.get()) != 1) {
      return crypto_error("cannot add a revoked serial to the CRL");
    }
    static_cast<void>(entry.release());  // the CRL owns it now
  }
  IntPtr crl_number(ASN1_INTEGER_new());
  if (!crl_number || ASN1_INTEGER_set_uint64(crl_number.get(), number) != 1 ||
      X509_CRL_add1_ext_i2d(crl.get(), NID_crl_number, crl_number.get(), 0, 0) != 1) {
    return crypto_error("cannot set the CRL number");
  }
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, ca, nullptr, nullptr, crl.get(), 0);
  ExtPtr akid(X509V3_EXT_nconf_nid(nullptr, &ctx, NID_authority_key_identifier, "keyid:always"));
  if (!akid || X509_CRL_add_ext(crl.get(), akid.get(), -1) != 1)
    return crypto_error("cannot add the CRL's authority key id");
  if (X509_CRL_sort(crl.get()) != 1 || X509_CRL_sign(crl.get(), ca_key, EVP_sha256()) <= 0) {
    return crypto_error("cannot sign the CRL");
  }
  return pem([&](BIO* b) { return PEM_write_bio_X509_CRL(b, crl.get()); }, "the CRL");
}

// Clear-signed (detached) S/MIME with a text/plain part, as
// `openssl smime -sign -text -in FILE -signer CERT -inkey KEY` writes it.
Expected<std::string> smime_sign(std::string_view text, X509* signer, EVP_PKEY* key) {
  constexpr int kFlags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  BioPtr in = memory_bio(text);
  if (!in) return crypto_error("cannot allocate a buffer");
  Pkcs7Ptr p7(PKCS7_sign(signer, key, nullptr, in.get(), kFlags));
  if (!p7) return crypto_error("cannot sign");
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!out || SMIME_write_PKCS7(out.get(), p7.get(), in.get(), kFlags) != 1) return crypto_error("cannot write S/MIME");
  return bio_text(out.get());
}

namespace {

// Collects every error into the vector in the context's app data and lets the verifier go on.
int collect_errors(int ok, X509_STORE_CTX* ctx) {
  if (ok == 1) return 1;
  auto* errors = static_cast<std::vector<VerifyError>*>(X509_STORE_CTX_get_app_data(ctx));
  const VerifyError e{X509_STORE_CTX_get_error(ctx), X509_STORE_CTX_get_error_depth(ctx)};
  if (errors != nullptr && std::none_of(errors->begin(), errors->end(), [&](const VerifyError& seen) {
        return seen.code == e.code && seen.depth == e.depth;
      })) {
    errors->push_back(e);
  }
  return 1;
}

// A store whose only trust anchor is `ca`.
Expected<StorePtr> store_of(X509* ca) {
  StorePtr store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) return crypto_error("cannot set up a certificate store");
  return store;
}

}  // namespace

Expected<std::vector<VerifyError>> verify_certificate(X509* cert, X509* ca) {
  auto store = store_of(ca);
  if (!store) return store.error();
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  std::vector<VerifyError> errors;
  if (!ctx || X509_STORE_CTX_init(ctx.get(), store->get(), cert, nullptr) != 1 ||
      X509_STORE_CTX_set_app_data(ctx.get(), &errors) != 1) {
    return crypto_error("cannot set up the certificate verifier");
  }
  X509_STORE_CTX_set_verify_cb(ctx.get(), collect_errors);
  const int ok = X509_verify_cert(ctx.get());
  ERR_clear_error();
  // ok 1 with errors: the callback let the verifier go on. ok <= 0 without one: it could not run.
  if (ok != 1 && errors.empty()) {
    const int code = X509_STORE_CTX_get_error(ctx.get());
    errors.push_back({code == X509_V_OK ? X509_V_ERR_UNSPECIFIED : code, X509_STORE_CTX_get_error_depth(ctx.get())});
  }
  return errors;
}

std::string verify_error_text(int code) { return X509_verify_cert_error_string(code); }

bool is_revoked(X509_CRL* crl, X509* cert) {
  X509_REVOKED* entry = nullptr;
  return X509_CRL_get0_by_cert(crl, &entry, cert) == 1;
}

Expected<std::string> smime_verify(std::string_view smime, X509* ca) {
  auto store = store_of(ca);
  if (!store) return store.error();
  BioPtr in = memory_bio(smime);
  BIO* content_raw = nullptr;
  Pkcs7Ptr p7(in ? SMIME_read_PKCS7(in.get(), &content_raw) : nullptr);
  BioPtr content(content_raw);
  if (!p7) return Error{ErrorCode::Parse, fmt::format("not S/MIME ({})", openssl_error())};
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!out) return crypto_error("cannot allocate a buffer");
  if (PKCS7_verify(p7.get(), nullptr, store->get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    return Error{ErrorCode::Invalid, openssl_error()};
  }
  return bio_text(out.get());
}

}  // namespace wpca::security::detail
