// The fleet PKI (issue 11) against two oracles that are not our code:
// OpenSSL's verifier (X509_verify_cert with the CRL, PKCS7_verify as Fast DDS
// 2.9 calls it on governance and permissions) and the openssl command
// (`openssl verify -crl_check`, `openssl smime -verify`). Each test works in a
// fresh temporary folder.
#include "wpca/security/fleet_pki.hpp"

#include <gtest/gtest.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <initializer_list>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;
namespace sec = wpca::security;
using Clock = std::chrono::system_clock;

template <auto Free>
struct Deleter {
  template <typename T>
  void operator()(T* p) const noexcept {
    Free(p);
  }
};
using BioPtr = std::unique_ptr<BIO, Deleter<BIO_free_all>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509_free>>;
using CrlPtr = std::unique_ptr<X509_CRL, Deleter<X509_CRL_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7_free>>;
using BasicConstraintsPtr = std::unique_ptr<BASIC_CONSTRAINTS, Deleter<BASIC_CONSTRAINTS_free>>;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

X509Ptr load_cert(const fs::path& path) {
  BioPtr bio(BIO_new_file(path.c_str(), "r"));
  return X509Ptr(bio ? PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

CrlPtr load_crl(const fs::path& path) {
  BioPtr bio(BIO_new_file(path.c_str(), "r"));
  return CrlPtr(bio ? PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr) : nullptr);
}

// X509_verify_cert of `cert` against `ca` with `crl` (CRL check on, strict
// X.509 checks on): X509_V_OK or the verifier's error.
int verify(const fs::path& ca, const fs::path& crl, const fs::path& cert) {
  X509Ptr ca_cert = load_cert(ca);
  X509Ptr leaf = load_cert(cert);
  CrlPtr list = load_crl(crl);
  if (!ca_cert || !leaf || !list) return -1;
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca_cert.get());
  X509_STORE_add_crl(store.get(), list.get());
  X509_STORE_set_flags(store.get(), X509_V_FLAG_CRL_CHECK | X509_V_FLAG_X509_STRICT);
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), leaf.get(), nullptr);
  const int ok = X509_verify_cert(ctx.get());
  const int error = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  return ok == 1 ? X509_V_OK : (error == X509_V_OK ? -2 : error);
}

// What Fast DDS 2.9 does with governance and permissions files
// (Permissions.cpp, load_signed_file): the signed text, or nullopt.
std::optional<std::string> pkcs7_verified_text(const fs::path& ca, const fs::path& p7s) {
  X509Ptr ca_cert = load_cert(ca);
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca_cert.get());
  BioPtr in(BIO_new_file(p7s.c_str(), "r"));
  BIO* indata_raw = nullptr;
  Pkcs7Ptr p7(in ? SMIME_read_PKCS7(in.get(), &indata_raw) : nullptr);
  BioPtr indata(indata_raw);
  BioPtr out(BIO_new(BIO_s_mem()));
  const bool ok = p7 && PKCS7_verify(p7.get(), nullptr, store.get(), indata.get(), out.get(), PKCS7_TEXT) == 1;
  ERR_clear_error();
  if (!ok) return std::nullopt;
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(size));
}

struct CommandResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

CommandResult run(const std::string& command) {
  CommandResult r;
  std::unique_ptr<FILE, Deleter<pclose>> pipe(popen((command + " 2>&1").c_str(), "r"));
  if (!pipe) return r;
  std::array<char, 512> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0) r.output.append(buffer.data(), n);
  const int status = pclose(pipe.release());
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

CommandResult openssl_verify(const fs::path& dir, const fs::path& cert) {
  return run("/usr/bin/openssl verify -CAfile " + quoted(dir / "ca.pem") + " -crl_check -CRLfile " +
             quoted(dir / "crl.pem") + " " + quoted(cert));
}

// `openssl smime -verify -text`: exit status and the signed text (with the
// S/MIME canonical CRLF line ends turned back into LF).
CommandResult openssl_smime_verify(const fs::path& ca, const fs::path& p7s, const fs::path& out) {
  CommandResult r = run("/usr/bin/openssl smime -verify -text -in " + quoted(p7s) + " -CAfile " + quoted(ca) +
                        " -out " + quoted(out));
  r.output = read(out);
  std::erase(r.output, '\r');
  return r;
}

// The text between the first <tag> and </tag>.
std::string element(const std::string& xml, const std::string& tag) {
  const auto begin = xml.find("<" + tag + ">");
  const auto end = xml.find("</" + tag + ">");
  if (begin == std::string::npos || end == std::string::npos) return "<missing " + tag + ">";
  const auto from = begin + tag.size() + 2;
  return xml.substr(from, end - from);
}

std::vector<std::string> elements(const std::string& xml, const std::string& tag) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while ((at = xml.find("<" + tag + ">", at)) != std::string::npos) {
    const auto end = xml.find("</" + tag + ">", at);
    if (end == std::string::npos) break;
    out.push_back(xml.substr(at + tag.size() + 2, end - at - tag.size() - 2));
    at = end;
  }
  return out;
}

// OpenSSL's own RFC 2253 rendering of the certificate's subject.
std::string rfc2253_subject(X509* cert) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(bio.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long size = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<std::size_t>(size));
}

