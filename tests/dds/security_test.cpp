// DDS Security (issue 11): only members of the fleet get in. A fleet made by
// security/fleet_pki.hpp; two members talk, and an outsider — no certificate,
// a self-signed one, an expired one, a revoked one — discovers no member and
// reads nothing; a member writing in another robot's partition is refused by
// access control. What members exchange is encrypted on the wire: a capture
// of loopback (an AF_PACKET socket, so root, as run/fleet_wire) holds only
// protected submessages and none of the plaintext, which it does find
// without security. Each test has its own domain id (rule 6), 170..179.
// Refused participants (issue 22 §5): a query client that DDS Security keeps
// from a belief store is told why, not only that nobody answered (195..198).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "wpca/beliefs/persistence.hpp"
#include "wpca/beliefs/store.hpp"
#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/query_client.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace fs = std::filesystem;
using wpca::dds::Participant;

// Every UDP datagram to the ports of one DDS domain that crosses the loopback
// interface while it runs (an AF_PACKET socket: root, as tests/run/fleet_wire.sh
// needs for tcpdump). Participants of one host reach each other over loopback
// once shared memory and intraprocess delivery are off.
class LoopbackCapture {
 public:
  struct Datagram {
    std::uint16_t port = 0;  // the destination port
    std::string payload;     // the UDP payload: an RTPS message
  };

  explicit LoopbackCapture(int domain) : first_port_(7400 + 250 * domain) {  // Fast DDS's default port mapping: PB 7400, DG 250
    fd_ = ::socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd_ < 0) {
      error_ = std::string("socket(AF_PACKET): ") + std::strerror(errno) + " (the capture needs root / CAP_NET_RAW)";
      return;
    }
    sockaddr_ll at{};
    at.sll_family = AF_PACKET;
    at.sll_protocol = htons(ETH_P_IP);
    at.sll_ifindex = static_cast<int>(::if_nametoindex("lo"));
    const int buffer = 64 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer);
    const timeval tick{0, 50'000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tick, sizeof tick);
    if (at.sll_ifindex == 0 || ::bind(fd_, reinterpret_cast<const sockaddr*>(&at), sizeof at) != 0) {
      error_ = std::string("bind to lo: ") + std::strerror(errno);
      return;
    }
    thread_ = std::thread([this] { run(); });
  }
  ~LoopbackCapture() {
    stop();
    if (fd_ >= 0) ::close(fd_);
  }
  LoopbackCapture(const LoopbackCapture&) = delete;
  LoopbackCapture& operator=(const LoopbackCapture&) = delete;

  [[nodiscard]] const std::string& error() const { return error_; }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] std::vector<Datagram> datagrams() const {
    std::scoped_lock lock(mutex_);
    return datagrams_;
  }
  // Fast DDS's user-data ports of the domain: its multicast port (d2 = 1) and
  // the participants' unicast ones (d3 = 11, 2 apart); the rest is metatraffic
  // (discovery, the authentication handshake).
  [[nodiscard]] bool user_port(std::uint16_t port) const {
    const int offset = port - first_port_;
    return offset == 1 || (offset >= 11 && offset % 2 == 1);
  }

 private:
  void run() {
    std::vector<unsigned char> packet(1 << 17);
    while (!stop_) {
      sockaddr_ll from{};
      socklen_t from_size = sizeof from;
      const ssize_t n = ::recvfrom(fd_, packet.data(), packet.size(), 0, reinterpret_cast<sockaddr*>(&from), &from_size);
      if (n <= 0) continue;
      if (from.sll_pkttype == PACKET_OUTGOING) continue;  // loopback shows each packet leaving and arriving: keep one
      // IPv4, unfragmented, UDP.
      const auto size = static_cast<std::size_t>(n);
      if (size < 20 || (packet[0] >> 4) != 4 || packet[9] != 17) continue;
      const std::size_t ip_header = (packet[0] & 0x0fu) * 4u;
      if (size < ip_header + 8) continue;
      const std::uint16_t port = static_cast<std::uint16_t>(packet[ip_header + 2] << 8 | packet[ip_header + 3]);
      if (port < first_port_ || port >= first_port_ + 250) continue;
      Datagram d;
      d.port = port;
      d.payload.assign(reinterpret_cast<const char*>(packet.data() + ip_header + 8), size - ip_header - 8);
      std::scoped_lock lock(mutex_);
      datagrams_.push_back(std::move(d));
    }
  }

  int first_port_;
  int fd_ = -1;
  std::string error_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;
  std::vector<Datagram> datagrams_;
};

