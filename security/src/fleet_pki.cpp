// The fleet PKI (fleet_pki.hpp) on the OpenSSL 3 C API. Every OpenSSL object
// is owned by a unique_ptr with its free function; files are written to a
// temporary name and renamed; the registry (fleet.json) is written last.
#include "wpca/security/fleet_pki.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <openssl/asn1.h>
#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/crypto.h>
#include <openssl/ec.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <memory>
#include <tuple>
#include <utility>

namespace wpca::security {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::system_clock;
using Json = nlohmann::ordered_json;  // fleet.json keeps the order written

constexpr int kSchema = 1;
constexpr std::size_t kMaxNameLength = 63;
constexpr int kMaxCaDays = 36500;
constexpr int kOutsiderDays = 365;
constexpr const char* kInitHint = "(is this a folder made by `wpca fleet init`?)";

// --- OpenSSL ownership ------------------------------------------------------

template <auto Free>
struct Deleter {
  template <typename T>
  void operator()(T* p) const noexcept {
    Free(p);
  }
};
void free_openssl_string(char* s) { OPENSSL_free(s); }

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
using OsslString = std::unique_ptr<char, Deleter<free_openssl_string>>;

// The reasons on OpenSSL's error queue (emptied), "; "-separated.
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

// "fleet 'DIR': what".
Error fleet_error(ErrorCode code, const fs::path& dir, std::string_view what) {
  return Error{code, fmt::format("fleet '{}': {}", dir.string(), what)};
}

std::string bio_text(BIO* bio) {
  char* data = nullptr;
  const long size = BIO_get_mem_data(bio, &data);
  return size > 0 ? std::string(data, static_cast<std::size_t>(size)) : std::string();
}

BioPtr memory_bio(std::string_view bytes) {
  return BioPtr(BIO_new_mem_buf(bytes.data(), static_cast<int>(bytes.size())));
}

// --- time ---------------------------------------------------------------------

Clock::time_point whole_seconds(Clock::time_point t) { return std::chrono::floor<std::chrono::seconds>(t); }

std::string format_utc(Clock::time_point t, const char* format) {
  const std::time_t seconds = Clock::to_time_t(whole_seconds(t));
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buffer[64];
  const std::size_t n = std::strftime(buffer, sizeof buffer, format, &tm);
  return std::string(buffer, n);
}

// The DDS permissions validity format: UTC without a zone letter.
std::string xml_time(Clock::time_point t) { return format_utc(t, "%Y-%m-%dT%H:%M:%S"); }

std::optional<Clock::time_point> parse_iso8601(const std::string& text) {
  std::tm tm{};
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2dZ%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec, &consumed) != 6 ||
      consumed != static_cast<int>(text.size()) || text.size() != 20) {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return Clock::from_time_t(timegm(&tm));
}

std::optional<Clock::time_point> from_asn1(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) return std::nullopt;
  return Clock::from_time_t(timegm(&tm));
}

// --- files ----------------------------------------------------------------------

std::string errno_text(int error) { return std::strerror(error); }

// An owned file descriptor, closed on destruction.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    std::swap(fd_, other.fd_);
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_ = -1;
};

// flock on the fleet folder itself: concurrent `wpca fleet add` runs take
// turns (next_serial stays unique); readers share it.
Expected<Fd> lock_folder(const fs::path& dir, bool exclusive) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) return fleet_error(ErrorCode::Io, dir, "cannot open the folder: " + errno_text(errno));
  while (::flock(fd.get(), exclusive ? LOCK_EX : LOCK_SH) != 0) {
    if (errno != EINTR) return fleet_error(ErrorCode::Io, dir, "cannot lock the folder: " + errno_text(errno));
  }
  return fd;
}

Expected<std::string> read_file(const fs::path& dir, const fs::path& rel) {
  const fs::path path = dir / rel;
  std::error_code ec;
  if (!fs::exists(path, ec))
    return fleet_error(ErrorCode::NotFound, dir, fmt::format("{} is missing {}", rel.string(), kInitHint));
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return fleet_error(ErrorCode::Io, dir, fmt::format("{} cannot be opened: {}", rel.string(), errno_text(errno)));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fleet_error(ErrorCode::Io, dir, fmt::format("{} cannot be read", rel.string()));
  return text;
}