// "YYYY-MM-DDTHH:MM:SS" from an ASN1_TIME, by OpenSSL's conversion.
std::string xml_time(const ASN1_TIME* t) {
  std::tm tm{};
  ASN1_TIME_to_tm(t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

fs::perms permissions_of(const fs::path& p) { return fs::status(p).permissions() & fs::perms::mask; }
constexpr fs::perms kOwnerReadWrite = fs::perms::owner_read | fs::perms::owner_write;

// One bit of the byte at the first `marker` in `path` flipped (the file must hold it).
void flip_byte_at(const fs::path& path, const std::string& marker) {
  std::string bytes = read(path);
  const auto at = bytes.find(marker);
  ASSERT_NE(at, std::string::npos) << marker << " not in " << path;
  bytes[at] = static_cast<char>(bytes[at] ^ 0x01);
  write(path, bytes);
}

std::string joined(const std::vector<std::string>& problems) {
  std::string out;
  for (const auto& p : problems) out += "[" + p + "] ";
  return out;
}

// The problems of member `name` in `v` (a test failure when it is not listed).
std::vector<std::string> problems_of(const sec::FleetVerification& v, const std::string& name) {
  for (const auto& m : v.members)
    if (m.member.name == name) return m.problems;
  ADD_FAILURE() << "no member " << name << " in the verification";
  return {"<not listed>"};
}

// Whether one problem holds every one of `parts`.
bool has_problem(const std::vector<std::string>& problems, std::initializer_list<std::string> parts) {
  return std::any_of(problems.begin(), problems.end(), [&](const std::string& p) {
    return std::all_of(parts.begin(), parts.end(), [&](const std::string& part) { return p.find(part) != std::string::npos; });
  });
}

class FleetPki : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device random;
    root_ = fs::temp_directory_path() / ("wpca_pki_" + std::string(info->name()) + "_" + std::to_string(::getpid()) +
                                         "_" + std::to_string(random()));
    fs::create_directories(root_);
    dir_ = root_ / "fleet";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  sec::FleetInfo init(const std::string& name = "testfleet") {
    sec::InitOptions options;
    options.fleet_name = name;
    auto fleet = sec::init_fleet(dir_, options);
    EXPECT_TRUE(fleet.has_value()) << fleet.error().message;
    return fleet ? *fleet : sec::FleetInfo{};
  }
  sec::MemberInfo add(const std::string& name, sec::MemberKind kind = sec::MemberKind::Robot) {
    sec::IssueOptions options;
    options.kind = kind;
    auto member = sec::add_member(dir_, name, options);
    EXPECT_TRUE(member.has_value()) << member.error().message;
    return member ? *member : sec::MemberInfo{};
  }
  fs::path member(const std::string& name, const std::string& file) const { return dir_ / "members" / name / file; }

  // verify_members(dir_), which must run (its problems are in the result).
  sec::FleetVerification verified() {
    auto v = sec::verify_members(dir_);
    EXPECT_TRUE(v.has_value()) << v.error().message;
    return v ? *v : sec::FleetVerification{};
  }

  fs::path root_;
  fs::path dir_;
};

// --- init ---------------------------------------------------------------------

TEST_F(FleetPki, InitCreatesEveryFileWithThePrivateKeyOwnerOnly) {
  const auto fleet = init();
  EXPECT_EQ(fleet.fleet_name, "testfleet");
  EXPECT_TRUE(fleet.dir.is_absolute());
  for (const char* file : {"ca.pem", "ca.key.pem", "crl.pem", "governance.xml", "governance.p7s", "fleet.json"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / file)) << file;
  }
  EXPECT_TRUE(fs::is_directory(dir_ / "members"));
  EXPECT_EQ(permissions_of(dir_ / "ca.key.pem"), kOwnerReadWrite);

  // The CA: self-signed EC P-256, ECDSA-SHA256, CA:TRUE critical, keyCertSign and cRLSign.
  X509Ptr ca = load_cert(dir_ / "ca.pem");
  ASSERT_TRUE(ca);
  EXPECT_EQ(rfc2253_subject(ca.get()), "O=WPCA fleet testfleet,CN=testfleet CA");
  EXPECT_EQ(X509_NAME_cmp(X509_get_subject_name(ca.get()), X509_get_issuer_name(ca.get())), 0);
  EXPECT_EQ(X509_get_signature_nid(ca.get()), NID_ecdsa_with_SHA256);
  EXPECT_EQ(EVP_PKEY_get_base_id(X509_get0_pubkey(ca.get())), EVP_PKEY_EC);
  char curve[64] = {};
  EVP_PKEY_get_group_name(X509_get0_pubkey(ca.get()), curve, sizeof curve, nullptr);
  EXPECT_STREQ(curve, "prime256v1");
  int critical = -1;
  BasicConstraintsPtr bc(
      static_cast<BASIC_CONSTRAINTS*>(X509_get_ext_d2i(ca.get(), NID_basic_constraints, &critical, nullptr)));
  ASSERT_TRUE(bc);
  EXPECT_TRUE(bc->ca);
  EXPECT_EQ(critical, 1);
  EXPECT_TRUE(X509_get_key_usage(ca.get()) & KU_KEY_CERT_SIGN);
  EXPECT_TRUE(X509_get_key_usage(ca.get()) & KU_CRL_SIGN);
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", dir_ / "ca.pem"), X509_V_OK);

  // The CRL: signed by the CA, empty, next update when the CA ends.
  CrlPtr crl = load_crl(dir_ / "crl.pem");
  ASSERT_TRUE(crl);
  EXPECT_EQ(X509_CRL_verify(crl.get(), X509_get0_pubkey(ca.get())), 1);
  const STACK_OF(X509_REVOKED)* revoked = X509_CRL_get_REVOKED(crl.get());
  EXPECT_TRUE(revoked == nullptr || sk_X509_REVOKED_num(revoked) == 0);
  EXPECT_EQ(ASN1_TIME_compare(X509_CRL_get0_nextUpdate(crl.get()), X509_get0_notAfter(ca.get())), 0);

  // The governance asks for authenticated, access-controlled, encrypted discovery and data.
  const std::string governance = read(dir_ / "governance.xml");
  EXPECT_NE(governance.find("omg_shared_ca_governance.xsd"), std::string::npos);
  EXPECT_EQ(element(governance, "allow_unauthenticated_participants"), "false");
  EXPECT_EQ(element(governance, "enable_join_access_control"), "true");
  EXPECT_EQ(element(governance, "discovery_protection_kind"), "ENCRYPT");
  EXPECT_EQ(element(governance, "data_protection_kind"), "ENCRYPT");
  EXPECT_EQ(element(governance, "topic_expression"), "*");

  const std::string registry = read(dir_ / "fleet.json");
  EXPECT_NE(registry.find("\"schema\": 1"), std::string::npos) << registry;
  EXPECT_NE(registry.find("\"fleet\": \"testfleet\""), std::string::npos) << registry;
  EXPECT_NE(registry.find("\"ca_not_after\": \"" + sec::iso8601(fleet.ca_not_after) + "\""), std::string::npos)
      << registry;
  auto members = sec::list_members(dir_);
  ASSERT_TRUE(members.has_value()) << members.error().message;
  EXPECT_TRUE(members->empty());
}