// The RTPS submessages of one message by kind (DDS-RTPS 2.3 §9.4.5.1: DATA
// 0x15, DATA_FRAG 0x16; DDS Security 1.1 §7.3.7: SEC_BODY 0x30, SEC_PREFIX
// 0x31, SEC_POSTFIX 0x32, SRTPS_PREFIX 0x33, SRTPS_POSTFIX 0x34).
constexpr unsigned kData = 0x15, kDataFrag = 0x16, kSecBody = 0x30, kSecPrefix = 0x31, kSecPostfix = 0x32;
void count_submessages(const std::string& message, std::map<unsigned, int>& counts) {
  if (message.size() < 20 || message.compare(0, 4, "RTPS") != 0) return;
  std::size_t at = 20;  // "RTPS", version, vendor, GUID prefix
  while (at + 4 <= message.size()) {
    const auto id = static_cast<unsigned char>(message[at]);
    const bool little = static_cast<unsigned char>(message[at + 1]) & 1u;
    const auto lo = static_cast<unsigned char>(message[at + 2]), hi = static_cast<unsigned char>(message[at + 3]);
    const std::size_t length = little ? (lo | hi << 8) : (lo << 8 | hi);
    ++counts[id];
    if (length == 0) break;  // the last submessage runs to the end
    at += 4 + length;
  }
}

// The text between <tag> and </tag> of every occurrence in an XML document.
std::vector<std::string> xml_values(const std::string& xml, const std::string& tag) {
  std::vector<std::string> out;
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  for (std::size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = xml.find(close, begin);
    if (end == std::string::npos) break;
    out.push_back(xml.substr(begin, end - begin));
  }
  return out;
}

// The files of `member` in `dir`, as `wpca --security DIR` resolves them.
wpca::dds::Security fleet_security(const fs::path& dir, std::string member = {}) {
  wpca::dds::Security s;
  s.fleet_dir = dir.string();
  s.member = std::move(member);
  s.files = [dir](const std::string& name) -> wpca::Expected<wpca::dds::SecurityFiles> {
    auto f = wpca::security::member_files(dir, name);
    if (!f) return f.error();
    return wpca::dds::SecurityFiles{f->identity_ca.string(), f->certificate.string(), f->private_key.string(), f->crl.string(),
                                    f->permissions_ca.string(), f->governance.string(), f->permissions.string()};
  };
  return s;
}

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("wpca_dds_security_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    ASSERT_TRUE(wpca::security::init_fleet(dir_, {"testfleet"}));
    for (const char* name : {"alpha", "bravo"}) ASSERT_TRUE(wpca::security::add_member(dir_, name, {}));
  }
  void TearDown() override {
    wpca::dds::set_security(std::nullopt);
    fs::remove_all(dir_);
  }

  // A participant of robot `robot` authenticated as `member` of `dir` (nullopt: no security).
  static std::unique_ptr<Participant> make(int domain, const std::string& robot, std::optional<wpca::dds::Security> security) {
    wpca::dds::set_security(std::move(security));
    auto p = Participant::create(domain, "test-" + robot, {robot});
    wpca::dds::set_security(std::nullopt);
    EXPECT_TRUE(p) << (p ? "" : p.error().message);
    return p ? std::move(*p) : nullptr;
  }

  static wpca::msg::RobotStatus status(const std::string& robot, std::uint64_t heartbeat,
                                       const std::string& program = "examples/fleet/plans/find_and_map.wp") {
    wpca::msg::RobotStatus s;
    s.robot(robot);
    s.heartbeat(heartbeat);
    s.program(program);
    return s;
  }

  // Samples `reader` takes in `duration` while `writer` publishes once every 100 ms.
  static int exchange(fdds::DataWriter* writer, const std::string& robot, fdds::DataReader* reader, std::chrono::milliseconds duration,
                      const std::string& program = "examples/fleet/plans/find_and_map.wp") {
    int received = 0;
    const auto end = std::chrono::steady_clock::now() + duration;
    std::uint64_t beat = 0;
    while (std::chrono::steady_clock::now() < end) {
      auto s = status(robot, ++beat, program);
      EXPECT_TRUE(writer->write(&s));
      std::this_thread::sleep_for(100ms);
      wpca::msg::RobotStatus in;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) ++received;
    }
    return received;
  }

  // alpha writes its status; `outsider` reads the fleet for 4 s and must get nothing, and alpha must not
  // discover it (a participant counts once its handshake succeeded).
  void expect_shut_out(int domain, std::unique_ptr<Participant> outsider) {
    ASSERT_TRUE(outsider);
    auto alpha = make(domain, "alpha", fleet_security(dir_));
    ASSERT_TRUE(alpha);
    auto w = alpha->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(w) << w.error().message;
    auto r = outsider->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(exchange(*w, "alpha", *r, 4s), 0) << "the outsider read alpha's status";
    fdds::SubscriptionMatchedStatus matched;
    (*r)->get_subscription_matched_status(matched);
    EXPECT_EQ(matched.total_count, 0) << "the outsider's reader matched a member's writer";
    EXPECT_EQ(alpha->discovered_participants(), 0u) << "alpha took the outsider in";
  }

  fs::path dir_;
};