std::atomic<unsigned> g_temp_counter{0};

fs::path temp_name(const fs::path& path) {
  return path.parent_path() / fmt::format(".{}.tmp{}-{}", path.filename().string(), ::getpid(), g_temp_counter++);
}

// Writes `bytes` to DIR/REL through a temporary file and a rename. A private
// file (mode without group/other bits) gets exactly that mode whatever the umask.
Expected<bool> write_file(const fs::path& dir, const fs::path& rel, std::string_view bytes, mode_t mode) {
  const fs::path path = dir / rel;
  const fs::path temp = temp_name(path);
  const auto failure = [&](std::string_view what) {
    const int error = errno;
    ::unlink(temp.c_str());
    return fleet_error(ErrorCode::Io, dir,
                       fmt::format("cannot write {}: {}: {}", rel.string(), what, errno_text(error)));
  };
  Fd fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode));
  if (fd.get() < 0) return failure("open");
  if ((mode & 077) == 0 && ::fchmod(fd.get(), mode) != 0) return failure("chmod");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return failure("write");
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd.get()) != 0) return failure("fsync");
  if (::close(fd.release()) != 0) return failure("close");
  if (::rename(temp.c_str(), path.c_str()) != 0) return failure("rename");
  return true;
}

// Files and folders written so far by an operation; removed unless committed.
class Rollback {
 public:
  Rollback() = default;
  Rollback(const Rollback&) = delete;
  Rollback& operator=(const Rollback&) = delete;
  ~Rollback() {
    if (committed_) return;
    for (auto it = paths_.rbegin(); it != paths_.rend(); ++it) {
      std::error_code ec;
      fs::remove_all(*it, ec);
    }
  }
  void add(fs::path path) { paths_.push_back(std::move(path)); }
  void commit() { committed_ = true; }

 private:
  std::vector<fs::path> paths_;
  bool committed_ = false;
};

// The absolute fleet folder, which must exist.
Expected<fs::path> existing_folder(const fs::path& dir) {
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot make the path absolute: " + ec.message());
  if (!fs::exists(root, ec)) {
    return fleet_error(ErrorCode::NotFound, dir, "the folder does not exist (make it with `wpca fleet init`)");
  }
  if (!fs::is_directory(root, ec)) return fleet_error(ErrorCode::Invalid, dir, "is not a folder");
  return root;
}

// --- names ----------------------------------------------------------------------

Expected<bool> check_name(std::string_view name, std::string_view what) {
  if (name.empty()) return Error{ErrorCode::Invalid, fmt::format("{} is empty", what)};
  if (name.size() > kMaxNameLength) {
    return Error{ErrorCode::Invalid, fmt::format("{} '{}' has {} characters, at most {} are allowed", what, name,
                                                 name.size(), kMaxNameLength)};
  }
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!ok) {
      const std::string shown =
          c >= 0x20 && c < 0x7f ? fmt::format("'{}'", static_cast<char>(c)) : fmt::format("byte 0x{:02x}", c);
      return Error{
          ErrorCode::Invalid,
          fmt::format(
              "{} '{}' has {} at position {}: use letters, digits, '_', '-' or '.' (it is a DDS partition name)", what,
              name, shown, i + 1)};
    }
  }
  if (name.front() == '.') {
    return Error{ErrorCode::Invalid,
                 fmt::format("{} '{}' starts with '.' (it names a folder under members/)", what, name)};
  }
  return true;
}

// --- XML ------------------------------------------------------------------------

constexpr const char* kGovernanceXml =
    R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>232</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";