TEST_F(FleetPki, InitTwiceOnOneFolderIsRefused) {
  init();
  const std::string ca_before = read(dir_ / "ca.pem");
  auto again = sec::init_fleet(dir_, sec::InitOptions{});
  ASSERT_FALSE(again.has_value());
  EXPECT_NE(again.error().message.find("already holds a fleet"), std::string::npos) << again.error().message;
  EXPECT_EQ(read(dir_ / "ca.pem"), ca_before);
}

TEST_F(FleetPki, Iso8601IsUtcWithSeconds) {
  EXPECT_EQ(sec::iso8601(Clock::from_time_t(1797588000)), "2026-12-18T10:00:00Z");
  EXPECT_STREQ(sec::member_kind_name(sec::MemberKind::Client), "client");
}

// --- add ----------------------------------------------------------------------

TEST_F(FleetPki, AddedMemberVerifiesAgainstTheCaWithTheCrl) {
  init();
  const auto robot = add("robot1");
  EXPECT_EQ(permissions_of(member("robot1", "key.pem")), kOwnerReadWrite);
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot1", "cert.pem")), X509_V_OK);
  const CommandResult cli = openssl_verify(dir_, member("robot1", "cert.pem"));
  EXPECT_EQ(cli.status, 0) << cli.output;
  EXPECT_NE(cli.output.find(": OK"), std::string::npos) << cli.output;

  X509Ptr cert = load_cert(member("robot1", "cert.pem"));
  ASSERT_TRUE(cert);
  EXPECT_EQ(robot.subject_rfc2253, rfc2253_subject(cert.get()));
  EXPECT_EQ(robot.subject_rfc2253, "O=WPCA fleet testfleet,CN=robot1");
  EXPECT_EQ(X509_get_key_usage(cert.get()), static_cast<std::uint32_t>(KU_DIGITAL_SIGNATURE));
  EXPECT_EQ(X509_check_ca(cert.get()), 0);
  EXPECT_EQ(X509_get_signature_nid(cert.get()), NID_ecdsa_with_SHA256);
}

TEST_F(FleetPki, PermissionsNameTheCertificateSubjectAndValidity) {
  init();
  add("robot1");
  X509Ptr cert = load_cert(member("robot1", "cert.pem"));
  ASSERT_TRUE(cert);
  const std::string xml = read(member("robot1", "permissions.xml"));
  EXPECT_EQ(element(xml, "subject_name"), rfc2253_subject(cert.get()));
  EXPECT_EQ(element(xml, "not_before"), xml_time(X509_get0_notBefore(cert.get())));
  EXPECT_EQ(element(xml, "not_after"), xml_time(X509_get0_notAfter(cert.get())));
  EXPECT_NE(xml.find("<grant name=\"robot1\">"), std::string::npos);
  EXPECT_NE(xml.find("<default>DENY</default>"), std::string::npos);
  EXPECT_NE(xml.find("omg_shared_ca_permissions.xsd"), std::string::npos);
}