// The protection a participant's DDS Security plugins were created with: the
// builtin plugins, and the governance document its access control loaded
// (from the participant's own QoS) encrypting discovery, liveliness, every
// topic's submessages (metadata) and payloads (data) in `domain`, and
// admitting no unauthenticated participant.
void expect_encrypting(const fdds::DomainParticipantQos& qos, int domain, const std::string& who) {
  std::map<std::string, std::string> properties;
  for (const auto& p : qos.properties().properties()) properties[p.name()] = p.value();
  EXPECT_EQ(properties["dds.sec.auth.plugin"], "builtin.PKI-DH") << who;
  EXPECT_EQ(properties["dds.sec.access.plugin"], "builtin.Access-Permissions") << who;
  EXPECT_EQ(properties["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC") << who;
  const std::string uri = properties["dds.sec.access.builtin.Access-Permissions.governance"];
  ASSERT_EQ(uri.rfind("file:", 0), 0u) << who << ": governance '" << uri << "'";
  std::string path = uri.substr(5);
  while (path.rfind("//", 0) == 0) path.erase(0, 1);
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << who << ": cannot read the governance " << path;
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  using V = std::vector<std::string>;
  // One domain rule, for a range holding `domain`, with one topic rule for every topic.
  ASSERT_EQ(xml_values(xml, "domain_rule").size(), 1u) << who << ": " << xml;
  const V min = xml_values(xml, "min"), max = xml_values(xml, "max");
  ASSERT_EQ(min.size(), 1u);
  ASSERT_EQ(max.size(), 1u);
  EXPECT_LE(std::stoi(min[0]), domain);
  EXPECT_GE(std::stoi(max[0]), domain);
  EXPECT_EQ(xml_values(xml, "allow_unauthenticated_participants"), V{"false"}) << who;
  EXPECT_EQ(xml_values(xml, "enable_join_access_control"), V{"true"}) << who;
  EXPECT_EQ(xml_values(xml, "discovery_protection_kind"), V{"ENCRYPT"}) << who;
  EXPECT_EQ(xml_values(xml, "liveliness_protection_kind"), V{"ENCRYPT"}) << who;
  EXPECT_EQ(xml_values(xml, "topic_expression"), V{"*"}) << who;
  EXPECT_EQ(xml_values(xml, "metadata_protection_kind"), V{"ENCRYPT"}) << who;
  EXPECT_EQ(xml_values(xml, "data_protection_kind"), V{"ENCRYPT"}) << who;
}

// What a capture saw of one exchange: the submessages sent to user-data
// ports by kind, and whether any datagram of the domain held `plaintext`.
struct Wire {
  std::map<unsigned, int> user_submessages;
  std::size_t datagrams = 0;
  bool plaintext_seen = false;
};
Wire wire_of(const LoopbackCapture& capture, const std::string& plaintext, const std::string& what) {
  Wire w;
  for (const auto& d : capture.datagrams()) {
    ++w.datagrams;
    if (d.payload.find(plaintext) != std::string::npos) w.plaintext_seen = true;
    if (capture.user_port(d.port)) count_submessages(d.payload, w.user_submessages);
  }
  std::cout << what << ": " << w.datagrams << " datagrams; to user-data ports DATA " << w.user_submessages[kData] << ", DATA_FRAG "
            << w.user_submessages[kDataFrag] << ", SEC_PREFIX " << w.user_submessages[kSecPrefix] << ", SEC_BODY " << w.user_submessages[kSecBody]
            << ", SEC_POSTFIX " << w.user_submessages[kSecPostfix] << "; the program in plaintext: " << (w.plaintext_seen ? "yes" : "no") << "\n";
  return w;
}

TEST_F(DdsSecurity, MembersDiscoverEachOtherAndExchangeEncrypted) {
  constexpr int kDomain = 170;
  // Every sample over UDP (no shared memory, no intraprocess shortcut), so
  // that it crosses the loopback interface the capture listens on.
  namespace xml = eprosima::fastrtps::xmlparser;
  const bool shared_memory = wpca::dds::shared_memory();
  const auto library = xml::XMLProfileManager::library_settings();
  struct Restore {
    bool shared_memory;
    eprosima::fastrtps::LibrarySettingsAttributes library;
    ~Restore() {
      wpca::dds::set_shared_memory(shared_memory);
      xml::XMLProfileManager::library_settings(library);
    }
  } restore{shared_memory, library};
  wpca::dds::set_shared_memory(false);
  auto no_intraprocess = library;
  no_intraprocess.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  xml::XMLProfileManager::library_settings(no_intraprocess);
  // Written in each status (its program), by nobody else on this host.
  const std::string plaintext = "plaintext-" + std::to_string(::getpid()) + "-" + std::to_string(std::random_device{}());

  Wire secure;
  {
    LoopbackCapture capture(kDomain);
    ASSERT_TRUE(capture.error().empty()) << capture.error();
    auto alpha = make(kDomain, "alpha", fleet_security(dir_));
    auto bravo = make(kDomain, "bravo", fleet_security(dir_));
    ASSERT_TRUE(alpha && bravo);
    EXPECT_EQ(alpha->member(), "alpha");
    EXPECT_EQ(bravo->member(), "bravo");
    expect_encrypting(alpha->get()->get_qos(), kDomain, "alpha");
    expect_encrypting(bravo->get()->get_qos(), kDomain, "bravo");
    auto w = alpha->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    auto r = bravo->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(w && r);
    ASSERT_TRUE(wpca::dds::wait_matched(*r, 1, 10s)) << "members did not match within 10 s";
    EXPECT_GT(exchange(*w, "alpha", *r, 1500ms, plaintext), 5);
    EXPECT_EQ(bravo->discovered_participants(), 1u);
    capture.stop();
    secure = wire_of(capture, plaintext, "with DDS Security");
  }
  // On the wire the samples are encrypted submessages (SEC_PREFIX, SEC_BODY,
  // SEC_POSTFIX), never a DATA whose payload could be read, and the program
  // written in every status is nowhere in the capture.
  EXPECT_FALSE(secure.plaintext_seen) << "the status's program is readable on the wire";
  EXPECT_GT(secure.user_submessages[kSecBody], 5) << secure.datagrams << " datagrams captured";
  EXPECT_EQ(secure.user_submessages[kSecPrefix], secure.user_submessages[kSecBody]);
  EXPECT_EQ(secure.user_submessages[kSecPostfix], secure.user_submessages[kSecBody]);
  EXPECT_EQ(secure.user_submessages[kData], 0) << "plain DATA submessages on the user-data ports";
  EXPECT_EQ(secure.user_submessages[kDataFrag], 0) << "plain DATA_FRAG submessages on the user-data ports";

  // The control: the same exchange without DDS Security is plain DATA that
  // holds the program, so the capture and the search find what is there.
  Wire plain;
  {
    LoopbackCapture capture(kDomain);
    ASSERT_TRUE(capture.error().empty()) << capture.error();
    auto alpha = make(kDomain, "alpha", std::nullopt);
    auto bravo = make(kDomain, "bravo", std::nullopt);
    ASSERT_TRUE(alpha && bravo);
    auto w = alpha->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    auto r = bravo->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(w && r);
    ASSERT_TRUE(wpca::dds::wait_matched(*r, 1, 10s));
    EXPECT_GT(exchange(*w, "alpha", *r, 1500ms, plaintext), 5);
    capture.stop();
    plain = wire_of(capture, plaintext, "without");
  }
  EXPECT_TRUE(plain.plaintext_seen) << "without security the capture did not find the program: it missed the exchange";
  EXPECT_GT(plain.user_submessages[kData], 5);
  EXPECT_EQ(plain.user_submessages[kSecBody], 0);
}

TEST_F(DdsSecurity, ParticipantWithoutSecurityGetsNothing) {
  expect_shut_out(171, make(171, "mallory", std::nullopt));
}

TEST_F(DdsSecurity, SelfSignedCertificateGetsNothing) {
  const fs::path outsider = dir_ / "outsider";
  ASSERT_TRUE(wpca::security::make_outsider(outsider, "mallory"));
  expect_shut_out(172, make(172, "mallory", fleet_security(outsider)));
}

TEST_F(DdsSecurity, ExpiredCertificateIsRefused) {
  wpca::security::IssueOptions old;
  old.not_before = std::chrono::system_clock::now() - std::chrono::hours(24 * 30);
  old.not_after = std::chrono::system_clock::now() - std::chrono::hours(24);
  ASSERT_TRUE(wpca::security::add_member(dir_, "retired", old));
  // Fast DDS validates its own identity first: an expired member cannot even join.
  wpca::dds::set_security(fleet_security(dir_));
  auto p = Participant::create(173, "test-retired", {"retired"});
  wpca::dds::set_security(std::nullopt);
  ASSERT_FALSE(p) << "a participant with an expired certificate was created";
  EXPECT_NE(p.error().message.find("DDS Security refused member 'retired'"), std::string::npos) << p.error().message;
}

TEST_F(DdsSecurity, RevokedMemberWithAnOldRevocationListGetsNothing) {
  // bravo keeps a copy of the fleet's files from before its revocation (a stolen robot).
  const fs::path stolen = dir_.string() + "_stolen";
  fs::copy(dir_, stolen, fs::copy_options::recursive);
  ASSERT_TRUE(wpca::security::revoke_member(dir_, "bravo"));
  // With the fleet's new list it is refused at once...
  wpca::dds::set_security(fleet_security(dir_));
  auto refused = Participant::create(174, "test-bravo", {"bravo"});
  wpca::dds::set_security(std::nullopt);
  EXPECT_FALSE(refused) << "a revoked member was created with the fleet's revocation list";
  // ...and with its old one the members, who hold the new list, do not let it in.
  expect_shut_out(175, make(175, "bravo", fleet_security(stolen)));
  fs::remove_all(stolen);
}

TEST_F(DdsSecurity, MemberWritingInAnotherRobotsPartitionIsRefused) {
  constexpr int kDomain = 176;
  // bravo's identity, alpha's partition: access control refuses the writer.
  auto impostor = make(kDomain, "alpha", fleet_security(dir_, "bravo"));
  ASSERT_TRUE(impostor);
  auto w = impostor->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
  ASSERT_FALSE(w) << "bravo may write in wpca/alpha";
  EXPECT_NE(w.error().message.find("access control refused member 'bravo'"), std::string::npos) << w.error().message;
  EXPECT_NE(w.error().message.find("wpca/alpha"), std::string::npos) << w.error().message;
  // In its own partition the same member may write.
  auto own = make(kDomain, "bravo", fleet_security(dir_, "bravo"));
  ASSERT_TRUE(own);
  EXPECT_TRUE(own->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet));
}