std::string xml_escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string permissions_xml(const MemberInfo& m) {
  const std::string name = xml_escape(m.name);
  std::string rules;
  if (m.kind == MemberKind::Robot) {
    rules += fmt::format(R"(        <publish>
          <topics>
            <topic>*</topic>
          </topics>
          <partitions>
            <partition>wpca/{}</partition>
          </partitions>
        </publish>
        <publish>
          <topics>
            <topic>wpca/query_requests</topic>
            <topic>wpca/query_replies</topic>
            <topic>wpca/belief_proposals</topic>
          </topics>
        </publish>
)",
                         name);
  } else {
    rules += R"(        <publish>
          <topics>
            <topic>wpca/query_requests</topic>
          </topics>
        </publish>
)";
  }
  rules += R"(        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
          <partitions>
            <partition>wpca/*</partition>
          </partitions>
        </subscribe>
        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
        </subscribe>
)";
  return fmt::format(R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{}">
      <subject_name>{}</subject_name>
      <validity>
        <not_before>{}</not_before>
        <not_after>{}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>232</max>
          </id_range>
        </domains>
{}      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)",
                     name, xml_escape(m.subject_rfc2253), xml_time(m.not_before), xml_time(m.not_after), rules);
}

// --- keys, certificates, CRLs, S/MIME --------------------------------------------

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

std::string organization_of(std::string_view fleet) { return fmt::format("WPCA fleet {}", fleet); }

struct CertificateSpec {
  const X509_NAME* subject = nullptr;
  EVP_PKEY* subject_key = nullptr;
  X509* issuer = nullptr;  // nullptr: self-signed with subject_key
  EVP_PKEY* issuer_key = nullptr;
  std::uint64_t serial = 0;
  Clock::time_point not_before, not_after;
  bool ca = false;  // a CA (also signs the S/MIME documents and the CRL) or a member's end-entity certificate
};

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

struct Revocation {
  std::string serial;  // decimal
  Clock::time_point at;
};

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

// --- the fleet on disk ----------------------------------------------------------

struct Ca {
  X509Ptr cert;
  PkeyPtr key;
  Clock::time_point not_after;
};

Expected<X509Ptr> parse_certificate(const fs::path& dir, const fs::path& rel, const std::string& text) {
  BioPtr bio = memory_bio(text);
  X509Ptr cert(bio ? PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!cert)
    return fleet_error(ErrorCode::Parse, dir,
                       fmt::format("{} is not a PEM certificate ({})", rel.string(), openssl_error()));
  return cert;
}

Expected<Ca> load_ca(const fs::path& dir) {
  auto cert_text = read_file(dir, "ca.pem");
  if (!cert_text) return cert_text.error();
  auto cert = parse_certificate(dir, "ca.pem", *cert_text);
  if (!cert) return cert.error();
  auto key_text = read_file(dir, "ca.key.pem");
  if (!key_text) return key_text.error();
  BioPtr bio = memory_bio(*key_text);
  PkeyPtr key(bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!key)
    return fleet_error(ErrorCode::Parse, dir, fmt::format("ca.key.pem is not a PEM private key ({})", openssl_error()));
  if (X509_check_private_key(cert->get(), key.get()) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Invalid, dir, "ca.key.pem is not the key of ca.pem");
  }
  const auto not_after = from_asn1(X509_get0_notAfter(cert->get()));
  if (!not_after) return fleet_error(ErrorCode::Parse, dir, "ca.pem has an unreadable notAfter");
  return Ca{std::move(*cert), std::move(key), *not_after};
}

// The CRL number of crl.pem, which must be signed by the CA.
Expected<std::uint64_t> crl_number(const fs::path& dir, const Ca& ca) {
  auto text = read_file(dir, "crl.pem");
  if (!text) return text.error();
  BioPtr bio = memory_bio(*text);
  CrlPtr crl(bio ? PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (!crl) return fleet_error(ErrorCode::Parse, dir, fmt::format("crl.pem is not a PEM CRL ({})", openssl_error()));
  if (X509_CRL_verify(crl.get(), X509_get0_pubkey(ca.cert.get())) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Invalid, dir, "crl.pem is not signed by ca.pem");
  }
  IntPtr number(static_cast<ASN1_INTEGER*>(X509_CRL_get_ext_d2i(crl.get(), NID_crl_number, nullptr, nullptr)));
  std::uint64_t value = 0;
  if (!number || ASN1_INTEGER_get_uint64(&value, number.get()) != 1) {
    ERR_clear_error();
    return fleet_error(ErrorCode::Parse, dir, "crl.pem has no CRL number");
  }
  return value;
}

struct Registry {
  Json doc;
  std::string fleet;
  std::uint64_t next_serial = 0;
  std::vector<MemberInfo> members;  // in doc["members"] order
};

Json member_json(const MemberInfo& m) {
  Json j = {{"name", m.name},
            {"kind", member_kind_name(m.kind)},
            {"serial", m.serial},
            {"subject", m.subject_rfc2253},
            {"not_before", iso8601(m.not_before)},
            {"not_after", iso8601(m.not_after)},
            {"revoked", m.revoked}};
  if (m.revoked_at) j["revoked_at"] = iso8601(*m.revoked_at);
  return j;
}

Expected<MemberInfo> member_from_json(const fs::path& dir, const Json& j, std::size_t index) {
  const auto bad = [&](std::string_view what) {
    return fleet_error(ErrorCode::Parse, dir, fmt::format("fleet.json: members[{}]: {}", index, what));
  };
  if (!j.is_object()) return bad("is not an object");
  const auto text = [&](const char* key) -> std::optional<std::string> {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_string()) return std::nullopt;
    return it->get<std::string>();
  };
  MemberInfo m;
  const auto name = text("name");
  const auto kind = text("kind");
  const auto serial = text("serial");
  const auto subject = text("subject");
  const auto not_before = text("not_before");
  const auto not_after = text("not_after");
  if (!name || !kind || !serial || !subject || !not_before || !not_after) {
    return bad("needs the strings name, kind, serial, subject, not_before and not_after");
  }
  m.name = *name;
  if (*kind == "robot") {
    m.kind = MemberKind::Robot;
  } else if (*kind == "client") {
    m.kind = MemberKind::Client;
  } else {
    return bad(fmt::format("kind '{}' is neither \"robot\" nor \"client\"", *kind));
  }
  m.serial = *serial;
  m.subject_rfc2253 = *subject;
  const auto time_of = [&](const char* key, const std::string& value) -> Expected<Clock::time_point> {
    const auto t = parse_iso8601(value);
    if (!t) return bad(fmt::format("{} '{}' is not a UTC time like 2026-12-18T10:00:00Z", key, value));
    return *t;
  };
  auto nb = time_of("not_before", *not_before);
  if (!nb) return nb.error();
  auto na = time_of("not_after", *not_after);
  if (!na) return na.error();
  m.not_before = *nb;
  m.not_after = *na;
  const auto revoked = j.find("revoked");
  if (revoked == j.end() || !revoked->is_boolean()) return bad("needs the boolean revoked");
  m.revoked = revoked->get<bool>();
  if (const auto at = text("revoked_at")) {
    auto t = time_of("revoked_at", *at);
    if (!t) return t.error();
    m.revoked_at = *t;
  }
  return m;
}

Expected<Registry> load_registry(const fs::path& dir) {
  auto text = read_file(dir, "fleet.json");
  if (!text) return text.error();
  Registry reg;
  try {
    reg.doc = Json::parse(*text);
  } catch (const Json::parse_error& e) {
    return fleet_error(ErrorCode::Parse, dir, fmt::format("fleet.json is not JSON: {}", e.what()));
  }
  const Json& doc = reg.doc;
  if (!doc.is_object()) return fleet_error(ErrorCode::Parse, dir, "fleet.json is not a JSON object");
  const auto schema = doc.find("schema");
  if (schema == doc.end() || !schema->is_number_integer() || schema->get<int>() != kSchema) {
    return fleet_error(ErrorCode::Unsupported, dir, fmt::format("fleet.json: schema is not {}", kSchema));
  }
  const auto fleet = doc.find("fleet");
  const auto next = doc.find("next_serial");
  const auto members = doc.find("members");
  if (fleet == doc.end() || !fleet->is_string())
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: fleet is not a string");
  if (next == doc.end() || !next->is_number_unsigned()) {
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: next_serial is not a positive integer");
  }
  if (members == doc.end() || !members->is_array())
    return fleet_error(ErrorCode::Parse, dir, "fleet.json: members is not an array");
  reg.fleet = fleet->get<std::string>();
  reg.next_serial = next->get<std::uint64_t>();
  for (std::size_t i = 0; i < members->size(); ++i) {
    auto m = member_from_json(dir, (*members)[i], i);
    if (!m) return m.error();
    reg.members.push_back(std::move(*m));
  }
  return reg;
}

Expected<bool> save_registry(const fs::path& dir, const Json& doc) {
  return write_file(dir, "fleet.json", doc.dump(2) + "\n", 0644);
}

// Refuses a folder that already holds (part of) a fleet.
Expected<bool> check_no_fleet(const fs::path& dir) {
  for (const char* file : {"fleet.json", "ca.pem", "ca.key.pem"}) {
    std::error_code ec;
    if (fs::exists(dir / file, ec)) {
      return fleet_error(ErrorCode::Invalid, dir,
                         fmt::format("already holds a fleet ({} exists); refusing to overwrite it", file));
    }
  }
  return true;
}

// The absolute folder, created if missing (then added to `rollback`).
Expected<fs::path> make_folder(const fs::path& dir, Rollback& rollback) {
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot make the path absolute: " + ec.message());
  if (fs::exists(root, ec)) {
    if (!fs::is_directory(root, ec)) return fleet_error(ErrorCode::Invalid, dir, "exists and is not a folder");
    return root;
  }
  fs::create_directories(root, ec);
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot create the folder: " + ec.message());
  rollback.add(root);
  return root;
}

// A folder for a new fleet: created if missing, locked for the caller, holding no fleet yet.
struct NewFolder {
  fs::path root;
  Fd lock;
};
Expected<NewFolder> new_fleet_folder(const fs::path& dir, Rollback& rollback) {
  auto root = make_folder(dir, rollback);
  if (!root) return root.error();
  auto lock = lock_folder(*root, true);
  if (!lock) return lock.error();
  if (auto ok = check_no_fleet(*root); !ok) return ok.error();
  return NewFolder{std::move(*root), std::move(*lock)};
}

// A self-signed CA certificate (serial 1) and its key: a fleet's CA, or an outsider's own.
struct SelfSigned {
  PkeyPtr key;
  X509Ptr cert;
};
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

// A member's certificate, key and signed permissions.
struct MemberDocuments {
  MemberInfo info;
  std::string certificate, key, permissions, permissions_p7s;
};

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

// members/<name>/ written in a hidden temporary folder and renamed into place.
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

// Everything but members/<name>/ and fleet.json, for a new fleet whose CA is `ca`.
Expected<bool> write_fleet_files(const fs::path& dir, X509* ca, EVP_PKEY* ca_key, Clock::time_point now,
                                 Clock::time_point ca_not_after, Rollback& rollback) {
  auto key_text = key_pem(ca_key);
  if (!key_text) return key_text.error();
  auto cert_text = certificate_pem(ca);
  if (!cert_text) return cert_text.error();
  auto crl = make_crl(ca, ca_key, {}, 1, now, ca_not_after);
  if (!crl) return crl.error();
  auto governance = smime_sign(kGovernanceXml, ca, ca_key);
  if (!governance) return governance.error();
  using File = std::tuple<const char*, std::string_view, mode_t>;
  for (const auto& [file, bytes, mode] :
       {File{"ca.key.pem", *key_text, 0600}, File{"ca.pem", *cert_text, 0644}, File{"crl.pem", *crl, 0644},
        File{"governance.xml", kGovernanceXml, 0644}, File{"governance.p7s", *governance, 0644}}) {
    if (auto ok = write_file(dir, file, bytes, mode); !ok) return ok.error();
    rollback.add(dir / file);
  }
  std::error_code ec;
  if (fs::create_directory(dir / "members", ec)) rollback.add(dir / "members");
  if (ec) return fleet_error(ErrorCode::Io, dir, "cannot create members/: " + ec.message());
  return true;
}

Json new_registry(std::string_view fleet, Clock::time_point created, Clock::time_point ca_not_after,
                  std::uint64_t next_serial) {
  return Json{{"schema", kSchema},           {"fleet", std::string(fleet)},
              {"created", iso8601(created)}, {"ca_not_after", iso8601(ca_not_after)},
              {"next_serial", next_serial},  {"members", Json::array()}};
}

// next_serial, but never a serial the CA (1) or a listed member already has,
// should fleet.json have been edited by hand.
std::uint64_t next_serial(const Registry& reg) {
  std::uint64_t serial = std::max<std::uint64_t>(reg.next_serial, 2);
  for (const auto& m : reg.members) {
    std::uint64_t used = 0;
    const auto [end, error] = std::from_chars(m.serial.data(), m.serial.data() + m.serial.size(), used);
    if (error == std::errc() && end == m.serial.data() + m.serial.size() && used >= serial) serial = used + 1;
  }
  return serial;
}

const MemberInfo* find_member(const Registry& reg, std::string_view name) {
  for (const auto& m : reg.members) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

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