TEST_F(FleetPki, SignedDocumentsVerifyAndCarryTheXml) {
  init();
  add("robot1");
  for (const auto& [p7s, xml] : {std::pair{dir_ / "governance.p7s", dir_ / "governance.xml"},
                                 std::pair{member("robot1", "permissions.p7s"), member("robot1", "permissions.xml")}}) {
    const CommandResult cli = openssl_smime_verify(dir_ / "ca.pem", p7s, root_ / "smime.out");
    EXPECT_EQ(cli.status, 0) << p7s;
    EXPECT_EQ(cli.output, read(xml)) << p7s;
    const auto text = pkcs7_verified_text(dir_ / "ca.pem", p7s);
    ASSERT_TRUE(text.has_value()) << p7s;
    std::string lf = *text;
    std::erase(lf, '\r');
    EXPECT_EQ(lf, read(xml)) << p7s;
  }
}

TEST_F(FleetPki, RobotsPublishInTheirPartitionClientsOnlyQueryRequests) {
  init();
  add("robot1");
  add("viewer", sec::MemberKind::Client);
  const std::string robot = read(member("robot1", "permissions.xml"));
  const std::string client = read(member("viewer", "permissions.xml"));

  const auto robot_publish = elements(robot, "publish");
  ASSERT_EQ(robot_publish.size(), 2U);
  EXPECT_NE(robot_publish[0].find("<partition>wpca/robot1</partition>"), std::string::npos);
  EXPECT_NE(robot_publish[0].find("<topic>*</topic>"), std::string::npos);
  EXPECT_EQ(robot_publish[1].find("<partitions>"), std::string::npos);  // the default partition
  EXPECT_NE(robot_publish[1].find("<topic>wpca/belief_proposals</topic>"), std::string::npos);
  // A store's query replies only in its own partition (issue 22 §3): no member answers as another robot's store.
  EXPECT_EQ(robot_publish[1].find("wpca/query_replies"), std::string::npos);

  const auto client_publish = elements(client, "publish");
  ASSERT_EQ(client_publish.size(), 1U);
  EXPECT_EQ(client_publish[0].find("<partition>"), std::string::npos);
  EXPECT_NE(client_publish[0].find("<topic>wpca/query_requests</topic>"), std::string::npos);
  EXPECT_EQ(client_publish[0].find("*"), std::string::npos);

  for (const auto* xml : {&robot, &client}) {
    const auto subscribe = elements(*xml, "subscribe");
    ASSERT_EQ(subscribe.size(), 2U);
    EXPECT_NE(subscribe[0].find("<partition>wpca/*</partition>"), std::string::npos);
    EXPECT_EQ(subscribe[1].find("<partitions>"), std::string::npos);
  }
  auto members = sec::list_members(dir_);
  ASSERT_TRUE(members.has_value());
  ASSERT_EQ(members->size(), 2U);
  EXPECT_EQ((*members)[0].kind, sec::MemberKind::Robot);
  EXPECT_EQ((*members)[1].kind, sec::MemberKind::Client);
}

TEST_F(FleetPki, SerialsAreUniqueAcrossMembers) {
  init();
  std::set<std::string> serials;
  for (const char* name : {"a", "b", "c", "d"}) serials.insert(add(name).serial);
  EXPECT_EQ(serials.size(), 4U);
  std::set<std::string> in_certs;
  for (const char* name : {"a", "b", "c", "d", "../ca"}) {
    const fs::path path = std::string(name) == "../ca" ? dir_ / "ca.pem" : member(name, "cert.pem");
    X509Ptr cert = load_cert(path);
    ASSERT_TRUE(cert);
    BIGNUM* bn = ASN1_INTEGER_to_BN(X509_get0_serialNumber(cert.get()), nullptr);
    char* text = BN_bn2dec(bn);
    in_certs.insert(text);
    OPENSSL_free(text);
    BN_free(bn);
  }
  EXPECT_EQ(in_certs.size(), 5U);  // the CA's serial is not reused either
}

TEST_F(FleetPki, SerialsStayUniqueWhenNextSerialWasEditedBack) {
  init();
  const auto a = add("a");
  const auto b = add("b");
  std::string registry = read(dir_ / "fleet.json");
  const std::string next = "\"next_serial\": " + std::to_string(std::stoi(b.serial) + 1);
  ASSERT_NE(registry.find(next), std::string::npos) << registry;
  registry.replace(registry.find(next), next.size(), "\"next_serial\": 1");
  write(dir_ / "fleet.json", registry);
  const auto c = add("c");
  EXPECT_NE(c.serial, a.serial);
  EXPECT_NE(c.serial, b.serial);
  EXPECT_NE(c.serial, "1");  // the CA's
}

TEST_F(FleetPki, MemberFilesAreAbsoluteAndExist) {
  init();
  add("robot1");
  auto files = sec::member_files(dir_, "robot1");
  ASSERT_TRUE(files.has_value()) << files.error().message;
  for (const auto& path : {files->identity_ca, files->certificate, files->private_key, files->crl,
                           files->permissions_ca, files->governance, files->permissions}) {
    EXPECT_TRUE(path.is_absolute()) << path;
    EXPECT_TRUE(fs::is_regular_file(path)) << path;
  }
  EXPECT_EQ(files->certificate.filename(), "cert.pem");
  EXPECT_EQ(files->governance.filename(), "governance.p7s");
  EXPECT_EQ(files->permissions.filename(), "permissions.p7s");
  auto unknown = sec::member_files(dir_, "nobody");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("nobody"), std::string::npos);
}