TEST_F(DdsSecurity, ClientMayAskAndReadButNotWrite) {
  constexpr int kDomain = 177;
  wpca::security::IssueOptions client;
  client.kind = wpca::security::MemberKind::Client;
  ASSERT_TRUE(wpca::security::add_member(dir_, "viewer", client));
  auto viewer = make(kDomain, "", fleet_security(dir_, "viewer"));
  ASSERT_TRUE(viewer);
  EXPECT_TRUE(viewer->writer<wpca::msg::ShapeQueryRequestPubSubType>(wpca::dds::kQueryRequests)) << "a client may ask";
  EXPECT_FALSE(viewer->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefProposals)) << "a client may not propose beliefs";
  EXPECT_FALSE(viewer->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs)) << "a client may not write beliefs";
  EXPECT_TRUE(viewer->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet)) << "a client may read the fleet";
  // Replies are in the stores' partitions (issue 22 §3): a client reads them there, and writes none.
  EXPECT_TRUE(viewer->fleet_reader<wpca::msg::ShapeQueryReplyPubSubType>(wpca::dds::kQueryReplies)) << "a client may read every store's replies";
  EXPECT_TRUE(viewer->robot_reader<wpca::msg::ShapeQueryReplyPubSubType>(wpca::dds::kQueryReplies, "bravo")) << "a client may read bravo's replies";
  EXPECT_FALSE(viewer->writer<wpca::msg::ShapeQueryReplyPubSubType>(wpca::dds::kQueryReplies)) << "a client may not answer queries";
}