// --- revoke -------------------------------------------------------------------

TEST_F(FleetPki, RevokedMemberFailsTheCrlCheckOthersStillPass) {
  init();
  add("robot1");
  add("robot2");
  CrlPtr before = load_crl(dir_ / "crl.pem");
  ASSERT_TRUE(before);
  auto revoked = sec::revoke_member(dir_, "robot1");
  ASSERT_TRUE(revoked.has_value()) << revoked.error().message;
  EXPECT_TRUE(revoked->revoked);

  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot1", "cert.pem")), X509_V_ERR_CERT_REVOKED);
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot2", "cert.pem")), X509_V_OK);
  const CommandResult cli = openssl_verify(dir_, member("robot1", "cert.pem"));
  EXPECT_NE(cli.status, 0) << cli.output;
  EXPECT_NE(cli.output.find("revoked"), std::string::npos) << cli.output;
  EXPECT_EQ(openssl_verify(dir_, member("robot2", "cert.pem")).status, 0);

  // The CRL number went up; the revoked member's files stay and it is marked in the registry.
  CrlPtr after = load_crl(dir_ / "crl.pem");
  ASSERT_TRUE(after);
  using IntPtr = std::unique_ptr<ASN1_INTEGER, Deleter<ASN1_INTEGER_free>>;
  IntPtr n0(static_cast<ASN1_INTEGER*>(X509_CRL_get_ext_d2i(before.get(), NID_crl_number, nullptr, nullptr)));
  IntPtr n1(static_cast<ASN1_INTEGER*>(X509_CRL_get_ext_d2i(after.get(), NID_crl_number, nullptr, nullptr)));
  ASSERT_TRUE(n0 && n1);
  EXPECT_EQ(ASN1_INTEGER_get(n1.get()), ASN1_INTEGER_get(n0.get()) + 1);
  EXPECT_TRUE(fs::is_regular_file(member("robot1", "cert.pem")));
  auto members = sec::list_members(dir_);
  ASSERT_TRUE(members.has_value());
  ASSERT_EQ(members->size(), 2U);
  EXPECT_TRUE((*members)[0].revoked);
  EXPECT_TRUE((*members)[0].revoked_at.has_value());
  EXPECT_FALSE((*members)[1].revoked);
  EXPECT_TRUE(sec::member_files(dir_, "robot1").has_value());  // still handed out: tests show it is refused

  // A second revocation keeps both in the CRL.
  ASSERT_TRUE(sec::revoke_member(dir_, "robot2").has_value());
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot1", "cert.pem")), X509_V_ERR_CERT_REVOKED);
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot2", "cert.pem")), X509_V_ERR_CERT_REVOKED);
}

TEST_F(FleetPki, RevokingUnknownOrTwiceIsAnError) {
  init();
  add("robot1");
  auto unknown = sec::revoke_member(dir_, "ghost");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_EQ(unknown.error().code, wpca::ErrorCode::NotFound);
  EXPECT_NE(unknown.error().message.find("ghost"), std::string::npos);
  ASSERT_TRUE(sec::revoke_member(dir_, "robot1").has_value());
  const std::string crl = read(dir_ / "crl.pem");
  auto twice = sec::revoke_member(dir_, "robot1");
  ASSERT_FALSE(twice.has_value());
  EXPECT_NE(twice.error().message.find("already revoked"), std::string::npos) << twice.error().message;
  EXPECT_EQ(read(dir_ / "crl.pem"), crl);
}

// --- expired and outsiders ------------------------------------------------------

TEST_F(FleetPki, ExpiredCertificateFailsVerification) {
  init();
  sec::IssueOptions options;
  options.not_before = Clock::now() - std::chrono::hours(24 * 10);
  options.not_after = Clock::now() - std::chrono::hours(24);
  auto old = sec::add_member(dir_, "old", options);
  ASSERT_TRUE(old.has_value()) << old.error().message;
  EXPECT_EQ(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("old", "cert.pem")), X509_V_ERR_CERT_HAS_EXPIRED);
  const CommandResult cli = openssl_verify(dir_, member("old", "cert.pem"));
  EXPECT_NE(cli.status, 0);
  EXPECT_NE(cli.output.find("expired"), std::string::npos) << cli.output;
  EXPECT_EQ(element(read(member("old", "permissions.xml")), "not_after"), sec::iso8601(old->not_after).substr(0, 19));
}

TEST_F(FleetPki, OutsiderDoesNotVerifyAgainstTheFleetCa) {
  init("wpca");
  add("robot1");
  const fs::path out = root_ / "outsider";
  auto outsider = sec::make_outsider(out, "robot1");
  ASSERT_TRUE(outsider.has_value()) << outsider.error().message;
  auto files = sec::member_files(out, "robot1");
  ASSERT_TRUE(files.has_value()) << files.error().message;

  // It claims the same subject as the real robot1 ...
  X509Ptr fake = load_cert(files->certificate);
  X509Ptr real = load_cert(member("robot1", "cert.pem"));
  ASSERT_TRUE(fake && real);
  EXPECT_EQ(rfc2253_subject(fake.get()), rfc2253_subject(real.get()));
  // ... and is consistent on its own ...
  EXPECT_EQ(verify(files->identity_ca, files->crl, files->certificate), X509_V_OK);
  EXPECT_TRUE(pkcs7_verified_text(files->permissions_ca, files->permissions).has_value());
  EXPECT_TRUE(pkcs7_verified_text(files->permissions_ca, files->governance).has_value());
  // ... but the fleet trusts none of it.
  EXPECT_NE(verify(dir_ / "ca.pem", dir_ / "crl.pem", files->certificate), X509_V_OK);
  EXPECT_NE(openssl_verify(dir_, files->certificate).status, 0);
  EXPECT_FALSE(pkcs7_verified_text(dir_ / "ca.pem", files->permissions).has_value());
  EXPECT_FALSE(pkcs7_verified_text(dir_ / "ca.pem", files->governance).has_value());
}

// --- verify: the files on disk against fleet.json (issue 22 §5) -----------------

TEST_F(FleetPki, VerifyFreshFleetIsCleanEvenWithoutTheCaKey) {
  init();
  add("robot1");
  add("robot2");
  add("viewer", sec::MemberKind::Client);
  auto v = verified();
  EXPECT_TRUE(v.problems.empty()) << joined(v.problems);
  ASSERT_EQ(v.members.size(), 3U);
  EXPECT_EQ(v.members[0].member.name, "robot1");
  EXPECT_EQ(v.members[2].member.name, "viewer");
  for (const auto& m : v.members) EXPECT_TRUE(m.verified()) << m.member.name << ": " << joined(m.problems);
  EXPECT_TRUE(v.verified());

  // A robot's copy of the folder has no CA key: verification reads public files only.
  fs::remove(dir_ / "ca.key.pem");
  v = verified();
  EXPECT_TRUE(v.verified()) << joined(v.problems) << joined(problems_of(v, "robot1"));
}

TEST_F(FleetPki, VerifyCertificateFromAnotherFleetIsReportedForThatMemberOnly) {
  init();
  add("robot1");
  add("robot2");
  // A second fleet with the same name: its robot1 has the same subject and serial, another CA.
  sec::InitOptions options;
  options.fleet_name = "testfleet";
  const fs::path other = root_ / "other";
  ASSERT_TRUE(sec::init_fleet(other, options).has_value());
  ASSERT_TRUE(sec::add_member(other, "robot1", sec::IssueOptions{}).has_value());
  fs::copy_file(other / "members" / "robot1" / "cert.pem", member("robot1", "cert.pem"), fs::copy_options::overwrite_existing);
  // The oracle agrees that the fleet's CA did not sign it.
  ASSERT_NE(verify(dir_ / "ca.pem", dir_ / "crl.pem", member("robot1", "cert.pem")), X509_V_OK);

  const auto v = verified();
  const auto robot1 = problems_of(v, "robot1");
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/cert.pem", "is not signed by the fleet CA in ca.pem"})) << joined(robot1);
  // Its key is robot1's real key, not the key of the foreign certificate.
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/key.pem", "is not the private key of members/robot1/cert.pem"}))
      << joined(robot1);
  EXPECT_EQ(robot1.size(), 2U) << joined(robot1);
  EXPECT_TRUE(problems_of(v, "robot2").empty()) << joined(problems_of(v, "robot2"));
  EXPECT_TRUE(v.problems.empty()) << joined(v.problems);
  EXPECT_FALSE(v.verified());
}

TEST_F(FleetPki, VerifyKeyReplacedByAnotherMembersKeyIsReportedForThatMemberOnly) {
  init();
  add("robot1");
  add("robot2");
  fs::copy_file(member("robot2", "key.pem"), member("robot1", "key.pem"), fs::copy_options::overwrite_existing);
  const auto v = verified();
  const auto robot1 = problems_of(v, "robot1");
  ASSERT_EQ(robot1.size(), 1U) << joined(robot1);
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/key.pem", "is not the private key of members/robot1/cert.pem"}))
      << joined(robot1);
  EXPECT_TRUE(problems_of(v, "robot2").empty()) << joined(problems_of(v, "robot2"));
  EXPECT_TRUE(v.problems.empty()) << joined(v.problems);
}

TEST_F(FleetPki, VerifyPermissionsWithAByteFlippedIsReportedForThatMemberOnly) {
  init();
  add("robot1");
  add("robot2");
  flip_byte_at(member("robot1", "permissions.p7s"), "DENY");  // in the signed text: <default>EENY</default>
  ASSERT_FALSE(pkcs7_verified_text(dir_ / "ca.pem", member("robot1", "permissions.p7s")).has_value());  // the oracle agrees
  const auto v = verified();
  const auto robot1 = problems_of(v, "robot1");
  ASSERT_EQ(robot1.size(), 1U) << joined(robot1);
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/permissions.p7s", "does not verify as signed by the fleet CA"}))
      << joined(robot1);
  EXPECT_TRUE(problems_of(v, "robot2").empty()) << joined(problems_of(v, "robot2"));
  EXPECT_TRUE(v.problems.empty()) << joined(v.problems);
}