TEST_F(DdsSecurity, DepthFramesOfEverySizeArriveWholeEncrypted) {
  // A frame is fragmented; encryption adds bytes to every fragment, so a
  // fragment near the 64 kB datagram limit must still fit (Fast DDS 2.9
  // otherwise fails to cipher it and the sample never arrives).
  constexpr int kDomain = 179;
  auto alpha = make(kDomain, "alpha", fleet_security(dir_));
  auto bravo = make(kDomain, "alpha", fleet_security(dir_, "alpha"));  // two services of one robot
  ASSERT_TRUE(alpha && bravo);
  auto w = alpha->writer<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  auto r = bravo->reader<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  ASSERT_TRUE(w && r);
  ASSERT_TRUE(wpca::dds::wait_matched(*w, 1, 10s));
  // Sizes that put the last fragment anywhere in a 64 kB window.
  for (std::uint32_t k = 0; k < 12; ++k) {
    wpca::msg::DepthFrame f;
    f.robot("alpha");
    f.seq(k);
    f.camera().width(512);
    f.camera().height(424);
    // Contents that differ from pixel to pixel and from frame to frame: a
    // fragment lost, repeated, reordered or cut shows as a wrong value.
    std::vector<float> depth(512 * 424 - k * 1391);
    for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = 0.5f + static_cast<float>((i * 7919 + k * 104729) % 65521) * 1e-4f;
    std::vector<uint8_t> rgb(512 * 424 * 3 - k * 5557);
    for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>((i * 131 + i / 251 + k * 17) & 0xff);
    f.depth_m(depth);
    f.rgb(rgb);
    ASSERT_TRUE((*w)->write(&f));
    wpca::msg::DepthFrame got;
    fdds::SampleInfo info;
    bool arrived = false;
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (!arrived && std::chrono::steady_clock::now() < deadline) {
      if (!(*r)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100'000'000))) continue;
      wpca::msg::DepthFrame in;
      while ((*r)->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data && in.seq() == k) {
          got = std::move(in);
          arrived = true;
        }
    }
    ASSERT_TRUE(arrived) << "frame " << k << " (" << f.depth_m().size() * 4 + f.rgb().size() << " bytes) did not arrive";
    // Whole: every depth value and every colour byte as written.
    EXPECT_EQ(got.robot(), "alpha");
    EXPECT_EQ(got.camera().width(), std::uint16_t{512});
    EXPECT_EQ(got.camera().height(), std::uint16_t{424});
    ASSERT_EQ(got.depth_m().size(), depth.size()) << "frame " << k;
    ASSERT_EQ(got.rgb().size(), rgb.size()) << "frame " << k;
    EXPECT_TRUE(got.depth_m() == depth) << "frame " << k << ": the depth values differ from those sent";
    EXPECT_TRUE(got.rgb() == rgb) << "frame " << k << ": the colour bytes differ from those sent";
  }
}