TEST_F(FleetPki, VerifyPermissionsSignedForAnotherSubjectAreReported) {
  init();
  add("robot1");
  add("robot2");
  // Signed by the CA, so PKCS7_verify accepts it, but it grants robot2's subject.
  fs::copy_file(member("robot2", "permissions.p7s"), member("robot1", "permissions.p7s"), fs::copy_options::overwrite_existing);
  const auto v = verified();
  const auto robot1 = problems_of(v, "robot1");
  ASSERT_EQ(robot1.size(), 1U) << joined(robot1);
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/permissions.p7s", "O=WPCA fleet testfleet,CN=robot2",
                                   "O=WPCA fleet testfleet,CN=robot1", "members/robot1/cert.pem"}))
      << joined(robot1);
  EXPECT_TRUE(problems_of(v, "robot2").empty()) << joined(problems_of(v, "robot2"));
}

TEST_F(FleetPki, VerifyRevokedMemberIsAProblemForThatMemberOnly) {
  init();
  const auto robot1 = add("robot1");
  add("robot2");
  ASSERT_TRUE(sec::revoke_member(dir_, "robot1").has_value());
  const auto v = verified();
  const auto problems = problems_of(v, "robot1");
  ASSERT_EQ(problems.size(), 1U) << joined(problems);
  EXPECT_TRUE(has_problem(problems, {"members/robot1/cert.pem", "is revoked", "crl.pem", robot1.serial})) << joined(problems);
  EXPECT_TRUE(problems_of(v, "robot2").empty()) << joined(problems_of(v, "robot2"));
  EXPECT_TRUE(v.problems.empty()) << joined(v.problems);  // the re-signed CRL is the CA's
  EXPECT_FALSE(v.verified());
}

TEST_F(FleetPki, VerifyTamperedGovernanceIsAFleetProblemNoMembers) {
  init();
  add("robot1");
  add("robot2");
  flip_byte_at(dir_ / "governance.p7s", "ENCRYPT");
  ASSERT_FALSE(pkcs7_verified_text(dir_ / "ca.pem", dir_ / "governance.p7s").has_value());  // the oracle agrees
  const auto v = verified();
  ASSERT_EQ(v.problems.size(), 1U) << joined(v.problems);
  EXPECT_TRUE(has_problem(v.problems, {"governance.p7s", "does not verify as signed by the fleet CA"})) << joined(v.problems);
  for (const auto& m : v.members) EXPECT_TRUE(m.verified()) << m.member.name << ": " << joined(m.problems);
  EXPECT_FALSE(v.verified());
}

TEST_F(FleetPki, VerifyCrlOfAnotherCaIsAFleetProblemAndLeavesRevocationUnchecked) {
  init();
  add("robot1");
  const fs::path other = root_ / "other";
  ASSERT_TRUE(sec::init_fleet(other, sec::InitOptions{}).has_value());
  fs::copy_file(other / "crl.pem", dir_ / "crl.pem", fs::copy_options::overwrite_existing);
  const auto v = verified();
  EXPECT_TRUE(has_problem(v.problems, {"crl.pem is not signed by ca.pem"})) << joined(v.problems);
  const auto robot1 = problems_of(v, "robot1");
  ASSERT_EQ(robot1.size(), 1U) << joined(robot1);
  EXPECT_TRUE(has_problem(robot1, {"members/robot1/cert.pem", "revocation not checked", "crl.pem"})) << joined(robot1);
}

TEST_F(FleetPki, VerifyExpiredCertificateAndMissingKeyAreNamed) {
  init();
  sec::IssueOptions options;
  options.not_before = Clock::now() - std::chrono::hours(24 * 10);
  options.not_after = Clock::now() - std::chrono::hours(24);
  auto old = sec::add_member(dir_, "old", options);
  ASSERT_TRUE(old.has_value()) << old.error().message;
  add("robot1");
  fs::remove(member("robot1", "key.pem"));
  const auto v = verified();
  const auto expired = problems_of(v, "old");
  ASSERT_EQ(expired.size(), 1U) << joined(expired);
  EXPECT_TRUE(has_problem(expired, {"members/old/cert.pem", "expired on " + sec::iso8601(old->not_after)})) << joined(expired);
  const auto robot1 = problems_of(v, "robot1");
  ASSERT_EQ(robot1.size(), 1U) << joined(robot1);
  EXPECT_EQ(robot1[0], "members/robot1/key.pem is missing");
}

TEST_F(FleetPki, VerifyWithoutARegistryIsAnError) {
  fs::create_directories(dir_);
  auto v = sec::verify_members(dir_);
  ASSERT_FALSE(v.has_value());
  EXPECT_NE(v.error().message.find("fleet.json is missing"), std::string::npos) << v.error().message;
}

// --- errors ---------------------------------------------------------------------