TEST_F(DdsSecurity, UnknownMemberIsAnErrorNamingIt) {
  wpca::dds::set_security(fleet_security(dir_));
  auto p = Participant::create(178, "test-nobody", {"nobody"});
  wpca::dds::set_security(std::nullopt);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("nobody"), std::string::npos) << p.error().message;
}

// Issue 22 §5: a belief store of the fleet in dir_ (robot alpha), and query
// clients that DDS Security keeps from it. The store's participant is made
// with its fleet's security; every client with its own (set_security holds
// for participants created afterwards, so each is set just before).
class RefusedPeers : public DdsSecurity {
 protected:
  void SetUp() override {
    DdsSecurity::SetUp();
    wpca::security::IssueOptions client;
    client.kind = wpca::security::MemberKind::Client;
    ASSERT_TRUE(wpca::security::add_member(dir_, wpca::dds::kClientMember, client));  // as `wpca fleet init` does
  }
  void TearDown() override {
    for (const auto& d : extra_dirs_) fs::remove_all(d);
    DdsSecurity::TearDown();
  }
  std::unique_ptr<wpca::nodes::BeliefsNode> start_store(int domain) {
    wpca::dds::set_security(fleet_security(dir_));
    auto node = wpca::nodes::BeliefsNode::start({domain, "alpha"}, std::make_unique<wpca::beliefs::BeliefStore>("alpha"), nullptr);
    wpca::dds::set_security(std::nullopt);
    EXPECT_TRUE(node) << (node ? "" : node.error().message);
    return node ? std::move(*node) : nullptr;
  }
  static wpca::Expected<std::unique_ptr<wpca::nodes::QueryClient>> client(int domain, std::optional<wpca::dds::Security> security) {
    wpca::dds::set_security(std::move(security));
    auto c = wpca::nodes::QueryClient::create(domain);
    wpca::dds::set_security(std::nullopt);
    return c;
  }
  // A folder of its own, removed at the end of the test.
  fs::path extra_dir(const std::string& suffix) {
    extra_dirs_.push_back(dir_.string() + "_" + suffix);
    fs::remove_all(extra_dirs_.back());
    return extra_dirs_.back();
  }
  static bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