TEST_F(FleetPki, BadMemberNamesAreRefusedWithTheReason) {
  init();
  const std::string fleet_json = read(dir_ / "fleet.json");
  for (const auto& [name, reason] :
       {std::pair{std::string(), "empty"}, std::pair{std::string(64, 'a'), "64 characters"},
        std::pair{std::string("a/b"), "'/'"}, std::pair{std::string("robot 1"), "' '"},
        std::pair{std::string("r*"), "'*'"}, std::pair{std::string(".."), "'.'"},
        std::pair{std::string("ünï"), "byte 0x"}}) {
    auto added = sec::add_member(dir_, name, sec::IssueOptions{});
    ASSERT_FALSE(added.has_value()) << name;
    EXPECT_EQ(added.error().code, wpca::ErrorCode::Invalid);
    EXPECT_NE(added.error().message.find(reason), std::string::npos) << added.error().message;
  }
  EXPECT_TRUE(sec::add_member(dir_, std::string(63, 'a'), sec::IssueOptions{}).has_value());
  EXPECT_TRUE(sec::add_member(dir_, "Robot_2-b.lab", sec::IssueOptions{}).has_value());
  EXPECT_NE(read(dir_ / "fleet.json"), fleet_json);
}

TEST_F(FleetPki, DuplicateNamesAreRefusedRevokedOrNot) {
  init();
  add("robot1");
  auto again = sec::add_member(dir_, "robot1", sec::IssueOptions{});
  ASSERT_FALSE(again.has_value());
  EXPECT_NE(again.error().message.find("already a member"), std::string::npos) << again.error().message;
  ASSERT_TRUE(sec::revoke_member(dir_, "robot1").has_value());
  auto reuse = sec::add_member(dir_, "robot1", sec::IssueOptions{});
  ASSERT_FALSE(reuse.has_value());
  EXPECT_NE(reuse.error().message.find("revoked"), std::string::npos) << reuse.error().message;
}

TEST_F(FleetPki, MissingFleetFolderNamesIt) {
  const fs::path nowhere = root_ / "no_such_fleet";
  auto added = sec::add_member(nowhere, "robot1", sec::IssueOptions{});
  ASSERT_FALSE(added.has_value());
  EXPECT_NE(added.error().message.find(nowhere.string()), std::string::npos) << added.error().message;
  EXPECT_NE(added.error().message.find("does not exist"), std::string::npos) << added.error().message;
  EXPECT_FALSE(sec::list_members(nowhere).has_value());
  EXPECT_FALSE(sec::revoke_member(nowhere, "robot1").has_value());
  EXPECT_FALSE(sec::member_files(nowhere, "robot1").has_value());
  EXPECT_FALSE(fs::exists(nowhere));

  // A folder that is not a fleet: the missing file is named.
  fs::create_directories(nowhere);
  auto listed = sec::list_members(nowhere);
  ASSERT_FALSE(listed.has_value());
  EXPECT_NE(listed.error().message.find("fleet.json is missing"), std::string::npos) << listed.error().message;
}

TEST_F(FleetPki, CorruptedFilesAreNamedAndAFailedAddChangesNothing) {
  init();
  add("robot1");
  const std::string fleet_json = read(dir_ / "fleet.json");
  const std::string crl = read(dir_ / "crl.pem");
  const std::string ca = read(dir_ / "ca.pem");

  write(dir_ / "ca.pem", "\x13\x37 garbage \xff\xfe not a certificate\n");
  auto added = sec::add_member(dir_, "robot2", sec::IssueOptions{});
  ASSERT_FALSE(added.has_value());
  EXPECT_NE(added.error().message.find("ca.pem"), std::string::npos) << added.error().message;
  EXPECT_EQ(read(dir_ / "fleet.json"), fleet_json);
  EXPECT_EQ(read(dir_ / "crl.pem"), crl);
  EXPECT_FALSE(fs::exists(dir_ / "members" / "robot2"));
  auto revoked = sec::revoke_member(dir_, "robot1");
  ASSERT_FALSE(revoked.has_value());
  EXPECT_NE(revoked.error().message.find("ca.pem"), std::string::npos) << revoked.error().message;
  EXPECT_EQ(read(dir_ / "crl.pem"), crl);
  write(dir_ / "ca.pem", ca);

  fs::remove(dir_ / "ca.key.pem");
  added = sec::add_member(dir_, "robot2", sec::IssueOptions{});
  ASSERT_FALSE(added.has_value());
  EXPECT_NE(added.error().message.find("ca.key.pem is missing"), std::string::npos) << added.error().message;
  EXPECT_EQ(read(dir_ / "fleet.json"), fleet_json);

  write(dir_ / "fleet.json", "{\"schema\": 1, \"fleet\": ");
  auto listed = sec::list_members(dir_);
  ASSERT_FALSE(listed.has_value());
  EXPECT_NE(listed.error().message.find("fleet.json"), std::string::npos) << listed.error().message;
}

TEST_F(FleetPki, CertificatesMayNotOutliveTheCa) {
  sec::InitOptions options;
  options.ca_days = 30;
  ASSERT_TRUE(sec::init_fleet(dir_, options).has_value());
  const std::string fleet_json = read(dir_ / "fleet.json");
  sec::IssueOptions issue;
  issue.days = 31;
  auto added = sec::add_member(dir_, "robot1", issue);
  ASSERT_FALSE(added.has_value());
  EXPECT_NE(added.error().message.find("ca.pem"), std::string::npos) << added.error().message;
  issue.days = 0;
  EXPECT_FALSE(sec::add_member(dir_, "robot1", issue).has_value());
  EXPECT_EQ(read(dir_ / "fleet.json"), fleet_json);
  issue.days = 30;
  EXPECT_TRUE(sec::add_member(dir_, "robot1", issue).has_value());
}

}  // namespace