  std::vector<fs::path> extra_dirs_;
};

TEST_F(RefusedPeers, ClientOfAnotherFleetIsToldItsAuthenticationWasRefused) {
  constexpr int kDomain = 195;
  auto store = start_store(kDomain);
  ASSERT_TRUE(store);
  {
    // The control: the fleet's own client gets its answer from this store.
    auto member = client(kDomain, fleet_security(dir_));
    ASSERT_TRUE(member) << member.error().message;
    auto reply = (*member)->query("*", "", 10s);
    ASSERT_TRUE(reply) << reply.error().message;
    EXPECT_EQ(reply->robot, "alpha");
  }
  // Another fleet (another CA) with a client of the same name.
  const fs::path other = extra_dir("other_fleet");
  ASSERT_TRUE(wpca::security::init_fleet(other, {"otherfleet"}));
  wpca::security::IssueOptions kind;
  kind.kind = wpca::security::MemberKind::Client;
  ASSERT_TRUE(wpca::security::add_member(other, wpca::dds::kClientMember, kind));
  auto outsider = client(kDomain, fleet_security(other));
  ASSERT_TRUE(outsider) << outsider.error().message;
  auto reply = (*outsider)->query("*", "", 5s);
  ASSERT_FALSE(reply) << "a client of another fleet got an answer";
  const std::string& message = reply.error().message;
  std::cout << "another fleet: " << message << "\n";
  EXPECT_TRUE(has(message, "no belief store answered on DDS domain 195 within 5.0 s; ")) << message;
  EXPECT_TRUE(has(message, "discovery found 1 participant(s) that refused this one's authentication as member 'operator' of fleet " +
                               other.string()))
      << message;
  EXPECT_TRUE(has(message, "may be from another fleet (another CA), revoked (a newer crl.pem than this folder's), or expired")) << message;
  EXPECT_FALSE(has(message, "is revoked")) << "its own folder does not revoke it: " << message;
}

TEST_F(RefusedPeers, ClientWithoutSecurityIsToldTheFleetUsesIt) {
  constexpr int kDomain = 196;
  auto store = start_store(kDomain);
  ASSERT_TRUE(store);
  auto plain = client(kDomain, std::nullopt);
  ASSERT_TRUE(plain) << plain.error().message;
  auto reply = (*plain)->query("*", "", 5s);
  ASSERT_FALSE(reply) << "a client without DDS Security got an answer from a secured store";
  const std::string& message = reply.error().message;
  std::cout << "without security: " << message << "\n";
  EXPECT_TRUE(has(message, "no belief store answered on DDS domain 196 within 5.0 s; ")) << message;
  EXPECT_TRUE(has(message, "1 participant(s) on this domain use DDS Security: run with --security DIR (a fleet folder from `wpca fleet init`/`add`)"))
      << message;
  EXPECT_FALSE(has(message, "refused")) << message;
}

TEST_F(RefusedPeers, RevokedClientIsToldItIsRevoked) {
  constexpr int kDomain = 197;
  wpca::security::IssueOptions kind;
  kind.kind = wpca::security::MemberKind::Client;
  ASSERT_TRUE(wpca::security::add_member(dir_, "viewer", kind));
  const fs::path stolen = extra_dir("stolen");  // the folder as it was before the revocation
  fs::copy(dir_, stolen, fs::copy_options::recursive);
  ASSERT_TRUE(wpca::security::revoke_member(dir_, "viewer"));
  const auto serial = [&] {
    auto members = wpca::security::list_members(dir_);
    for (const auto& m : members ? *members : std::vector<wpca::security::MemberInfo>{})
      if (m.name == "viewer") return m.serial;
    return std::string("?");
  }();
  // Revoked in its own crl.pem: Fast DDS refuses to create it, and the error says it is revoked (its serial in crl.pem).
  auto revoked = client(kDomain, fleet_security(dir_, "viewer"));
  ASSERT_FALSE(revoked) << "a client revoked in its own crl.pem was created";
  std::cout << "revoked here: " << revoked.error().message << "\n";
  EXPECT_TRUE(has(revoked.error().message, "DDS Security refused member 'viewer'")) << revoked.error().message;
  EXPECT_TRUE(has(revoked.error().message, "this member 'viewer' of fleet " + dir_.string() + " is revoked")) << revoked.error().message;
  EXPECT_TRUE(has(revoked.error().message, "(its serial " + serial + " is in the fleet's crl.pem)")) << revoked.error().message;

  // With the folder from before its revocation it gets created, and the store (holding the new crl.pem) refuses it:
  // the error names the refusal, revocation by a newer crl.pem among the causes.
  auto store = start_store(kDomain);
  ASSERT_TRUE(store);
  auto old = client(kDomain, fleet_security(stolen, "viewer"));
  ASSERT_TRUE(old) << old.error().message;
  auto reply = (*old)->query("*", "", 5s);
  ASSERT_FALSE(reply) << "a revoked client got an answer";
  std::cout << "revoked elsewhere: " << reply.error().message << "\n";
  EXPECT_TRUE(has(reply.error().message, "participant(s) that refused this one's authentication as member 'viewer'")) << reply.error().message;
  EXPECT_TRUE(has(reply.error().message, "revoked (a newer crl.pem than this folder's)")) << reply.error().message;
}

TEST_F(RefusedPeers, NobodyRunningIsThePlainMessage) {
  constexpr int kDomain = 198;
  {
    auto plain = client(kDomain, std::nullopt);
    ASSERT_TRUE(plain) << plain.error().message;
    auto reply = (*plain)->query("*", "", 2s);
    ASSERT_FALSE(reply);
    EXPECT_EQ(reply.error().message, "no belief store answered on DDS domain 198 within 2.0 s");
  }
  {
    auto member = client(kDomain, fleet_security(dir_));
    ASSERT_TRUE(member) << member.error().message;
    auto reply = (*member)->query("*", "", 2s);
    ASSERT_FALSE(reply);
    EXPECT_EQ(reply.error().message, "no belief store answered on DDS domain 198 within 2.0 s") << "with DDS Security on and nobody refused";
  }
}

// What the counts say, participant by participant: a member (alpha) with a
// fellow member (bravo), a participant of another CA (mallory) and one
// without DDS Security (plain) on one domain.
TEST_F(RefusedPeers, ParticipantsCountWhatDdsSecurityKeepsApart) {
  constexpr int kDomain = 199;
  const fs::path outsider = extra_dir("outsider");
  ASSERT_TRUE(wpca::security::make_outsider(outsider, "mallory"));
  auto alpha = make(kDomain, "alpha", fleet_security(dir_));
  auto bravo = make(kDomain, "bravo", fleet_security(dir_));
  auto mallory = make(kDomain, "mallory", fleet_security(outsider));
  auto plain = make(kDomain, "plain", std::nullopt);
  ASSERT_TRUE(alpha && bravo && mallory && plain);
  // Discovery, the handshakes and their failures, and the 2 s of grace for an unanswered one.
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline &&
         !(alpha->refused_peers().unauthenticated == 1 && plain->refused_peers().secured_while_we_are_not == 3 &&
           mallory->refused_peers().unauthenticated == 2))
    std::this_thread::sleep_for(100ms);
  std::this_thread::sleep_for(500ms);  // and nothing more comes
  const auto a = alpha->refused_peers(), m = mallory->refused_peers(), p = plain->refused_peers();
  EXPECT_EQ(alpha->discovered_participants(), 1u) << "alpha took in only bravo";
  EXPECT_EQ(a.unauthenticated, 1u) << "alpha: mallory's handshake fails, bravo's succeeds";
  EXPECT_EQ(a.unsecured_while_we_are, 1u) << "alpha: plain announces no DDS Security";
  EXPECT_EQ(a.secured_while_we_are_not, 0u);
  EXPECT_EQ(m.unauthenticated, 2u) << "mallory: neither member lets it in";
  EXPECT_EQ(m.unsecured_while_we_are, 1u);
  EXPECT_EQ(p.secured_while_we_are_not, 3u) << "plain: alpha, bravo and mallory announce an identity token";
  EXPECT_EQ(p.unauthenticated, 0u);
  EXPECT_EQ(p.unsecured_while_we_are, 0u);
  // Fast DDS's own verdict (UNAUTHORIZED_PARTICIPANT), without the grace for unanswered handshakes: the side whose
  // check fails learns it, so between alpha and mallory at least one.
  EXPECT_GE(alpha->refused_peers(std::chrono::hours(1)).unauthenticated + mallory->refused_peers(std::chrono::hours(1)).unauthenticated, 1u);
  EXPECT_FALSE(bravo->refused_peers(std::chrono::hours(1)).unauthenticated > 1) << "bravo: at most mallory";
}

}  // namespace
